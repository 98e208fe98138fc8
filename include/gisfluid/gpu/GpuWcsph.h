#pragma once
/// @file GpuWcsph.h
/// wcsph's densities, pressures and accelerations (WcsphSolver's, Solver.h) as compute passes:
/// the counting sort and density of GpuNeighbors, the Tait EOS (wcsph_pressure.comp), and the
/// pressure, viscosity and gravity accelerations (wcsph_forces.comp), with the boundary's share of
/// the density and its pressure push from the terrain and the tank (DensityMap.h, as
/// WcsphSolver after Solver::setBoundary).
#include <vector>

#include "gisfluid/core/Particles.h"
#include "gisfluid/core/Solver.h"
#include "gisfluid/gpu/GpuNeighbors.h"
#include "gisfluid/gpu/GpuTerrain.h"

namespace gisfluid::gpu {

class GpuWcsph {
public:
    /// terrain may be null and box disabled (no boundary); the terrain's heights are copied.
    GpuWcsph(ComputeContext& ctx, const SolverParams& params, const Heightfield* terrain = nullptr,
             const WallBox& box = WallBox{});
    /// Copies the positions and velocities of p to the GPU.
    void upload(const Particles& p);
    /// Appends the positions and velocities of p to those on the GPU (GpuNeighbors::append).
    void append(const Particles& p);
    /// The per-particle buffers that carry state from step to step: positions, densities,
    /// velocities, pressures (a compaction moves them all; then setSize()).
    std::vector<GpuBuffer*> particleBuffers();
    void setSize(std::size_t n) { m_grid.setSize(n); }
    /// Grid, density (2.1), EOS, accelerations (2.2) for what upload() gave.
    void computeAccelerations();
    /// Reads the densities, pressures and accelerations back into p (same size as uploaded).
    void download(Particles& p) const;
    const GpuNeighbors& neighbors() const { return m_grid; }
    /// The x (axis 0), y (1) or z (2) velocity buffer, in upload order (GpuSurface's speeds).
    const GpuBuffer& velocities(int axis) const { return axis == 0 ? m_vx : axis == 1 ? m_vy : m_vz; }
    std::size_t size() const { return m_grid.size(); }
    /// Binds the particles' positions (0-2), velocities (13-15) and accelerations (17-19), as
    /// GpuParticleState::bind(): the contact and integration passes then work on these buffers,
    /// so the particles stay on the GPU from step to step (GpuSimulation).
    void bindState() const;
    /// The counting sort again on the positions as they are now (after integration moved them):
    /// the grid a pass over the current particles walks (GpuSurface).
    void rebuildGrid() { m_grid.build(m_params.supportRadius); }
    /// Reads positions, velocities and densities (the fluid's, eq. 2.1) back into p (resized).
    void downloadState(Particles& p) const;
    /// The pressures (binding 16 of the passes), which a dfsph step writes (GpuDfsph).
    const GpuBuffer& pressures() const { return m_p; }
    /// The density map's tables (density_map.glsl, binding 22): HalfSpaceDensity(h, h / 2) at its
    /// nodes, the map of WcsphSolver and of DfsphSolver alike.
    const GpuBuffer& boundaryTable() const { return m_table; }
    /// Sets the density map's uniforms on p (density_map.glsl: the terrain's and the tank's
    /// presence, the tank, the table's support and scale) and binds the terrain's heights.
    void setDensityMap(const ComputeProgram& p) const;
    /// Room for n pressures and accelerations, for a step that does not run computeAccelerations()
    /// (GpuDfsph's).
    void reserveStepBuffers();

private:
    ComputeContext& m_ctx;
    SolverParams m_params;
    GpuNeighbors m_grid;
    WallBox m_box;
    ComputeProgram m_pressure, m_forces;
    GpuTerrain m_terrain;
    GpuBuffer m_vx, m_vy, m_vz, m_p, m_ax, m_ay, m_az, m_table, m_bacc, m_rhoTotal;
    /// the forces pass's neighbour data in slot order (v, p / rho^2; rho), gathered by the EOS pass
    GpuBuffer m_slotNeighbours, m_slotRho;
};

}  // namespace gisfluid::gpu
