#include "gisfluid/viewer/SimulationCallback.h"

#include <chrono>

#include "gisfluid/viewer/FluidNode.h"
#include "gisfluid/viewer/SourceMarkers.h"

namespace gisfluid::viewer {

SimulationCallback::SimulationCallback(Simulation& sim, double frameDt, FluidNode* fluid,
                                       SourceMarkers* markers)
    : m_sim(sim), m_frameDt(frameDt), m_fluid(fluid), m_markers(markers) {}

void SimulationCallback::advanceFrame() {
    m_sim.advance(m_frameDt);
    ++m_frames;
    for (const FrameHook& hook : m_hooks) hook(m_frames);
}

void SimulationCallback::refreshDrawables(bool force) {
    if (m_fluid) m_fluid->update(force);
    if (m_markers) m_markers->update();
}

void SimulationCallback::operator()(osg::Node* node, osg::NodeVisitor* nv) {
    const auto t0 = std::chrono::steady_clock::now();
    bool force = false;
    if (m_resetRequested) {
        m_resetRequested = false;
        m_sim.reset();
        force = true;
    }
    if (m_autoAdvance && (!m_paused || m_stepRequested)) advanceFrame();
    m_stepRequested = false;
    refreshDrawables(force);
    m_callbackMs += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    traverse(node, nv);
}

}  // namespace gisfluid::viewer
