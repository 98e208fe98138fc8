// wcsph's densities, pressures and accelerations on the GPU against WcsphSolver (the CPU
// solver itself, slot-order passes), for a fluid with no boundary. Sums in another order differ
// in their last bits; accelerations are sums of large opposed terms inside the fluid, so their
// error is measured against the RMS acceleration, not each one's size.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/Particles.h"
#include "gisfluid/core/Solver.h"
#include "gisfluid/gpu/ComputeContext.h"
#include "gisfluid/gpu/GpuDfsph.h"
#include "gisfluid/gpu/GpuWcsph.h"

using namespace gisfluid;
using namespace gisfluid::gpu;

namespace {

constexpr float kR = 0.05f;  // particle radius (m)

SolverParams params() {
    SolverParams sp;
    sp.method = "wcsph";
    sp.supportRadius = 4.f * kR;
    sp.restDensity = 1000.f;
    sp.particleMass = 1000.f * 8.f * kR * kR * kR;
    sp.stiffness = 1000.f * 30.f * 30.f / 7.f;  // c = 30 m/s
    sp.viscosity = 1e-3f;
    sp.gravity = 9.81f;
    return sp;
}

/// A block packed at `packing` x the rest spacing (under 1: compressed, so it has pressure),
/// jittered by 10 % of the spacing, with random velocities of up to 1 m/s (viscosity acts).
Particles block(int nx, int ny, int nz, float packing, unsigned seed) {
    std::mt19937 rng(seed);
    const float s = 2.f * kR * packing;
    std::uniform_real_distribution<float> j(-0.1f * s, 0.1f * s), v(-1.f, 1.f);
    Particles p;
    std::uint32_t id = 0;
    for (int iy = 0; iy < ny; ++iy)
        for (int iz = 0; iz < nz; ++iz)
            for (int ix = 0; ix < nx; ++ix)
                p.push(ix * s + j(rng), 1.f + iy * s + j(rng), -0.5f + iz * s + j(rng), v(rng), v(rng), v(rng), 0.f,
                       id++);
    return p;
}

}  // namespace

TEST(GpuWcsph, MatchesTheCpuSolverWithoutBoundary) {
    const SolverParams sp = params();
    Particles cpu = block(18, 14, 12, 0.96f, 4);
    Particles gpu = cpu;
    auto solver = makeSolver(sp);
    solver->setBoundary(nullptr, WallBox{});
    NeighborSearch ns(NeighborSearch::Kind::CountingSort);
    ns.build(cpu, sp.supportRadius);
    StageTimes ms;
    solver->computeAccelerations(cpu, ns, ms);

    ComputeContext ctx;
    GpuWcsph g(ctx, sp);
    g.upload(gpu);
    g.computeAccelerations();
    g.download(gpu);

    const std::size_t n = cpu.size();
    double maxRho = 0.0, maxP = 0.0, sumP = 0.0, a2 = 0.0, maxDa = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        maxRho = std::max(maxRho, std::fabs(double(gpu.density[i]) - cpu.density[i]) / cpu.density[i]);
        maxP = std::max(maxP, std::fabs(double(gpu.pressure[i]) - cpu.pressure[i]));
        sumP += cpu.pressure[i];
        const double ax = cpu.ax[i], ay = cpu.ay[i] + sp.gravity, az = cpu.az[i];
        a2 += ax * ax + ay * ay + az * az;
        const double dx = gpu.ax[i] - cpu.ax[i], dy = gpu.ay[i] - cpu.ay[i], dz = gpu.az[i] - cpu.az[i];
        maxDa = std::max(maxDa, std::sqrt(dx * dx + dy * dy + dz * dz));
    }
    const double meanP = sumP / double(n), rmsA = std::sqrt(a2 / double(n));
    ASSERT_GT(meanP, 1000.0);  // the block is compressed: the pressure term is tested
    ASSERT_GT(rmsA, 1.0);
    EXPECT_LT(maxRho, 1e-5);
    EXPECT_LT(maxP / meanP, 1e-4);  // measured 1.3e-5 on llvmpipe
    EXPECT_LT(maxDa / rmsA, 1e-4) << "rms |a| " << rmsA << " m/s^2";
    for (std::size_t i = 0; i < n; ++i) ASSERT_TRUE(std::isfinite(gpu.ax[i] + gpu.ay[i] + gpu.az[i])) << i;
}

