// The simulation off the render thread (issue 19): every snapshot is one step's (its surface is
// the surface of its own particles), the render side's calls never wait for a step in flight,
// commands run between frames, the limits hold, and the synchronous mode is the plain loop to
// the bit.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <future>
#include <thread>

#include "gisfluid/core/MarchingCubes.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/SimulationRunner.h"
#include "gisfluid/core/SyntheticTerrain.h"

using namespace gisfluid;

namespace {

std::shared_ptr<const Heightfield> bowl() {
    SyntheticTerrain s;
    s.type = "bowl";
    s.sizeX = 20;
    s.sizeZ = 20;
    s.depth = 4;
    return std::make_shared<const Heightfield>(makeSyntheticTerrain(s));
}

/// A block of water at rest in the bowl: `side` m square (576 particles at 6 m), 2 m deep.
std::unique_ptr<Simulation> poolSimulation(const std::shared_ptr<const Heightfield>& t, double side = 6.0) {
    Scene scene;
    scene.fluid.particleRadius = 0.25;
    scene.fluid.method = "wcsph";
    auto sim = std::make_unique<Simulation>(resolveConfig(scene, t.get()), t);
    BlockSpec b;
    b.min[0] = 10 - side / 2; b.min[1] = 1; b.min[2] = 10 - side / 2;
    b.max[0] = 10 + side / 2; b.max[1] = 3; b.max[2] = 10 + side / 2;
    sim->addBlock(b);
    return sim;
}

MarchingCubesSettings surfaceOf(const Simulation& sim) {
    MarchingCubesSettings s;
    s.cellSize = sim.particleRadius();
    s.supportRadius = sim.supportRadius();
    s.particleMass = sim.particleMass();
    s.isoDensity = 0.5f * sim.restDensity();
    return s;
}

}  // namespace

TEST(SimulationRunner, EverySnapshotsSurfaceIsTheSurfaceOfItsOwnParticles) {
    auto t = bowl();
    auto sim = poolSimulation(t);
    const MarchingCubesSettings mc = surfaceOf(*sim);
    SimulationRunner runner(*sim, 1.0 / 30.0);
    runner.setSurface(&mc);
    runner.setLimits(12, -1.0);
    runner.start();
    MarchingCubes check(mc);
    SurfaceMesh again;
    std::uint64_t lastSerial = 0;
    int distinct = 0;
    long lastFrame = -1;
    // the render loop at a 60 Hz display's pace: ask for a frame, draw the newest snapshot
    // (the solver skips publishing a frame that the next would replace within a display frame)
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (!runner.finished() && std::chrono::steady_clock::now() < deadline) {
        runner.requestFrame();
        std::this_thread::sleep_for(std::chrono::milliseconds(16));
        const auto s = runner.latest();
        ASSERT_TRUE(s);
        if (s->serial == lastSerial) continue;
        EXPECT_GT(s->serial, lastSerial);
        EXPECT_GE(s->frame, lastFrame);
        lastSerial = s->serial;
        lastFrame = s->frame;
        ++distinct;
        ASSERT_TRUE(s->hasMesh);
        check.extract(s->x.data(), s->y.data(), s->z.data(), s->size(), again);
        ASSERT_EQ(again.triangleCount(), s->mesh.triangleCount()) << "frame " << s->frame;
        ASSERT_EQ(again.positions, s->mesh.positions) << "frame " << s->frame;
    }
    runner.stop();
    EXPECT_TRUE(runner.finished());
    EXPECT_EQ(runner.framesAdvanced(), 12);  // the limit, not one frame more
    EXPECT_GE(distinct, 3);
    // after stop() the simulation is the caller's again, at the 12th frame
    EXPECT_NEAR(sim->time(), 12.0 / 30.0, 1e-9);
}

