// Sources, removal and the Manning bed on the GPU (GpuSimulation, GpuBedFriction) against the
// CPU's Simulation: the same particles leave the sources (the CPU's own emission code decides),
// what leaves the DEM or drains into a nodata hole is removed and counted, the volume balance is
// exact, and the bed's column depths and friction are the CPU's. Statistics, not bits, where the
// runs have drifted apart (float sums in another order).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <vector>

#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/Scene.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/TerrainContact.h"
#include "gisfluid/gpu/GpuBedFriction.h"
#include "gisfluid/gpu/GpuContact.h"
#include "gisfluid/gpu/GpuSimulation.h"

using namespace gisfluid;
using namespace gisfluid::gpu;

namespace {

/// A 1.2 m x 0.6 m slope falling 0.36 m towards +x (cells of 5 cm), with a nodata hole of
/// 0.2 x 0.2 m at x = 0.7 m on the z < 0.3 half: water from the top runs into the hole and off
/// the low edge.
std::shared_ptr<const Heightfield> slopeWithHole() {
    const int cols = 25, rows = 13;
    const float d = 0.05f;
    std::vector<float> h(std::size_t(cols * rows));
    std::vector<std::uint8_t> valid(h.size(), 1);
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            const float x = float(c) * d, z = float(r) * d;
            h[std::size_t(r * cols + c)] = 0.36f * (1.f - x / 1.2f) + 0.01f * std::sin(9.f * z);
            if (x >= 0.7f && x <= 0.9f && z >= 0.1f && z <= 0.3f) valid[std::size_t(r * cols + c)] = 0;
        }
    return std::make_shared<const Heightfield>(cols, rows, d, d, h, valid);
}

Scene slopeScene(const char* method = "wcsph") {
    Scene sc;
    sc.fluid.particleRadius = 0.015;
    sc.fluid.method = method;
    sc.fluid.viscosity = 0.02;
    sc.terrain.bedFriction = "manning";  // a DEM's default bed (a synthetic terrain's is the law of the wall)
    sc.terrain.manningN = 0.03;
    sc.time.frameDt = 1.0 / 30.0;
    return sc;
}

/// The sources of the slope on a simulation: a disc whose hydrograph rises and ends within the
/// run (its last, partial layer), and a square nozzle of constant discharge.
void addSources(Simulation& sim) {
    SourceSpec disc;
    disc.x = 0.15;
    disc.y = -0.3;  // the map's y is -z (a synthetic terrain's frame: rows run south)
    disc.radius = 0.05;
    disc.hydroTime = {0.0, 0.3, 0.8};
    disc.hydroDischarge = {0.004, 0.008, 0.0};
    sim.addSource(disc);
    sim.addSourceLocal(0.15f, 0.48f, 0.003, 0.0, 0.6, std::numeric_limits<float>::quiet_NaN(), "", 0.0);
}

bool allFinite(const Particles& p) {
    for (std::size_t i = 0; i < p.size(); ++i)
        if (!std::isfinite(p.x[i] + p.y[i] + p.z[i] + p.vx[i] + p.vy[i] + p.vz[i])) return false;
    return true;
}

}  // namespace

TEST(GpuSources, TheSameParticlesLeaveTheSourcesAsOnTheCpu) {
    // After the first frame the particles are those the CPU emitted (same ids, birth times and,
    // to float drift, places); later only the counts and the volume are compared.
    auto hf = slopeWithHole();
    const Scene sc = slopeScene();
    const SimulationConfig cfg = resolveConfig(sc, hf.get());
    ASSERT_TRUE(cfg.contact.bed.enabled && cfg.contact.bed.manning);
    Simulation cpu(cfg, hf);
    ComputeContext ctx;
    GpuSimulation gpu(ctx, cfg, hf);
    addSources(cpu);
    addSources(gpu.host());
    ASSERT_EQ(gpu.host().sources().size(), 2u);
    EXPECT_GT(gpu.host().sources()[0].columns(), 4u);  // a disc of several columns
    for (int f = 1; f <= 3; ++f) {
        cpu.advance(cfg.frameDt);
        gpu.advance(cfg.frameDt);
        const Particles& pc = cpu.particles();
        Particles pg = gpu.particles();
        ASSERT_EQ(pg.size(), pc.size()) << "frame " << f;
        ASSERT_GT(pc.size(), 0u);
        // by id: the same particles, born at the same time, where the CPU has them
        std::vector<std::size_t> ic(pc.size()), ig(pg.size());
        for (std::size_t i = 0; i < ic.size(); ++i) ic[i] = ig[i] = i;
        std::sort(ic.begin(), ic.end(), [&](auto a, auto b) { return pc.id[a] < pc.id[b]; });
        std::sort(ig.begin(), ig.end(), [&](auto a, auto b) { return pg.id[a] < pg.id[b]; });
        double dMax = 0.0;
        for (std::size_t k = 0; k < ic.size(); ++k) {
            ASSERT_EQ(pc.id[ic[k]], pg.id[ig[k]]);
            EXPECT_EQ(pc.wetTime[ic[k]], pg.wetTime[ig[k]]);
            dMax = std::max({dMax, double(std::fabs(pc.x[ic[k]] - pg.x[ig[k]])),
                             double(std::fabs(pc.y[ic[k]] - pg.y[ig[k]])), double(std::fabs(pc.z[ic[k]] - pg.z[ig[k]]))});
        }
        std::printf("frame %d: %zu particles on both, largest position difference %.2g m\n", f, pc.size(), dMax);
        EXPECT_LT(dMax, 1e-3 * cfg.particleRadius);
    }
    EXPECT_EQ(gpu.counters().emitted, cpu.counters().emitted);
    EXPECT_NEAR(gpu.counters().scheduledVolume, cpu.counters().scheduledVolume, 1e-12);
    // the inlets' particles are read back only in the steps in which something leaves
    EXPECT_GT(gpu.inletReadBacks(), 0u);
    EXPECT_LT(gpu.inletReadBacks(), gpu.counters().steps);
}

