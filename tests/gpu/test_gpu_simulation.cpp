// Whole wcsph and dfsph steps on the GPU (GpuSimulation) against the CPU's Simulation on the same
// scene: a hydrostatic column settling in a tank, a small dam break, water dropped on hills. The two runs are not the same
// bits (sums in another order, float on both), so they drift apart; what must agree is the
// physics: the bottom pressure after settling, the front's position over time, the particle
// count, nothing under the floor, nothing non-finite.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/Scene.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/gpu/GpuSimulation.h"

using namespace gisfluid;
using namespace gisfluid::gpu;

namespace {

/// A tank [0, bx] x [0, 1] x [0, bz] holding a block [0, wx] x [0, wy] x [0, bz] of water.
Scene tankScene(double r, double bx, double bz, double wx, double wy, double viscosity,
                const char* method = "wcsph") {
    Scene sc;
    sc.fluid.particleRadius = r;
    sc.fluid.method = method;
    sc.fluid.viscosity = viscosity;
    sc.terrain.bedFriction = "none";  // a free-slip floor (the dam break sets the law of the wall)
    sc.box.enabled = true;
    sc.box.min[0] = sc.box.min[1] = sc.box.min[2] = 0.0;
    sc.box.max[0] = bx;
    sc.box.max[1] = 1.0;
    sc.box.max[2] = bz;
    BlockSpec b;
    b.max[0] = wx;
    b.max[1] = wy;
    b.max[2] = bz;
    sc.blocks.push_back(b);
    return sc;
}

bool allFinite(const Particles& p) {
    for (std::size_t i = 0; i < p.size(); ++i)
        if (!std::isfinite(p.x[i] + p.y[i] + p.z[i] + p.vx[i] + p.vy[i] + p.vz[i])) return false;
    return true;
}

std::size_t outsideTank(const Particles& p, const WallBox& box) {
    std::size_t out = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
        out += (p.y[i] < box.min[1] || p.x[i] < box.min[0] || p.x[i] > box.max[0] || p.z[i] < box.min[2] ||
                p.z[i] > box.max[2]) ? 1 : 0;
    return out;
}

/// The mean pressure of the particles within one spacing of the floor.
double bottomPressure(const Particles& p, const std::vector<float>& pressure, float spacing) {
    double sum = 0.0;
    std::size_t k = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
        if (p.y[i] < spacing) {
            sum += pressure[i];
            ++k;
        }
    return k ? sum / double(k) : 0.0;
}

/// The mean pressure of the particles within band of height y.
double meanPressureNear(const Particles& p, const std::vector<float>& pressure, double y, double band) {
    double sum = 0.0;
    std::size_t k = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
        if (std::fabs(p.y[i] - y) < band) {
            sum += pressure[i];
            ++k;
        }
    return k ? sum / double(k) : 0.0;
}

/// The front: the 99th percentile of x (one splashed particle does not move it).
double front(const Particles& p) {
    std::vector<float> x(p.x.begin(), p.x.begin() + std::ptrdiff_t(p.size()));
    std::sort(x.begin(), x.end());
    return x[std::size_t(0.99 * double(x.size() - 1))];
}

/// The scene's first block on both devices, advanced frame by frame side by side.
struct BothDevices {
    BothDevices(const Scene& sc, std::shared_ptr<const Heightfield> terrain = nullptr)
        : cfg(resolveConfig(sc, terrain.get())), cpu(cfg, terrain), gpu(ctx, cfg, terrain),
          n(cpu.addBlock(sc.blocks[0])), gpuAdded(gpu.addBlock(sc.blocks[0])) {}
    void advance(int frames) {
        for (int f = 0; f < frames; ++f) {
            cpu.advance(1.0 / 30.0);
            gpu.advance(1.0 / 30.0);
        }
    }
    SimulationConfig cfg;
    Simulation cpu;
    ComputeContext ctx;
    GpuSimulation gpu;
    std::size_t n, gpuAdded;
};

}  // namespace

