// The GPU's anisotropic surface (GpuSurface with SurfaceKernel::Anisotropic, Yu & Turk 2013)
// against the CPU's: the Jacobi eigen-solver (eigen3.glsl, float) against Eigen on random and
// degenerate symmetric matrices; the kernels of surface_aniso.comp against
// computeAnisotropicKernels (double, Eigen's direct solver) on the same particles, where the
// spectra are generic (a jittered block, a random cloud) and degenerate (a perfect lattice's
// interior: three equal eigenvalues; a one-layer sheet on a slope: one zero; a line: two zero;
// sparse drops: under N_eps); then the surface itself against the CPU's MarchingCubes with the
// anisotropic kernel on the same particles (triangle count, area, enclosed volume: the same
// tables on the same field summed in another order, from kernels that agree to float rounding).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Eigenvalues>

#include "gisfluid/core/AnisotropicKernels.h"
#include "gisfluid/core/MarchingCubes.h"
#include "gisfluid/core/Scene.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/gpu/ComputeProgram.h"
#include "gisfluid/gpu/GpuBuffer.h"
#include "gisfluid/gpu/GpuNeighbors.h"
#include "gisfluid/gpu/GpuSimulation.h"
#include "gisfluid/gpu/GpuSurface.h"
#include "SurfaceMeasure.h"

using namespace gisfluid;
using namespace gisfluid::gpu;
using namespace gisfluid::test;

namespace {

struct Cloud {
    explicit Cloud(std::string n) : name(std::move(n)) {}
    std::string name;
    std::vector<float> x, y, z;
    void push(double a, double b, double c) {
        x.push_back(float(a));
        y.push_back(float(b));
        z.push_back(float(c));
    }
};

/// The particle sets, spacing 2 r = 0.02 m (support h = 4 r).
std::vector<Cloud> clouds() {
    const double s = 0.02;
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> jitter(-0.15 * s, 0.15 * s), unit(0.0, 1.0);
    std::vector<Cloud> out;
    Cloud block("jittered block"), lattice("perfect lattice"), sheet("one-layer sheet on a slope"), line("line"),
        drops("sparse drops"), cloud("random cloud");
    for (int i = 0; i < 12; ++i)
        for (int j = 0; j < 12; ++j)
            for (int k = 0; k < 12; ++k) {
                block.push(i * s + jitter(rng), j * s + jitter(rng), k * s + jitter(rng));
                // far from the origin: the moments relative to x_i keep float's precision there
                lattice.push(100.0 + i * s, 50.0 + j * s, 20.0 + k * s);
            }
    for (int i = 0; i < 40; ++i)
        for (int k = 0; k < 40; ++k) {
            const double px = i * s + 0.1 * jitter(rng), pz = k * s + 0.1 * jitter(rng);
            sheet.push(px, 0.35 * px + 0.1 * jitter(rng), pz);
        }
    for (int i = 0; i < 60; ++i) line.push(i * s, 0.3, -0.2);
    for (int i = 0; i < 300; ++i) drops.push(4.0 * unit(rng), 1.0 * unit(rng), 4.0 * unit(rng));
    for (int i = 0; i < 1500; ++i) cloud.push(0.3 * unit(rng), 0.1 * unit(rng), 0.2 * unit(rng));
    out = {block, lattice, sheet, line, drops, cloud};
    return out;
}

}  // namespace

