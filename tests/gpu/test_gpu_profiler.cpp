// The GPU pass profiler (GpuProfiler): GL_TIMESTAMP queries around each dispatch and timed copy,
// summed per pass. Checked against what the GL was really asked to do: the dispatches are
// counted independently by a wrapper put into the context's entry-point table, the passes a
// wcsph step runs are known from its code, and the GPU time cannot exceed the wall time of the
// steps measured around them with glFinish.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <set>
#include <string>

#include "gisfluid/core/Scene.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/gpu/GpuProfiler.h"
#include "gisfluid/gpu/GpuSimulation.h"
#include "gisfluid/gpu/ShaderSources.h"

using namespace gisfluid;
using namespace gisfluid::gpu;

namespace {

// The real entry points, and how often they were called through the wrappers below.
PFNGLDISPATCHCOMPUTEPROC g_dispatch = nullptr;
PFNGLQUERYCOUNTERPROC g_queryCounter = nullptr;
PFNGLGENQUERIESPROC g_genQueries = nullptr;
int g_dispatches = 0, g_queryCounters = 0, g_genQueryCalls = 0;

void APIENTRY countingDispatch(GLuint x, GLuint y, GLuint z) {
    ++g_dispatches;
    g_dispatch(x, y, z);
}
void APIENTRY countingQueryCounter(GLuint id, GLenum target) {
    ++g_queryCounters;
    g_queryCounter(id, target);
}
void APIENTRY countingGenQueries(GLsizei n, GLuint* ids) {
    ++g_genQueryCalls;
    g_genQueries(n, ids);
}

/// Routes the context's dispatches and queries through the counters (the table is the one
/// every pass of the context calls through).
void countCalls(ComputeContext& ctx) {
    GlApi& gl = const_cast<GlApi&>(ctx.gl());
    g_dispatch = gl.DispatchCompute;
    g_queryCounter = gl.QueryCounter;
    g_genQueries = gl.GenQueries;
    gl.DispatchCompute = &countingDispatch;
    gl.QueryCounter = &countingQueryCounter;
    gl.GenQueries = &countingGenQueries;
    g_dispatches = g_queryCounters = g_genQueryCalls = 0;
}

/// 8 x 10 x 8 = 640 particles (r = 2 cm) at rest in a tank, wcsph, a free-slip floor.
Scene tank() {
    Scene sc;
    sc.fluid.particleRadius = 0.02;
    sc.fluid.method = "wcsph";
    sc.terrain.bedFriction = "none";
    sc.box.enabled = true;
    sc.box.min[0] = sc.box.min[1] = sc.box.min[2] = 0.0;
    sc.box.max[0] = 0.6;
    sc.box.max[1] = 1.0;
    sc.box.max[2] = 0.32;
    BlockSpec b;
    b.max[0] = 0.32;
    b.max[1] = 0.4;
    b.max[2] = 0.32;
    sc.blocks.push_back(b);
    return sc;
}

/// The scan's levels for `count` values (GpuScan: blocks of 256, their totals scanned again).
int scanLevels(std::uint64_t count) {
    int levels = 1;
    while (count > 256) {
        count = (count + 255) / 256;
        ++levels;
    }
    return levels;
}

double nowMs() {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

bool isPass(const std::string& name) { return name.find(".comp") != std::string::npos; }

}  // namespace

TEST(GpuProfiler, TheTimestampCounterIsReadAndAnUnavailableOneStaysOff) {
    ComputeContext ctx;
    GpuProfiler& prof = ctx.profiler();
    const int bits = prof.counterBits();
    std::printf("%s: GL_QUERY_COUNTER_BITS of GL_TIMESTAMP = %d\n", ctx.renderer().c_str(), bits);
    EXPECT_GE(bits, 0);
    EXPECT_FALSE(prof.enabled());  // off by default
    if (bits > 0) {
        EXPECT_TRUE(prof.available());
        EXPECT_TRUE(prof.unavailableReason().empty());
        EXPECT_TRUE(prof.enable(true));
        EXPECT_TRUE(prof.enabled());
        EXPECT_FALSE(prof.enable(false));
        EXPECT_FALSE(prof.enabled());
    } else {
        // the GL allows a context with no clock: the profiler says so and stays off
        EXPECT_FALSE(prof.available());
        EXPECT_NE(prof.unavailableReason().find("GL_QUERY_COUNTER_BITS"), std::string::npos);
        EXPECT_FALSE(prof.enable(true));
        EXPECT_FALSE(prof.enabled());
    }
    // llvmpipe keeps a clock (the figures in docs/performance.md are from it)
    if (ctx.renderer().find("llvmpipe") != std::string::npos) {
        EXPECT_GT(bits, 0);
    }
}

TEST(GpuProfiler, APassIntervalIsThePassesWallTime) {
    // A pass long enough to time by the wall clock (glFinish before and after): its interval
    // between the two timestamps is that time, less only the few calls around the dispatch.
    // (On llvmpipe without the glFinish after each timestamp, waitsForEachPass(), the interval
    // was 0.04 ms of a 2 ms dispatch: the timestamps were written after it had run.)
    ComputeContext ctx;
    GpuProfiler& prof = ctx.profiler();
    if (!prof.enable(true)) FAIL() << prof.unavailableReason();
    const std::string text =
        "layout(local_size_x = 64) in;\n"
        "layout(std430, binding = 0) buffer Out { float o[]; };\n"
        "uniform uint iters;\n"
        "void main() {\n"
        "  float x = float(gl_GlobalInvocationID.x);\n"
        "  for (uint k = 0u; k < iters; ++k) x = x * 0.999 + 0.5;\n"
        "  o[gl_GlobalInvocationID.x] = x;\n"
        "}\n";
    const ComputeProgram loop(ctx.gl(), "loop.comp", text);
    constexpr unsigned kInvocations = 16384;
    GpuBuffer out(ctx.gl());
    out.reserve(kInvocations * 4);
    out.bind(0);
    unsigned iters = 256;
    double wall = 0.0, best = 0.0;
    for (int attempt = 0; attempt < 24; ++attempt) {
        loop.set("iters", iters);
        best = 0.0;
        for (int rep = 0; rep < 3; ++rep) {
            prof.reset();
            ctx.finish();
            const double t0 = nowMs();
            loop.run(kInvocations, 64);
            ctx.finish();
            wall = nowMs() - t0;
            prof.collect();
            ASSERT_EQ(prof.totals().size(), 1u);
            EXPECT_EQ(prof.totals()[0].name, "loop.comp");
            EXPECT_EQ(prof.totals()[0].calls, 1u);
            EXPECT_LE(prof.totalMs(), wall + 0.05);
            best = std::max(best, prof.totalMs() / wall);
        }
        if (wall >= 20.0) break;
        iters *= 2;
    }
    std::printf("%u iterations: %.2f ms wall, the interval at best %.1f %% of it (waits for each pass: %d)\n", iters,
                wall, 100.0 * best, int(prof.waitsForEachPass()));
    ASSERT_GE(wall, 20.0) << "the pass never took 20 ms";
    EXPECT_GE(best, 0.8);
}

TEST(GpuProfiler, ItsTotalsAreEveryDispatchOfTheStepsWithinTheirWallTime) {
    ComputeContext ctx;
    const Scene sc = tank();
    const SimulationConfig cfg = resolveConfig(sc, nullptr);
    GpuSimulation sim(ctx, cfg, nullptr);
    // the steps that sort and walk the grid each time (no neighbour list: its steps run
    // grid_refresh instead of the sort, and its builds the list's passes)
    sim.setWcsphListSkin(0.f);
    const std::size_t n = sim.addBlock(sc.blocks[0]);
    ASSERT_EQ(n, 8u * 10u * 8u);
    sim.step(1.0 / 30.0);  // a first step outside the timing (buffers sized)
    GpuProfiler& prof = ctx.profiler();
    const bool on = prof.enable(true);
    countCalls(ctx);
    constexpr int kSteps = 5;
    ctx.finish();
    const double t0 = nowMs();
    for (int s = 0; s < kSteps; ++s) sim.step(1.0 / 30.0);
    ctx.finish();
    const double wallMs = nowMs() - t0;
    prof.collect();
    EXPECT_EQ(prof.pending(), 0u);
    ASSERT_EQ(sim.size(), n);  // nothing left the tank: no compaction ran
    if (!on) {
        // no clock (TheTimestampCounter... says so): nothing may have been recorded
        EXPECT_TRUE(prof.totals().empty());
        EXPECT_EQ(g_queryCounters, 0);
        FAIL() << "the context has no GL_TIMESTAMP counter: " << prof.unavailableReason();
    }
    const std::vector<PassTime> totals = prof.totals();
    // a wcsph step in a tank with a free-slip floor, as GpuSimulation::step and GpuNeighbors::build run it
    const int levels = scanLevels(std::uint64_t(1) << 11);  // the grid's table: 2 n rounded up to a power of 2
    const std::map<std::string, std::uint64_t> perStep = {
        {"clear cell counts (grid)", 1}, {"grid_count.comp", 1},        {"copy cell counts (grid)", 1},
        {"scan_blocks.comp (grid)", std::uint64_t(levels)},             {"scan_add.comp (grid)", std::uint64_t(levels - 1)},
        {"grid_scatter.comp", 1},        {"density.comp", 1},           {"wcsph_pressure.comp", 1},
        {"wcsph_forces.comp", 1},        {"contact_rebound.comp", 1},   {"step_max.comp", 1},
        {"integrate.comp", 1},           {"contact_guard.comp", 1},     {"remove_flag.comp", 1}};
    std::set<std::string> seen;
    double sum = 0.0;
    std::uint64_t passCalls = 0, intervals = 0;
    for (const PassTime& p : totals) {
        std::printf("  %-28s %4llu calls %9.4f ms\n", p.name.c_str(), (unsigned long long)p.calls, p.ms);
        seen.insert(p.name);
        EXPECT_GE(p.ms, 0.0) << p.name;
        EXPECT_GT(p.calls, 0u) << p.name;
        const auto want = perStep.find(p.name);
        if (want == perStep.end()) {
            ADD_FAILURE() << "a pass the step does not run was timed: " << p.name;
        } else {
            EXPECT_EQ(p.calls, kSteps * want->second) << p.name;
        }
        sum += p.ms;
        intervals += p.calls;
        if (isPass(p.name)) passCalls += p.calls;
    }
    for (const auto& w : perStep) EXPECT_TRUE(seen.count(w.first)) << "not timed: " << w.first;
    // every dispatch the GL was asked for is one timed pass call, and each interval two timestamps
    EXPECT_EQ(passCalls, std::uint64_t(g_dispatches));
    EXPECT_EQ(2 * intervals, std::uint64_t(g_queryCounters));
    std::printf("%d steps of %zu particles: %.3f ms of GPU time in %llu intervals, %.3f ms wall\n", kSteps, n, sum,
                (unsigned long long)intervals, wallMs);
    EXPECT_GT(sum, 0.0);
    // the intervals do not overlap (the GL completes commands in order), so their sum is GPU
    // busy time inside the wall time; 0.05 ms of slack per interval for the clocks' granularity
    EXPECT_LE(sum, wallMs + 0.05 * double(intervals));
    EXPECT_DOUBLE_EQ(prof.totalMs(), sum);

    // the stage keys: every timed pass of the step is in one, and the stages sum to the passes
    const StageTimes st = GpuSimulation::stageTimes(totals);
    EXPECT_GT(st.density, 0.0);
    EXPECT_GT(st.neighbors, 0.0);
    EXPECT_NEAR(st.neighbors + st.density + st.pressure + st.forces + st.terrain + st.integrate + st.emit + st.surface,
                sum, 1e-9 * sum);
    EXPECT_EQ(st.render, 0.0);

    // reset forgets the totals; the queries are reused (no new GenQueries for the same work)
    prof.reset();
    EXPECT_TRUE(prof.totals().empty());
    const int gens = g_genQueryCalls;
    sim.step(1.0 / 30.0);
    ctx.finish();
    prof.poll();  // everything finished: poll reads it all without waiting
    EXPECT_EQ(prof.pending(), 0u);
    EXPECT_EQ(g_genQueryCalls, gens);
    std::uint64_t calls = 0;
    for (const PassTime& p : prof.totals()) calls += p.calls;
    EXPECT_EQ(calls, intervals / kSteps);
    prof.enable(false);
}

TEST(GpuProfiler, ADisabledProfilerRecordsNothingAndIssuesNoQuery) {
    ComputeContext ctx;
    const Scene sc = tank();
    GpuSimulation sim(ctx, resolveConfig(sc, nullptr), nullptr);
    sim.addBlock(sc.blocks[0]);
    countCalls(ctx);
    for (int s = 0; s < 3; ++s) sim.step(1.0 / 30.0);
    ctx.finish();
    ctx.profiler().collect();
    EXPECT_GT(g_dispatches, 0);
    EXPECT_EQ(g_queryCounters, 0);
    EXPECT_EQ(g_genQueryCalls, 0);
    EXPECT_TRUE(ctx.profiler().totals().empty());
    EXPECT_EQ(ctx.profiler().pending(), 0u);
    // off again after being on: nothing more is recorded
    if (ctx.profiler().enable(true)) {
        sim.step(1.0 / 30.0);
        ctx.profiler().enable(false);
        ctx.profiler().collect();
        const std::vector<PassTime> once = ctx.profiler().totals();
        EXPECT_FALSE(once.empty());
        const int queries = g_queryCounters;
        sim.step(1.0 / 30.0);
        ctx.profiler().collect();
        EXPECT_EQ(g_queryCounters, queries);
        ASSERT_EQ(ctx.profiler().totals().size(), once.size());
        for (std::size_t i = 0; i < once.size(); ++i) EXPECT_EQ(ctx.profiler().totals()[i].calls, once[i].calls);
    }
}

TEST(GpuProfiler, ManyIntervalsAreReadAsTheyCompleteNotHeldToTheEnd) {
    // more intervals than kPollEvery: the profiler polls by itself, so what completed is read
    // (a GL_QUERY_RESULT_AVAILABLE check, never a wait) and the pending list stays short
    ComputeContext ctx;
    if (!ctx.profiler().enable(true)) FAIL() << ctx.profiler().unavailableReason();
    GpuBuffer b(ctx.gl());
    std::vector<unsigned> ones(1000, 1u);
    b.upload(ones.data(), ones.size());
    GpuScan scan(ctx.gl());
    const std::size_t runs = 3 * GpuProfiler::kPollEvery;
    for (std::size_t i = 0; i < runs; ++i) scan.run(b, 1000);  // 2 levels: 3 dispatches each
    EXPECT_LT(ctx.profiler().pending(), 3 * runs);  // polls ran and read some
    ctx.profiler().collect();
    std::uint64_t calls = 0;
    for (const PassTime& t : ctx.profiler().totals()) calls += t.calls;
    EXPECT_EQ(calls, 3 * runs);
}

TEST(GpuProfiler, EveryPassBelongsToAStageButTheCamerasSample) {
    // a pass added without a stage would vanish from stage_ms
    for (const ShaderSource& s : embeddedShaders()) {
        const std::string name = s.name;
        if (name.size() < 5 || name.substr(name.size() - 5) != ".comp") continue;
        const std::string stage = GpuSimulation::stageOfPass(name);
        if (name == "sample_positions.comp") {
            EXPECT_EQ(stage, "") << name;
        } else if (name == "scan_blocks.comp" || name == "scan_add.comp") {
            // timed with their user: the grid's, the compaction's, the surface's
            EXPECT_EQ(GpuSimulation::stageOfPass(name + " (grid)"), std::string("neighbors"));
            EXPECT_EQ(GpuSimulation::stageOfPass(name + " (compaction)"), std::string("terrain"));
            EXPECT_EQ(GpuSimulation::stageOfPass(name + " (surface)"), std::string("surface"));
        } else {
            EXPECT_NE(stage, "") << name << " is in no stage (GpuSimulation::stageOfPass)";
        }
    }
    EXPECT_EQ(GpuSimulation::stageOfPass("density.comp"), std::string("density"));
    EXPECT_EQ(GpuSimulation::stageOfPass("copy kept values (compaction)"), std::string("terrain"));
    EXPECT_EQ(GpuSimulation::stageOfPass("clear brick table (surface)"), std::string("surface"));
}
