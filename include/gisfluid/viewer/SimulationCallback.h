#pragma once
/// @file SimulationCallback.h
/// The osg update callback that runs the simulation: each update traversal advances the
/// Simulation by the scene's time.frame_dt (unless paused; a single step advances one frame while
/// paused), runs the frame hooks, then refreshes the fluid and the source marks for the draw.
/// A headless run that renders only some frames turns auto-advance off and calls advanceFrame()
/// itself, so the simulation and the hooks run the same code either way.
#include <osg/NodeCallback>
#include <functional>
#include <vector>

#include "gisfluid/core/Simulation.h"

namespace gisfluid::viewer {

class FluidNode;
class SourceMarkers;

class SimulationCallback : public osg::NodeCallback {
public:
    /// Called after every simulated frame with the number of frames advanced so far.
    using FrameHook = std::function<void(long frame)>;

    SimulationCallback(Simulation& sim, double frameDt, FluidNode* fluid, SourceMarkers* markers);

    void operator()(osg::Node* node, osg::NodeVisitor* nv) override;

    /// Advances one frame (frameDt simulated seconds) and runs the hooks.
    void advanceFrame();
    /// Brings the fluid geometry and the source marks up to date with the simulation.
    void refreshDrawables(bool force = false);

    void setAutoAdvance(bool on) { m_autoAdvance = on; }
    void setPaused(bool p) { m_paused = p; }
    bool paused() const { return m_paused; }
    void requestStep() { m_stepRequested = true; }
    /// Removes the fluid and restarts time (the sources stay), at the next update.
    void requestReset() { m_resetRequested = true; }
    void addFrameHook(FrameHook hook) { m_hooks.push_back(std::move(hook)); }
    long framesAdvanced() const { return m_frames; }
    /// Wall milliseconds spent in this callback (simulation + surface), summed.
    double callbackMs() const { return m_callbackMs; }
    Simulation& simulation() { return m_sim; }
    double frameDt() const { return m_frameDt; }

private:
    Simulation& m_sim;
    double m_frameDt;
    FluidNode* m_fluid;
    SourceMarkers* m_markers;
    std::vector<FrameHook> m_hooks;
    bool m_autoAdvance = true, m_paused = false, m_stepRequested = false, m_resetRequested = false;
    long m_frames = 0;
    double m_callbackMs = 0.0;
};

}  // namespace gisfluid::viewer