TEST(GpuAnisotropicSurface, JacobiEigenSolverMatchesEigenOnRandomAndDegenerateMatrices) {
    // eigen3.glsl's jacobiEigen (float) on symmetric matrices: random ones, and R diag(l) R^T
    // with random rotations R for the spectra a neighbourhood's covariance has (a ball: three
    // equal; a sheet: one zero; a line: two zero; all zero; nearly equal pairs), against
    // Eigen's SelfAdjointEigenSolver in double: the sorted eigenvalues, the reconstruction
    // V diag V^T = A and V's orthonormality (the eigenvectors of a repeated eigenvalue are any
    // basis of its space, so they are not compared one by one)
    const char* text = R"(
layout(local_size_x = 64) in;
layout(std430, binding = 3) buffer In { float M[]; };
layout(std430, binding = 4) buffer Out { float R[]; };
uniform uint n;
#include "eigen3.glsl"
void main() {
    uint i = globalIndex();
    if (i >= n) return;
    uint o = 6u * i;
    mat3 a = mat3(M[o], M[o + 1u], M[o + 2u], M[o + 1u], M[o + 3u], M[o + 4u], M[o + 2u], M[o + 4u], M[o + 5u]);
    mat3 v;
    jacobiEigen(a, v);
    uint r = 12u * i;
    for (int k = 0; k < 3; ++k) {
        R[r + uint(k)] = a[k][k];
        for (int e = 0; e < 3; ++e) R[r + 3u + uint(3 * k + e)] = v[k][e];
    }
}
)";
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<Eigen::Matrix3d> mats;
    std::vector<std::string> kinds;
    for (int i = 0; i < 300; ++i) {
        Eigen::Matrix3d a;
        for (int r = 0; r < 3; ++r)
            for (int c = r; c < 3; ++c) a(r, c) = a(c, r) = u(rng);
        mats.push_back(a);
        kinds.push_back("random");
    }
    const std::vector<std::pair<std::string, Eigen::Vector3d>> spectra = {
        {"ball (1, 1, 1)", {1, 1, 1}},     {"sheet (1, 1, 0)", {1, 1, 0}},   {"line (1, 0, 0)", {1, 0, 0}},
        {"zero", {0, 0, 0}},               {"near pair (1, 1 + 1e-6, 0.3)", {1, 1 + 1e-6, 0.3}},
        {"flat sheet (2, 1, 1e-5)", {2, 1, 1e-5}}, {"covariance scale (4e-4, 4e-4, 1e-4)", {4e-4, 4e-4, 1e-4}}};
    for (const auto& sp : spectra)
        for (int i = 0; i < 60; ++i) {
            const Eigen::Matrix3d q = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
            mats.push_back(i == 0 ? Eigen::Matrix3d(sp.second.asDiagonal()) : Eigen::Matrix3d(q * sp.second.asDiagonal() * q.transpose()));
            kinds.push_back(sp.first);
        }
    std::vector<float> in;
    for (const Eigen::Matrix3d& a : mats)
        for (float f : {a(0, 0), a(0, 1), a(0, 2), a(1, 1), a(1, 2), a(2, 2)}) in.push_back(f);
    ComputeContext ctx;
    ComputeProgram prog(ctx.gl(), "test_eigen3.comp", text);
    GpuBuffer bin(ctx.gl()), bout(ctx.gl());
    bin.upload(in.data(), in.size());
    bout.reserve(mats.size() * 12 * 4);
    bin.bind(3);
    bout.bind(4);
    prog.set("n", unsigned(mats.size()));
    prog.run(unsigned(mats.size()), 64);
    std::vector<float> out;
    bout.download(out, mats.size() * 12);
    std::map<std::string, std::array<double, 3>> worst;  // eigenvalues, reconstruction, orthonormality
    for (std::size_t m = 0; m < mats.size(); ++m) {
        // the float matrix the GPU got, in double
        Eigen::Matrix3d a;
        const float* f = &in[6 * m];
        a << f[0], f[1], f[2], f[1], f[3], f[4], f[2], f[4], f[5];
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(a);
        const double scale = std::max(a.cwiseAbs().maxCoeff(), 1e-30);
        const float* r = &out[12 * m];
        std::array<double, 3> lam = {r[0], r[1], r[2]};
        std::sort(lam.begin(), lam.end());
        Eigen::Matrix3d v, d = Eigen::Matrix3d::Zero();
        for (int k = 0; k < 3; ++k) {
            d(k, k) = r[k];
            for (int e = 0; e < 3; ++e) v(e, k) = r[3 + 3 * k + e];
        }
        double dl = 0;
        for (int k = 0; k < 3; ++k) dl = std::max(dl, std::abs(lam[std::size_t(k)] - es.eigenvalues()[k]) / scale);
        const double dr = (v * d * v.transpose() - a).cwiseAbs().maxCoeff() / scale;
        const double dq = (v.transpose() * v - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
        std::array<double, 3>& w = worst[kinds[m]];
        w = {std::max(w[0], dl), std::max(w[1], dr), std::max(w[2], dq)};
    }
    for (const auto& [kind, w] : worst) {
        std::printf("%-36s eigenvalues within %.2e, V diag V^T within %.2e (of max |a|), |V^T V - I| %.2e\n",
                    kind.c_str(), w[0], w[1], w[2]);
        // float: a few ulps of the largest entry (measured up to 1.3e-6, on the random ones)
        EXPECT_LT(w[0], 1e-5) << kind;
        EXPECT_LT(w[1], 1e-5) << kind;
        EXPECT_LT(w[2], 1e-5) << kind;
    }
}