TEST(GpuSimulation, AHydrostaticColumnSettlesToTheCpusBottomPressure) {
    // 10 x 10 x 10 particles (r = 2 cm) in a 0.4 m wide tank, 0.4 m deep, 0.8 s with viscosity
    // to damp the start-up waves: rho_0 g H at the floor, H the settled depth.
    BothDevices run(tankScene(0.02, 0.4, 0.4, 0.4, 0.4, 0.02));
    const std::size_t n = run.n;
    ASSERT_EQ(run.gpuAdded, n);
    ASSERT_EQ(n, 10u * 10u * 10u);
    run.advance(24);
    const Particles& pc = run.cpu.particles();
    const double pCpu = bottomPressure(pc, pc.pressure, 2.f * run.cfg.particleRadius);
    const std::vector<float> pressure = run.gpu.pressures();
    const Particles& pg = run.gpu.particles();
    const double pGpu = bottomPressure(pg, pressure, 2.f * run.cfg.particleRadius);
    // the analytic value at the bottom layer's centre (r over the floor), for the band
    const double rhoGH = run.cfg.solver.restDensity * run.cfg.solver.gravity * (0.4 - run.cfg.particleRadius);
    const double cpuError = std::fabs(pCpu - rhoGH) / rhoGH;
    std::printf("bottom pressure: cpu %.1f Pa, gpu %.1f Pa, rho g H %.1f Pa (cpu off by %.1f %%); %llu cpu "
                "steps, %llu gpu steps\n",
                pCpu, pGpu, rhoGH, 100.0 * cpuError, (unsigned long long)run.cpu.counters().steps,
                (unsigned long long)run.gpu.counters().steps);
    EXPECT_GT(pCpu, 0.5 * rhoGH);  // the column stands on the floor: there is a pressure to compare
    EXPECT_LT(std::fabs(pGpu - rhoGH) / rhoGH, cpuError + 0.03);
    EXPECT_NEAR(pGpu, pCpu, 0.03 * pCpu);
    EXPECT_EQ(pg.size(), n);
    EXPECT_TRUE(allFinite(pg));
    EXPECT_EQ(outsideTank(pg, run.cfg.box), 0u);
    EXPECT_NEAR(run.gpu.time(), run.cpu.time(), 1e-9);
}

TEST(GpuSimulation, ADamBreakFrontRunsAsTheCpusAndKeepsEveryParticle) {
    // restingPoolScene's dam break (test_simulation.cpp), narrower: 10 x 12 x 5 particles
    // (r = 2 cm) released in a 1 m long tank; the front at 0.1, 0.2 and 0.3 s. The floor's law
    // of the wall, as the validation's dam break (a box's default bed).
    Scene sc = tankScene(0.02, 1.0, 0.2, 0.4, 0.48, 0.05);
    sc.terrain.bedFriction = "log_law";
    BothDevices run(sc);
    ASSERT_TRUE(run.cfg.contact.bed.enabled);
    const std::size_t n = run.n;
    ASSERT_EQ(run.gpuAdded, n);
    ASSERT_EQ(n, 10u * 12u * 5u);
    for (int k = 1; k <= 3; ++k) {
        run.advance(3);
        const double fc = front(run.cpu.particles()), fg = front(run.gpu.particles());
        std::printf("t %.2f s: front cpu %.4f m, gpu %.4f m\n", run.cpu.time(), fc, fg);
        EXPECT_NEAR(fg, fc, 0.04 * fc) << "t " << run.cpu.time();
        const Particles& pg = run.gpu.particles();
        EXPECT_EQ(pg.size(), n);
        EXPECT_TRUE(allFinite(pg));
        EXPECT_EQ(outsideTank(pg, run.cfg.box), 0u);
    }
    EXPECT_GT(front(run.cpu.particles()), 0.55);  // the column collapsed: the front moved
}

