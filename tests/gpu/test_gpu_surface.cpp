// Marching Cubes on the GPU (GpuSurface) against the CPU's MarchingCubes with the isotropic
// kernel, on the same particles: a dam break in its tank after a few GPU frames (an irregular
// free surface, a splash front), read back once and given to both. The same tables on the same
// field summed in another order (float), so what must agree is the geometry: the triangle
// count, the area and the enclosed volume; the GPU's normals point out of the fluid. The
// sparse lattice (active bricks, the default) against the dense one on the same particles:
// the same triangles, bit for bit, in another order. A thin sheet on a long slope, whose dense
// lattice is over its cap, extracted on the sparse one against the CPU and the sheet's area.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <vector>

#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/MarchingCubes.h"
#include "gisfluid/core/Scene.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/gpu/GpuNeighbors.h"
#include "gisfluid/gpu/GpuSimulation.h"
#include "gisfluid/gpu/GpuSurface.h"
#include "SurfaceMeasure.h"

using namespace gisfluid;
using namespace gisfluid::gpu;
using namespace gisfluid::test;

namespace {

/// The triangles of a GPU surface as sortable rows of their 3 x kFloatsPerVertex floats' bits
/// (exact: the sparse and dense lattices must give the very same numbers).
std::vector<std::array<std::uint32_t, 3 * GpuSurface::kFloatsPerVertex>> triangleRows(const std::vector<float>& v) {
    constexpr std::size_t w = 3 * GpuSurface::kFloatsPerVertex;
    std::vector<std::array<std::uint32_t, w>> rows(v.size() / w);
    for (std::size_t t = 0; t < rows.size(); ++t) std::memcpy(rows[t].data(), &v[t * w], w * 4);
    std::sort(rows.begin(), rows.end());
    return rows;
}


/// An isotropic surface on a lattice of 1 cm cells, support 4 cm (the caps' tests).
MarchingCubesSettings centimetreLattice() {
    MarchingCubesSettings ms;
    ms.kernel = SurfaceKernel::Isotropic;
    ms.cellSize = 0.01f;
    ms.supportRadius = 0.04f;
    ms.particleMass = 0.008f;
    ms.isoDensity = 500.f;
    return ms;
}

}  // namespace

