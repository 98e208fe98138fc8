// Tests of the DFSPH method (Dfsph.h): the boundary map Φ(d) against a brute-force lattice
// sum, the constant-density and divergence-free solves converging, a column at rest that stays
// at rest with ρ0 g depth pressure, water held above a heightfield by the density map, the
// iteration cap's note, and the inputs it refuses.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>
#include <string>

#include "gisfluid/core/Dfsph.h"
#include "gisfluid/core/Error.h"
#include "gisfluid/core/Kernels.h"
#include "gisfluid/core/NeighborGrid.h"
#include "gisfluid/core/Particles.h"
#include "gisfluid/core/Timer.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/SyntheticTerrain.h"

using namespace gisfluid;

namespace {

/// A tank scene (box from the origin to (lx, ly, lz)) with dfsph at particle radius r.
Scene tank(double r, double lx, double ly, double lz) {
    Scene sc;
    sc.fluid.method = "dfsph";
    sc.fluid.particleRadius = r;
    sc.box.enabled = true;
    sc.box.max[0] = lx;
    sc.box.max[1] = ly;
    sc.box.max[2] = lz;
    return sc;
}

BlockSpec block(double lx, double ly, double lz, double spacing = -1.0) {
    BlockSpec b;
    b.max[0] = lx;
    b.max[1] = ly;
    b.max[2] = lz;
    b.spacing = spacing;
    return b;
}

double maxSpeed(const Particles& p) {
    double v = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
        v = std::max(v, double(std::sqrt(p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i])));
    return v;
}

}  // namespace

TEST(HalfSpaceDensity, CompletesTheLatticeNextToAWall) {
    // A particle of the rest lattice half a spacing from a wall: its fluid neighbours (the
    // lattice layers above, brute force) plus Φ(s/2) must read 1, as in the interior.
    const float s = 0.1f, h = 2.f * s;
    const HalfSpaceDensity phi(h, s);
    const CubicSplineKernel W(h);
    double full = 0, half = 0;
    for (int i = -3; i <= 3; ++i)
        for (int j = -3; j <= 3; ++j)
            for (int k = -3; k <= 3; ++k) {
                const double w = W.W(s * std::sqrt(float(i * i + j * j + k * k)));
                full += w;
                if (j >= 0) half += w;  // layers at or above the particle's own
            }
    const double V = 1.0 / full;  // the particle volume that gives the lattice rho_0
    EXPECT_NEAR(V * half + phi.value(0.5f * s), 1.0, 5e-3);
    // deeper in the fluid the wall's share vanishes; behind the wall it approaches 1
    EXPECT_EQ(phi.value(h), 0.f);
    EXPECT_GT(phi.value(-h), 0.9f);
    // monotone, and slope() is its derivative
    for (float d = -0.9f * h; d < 0.9f * h; d += 0.05f * h) {
        EXPECT_GE(phi.value(d), phi.value(d + 0.01f * h)) << d;
        const float e = 1e-3f * h;
        const float numeric = (phi.value(d + e) - phi.value(d - e)) / (2.f * e);
        EXPECT_NEAR(phi.slope(d), numeric, 0.02f * std::abs(numeric) + 1e-3f / h) << d;
    }
}

