/// @file SimulationRunner.cpp
/// The solver thread and its snapshots (see SimulationRunner.h).
#include "gisfluid/core/SimulationRunner.h"

#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdlib>

#ifdef _OPENMP
#include <omp.h>
#endif
#ifdef __linux__
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

#include "gisfluid/core/Timer.h"

namespace gisfluid {

namespace {
double wallSeconds() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

SimulationRunner::SimulationRunner(Simulation& sim, double frameDt) : m_sim(sim), m_frameDt(frameDt) {
    m_sim.setCutFlag(&m_cut);
}

SimulationRunner::~SimulationRunner() {
    stop();
    m_sim.setCutFlag(nullptr);
}

void SimulationRunner::setSurface(const MarchingCubesSettings* settings) {
    std::lock_guard<std::mutex> lock(m_mutex);
    if (settings) {
        m_mcSettings = *settings;
        m_mcChanged = true;
    }
    m_meshWanted.store(settings != nullptr);
}

void SimulationRunner::setLimits(long maxFrames, double maxSeconds) {
    m_maxFrames = maxFrames;
    m_maxSeconds = maxSeconds;
}

bool SimulationRunner::limitReached() const {
    if (m_maxFrames >= 0 && m_frames.load() >= m_maxFrames) return true;
    if (m_maxSeconds > 0.0 && m_sim.time() >= m_maxSeconds - 1e-9) return true;
    return m_sim.stopRequested();
}

void SimulationRunner::start() {
    if (m_thread.joinable()) return;
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        m_quit = false;
    }
    publish();  // the first frame has something to draw at once
    m_thread = std::thread([this] { loop(); });
}

void SimulationRunner::stop() {
    if (!m_thread.joinable()) return;
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        m_quit = true;
    }
    m_wake.notify_all();
    m_thread.join();
    // what was asked during the last step (a source clicked) is not lost: it runs now, on the
    // caller's thread, whose simulation it is again
    runCommands();
    publish();
}

void SimulationRunner::stopNow() {
    if (!m_thread.joinable()) return;
    m_cut.store(true);
    stop();
    m_cut.store(false);  // the simulation is the caller's again, whole steps and frames
}

void SimulationRunner::requestFrame() {
    const double target = m_targetRate.load();
    const auto now = std::chrono::steady_clock::now();
    if (m_paused.load()) {
        std::lock_guard<std::mutex> lock(m_mutex);
        m_lastRequest = {};  // resuming owes nothing for the pause
        return;
    }
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        if (target > 0.0) {
            // the wall time since the last call, at the target rate, in frames; a first call
            // (or the first after a pause) owes one, so the water moves at once
            const double wall = m_lastRequest.time_since_epoch().count() == 0
                                    ? m_frameDt / target
                                    : std::chrono::duration<double>(now - m_lastRequest).count();
            m_lastRequest = now;
            const double add = target * std::min(wall, 1.0) / m_frameDt;
            m_credit += add;
            const int whole = int(std::min(m_credit, 1e6));
            m_credit -= whole;
            const int cap = 2 + int(add);  // no backlog beyond this call's frames and two more
            m_owed = std::min(cap, m_owed + whole);
        } else if (m_owed < 2) {
            ++m_owed;
        }
    }
    m_wake.notify_one();
}

void SimulationRunner::setTargetRate(double r) {
    std::lock_guard<std::mutex> lock(m_mutex);
    m_targetRate.store(r > 0.0 && std::isfinite(r) ? r : 0.0);
    m_credit = 0.0;
    m_lastRequest = {};
}

void SimulationRunner::setPaused(bool p) { m_paused.store(p); }

void SimulationRunner::requestStep() {
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        m_owed = 1;
    }
    m_wake.notify_one();
}

void SimulationRunner::requestReset() {
    post([this](Simulation& s) {
        s.reset();
        if (m_footprint) m_footprint->clear();  // the water it measured is gone
    });
}

void SimulationRunner::post(Command c) {
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        m_commands.push_back(std::move(c));
    }
    m_wake.notify_one();
}

void SimulationRunner::runCommands() {
    std::deque<Command> todo;
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        todo.swap(m_commands);
    }
    for (Command& c : todo) c(m_sim);
}

void SimulationRunner::advanceOne() {
    m_sim.advance(m_frameDt);
    // the footprint samples every windowRecordEvery frames, and at once when first asked for
    const long next = m_frames.load() + 1;
    if (m_footprintWanted.load() && m_sim.terrain() && (!m_footprint || next % windowRecordEvery(m_frameDt) == 0)) {
        ScopedTimer timer(m_sim.stageMs().results);
        if (!m_footprint) m_footprint = std::make_unique<FootprintTracker>(*m_sim.terrain());
        m_footprint->update(m_sim.particles(), m_sim.particleRadius(), double(m_sim.particleVolume()),
                            m_sim.supportRadius());
    }
    const long f = m_frames.fetch_add(1) + 1;
    for (const FrameHook& hook : m_hooks) hook(f);
    if (limitReached()) m_finished.store(true);
}

void SimulationRunner::advanceFrameNow() {
    runCommands();
    advanceOne();
}

