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
/// Built from the same SimulationConfig and terrain as Simulation, with a CPU Simulation beside
/// it (host()) for what the CPU decides: the sources (the Emitter and Simulation's own emission
/// code, emitBeside(): the same particles the CPU run would emit, stacked on the water standing
/// in the nozzle's columns, which a compact GPU query reads back: only the particles over the
/// inlets, only in a step in which a particle leaves), the blocks' fill, and, read back when
/// asked (mirrorToHost()), the state the GIS outputs and the stats read. New particles are
/// appended to the resident buffers (one upload per addition). After the guard the particles
/// that left the DEM, stand over nodata or turned non-finite are flagged and the particle arrays
/// compacted on the GPU (a prefix sum of the keep flags), counted as removeLost counts them.
/// The bed friction is the CPU's, every bed of it (GpuBedFriction). Every
/// neighbors.reorder_every steps, as Simulation, every particle array is permuted into the
/// grid's cell order on the GPU (reorder(), permute.comp; with wcsph's neighbour list, at its
/// first build after that): a flow mixes the order the particles were added in, and a pass's
/// own reads then scatter over the whole buffer.
///
/// fluid.method dfsph runs Simulation::stepDfsph's step on GpuDfsph's passes instead (prepare,
/// divergence solve, the step from the corrected speeds with chooseDfsphStep, non-pressure
/// forces, density solve, finish, the rebound with the spring following the step and the bed,
/// symplectic Euler, the guard), each Jacobi iteration reading back the 4 words of its residual;
/// the counters carry the solves' iterations and errors as the CPU's. Refused (GpuError from the
/// constructor): "paper" (wcsph and dfsph are on the GPU).
#include <cstdint>
#include <memory>
#include <string>

#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/Particles.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/TerrainContact.h"
#include "gisfluid/gpu/ComputeContext.h"
#include "gisfluid/gpu/GpuBedFriction.h"
#include "gisfluid/gpu/GpuContact.h"
#include "gisfluid/gpu/GpuDfsph.h"
#include "gisfluid/gpu/GpuScan.h"
#include "gisfluid/gpu/GpuWcsph.h"

namespace gisfluid::gpu {

class GpuSimulation {
public:
    /// terrain may be null (a box-only scene). Throws GpuError for what is not on the GPU yet.
    GpuSimulation(ComputeContext& ctx, const SimulationConfig& config, std::shared_ptr<const Heightfield> terrain);
    /// The same beside the caller's CPU Simulation `host` (built from the same config and
    /// terrain), whose sources emit into this run and whose particles (blocks filled there) move
    /// to the GPU now; host outlives this.
    GpuSimulation(ComputeContext& ctx, const SimulationConfig& config, std::shared_ptr<const Heightfield> terrain,
                  Simulation& host);
    ~GpuSimulation();

    /// The StageTimes key (Solver.h; the stats' stage_ms) a timed pass (GpuProfiler's name)
    /// belongs to, as the CPU's step times its parts: "neighbors" the counting sort (grid_count,
    /// its clear and copy, the grid's scan, grid_scatter) and the reorder (permute.comp and its
    /// copies, as the CPU's buildNeighbors times its permute) and the neighbour lists
    /// (list_pairs.comp and its scan, wcsph's grid_refresh.comp), "density" density.comp and
    /// dfsph_prepare, "pressure" wcsph_pressure (the EOS) and the dfsph solves (residual,
    /// reduce, velocity, warm, finish), "forces" wcsph_forces and dfsph's non-pressure forces
    /// (viscosity, kick), "terrain" the contact (rebound, guard, the bed's columns and friction)
    /// and the removal (remove_flag, the compaction: the CPU leaves its removal untimed),
    /// "integrate" integrate and step_max (the CPU's integration loop takes the maxima), "emit"
    /// box_flag (the inlets' particles), "surface" the surface's passes and scan. "" for a pass
    /// in none (sample_positions: the image's camera).
    static const char* stageOfPass(const std::string& pass);
    /// The passes' GPU times summed per stage (stageOfPass); render and the passes in no stage
    /// stay 0.
    static StageTimes stageTimes(const std::vector<PassTime>& passes);