namespace {

/// 1.4 s of the slope's sources with `method` on both devices: both sources run out (the
/// disc's hydrograph ends at 0.8 s, its last layer partial), the water reaches the hole at 0.7 m
/// and the low edge at 1.2 m; removed as on the CPU, the GPU's balance exact every 7 frames.
void removalAndBalance(const char* method) {
    auto hf = slopeWithHole();
    const Scene sc = slopeScene(method);
    const SimulationConfig cfg = resolveConfig(sc, hf.get());
    Simulation cpu(cfg, hf);
    ComputeContext ctx;
    GpuSimulation gpu(ctx, cfg, hf);
    addSources(cpu);
    addSources(gpu.host());
    const TerrainContact tc(cfg.contact);
    for (int f = 1; f <= 42; ++f) {
        cpu.advance(cfg.frameDt);
        gpu.advance(cfg.frameDt);
        if (f % 7) continue;
        const Particles& pg = gpu.particles();
        ASSERT_TRUE(allFinite(pg)) << "frame " << f;
        ASSERT_EQ(tc.countBelow(hf.get(), cfg.box, pg), 0u) << "frame " << f;
        const SimulationCounters& g = gpu.counters();
        ASSERT_EQ(g.emitted, pg.size() + g.removedOutside + g.removedNodata + g.nanParticles) << "frame " << f;
    }
    const SimulationCounters &c = cpu.counters(), &g = gpu.counters();
    std::printf("%s: cpu: emitted %llu, in the domain %zu, left the DEM %llu, drained %llu\n"
                "gpu: emitted %llu, in the domain %zu, left the DEM %llu, drained %llu; %llu of %llu steps read "
                "the inlets back\n",
                method, (unsigned long long)c.emitted, cpu.particles().size(), (unsigned long long)c.removedOutside,
                (unsigned long long)c.removedNodata, (unsigned long long)g.emitted, gpu.size(),
                (unsigned long long)g.removedOutside, (unsigned long long)g.removedNodata,
                (unsigned long long)gpu.inletReadBacks(), (unsigned long long)g.steps);
    // the release is over: every scheduled particle left, on both, the same number
    EXPECT_EQ(g.emitted, c.emitted);
    EXPECT_NEAR(g.emittedVolume, g.scheduledVolume, 0.5 * std::pow(2.0 * cfg.particleRadius, 3.0) * 2.0);
    EXPECT_EQ(g.emitted, gpu.size() + g.removedOutside + g.removedNodata + g.nanParticles);
    EXPECT_EQ(g.nanParticles, 0u);
    // the water got there on both, and about as much of it (the runs drift apart: 15 %)
    ASSERT_GT(c.removedOutside, 20u);
    ASSERT_GT(c.removedNodata, 20u);
    EXPECT_NEAR(double(g.removedOutside), double(c.removedOutside), 0.15 * double(c.removedOutside));
    EXPECT_NEAR(double(g.removedNodata), double(c.removedNodata), 0.15 * double(c.removedNodata));
    // what is left has the CPU's ids, each once: the removal's compaction and the reorders
    // (every neighbors.reorder_every steps) moved every particle's arrays together
    EXPECT_GT(gpu.reorders(), 0u);
    std::vector<std::uint32_t> ids = gpu.particles().id;
    std::sort(ids.begin(), ids.end());
    for (std::size_t i = 1; i < ids.size(); ++i) ASSERT_LT(ids[i - 1], ids[i]) << i;
    ASSERT_FALSE(ids.empty());
    EXPECT_LT(ids.back(), g.emitted);
}

}  // namespace