void SimulationRunner::publishNow() {
    runCommands();
    publish();
}

void SimulationRunner::publish() {
    std::shared_ptr<SimulationSnapshot> s;
    bool rebuildMc = false;
    MarchingCubesSettings mc;
    {
        std::lock_guard<std::mutex> lock(m_mutex);
        // reuse the spare buffers once the render thread has let go of them
        if (m_spare && m_spare.use_count() == 1) s = std::move(m_spare);
        m_spare.reset();
        rebuildMc = m_mcChanged;
        mc = m_mcSettings;
        m_mcChanged = false;
    }
    if (!s) s = std::make_shared<SimulationSnapshot>();
    const Particles& p = m_sim.particles();
    s->serial = ++m_serial;
    s->frame = m_frames.load();
    s->time = m_sim.time();
    s->steps = m_sim.counters().steps;
    s->x.assign(p.x.begin(), p.x.end());
    s->y.assign(p.y.begin(), p.y.end());
    s->z.assign(p.z.begin(), p.z.end());
    s->speed.resize(p.x.size());
    for (std::size_t i = 0; i < s->speed.size(); ++i)
        s->speed[i] = std::sqrt(p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
    s->sources = m_sim.sources();
    s->hasFootprint = m_footprint != nullptr;
    if (m_footprint) s->footprint = m_footprint->raster();  // the spare's buffer reused
    s->hasMesh = false;
    s->levels.clear();
    if (rebuildMc || (!m_mc && m_meshWanted.load())) m_mc = std::make_unique<MarchingCubes>(mc);
    if (m_meshWanted.load() && m_mc) {
        if (s->x.empty()) {
            s->mesh.clear();  // no water, no surface pass
        } else {
            ScopedTimer timer(m_sim.stageMs().surface);
            m_mc->extract(s->x.data(), s->y.data(), s->z.data(), s->x.size(), s->mesh);
            std::vector<float> cells;
            for (float k : surfaceLevelCells()) cells.push_back(k * mc.cellSize);
            s->levels = surfaceLevels(s->mesh, cells);
        }
        s->hasMesh = true;
    }
    s->counters = m_sim.counters();
    s->stageMs = m_sim.stageMs();
    // the rate: simulated seconds over wall seconds, refreshed about once a second
    const double now = wallSeconds();
    if (m_rateWall0 < 0.0 || m_sim.time() < m_rateSim0) {
        m_rateWall0 = now;
        m_rateSim0 = m_sim.time();
    } else if (now - m_rateWall0 >= 1.0) {
        m_rate = (m_sim.time() - m_rateSim0) / (now - m_rateWall0);
        m_rateWall0 = now;
        m_rateSim0 = m_sim.time();
    }
    s->simRate = m_rate;
    std::lock_guard<std::mutex> lock(m_mutex);
    m_spare = std::const_pointer_cast<SimulationSnapshot>(m_latest);
    m_latest = std::move(s);
}

std::shared_ptr<const SimulationSnapshot> SimulationRunner::latest() const {
    std::lock_guard<std::mutex> lock(m_mutex);
    return m_latest;
}

void SimulationRunner::loop() {
#ifdef _OPENMP
    // The render thread keeps a core: the solver's parallel loops use the others (all of them
    // when OMP_NUM_THREADS says so, or on one core).
    if (!std::getenv("OMP_NUM_THREADS")) omp_set_num_threads(std::max(1, omp_get_num_procs() - 1));
#endif
#ifdef __linux__
    // ... and the display goes first when the cores are contended: the solver takes what the
    // drawing leaves (Linux's nice value is per thread; OpenMP's workers inherit it).
    setpriority(PRIO_PROCESS, pid_t(syscall(SYS_gettid)), 10);
#endif
    double lastPublish = -1.0;
    for (;;) {
        bool work = false;
        {
            std::unique_lock<std::mutex> lock(m_mutex);
            m_wake.wait(lock, [&] { return m_quit || !m_commands.empty() || (m_owed > 0 && !m_finished.load()); });
            if (m_quit) return;
            if (m_owed > 0 && !m_finished.load()) {
                --m_owed;
                work = true;
            }
        }
        runCommands();  // between two frames: the state a command sees is a whole step's
        const double started = wallSeconds();
        if (work) advanceOne();
        // A frame that another owed frame follows is not published when that one will be done
        // within a display frame (this one took under kSkipPublishSeconds) and the last snapshot
        // is under kMaxUnpublishedSeconds old: the display would draw the next one instead, and
        // a snapshot's surface costs as much as many steps of a small flood. The frame hooks
        // and the counters still see every frame (the footprint, its samples).
        bool more = false;
        {
            std::lock_guard<std::mutex> lock(m_mutex);
            more = work && m_owed > 0 && !m_finished.load() && m_commands.empty();
        }
        const double now = wallSeconds();
        if (more && now - started < kSkipPublishSeconds && lastPublish >= 0.0 &&
            now - lastPublish < kMaxUnpublishedSeconds) {
            m_framesUnpublished.fetch_add(1);
            continue;
        }
        publish();
        lastPublish = wallSeconds();
    }
}

}  // namespace gisfluid
