// Marching Cubes on the GPU (GpuSurface) against the CPU's MarchingCubes with the isotropic
// kernel, on the same particles: a dam break in its tank after a few GPU frames (an irregular
// free surface, a splash front), read back once and given to both. The same tables on the same
// field summed in another order (float), so what must agree is the geometry: the triangle
// count, the area and the enclosed volume; the GPU's normals point out of the fluid.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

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