TEST(GpuSources, WhatLeavesTheDemOrDrainsIsRemovedAndTheVolumeBalanceIsExact) { removalAndBalance("wcsph"); }

// dfsph: the compaction carries its warm starts with the particles that stay
TEST(GpuSources, DfsphWhatLeavesTheDemOrDrainsIsRemovedAndTheVolumeBalanceIsExact) { removalAndBalance("dfsph"); }

namespace {

/// The sheet of ColumnDepthsAndTheManningFrictionAreTheCpus on the slope: 3 layers with a
/// thinning fringe, sliding, with spray over the fringe.
Particles slidingSheet(const Heightfield& hf, float s) {
    Particles p;
    std::uint32_t id = 0;
    for (int a = 0; a < 30; ++a)
        for (int b = 0; b < 24; ++b) {
            const float x = 0.05f + float(a) * s, z = 0.05f + float(b) * s;
            float g;
            if (!hf.sample(x, z, g)) continue;
            const int layers = a < 20 ? 3 : (a % 2 ? 1 : 0);  // the fringe: a lone layer in every other row
            for (int l = 0; l < layers; ++l) {
                const float jitter = 0.1f * s * std::sin(float(id));
                p.push(x + jitter, g + 0.5f * s + float(l) * s, z, 0.8f + 0.01f * float(b), -0.2f,
                       0.1f * std::cos(float(a)), 0.f, id++);
            }
            if (a >= 20 && a % 3 == 0)  // spray over the fringe, which the bed does not brake
                p.push(x, g + 8.f * s, z, 1.f, -1.f, 0.f, 0.f, id++);
        }
    return p;
}

/// The bed's friction on each device for the same particles: the difference the bed makes to
/// the contact's accelerations (the CPU's applyRebound with and without it, with columnDepths()
/// for the Manning bed; the GPU's rebound, then GpuBedFriction). The rebound's own float
/// sensitivity, K (R - d) with K ~ 4e6 / s^2, is test_gpu_contact's.
struct BedComparison {
    double rms = 0.0;  ///< the CPU's friction, RMS over the particles (m/s^2)
    double err = 0.0;  ///< the largest GPU - CPU difference of a component (m/s^2)
    std::size_t braked = 0;
    std::vector<float> ax;  ///< the GPU's friction along x, per particle
};

BedComparison compareBed(const SimulationConfig& cfg, const Heightfield* hf, Particles p) {
    std::fill(p.ax.begin(), p.ax.end(), 0.f);
    std::fill(p.ay.begin(), p.ay.end(), 0.f);
    std::fill(p.az.begin(), p.az.end(), 0.f);
    const float s = 2.f * cfg.particleRadius;
    std::vector<float> depth, gradX, gradZ;
    ColumnDepthTable table;
    columnDepths(p, s, double(s) * s * s, depth, table, &gradX, &gradZ);
    const float stepBound = float(std::min(cfg.maxDt, double(TerrainContact(cfg.contact).stableDt())));
    ContactParams withBed = cfg.contact, rebound = cfg.contact;
    withBed.step = stepBound;
    if (hf && cfg.contact.bed.manning) {
        withBed.columnDepth = depth.data();
        withBed.columnGradX = gradX.data();
        withBed.columnGradZ = gradZ.data();
    }
    rebound.bed.enabled = false;
    Particles cpuBed = p, cpuRebound = p;
    const TerrainContact tc(cfg.contact);
    tc.applyRebound(hf, cfg.box, cpuBed, withBed);
    tc.applyRebound(hf, cfg.box, cpuRebound, rebound);

    ComputeContext ctx;
    GpuTerrain heights(ctx.gl(), hf);
    GpuBedFriction bed(ctx, cfg.contact, hf, cfg.box, heights);
    GpuParticleState st(ctx.gl());
    st.upload(p);
    st.bind();
    GpuContact contact(ctx, rebound, hf, cfg.box);
    contact.applyRebound(st);
    Particles gpuRebound, gpuBed;
    st.download(gpuRebound);
    st.bind();
    bed.apply(p.size(), stepBound);
    st.download(gpuBed);
    BedComparison out;
    out.ax.resize(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
        const double fc[3] = {double(cpuBed.ax[i]) - cpuRebound.ax[i], double(cpuBed.ay[i]) - cpuRebound.ay[i],
                              double(cpuBed.az[i]) - cpuRebound.az[i]};
        const double fg[3] = {double(gpuBed.ax[i]) - gpuRebound.ax[i], double(gpuBed.ay[i]) - gpuRebound.ay[i],
                              double(gpuBed.az[i]) - gpuRebound.az[i]};
        const double f2 = fc[0] * fc[0] + fc[1] * fc[1] + fc[2] * fc[2];
        out.rms += f2;
        out.braked += f2 > 0.0 ? 1 : 0;
        for (int a = 0; a < 3; ++a) out.err = std::max(out.err, std::fabs(fg[a] - fc[a]));
        out.ax[i] = float(fg[0]);
    }
    out.rms = std::sqrt(out.rms / double(p.size()));
    return out;
}

}  // namespace