namespace {

/// A block dropped onto a hilly 1 m x 1 m heightfield inside a tank: the terrain's rebound and
/// guard (and for dfsph its density map) on the GPU, checked against the terrain itself after
/// every frame, and the mean height it came to rest at against the CPU's.
void pourOnHills(const char* method) {
    const int cols = 21, rows = 21;
    std::vector<float> hts(cols * rows);
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) hts[r * cols + c] = 0.1f + 0.06f * std::sin(0.6f * c) * std::cos(0.45f * r);
    auto hf = std::make_shared<const Heightfield>(cols, rows, 0.05f, 0.05f, hts);
    Scene sc = tankScene(0.02, 1.0, 1.0, 0.4, 0.2, 0.05, method);
    sc.box.max[1] = 2.0;
    sc.blocks[0].min[0] = sc.blocks[0].min[2] = 0.3;
    sc.blocks[0].max[0] = sc.blocks[0].max[2] = 0.7;
    sc.blocks[0].min[1] = 0.3;
    sc.blocks[0].max[1] = 0.5;
    BothDevices run(sc, hf);
    const std::size_t n = run.n;
    ASSERT_EQ(run.gpuAdded, n);
    ASSERT_EQ(n, 10u * 5u * 10u);
    const TerrainContact tc(run.cfg.contact);
    for (int f = 0; f < 9; ++f) {  // 0.3 s: the block lands (it falls 0.2-0.4 m) and spreads
        run.advance(1);
        const Particles& pg = run.gpu.particles();
        ASSERT_EQ(pg.size(), n);
        ASSERT_TRUE(allFinite(pg)) << "frame " << f;
        ASSERT_EQ(tc.countBelow(hf.get(), run.cfg.box, pg), 0u) << "frame " << f;
    }
    double yc = 0.0, yg = 0.0;
    const Particles &pc = run.cpu.particles(), &pg = run.gpu.particles();  // one read-back
    for (std::size_t i = 0; i < n; ++i) {
        yc += pc.y[i];
        yg += pg.y[i];
    }
    yc /= double(n);
    yg /= double(n);
    std::printf("%s: mean height after 0.3 s: cpu %.4f m, gpu %.4f m; guard corrections cpu %llu, gpu %llu\n", method, yc, yg,
                (unsigned long long)run.cpu.counters().guardCorrections,
                (unsigned long long)run.gpu.counters().guardCorrections);
    EXPECT_LT(yc, 0.3);  // it landed: the terrain held it, not the start height
    EXPECT_NEAR(yg, yc, 0.02 * yc);
}

}  // namespace

TEST(GpuSimulation, WaterPouredOnHillsStaysAboveThemAsOnTheCpu) { pourOnHills("wcsph"); }

TEST(GpuSimulation, DfsphWaterPouredOnHillsStaysAboveThemAsOnTheCpu) { pourOnHills("dfsph"); }

TEST(GpuSimulation, RefusesWhatIsNotOnTheGpuByName) {
    Scene sc = tankScene(0.025, 0.4, 0.4, 0.4, 0.3, 0.0, "paper");
    ComputeContext ctx;
    try {
        GpuSimulation g(ctx, resolveConfig(sc, nullptr), nullptr);
        FAIL() << "paper accepted";
    } catch (const GpuError& e) {
        EXPECT_NE(std::string(e.what()).find("'paper'"), std::string::npos) << e.what();
    }
}

TEST(GpuSimulation, PressuresCanBeReadBetweenAnEmissionAndTheNextStep) {
    // A nozzle in an empty tank: each step's emission appends particles after the step's passes
    // sized their buffers; reading the pressures then must neither fail nor leave a GL error for
    // the next step to report (it did: "OpenGL error 0x0501 after the counting sort").
    for (const char* method : {"wcsph", "dfsph"}) {
        Scene sc = tankScene(0.02, 1.0, 1.0, 0.0, 0.0, 0.0, method);
        sc.blocks.clear();
        const SimulationConfig cfg = resolveConfig(sc, nullptr);
        ComputeContext ctx;
        GpuSimulation gpu(ctx, cfg, nullptr);
        gpu.host().addSourceLocal(0.5f, 0.5f, 0.002, 0.0, 10.0, std::numeric_limits<float>::quiet_NaN(), "", 0.0);
        int readsAfterEmission = 0;
        for (int s = 0; s < 600 && readsAfterEmission < 2; ++s) {
            const std::size_t before = gpu.size();
            ASSERT_NO_THROW(gpu.step(1.0 / 30.0)) << method << " step " << s;
            if (before == 0 || gpu.size() == before) continue;
            std::vector<float> p;
            ASSERT_NO_THROW(p = gpu.pressures()) << method << " step " << s;
            EXPECT_EQ(p.size(), gpu.size());
            ++readsAfterEmission;
        }
        EXPECT_EQ(readsAfterEmission, 2) << method;
        EXPECT_NO_THROW(gpu.step(1.0 / 30.0)) << method;
    }
}

// ---- dfsph (GpuDfsph): the same scenes, the same bounds