TEST(HalfSpaceDensity, ATankFloorOnTheGroundCountsOnceAndAWallBesideItStillCounts) {
    // A tank whose floor lies on flat ground (the pool of the depth-raster test): the floor
    // and the ground are one boundary. Their union product 1 - (1 - Φ)² counted it twice
    // (ρ̂ 13 % over at the first layer, and the pool never settled).
    const float s = 0.5f, h = 2.f * s;
    const HalfSpaceDensity phi(h, s);
    SyntheticTerrain st;
    st.type = "flat";
    st.sizeX = st.sizeZ = 20.0;
    st.spacing = 2.0;
    st.elevation = 5.0;
    const Heightfield ground = makeSyntheticTerrain(st);
    WallBox box;
    box.enabled = true;
    box.min[0] = 3.f; box.min[1] = 5.f; box.min[2] = 3.f;
    box.max[0] = 11.f; box.max[1] = 9.f; box.max[2] = 11.f;
    float share = 0, gx = 0, gy = 0, gz = 0;
    // first layer, mid-tank: the floor's Φ(s/2) alone, its gradient straight down
    phi.shareAt(&ground, box, 7.f, 5.f + 0.5f * s, 7.f, share, gx, gy, gz);
    EXPECT_NEAR(share, phi.value(0.5f * s), 1e-6f);
    EXPECT_NEAR(gy, phi.slope(0.5f * s), 1e-5f);
    EXPECT_EQ(gx, 0.f);
    EXPECT_EQ(gz, 0.f);
    // the same with the ground below the tank's floor, or the floor below the ground: the
    // nearer floor counts, once
    box.min[1] = 4.5f;  // the ground at 5 is the nearer floor
    phi.shareAt(&ground, box, 7.f, 5.f + 0.5f * s, 7.f, share, gx, gy, gz);
    EXPECT_NEAR(share, phi.value(0.5f * s), 1e-6f);
    box.min[1] = 5.2f;  // the tank's floor at 5.2 is
    phi.shareAt(&ground, box, 7.f, 5.2f + 0.5f * s, 7.f, share, gx, gy, gz);
    EXPECT_NEAR(share, phi.value(0.5f * s), 1e-6f);
    // a side wall is a different half-space: in the corner with the floor both count, 1 - Π
    box.min[1] = 5.f;
    phi.shareAt(&ground, box, 3.f + 0.5f * s, 5.f + 0.5f * s, 7.f, share, gx, gy, gz);
    const float f = phi.value(0.5f * s);
    EXPECT_NEAR(share, 1.f - (1.f - f) * (1.f - f), 1e-6f);
    EXPECT_LT(gx, 0.f);  // into the wall
    EXPECT_LT(gy, 0.f);  // into the floor
}

TEST(Dfsph, RestLatticeInATankReadsRestDensityAtWallsEdgesAndCorners) {
    // With the boundary map a resting block fills the tank at rho_0 everywhere: no wall
    // squeezes its first layer off (the solve then starts from rest, not from a jump).
    const double r = 0.005, L = 0.1;
    Scene sc = tank(r, L, 2 * L, L);
    sc.fluid.gravity = 0.0;
    sc.fluid.viscosity = 0.0;
    SimulationConfig cfg = resolveConfig(sc, nullptr);
    Simulation sim(cfg, nullptr);
    sim.addBlock(block(L, L, L));
    sim.step(1e-3);
    // A density error e at a wall is removed within the step, at a speed e 2r / dt: the
    // continuum half-space integral (4 % high at a face) would give 0.4 m/s here.
    EXPECT_LT(maxSpeed(sim.particles()), 0.05);
    EXPECT_LE(sim.counters().densityErrorMax, cfg.solver.maxDensityError);
}

TEST(Dfsph, NeighbourListsHoldExactlyThePairsWithinTheSupport) {
    // prepare() writes each slot's pairs once for the solves: against brute force over all
    // pairs of a jittered cloud, every pair within h (self excluded) must be there once, with
    // the cubic spline's gradient, and nothing else (the padding is skipped by the accessor).
    // On the dense grid, and on the hashed one (the same cloud and a particle 100 m away: its
    // unpruned buckets are walked in packed lane blocks), with the same densities.
    const float h = 0.04f;
    std::vector<float> densities[2];
    for (int hashedGrid = 0; hashedGrid < 2; ++hashedGrid) {
        Particles p;
        std::uint32_t seed = 12345u;
        auto rnd = [&]() {
            seed = seed * 1664525u + 1013904223u;
            return float(seed >> 8) / float(1u << 24);
        };
        for (int i = 0; i < 10; ++i)
            for (int j = 0; j < 10; ++j)
                for (int k = 0; k < 10; ++k) {
                    const std::size_t n = p.size();
                    p.resize(n + 1);
                    p.x[n] = 0.02f * float(i) + 0.012f * rnd();
                    p.y[n] = 0.02f * float(j) + 0.012f * rnd();
                    p.z[n] = 0.02f * float(k) + 0.012f * rnd();
                }
        if (hashedGrid) {
            const std::size_t n = p.size();
            p.resize(n + 1);
            p.x[n] = 100.f, p.y[n] = 0.f, p.z[n] = 100.f;
        }
        const std::size_t n = p.size();
        CountingSortGrid grid;
        grid.build(p.x.data(), p.y.data(), p.z.data(), n, h);
        ASSERT_EQ(grid.geometry().hashed, hashedGrid == 1);
        SolverParams sp;
        sp.supportRadius = h;
        sp.particleMass = 1000.f * 0.02f * 0.02f * 0.02f;
        DfsphSolver solver(sp);
        StageTimes ms;
        solver.prepare(p, grid, nullptr, WallBox{}, ms);
        const CubicSplineKernel W(h);
        std::size_t pairs = 0;
        for (std::uint32_t s = 0; s < n; ++s) {
            const std::uint32_t i = grid.particleOf(s);
            std::vector<int> seen(n, 0);
            solver.forEachPairOf(s, [&](std::uint32_t js, float gx, float gy, float gz) {
                const std::uint32_t j = grid.particleOf(js);
                ++seen[j];
                const float dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
                const float rr = std::sqrt(dx * dx + dy * dy + dz * dz), g = W.gradFactor(rr);
                const float tol = 1e-4f * std::fabs(W.gradFactor(0.5f * h)) * h;
                EXPECT_NEAR(gx, g * dx, tol);
                EXPECT_NEAR(gy, g * dy, tol);
                EXPECT_NEAR(gz, g * dz, tol);
            });
            for (std::uint32_t j = 0; j < n; ++j) {
                const float dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
                const float r2 = dx * dx + dy * dy + dz * dz;
                const bool pair = j != i && r2 < h * h && W.gradFactor(std::sqrt(r2)) != 0.f;
                ASSERT_EQ(seen[j], pair ? 1 : 0) << "slot " << s << " particle " << i << " neighbour " << j;
                pairs += pair ? 1 : 0;
            }
        }
        EXPECT_GT(pairs, 20 * 1000u);  // a real neighbourhood, not an empty list
        solver.finish(p);
        densities[hashedGrid].assign(p.density.begin(), p.density.begin() + 1000);
    }
    for (std::size_t i = 0; i < 1000; ++i)
        EXPECT_NEAR(densities[1][i], densities[0][i], 1e-5f * densities[0][i]) << i;
}

