// Tests of the periodic axis (SimulationConfig::periodicAxis, appendPeriodicGhosts): the
// densities, forces and DFSPH solves of a box periodic along z, read through ghost particles,
// against brute force — the same particles tiled explicitly three times along z with no
// ghosts, whose middle copy sees every image a periodic flow has — and a periodic slab in the
// whole step keeping the translation symmetry along its axis.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "gisfluid/core/Dfsph.h"
#include "gisfluid/core/Error.h"
#include "gisfluid/core/Particles.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/Solver.h"

using namespace gisfluid;

namespace {

constexpr float kS = 0.05f;  ///< spacing 2r
constexpr float kH = 2.f * kS;

/// A jittered lattice of nx x ny x nz particles in [0, nx s] x [0, ny s] x [0, nz s], packed at
/// 0.97 s (so the pressure solves have work to do), with random velocities of ~0.2 m/s.
Particles jittered(int nx, int ny, int nz, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> jit(-0.15f * kS, 0.15f * kS), vel(-0.2f, 0.2f);
    Particles p;
    std::uint32_t id = 0;
    for (int j = 0; j < ny; ++j)
        for (int k = 0; k < nz; ++k)
            for (int i = 0; i < nx; ++i)
                p.push(0.97f * (float(i) + 0.5f) * kS + jit(rng), 0.97f * (float(j) + 0.5f) * kS + jit(rng),
                       (float(k) + 0.5f) * kS + jit(rng), vel(rng), vel(rng), vel(rng), 0.f, id++);
    return p;
}

/// The same particles at z + c L, c = -K..K (the middle copy is particles K n .. (K+1) n - 1).
Particles tiled(const Particles& p, float L, int K = 1) {
    Particles t;
    for (int c = -K; c <= K; ++c)
        for (std::size_t i = 0; i < p.size(); ++i)
            t.push(p.x[i], p.y[i], p.z[i] + float(c) * L, p.vx[i], p.vy[i], p.vz[i], 0.f, p.id[i]);
    return t;
}

SolverParams params(const std::string& method, float nu) {
    SolverParams sp;
    sp.method = method;
    sp.supportRadius = kH;
    sp.restDensity = 1000.f;
    sp.particleMass = float(sp.restDensity / restLatticeKernelSum(method, kH, kS));
    sp.stiffness = method == "paper" ? 900.f : float(sp.restDensity * 30.0 * 30.0 / 7.0);
    sp.viscosity = nu;
    return sp;
}

/// A tank with walls in x and y, open along z (the periodic axis's walls are open).
WallBox openTank(float lx, float ly) {
    WallBox b;
    b.enabled = true;
    b.min[0] = 0.f; b.max[0] = lx;
    b.min[1] = 0.f; b.max[1] = ly;
    b.min[2] = -1.0e30f; b.max[2] = 1.0e30f;
    return b;
}

float maxAbs(const std::vector<float>& a, std::size_t b, std::size_t e) {
    float m = 0.f;
    for (std::size_t i = b; i < e; ++i) m = std::max(m, std::fabs(a[i]));
    return m;
}

}  // namespace

TEST(PeriodicGhosts, CopyTheBandsWithinHAcrossTheOppositeFace) {
    const float L = 4.f * kS;
    Particles p = jittered(3, 3, 4, 1u);
    const std::size_t n = p.size();
    std::vector<std::uint32_t> src;
    const std::size_t g = appendPeriodicGhosts(p, 2, 0.f, L, kH, src);
    ASSERT_EQ(p.size(), n + g);
    ASSERT_EQ(src.size(), g);
    std::size_t expected = 0;
    for (std::size_t i = 0; i < n; ++i) expected += (p.z[i] < kH ? 1 : 0) + (p.z[i] >= L - kH ? 1 : 0);
    EXPECT_EQ(g, expected);
    for (std::size_t k = 0; k < g; ++k) {
        const std::uint32_t i = src[k];
        EXPECT_EQ(p.x[n + k], p.x[i]);
        EXPECT_EQ(p.vy[n + k], p.vy[i]);
        EXPECT_EQ(p.id[n + k], p.id[i]);
        EXPECT_NEAR(std::fabs(p.z[n + k] - p.z[i]), L, 1e-6f);
        // a ghost lies outside the period, within h of it
        EXPECT_TRUE((p.z[n + k] >= L && p.z[n + k] < L + kH) || (p.z[n + k] < 0.f && p.z[n + k] >= -kH));
    }
}