namespace {

/// The average iterations a step of each solve, and the average final density error.
struct SolveAverages {
    double density, divergence, error;
};
SolveAverages solveAverages(const SimulationCounters& c) {
    const double steps = c.steps > 0 ? double(c.steps) : 1.0;
    return {double(c.densityIterations) / steps, double(c.divergenceIterations) / steps, c.densityErrorSum / steps};
}

void printSolves(const char* what, const SimulationCounters& cpu, const SimulationCounters& gpu) {
    const SolveAverages a = solveAverages(cpu), b = solveAverages(gpu);
    std::printf("%s: steps cpu %llu, gpu %llu; density iterations/step cpu %.2f, gpu %.2f; divergence cpu %.2f, "
                "gpu %.2f; density error avg cpu %.3g, gpu %.3g; caps cpu %llu, gpu %llu\n",
                what, (unsigned long long)cpu.steps, (unsigned long long)gpu.steps, a.density, b.density, a.divergence,
                b.divergence, a.error, b.error, (unsigned long long)cpu.iterationCaps,
                (unsigned long long)gpu.iterationCaps);
}

/// The particles of a by id, in b's order (the CPU reorders its arrays into cell order).
std::vector<std::size_t> byId(const Particles& a, const Particles& b) {
    std::vector<std::size_t> at(a.size() + b.size(), 0), out(b.size());
    for (std::size_t i = 0; i < a.size(); ++i) at[a.id[i]] = i;
    for (std::size_t i = 0; i < b.size(); ++i) out[i] = at[b.id[i]];
    return out;
}

}  // namespace

namespace {

/// DfsphFirstStepsAreTheCpusSteps with the solves on the step's neighbour list (pairs) or
/// walking the grid's 27 cells (the list's cap at 0): the same pairs in the same order.
void dfsphFirstSteps(bool pairs) {
    // The first 5 steps of the 10 x 10 x 10 column from rest on both devices, step by step: the
    // same step lengths, the solves' iterations within one a step (their errors are sums in
    // another order), and every particle's velocity and pressure as the CPU's to 1e-3 of the
    // largest (measured on llvmpipe: 2.6e-6 m/s of 0.074 m/s after the first step, 1.4e-5 of
    // 0.30 after the fifth, the same iterations in each). Later the two drift apart as any two
    // summation orders do in a settling column (1e-3 m/s after 10 steps): the scenes below
    // compare statistics.
    BothDevices run(tankScene(0.02, 0.4, 0.4, 0.4, 0.4, 0.02, "dfsph"));
    if (!pairs) run.gpu.setDfsphPairCapBytes(0);
    ASSERT_EQ(run.gpuAdded, run.n);
    for (int step = 1; step <= 5; ++step) {
        const std::uint64_t itCpu = run.cpu.counters().densityIterations,
                            itGpu = run.gpu.counters().densityIterations,
                            divCpu = run.cpu.counters().divergenceIterations,
                            divGpu = run.gpu.counters().divergenceIterations;
        const double dtCpu = run.cpu.step(1.0 / 30.0), dtGpu = run.gpu.step(1.0 / 30.0);
        EXPECT_EQ(dtGpu, dtCpu) << "step " << step;
        const SimulationCounters &cc = run.cpu.counters(), &gc = run.gpu.counters();
        EXPECT_NEAR(double(gc.densityIterations - itGpu), double(cc.densityIterations - itCpu), 1.0) << "step " << step;
        EXPECT_NEAR(double(gc.divergenceIterations - divGpu), double(cc.divergenceIterations - divCpu), 1.0)
            << "step " << step;
        EXPECT_NEAR(gc.maxDensityRatio, cc.maxDensityRatio, 1e-5) << "step " << step;
        const Particles &pc = run.cpu.particles(), &pg = run.gpu.particles();
        ASSERT_EQ(pg.size(), pc.size());
        const std::vector<std::size_t> c = byId(pc, pg);
        const std::vector<float> pressure = run.gpu.pressures();
        double dvMax = 0.0, vMax = 0.0, dpMax = 0.0, pMax = 0.0;
        for (std::size_t i = 0; i < pg.size(); ++i) {
            const std::size_t j = c[i];
            dvMax = std::max(dvMax, double(std::hypot(pg.vx[i] - pc.vx[j], pg.vy[i] - pc.vy[j], pg.vz[i] - pc.vz[j])));
            vMax = std::max(vMax, double(std::hypot(pc.vx[j], pc.vy[j], pc.vz[j])));
            dpMax = std::max(dpMax, double(std::fabs(pressure[i] - pc.pressure[j])));
            pMax = std::max(pMax, double(pc.pressure[j]));
        }
        std::printf("step %d (%.3g s): largest speed %.4g m/s, velocity difference %.3g m/s; largest pressure %.1f "
                    "Pa, difference %.3g Pa\n", step, dtCpu, vMax, dvMax, pMax, dpMax);
        EXPECT_GT(vMax, 0.0);
        EXPECT_LT(dvMax, 1e-3 * vMax) << "step " << step;
        EXPECT_LT(dpMax, 1e-3 * pMax) << "step " << step;
    }
    EXPECT_EQ(run.gpu.dfsphUsedPairs(), pairs);
    printSolves(pairs ? "first 5 steps, neighbour list" : "first 5 steps, grid walks", run.cpu.counters(),
                run.gpu.counters());
}

}  // namespace