    /// The fluid.method values the GPU runs (wcsph, dfsph; the constructor refuses others).
    static bool runsMethod(const std::string& method) { return method == "wcsph" || method == "dfsph"; }
    /// The CPU Simulation beside this one: add sources to it (addSource, addSourceLocal).
    Simulation& host() { return *m_hostSim; }
    /// Reads the particles back once and loads them with the counters into host()
    /// (Simulation::loadState), so the GIS outputs and stats read host() as a CPU run.
    void mirrorToHost();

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
    /// speedClamps, maxSpeed, maxDensityRatio, emitted; for dfsph densityIterations,
    /// divergenceIterations, densityErrorSum/Max and iterationCaps.
    const SimulationCounters& counters() const { return m_counters; }
    const SimulationConfig& config() const { return m_config; }

    /// The buffer ids of the x (axis 0), y (1) and z (2) positions, n = size() floats each in
    /// the particles' order (the order they were added in, permuted into cell order every
    /// neighbors.reorder_every steps: the ids follow), in the ComputeContext (and the contexts sharing its
    /// objects): the drawing binds them as vertex attributes, with no read-back. An id changes
    /// when an addition grows the buffers.
    GLuint positionBuffer(int axis) const { return m_wcsph.neighbors().positions(axis).id(); }
    /// The same for the velocities (GpuSurface's speed colours).
    GLuint velocityBuffer(int axis) const { return m_wcsph.velocities(axis).id(); }
    /// The neighbour grid rebuilt on the positions as they are now, and bound (bindings 0-2,
    /// 5-10) for a pass that walks neighbours of the current particles (GpuSurface).
    const GpuNeighbors& currentGrid() {
        m_wcsph.rebuildGrid();
        m_wcsph.neighbors().bindGrid();
        return m_wcsph.neighbors();
    }
    /// The particles' positions as they are now (positions(axis), size()) without the grid
    /// rebuilt: for a pass that reads the particles but walks a grid of its own (GpuSurface's
    /// anisotropic kernels). Its grid arrays are those of the last build.
    const GpuNeighbors& currentPositions() const { return m_wcsph.neighbors(); }
    /// An evenly strided sample of at most maxCount positions (the k-th of m is particle
    /// floor(k n / m)), gathered on the GPU and read back as m positions: where the water is,
    /// for a camera, without the particles. Not counted in readbacks(); positionSamples() counts
    /// the positions read this way.
    void positionSample(std::size_t maxCount, std::vector<float>& x, std::vector<float>& y, std::vector<float>& z);
    std::uint64_t positionSamples() const { return m_sampled; }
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

    // sources, removal, bed friction
    GpuSimulation(ComputeContext& ctx, const SimulationConfig& config, std::shared_ptr<const Heightfield> terrain,
                  Simulation* host);
    /// Appends particles (positions, velocities, wet times, ids as given) to the GPU's.
    void append(const Particles& p);
    /// Moves the host's particles (a block's fill) to the GPU, with its emission counters.
    void takeHostParticles();
    /// Adds what the host's emission counted between two of its counter states.
    void addEmissionCounts(const SimulationCounters& before);
    /// removeLost on the GPU: flags, counts, and the compaction when something left.
    void removeLost();
    std::uint64_t m_reorders = 0, m_lastReorder = 0;  ///< reorder()s, and the step count at the last in step()
    /// The sources' emission for [t0, t1) (Simulation::emitBeside), reading back the particles
    /// over the inlets only when a particle is due (emissionDue()).
    void emit(double t0, double t1);
    bool emissionDue(double t0, double t1) const;
    /// Keeps the particles whose flag (binding 26) is set, in order, in every particle array;
    /// kept of them stay. Scans the flags into the offsets.
    void compact(std::size_t kept);
    /// Binds the particles, the keep flags (sized) and the flag counts (zeroed) for a flag pass.
    void startFlagPass();
    /// The flags' exclusive scan into the offsets (binding 27), for n particles.
    void scanFlags(std::size_t n);
    /// src's kept values, in order, into dst (both of n or more values).
    void scatter(const GpuBuffer& src, GpuBuffer& dst, std::size_t n);
    /// The particles over the sources' footprints (positions only; the rest of the arrays sized).
    Particles inletParticles();
    std::vector<GpuBuffer*> particleBuffers();
    std::unique_ptr<Simulation> m_ownHost;
    Simulation* m_hostSim = nullptr;
    GpuTerrain m_heights;  ///< the removal's and the bed's terrain
    std::unique_ptr<GpuBedFriction> m_bed;
    ComputeProgram m_removeFlag, m_boxFlag, m_compact, m_permute;
    GpuScan m_scan;
    GpuBuffer m_wet, m_id, m_flags, m_offsets, m_flagCounts, m_boxes, m_scratch;
    float m_killY = -1.0e30f;
    std::uint64_t m_nearbyReads = 0;  ///< steps that read the inlets' particles back (tests)

