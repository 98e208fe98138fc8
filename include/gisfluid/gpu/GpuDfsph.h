#pragma once
/// @file GpuDfsph.h
/// Method "dfsph" (DfsphSolver, Dfsph.h: Bender & Koschier 2015/2017) as compute passes, on the
/// particles GpuWcsph holds (positions, velocities, the grid; its pressure and acceleration
/// buffers receive the step's pressure and the zeroed accelerations the rebound adds to):
///   - prepare (dfsph_prepare.comp): the grid, rho^ with the boundary's density-map share, the
///     factor alpha, the neighbour counts; velocities and warm starts gathered into slot order,
///   - the divergence solve and the density solve, each a Jacobi iteration over kappa: the
///     residual and its kappa (dfsph_residual.comp) with each work group's error sum, largest
///     |v|^2 and rho^ reduced (dfsph_reduce.comp) into 4 words the CPU reads back to decide
///     whether to iterate again (that read-back is the one synchronisation per iteration), the
///     velocity update from kappa with the sum's update (dfsph_velocity.comp), the warm start
///     (dfsph_warm.comp),
///   - the non-pressure step: Morris viscosity sub-cycled at its stable step
///     (dfsph_viscosity.comp) and gravity (dfsph_kick.comp),
///   - finish (dfsph_finish.comp): velocities, density, pressure and warm starts back to the
///     particles' order.
/// The iteration limits, error bounds, rate limits and constants are the CPU solver's (a
/// DfsphSolver built from the same SolverParams gives its lattice count and viscous stable step;
/// the density map's tables are GpuWcsph's, the same HalfSpaceDensity). The solves' passes
/// (residual, velocity, viscosity) read the step's pairs, listed once after prepare on the grid
/// (GpuNeighbors::buildPairs within h: CSR in slot order, as the CPU's prepare stores them), or walk the 27 cells
/// of the grid where the list would pass its cap: the positions do not move during the solves,
/// so both see the same pairs, in the same order.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "gisfluid/core/Dfsph.h"
#include "gisfluid/core/TerrainContact.h"
#include "gisfluid/gpu/ComputeProgram.h"
#include "gisfluid/gpu/GpuBuffer.h"
#include "gisfluid/gpu/GpuTerrain.h"
#include "gisfluid/gpu/GpuWcsph.h"

namespace gisfluid::gpu {

class GpuDfsph {
public:
    /// The solve over particles' particles, with their density map's boundary (the terrain and
    /// the tank GpuWcsph was built with). particles outlives this.
    GpuDfsph(ComputeContext& ctx, const SolverParams& params, GpuWcsph& particles);
    /// The warm starts of particles [first, n): zero, as a new particle's on the CPU.
    void append(std::size_t first, std::size_t n);
    /// The per-particle buffers kept from step to step (the warm starts), for the compaction.
    std::vector<GpuBuffer*> particleBuffers() { return {&m_warmK, &m_warmKv}; }

    /// The grid on the current positions, rho^, alpha, the gathers (DfsphSolver::prepare), and
    /// the step's pairs (buildPairs) when they fit pairCapBytes().
    void prepare();
    /// The most bytes the step's pairs may take (4 a pair): past it the solves walk the grid's
    /// 27 cells instead, as they do with 0. Default kDefaultPairCapBytes.
    void setPairCapBytes(std::size_t bytes) { m_pairCap = bytes; }
    std::size_t pairCapBytes() const { return m_pairCap; }
    static constexpr std::size_t kDefaultPairCapBytes = GpuNeighbors::kDefaultPairCapBytes;
    /// Whether this step's solves read the pairs (false: they walk the grid).
    bool usesPairs() const { return m_usePairs; }
    /// This step's pairs (tests): per slot its start (n + 1 values) and the neighbours' slots.
    void downloadPairs(std::vector<std::uint32_t>& start, std::vector<std::uint32_t>& slots) const;
    /// As DfsphSolver::solveDivergence; afterwards maxSpeed() and maxDensityRatio() hold.
    DfsphSolveStats solveDivergence(double dt, double speedScale);
    /// The largest speed in the divergence-corrected velocities (the last residual's).
    double maxSpeed() const { return m_maxSpeed; }
    /// The largest rho^ of this step's prepare().
    double maxDensityRatio() const { return m_maxRatio; }
    double viscousStableDt() const { return m_reference.viscousStableDt(); }
    /// As DfsphSolver::addNonPressure.
    void addNonPressure(double dt);
    /// As DfsphSolver::solveDensity.
    DfsphSolveStats solveDensity(double dt, double speedScale);
    /// As DfsphSolver::finish (and the accelerations zeroed for the rebound).
    void finish();
    /// Residual evaluations so far (each one read-back of 4 words).
    std::size_t residualReadBacks() const { return m_residuals; }

private:
    struct Residual {
        float errorSum = 0.f, maxV2 = 0.f, maxRatio = 0.f;
    };
    /// One residual pass and its reduction, read back. densityMode: the density solve's;
    /// afterWarm: the density solve's residual after its warm start (kappa 0 where none applied).
    Residual residual(bool densityMode, float dt, float cap, float invDt2, bool afterWarm);
    void velocity(float kScale, int accumulate);
    void warm(int component, float fraction);
    void setWalk(const ComputeProgram& p) const;
    /// setWalk and the pairs' switch, for the passes that read FOR_EACH_NEIGHBOUR.
    void setNeighbours(const ComputeProgram& p) const;
    void bindAll() const;
    /// The residual pass's work groups as dispatched (ComputeProgram::run folds those beyond
    /// 65535 into y, rounding up: each writes a partial, the extra ones zeros).
    unsigned groups() const {
        const unsigned g = unsigned((m_n + 127) / 128), gx = g < 65535u ? g : 65535u;
        return g == 0 ? 0u : gx * ((g + gx - 1) / gx);
    }

    ComputeContext& m_ctx;
    SolverParams m_params;
    DfsphSolver m_reference;  ///< the CPU solver: its lattice count and viscous stable step
    GpuWcsph& m_particles;
    ComputeProgram m_prepare, m_residual, m_reduce, m_velocity, m_warmPass, m_viscosity, m_kick, m_finish;
    std::size_t m_pairCap = kDefaultPairCapBytes;
    bool m_usePairs = false;
    GpuBuffer m_grad, m_rho, m_vel, m_kappa, m_error, m_sums, m_warmK, m_warmKv, m_acc, m_partials,
        m_result, m_warmFlag;
    std::vector<float> m_resultRead;  ///< the residual pass's 4 words, read back
    std::size_t m_n = 0;
    float m_dt = 0.f;  ///< the last density solve's step
    double m_maxSpeed = 0.0, m_maxRatio = 0.0;
    std::size_t m_residuals = 0;
};

}  // namespace gisfluid::gpu