TEST(GpuSimulation, DfsphFirstStepsAreTheCpusSteps) { dfsphFirstSteps(true); }

// the walks the solves fall back to when the list would pass its cap
TEST(GpuSimulation, DfsphFirstStepsWalkingTheGridAreTheCpusSteps) { dfsphFirstSteps(false); }

TEST(GpuSimulation, DfsphHydrostaticColumnSettlesToTheCpusMidDepthPressure) {
    // The wcsph column's scene with dfsph: 1000 particles, 0.8 s. Compared at mid-depth, as
    // test_dfsph's column: the boundary pushes with the particle's own pressure once (Dfsph.h),
    // so the bottom layer reads far over rho_0 g H and says little about the column; half-way
    // down the pressure is the water's. DFSPH's pressure is the impulse of one step's solves,
    // which swings from step to step as the 10 layers settle: averaged over the frames of the
    // second 0.4 s.
    BothDevices run(tankScene(0.02, 0.4, 0.4, 0.4, 0.4, 0.02, "dfsph"));
    const std::size_t n = run.n;
    ASSERT_EQ(run.gpuAdded, n);
    const float r = run.cfg.particleRadius;
    const double H = 0.4;
    run.advance(12);
    double pCpu = 0.0, pGpu = 0.0, bCpu = 0.0, bGpu = 0.0;
    const int frames = 12;
    for (int f = 0; f < frames; ++f) {
        run.advance(1);
        const Particles& pc = run.cpu.particles();
        pCpu += meanPressureNear(pc, pc.pressure, 0.5 * H, 2.0 * r) / frames;
        bCpu += bottomPressure(pc, pc.pressure, 2.f * r) / frames;
        const std::vector<float> pressure = run.gpu.pressures();
        const Particles& pg = run.gpu.particles();
        pGpu += meanPressureNear(pg, pressure, 0.5 * H, 2.0 * r) / frames;
        bGpu += bottomPressure(pg, pressure, 2.f * r) / frames;
    }
    const Particles& pg = run.gpu.particles();
    const double ref = run.cfg.solver.restDensity * run.cfg.solver.gravity * 0.5 * H;
    const double cpuError = std::fabs(pCpu - ref) / ref;
    std::printf("dfsph mid-depth pressure over 0.4-0.8 s: cpu %.1f Pa, gpu %.1f Pa, rho g H / 2 %.1f Pa (cpu off "
                "by %.1f %%); bottom layer cpu %.1f Pa, gpu %.1f Pa\n", pCpu, pGpu, ref, 100.0 * cpuError, bCpu, bGpu);
    EXPECT_GT(pCpu, 0.5 * ref);  // the column stands: there is a pressure to compare
    EXPECT_LT(std::fabs(pGpu - ref) / ref, cpuError + 0.03);
    // the two runs drift apart step by step (DfsphFirstStepsAreTheCpusSteps), the GPU's
    // differently each run (its atomics' order): measured 0.6-10.4 % apart in 13 runs on
    // llvmpipe, the GPU always the nearer to rho_0 g H / 2 (the bound above)
    EXPECT_NEAR(pGpu, pCpu, 0.15 * pCpu);
    printSolves("dfsph column", run.cpu.counters(), run.gpu.counters());
    EXPECT_EQ(pg.size(), n);
    EXPECT_TRUE(allFinite(pg));
    EXPECT_EQ(outsideTank(pg, run.cfg.box), 0u);
    EXPECT_NEAR(run.gpu.time(), run.cpu.time(), 1e-9);
    // the solves' work and quality as the CPU's
    const SolveAverages a = solveAverages(run.cpu.counters()), b = solveAverages(run.gpu.counters());
    EXPECT_EQ(run.gpu.counters().iterationCaps, run.cpu.counters().iterationCaps);
    EXPECT_NEAR(b.density, a.density, 0.25 * a.density + 1.0);
    EXPECT_NEAR(b.divergence, a.divergence, 0.25 * a.divergence + 1.0);
    EXPECT_LE(b.error, run.cfg.solver.maxDensityError);
}

