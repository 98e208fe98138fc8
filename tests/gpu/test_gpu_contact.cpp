// The GPU terrain contact (rebound of eq. 4.2 and the guard) against TerrainContact, particle by
// particle, over a bumpy heightfield with a nodata hole and inside a tank.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/TerrainContact.h"
#include "gisfluid/gpu/GpuContact.h"

using namespace gisfluid;
using namespace gisfluid::gpu;

namespace {

/// 40 x 30 nodes at 0.5 x 0.4 m, hills of +-1 m, and nodata nodes around (10, 10).
Heightfield bumpy() {
    const int cols = 40, rows = 30;
    std::vector<float> h(cols * rows);
    std::vector<std::uint8_t> valid(cols * rows, 1);
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            h[r * cols + c] = 3.f + std::sin(0.3f * c) + 0.5f * std::cos(0.45f * r + 0.2f * c);
            if (std::abs(c - 10) <= 1 && std::abs(r - 10) <= 1) valid[r * cols + c] = 0;
        }
    return Heightfield(cols, rows, 0.5f, 0.4f, h, valid);
}

ContactParams contactParams(ContactParams::Model model) {
    ContactParams cp;
    cp.model = model;
    cp.radius = 0.05f;
    cp.kStiff = 3.6e5f;  // (c / 2r)^2 for c = 60 m/s
    cp.kDamp = 600.f;
    cp.restitution = 0.3f;
    return cp;
}

/// Particles over the whole DEM and a little beyond it, from 2R under the ground to 2R over it,
/// or (every fourth) near a wall of the tank, with random velocities and accelerations.
Particles scatter(const Heightfield& hf, const WallBox& box, float R, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> ux(-0.5f, hf.extentX() + 0.5f), uz(-0.5f, hf.extentZ() + 0.5f),
        off(-2.f * R, 2.f * R), v(-2.f, 2.f), a(-20.f, 20.f);
    Particles p;
    for (std::uint32_t i = 0; i < 6000; ++i) {
        float x = ux(rng), z = uz(rng), y;
        float g;
        if (i % 4 == 0) {  // near the tank's walls
            x = (i % 8 == 0 ? box.min[0] : box.max[0]) + off(rng);
            z = std::clamp(z, box.min[2], box.max[2]);
        }
        y = hf.sample(x, z, g) ? g + off(rng) : 4.f + off(rng);
        if (i % 16 == 0) y = box.max[1] + off(rng);  // at the lid
        p.push(x, y, z, v(rng), v(rng), v(rng), 0.f, i);
        p.ax[i] = a(rng);
        p.ay[i] = a(rng);
        p.az[i] = a(rng);
    }
    return p;
}

}  // namespace