TEST(Dfsph, CompressedBlockIsRelaxedToRestDensityInOneStep) {
    // A free block at 98 % of the rest spacing (6 % too dense): the constant-density solve must
    // bring the predicted density to within its bound, and the positions it moves to must
    // really be at rest density (the prediction is first order; it must still hold).
    const double r = 0.005, L = 0.08;
    // (gravity on: the block falls freely, which leaves its density alone, and sets the
    // rate limit's speed, sqrt(2 g 0.08 m) = 1.25 m/s, above what this correction needs)
    Scene sc;
    sc.fluid.method = "dfsph";
    sc.fluid.particleRadius = r;
    sc.fluid.viscosity = 0.0;
    sc.fluid.maxDensityErrorPercent = 0.01;
    sc.fluid.maxIterations = 200;
    SimulationConfig cfg = resolveConfig(sc, nullptr);
    cfg.maxDt = 1e-3;
    Simulation sim(cfg, nullptr);
    sim.addBlock(block(L, L, L, 0.98 * 2 * r));
    sim.step(1e-3);
    const SimulationCounters& c = sim.counters();
    EXPECT_LE(c.densityErrorMax, 1e-4);
    EXPECT_EQ(c.iterationCaps, 0u);
    EXPECT_GE(c.densityIterations, 2u);
    // measure the density where the particles went: one more step without time
    sim.step(1e-9);
    const Particles& p = sim.particles();
    double over = 0;
    for (std::size_t i = 0; i < p.size(); ++i) over += std::max(0.f, p.density[i] / 1000.f - 1.f);
    EXPECT_LT(over / double(p.size()), 2e-3) << "average compression after the relaxing step";
}

TEST(Dfsph, ColumnAtRestStaysAtRestWithHydrostaticPressure) {
    // 10 layers of water in a tank settle within half a second: slow, incompressible to the
    // solver's bound, nothing through the walls, and the bottom's pressure near rho_0 g H.
    const double r = 0.005, L = 0.05, H = 0.1;
    Scene sc = tank(r, L, 2 * H, L);
    sc.fluid.viscosity = 0.01;
    SimulationConfig cfg = resolveConfig(sc, nullptr);
    Simulation sim(cfg, nullptr);
    const std::size_t n = sim.addBlock(block(L, H, L));
    for (int f = 0; f < 20; ++f) sim.advance(0.025);
    const SimulationCounters& c = sim.counters();
    const Particles& p = sim.particles();
    EXPECT_EQ(p.size(), n);
    EXPECT_EQ(c.belowTerrain, 0u);
    EXPECT_EQ(c.nanParticles, 0u);
    EXPECT_EQ(c.iterationCaps, 0u);
    EXPECT_LE(c.densityErrorSum / double(c.steps), 1e-3) << "average density error over the steps";
    EXPECT_LT(maxSpeed(p), 0.1 * std::sqrt(9.81 * H)) << "still sloshing";
    // steps far longer than the weakly compressible ones (c = 30 m/s: 0.4 * 2r / c = 0.13 ms)
    EXPECT_LT(double(c.steps), 0.5 / 0.5e-3);
    // pressure at mid-depth (away from the free surface's unpressured layer and the floor)
    double sum = 0;
    int k = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
        if (std::abs(p.y[i] - 0.5 * H) < 2 * r) {
            sum += p.pressure[i];
            ++k;
        }
    ASSERT_GT(k, 0);
    const double ref = 1000.0 * 9.81 * 0.5 * H;
    EXPECT_NEAR(sum / k, ref, 0.35 * ref);
}