TEST(GpuSimulation, DfsphDamBreakFrontRunsAsTheCpusAndKeepsEveryParticle) {
    // The wcsph dam break's scene with dfsph: 600 particles, the front at 0.1, 0.2 and 0.3 s, the
    // floor's law of the wall.
    Scene sc = tankScene(0.02, 1.0, 0.2, 0.4, 0.48, 0.05, "dfsph");
    sc.terrain.bedFriction = "log_law";
    BothDevices run(sc);
    ASSERT_TRUE(run.cfg.contact.bed.enabled);
    const std::size_t n = run.n;
    ASSERT_EQ(run.gpuAdded, n);
    for (int k = 1; k <= 3; ++k) {
        run.advance(3);
        const double fc = front(run.cpu.particles()), fg = front(run.gpu.particles());
        std::printf("dfsph t %.2f s: front cpu %.4f m, gpu %.4f m\n", run.cpu.time(), fc, fg);
        EXPECT_NEAR(fg, fc, 0.04 * fc) << "t " << run.cpu.time();
        const Particles& pg = run.gpu.particles();
        EXPECT_EQ(pg.size(), n);
        EXPECT_TRUE(allFinite(pg));
        EXPECT_EQ(outsideTank(pg, run.cfg.box), 0u);
    }
    printSolves("dfsph dam break", run.cpu.counters(), run.gpu.counters());
    EXPECT_GT(front(run.cpu.particles()), 0.55);
    const SolveAverages a = solveAverages(run.cpu.counters()), b = solveAverages(run.gpu.counters());
    EXPECT_NEAR(b.density, a.density, 0.25 * a.density + 1.0);
}

namespace {

/// Of consecutive particles in the arrays' order, the share closer than h: how much of a pass's
/// walk over its own particles reads neighbouring memory.
double neighboursSideBySide(const Particles& p, float h) {
    std::size_t close = 0;
    for (std::size_t i = 1; i < p.size(); ++i)
        close += std::hypot(p.x[i] - p.x[i - 1], p.y[i] - p.y[i - 1], p.z[i] - p.z[i - 1]) < h ? 1 : 0;
    return double(close) / double(std::max<std::size_t>(1, p.size() - 1));
}

/// The dam break's block (of `method`) with its particles added in a shuffled order, as a long
/// flow leaves the order of emission.
struct ShuffledBlock {
    explicit ShuffledBlock(const char* method) : sc(tankScene(0.02, 1.0, 0.2, 0.4, 0.48, 0.05, method)),
                                                 cfg(resolveConfig(sc, nullptr)) {
        Simulation lattice(cfg, nullptr);
        lattice.addBlock(sc.blocks[0]);
        p = lattice.particles();
        p.shuffle(7);
    }
    Scene sc;
    SimulationConfig cfg;
    Particles p;
};

/// After 6 steps without it, a reorder moves every particle array together, bit for bit (found
/// by id: the arrays come back in particleBuffers()'s order, the id array among them), into
/// an order in which neighbours sit side by side.
void reorderMovesEveryArray(const char* method) {
    ShuffledBlock b(method);
    b.cfg.reorderEvery = 0;
    ComputeContext ctx;
    GpuSimulation gpu(ctx, b.cfg, nullptr);
    gpu.addParticles(b.p);
    for (int step = 0; step < 6; ++step) gpu.step(1.0 / 30.0);
    const float h = b.cfg.solver.supportRadius;
    const double before = neighboursSideBySide(gpu.particles(), h);
    const std::vector<std::uint32_t> idsBefore = gpu.particles().id;
    const std::vector<std::vector<std::uint32_t>> was = gpu.particleArrays();
    gpu.reorder();
    const std::vector<std::vector<std::uint32_t>> now = gpu.particleArrays();
    const Particles& p = gpu.particles();
    ASSERT_EQ(p.size(), b.p.size());
    ASSERT_EQ(now.size(), was.size());
    std::vector<std::size_t> at(p.size() + idsBefore.size());
    for (std::size_t i = 0; i < idsBefore.size(); ++i) at[idsBefore[i]] = i;
    std::size_t moved = 0, mismatched = 0;
    for (std::size_t k = 0; k < p.size(); ++k) {
        const std::size_t i = at[p.id[k]];
        moved += i != k ? 1 : 0;
        for (std::size_t a = 0; a < now.size(); ++a) mismatched += now[a][k] != was[a][i] ? 1 : 0;
    }
    const double after = neighboursSideBySide(p, h);
    std::printf("%s: %zu arrays of %zu particles, %zu moved, %zu values not their particle's; consecutive particles "
                "closer than h: %.3f before, %.3f after\n", method, now.size(), p.size(), moved, mismatched, before,
                after);
    EXPECT_EQ(now.size(), std::string(method) == "dfsph" ? 12u : 10u);  // x y z rho vx vy vz p wet id (2 kappas)
    EXPECT_EQ(mismatched, 0u);
    EXPECT_GT(moved, p.size() / 2);
    EXPECT_LT(before, 0.2);
    EXPECT_GT(after, 0.6);
    EXPECT_EQ(gpu.reorders(), 1u);
}

}  // namespace