// wcsph and paper: density and accelerations of every real particle of a periodic box equal
// those of the middle copy of the explicitly tiled box (both periods: exactly 2h, and 1.5 h).
TEST(PeriodicGhosts, WcsphAndPaperMatchAnExplicitlyTiledBox) {
    for (const char* method : {"wcsph", "paper"})
        for (int nz : {4, 3}) {
            const float L = float(nz) * kS;
            const Particles base = jittered(6, 5, nz, 7u + unsigned(nz));
            const std::size_t n = base.size();
            const WallBox box = openTank(6.f * kS, 8.f * kS);
            auto solverP = makeSolver(params(method, 1e-3f));
            auto solverT = makeSolver(params(method, 1e-3f));
            solverP->setBoundary(nullptr, box);
            solverT->setBoundary(nullptr, box);
            // periodic: the real particles and their ghosts
            Particles p = base;
            std::vector<std::uint32_t> src;
            appendPeriodicGhosts(p, 2, 0.f, L, kH, src);
            solverP->setGhosts(n, &src);
            NeighborSearch nsP, nsT;
            nsP.build(p, kH);
            StageTimes ms;
            solverP->computeAccelerations(p, nsP, ms);
            // brute force: three copies, no ghosts
            // (the forces read the densities of neighbours, which read theirs: 2 h past the
            // middle copy, so three copies each side)
            Particles t = tiled(base, L, 3);
            nsT.build(t, kH);
            solverT->computeAccelerations(t, nsT, ms);
            const std::size_t m = 3 * n;  // the middle copy
            const float rhoScale = maxAbs(t.density, m, m + n);
            const float aScale = std::max({maxAbs(t.ax, m, m + n), maxAbs(t.ay, m, m + n), maxAbs(t.az, m, m + n)});
            ASSERT_GT(aScale, 1.f) << method;  // the pressure does act
            for (std::size_t i = 0; i < n; ++i) {
                SCOPED_TRACE(std::string(method) + " nz " + std::to_string(nz) + " particle " + std::to_string(i));
                EXPECT_NEAR(p.density[i], t.density[m + i], 2e-5f * rhoScale);
                EXPECT_NEAR(p.pressure[i], t.pressure[m + i], 1e-4f * maxAbs(t.pressure, m, m + n) + 1e-3f);
                EXPECT_NEAR(p.ax[i], t.ax[m + i], 2e-4f * aScale);
                EXPECT_NEAR(p.ay[i], t.ay[m + i], 2e-4f * aScale);
                EXPECT_NEAR(p.az[i], t.az[m + i], 2e-4f * aScale);
            }
        }
}

// dfsph: one whole step's solves (divergence, viscosity both ways — one pass and sub-cycled
// with stored weights — gravity, density) on the periodic box give every real particle the
// velocity, density and pressure sums of the middle copy of the tiled box. The solves iterate,
// and every pass carries the tiled box's free ends one h further in: the tiling is 2 K + 1
// copies deep, further than all passes reach, and both solves run a fixed number of
// iterations (bounds of 0), so that the ends' different averages cannot change the count.
TEST(PeriodicGhosts, DfsphSolvesMatchAnExplicitlyTiledBox) {
    constexpr int K = 24;
    for (float nu : {1e-3f, 1.f})
        for (int nz : {4, 3}) {
            const float L = float(nz) * kS;
            const Particles base = jittered(6, 5, nz, 11u + unsigned(nz));
            const std::size_t n = base.size();
            const WallBox box = openTank(6.f * kS, 8.f * kS);
            SolverParams sp = params("dfsph", nu);
            sp.maxDensityError = 0.f;
            sp.maxDivergenceError = 0.f;
            sp.maxIterations = 3;
            DfsphSolver dP(sp), dT(sp);
            Particles p = base;
            std::vector<std::uint32_t> src;
            appendPeriodicGhosts(p, 2, 0.f, L, kH, src);
            dP.setGhosts(n, &src);
            Particles t = tiled(base, L, K);
            NeighborSearch nsP, nsT;
            nsP.build(p, kH);
            nsT.build(t, kH);
            const double dt = 1e-3;
            DfsphSolveStats sP[2], sT[2];
            StageTimes ms;
            auto run = [&](DfsphSolver& d, Particles& q, const NeighborSearch& ns, DfsphSolveStats* st) {
                ns.dispatch([&](const auto& grid) {
                    if constexpr (std::is_same_v<std::decay_t<decltype(grid)>, CountingSortGrid>) {
                        d.prepare(q, grid, nullptr, box, ms);
                        st[0] = d.solveDivergence(dt, 3.0, ms);
                        d.addNonPressure(dt, ms);
                        st[1] = d.solveDensity(dt, 3.0, ms);
                        d.finish(q);
                    }
                });
            };
            run(dP, p, nsP, sP);
            run(dT, t, nsT, sT);
            SCOPED_TRACE("nu " + std::to_string(nu) + " nz " + std::to_string(nz));
            EXPECT_EQ(sP[0].iterations, 3);
            EXPECT_EQ(sP[1].iterations, 3);
            EXPECT_EQ(sT[1].iterations, 3);
            const std::size_t m = std::size_t(K) * n;  // the middle copy: m .. m + n - 1
            const float vScale = std::max({maxAbs(t.vx, m, m + n), maxAbs(t.vy, m, m + n), maxAbs(t.vz, m, m + n)});
            const float kScale = maxAbs(t.kappa, m, m + n), kvScale = maxAbs(t.kappaV, m, m + n);
            ASSERT_GT(kScale, 0.f);  // both solves pushed
            ASSERT_GT(kvScale, 0.f);
            for (std::size_t i = 0; i < n; ++i) {
                SCOPED_TRACE("particle " + std::to_string(i));
                EXPECT_NEAR(p.vx[i], t.vx[m + i], 1e-4f * vScale);
                EXPECT_NEAR(p.vy[i], t.vy[m + i], 1e-4f * vScale);
                EXPECT_NEAR(p.vz[i], t.vz[m + i], 1e-4f * vScale);
                EXPECT_NEAR(p.density[i], t.density[m + i], 2e-5f * 1000.f);
                EXPECT_NEAR(p.kappa[i], t.kappa[m + i], 1e-3f * kScale);
                EXPECT_NEAR(p.kappaV[i], t.kappaV[m + i], 1e-3f * kvScale);
            }
            // the real particles' fastest speed (a ghost's is not the step's)
            EXPECT_NEAR(dP.maxSpeed(), float(std::sqrt([&] {
                            double v2 = 0;
                            for (std::size_t i = m; i < m + n; ++i)
                                v2 = std::max(v2, double(t.vx[i]) * t.vx[i] + double(t.vy[i]) * t.vy[i] +
                                                      double(t.vz[i]) * t.vz[i]);
                            return v2;
                        }())),
                        1e-4f * vScale);
        }
}

