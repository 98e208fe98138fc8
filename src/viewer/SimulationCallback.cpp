#include "gisfluid/viewer/SimulationCallback.h"

#include <chrono>

#include "gisfluid/viewer/FluidNode.h"
#include "gisfluid/viewer/SourceMarkers.h"

namespace gisfluid::viewer {

SimulationCallback::SimulationCallback(SimulationRunner& runner, FluidNode* fluid, SourceMarkers* markers)
    : m_runner(runner), m_fluid(fluid), m_markers(markers) {}

void SimulationCallback::refreshDrawables(bool force) {
    if (!m_runner.running()) m_runner.publishNow();  // synchronous: the state as it is now
    std::shared_ptr<const SimulationSnapshot> s = m_runner.latest();
    if (!s) return;
    if (!force && m_shown && s->serial == m_shown->serial) return;
    m_shown = std::move(s);
    if (m_fluid) m_fluid->update(m_shown, force);
    if (m_markers) m_markers->update(m_shown->sources);
    if (m_onSnapshot) m_onSnapshot(*m_shown);
}

void SimulationCallback::operator()(osg::Node* node, osg::NodeVisitor* nv) {
    const auto t0 = std::chrono::steady_clock::now();
    if (m_external) {
        refreshDrawables();  // the commands (a clicked source, a reset) before the solver's frame
        m_external();
        m_callbackMs += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        traverse(node, nv);
        return;
    }
    if (m_runner.running()) {
        // the display drew a frame: one more frame of simulated time is wanted (never waits)
        if (m_autoAdvance) m_runner.requestFrame();
    } else if (m_autoAdvance && !m_runner.paused()) {
        advanceFrame();
    }
    refreshDrawables();
    m_callbackMs += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    traverse(node, nv);
}

}  // namespace gisfluid::viewer