TEST(GpuWcsph, MatchesTheCpuSolverInATankOverTerrain) {
    // The boundary's share of the density and its push (DensityMap.h) from a hilly terrain
    // under the block and from the tank's walls around it.
    const SolverParams sp = params();
    const int cols = 20, rows = 16;
    std::vector<float> hts(cols * rows);
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) hts[r * cols + c] = 0.93f + 0.04f * std::sin(0.7f * c) * std::cos(0.5f * r);
    const Heightfield hf(cols, rows, 0.1f, 0.1f, hts);
    WallBox box;
    box.enabled = true;
    box.min[0] = -0.05f; box.min[1] = 0.8f; box.min[2] = 0.05f;
    box.max[0] = 1.68f; box.max[1] = 2.4f; box.max[2] = 1.3f;
    Particles cpu = block(18, 13, 12, 0.97f, 6);
    for (std::size_t i = 0; i < cpu.size(); ++i) cpu.z[i] += 0.65f;  // over the terrain, inside the tank
    Particles gpu = cpu;
    auto solver = makeSolver(sp);
    solver->setBoundary(&hf, box);
    NeighborSearch ns(NeighborSearch::Kind::CountingSort);
    ns.build(cpu, sp.supportRadius);
    StageTimes ms;
    solver->computeAccelerations(cpu, ns, ms);
    Particles free = gpu;  // the same without the boundary: the boundary must change things
    {
        auto s2 = makeSolver(sp);
        s2->setBoundary(nullptr, WallBox{});
        NeighborSearch ns2;
        ns2.build(free, sp.supportRadius);
        s2->computeAccelerations(free, ns2, ms);
    }

    ComputeContext ctx;
    GpuWcsph g(ctx, sp, &hf, box);
    g.upload(gpu);
    g.computeAccelerations();
    g.download(gpu);
    double maxP = 0.0, sumP = 0.0, a2 = 0.0, maxDa = 0.0, boundaryEffect = 0.0;
    for (std::size_t i = 0; i < cpu.size(); ++i) {
        maxP = std::max(maxP, std::fabs(double(gpu.pressure[i]) - cpu.pressure[i]));
        sumP += cpu.pressure[i];
        const double ax = cpu.ax[i], ay = cpu.ay[i] + sp.gravity, az = cpu.az[i];
        a2 += ax * ax + ay * ay + az * az;
        maxDa = std::max({maxDa, std::fabs(double(gpu.ax[i]) - cpu.ax[i]), std::fabs(double(gpu.ay[i]) - cpu.ay[i]),
                          std::fabs(double(gpu.az[i]) - cpu.az[i])});
        boundaryEffect = std::max(boundaryEffect, std::fabs(double(free.ay[i]) - cpu.ay[i]));
    }
    const double meanP = sumP / double(cpu.size()), rmsA = std::sqrt(a2 / double(cpu.size()));
    ASSERT_GT(boundaryEffect, 0.1 * rmsA);  // the walls and the ground act
    EXPECT_LT(maxP / meanP, 1e-4);
    EXPECT_LT(maxDa / rmsA, 1e-4) << "rms |a| " << rmsA << " m/s^2";
}

TEST(GpuWcsph, ARestingLatticeFeelsOnlyGravityInside) {
    // At the rest spacing the Tait pressure is ~0 inside: the interior's acceleration is -g.
    const SolverParams sp = params();
    Particles p = block(12, 12, 12, 1.f, 8);
    for (std::size_t i = 0; i < p.size(); ++i) p.vx[i] = p.vy[i] = p.vz[i] = 0.f;
    ComputeContext ctx;
    GpuWcsph g(ctx, sp);
    g.upload(p);
    g.computeAccelerations();
    g.download(p);
    std::size_t inner = 0;
    double sumAy = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        const bool interior = p.x[i] > 0.35f && p.x[i] < 0.75f && p.y[i] > 1.35f && p.y[i] < 1.75f &&
                              p.z[i] > -0.15f && p.z[i] < 0.25f;
        if (!interior) continue;
        ++inner;
        sumAy += p.ay[i];
    }
    ASSERT_GT(inner, 50u);
    EXPECT_NEAR(sumAy / double(inner), -sp.gravity, 0.5 * sp.gravity);
}

TEST(GpuDfsph, TheStepsNeighbourListIsEverySlotWithinHOnceAndTheCapFallsBackToTheWalk) {
    // dfsph's pairs (listed on the grid after prepare) against a brute-force search over the
    // slots' positions: each slot lists every slot within h (itself included), each once;
    // pairs within 1e-5 h of the support's edge may go either way (float distances)
    SolverParams sp = params();
    sp.method = "dfsph";
    const Particles p = block(14, 10, 9, 0.96f, 11);
    ComputeContext ctx;
    GpuWcsph w(ctx, sp);
    w.upload(p);
    GpuDfsph df(ctx, sp, w);
    df.prepare();
    ASSERT_TRUE(df.usesPairs());
    std::vector<std::uint32_t> start, slots;
    df.downloadPairs(start, slots);
    const std::vector<std::uint32_t> order = w.neighbors().sortedOrder();
    const std::size_t n = p.size();
    ASSERT_EQ(start.size(), n + 1);
    ASSERT_EQ(order.size(), n);
    ASSERT_EQ(start[n], slots.size());
    const double h = sp.supportRadius;
    std::size_t missing = 0, extra = 0, repeated = 0, edge = 0, total = 0;
    std::vector<std::uint8_t> listed(n);
    for (std::size_t k = 0; k < n; ++k) {
        std::fill(listed.begin(), listed.end(), 0);
        ASSERT_LE(start[k], start[k + 1]);
        for (std::uint32_t j = start[k]; j < start[k + 1]; ++j) {
            ASSERT_LT(slots[j], n);
            repeated += listed[slots[j]]++ ? 1 : 0;
        }
        const std::size_t a = order[k];
        for (std::size_t s = 0; s < n; ++s) {
            const std::size_t b = order[s];
            const double r = std::hypot(double(p.x[a]) - p.x[b], double(p.y[a]) - p.y[b], double(p.z[a]) - p.z[b]);
            const bool near = r < h;
            if (std::fabs(r - h) < 1e-5 * h) {
                ++edge;
                continue;
            }
            total += near ? 1 : 0;
            missing += near && !listed[s] ? 1 : 0;
            extra += !near && listed[s] ? 1 : 0;
        }
    }
    std::printf("%zu particles, %zu pairs listed (%.1f a particle), %zu within h by brute force; missing %zu, extra "
                "%zu, repeated %zu, at the edge %zu\n", n, slots.size(), double(slots.size()) / double(n), total,
                missing, extra, repeated, edge);
    EXPECT_EQ(missing, 0u);
    EXPECT_EQ(extra, 0u);
    EXPECT_EQ(repeated, 0u);
    EXPECT_GT(double(slots.size()) / double(n), 20.0);  // a fluid's neighbourhood, not a few
    // a cap below the list's size: no list this step, the solves walk the grid
    df.setPairCapBytes(4 * slots.size() - 4);
    df.prepare();
    EXPECT_FALSE(df.usesPairs());
    df.downloadPairs(start, slots);
    EXPECT_TRUE(slots.empty());
    df.setPairCapBytes(GpuDfsph::kDefaultPairCapBytes);
    df.prepare();
    EXPECT_TRUE(df.usesPairs());
}

