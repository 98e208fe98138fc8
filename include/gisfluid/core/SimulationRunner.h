#pragma once
/// @file SimulationRunner.h
/// The simulation off the render thread (issue 19). A SimulationRunner owns the only thread that
/// touches the Simulation while it runs: it advances frames, runs the frame hooks (progress, GIS
/// recorder), builds the water surface, and publishes each finished frame as an immutable
/// SimulationSnapshot (particles, surface mesh, sources, counters of one and the same step). The
/// render thread never waits for a step: each display frame it asks for one more frame of
/// simulated time (requestFrame, never blocking) and draws the newest complete snapshot (latest).
/// Pause, single step, reset and the sources' edits cross as commands, run between two frames.
///
/// Synchronous mode (never start()): the caller's thread does the same work with
/// advanceFrameNow() and publishNow(), so a headless run stays deterministic and one code path
/// builds what is drawn either way.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "gisfluid/core/Footprint.h"
#include "gisfluid/core/MarchingCubes.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/SurfaceLod.h"

namespace gisfluid {

/// One finished frame, as the render thread sees it. Everything in it comes from the same step.
struct SimulationSnapshot {
    std::uint64_t serial = 0;  ///< 1, 2, ... one per published snapshot
    long frame = 0;            ///< frames advanced when it was taken
    double time = 0.0;         ///< simulated time (s)
    std::uint64_t steps = 0;   ///< solver steps taken
    std::vector<float> x, y, z;  ///< particle positions (world metres)
    std::vector<float> speed;    ///< particle speeds (m/s), for the water's speed colours
    bool hasMesh = false;        ///< the surface was built from exactly these particles
    SurfaceMesh mesh;
    /// Its far levels (SurfaceLod.h: cubes of kSurfaceLevelCells surface cells), built with it.
    std::vector<SurfaceLevel> levels;
    /// The largest depth each DEM cell has held since setFootprintWanted(true) (or the last
    /// reset), when it was wanted and there is terrain.
    bool hasFootprint = false;
    FootprintRaster footprint;
    std::vector<Emitter> sources;
    SimulationCounters counters;
    StageTimes stageMs;
    /// Simulated seconds per wall second over the last second or so (0 until measured).
    double simRate = 0.0;
    std::size_t size() const { return x.size(); }
};

/// The far levels' cubes, in Marching Cubes cells: a view draws the coarsest whose cube is no
/// wider than a pixel there (viewer::FluidNode), so the picture is the fine surface's.
inline const std::vector<float>& surfaceLevelCells() {
    static const std::vector<float> cells{4.f, 16.f, 64.f};
    return cells;
}

/// How often the window's own recordings (the footprint, key o's rasters when no output was
/// named) sample the run: every kWindowRecordSeconds of simulated time, or every frame where
/// frames are that long. Why not every frame: their depth pass (DepthGrid::computeSurface)
/// costs more than a step of a thin flow, and a flood map's arrival times need no finer step.
constexpr double kWindowRecordSeconds = 0.1;
inline long windowRecordEvery(double frameDt) {
    return frameDt > 0.0 ? std::max(1L, long(std::floor(kWindowRecordSeconds / frameDt + 1e-9))) : 1L;
}

class SimulationRunner {
public:
    using FrameHook = std::function<void(long frame)>;
    using Command = std::function<void(Simulation&)>;

    SimulationRunner(Simulation& sim, double frameDt);
    ~SimulationRunner();
    SimulationRunner(const SimulationRunner&) = delete;
    SimulationRunner& operator=(const SimulationRunner&) = delete;

    /// The surface each snapshot carries (null: none, only particles). Either thread, any time.
    void setSurface(const MarchingCubesSettings* settings);
    void setMeshWanted(bool on) { m_meshWanted.store(on); }
    bool meshWanted() const { return m_meshWanted.load(); }
    /// From the next frame on, every frame's depths are kept in a FootprintTracker and each
    /// snapshot carries them (a terrain's only; a reset forgets them). Once on it stays on:
    /// hiding the footprint does not lose what it has gathered. Either thread, any time.
    void setFootprintWanted() { m_footprintWanted.store(true); }
    bool footprintWanted() const { return m_footprintWanted.load(); }
    /// Runs on the simulating thread after every frame. Add before start().
    void addFrameHook(FrameHook hook) { m_hooks.push_back(std::move(hook)); }
    /// The simulation stops advancing after @p maxFrames frames (< 0: no limit) or once it has
    /// reached @p maxSeconds (<= 0: no limit); finished() then turns true.
    void setLimits(long maxFrames, double maxSeconds);