TEST(GpuSimulation, AReorderMovesEveryParticleArrayTogetherIntoCellOrder) { reorderMovesEveryArray("wcsph"); }

// dfsph: its warm starts (the kappas of the last solves) are particle arrays too
TEST(GpuSimulation, DfsphAReorderMovesEveryParticleArrayTogetherIntoCellOrder) { reorderMovesEveryArray("dfsph"); }

TEST(GpuSimulation, TheReorderEveryFewStepsKeepsEveryParticlesState) {
    // The shuffled dam break for 30 wcsph steps with neighbors.reorder_every 3 and 0 side by
    // side: each particle's state, found by id, is the run without it to the float drift of
    // summing in another order (0 on llvmpipe, whose atomics here keep each bucket's order).
    // dfsph is not compared so: an iteration more or less in one of its solves, which two runs
    // on the same device and order may take (GPU atomics), moves every particle by more than
    // a lost warm start would.
    ShuffledBlock b("wcsph");
    const float h = b.cfg.solver.supportRadius;
    ComputeContext ctx;
    b.cfg.reorderEvery = 3;
    GpuSimulation sorted(ctx, b.cfg, nullptr);
    b.cfg.reorderEvery = 0;
    GpuSimulation plain(ctx, b.cfg, nullptr);
    // the sort every step (no neighbour list), so that the reorder runs every 3 steps
    sorted.setWcsphListSkin(0.f);
    plain.setWcsphListSkin(0.f);
    sorted.addParticles(b.p);
    plain.addParticles(b.p);
    for (int step = 1; step <= 30; ++step) {
        const double dtSorted = sorted.step(1.0 / 30.0), dtPlain = plain.step(1.0 / 30.0);
        EXPECT_NEAR(dtSorted, dtPlain, 1e-3 * dtPlain) << "step " << step;
    }
    const Particles &a = sorted.particles(), &c = plain.particles();
    ASSERT_EQ(a.size(), b.p.size());
    ASSERT_EQ(c.size(), b.p.size());
    const std::vector<std::size_t> at = byId(c, a);
    double dvMax = 0.0, vMax = 0.0, dxMax = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        const std::size_t j = at[i];
        ASSERT_EQ(a.id[i], c.id[j]);
        EXPECT_EQ(a.wetTime[i], c.wetTime[j]);
        dvMax = std::max(dvMax, double(std::hypot(a.vx[i] - c.vx[j], a.vy[i] - c.vy[j], a.vz[i] - c.vz[j])));
        dxMax = std::max(dxMax, double(std::hypot(a.x[i] - c.x[j], a.y[i] - c.y[j], a.z[i] - c.z[j])));
        vMax = std::max(vMax, double(std::hypot(c.vx[j], c.vy[j], c.vz[j])));
    }
    const double side = neighboursSideBySide(a, h), left = neighboursSideBySide(c, h);
    std::printf("after 30 steps: largest speed %.4g m/s, difference %.3g m/s; largest position difference %.3g m; "
                "consecutive particles closer than h: %.3f reordered, %.3f not\n", vMax, dvMax, dxMax, side, left);
    EXPECT_GT(vMax, 0.0);
    EXPECT_LT(dvMax, 1e-3 * vMax);
    EXPECT_LT(dxMax, 1e-4 * h);
    EXPECT_EQ(sorted.reorders(), 10u);
    EXPECT_EQ(plain.reorders(), 0u);
    EXPECT_LT(left, 0.2);
    EXPECT_GT(side, 0.6);
}