TEST(GpuAnisotropicSurface, KernelsMatchTheCpuConstruction) {
    const float h = 0.04f;
    MarchingCubesSettings ms;
    ms.kernel = SurfaceKernel::Anisotropic;
    ms.cellSize = 0.01f;
    ms.supportRadius = h;
    ms.particleMass = 0.008f;
    ms.isoDensity = 500.f;
    ComputeContext ctx;
    GpuSurface gpu(ctx, ms);
    for (const Cloud& c : clouds()) {
        const std::size_t n = c.x.size();
        AnisotropicKernels cpu;
        computeAnisotropicKernels(c.x.data(), c.y.data(), c.z.data(), n, h, ms.anisotropy, cpu);
        GpuNeighbors grid(ctx);
        grid.upload(c.x.data(), c.y.data(), c.z.data(), n);
        gpu.computeKernels(grid);
        const AnisotropicKernels g = gpu.downloadKernels();
        ASSERT_EQ(g.size(), n);
        double dCentre = 0, dG = 0, dDet = 0, dReach = 0;
        std::size_t sparse = 0, stretched = 0;
        for (std::size_t i = 0; i < n; ++i) {
            const double dc = std::sqrt(std::pow(double(g.cx[i]) - cpu.cx[i], 2) + std::pow(double(g.cy[i]) - cpu.cy[i], 2) +
                                        std::pow(double(g.cz[i]) - cpu.cz[i], 2));
            dCentre = std::max(dCentre, dc / h);
            for (int e = 0; e < 6; ++e) dG = std::max(dG, std::abs(double(g.g[6 * i + e]) - cpu.g[6 * i + e]));
            dDet = std::max(dDet, std::abs(double(g.det[i]) / cpu.det[i] - 1.0));
            dReach = std::max(dReach, std::abs(double(g.reach[i]) / cpu.reach[i] - 1.0));
            sparse += cpu.reach[i] == ms.anisotropy.sparseScale;
            stretched += cpu.reach[i] > 1.2f;
        }
        std::printf("%-28s %5zu particles (%zu sparse, %zu stretched over 1.2 h): max |dc| %.2e h, |dG| %.2e, "
                    "|det ratio - 1| %.2e, |reach ratio - 1| %.2e\n",
                    c.name.c_str(), n, sparse, stretched, dCentre, dG, dDet, dReach);
        // float against double (measured: centres within 4.8e-5 h on the lattice 100 m out,
        // 6e-6 h elsewhere; G within 3e-6, det and reach within 1.1e-6 relative): the centre to
        // a few float ulps of coordinates up to 100 m (ulp 7.6e-6 m = 1.9e-4 h), G's entries
        // (O(1)), the det and the reach to 1e-4
        EXPECT_LT(dCentre, 5e-4) << c.name;
        EXPECT_LT(dG, 1e-4) << c.name;
        EXPECT_LT(dDet, 1e-4) << c.name;
        EXPECT_LT(dReach, 1e-4) << c.name;
    }
}

