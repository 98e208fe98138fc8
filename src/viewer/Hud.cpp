#include "gisfluid/viewer/Hud.h"

#include <osg/Geode>
#include <osg/StateSet>
#include <osgText/Font>
#include <cstdio>
#include <fstream>

#include "gisfluid/viewer/PickHandler.h"
#include "gisfluid/viewer/SceneFrame.h"

namespace gisfluid::viewer {

const char* helpText() {
    return "mouse   left click: place a source (default discharge)   right click: remove the nearest\n"
           "        left drag: orbit   middle drag: pan   right drag / wheel: zoom\n"
           "keys    p pause/resume   n single step   r reset (sources stay)\n"
           "        m surface <-> particles   c screenshot   + / - vertical exaggeration\n"
           "        g terrain colour: elevation <-> bed roughness (Manning's n)\n"
           "        f look at the water   d start view   space home\n"
           "        h this help   Esc quit";
}

namespace {

osg::ref_ptr<osgText::Font> hudFont() {
    static osg::ref_ptr<osgText::Font> font;
    static bool tried = false;
    if (!tried) {
        tried = true;
        for (const char* f : {"/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf",
                              "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"}) {
            if (std::ifstream(f)) {
                font = osgText::readRefFontFile(f);
                if (font) break;
            }
        }
    }
    return font;
}

osg::ref_ptr<osgText::Text> makeText(float size, const osg::Vec4& colour) {
    osg::ref_ptr<osgText::Text> t = new osgText::Text;
    if (osg::ref_ptr<osgText::Font> f = hudFont()) t->setFont(f.get());
    t->setCharacterSize(size);
    t->setColor(colour);
    t->setDataVariance(osg::Object::DYNAMIC);
    t->setBackdropType(osgText::Text::OUTLINE);
    t->setBackdropColor(osg::Vec4(0.f, 0.f, 0.f, 0.85f));
    return t;
}

}  // namespace

Hud::Hud(const Simulation& sim, const PickHandler* picker, int width, int height)
    : m_sim(sim), m_picker(picker), m_height(height) {
    setName("hud");
    setNodeMask(kHudMask);
    setReferenceFrame(osg::Transform::ABSOLUTE_RF);
    setViewMatrix(osg::Matrix::identity());
    setClearMask(GL_DEPTH_BUFFER_BIT);
    setRenderOrder(osg::Camera::POST_RENDER);
    setAllowEventFocus(false);
    osg::StateSet* ss = getOrCreateStateSet();
    ss->setMode(GL_LIGHTING, osg::StateAttribute::OFF);
    ss->setMode(GL_DEPTH_TEST, osg::StateAttribute::OFF);

    m_stats = makeText(15.f, osg::Vec4(1.f, 1.f, 1.f, 1.f));
    m_stats->setAlignment(osgText::Text::LEFT_TOP);
    m_hint = makeText(13.f, osg::Vec4(0.9f, 0.9f, 0.8f, 1.f));
    m_hint->setAlignment(osgText::Text::LEFT_BOTTOM);
    m_hint->setText("h: help   left click: place a source   right click: remove   drag: orbit");
    m_help = makeText(15.f, osg::Vec4(1.f, 0.95f, 0.6f, 1.f));
    m_help->setAlignment(osgText::Text::LEFT_BOTTOM);
    m_help->setText(helpText());

    osg::ref_ptr<osg::Geode> g = new osg::Geode;
    g->addDrawable(m_stats.get());
    g->addDrawable(m_hint.get());
    addChild(g.get());
    m_helpGeode = new osg::Geode;
    m_helpGeode->addDrawable(m_help.get());
    m_helpGeode->setNodeMask(0);
    addChild(m_helpGeode.get());
    resize(width, height);
}

void Hud::resize(int width, int height) {
    m_height = height;
    setProjectionMatrix(osg::Matrix::ortho2D(0, width, 0, height));
    m_stats->setPosition(osg::Vec3(10.f, float(height) - 10.f, 0.f));
    m_hint->setPosition(osg::Vec3(10.f, 8.f, 0.f));
    m_help->setPosition(osg::Vec3(10.f, 32.f, 0.f));
}

void Hud::toggleHelp() {
    m_helpShown = !m_helpShown;
    m_helpGeode->setNodeMask(m_helpShown ? ~0u : 0u);
}

void Hud::refresh(const SimulationSnapshot* snap, double fps, double renderMs, const char* surfaceShown, bool paused,
                  double verticalScale, bool roughnessShown) {
    static const SimulationSnapshot none;
    const SimulationSnapshot& sn = snap ? *snap : none;
    const StageTimes& ms = sn.stageMs;
    const long framesAdvanced = sn.frame;
    // The window draws at its own rate; the simulation runs at its own (simulated seconds per
    // wall second), and says when it is behind real time.
    char rate[64] = "";
    if (sn.simRate > 0.0 && sn.simRate < 1.0)
        std::snprintf(rate, sizeof rate, "   sim %.2g s/s (behind real time x%.2g)", sn.simRate, 1.0 / sn.simRate);
    else if (sn.simRate > 0.0)
        std::snprintf(rate, sizeof rate, "   sim %.3g s/s", sn.simRate);
    const double frames = framesAdvanced > m_lastFrames ? double(framesAdvanced - m_lastFrames) : 1.0;
    auto d = [frames](double now, double before) { return (now - before) / frames; };
    char buf[1024];
    int n = std::snprintf(buf, sizeof(buf),
                          "FPS %s%s   particles %zu   t = %.2f s%s\n"
                          "ms/frame: neighbours %.1f  density %.1f  pressure %.1f  forces %.1f  terrain %.1f  surface %.1f  render %.1f\n"
                          "%s   sources %zu   surface: %s   vertical x%.2g%s",
                          fps >= 0 ? (std::to_string(int(fps + 0.5))).c_str() : "-", rate, sn.size(),
                          sn.time, paused ? "   (paused)" : "",
                          d(ms.neighbors, m_lastMs.neighbors), d(ms.density, m_lastMs.density),
                          d(ms.pressure, m_lastMs.pressure),  // wcsph/paper: fused into density (0); dfsph: its solves
                          d(ms.forces, m_lastMs.forces), d(ms.terrain, m_lastMs.terrain),
                          d(ms.surface, m_lastMs.surface), renderMs, m_sim.solver().name(), sn.sources.size(), surfaceShown,
                          verticalScale,
                          roughnessShown ? "   colour: n 0 pale .. 0.05 green" : "");
    if (m_picker && n > 0 && n < int(sizeof(buf))) {
        const CursorInfo& c = m_picker->cursor();
        const bool geo = m_sim.terrain() && m_sim.terrain()->frame.geographic;
        if (c.onTerrain)
            n += std::snprintf(buf + n, sizeof(buf) - std::size_t(n),
                               geo ? "\ncursor %.6f %.6f   elevation %.1f m" : "\ncursor %.1f %.1f   elevation %.1f m",
                               c.mapX, c.mapY, c.elevation);
        if (c.onTerrain && c.manningN >= 0 && n > 0 && n < int(sizeof(buf)))
            n += std::snprintf(buf + n, sizeof(buf) - std::size_t(n), "   Manning's n %.3f", c.manningN);
        if (!c.onTerrain)
            n += std::snprintf(buf + n, sizeof(buf) - std::size_t(n), "\ncursor -");
        if (!m_picker->lastMessage().empty() && n > 0 && n < int(sizeof(buf)))
            std::snprintf(buf + n, sizeof(buf) - std::size_t(n), "\n%s", m_picker->lastMessage().c_str());
    }
    m_stats->setText(buf);
    m_lastMs = ms;
    m_lastFrames = framesAdvanced;
}

}  // namespace gisfluid::viewer