// The whole step: a collapsing column periodic along z, four particles deep, is invariant under
// a shift by one spacing along z, so the particles of one (x, y) column of the start lattice keep
// one x and y (to float rounding) while it collapses, and every particle stays in the period.
TEST(PeriodicSimulation, ACollapsingSlabKeepsItsTranslationSymmetry) {
    for (const char* method : {"dfsph", "wcsph"}) {
        Scene sc;
        sc.fluid.method = method;
        sc.fluid.particleRadius = 0.5 * kS;
        sc.fluid.viscosity = 1e-5;
        sc.box.enabled = true;
        sc.box.max[0] = 0.6;
        sc.box.max[1] = 0.3;
        // At spacing 0.99 s no pair of the start lattice lies exactly h apart: on the rest
        // lattice a pair 2 s apart along z is in or out of the support by its coordinates'
        // rounding, which changes a neighbour count by one from column to column (and dfsph's
        // free-surface test with it), an asymmetry of the lattice, not of the method.
        const double sp = 0.99 * kS;
        sc.box.max[2] = 4 * sp;
        SimulationConfig cfg = resolveConfig(sc, nullptr);
        cfg.periodicAxis = 2;
        cfg.periodicMin = 0.f;
        cfg.periodicMax = float(4 * sp);
        cfg.reorderEvery = 4;  // the reorder, then the ghosts, several times
        Simulation sim(cfg, nullptr);
        BlockSpec b;
        b.max[0] = 3 * sp;
        b.max[1] = 6 * sp;
        b.max[2] = 4 * sp;
        b.spacing = sp;
        const std::size_t n = sim.addBlock(b);
        ASSERT_EQ(n % 4, 0u);
        for (int f = 0; f < 6; ++f) sim.advance(0.01);
        const Particles& p = sim.particles();
        ASSERT_EQ(p.size(), n);  // no ghost left behind, none lost
        // group by id: ids run x fastest, then z, then y (addBlock), so the 4 particles of one
        // (x, y) column are id = i + nx (k + 4 j), k = 0..3
        const int nx = 3;
        std::vector<std::size_t> at(n);
        for (std::size_t q = 0; q < n; ++q) at[p.id[q]] = q;
        double spread = 0.0, moved = 0.0;
        for (std::size_t id = 0; id < n; ++id) {
            const std::size_t i = std::size_t(id % std::size_t(nx)), j = id / std::size_t(4 * nx);
            const std::size_t first = at[i + std::size_t(nx) * (4 * j)];
            const std::size_t q = at[id];
            spread = std::max(spread, double(std::hypot(p.x[q] - p.x[first], p.y[q] - p.y[first])));
            moved = std::max(moved, double(p.x[q]) - (double(i) + 0.5) * sp);
            EXPECT_GE(p.z[q], 0.f);
            EXPECT_LT(p.z[q], cfg.periodicMax);
        }
        EXPECT_GT(moved, 0.25 * kS) << method << ": the column collapses";
        EXPECT_LT(spread, 1e-3 * kS) << method;
        EXPECT_EQ(sim.counters().nanParticles, 0u);
    }
}

TEST(PeriodicSimulation, RefusesAPeriodShorterThanTheSupportAndThePapersLists) {
    Scene sc;
    sc.fluid.method = "wcsph";
    sc.fluid.particleRadius = 0.5 * kS;
    sc.box.enabled = true;
    SimulationConfig cfg = resolveConfig(sc, nullptr);
    cfg.periodicAxis = 2;
    cfg.periodicMax = 0.9f * kH;
    try {
        Simulation sim(cfg, nullptr);
        ADD_FAILURE() << "no throw for a period under h";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("at least the kernel support"), std::string::npos) << e.what();
    }
    cfg.periodicMax = 4.f * kS;
    cfg.neighbors = NeighborSearch::Kind::PaperLists;
    EXPECT_THROW(Simulation(cfg, nullptr), InputError);
}