TEST(GpuSurface, MatchesTheCpuIsotropicSurfaceOnTheSameParticles) {
    ComputeContext ctx;
    const Scene sc = damBreak(0.01);
    const SimulationConfig cfg = resolveConfig(sc, nullptr);
    GpuSimulation sim(ctx, cfg, nullptr);
    sim.addBlock(sc.blocks[0]);
    for (int f = 0; f < 6; ++f) sim.advance(0.02);  // 0.12 s: the column slumps, a front runs
    EXPECT_EQ(sim.readbacks(), 0u);  // the steps keep the particles on the GPU
    const Particles& p = sim.particles();
    EXPECT_EQ(sim.readbacks(), 1u);
    ASSERT_EQ(p.size(), sim.size());

    const MarchingCubesSettings ms = GpuSurface::settingsFor(cfg);  // isotropic, cell r, iso rho_0 / 2
    MarchingCubes cpu(ms);
    SurfaceMesh mesh;
    cpu.extract(p.x.data(), p.y.data(), p.z.data(), p.size(), mesh);
    const Measure cm = measureCpu(mesh);

    GpuSurface gpu(ctx, ms);
    const std::uint32_t tris = gpu.extract(sim);
    EXPECT_FALSE(gpu.skipped());
    EXPECT_EQ(sim.readbacks(), 1u);  // the surface reads no particle back (only its box and count)
    const std::vector<float> v = gpu.downloadVertices();
    ASSERT_EQ(v.size(), std::size_t(tris) * 3 * GpuSurface::kFloatsPerVertex);
    Measure gm;
    std::size_t outward = 0;
    for (std::uint32_t t = 0; t < tris; ++t) {
        Vec c[3], nsum{0, 0, 0};
        for (int k = 0; k < 3; ++k) {
            const float* q = &v[(3 * std::size_t(t) + std::size_t(k)) * GpuSurface::kFloatsPerVertex];
            EXPECT_EQ(q[GpuSurface::kDepthFloat], -1.f);  // no terrain: no depth
            c[k] = {q[0], q[1], q[2]};
            for (int a = 0; a < 3; ++a) nsum[a] += q[3 + a];
        }
        gm.add(c[0], c[1], c[2]);
        outward += dot(cross(sub(c[1], c[0]), sub(c[2], c[0])), nsum) > 0.0 ? 1 : 0;
    }
    std::printf("triangles cpu %zu gpu %u; area cpu %.5f gpu %.5f m^2; volume cpu %.6f gpu %.6f m^3; "
                "outward normals %zu of %u; lattice %llu vertices\n",
                mesh.triangleCount(), tris, cm.area, gm.area, cm.volume, gm.volume, outward, tris,
                static_cast<unsigned long long>(gpu.latticeVertices()));
    ASSERT_GT(mesh.triangleCount(), 1000u);
    EXPECT_NEAR(double(tris), double(mesh.triangleCount()), 0.02 * double(mesh.triangleCount()));
    EXPECT_NEAR(gm.area, cm.area, 0.01 * cm.area);
    EXPECT_NEAR(gm.volume, cm.volume, 0.01 * cm.volume);
    // about the water's own volume (0.2^3 m^3): the surface encloses the fluid, not its inverse
    EXPECT_GT(gm.volume, 0.5 * 0.008);
    EXPECT_GE(double(outward), 0.99 * double(tris));

    // the sparse lattice holds the active bricks only, and gives the dense lattice's triangles;
    // both on one grid (a rebuilt grid's atomics may order a cell's particles otherwise: the
    // field's float sums would differ in their last bits)
    EXPECT_EQ(gpu.lattice(), GpuSurface::Lattice::Sparse);
    const GpuNeighbors& grid = sim.currentGrid();
    const GpuVelocityBuffers velocities{sim.velocityBuffer(0), sim.velocityBuffer(1), sim.velocityBuffer(2)};
    EXPECT_EQ(gpu.extract(grid, velocities), tris);
    const std::vector<float> sparseOnGrid = gpu.downloadVertices();
    GpuSurface dense(ctx, ms, nullptr, 0.f, GpuSurface::Lattice::Dense);
    const std::uint32_t denseTris = dense.extract(grid, velocities);
    EXPECT_FALSE(dense.skipped());
    EXPECT_EQ(dense.latticeVertices(), gpu.boxVertices());
    std::printf("sparse: %llu active bricks, %llu vertices; dense %llu vertices; triangles %u and %u\n",
                static_cast<unsigned long long>(gpu.activeBricks()),
                static_cast<unsigned long long>(gpu.latticeVertices()),
                static_cast<unsigned long long>(dense.latticeVertices()), tris, denseTris);
    EXPECT_GT(gpu.activeBricks(), 0u);
    EXPECT_EQ(gpu.latticeVertices(), gpu.activeBricks() * 512u);
    ASSERT_EQ(denseTris, tris);
    const auto denseRows = triangleRows(dense.downloadVertices()), sparseRows = triangleRows(sparseOnGrid);
    std::size_t same = 0;
    for (std::size_t t = 0; t < denseRows.size(); ++t) same += denseRows[t] == sparseRows[t];
    EXPECT_EQ(same, denseRows.size()) << "triangles of the sparse lattice differ from the dense one's";
    // with the simulation's velocities every vertex has a speed (its column's or the 3 x 3's)
    std::size_t withSpeed = 0;
    for (std::size_t k = 0; k < std::size_t(tris) * 3; ++k) withSpeed += v[k * GpuSurface::kFloatsPerVertex + GpuSurface::kSpeedFloat] >= 0.f;
    EXPECT_EQ(withSpeed, std::size_t(tris) * 3);
}