TEST(GpuSimulation, TheNeighbourListIsBuiltAgainAsTheWaterMovesAndKeepsTheWalksState) {
    // The dam break's first 120 wcsph steps (its front at about 1 m/s), no reorder, with the
    // neighbour list (the default skin) and with the sort and the walks every step, side by
    // side: the list is built again as particles move half the skin from where it saw them, and
    // each particle's state, found by id, is the walks' to the float drift of summing in another
    // order.
    ShuffledBlock b("wcsph");
    b.cfg.reorderEvery = 0;
    ComputeContext ctx;
    GpuSimulation listed(ctx, b.cfg, nullptr), walked(ctx, b.cfg, nullptr);
    // and a third with the reorder every 4 steps: it waits for the list's builds
    b.cfg.reorderEvery = 4;
    GpuSimulation reordered(ctx, b.cfg, nullptr);
    reordered.addParticles(b.p);
    walked.setWcsphListSkin(0.f);
    listed.addParticles(b.p);
    walked.addParticles(b.p);
    for (int step = 1; step <= 120; ++step) {
        listed.step(1.0 / 30.0);
        walked.step(1.0 / 30.0);
        const std::uint64_t before = reordered.wcsphListBuilds(), r0 = reordered.reorders();
        reordered.step(1.0 / 30.0);
        // a reorder only in a step that listed again (it sorts the particles the list holds)
        if (reordered.reorders() > r0) {
            EXPECT_GT(reordered.wcsphListBuilds(), before) << "step " << step;
        }
    }
    std::printf("reorder_every 4 with the list: %llu reorders, %llu builds in 120 steps\n",
                (unsigned long long)reordered.reorders(), (unsigned long long)reordered.wcsphListBuilds());
    EXPECT_GT(reordered.reorders(), 1u);
    EXPECT_LE(reordered.reorders(), reordered.wcsphListBuilds());
    EXPECT_LE(reordered.reorders(), 30u);
    const Particles &a = listed.particles(), &c = walked.particles();
    ASSERT_EQ(a.size(), c.size());
    const std::vector<std::size_t> at = byId(c, a);
    double dvMax = 0.0, vMax = 0.0, dxMax = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        const std::size_t j = at[i];
        dvMax = std::max(dvMax, double(std::hypot(a.vx[i] - c.vx[j], a.vy[i] - c.vy[j], a.vz[i] - c.vz[j])));
        dxMax = std::max(dxMax, double(std::hypot(a.x[i] - c.x[j], a.y[i] - c.y[j], a.z[i] - c.z[j])));
        vMax = std::max(vMax, double(std::hypot(c.vx[j], c.vy[j], c.vz[j])));
    }
    std::printf("120 steps: the list built %llu times, read in %llu steps; largest speed %.4g m/s, difference %.3g "
                "m/s, position difference %.3g m\n", (unsigned long long)listed.wcsphListBuilds(),
                (unsigned long long)listed.wcsphListSteps(), vMax, dvMax, dxMax);
    EXPECT_EQ(listed.wcsphListSteps(), 120u);
    EXPECT_GT(listed.wcsphListBuilds(), 1u);    // the water moved: listed again
    EXPECT_LT(listed.wcsphListBuilds(), 60u);   // and kept for several steps
    EXPECT_EQ(walked.wcsphListSteps(), 0u);
    EXPECT_GT(vMax, 0.3);
    EXPECT_LT(dvMax, 1e-3 * vMax);
    EXPECT_LT(dxMax, 1e-4 * b.cfg.solver.supportRadius);
}
