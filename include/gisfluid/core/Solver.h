#pragma once
/// @file Solver.h
/// One interface for the SPH pressure/viscosity methods. A solver computes, for the current
/// particle positions and velocities, the densities (eq. 2.1), the pressures from its equation of
/// state, and the accelerations from pressure, viscosity and gravity (eq. 2.2). Terrain contact,
/// time step and integration belong to Simulation.
///
/// Methods:
///  - "paper": Müller et al. 2003 as the paper uses it: poly6 density, p = k (rho - rho_0),
///    spiky pressure gradient with the symmetric (p_i + p_j) / 2 rho_j form, viscosity Laplacian.
///  - "wcsph": Becker & Teschner 2007, "Weakly compressible SPH for free surface flows": cubic
///    spline kernel, Tait EOS p = B ((rho / rho_0)^7 - 1), symmetric momentum-conserving pressure
///    force -m (p_i / rho_i^2 + p_j / rho_j^2) grad W, and the laminar viscosity of Morris et al.
///    1997 (as SPlisHSPlasH's "Standard" viscosity).
///  - "dfsph": Bender & Koschier 2015/2017, divergence-free and constant-density solvers
///    (Dfsph.h); no equation of state, steps bounded by the CFL condition on velocity.
/// paper and wcsph clamp negative pressure to 0 (no tension at the free surface, where the particle
/// deficiency would otherwise pull particles into clumps).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/NeighborGrid.h"
#include "gisfluid/core/Particles.h"
#include "gisfluid/core/TerrainContact.h"

namespace gisfluid {

/// Runtime choice between the two grids with one call site: `dispatch` hands the concrete grid to
/// a generic lambda, so every pass is compiled against each grid and inlined (no virtual call
/// per neighbour).
class NeighborSearch {
public:
    enum class Kind { CountingSort, PaperLists };
    explicit NeighborSearch(Kind kind = Kind::CountingSort) : m_kind(kind) {}
    Kind kind() const { return m_kind; }
    const char* name() const { return m_kind == Kind::CountingSort ? "grid" : "paper"; }

    void build(const Particles& p, float h) {
        if (m_kind == Kind::CountingSort)
            m_grid.build(p.x.data(), p.y.data(), p.z.data(), p.size(), h);
        else
            m_lists.build(p.x.data(), p.y.data(), p.z.data(), p.size(), h);
    }
    template <class Fn>
    void dispatch(Fn&& fn) const {
        if (m_kind == Kind::CountingSort)
            fn(m_grid);
        else
            fn(m_lists);
    }
    /// Only the counting-sort grid has a cell order to permute particles into.
    bool canReorder() const { return m_kind == Kind::CountingSort; }
    const std::vector<std::uint32_t>& sortedOrder() const { return m_grid.sortedOrder(); }
    void markReordered(const Particles& p) { m_grid.markReordered(p.x.data(), p.y.data(), p.z.data()); }
    const GridGeometry& geometry() const {
        return m_kind == Kind::CountingSort ? m_grid.geometry() : m_lists.geometry();
    }
    std::size_t memoryBytes() const {
        return m_kind == Kind::CountingSort ? m_grid.memoryBytes() : m_lists.memoryBytes();
    }

private:
    Kind m_kind;
    CountingSortGrid m_grid;
    LinkedCellGrid m_lists;
};

struct SolverParams {
    std::string method = "wcsph";
    float supportRadius = 2.f;   ///< h: kernel support (m), 4 particle radii: ~33 neighbours
    float particleMass = 1.f;    ///< m (kg)
    float restDensity = 1000.f;  ///< rho_0 (kg/m^3)
    float stiffness = 1000.f;    ///< paper: k (m^2/s^2); wcsph: Tait B (Pa)
    float viscosity = 0.f;       ///< kinematic nu (m^2/s)
    float gravity = 9.81f;       ///< m/s^2 along -y
    // dfsph only (Dfsph.h)
    float maxDensityError = 5e-4f;     ///< average (rho* - rho_0) / rho_0 the density solve stops under
    float maxDivergenceError = 1e-3f;  ///< average dt (drho/dt) / rho_0 the divergence solve stops under
    int maxIterations = 100;           ///< per solve
};

/// Milliseconds spent per stage, summed over a run.
struct StageTimes {
    double neighbors = 0, density = 0, pressure = 0, forces = 0, terrain = 0, integrate = 0,
           emit = 0, surface = 0, render = 0;
    /// What the results take each frame, outside the step: the result rasters' depth pass and
    /// maxima, the gauges, the time series, the checkpoints' writes, and the window's footprint
    /// and key o's recording (DepthGrid::computeSurface is most of it).
    double results = 0;
};

class DfsphSolver;

class Solver {
public:
    virtual ~Solver() = default;
    virtual const char* name() const = 0;
    /// Densities, pressures and the accelerations (pressure + viscosity + gravity) into p.ax..az.
    virtual void computeAccelerations(Particles& p, const NeighborSearch& ns, StageTimes& ms) = 0;
    /// The numerical speed of sound of the EOS (m/s), for the CFL condition.
    virtual float soundSpeed() const = 0;
    /// The DFSPH solver owns its integration (Simulation runs its step API); null otherwise.
    virtual DfsphSolver* asDfsph() { return nullptr; }
    const SolverParams& params() const { return m_params; }
    /// The terrain (may be null) and the tank (may be disabled) that the method's boundary
    /// term sees: wcsph's density map. The terrain must outlive the solver. paper has none (the
    /// paper's only boundary is the rebound of eq. 4.2); dfsph is handed them in its prepare().
    void setBoundary(const Heightfield* terrain, const WallBox& box) {
        m_terrain = terrain;
        m_box = box;
    }
    /// Periodic ghosts (appendPeriodicGhosts): the particles from `realCount` on are read-only
    /// copies, particle realCount + g of particle ghostSource[g]. They enter the density and the
    /// forces of the real particles as neighbours, and every value a pass reads from a
    /// neighbour (pressure, density, the DFSPH factors and pressure sums, velocities) is read
    /// from the ghost's source, so a periodic flow needs no minimum image in the slot passes.
    /// Their own outputs are left undefined (the caller drops them). realCount = SIZE_MAX (the
    /// default): no ghosts. The vector must outlive the next computeAccelerations()/prepare().
    void setGhosts(std::size_t realCount, const std::vector<std::uint32_t>* ghostSource) {
        m_realCount = realCount;
        m_ghostSource = ghostSource;
    }

protected:
    explicit Solver(const SolverParams& params) : m_params(params) {}
    SolverParams m_params;
    const Heightfield* m_terrain = nullptr;
    WallBox m_box;
    std::size_t m_realCount = std::size_t(-1);
    const std::vector<std::uint32_t>* m_ghostSource = nullptr;
};

/// A periodic axis (SimulationConfig::periodicAxis): ghost copies of the particles within h of
/// its two faces, shifted by the period L = hi - lo across the opposite face, appended to p (all
/// arrays copied). ghostSource[g] is the particle that ghost n + g copies (n: p.size() before). Requires
/// L >= h (one image on each side is then every image within h). @return the ghosts appended
std::size_t appendPeriodicGhosts(Particles& p, int axis, float lo, float hi, float h,
                                 std::vector<std::uint32_t>& ghostSource);

/// Throws InputError for an unknown method, naming `fluid.method` and the value.
std::unique_ptr<Solver> makeSolver(const SolverParams& params);

/// The methods makeSolver() knows.
const std::vector<std::string>& solverMethods();

}  // namespace gisfluid