TEST(SimulationRunner, TheRenderSidesCallsNeverWaitForAStepInFlight) {
    auto t = bowl();
    auto sim = poolSimulation(t);
    SimulationRunner runner(*sim, 1.0 / 30.0);
    std::promise<void> release;
    std::shared_future<void> released = release.get_future().share();
    std::atomic<bool> inFrame{false};
    runner.addFrameHook([&](long f) {
        if (f == 1) {
            inFrame.store(true);
            released.wait_for(std::chrono::seconds(20));  // a step that takes as long as the test wants
        }
    });
    runner.start();
    runner.requestFrame();
    while (!inFrame.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    // the first frame is in flight and will stay so until released: none of these may wait for it
    for (int i = 0; i < 200; ++i) {
        runner.requestFrame();
        EXPECT_TRUE(runner.latest());
        runner.post([](Simulation&) {});
        runner.setPaused(i % 2 == 1);
        runner.requestStep();
    }
    runner.setPaused(false);
    EXPECT_EQ(released.wait_for(std::chrono::seconds(0)), std::future_status::timeout)
        << "the calls returned only after the step";
    EXPECT_EQ(runner.framesAdvanced(), 1);  // still in frame 1 (the hook runs after its advance)
    release.set_value();
    runner.stop();
}

// stopNow() (a window closed): the frame in flight ends at its next whole step, as Ctrl-C ends
// it, instead of running to its end; the frame's hooks run on that state, and the simulation is
// the caller's again, with whole frames. stop() lets the frame finish.
TEST(SimulationRunner, StopNowEndsTheFrameInFlightAtItsNextStep) {
    const double frame = 100.0;  // thousands of steps: seconds of work
    for (const bool now : {true, false}) {
        auto t = bowl();
        auto sim = poolSimulation(t);
        SimulationRunner runner(*sim, now ? frame : 3.0);  // stop(): about 0.2 s of steps, in flight
        std::atomic<int> hooks{0};
        runner.addFrameHook([&](long) { hooks.fetch_add(1); });
        runner.start();
        runner.requestFrame();
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
        const auto t0 = std::chrono::steady_clock::now();
        if (now) runner.stopNow(); else runner.stop();
        const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::printf("%s: the frame ended at t = %.4g s after %llu steps, %.3f s after the call\n",
                    now ? "stopNow" : "stop", sim->time(), (unsigned long long)sim->counters().steps, waited);
        EXPECT_EQ(hooks.load(), 1);
        EXPECT_EQ(runner.framesAdvanced(), 1);
        if (now) {
            EXPECT_GT(sim->time(), 0.0);
            EXPECT_LT(sim->time(), 0.5 * frame);  // cut short, at a step's end
            // whole frames again: the cut flag is down
            const double t1 = sim->time();
            sim->advance(1.0 / 30.0);
            EXPECT_NEAR(sim->time(), t1 + 1.0 / 30.0, 1e-9);
        } else {
            EXPECT_NEAR(sim->time(), 3.0, 1e-9);  // the frame in flight ran to its end
        }
        EXPECT_EQ(sim->counters().nanParticles, 0u);
    }
}

TEST(SimulationRunner, CommandsRunBetweenFramesOnTheSimulatingThread) {
    auto t = bowl();
    auto sim = poolSimulation(t);
    SimulationRunner runner(*sim, 1.0 / 30.0);
    std::thread::id simThread;
    runner.addFrameHook([&](long) { simThread = std::this_thread::get_id(); });
    runner.start();
    std::atomic<bool> ran{false};
    std::thread::id commandThread;
    runner.post([&](Simulation& s) {
        s.addSourceLocal(10.f, 10.f, 0.5);
        commandThread = std::this_thread::get_id();
        ran.store(true);
    });
    runner.requestFrame();
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (std::chrono::steady_clock::now() < deadline) {
        const auto s = runner.latest();
        if (ran.load() && s && s->sources.size() == 1 && s->frame >= 1) break;
        runner.requestFrame();
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    runner.stop();
    ASSERT_TRUE(ran.load());
    EXPECT_EQ(runner.latest()->sources.size(), 1u);
    EXPECT_EQ(commandThread, simThread);
    EXPECT_NE(commandThread, std::this_thread::get_id());
}

TEST(SimulationRunner, SynchronousModeIsThePlainLoopToTheBit) {
    auto t = bowl();
    auto a = poolSimulation(t);
    auto b = poolSimulation(t);
    SimulationRunner runner(*a, 1.0 / 30.0);
    for (int f = 0; f < 6; ++f) {
        runner.advanceFrameNow();
        b->advance(1.0 / 30.0);
    }
    runner.publishNow();
    const auto s = runner.latest();
    ASSERT_EQ(s->size(), b->particles().size());
    for (std::size_t i = 0; i < s->size(); ++i) {
        ASSERT_EQ(s->x[i], b->particles().x[i]);
        ASSERT_EQ(s->y[i], b->particles().y[i]);
        ASSERT_EQ(s->z[i], b->particles().z[i]);
    }
    EXPECT_EQ(s->steps, b->counters().steps);
    EXPECT_FALSE(s->hasMesh);  // no surface asked for, none built
    EXPECT_EQ(a->stageMs().surface, 0.0);
}

// Keys [ and ]: with a target rate the runner owes the frames that the wall time is worth at that
// rate (simulated seconds per wall second), whatever the display's pace; without one, a frame a
// call. A simulation with no water, so that a frame costs nothing and the owed frames are the
// frames run.
TEST(SimulationRunner, ATargetRatePacesTheSimulatedTimeByTheWallClock) {
    auto t = bowl();
    Scene scene;
    scene.fluid.particleRadius = 0.25;
    Simulation sim(resolveConfig(scene, t.get()), t);
    SimulationRunner runner(sim, 1.0 / 30.0);
    runner.start();
    auto drive = [&](double seconds) {  // requestFrame at ~200 Hz, as a fast display would
        const long f0 = runner.framesAdvanced();
        const auto t0 = std::chrono::steady_clock::now();
        long calls = 0;
        while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < seconds) {
            runner.requestFrame();
            ++calls;
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(50));  // the last owed frames run
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return std::make_pair(double(runner.framesAdvanced() - f0) / 30.0 / wall, calls);
    };
    runner.setTargetRate(0.5);
    const double slow = drive(1.0).first;
    runner.setTargetRate(4.0);
    const double fast = drive(1.0).first;
    runner.setTargetRate(0.0);
    const long f0 = runner.framesAdvanced();
    const long calls = drive(0.3).second;
    const long plain = runner.framesAdvanced() - f0;
    runner.stop();
    EXPECT_NEAR(slow, 0.5, 0.1) << "simulated seconds per wall second at a target of 0.5";
    EXPECT_NEAR(fast, 4.0, 0.6) << "at a target of 4";
    EXPECT_GE(plain, calls - 2) << "without a target: a frame a call";
    EXPECT_LE(plain, calls + 2);
    EXPECT_EQ(runner.targetRate(), 0.0);
}

// A frame that the next owed frame replaces within a display frame is not published (its
// surface would never be drawn): with many frames owed a request and frames of a few ms, the
// snapshots are fewer than the frames, the last frame is still published, and each snapshot's
// surface is its own particles'. Frames slower than a display frame are each published.
TEST(SimulationRunner, AFrameTheNextReplacesWithinADisplayFrameIsNotPublished) {
    for (const bool slow : {false, true}) {
        auto t = bowl();
        // a 3 m pool (144 particles): its frames stay well under a display frame even in the
        // sanitizer build beside another test (the 6 m pool's reached it there: 8 of 60 skipped)
        auto sim = poolSimulation(t, 3.0);
        const MarchingCubesSettings mc = surfaceOf(*sim);
        SimulationRunner runner(*sim, 1.0 / 300.0);  // a step or two a frame: well under 1/60 s
        runner.setSurface(&mc);
        runner.setLimits(slow ? 12 : 60, -1.0);
        if (slow)  // each frame over a display frame (1/60 s)
            runner.addFrameHook([](long) { std::this_thread::sleep_for(std::chrono::milliseconds(25)); });
        runner.setTargetRate(10.0);  // 3000 frames a wall second: every request owes its cap
        runner.start();
        MarchingCubes check(mc);
        SurfaceMesh again;
        std::uint64_t lastSerial = 0;
        int published = 0;
        const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
        while (!runner.finished() && std::chrono::steady_clock::now() < deadline) {
            runner.requestFrame();
            std::this_thread::sleep_for(std::chrono::milliseconds(16));
            const auto s = runner.latest();
            if (!s || s->serial == lastSerial) continue;
            lastSerial = s->serial;
            ++published;
            check.extract(s->x.data(), s->y.data(), s->z.data(), s->size(), again);
            ASSERT_EQ(again.positions, s->mesh.positions) << "frame " << s->frame;
        }
        runner.stop();
        const long frames = runner.framesAdvanced();
        std::printf("%s frames: %ld advanced, %ld not published, %d snapshots seen\n", slow ? "slow" : "fast", frames,
                    runner.framesUnpublished(), published);
        EXPECT_EQ(runner.latest()->frame, frames) << "the last frame is published";
        if (slow) {
            EXPECT_EQ(runner.framesUnpublished(), 0);
        } else {
            EXPECT_GT(runner.framesUnpublished(), frames / 4);  // 57 of 60 here
        }
    }
}
