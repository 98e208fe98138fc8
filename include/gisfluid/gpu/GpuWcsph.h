#pragma once
/// @file GpuWcsph.h
/// wcsph's densities, pressures and accelerations (WcsphSolver's, Solver.h) as compute passes:
/// the counting sort and density of GpuNeighbors, the Tait EOS (wcsph_pressure.comp), and the
/// pressure, viscosity and gravity accelerations (wcsph_forces.comp), with the boundary's share of
/// the density and its pressure push from the terrain and the tank (DensityMap.h, as
/// WcsphSolver after Solver::setBoundary).
#include <cstdint>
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
    void setSize(std::size_t n) {
        m_grid.setSize(n);
        m_listValid = false;
    }
    /// Grid, density (2.1), EOS, accelerations (2.2) for what upload() gave. With a skin
    /// (setListSkin), the neighbours come from a list of the slots within h (1 + skin) built on
    /// a grid of that cell edge and kept from step to step while it holds (listMoved()): its
    /// steps refresh the slots' positions instead of sorting again.
    void computeAccelerations();
    /// The neighbour list's skin, a fraction of h (0: no list, the grid sorted and walked every
    /// step). Default kListSkin.
    void setListSkin(float skin) {
        m_skin = skin > 0.f ? skin : 0.f;
        m_listValid = false;
    }
    float listSkin() const { return m_skin; }
    /// 0.2 h: the list is 1.2^3 = 1.7 x the neighbours within h (against about 7 x in the 27
    /// cells), and holds until a particle has moved 0.1 h (a dam break's front: some 8 steps).
    static constexpr float kListSkin = 0.2f;
    /// After a step: the farthest a particle may be from where the list saw it (m) at the next
    /// step's start; past half the skin the next step lists again.
    void listMoved(double farthest) {
        if (!(2.0 * farthest <= double(m_skin) * double(m_params.supportRadius))) m_listValid = false;
    }
    /// The grid's list of the slots within radius of each (GpuNeighbors::buildPairs), for another
    /// solver's passes on this grid (GpuDfsph's, within h); wcsph's own list goes with it.
    /// @return whether it was built (false: over capBytes)
    bool listPairsWithin(float radius, std::size_t capBytes) {
        m_listValid = false;
        return m_grid.buildPairs(radius, capBytes);
    }
    /// The next step sorts and lists again (the particles were added, removed, moved by other
    /// means, or the grid was rebuilt for another pass).
    void invalidateList() { m_listValid = false; }
    /// Whether the next step reads the list as it is (no sort, its slots kept).
    bool listHolds() const { return m_skin > 0.f && m_listValid; }
    /// Whether the last computeAccelerations() read the list (then step_max.comp can measure the
    /// displacement since it, binding the grid and bindPairs()).
    bool listInUse() const { return m_listInUse; }
    /// How many times the list was built, and how many steps read it.
    std::uint64_t listBuilds() const { return m_listBuilds; }
    std::uint64_t listSteps() const { return m_listSteps; }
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
    void rebuildGrid() {
        m_grid.build(m_params.supportRadius);
        m_listValid = false;
    }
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
    float m_skin = kListSkin;
    bool m_listValid = false, m_listInUse = false;
    std::uint64_t m_listBuilds = 0, m_listSteps = 0;
};

}  // namespace gisfluid::gpu