TEST(GpuBedFriction, ColumnDepthsAndTheManningFrictionAreTheCpus) {
    // A sheet of 3 layers with a thinning fringe, sliding on the slope: the column depths
    // particle by particle (the 5 x 5 binomial smoothing of the counted columns) and the
    // rebound + Manning accelerations against TerrainContact with columnDepths().
    auto hf = slopeWithHole();
    const SimulationConfig cfg = resolveConfig(slopeScene(), hf.get());
    const float s = 2.f * cfg.particleRadius;
    Particles p = slidingSheet(*hf, s);
    ASSERT_GT(p.size(), 1000u);
    const double volume = double(s) * s * s;
    std::vector<float> depthCpu, gradX, gradZ;
    ColumnDepthTable table;
    columnDepths(p, s, volume, depthCpu, table, &gradX, &gradZ);
    ASSERT_TRUE(cfg.contact.bed.columnPressure);  // a DEM scene's default: the sheet pressure too
    {
        ComputeContext ctx;
        GpuTerrain heights(ctx.gl(), hf.get());
        GpuBedFriction bed(ctx, cfg.contact, hf.get(), cfg.box, heights);
        GpuParticleState st(ctx.gl());
        st.upload(p);
        st.bind();
        const std::vector<float> depthGpu = bed.columnDepths(p.size());
        double maxRel = 0.0, sum = 0.0;
        for (std::size_t i = 0; i < p.size(); ++i) {
            maxRel = std::max(maxRel, std::fabs(double(depthGpu[i]) - depthCpu[i]) / depthCpu[i]);
            sum += depthCpu[i];
        }
        std::printf("column depths: mean %.4f m, largest relative difference %.2g\n", sum / double(p.size()), maxRel);
        EXPECT_LT(maxRel, 1e-5);
    }
    const BedComparison c = compareBed(cfg, hf.get(), p);
    std::printf("Manning friction: RMS %.4g m/s^2 on %zu of %zu particles, largest GPU difference %.2g m/s^2\n", c.rms,
                c.braked, p.size(), c.err);
    EXPECT_GT(c.braked, p.size() / 2);  // the bed brakes the sheet (not the spray above it)
    EXPECT_LT(c.braked, p.size());
    EXPECT_LT(c.err, 1e-4 * c.rms);
}

TEST(GpuBedFriction, TheLawOfTheWallIsTheCpus) {
    // terrain.bed_friction log_law (a synthetic terrain's default): u* of the log law on the
    // first layer, a fixed point per particle, the viscous sublayer where the water is slow
    Scene sc = slopeScene();
    sc.terrain.bedFriction = "log_law";
    auto hf = slopeWithHole();
    const SimulationConfig cfg = resolveConfig(sc, hf.get());
    ASSERT_FALSE(cfg.contact.bed.manning);
    const Particles p = slidingSheet(*hf, 2.f * cfg.particleRadius);
    const BedComparison c = compareBed(cfg, hf.get(), p);
    std::printf("law of the wall: RMS %.4g m/s^2 on %zu of %zu particles, largest GPU difference %.2g m/s^2\n", c.rms,
                c.braked, p.size(), c.err);
    EXPECT_GT(c.braked, p.size() / 4);  // the first layer only
    EXPECT_LT(c.braked, p.size() / 2);
    EXPECT_GT(c.rms, 0.01);
    // the fixed point stops at a relative change of 1e-4, so the two devices' u* differ by about that
    EXPECT_LT(c.err, 3e-4 * c.rms);
    // and a smooth bed (k_s = 0: the sublayer and the smooth law, under Manning's mode too)
    sc.terrain.manningN = 0.0;
    sc.terrain.bedFriction = "manning";
    const SimulationConfig smooth = resolveConfig(sc, hf.get());
    ASSERT_EQ(smooth.contact.bed.roughness, 0.f);
    const BedComparison cs = compareBed(smooth, hf.get(), p);
    std::printf("smooth bed: RMS %.4g m/s^2 on %zu particles, largest GPU difference %.2g m/s^2\n", cs.rms, cs.braked,
                cs.err);
    EXPECT_GT(cs.braked, p.size() / 4);
    EXPECT_LT(cs.rms, c.rms);  // smooth brakes less than n = 0.03 sand
    EXPECT_LT(cs.err, 3e-4 * cs.rms);
}

