#pragma once
/// @file GpuSimulation.h
/// A whole wcsph time step on the GPU, as Simulation::step with its wcsph branch: grid, density
/// (2.1), EOS, forces (2.2) (GpuWcsph), terrain and tank rebound (4.2) (GpuContact), the time
/// step, symplectic Euler (integrate.comp), the non-penetration guard. The particles live in the
/// GpuWcsph's buffers from step to step; the CPU reads back one reduction a step (step_max.comp:
/// max |v|^2, |a|^2, rho and the clamp counts) to choose dt with Simulation's own limits (CFL on
/// sound + flow speed, force, viscosity, contact spring, frame split, floor), and the guard's
/// count. Positions and velocities come back only when particles() asks.
///
/// Built from the same SimulationConfig and terrain as Simulation. What it does not do yet, so
/// refuses or leaves out (GpuError from the constructor where refused):
///  - dfsph and "paper" (only wcsph is on the GPU), bed friction (GpuContact);
///  - sources: particles come from blocks or addParticles(), filled on the CPU (Simulation's
///    own addBlock) and uploaded with the particles already on the GPU (one round trip per
///    addition, none per step);
///  - removal: nothing is removed (Simulation removes particles that leave the DEM or turn
///    non-finite); the particle count is what was added.
#include <cstdint>
#include <memory>
#include <string>

#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/Particles.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/TerrainContact.h"
#include "gisfluid/gpu/ComputeContext.h"
#include "gisfluid/gpu/GpuContact.h"
#include "gisfluid/gpu/GpuWcsph.h"

namespace gisfluid::gpu {

class GpuSimulation {
public:
    /// terrain may be null (a box-only scene). Throws GpuError for what is not on the GPU yet.
    GpuSimulation(ComputeContext& ctx, const SimulationConfig& config, std::shared_ptr<const Heightfield> terrain);

    /// Fills a box with particles at rest spacing as Simulation::addBlock (on the CPU) and
    /// uploads them. Throws InputError as that does. @return particles added
    std::size_t addBlock(const BlockSpec& block, const std::string& name = "blocks[]");
    /// Appends particles (positions, velocities) to those on the GPU.
    void addParticles(const Particles& p);

    /// As Simulation::advance: adaptive sub-steps until frameDt has passed.
    void advance(double frameDt);
    /// One step no longer than dtLimit (and time.max_dt). @return the step taken (s)
    double step(double dtLimit);

    /// Positions, velocities and densities read back from the GPU (and the clamp counters).
    const Particles& particles();
    /// Pressures read back from the GPU (the EOS of the last step's densities).
    std::vector<float> pressures();
    std::size_t size() const { return m_n; }
    double time() const { return m_counters.simTime; }
    /// steps, simTime, dtMin/dtMax, stepLimits, guardCorrections, accelerationClamps,
    /// speedClamps, maxSpeed, maxDensityRatio, emitted.
    const SimulationCounters& counters() const { return m_counters; }
    const SimulationConfig& config() const { return m_config; }

    /// The buffer ids of the x (axis 0), y (1) and z (2) positions, n = size() floats each in
    /// the order the particles were added, in the ComputeContext (and the contexts sharing its
    /// objects): the drawing binds them as vertex attributes, with no read-back. An id changes
    /// when an addition grows the buffers.
    GLuint positionBuffer(int axis) const { return m_wcsph.neighbors().positions(axis).id(); }
    /// The neighbour grid rebuilt on the positions as they are now, and bound (bindings 0-2,
    /// 5-10) for a pass that walks neighbours of the current particles (GpuSurface).
    const GpuNeighbors& currentGrid() {
        m_wcsph.rebuildGrid();
        m_wcsph.neighbors().bindGrid();
        return m_wcsph.neighbors();
    }
    /// How many times particle data came back to the CPU (particles(), pressures(), an addition
    /// to particles already on the GPU): the stats' gpu.readbacks. The step's reduction (a few
    /// words for dt) is not counted.
    std::uint64_t readbacks() const { return m_readbacks; }

private:
    double freeFallSpeed() const;
    ComputeContext& m_ctx;
    SimulationConfig m_config;
    std::shared_ptr<const Heightfield> m_terrain;
    TerrainContact m_cpuContact;  ///< only its stableDt(): the contact spring's step bound
    GpuWcsph m_wcsph;
    GpuContact m_contact;
    ComputeProgram m_max, m_integrate;
    GpuBuffer m_stepMax;
    Particles m_host;  ///< the read-back, and the staging copy when particles are added
    std::size_t m_n = 0;
    std::uint32_t m_nextId = 0;
    SimulationCounters m_counters;
    double m_highestTop = -1.0e30, m_lowestAdded = 1.0e30;
    std::uint64_t m_readbacks = 0;
};

}  // namespace gisfluid::gpu