TEST(GpuSurface, SparseLatticeExtractsAThinSheetOverALargeArea) {
    // One layer of particles (r = 0.5 m, spacing 2r) on a 250 m x 250 m slope rising 150 m:
    // a flood's thin sheet over a DEM. The dense lattice over its box (cell r) is over
    // kMaxVertices; the sparse one extracts it, with the CPU's triangles, area and volume, and
    // the sheet's two faces' area; its active bricks hold a small part of the box.
    const float r = 0.5f, spacing = 2.f * r, side = 250.f, rise = 150.f, slope = rise / side;
    const auto [x, y, z] = slopedSheet(side, slope, spacing);
    const std::size_t n = x.size();
    // a single layer's field peaks near 0.6 rho_0 (poly6, h = 2 spacings)
    const MarchingCubesSettings ms = sheetSurfaceSettings(SurfaceKernel::Isotropic, r, 0.3f);

    ComputeContext ctx;
    GpuNeighbors grid(ctx);
    grid.upload(x.data(), y.data(), z.data(), n);
    grid.build(ms.supportRadius);
    grid.bindGrid();
    GpuSurface dense(ctx, ms, nullptr, r, GpuSurface::Lattice::Dense);
    EXPECT_EQ(dense.extract(grid), 0u);
    EXPECT_TRUE(dense.skipped());
    EXPECT_NE(dense.skipReason().find("dense lattice"), std::string::npos) << dense.skipReason();
    GpuSurface gpu(ctx, ms, nullptr, r);
    const std::uint32_t tris = gpu.extract(grid);
    EXPECT_FALSE(gpu.skipped()) << gpu.skipReason();
    const std::vector<float> v = gpu.downloadVertices();
    Measure gm;
    for (std::uint32_t t = 0; t < tris; ++t) {
        Vec c[3];
        for (int k = 0; k < 3; ++k) {
            const float* q = &v[(3 * std::size_t(t) + std::size_t(k)) * GpuSurface::kFloatsPerVertex];
            c[k] = {q[0], q[1], q[2]};
            EXPECT_EQ(q[GpuSurface::kSpeedFloat], -1.f);  // no velocities given: no speed
        }
        gm.add(c[0], c[1], c[2]);
    }
    MarchingCubes cpu(ms);
    SurfaceMesh mesh;
    cpu.extract(x.data(), y.data(), z.data(), n, mesh);
    const Measure cm = measureCpu(mesh);
    const double faces = 2.0 * double(side) * double(side) * std::sqrt(1.0 + double(slope) * double(slope));
    std::printf("sheet of %zu particles: dense box %llu vertices (cap %llu); sparse %llu bricks, %llu vertices "
                "(%.2f %% of the box); triangles cpu %zu gpu %u; area cpu %.1f gpu %.1f faces %.1f m^2; "
                "volume cpu %.2f gpu %.2f m^3\n",
                n, static_cast<unsigned long long>(dense.boxVertices()),
                static_cast<unsigned long long>(GpuSurface::kMaxVertices),
                static_cast<unsigned long long>(gpu.activeBricks()),
                static_cast<unsigned long long>(gpu.latticeVertices()),
                100.0 * double(gpu.latticeVertices()) / double(dense.boxVertices()), mesh.triangleCount(), tris,
                cm.area, gm.area, faces, cm.volume, gm.volume);
    EXPECT_GT(dense.boxVertices(), GpuSurface::kMaxVertices);
    EXPECT_EQ(gpu.boxVertices(), dense.boxVertices());
    EXPECT_LT(double(gpu.latticeVertices()), 0.2 * double(gpu.boxVertices()));
    ASSERT_GT(mesh.triangleCount(), 100000u);
    EXPECT_NEAR(double(tris), double(mesh.triangleCount()), 0.01 * double(mesh.triangleCount()));
    EXPECT_NEAR(gm.area, cm.area, 0.01 * cm.area);
    EXPECT_NEAR(gm.volume, cm.volume, 0.01 * cm.volume);
    // the sheet's two faces (its edges add a strip of its thickness around it)
    EXPECT_NEAR(gm.area, faces, 0.03 * faces);
}

TEST(GpuSurface, SkipsALatticeOverItsCap) {
    // two particles 100 m apart: a dense lattice of 0.01 m cells over them is far over the cap;
    // the sparse one holds their few bricks
    ComputeContext ctx;
    GpuNeighbors grid(ctx);
    const float x[2] = {0.f, 100.f}, y[2] = {0.f, 0.f}, z[2] = {0.f, 100.f};
    grid.upload(x, y, z, 2);
    grid.build(0.04f);
    grid.bindGrid();
    const MarchingCubesSettings ms = centimetreLattice();
    GpuSurface gpu(ctx, ms, nullptr, 0.f, GpuSurface::Lattice::Dense);
    EXPECT_EQ(gpu.extract(grid), 0u);
    EXPECT_TRUE(gpu.skipped());
    EXPECT_GT(gpu.boxVertices(), GpuSurface::kMaxVertices);
    EXPECT_NE(gpu.skipReason().find("dense lattice"), std::string::npos) << gpu.skipReason();
    GpuSurface sparse(ctx, ms);
    sparse.extract(grid);
    EXPECT_FALSE(sparse.skipped()) << sparse.skipReason();
    EXPECT_EQ(sparse.boxVertices(), gpu.boxVertices());
    // each particle's support (8 cells of 0.01 m and a cube on each side) spans 2 or 3 bricks an axis
    EXPECT_GE(sparse.activeBricks(), 2u * 8u);
    EXPECT_LE(sparse.activeBricks(), 2u * 27u);
    // 10 km apart: the box's bricks are more than a 32-bit key names (10^6 x 10^6 cells of the
    // plane); a clear note, nothing extracted
    const float far[2] = {0.f, 1.0e4f};
    grid.upload(far, y, far, 2);
    grid.build(0.04f);
    grid.bindGrid();
    EXPECT_EQ(sparse.extract(grid), 0u);
    EXPECT_TRUE(sparse.skipped());
    EXPECT_NE(sparse.skipReason().find("brick key"), std::string::npos) << sparse.skipReason();
}