TEST(GpuAnisotropicSurface, MatchesTheCpuAnisotropicSurfaceOnTheSameParticles) {
    // a dam break after a few GPU frames (an irregular free surface, a splash front), read back
    // once and given to both, as GpuSurface.MatchesTheCpuIsotropicSurfaceOnTheSameParticles
    ComputeContext ctx;
    const Scene sc = damBreak(0.01);
    const SimulationConfig cfg = resolveConfig(sc, nullptr);
    GpuSimulation sim(ctx, cfg, nullptr);
    sim.addBlock(sc.blocks[0]);
    for (int f = 0; f < 6; ++f) sim.advance(0.02);
    const Particles& p = sim.particles();
    const MarchingCubesSettings ms = GpuSurface::settingsFor(cfg, 0.5f, SurfaceKernel::Anisotropic);
    MarchingCubes cpu(ms);
    SurfaceMesh mesh;
    cpu.extract(p.x.data(), p.y.data(), p.z.data(), p.size(), mesh);
    const Measure cm = measureCpu(mesh);
    GpuSurface gpu(ctx, ms);
    const std::uint32_t tris = gpu.extract(sim);
    EXPECT_FALSE(gpu.skipped()) << gpu.skipReason();
    EXPECT_EQ(sim.readbacks(), 1u);  // the kernels and the surface read no particle back
    const Measure gm = measureGpu(gpu.downloadVertices(), tris);
    std::printf("dam break, %zu particles: triangles cpu %zu gpu %u; area cpu %.5f gpu %.5f m^2; volume cpu %.6f "
                "gpu %.6f m^3\n",
                p.size(), mesh.triangleCount(), tris, cm.area, gm.area, cm.volume, gm.volume);
    // measured: the same triangle count, area and volume to 5 digits (3836 triangles)
    ASSERT_GT(mesh.triangleCount(), 1000u);
    EXPECT_NEAR(double(tris), double(mesh.triangleCount()), 0.005 * double(mesh.triangleCount()));
    EXPECT_NEAR(gm.area, cm.area, 0.005 * cm.area);
    EXPECT_NEAR(gm.volume, cm.volume, 0.005 * cm.volume);
    EXPECT_GT(gm.volume, 0.5 * 0.008);  // about the water's own 0.2^3 m^3
}

TEST(GpuAnisotropicSurface, AOneLayerSheetIsOneSlabLikeTheCpus) {
    // One layer of particles (r = 0.5 m, spacing 2r) on a slope: the thin flow the isotropic
    // kernel loses at iso rho_0 / 2 (its field peaks near 0.6 rho_0 between particles and dips
    // below between them); the anisotropic kernels flatten it into one slab on both devices.
    const float r = 0.5f, spacing = 2.f * r, side = 40.f, slope = 0.4f;
    const auto [x, y, z] = slopedSheet(side, slope, spacing);
    const std::size_t n = x.size();
    const MarchingCubesSettings ms = sheetSurfaceSettings(SurfaceKernel::Anisotropic, r, 0.5f);
    MarchingCubes cpu(ms);
    SurfaceMesh mesh;
    cpu.extract(x.data(), y.data(), z.data(), n, mesh);
    const Measure cm = measureCpu(mesh);
    ComputeContext ctx;
    GpuNeighbors grid(ctx);
    grid.upload(x.data(), y.data(), z.data(), n);
    GpuSurface gpu(ctx, ms, nullptr, r);
    const std::uint32_t tris = gpu.extract(grid);
    EXPECT_FALSE(gpu.skipped()) << gpu.skipReason();
    const Measure gm = measureGpu(gpu.downloadVertices(), tris);
    const double faces = 2.0 * double(side) * double(side) * std::sqrt(1.0 + double(slope) * double(slope));
    std::printf("sheet of %zu particles: triangles cpu %zu gpu %u; area cpu %.1f gpu %.1f faces %.1f m^2; volume cpu "
                "%.2f gpu %.2f m^3 (particles' %.1f)\n",
                n, mesh.triangleCount(), tris, cm.area, gm.area, faces, cm.volume, gm.volume,
                double(n) * spacing * spacing * spacing);
    // measured: 35800 triangles on both, area 3400.4 m^2 of the faces' 3446.5, volume 1617.2
    // m^3 of the particles' 1681
    ASSERT_GT(mesh.triangleCount(), 1000u);
    EXPECT_NEAR(double(tris), double(mesh.triangleCount()), 0.005 * double(mesh.triangleCount()));
    EXPECT_NEAR(gm.area, cm.area, 0.005 * cm.area);
    EXPECT_NEAR(gm.volume, cm.volume, 0.005 * cm.volume);
    EXPECT_NEAR(gm.area, faces, 0.05 * faces);  // one slab: its two faces
    EXPECT_NEAR(gm.volume, double(n) * spacing * spacing * spacing, 0.1 * double(n) * spacing * spacing * spacing);
}

TEST(GpuAnisotropicSurface, RefusesAnisotropySettingsOutOfRange) {
    ComputeContext ctx;
    MarchingCubesSettings ms;
    ms.kernel = SurfaceKernel::Anisotropic;
    ms.anisotropy.maxStretch = 10.f;
    EXPECT_THROW(GpuSurface(ctx, ms), GpuError);
    ms.anisotropy.maxStretch = 1.6f;
    EXPECT_NO_THROW(GpuSurface(ctx, ms));
}