TEST(GpuBedFriction, ARoughnessRasterIsReadAtTheNearestNodeAsOnTheCpu) {
    // terrain.manning_raster: k_s per DEM node; n = 0.06 (k_s = (21.1 n)^6) on the first 8
    // columns of nodes, no value (the scene's n = 0.03) on the next 8, smooth (0: the law of
    // the wall under the Manning bed) beyond
    auto base = slopeWithHole();
    auto hf = std::make_shared<Heightfield>(*base);
    std::vector<float> ks(std::size_t(hf->cols()) * std::size_t(hf->rows()));
    for (int r = 0; r < hf->rows(); ++r)
        for (int c = 0; c < hf->cols(); ++c)
            ks[std::size_t(r) * std::size_t(hf->cols()) + std::size_t(c)] =
                c < 8 ? float(stricklerRoughness(0.06)) : c < 16 ? std::numeric_limits<float>::quiet_NaN() : 0.f;
    hf->setBedRoughness(ks);
    const SimulationConfig cfg = resolveConfig(slopeScene(), hf.get());
    const Particles p = slidingSheet(*hf, 2.f * cfg.particleRadius);
    const BedComparison c = compareBed(cfg, hf.get(), p);
    const BedComparison without = compareBed(cfg, base.get(), p);
    std::printf("roughness raster: RMS %.4g m/s^2 (%.4g without the map) on %zu of %zu particles, largest GPU "
                "difference %.2g m/s^2\n", c.rms, without.rms, c.braked, p.size(), c.err);
    EXPECT_LT(c.err, 1e-4 * c.rms);
    // the map is read: n = 0.06 brakes 4x (n^2) harder where it lies
    double rough = 0.0, roughWithout = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i)
        if (p.x[i] < 7.5f * hf->dx() && p.y[i] < 0.5f) {
            rough += c.ax[i];
            roughWithout += without.ax[i];
        }
    ASSERT_LT(roughWithout, 0.0);
    EXPECT_GT(rough / roughWithout, 2.5);
}

TEST(GpuBedFriction, ABoxFloorReadsTheLawOfTheWallBesideTheTerrain) {
    // a pool laid on the slope: a box whose floor cuts through it at y = 0.2 m; a particle
    // feels the nearer of the two beds (the terrain's Manning, the floor's law of the wall)
    auto hf = slopeWithHole();
    SimulationConfig cfg = resolveConfig(slopeScene(), hf.get());
    cfg.box.enabled = true;
    cfg.box.min[0] = -0.1f; cfg.box.min[1] = 0.2f; cfg.box.min[2] = -0.1f;
    cfg.box.max[0] = 1.3f;  cfg.box.max[1] = 2.0f; cfg.box.max[2] = 0.7f;
    const Particles p = slidingSheet(*hf, 2.f * cfg.particleRadius);
    const BedComparison c = compareBed(cfg, hf.get(), p);
    std::printf("terrain and a box's floor: RMS %.4g m/s^2 on %zu of %zu particles, largest GPU difference %.2g m/s^2\n",
                c.rms, c.braked, p.size(), c.err);
    EXPECT_GT(c.braked, p.size() / 4);
    EXPECT_LT(c.err, 3e-4 * c.rms);
    // a box alone (no terrain): its floor's law of the wall on the first of two layers
    Particles q;
    const float s = 2.f * cfg.particleRadius;
    for (int a = 0; a < 20; ++a)
        for (int b = 0; b < 20; ++b)
            for (int l = 0; l < 2; ++l)
                q.push(0.1f + float(a) * s, 0.2f + (0.5f + float(l)) * s, 0.1f + float(b) * s, 0.5f, 0.f, 0.2f, 0.f,
                       std::uint32_t(q.size()));
    const BedComparison cb = compareBed(cfg, nullptr, q);
    std::printf("a box's floor: RMS %.4g m/s^2 on %zu of %zu particles, largest GPU difference %.2g m/s^2\n", cb.rms,
                cb.braked, q.size(), cb.err);
    EXPECT_EQ(cb.braked, q.size() / 2);
    EXPECT_LT(cb.err, 3e-4 * cb.rms);
}