TEST(GpuSurface, SkipsASparseLatticeOverItsBrickCap) {
    // 50^3 particles 0.2 m apart (cell 0.01 m, h 0.04 m): each reaches 8 or more bricks of its
    // own (their supports are 20 cells apart), far over kMaxActiveBricks in all; the note says so
    ComputeContext ctx;
    std::vector<float> x, y, z;
    for (int i = 0; i < 50; ++i)
        for (int j = 0; j < 50; ++j)
            for (int k = 0; k < 50; ++k) {
                x.push_back(0.2f * float(i));
                y.push_back(0.2f * float(j));
                z.push_back(0.2f * float(k));
            }
    GpuNeighbors grid(ctx);
    grid.upload(x.data(), y.data(), z.data(), x.size());
    grid.build(0.04f);
    grid.bindGrid();
    const MarchingCubesSettings ms = centimetreLattice();
    GpuSurface gpu(ctx, ms);
    EXPECT_EQ(gpu.extract(grid), 0u);
    EXPECT_TRUE(gpu.skipped());
    EXPECT_NE(gpu.skipReason().find("kMaxActiveBricks"), std::string::npos) << gpu.skipReason();
    EXPECT_GT(gpu.activeBricks(), GpuSurface::kMaxActiveBricks);
}

TEST(GpuSurface, RefusesSettingsThatAreNotPositive) {
    ComputeContext ctx;
    MarchingCubesSettings ms = centimetreLattice();
    ms.cellSize = 0.f;
    EXPECT_THROW(GpuSurface(ctx, ms), GpuError);
    ms = centimetreLattice();
    ms.supportRadius = std::nanf("");
    EXPECT_THROW(GpuSurface(ctx, ms), GpuError);
}

