#pragma once
/// @file Hud.h
/// The head-up display: an orthographic post-render camera with text. Top left: FPS, particles,
/// simulated time, milliseconds per stage of the last frame (neighbours, density, forces,
/// terrain, surface, render), sources, the cursor's map coordinates and elevation. Bottom: a
/// one-line key hint, and the help overlay (toggled with h).
#include <osg/Camera>
#include <osgText/Text>

#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/SimulationRunner.h"

namespace gisfluid::viewer {

class PickHandler;

class Hud : public osg::Camera {
public:
    Hud(const Simulation& sim, const PickHandler* picker, int width, int height);

    void resize(int width, int height);
    void toggleHelp();
    bool helpShown() const { return m_helpShown; }
    /// Refreshes the text; fps < 0 when unknown. Stage times are shown per simulated frame since
    /// the last refresh; renderMs is the last frame's draw time.
    /// roughnessShown: the terrain is coloured by Manning's n (the status line gives the scale).
    /// The particles, time, sources and stage times are the snapshot's (null: none yet).
    void refresh(const SimulationSnapshot* snapshot, double fps, double renderMs, const char* surfaceShown,
                 bool paused, double verticalScale, bool roughnessShown = false);

private:
    const Simulation& m_sim;
    const PickHandler* m_picker;
    osg::ref_ptr<osgText::Text> m_stats, m_hint, m_help;
    osg::ref_ptr<osg::Geode> m_helpGeode;
    bool m_helpShown = false;
    StageTimes m_lastMs;
    long m_lastFrames = 0;
    int m_height;
};

/// The help text (keys and mouse).
const char* helpText();

}  // namespace gisfluid::viewer