TEST(GpuContact, ReboundAndGuardMatchTerrainContact) {
    const Heightfield hf = bumpy();
    WallBox box;
    box.enabled = true;
    box.min[0] = 2.f; box.min[1] = 0.f; box.min[2] = 1.f;
    box.max[0] = 17.f; box.max[1] = 5.f; box.max[2] = 10.f;  // the lid over the highest hill (4.5 m)
    for (auto model : {ContactParams::Model::Penalty, ContactParams::Model::Paper}) {
        const ContactParams cp = contactParams(model);
        Particles cpu = scatter(hf, box, cp.radius, 17);
        Particles gpu = cpu;
        const TerrainContact tc(cp);
        tc.applyRebound(&hf, box, cpu);

        ComputeContext ctx;
        GpuParticleState state(ctx.gl());
        state.upload(gpu);
        GpuContact gc(ctx, cp, &hf, box);
        gc.applyRebound(state);
        state.download(gpu);
        const float scale = cp.kStiff * cp.radius;  // the spring at full penetration
        double maxDa = 0.0;
        std::size_t pushed = 0;
        for (std::size_t i = 0; i < cpu.size(); ++i) {
            const double d = std::max({std::fabs(gpu.ax[i] - cpu.ax[i]), std::fabs(gpu.ay[i] - cpu.ay[i]),
                                       std::fabs(gpu.az[i] - cpu.az[i])});
            maxDa = std::max(maxDa, d);
        }
        // the rebound acts on many of them: the comparison is not of untouched accelerations
        const Particles before = scatter(hf, box, cp.radius, 17);
        for (std::size_t i = 0; i < cpu.size(); ++i)
            pushed += std::fabs(cpu.ay[i] - before.ay[i]) > 1.f ? 1 : 0;
        EXPECT_GT(pushed, cpu.size() / 5);
        EXPECT_LT(maxDa / scale, 1e-5) << "model " << int(model);

        // the guard, on the same particles as they are
        const std::size_t cpuFixed = tc.guard(&hf, box, cpu);
        const GuardCounts gpuGuard = gc.guard(state);
        state.download(gpu);
        EXPECT_GT(cpuFixed, cpu.size() / 10);
        EXPECT_NEAR(double(gpuGuard.corrected), double(cpuFixed), 2.0);
        EXPECT_EQ(gpuGuard.stillOutside, 0u);
        double maxDx = 0.0, maxDv = 0.0;
        for (std::size_t i = 0; i < cpu.size(); ++i) {
            maxDx = std::max({maxDx, double(std::fabs(gpu.x[i] - cpu.x[i])), double(std::fabs(gpu.y[i] - cpu.y[i])),
                              double(std::fabs(gpu.z[i] - cpu.z[i]))});
            maxDv = std::max({maxDv, double(std::fabs(gpu.vx[i] - cpu.vx[i])),
                              double(std::fabs(gpu.vy[i] - cpu.vy[i])), double(std::fabs(gpu.vz[i] - cpu.vz[i]))});
        }
        EXPECT_LT(maxDx, 1e-5);
        EXPECT_LT(maxDv, 1e-5);
        EXPECT_EQ(tc.countBelow(&hf, box, cpu), 0u);
        EXPECT_EQ(tc.countBelow(&hf, box, gpu), 0u);
    }
}

// A lid under the highest hills (3.2 m against 4.5 m): a particle put back on such a hill is
// over the lid, so some stay outside after the guard. The GPU's count of them (below_terrain,
// summed per step) is TerrainContact::countBelow's after the CPU's guard.
TEST(GpuContact, GuardCountsWhatStaysOutsideAsCountBelow) {
    const Heightfield hf = bumpy();
    WallBox box;
    box.enabled = true;
    box.min[0] = 2.f; box.min[1] = 0.f; box.min[2] = 1.f;
    box.max[0] = 17.f; box.max[1] = 3.2f; box.max[2] = 10.f;
    const ContactParams cp = contactParams(ContactParams::Model::Penalty);
    Particles cpu = scatter(hf, box, cp.radius, 23);
    const TerrainContact tc(cp);
    ComputeContext ctx;
    GpuParticleState state(ctx.gl());
    state.upload(cpu);
    GpuContact gc(ctx, cp, &hf, box);
    const std::size_t cpuFixed = tc.guard(&hf, box, cpu);
    const std::size_t cpuOutside = tc.countBelow(&hf, box, cpu);
    const GuardCounts g = gc.guard(state);
    Particles gpu;
    state.download(gpu);
    EXPECT_GT(cpuOutside, cpu.size() / 20) << "the lid must leave some outside";
    EXPECT_NEAR(double(g.corrected), double(cpuFixed), 2.0);
    EXPECT_NEAR(double(g.stillOutside), double(cpuOutside), 2.0);
    EXPECT_NEAR(double(tc.countBelow(&hf, box, gpu)), double(g.stillOutside), 2.0);
    // a second guard corrects them again (the lid, then the ground) and still counts them
    const GuardCounts again = gc.guard(state);
    EXPECT_NEAR(double(again.stillOutside), double(cpuOutside), 2.0);
}

TEST(GpuContact, BedFrictionIsRefusedByName) {
    ContactParams cp = contactParams(ContactParams::Model::Penalty);
    cp.bed.enabled = true;
    ComputeContext ctx;
    try {
        GpuContact gc(ctx, cp, nullptr, WallBox{});
        FAIL() << "bed friction accepted";
    } catch (const GpuError& e) {
        EXPECT_NE(std::string(e.what()).find("bed friction"), std::string::npos) << e.what();
    }
}