TEST(GpuSurface, DepthAndSpeedPerVertexFollowTheCpuRulesOverATerrain) {
    // Water settling on hills in a tank: each GPU vertex's depth and speed against FluidNode's
    // rules computed here from the particles read back (an exact column map, Heightfield::sample):
    // its height above the ground, capped by the water of the 3 x 3 columns of 4 r around it;
    // the mean speed of its column's particles (or the 3 x 3 columns' where its own has none).
    // The GPU's column table is hashed (two columns may share a bucket and add up), so nearly
    // every vertex, not every one, must agree.
    const int cols = 21, rows = 21;
    std::vector<float> hts(cols * rows);
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) hts[r * cols + c] = 0.1f + 0.06f * std::sin(0.6f * c) * std::cos(0.45f * r);
    auto hf = std::make_shared<const Heightfield>(cols, rows, 0.05f, 0.05f, hts);
    Scene sc = damBreak(0.02);
    sc.box.max[0] = sc.box.max[2] = 1.0;
    sc.box.max[1] = 2.0;
    sc.blocks[0].min[0] = sc.blocks[0].min[2] = 0.3;
    sc.blocks[0].max[0] = sc.blocks[0].max[2] = 0.7;
    sc.blocks[0].min[1] = 0.3;
    sc.blocks[0].max[1] = 0.5;
    ComputeContext ctx;
    const SimulationConfig cfg = resolveConfig(sc, hf.get());
    GpuSimulation sim(ctx, cfg, hf);
    sim.addBlock(sc.blocks[0]);
    for (int f = 0; f < 6; ++f) sim.advance(1.0 / 30.0);
    const Particles& p = sim.particles();
    const float r = cfg.particleRadius, cell = 4.f * r, s = 2.f * r;
    const float perParticle = s * s * s / (9.f * cell * cell);
    std::map<std::pair<long, long>, int> columns;
    std::map<std::pair<long, long>, double> speeds;  // summed per column
    for (std::size_t i = 0; i < p.size(); ++i) {
        const std::pair<long, long> key{long(std::floor(p.x[i] / cell)), long(std::floor(p.z[i] / cell))};
        ++columns[key];
        speeds[key] += std::sqrt(double(p.vx[i]) * p.vx[i] + double(p.vy[i]) * p.vy[i] + double(p.vz[i]) * p.vz[i]);
    }

    GpuSurface gpu(ctx, GpuSurface::settingsFor(cfg), hf.get(), r);
    const std::uint32_t tris = gpu.extract(sim);
    ASSERT_GT(tris, 100u);
    const std::vector<float> v = gpu.downloadVertices();
    std::size_t agree = 0, wet = 0, speedAgree = 0, moving = 0;
    double slowest = 1e30, fastest = 0.0;
    float deepest = 0.f;  // of the depths the GPU wrote: its own reduction must give the same
    for (std::size_t k = 0; k < std::size_t(tris) * 3; ++k) {
        const float* q = &v[k * GpuSurface::kFloatsPerVertex];
        float ground = 0.f;
        ASSERT_TRUE(hf->sample(q[0], q[2], ground));
        const long cx = long(std::floor(q[0] / cell)), cz = long(std::floor(q[2] / cell));
        int count = 0;
        for (long dz = -1; dz <= 1; ++dz)
            for (long dx = -1; dx <= 1; ++dx) {
                const auto it = columns.find({cx + dx, cz + dz});
                if (it != columns.end()) count += it->second;
            }
        const float want = std::min(std::max(0.f, q[1] - ground), float(count) * perParticle);
        agree += std::abs(q[GpuSurface::kDepthFloat] - want) <= 1e-4f + 1e-4f * want ? 1 : 0;
        deepest = std::max(deepest, q[GpuSurface::kDepthFloat]);
        wet += want > 0.f ? 1 : 0;
        // the speed: FluidNode's rule, the mean speed of its column's particles, or of the
        // 3 x 3 columns' where its own has none (summed in whole mm/s on the GPU: within 1e-3)
        int sc = 0;
        double sum = 0.0;
        for (long ring = 0; ring <= 1 && sc == 0; ++ring)
            for (long dz = -ring; dz <= ring; ++dz)
                for (long dx = -ring; dx <= ring; ++dx) {
                    const auto it = columns.find({cx + dx, cz + dz});
                    if (it == columns.end()) continue;
                    sc += it->second;
                    sum += speeds[it->first];
                }
        const double speed = sc ? sum / sc : -1.0;
        speedAgree += std::abs(double(q[GpuSurface::kSpeedFloat]) - speed) <= 1e-3 ? 1 : 0;
        if (speed > 0.0) {
            ++moving;
            slowest = std::min(slowest, speed);
            fastest = std::max(fastest, speed);
        }
    }
    std::printf("depth: %zu of %u vertices as the CPU rule, %zu above the ground; speed: %zu as the CPU rule, "
                "%zu moving (%.3f .. %.3f m/s)\n",
                agree, 3 * tris, wet, speedAgree, moving, slowest, fastest);
    EXPECT_GE(double(speedAgree), 0.99 * 3.0 * double(tris));
    EXPECT_GT(double(moving), 0.9 * 3.0 * double(tris));
    EXPECT_GT(fastest, 0.1);
    EXPECT_GE(double(agree), 0.99 * 3.0 * double(tris));
    EXPECT_GT(double(wet), 0.5 * 3.0 * double(tris));
    // the viewer's depth ramp reads this one word (a max of floats: exact, whatever the order)
    EXPECT_GT(deepest, 0.05f);
    EXPECT_EQ(gpu.deepestDepth(), deepest);
    EXPECT_EQ(gpu.deepestDepth(), deepest);  // asked again: the same, not read again
    // no terrain: no depth, none reduced
    GpuSurface bare(ctx, GpuSurface::settingsFor(cfg), nullptr, r);
    ASSERT_GT(bare.extract(sim), 100u);
    EXPECT_EQ(bare.deepestDepth(), 0.f);
}