TEST(GpuWcsph, ItsNeighbourListIsEverySlotWithinHPlusTheSkinOnce) {
    // the list computeAccelerations() builds (GpuNeighbors::buildPairs on the grid of cell edge
    // h (1 + skin)) against a brute-force search over the slots' positions
    const SolverParams sp = params();
    const Particles p = block(14, 10, 9, 0.96f, 12);
    ComputeContext ctx;
    GpuWcsph w(ctx, sp);
    w.upload(p);
    w.computeAccelerations();
    ASSERT_TRUE(w.listInUse());
    EXPECT_EQ(w.listBuilds(), 1u);
    const double reach = double(sp.supportRadius) * (1.0 + double(w.listSkin()));
    EXPECT_NEAR(w.neighbors().supportRadius(), reach, 1e-6 * reach);  // the grid's cell edge
    std::vector<std::uint32_t> start, slots;
    w.neighbors().downloadPairs(start, slots);
    const std::vector<std::uint32_t> order = w.neighbors().sortedOrder();
    const std::size_t n = p.size();
    ASSERT_EQ(start.size(), n + 1);
    ASSERT_EQ(start[n], slots.size());
    std::size_t missing = 0, extra = 0, repeated = 0, edge = 0;
    std::vector<std::uint8_t> listed(n);
    for (std::size_t k = 0; k < n; ++k) {
        std::fill(listed.begin(), listed.end(), 0);
        for (std::uint32_t j = start[k]; j < start[k + 1]; ++j) repeated += listed[slots[j]]++ ? 1 : 0;
        const std::size_t a = order[k];
        for (std::size_t s = 0; s < n; ++s) {
            const std::size_t b = order[s];
            const double r = std::hypot(double(p.x[a]) - p.x[b], double(p.y[a]) - p.y[b], double(p.z[a]) - p.z[b]);
            if (std::fabs(r - reach) < 1e-5 * reach) {
                ++edge;
                continue;
            }
            missing += r < reach && !listed[s] ? 1 : 0;
            extra += r >= reach && listed[s] ? 1 : 0;
        }
    }
    std::printf("%zu particles, %zu listed within h (1 + %.2f) (%.1f a particle); missing %zu, extra %zu, repeated %zu, "
                "at the edge %zu\n", n, slots.size(), double(w.listSkin()), double(slots.size()) / double(n), missing,
                extra, repeated, edge);
    EXPECT_EQ(missing, 0u);
    EXPECT_EQ(extra, 0u);
    EXPECT_EQ(repeated, 0u);
    // the next call reads the same list (nothing moved), and the densities are the walk's
    const std::vector<float> first = w.neighbors().densities();
    w.computeAccelerations();
    EXPECT_TRUE(w.listInUse());
    EXPECT_EQ(w.listBuilds(), 1u);
    EXPECT_EQ(w.listSteps(), 2u);
    GpuWcsph walks(ctx, sp);
    walks.setListSkin(0.f);
    walks.upload(p);
    walks.computeAccelerations();
    EXPECT_FALSE(walks.listInUse());
    const std::vector<float> again = w.neighbors().densities(), walked = walks.neighbors().densities();
    double worst = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        EXPECT_EQ(again[i], first[i]) << i;
        worst = std::max(worst, double(std::fabs(again[i] - walked[i]) / walked[i]));
    }
    std::printf("densities on the list against the 27-cell walk of cell edge h: largest difference %.3g of rho\n", worst);
    EXPECT_LT(worst, 1e-5);  // the same neighbours summed in another order
}