    std::uint64_t m_readbacks = 0;
    std::uint64_t m_sampled = 0;  ///< positions read by positionSample()
    ComputeProgram m_sample;
    GpuBuffer m_samples;
    std::unique_ptr<GpuDfsph> m_dfsph;  ///< fluid.method dfsph's passes (null for wcsph)
    double m_lastDt = 0.0;              ///< the last step's length (dfsph's divergence solve runs at it)
    void stepDfsph(double dtLimit, double& dt, StepLimit& limit);
    /// Adds one guard pass to the counters (guard_corrections, below_terrain).
    void countGuard(const GuardCounts& g);
    /// step_max.comp over n particles, read back (5 words: the largest |v|^2, |a|^2 and rho as
    /// float bits, then the acceleration and speed clamp counts, which it copies to the counters).
    const std::vector<std::uint32_t>& readStepMax(unsigned n);
    std::vector<std::uint32_t> m_stepBits;  ///< readStepMax's words

public:
    /// How many steps read back the particles over the inlets (emission needed them).
    std::uint64_t inletReadBacks() const { return m_nearbyReads; }
    /// Permutes every array that carries a particle from step to step (particleBuffers(): the
    /// positions, velocities, densities, pressures, wet times, ids, dfsph's warm starts) into the
    /// neighbour grid's slot order (permute.comp), as Simulation's reorder. step() calls it
    /// first once neighbors.reorder_every steps have passed since the last (the first step
    /// too), with wcsph's neighbour list at its next build.
    void reorder();
    /// dfsph: the most bytes its step's neighbour list may take (GpuDfsph::setPairCapBytes; 0:
    /// the solves walk the grid). No effect on wcsph.
    void setDfsphPairCapBytes(std::size_t bytes) {
        if (m_dfsph) m_dfsph->setPairCapBytes(bytes);
    }
    /// wcsph: its neighbour list's skin (GpuWcsph::setListSkin; 0: sorted and walked every step).
    void setWcsphListSkin(float skin) { m_wcsph.setListSkin(skin); }
    /// wcsph: how many times its neighbour list was built, and how many steps read it.
    std::uint64_t wcsphListBuilds() const { return m_wcsph.listBuilds(); }
    std::uint64_t wcsphListSteps() const { return m_wcsph.listSteps(); }
    /// dfsph: whether the last step's solves read the neighbour list (false for wcsph).
    bool dfsphUsedPairs() const { return m_dfsph && m_dfsph->usesPairs(); }
    /// How many times reorder() ran.
    std::uint64_t reorders() const { return m_reorders; }
    /// Every array of particleBuffers(), read back as bits, in that order (tests: what the
    /// reorder and the compaction must move together). Counted in readbacks().
    std::vector<std::vector<std::uint32_t>> particleArrays();
};

}  // namespace gisfluid::gpu
