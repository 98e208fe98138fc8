#include "gisfluid/viewer/Hud.h"

#include <osg/Geode>
#include <osg/StateSet>
#include <osgText/Font>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "gisfluid/viewer/FluidNode.h"
#include "gisfluid/viewer/PickHandler.h"
#include "gisfluid/viewer/SceneFrame.h"

namespace gisfluid::viewer {

const char* helpText() {
    return "mouse   left click: place a source (the click discharge)   right click: remove the nearest\n"
           "        left drag: orbit   middle drag: pan   right drag / wheel: zoom\n"
           "keys    p pause/resume   n single step   r reset (sources stay)\n"
           "        m surface <-> particles   c screenshot   v record frames on/off   + / - vertical exaggeration\n"
           "        u water colour: depth <-> speed\n"
           "        , / . halve / double the click discharge (the next sources'; the cursor line shows it)\n"
           "        o save the GIS outputs now (those named, else max depth, arrival and extent next to the scene)\n"
           "        g terrain colour: elevation -> bed roughness (Manning's n) -> imagery (--imagery)\n"
           "        w footprint: where the water has been, its largest depth, on or off\n"
           "        [ / ] slower / faster (a target of simulated s per wall s)\n"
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

// The ramps of shaders/terrain.frag, stop by stop (a position on the ramp and its colour): the
// legend draws them with per-vertex colours, whose linear interpolation is the shader's mix().
struct RampStop {
    float t;
    osg::Vec4 colour;
};
const RampStop kElevationRamp[] = {{0.00f, {0.16f, 0.40f, 0.18f, 1.f}}, {0.25f, {0.46f, 0.60f, 0.26f, 1.f}},
                                   {0.50f, {0.80f, 0.74f, 0.42f, 1.f}}, {0.80f, {0.62f, 0.44f, 0.28f, 1.f}},
                                   {1.00f, {0.93f, 0.91f, 0.88f, 1.f}}};
// shaders/water.frag's depth ramp, 0 .. the DepthRamp's top (m); the speed ramp uses the same stops
const RampStop kDepthRamp[] = {{0.0f, {0.42f, 0.72f, 0.95f, 1.f}}, {0.5f, {0.16f, 0.52f, 0.82f, 1.f}},
                               {1.0f, {0.02f, 0.12f, 0.38f, 1.f}}};
const RampStop kRoughnessRamp[] = {{0.0f, {0.92f, 0.90f, 0.84f, 1.f}}, {0.5f, {0.85f, 0.66f, 0.30f, 1.f}},
                                   {1.0f, {0.10f, 0.32f, 0.12f, 1.f}}};

// Where the map aids sit (window pixels, origin bottom left): all of them keep kMargin off the
// right edge, and below the stats' lines (which reach across a narrow window). The arrow's
// centre is at (W-44, H-100); the legend's bar spans x W-40..W-24 and y H-330..H-150 (its bottom
// no lower than y 74 in a short window); the scale bar's right end is at W-24, its segments y 36..44.
constexpr float kMargin = 24.f;
constexpr float kArrowR = 20.f, kArrowY = 100.f;
constexpr float kLegendW = 16.f, kLegendTop = 150.f, kLegendBottom = 330.f;
constexpr float kDepthLegendDx = 110.f;  // the water's legend: this far left of the terrain's
constexpr float kFootprintLegendDx = 150.f;  // the footprint's: this far left of the water's (past "water speed m/s")
constexpr float kBarY = 36.f, kBarH = 8.f;

const osg::Vec4 kBlack(0.f, 0.f, 0.f, 1.f), kWhite(1.f, 1.f, 1.f, 1.f), kRed(0.86f, 0.12f, 0.08f, 1.f);

osg::ref_ptr<osg::Geometry> makeGeometry(const char* name) {
    osg::ref_ptr<osg::Geometry> g = new osg::Geometry;
    g->setName(name);
    g->setDataVariance(osg::Object::DYNAMIC);
    g->setUseDisplayList(false);
    g->setUseVertexBufferObjects(true);
    g->setVertexArray(new osg::Vec3Array);
    g->setColorArray(new osg::Vec4Array, osg::Array::BIND_PER_VERTEX);
    g->addPrimitiveSet(new osg::DrawArrays(GL_TRIANGLES, 0, 0));
    return g;
}

/// Triangles appended to a geometry's arrays; within one draw they are drawn in order, so a
/// backing rectangle goes first and what lies on it after.
struct Tris {
    osg::Vec3Array* v;
    osg::Vec4Array* c;
    explicit Tris(osg::Geometry& g)
        : v(static_cast<osg::Vec3Array*>(g.getVertexArray())), c(static_cast<osg::Vec4Array*>(g.getColorArray())) {
        v->clear();
        c->clear();
    }
    void tri(const osg::Vec2& a, const osg::Vec2& b, const osg::Vec2& d, const osg::Vec4& ca, const osg::Vec4& cb,
             const osg::Vec4& cd) {
        v->push_back(osg::Vec3(a, 0.f));
        v->push_back(osg::Vec3(b, 0.f));
        v->push_back(osg::Vec3(d, 0.f));
        c->push_back(ca);
        c->push_back(cb);
        c->push_back(cd);
    }
    // x0..x1, y0..y1; bottom and top colours
    void rect(float x0, float y0, float x1, float y1, const osg::Vec4& bottom, const osg::Vec4& top) {
        tri({x0, y0}, {x1, y0}, {x1, y1}, bottom, bottom, top);
        tri({x0, y0}, {x1, y1}, {x0, y1}, bottom, top, top);
    }
    void done(osg::Geometry& g) {
        static_cast<osg::DrawArrays*>(g.getPrimitiveSet(0))->setCount(GLsizei(v->size()));
        v->dirty();
        c->dirty();
        g.dirtyBound();
    }
};

}  // namespace

ScaleBar chooseScaleBar(double metresPerPixel, double viewWidthPx) {
    ScaleBar bar;
    if (!(metresPerPixel > 0.0) || !std::isfinite(metresPerPixel) || !(viewWidthPx > 0.0)) return bar;
    const double target = kScaleBarFraction * viewWidthPx * metresPerPixel;  // metres
    // the 1-2-5 ladder around the target; the nearest in ratio wins
    const double decade = std::pow(10.0, std::floor(std::log10(target)));
    double best = decade, bestErr = 1e300;
    for (double d : {decade * 0.1, decade, decade * 10.0})
        for (double m : {1.0, 2.0, 5.0}) {
            const double err = std::abs(std::log(m * d / target));
            if (err < bestErr) { bestErr = err; best = m * d; }
        }
    bar.metres = best;
    bar.pixels = best / metresPerPixel;
    char text[32];
    if (best >= 1000.0)
        std::snprintf(text, sizeof text, "%g km", best / 1000.0);
    else
        std::snprintf(text, sizeof text, "%g m", best);
    bar.label = text;
    return bar;
}

Hud::Hud(const Simulation& sim, const PickHandler* picker, int width, int height)
    : m_sim(sim), m_picker(picker), m_height(height) {
    m_depthTop = depthRampMax(sim.particleRadius());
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
    // The overlay on a dark, translucent panel drawn before it (render bin -1): it lies over the
    // terrain, whose yellows and light greens the outlined text alone did not stand out from.
    m_helpPanel = makeGeometry("help panel");
    osg::StateSet* ps = m_helpPanel->getOrCreateStateSet();
    ps->setMode(GL_BLEND, osg::StateAttribute::ON);
    ps->setRenderBinDetails(-1, "RenderBin");
    m_helpGeode->addDrawable(m_helpPanel.get());
    m_helpGeode->addDrawable(m_help.get());
    m_helpGeode->setNodeMask(0);
    addChild(m_helpGeode.get());
    buildMapAids();
    resize(width, height);
}

void Hud::buildMapAids() {
    m_barGeom = makeGeometry("scale bar");
    m_arrowGeom = makeGeometry("north arrow");
    m_elevLegend = makeGeometry("legend: elevation");
    m_roughLegend = makeGeometry("legend: Manning's n");
    for (RampLegend* l : {&m_water, &m_footprint}) {
        l->bar = makeGeometry(l == &m_water ? "legend: water" : "legend: footprint");
        l->title = makeText(13.f, kWhite);
        l->title->setAlignment(osgText::Text::RIGHT_BOTTOM);
        for (auto* t : {&l->top, &l->mid, &l->bottom}) {
            *t = makeText(13.f, kWhite);
            (*t)->setAlignment(osgText::Text::RIGHT_CENTER);
        }
    }
    m_footprint.title->setText("max depth m");
    setWaterLegend(false);
    m_water.show(false);  // m_waterShown's start: no surface drawn yet
    setFootprintLegend(false);
    m_barLabel = makeText(13.f, kWhite);
    m_barLabel->setAlignment(osgText::Text::CENTER_BOTTOM);
    m_arrowLabel = makeText(14.f, kWhite);
    m_arrowLabel->setAlignment(osgText::Text::CENTER_CENTER);
    m_arrowLabel->setText("N");
    m_legendTitle = makeText(13.f, kWhite);
    m_legendTitle->setAlignment(osgText::Text::RIGHT_BOTTOM);
    for (auto* t : {&m_legendTop, &m_legendMid, &m_legendBottom}) {
        *t = makeText(13.f, kWhite);
        (*t)->setAlignment(osgText::Text::RIGHT_CENTER);
    }
    osg::ref_ptr<osg::Geode> g = new osg::Geode;
    g->setName("map aids");
    for (osg::Drawable* d : std::initializer_list<osg::Drawable*>{
             m_barGeom.get(), m_arrowGeom.get(), m_elevLegend.get(), m_roughLegend.get(), m_barLabel.get(),
             m_arrowLabel.get(), m_legendTitle.get(), m_legendTop.get(), m_legendMid.get(), m_legendBottom.get(),
             m_water.bar.get(), m_water.title.get(), m_water.top.get(), m_water.mid.get(), m_water.bottom.get(),
             m_footprint.bar.get(), m_footprint.title.get(), m_footprint.top.get(), m_footprint.mid.get(),
             m_footprint.bottom.get()})
        g->addDrawable(d);
    addChild(g.get());
    if (!m_sim.terrain()) g->setNodeMask(0);  // a tank: no map
}

void Hud::RampLegend::label(double topValue, bool atLeast) {
    char text[32];
    std::snprintf(text, sizeof text, atLeast ? ">= %g" : "%g", topValue);
    top->setText(text);
    std::snprintf(text, sizeof text, "%g", 0.5 * topValue);
    mid->setText(text);
    bottom->setText("0");
}

void Hud::RampLegend::show(bool shown) {
    for (osg::Drawable* d : std::initializer_list<osg::Drawable*>{bar.get(), title.get(), top.get(), mid.get(), bottom.get()})
        d->setNodeMask(shown ? ~0u : 0u);
}

void Hud::setWaterLegend(bool speed) {
    m_waterSpeed = speed;
    m_water.title->setText(speed ? "water speed m/s" : "water depth m");
    m_water.label(speed ? speedRampMax(m_sim.particleRadius()) : m_depthTop, true);
    setFootprintLegend(m_footprintShown);
}

void Hud::setDepthRampMax(double top) {
    m_depthTop = top;
    if (!m_waterSpeed) m_water.label(top, true);
    m_footprint.label(top, true);
}

void Hud::setWaterLegendShown(bool shown) {
    if (shown == m_waterShown) return;
    m_waterShown = shown;
    m_water.show(shown);
    setFootprintLegend(m_footprintShown);
}

void Hud::setFootprintLegend(bool footprintShown) {
    m_footprintShown = footprintShown;
    // the footprint's depths are in the water's depth colours: while the water's legend shows
    // depth it tells both; beside a speed legend (or none) the footprint has its own
    const bool own = footprintShown && !(m_waterShown && !m_waterSpeed);
    const float dx = m_waterShown ? kDepthLegendDx + kFootprintLegendDx : kDepthLegendDx;
    if (own && m_footprintDx != dx) {
        m_footprintDx = dx;
        placeMapAids();
    }
    m_footprint.show(own);
}

bool Hud::footprintLegendShown() const { return m_footprint.bar->getNodeMask() != 0u; }

void Hud::placeMapAids() {
    const float w = float(m_width), h = float(m_height);
    // In a short window (under 404 px) the legends' bottom stops above the scale bar and its
    // label, so that they never overlap it; their top stays below the stats' lines.
    const float x1 = w - kMargin, x0 = x1 - kLegendW;
    const float yBottom = std::max(h - kLegendBottom, kBarY + kBarH + 30.f);
    const float yTop = std::max(h - kLegendTop, yBottom + 20.f);
    auto legend = [&](osg::Geometry& g, const RampStop* stops, std::size_t n, float dx = 0.f) {
        const float l0 = x0 - dx, l1 = x1 - dx;
        Tris t(g);
        t.rect(l0 - 1.f, yBottom - 1.f, l1 + 1.f, yTop + 1.f, kBlack, kBlack);
        for (std::size_t k = 0; k + 1 < n; ++k)
            t.rect(l0, yBottom + stops[k].t * (yTop - yBottom), l1, yBottom + stops[k + 1].t * (yTop - yBottom),
                   stops[k].colour, stops[k + 1].colour);
        t.done(g);
    };
    legend(*m_elevLegend, kElevationRamp, std::size(kElevationRamp));
    legend(*m_roughLegend, kRoughnessRamp, std::size(kRoughnessRamp));
    for (const auto& [l, dx] : {std::pair{&m_water, kDepthLegendDx}, std::pair{&m_footprint, m_footprintDx}}) {
        legend(*l->bar, kDepthRamp, std::size(kDepthRamp), dx);
        l->title->setPosition(osg::Vec3(x1 - dx, yTop + 14.f, 0.f));
        l->top->setPosition(osg::Vec3(x0 - dx - 6.f, yTop, 0.f));
        l->mid->setPosition(osg::Vec3(x0 - dx - 6.f, 0.5f * (yTop + yBottom), 0.f));
        l->bottom->setPosition(osg::Vec3(x0 - dx - 6.f, yBottom, 0.f));
    }
    m_legendTitle->setPosition(osg::Vec3(x1, yTop + 14.f, 0.f));
    m_legendTop->setPosition(osg::Vec3(x0 - 6.f, yTop, 0.f));
    m_legendMid->setPosition(osg::Vec3(x0 - 6.f, 0.5f * (yTop + yBottom), 0.f));
    m_legendBottom->setPosition(osg::Vec3(x0 - 6.f, yBottom, 0.f));
}

void Hud::updateMapAids(const MapView& mv, bool roughnessShown, bool imageryShown) {
    if (!m_sim.terrain() || m_width <= 0 || m_height <= 0) return;
    const double w = m_width, h = m_height;
    const osg::Matrixd vp = mv.view * mv.projection;
    auto toScreen = [&](const osg::Vec3d& p, osg::Vec2d& s) {
        const osg::Vec4d c = osg::Vec4d(p, 1.0) * vp;
        if (!(c.w() > 1e-12)) return false;
        s.set((c.x() / c.w() + 1.0) * 0.5 * w, (c.y() / c.w() + 1.0) * 0.5 * h);
        return true;
    };
    // Metres per pixel at the orbit's centre, along the screen's horizontal: the camera's right
    // is level (the terrain manipulator does not roll), so a step along it is horizontal metres,
    // whatever the vertical exaggeration.
    const osg::Matrixd inv = osg::Matrixd::inverse(mv.view);
    osg::Vec3d right = osg::Matrixd::transform3x3(osg::Vec3d(1, 0, 0), inv);
    right.normalize();
    const double step = std::max(1e-6, 0.1 * mv.distance);
    osg::Vec2d a, b;
    m_bar = ScaleBar();
    if (toScreen(mv.centre, a) && toScreen(mv.centre + right * step, b) && (b - a).length() > 1e-9)
        m_bar = chooseScaleBar(step / (b - a).length(), w);
    // North: OSG +y (world -z, the raster's north for a north-up DEM) as seen at the centre.
    m_northAngle = 0.5 * osg::PI;
    if (toScreen(mv.centre, a) && toScreen(mv.centre + osg::Vec3d(0, step, 0), b) && (b - a).length() > 1e-6)
        m_northAngle = std::atan2(b.y() - a.y(), b.x() - a.x());

    {  // the scale bar: four segments, white and black, on a black frame; its right end fixed
        Tris t(*m_barGeom);
        if (m_bar.metres > 0.0) {
            const float len = float(std::min(m_bar.pixels, 0.8 * w));
            const float x1 = float(w) - kMargin, x0 = x1 - len;
            t.rect(x0 - 1.f, kBarY - 1.f, x1 + 1.f, kBarY + kBarH + 1.f, kBlack, kBlack);
            for (int k = 0; k < 4; ++k) {
                const osg::Vec4& c = (k % 2 == 0) ? kWhite : kBlack;
                t.rect(x0 + len * float(k) / 4.f, kBarY, x0 + len * float(k + 1) / 4.f, kBarY + kBarH, c, c);
            }
            m_barLabel->setPosition(osg::Vec3(x1 - 0.5f * len, kBarY + kBarH + 4.f, 0.f));
        }
        t.done(*m_barGeom);
        m_barLabel->setText(m_bar.label);
    }
    {  // the arrow: a compass needle on a black outline, its north half red, its south half white
        Tris t(*m_arrowGeom);
        const osg::Vec2 c(float(w) - kMargin - kArrowR, float(h) - kArrowY);
        const osg::Vec2 d(float(std::cos(m_northAngle)), float(std::sin(m_northAngle))), p(-d.y(), d.x());
        auto arrow = [&](float s, const osg::Vec4& north, const osg::Vec4& south) {
            const osg::Vec2 tip = c + d * (kArrowR * s), tail = c - d * (kArrowR * s);
            const osg::Vec2 l = c + p * (0.4f * kArrowR * s), r = c - p * (0.4f * kArrowR * s);
            t.tri(tip, l, r, north, north, north);
            t.tri(tail, r, l, south, south, south);
        };
        arrow(1.2f, kBlack, kBlack);
        arrow(1.0f, kRed, kWhite);
        t.done(*m_arrowGeom);
        // the N beside the tip, inside the window whichever way north points
        const osg::Vec2 n = c + d * (kArrowR + 10.f);
        m_arrowLabel->setPosition(osg::Vec3(std::min(n.x(), float(w) - 8.f), std::min(n.y(), float(h) - 8.f), 0.f));
    }
    // the legend of the ramp in use
    if (roughnessShown != m_legendRoughness || imageryShown != m_legendImagery || m_legendTitle->getText().empty()) {
        m_legendRoughness = roughnessShown;
        m_legendImagery = imageryShown;
        m_elevLegend->setNodeMask(roughnessShown || imageryShown ? 0u : ~0u);
        m_roughLegend->setNodeMask(roughnessShown && !imageryShown ? ~0u : 0u);
        char top[32], mid[32], bottom[32];
        if (imageryShown) {
            m_legendTitle->setText("imagery");
            top[0] = mid[0] = bottom[0] = '\0';
        } else if (roughnessShown) {
            m_legendTitle->setText("Manning's n");
            std::snprintf(top, sizeof top, "0.05");
            std::snprintf(mid, sizeof mid, "0.025");
            std::snprintf(bottom, sizeof bottom, "0");
        } else {
            // the shader's u_minHeight .. u_maxHeight (TerrainNode): the DEM's own heights
            const double lo = m_sim.terrain()->minHeight(), hi = m_sim.terrain()->maxHeight();
            m_legendTitle->setText("elevation m");
            std::snprintf(top, sizeof top, "%.0f", hi);
            std::snprintf(mid, sizeof mid, "%.0f", 0.5 * (lo + hi));
            std::snprintf(bottom, sizeof bottom, "%.0f", lo);
        }
        m_legendTop->setText(top);
        m_legendMid->setText(mid);
        m_legendBottom->setText(bottom);
    }
}

void Hud::resize(int width, int height) {
    m_width = width;
    m_height = height;
    placeMapAids();
    setProjectionMatrix(osg::Matrix::ortho2D(0, width, 0, height));
    m_stats->setPosition(osg::Vec3(10.f, float(height) - 10.f, 0.f));
    m_hint->setPosition(osg::Vec3(10.f, 8.f, 0.f));
    m_help->setPosition(osg::Vec3(10.f, 32.f, 0.f));
    Tris t(*m_helpPanel);
    const osg::BoundingBox& b = m_help->getBoundingBox();
    const osg::Vec4 panel(0.f, 0.f, 0.f, 0.62f);
    if (b.valid()) t.rect(b.xMin() - 8.f, b.yMin() - 6.f, b.xMax() + 8.f, b.yMax() + 6.f, panel, panel);
    t.done(*m_helpPanel);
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
    // wall second), and says when it is behind its target (the window's pace, keys [ and ]),
    // or behind real time where it has none.
    char rate[112] = "";
    if (m_targetRate > 0.0 && sn.simRate > 0.0 && sn.simRate < 0.9 * m_targetRate)
        std::snprintf(rate, sizeof rate, "   sim %.2g s/s (behind the target %.3g s/s x%.2g)", sn.simRate,
                      m_targetRate, m_targetRate / sn.simRate);
    else if (m_targetRate > 0.0 && sn.simRate > 0.0)
        std::snprintf(rate, sizeof rate, "   sim %.3g s/s (target %.3g s/s)", sn.simRate, m_targetRate);
    else if (m_targetRate > 0.0)
        std::snprintf(rate, sizeof rate, "   target %.3g s/s", m_targetRate);
    else if (sn.simRate > 0.0 && sn.simRate < 1.0)
        std::snprintf(rate, sizeof rate, "   sim %.2g s/s (behind real time x%.2g)", sn.simRate, 1.0 / sn.simRate);
    else if (sn.simRate > 0.0)
        std::snprintf(rate, sizeof rate, "   sim %.3g s/s", sn.simRate);
    // The stage times a simulated frame took, averaged over the frames advanced since the last
    // refresh that saw one. The window draws more often than the solver's thread finishes a
    // frame (issue 19): a refresh with no new frame keeps the last figures instead of showing
    // the zero difference.
    if (framesAdvanced > m_lastFrames) {
        const double frames = double(framesAdvanced - m_lastFrames);
        auto d = [frames](double now, double before) { return (now - before) / frames; };
        m_perFrameMs.neighbors = d(ms.neighbors, m_lastMs.neighbors);
        m_perFrameMs.density = d(ms.density, m_lastMs.density);
        m_perFrameMs.pressure = d(ms.pressure, m_lastMs.pressure);  // wcsph/paper: fused into density (0); dfsph: its solves
        m_perFrameMs.forces = d(ms.forces, m_lastMs.forces);
        m_perFrameMs.terrain = d(ms.terrain, m_lastMs.terrain);
        m_perFrameMs.surface = d(ms.surface, m_lastMs.surface);
        m_perFrameMs.results = d(ms.results, m_lastMs.results);
        m_lastMs = ms;
        m_lastFrames = framesAdvanced;
    } else if (framesAdvanced < m_lastFrames) {  // a new run (reset): its counters start again
        m_perFrameMs = StageTimes{};
        m_lastMs = ms;
        m_lastFrames = framesAdvanced;
    }
    const StageTimes& pf = m_perFrameMs;
    char stages[256];
    if (!*m_untimed) {
        int k = std::snprintf(stages, sizeof stages,
                              "neighbours %.1f  density %.1f  pressure %.1f  forces %.1f  terrain %.1f  surface %.1f  render %.1f",
                              pf.neighbors, pf.density, pf.pressure, pf.forces, pf.terrain, pf.surface, renderMs);
        // the results' recording (key o's, the footprint, the GIS outputs) where the run has any
        if (ms.results > 0.0 && k > 0 && k < int(sizeof stages))
            std::snprintf(stages + k, sizeof stages - std::size_t(k), "  results %.1f", pf.results);
    }
    else
        std::snprintf(stages, sizeof stages, "stages not timed (%s)  render %.1f", m_untimed, renderMs);
    char buf[1024];
    int n = std::snprintf(buf, sizeof(buf),
                          "FPS %s%s   particles %zu   t = %.2f s%s\n"
                          "ms/frame: %s\n"
                          "%s   sources %zu   surface: %s   vertical x%.2g%s",
                          fps >= 0 ? (std::to_string(int(fps + 0.5))).c_str() : "-", rate,
                          m_particleCountSet ? m_particleCount : sn.size(),
                          sn.time, paused ? "   (paused)" : "", stages,
                          (std::string(m_sim.solver().name()) + (m_device.empty() ? "" : " on " + m_device)).c_str(),
                          sn.sources.size(), surfaceShown,
                          verticalScale,
                          roughnessShown ? "   colour: n 0 pale .. 0.05 green" : "");
    if (m_picker && n > 0 && n < int(sizeof(buf))) {
        const CursorInfo& c = m_picker->cursor();
        const bool geo = m_sim.terrain() && m_sim.terrain()->frame.geographic;
        if (c.onTerrain)
            n += std::snprintf(buf + n, sizeof(buf) - std::size_t(n),
                               geo ? "\ncursor %.6f %.6f   elevation %.1f m   click %.5g m^3/s"
                                   : "\ncursor %.1f %.1f   elevation %.1f m   click %.5g m^3/s",
                               c.mapX, c.mapY, c.elevation, m_picker->discharge());
        if (c.onTerrain && c.manningN >= 0 && n > 0 && n < int(sizeof(buf)))
            n += std::snprintf(buf + n, sizeof(buf) - std::size_t(n), "   Manning's n %.3f", c.manningN);
        if (!c.onTerrain)
            n += std::snprintf(buf + n, sizeof(buf) - std::size_t(n), "\ncursor -");
        if (!m_picker->lastMessage().empty() && n > 0 && n < int(sizeof(buf)))
            n += std::snprintf(buf + n, sizeof(buf) - std::size_t(n), "\n%s", m_picker->lastMessage().c_str());
    }
    if (m_readout && n > 0 && n < int(sizeof(buf))) {
        const std::string line = m_readout();
        if (!line.empty()) n += std::snprintf(buf + n, sizeof(buf) - std::size_t(n), "\n%s", line.c_str());
    }
    if (!m_message.empty() && n > 0 && n < int(sizeof(buf)))
        std::snprintf(buf + n, sizeof(buf) - std::size_t(n), "\n%s", m_message.c_str());
    m_stats->setText(buf);
}

}  // namespace gisfluid::viewer
