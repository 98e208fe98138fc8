// Marching Cubes on the GPU (GpuSurface) against the CPU's MarchingCubes with the isotropic
// kernel, on the same particles: a dam break in its tank after a few GPU frames (an irregular
// free surface, a splash front), read back once and given to both. The same tables on the same
// field summed in another order (float), so what must agree is the geometry: the triangle
// count, the area and the enclosed volume; the GPU's normals point out of the fluid.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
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

using namespace gisfluid;
using namespace gisfluid::gpu;

namespace {

using Vec = std::array<double, 3>;
Vec sub(const Vec& a, const Vec& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec cross(const Vec& a, const Vec& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const Vec& a, const Vec& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/// Area and enclosed volume (divergence theorem: sum of a . (b x c) / 6 over the triangles,
/// each counter-clockwise seen from outside) of a triangle list.
struct Measure {
    double area = 0.0, volume = 0.0;
    void add(const Vec& a, const Vec& b, const Vec& c) {
        const Vec n = cross(sub(b, a), sub(c, a));
        area += 0.5 * std::sqrt(dot(n, n));
        volume += dot(a, cross(b, c)) / 6.0;
    }
};

Scene damBreak(double r) {
    Scene sc;
    sc.fluid.particleRadius = r;
    sc.fluid.method = "wcsph";
    sc.terrain.bedFriction = "none";
    sc.box.enabled = true;
    sc.box.max[0] = 0.6;
    sc.box.max[1] = 0.6;
    sc.box.max[2] = 0.2;
    BlockSpec b;
    b.max[0] = 0.2;
    b.max[1] = 0.2;
    b.max[2] = 0.2;
    sc.blocks.push_back(b);
    return sc;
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
    Measure cm;
    auto vtx = [&](std::uint32_t i) {
        return Vec{mesh.positions[3 * i], mesh.positions[3 * i + 1], mesh.positions[3 * i + 2]};
    };
    for (std::size_t t = 0; t < mesh.triangleCount(); ++t)
        cm.add(vtx(mesh.indices[3 * t]), vtx(mesh.indices[3 * t + 1]), vtx(mesh.indices[3 * t + 2]));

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
            EXPECT_EQ(q[6], -1.f);  // no terrain: no depth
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
}

TEST(GpuSurface, SkipsALatticeOverItsCap) {
    // two particles 10 km apart: a dense lattice of 0.01 m cells over them is far over the cap
    ComputeContext ctx;
    GpuNeighbors grid(ctx);
    const float x[2] = {0.f, 1.0e4f}, y[2] = {0.f, 0.f}, z[2] = {0.f, 1.0e4f};
    grid.upload(x, y, z, 2);
    grid.build(0.04f);
    grid.bindGrid();
    MarchingCubesSettings ms;
    ms.kernel = SurfaceKernel::Isotropic;
    ms.cellSize = 0.01f;
    ms.supportRadius = 0.04f;
    ms.particleMass = 0.008f;
    ms.isoDensity = 500.f;
    GpuSurface gpu(ctx, ms);
    EXPECT_EQ(gpu.extract(grid), 0u);
    EXPECT_TRUE(gpu.skipped());
    EXPECT_GT(gpu.latticeVertices(), GpuSurface::kMaxVertices);
}

TEST(GpuSurface, RefusesTheAnisotropicKernel) {
    ComputeContext ctx;
    MarchingCubesSettings ms;
    ms.kernel = SurfaceKernel::Anisotropic;
    EXPECT_THROW(GpuSurface(ctx, ms), GpuError);
}

TEST(GpuSurface, DepthPerVertexFollowsTheCpuRuleOverATerrain) {
    // Water settling on hills in a tank: each GPU vertex's depth against FluidNode's rule
    // computed here from the particles read back (an exact column map, Heightfield::sample):
    // its height above the ground, capped by the water of the 3 x 3 columns of 4 r around it.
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
    for (std::size_t i = 0; i < p.size(); ++i) ++columns[{long(std::floor(p.x[i] / cell)), long(std::floor(p.z[i] / cell))}];

    GpuSurface gpu(ctx, GpuSurface::settingsFor(cfg), hf.get(), r);
    const std::uint32_t tris = gpu.extract(sim);
    ASSERT_GT(tris, 100u);
    const std::vector<float> v = gpu.downloadVertices();
    std::size_t agree = 0, wet = 0;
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
        agree += std::abs(q[6] - want) <= 1e-4f + 1e-4f * want ? 1 : 0;
        wet += want > 0.f ? 1 : 0;
    }
    std::printf("depth: %zu of %u vertices as the CPU rule, %zu above the ground\n", agree, 3 * tris, wet);
    EXPECT_GE(double(agree), 0.99 * 3.0 * double(tris));
    EXPECT_GT(double(wet), 0.5 * 3.0 * double(tris));
}