    // ---- threaded ----
    void start();
    /// Ends the thread after the frame in flight, then runs the commands still queued (on the
    /// caller's thread) and publishes; the Simulation is the caller's again.
    void stop();
    /// As stop(), but the frame in flight ends at its next whole step, as Ctrl-C ends it (the
    /// state after that step is kept, the frame's hooks run on it): a window closed while a
    /// frame of 100k particles takes seconds closes at once, not after it.
    void stopNow();
    bool running() const { return m_thread.joinable(); }
    /// One more frame of simulated time is wanted (the display drew one). Never blocks: at
    /// most two frames are owed, so a slow solver runs flat out and the window does not wait.
    void requestFrame();
    /// A target rate of simulated seconds per wall second (keys [ and ]): requestFrame() then
    /// owes the frames that the wall time since its last call is worth at that rate, instead of
    /// one a call, with no backlog (at most the frames of one call and two more are owed: a
    /// solver slower than the target runs flat out, as before). <= 0: one frame a drawn frame
    /// (the display's pace, the default).
    void setTargetRate(double simSecondsPerWallSecond);
    double targetRate() const { return m_targetRate.load(); }

    // ---- commands (both modes: run before the next frame) ----
    void setPaused(bool p);
    bool paused() const { return m_paused.load(); }
    /// One frame while paused.
    void requestStep();
    void requestReset();
    void post(Command c);

    // ---- synchronous ----
    /// Runs the queued commands, one frame and the hooks on the calling thread.
    void advanceFrameNow();
    /// Runs the queued commands and publishes the current state (with its surface when wanted).
    void publishNow();

    /// Frames the solver's thread advanced without publishing them: another owed frame
    /// followed, due within a display frame at 60 Hz (this one took under kSkipPublishSeconds),
    /// and the last snapshot was under kMaxUnpublishedSeconds old, so the display would not
    /// have drawn it.
    long framesUnpublished() const { return m_framesUnpublished.load(); }
    static constexpr double kSkipPublishSeconds = 1.0 / 60.0;
    static constexpr double kMaxUnpublishedSeconds = 1.0 / 30.0;

    /// The newest complete snapshot (null before the first). Never blocks on a step.
    std::shared_ptr<const SimulationSnapshot> latest() const;
    long framesAdvanced() const { return m_frames.load(); }
    bool finished() const { return m_finished.load(); }
    Simulation& simulation() { return m_sim; }
    double frameDt() const { return m_frameDt; }

private:
    void loop();
    void runCommands();
    void advanceOne();
    void publish();
    bool limitReached() const;

    Simulation& m_sim;
    double m_frameDt;
    std::vector<FrameHook> m_hooks;
    std::unique_ptr<MarchingCubes> m_mc;
    MarchingCubesSettings m_mcSettings;
    bool m_mcChanged = false;
    std::atomic<bool> m_meshWanted{false};
    std::atomic<bool> m_footprintWanted{false};
    std::unique_ptr<FootprintTracker> m_footprint;  // the simulating thread's

    mutable std::mutex m_mutex;  // guards the queue, the owed frames, the snapshot pointers
    std::condition_variable m_wake;
    std::deque<Command> m_commands;
    int m_owed = 0;
    std::atomic<double> m_targetRate{0.0};
    double m_credit = 0.0;  // frames owed by the target rate, not yet whole (under the mutex)
    std::chrono::steady_clock::time_point m_lastRequest{};  // none: the epoch
    bool m_quit = false;
    std::shared_ptr<const SimulationSnapshot> m_latest;
    std::shared_ptr<SimulationSnapshot> m_spare;  // reused when the render thread let go of it
    std::thread m_thread;

    std::atomic<bool> m_paused{false}, m_finished{false};
    std::atomic<bool> m_cut{false};  // stopNow(): the Simulation's cut flag
    std::atomic<long> m_framesUnpublished{0};
    std::atomic<long> m_frames{0};
    long m_maxFrames = -1;
    double m_maxSeconds = -1.0;
    std::uint64_t m_serial = 0;
    // the simulation's rate, measured over about a second of wall time
    double m_rateWall0 = -1.0, m_rateSim0 = 0.0, m_rate = 0.0;
};

}  // namespace gisfluid
