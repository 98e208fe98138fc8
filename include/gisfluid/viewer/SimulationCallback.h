#pragma once
/// @file SimulationCallback.h
/// The osg update callback through which the scene advances the simulation, each update
/// traversal, by the scene's time.frame_dt (unless paused; a single step advances one frame while
/// paused), then shows the newest finished snapshot (the fluid, the source marks).
///
/// In the window the SimulationRunner simulates on its own thread: the callback only asks it for
/// one more frame (SimulationRunner::requestFrame, never blocking) and swaps in the newest
/// complete snapshot, so the window redraws at display rate whatever a step costs. A headless
/// run that renders only some frames turns auto-advance off and calls advanceFrame() itself; it
/// stays synchronous (deterministic), and the snapshot it draws is built when it draws.
#include <osg/NodeCallback>
#include <functional>
#include <memory>
#include <vector>

#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/SimulationRunner.h"

namespace gisfluid::viewer {

class FluidNode;
class SourceMarkers;

class SimulationCallback : public osg::NodeCallback {
public:
    /// Called after every simulated frame with the number of frames advanced so far (on the
    /// simulating thread).
    using FrameHook = SimulationRunner::FrameHook;

    SimulationCallback(SimulationRunner& runner, FluidNode* fluid, SourceMarkers* markers);

    void operator()(osg::Node* node, osg::NodeVisitor* nv) override;

    /// Synchronous: advances one frame (frameDt simulated seconds) and runs the hooks.
    void advanceFrame() { m_runner.advanceFrameNow(); }
    /// Brings the fluid geometry and the source marks up to date with the newest snapshot
    /// (synchronous: takes one of the current state first).
    void refreshDrawables(bool force = false);

    void setAutoAdvance(bool on) { m_autoAdvance = on; }
    /// A solver the update traversal advances itself (ViewerApp's WindowSolver): each update
    /// runs the runner's commands and shows their snapshot (the sources), then calls `update`.
    void setExternalUpdate(std::function<void()> update) { m_external = std::move(update); }
    /// Called with each new snapshot shown (on the render thread), after the fluid and marks.
    void setSnapshotListener(std::function<void(const SimulationSnapshot&)> l) { m_onSnapshot = std::move(l); }
    void setPaused(bool p) { m_runner.setPaused(p); }
    bool paused() const { return m_runner.paused(); }
    void requestStep() { m_runner.requestStep(); }
    /// Removes the fluid and restarts time (the sources stay), before the next frame.
    void requestReset() { m_runner.requestReset(); }
    void addFrameHook(FrameHook hook) { m_runner.addFrameHook(std::move(hook)); }
    long framesAdvanced() const { return m_runner.framesAdvanced(); }
    /// Wall milliseconds spent in this callback on the render thread, summed.
    double callbackMs() const { return m_callbackMs; }
    Simulation& simulation() { return m_runner.simulation(); }
    SimulationRunner& runner() { return m_runner; }
    double frameDt() const { return m_runner.frameDt(); }
    /// The snapshot shown now (null before the first).
    const std::shared_ptr<const SimulationSnapshot>& shown() const { return m_shown; }

private:
    SimulationRunner& m_runner;
    FluidNode* m_fluid;
    SourceMarkers* m_markers;
    std::shared_ptr<const SimulationSnapshot> m_shown;
    std::function<void(const SimulationSnapshot&)> m_onSnapshot;
    bool m_autoAdvance = true;
    std::function<void()> m_external;
    double m_callbackMs = 0.0;
};

}  // namespace gisfluid::viewer