TEST(Dfsph, HeightfieldHoldsWaterThroughItsDensityMap) {
    // A block dropped on a flat DEM comes to rest on it: nothing below the surface, the bottom
    // layer about one radius above the ground (where the map completes its density).
    SyntheticTerrain spec;
    spec.type = "flat";
    spec.sizeX = spec.sizeZ = 2.0;
    spec.spacing = 0.1;
    spec.elevation = 5.0;
    auto terrain = std::make_shared<const Heightfield>(makeSyntheticTerrain(spec));
    Scene sc;
    sc.fluid.method = "dfsph";
    sc.fluid.particleRadius = 0.01;
    sc.fluid.viscosity = 0.01;
    SimulationConfig cfg = resolveConfig(sc, terrain.get());
    Simulation sim(cfg, terrain);
    BlockSpec b;
    b.min[0] = 0.9;
    b.min[1] = 5.02;
    b.min[2] = 0.9;
    b.max[0] = 1.1;
    b.max[1] = 5.1;
    b.max[2] = 1.1;
    const std::size_t n = sim.addBlock(b);
    for (int f = 0; f < 30; ++f) sim.advance(1.0 / 30);
    const Particles& p = sim.particles();
    EXPECT_EQ(p.size(), n);
    EXPECT_EQ(sim.counters().belowTerrain, 0u);
    double lowest = 1e9;
    for (std::size_t i = 0; i < p.size(); ++i) lowest = std::min(lowest, double(p.y[i]));
    EXPECT_GT(lowest, 5.0 + 0.25 * 0.01) << "the map keeps water off the ground";
    EXPECT_LT(lowest, 5.0 + 2.0 * 0.01);
}

TEST(Dfsph, IterationCapIsCountedAndNotedOnce) {
    const double r = 0.005, L = 0.06;
    Scene sc;
    sc.fluid.method = "dfsph";
    sc.fluid.particleRadius = r;
    sc.fluid.maxIterations = 1;
    SimulationConfig cfg = resolveConfig(sc, nullptr);
    Simulation sim(cfg, nullptr);
    sim.addBlock(block(L, L, L, 0.95 * 2 * r));
    sim.step(1e-3);
    sim.step(1e-3);
    EXPECT_GT(sim.counters().iterationCaps, 0u);
    EXPECT_GT(sim.counters().densityErrorMax, sim.config().solver.maxDensityError);
    const auto notes = sim.takeNotes();
    int capNotes = 0;
    for (const auto& note : notes) capNotes += note.find("fluid.max_iterations = 1") != std::string::npos;
    EXPECT_EQ(capNotes, 1);
}

TEST(Dfsph, ViscousWaterAtRestGainsNoEnergy) {
    // No gravity, a viscous block at rest in a tank at long steps: the viscosity is sub-cycled
    // at its own stable step, so nothing may start to move (an explicit viscosity run at the
    // DFSPH step blows this block up to metres per second).
    const double r = 0.005, L = 0.1;
    Scene sc = tank(r, L, 2 * L, L);
    sc.fluid.gravity = 0.0;
    sc.fluid.viscosity = 0.01;
    SimulationConfig cfg = resolveConfig(sc, nullptr);
    cfg.maxDt = 5e-3;
    Simulation sim(cfg, nullptr);
    sim.addBlock(block(L, L, L));
    for (int f = 0; f < 10; ++f) sim.advance(0.02);
    EXPECT_LT(maxSpeed(sim.particles()), 5e-3);
}

TEST(Dfsph, RefusesThePaperNeighbourLists) {
    Scene sc;
    sc.fluid.method = "dfsph";
    sc.fluid.particleRadius = 0.01;
    sc.neighbors.method = "paper";
    const SimulationConfig cfg = resolveConfig(sc, nullptr);
    try {
        Simulation sim(cfg, nullptr);
        FAIL() << "expected an InputError";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("neighbors.method"), std::string::npos) << e.what();
    }
}
