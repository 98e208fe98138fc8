#pragma once
/// @file GpuWcsph.h
/// wcsph's densities, pressures and accelerations (WcsphSolver's, Solver.h) as compute passes:
/// the counting sort and density of GpuNeighbors, the Tait EOS (wcsph_pressure.comp), and the
/// pressure, viscosity and gravity accelerations (wcsph_forces.comp). The boundary's share of
/// the density (DensityMap.h) is not in these passes yet: they match WcsphSolver for a fluid
/// with no terrain and no tank (Solver::setBoundary(nullptr, disabled box)).
#include <vector>

#include "gisfluid/core/Particles.h"
#include "gisfluid/core/Solver.h"
#include "gisfluid/gpu/GpuNeighbors.h"

namespace gisfluid::gpu {

class GpuWcsph {
public:
    GpuWcsph(ComputeContext& ctx, const SolverParams& params);
    /// Copies the positions and velocities of p to the GPU.
    void upload(const Particles& p);
    /// Grid, density (2.1), EOS, accelerations (2.2) for what upload() gave.
    void computeAccelerations();
    /// Reads the densities, pressures and accelerations back into p (same size as uploaded).
    void download(Particles& p) const;
    const GpuNeighbors& neighbors() const { return m_grid; }

private:
    ComputeContext& m_ctx;
    SolverParams m_params;
    GpuNeighbors m_grid;
    ComputeProgram m_pressure, m_forces;
    GpuBuffer m_vx, m_vy, m_vz, m_p, m_ax, m_ay, m_az;
};

}  // namespace gisfluid::gpu
