#include "gisfluid/viewer/PickHandler.h"

#include <osgUtil/IntersectionVisitor>
#include <osgUtil/LineSegmentIntersector>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "gisfluid/core/Error.h"
#include "gisfluid/core/TerrainContact.h"
#include "gisfluid/viewer/SceneFrame.h"

namespace gisfluid::viewer {

PickHandler::PickHandler(SimulationRunner& runner, double defaultDischarge)
    : m_runner(runner), m_sim(runner.simulation()), m_discharge(defaultDischarge) {}

bool PickHandler::terrainPoint(osgViewer::View& view, float xNorm, float yNorm, osg::Vec3d& world) {
    osg::ref_ptr<osgUtil::LineSegmentIntersector> picker =
        new osgUtil::LineSegmentIntersector(osgUtil::Intersector::PROJECTION, xNorm, yNorm);
    picker->setIntersectionLimit(osgUtil::Intersector::LIMIT_NEAREST);
    osgUtil::IntersectionVisitor iv(picker.get());
    iv.setTraversalMask(kTerrainMask);
    view.getCamera()->accept(iv);
    if (!picker->containsIntersections()) return false;
    // The terrain's local frame is the world frame (metres, unscaled): see SceneFrame.h.
    world = picker->getFirstIntersection().getLocalIntersectPoint();
    return true;
}

static std::string formatMap(const MapFrame& f, double v) {
    char buf[64];
    std::snprintf(buf, sizeof(buf), f.geographic ? "%.7f" : "%.2f", v);
    return buf;
}

void PickHandler::place(const osg::Vec3d& p) {
    const Heightfield* t = m_sim.terrain();
    if (!t) return;
    float g = float(p.y());
    if (!t->sample(float(p.x()), float(p.z()), g)) {
        m_message = "no ground there (nodata)";
        std::fprintf(stderr, "gisfluid: click: no ground under the cursor (nodata), no source placed\n");
        return;
    }
    if (!t->inside(float(p.x()), float(p.z()))) {
        m_message = "outside the DEM";
        return;
    }
    // the source is added between two steps, on the simulating thread
    const float lx = float(p.x()), lz = float(p.z());
    const double q = m_discharge;
    m_runner.post([lx, lz, q](Simulation& s) {
        try {
            s.addSourceLocal(lx, lz, q);
        } catch (const InputError& e) {
            std::fprintf(stderr, "gisfluid: click: %s\n", e.what());
        }
    });
    ++m_placed;
    const MapFrame& f = t->frame;
    const std::string x = formatMap(f, f.mapX(p.x())), y = formatMap(f, f.mapY(p.z()));
    std::printf("source placed at %s %s %.2f (%.5g m^3/s)\n", x.c_str(), y.c_str(), double(g), q);
    std::fflush(stdout);
    char qs[32];
    std::snprintf(qs, sizeof qs, "%.5g", q);
    m_message = "source placed at " + x + " " + y + ", " + qs + " m^3/s";
}

void PickHandler::scaleDischarge(double factor) {
    if (!(factor > 0.0) || !std::isfinite(factor)) return;
    const double before = m_discharge;
    m_discharge = std::clamp(m_discharge * factor, kMinClickDischarge, kMaxClickDischarge);
    // What a click now releases, and how it shows at this radius: under one particle a frame a
    // source shows as drops far apart (Simulation::addSourceLocal's note says the same on stderr).
    const double r = m_sim.particleRadius(), s = 2.0 * r;
    const double perSecond = m_discharge / (s * s * s);
    char buf[160];
    std::snprintf(buf, sizeof buf, "click discharge %.5g m^3/s%s: %.3g particles a second at r = %.3g m", m_discharge,
                  m_discharge == before ? " (its limit)" : "", perSecond, r);
    m_message = buf;
    std::fprintf(stderr, "gisfluid: %s\n", buf);
}

void PickHandler::remove(const osg::Vec3d& p) {
    const float x = float(p.x()), z = float(p.z());
    m_runner.post([x, z](Simulation& s) {
        if (s.removeNearestSource(x, z))
            std::fprintf(stderr, "gisfluid: source removed (%zu left)\n", s.sources().size());
    });
    m_message = "nearest source removed";
}

bool PickHandler::handle(const osgGA::GUIEventAdapter& ea, osgGA::GUIActionAdapter& aa) {
    osgViewer::View* view = dynamic_cast<osgViewer::View*>(&aa);
    if (!view) return false;
    switch (ea.getEventType()) {
        case osgGA::GUIEventAdapter::PUSH:
            m_pushX = ea.getX();
            m_pushY = ea.getY();
            m_pushButton = ea.getButton();
            return false;  // the manipulator still sees it (a drag orbits)
        case osgGA::GUIEventAdapter::RELEASE: {
            const int button = ea.getButton();
            if (button != m_pushButton) return false;
            m_pushButton = 0;
            const float moved = std::hypot(ea.getX() - m_pushX, ea.getY() - m_pushY);
            if (moved > 3.f) return false;  // a drag, not a click
            osg::Vec3d p;
            if (!terrainPoint(*view, ea.getXnormalized(), ea.getYnormalized(), p)) {
                if (button == osgGA::GUIEventAdapter::LEFT_MOUSE_BUTTON) {
                    m_message = "click missed the terrain";
                    std::fprintf(stderr, "gisfluid: click at %.0f,%.0f missed the terrain, no source placed\n",
                                 double(ea.getX()), double(ea.getY()));
                }
                return false;
            }
            if (button == osgGA::GUIEventAdapter::LEFT_MOUSE_BUTTON) place(p);
            else if (button == osgGA::GUIEventAdapter::RIGHT_MOUSE_BUTTON) remove(p);
            return false;
        }
        case osgGA::GUIEventAdapter::MOVE:
        case osgGA::GUIEventAdapter::DRAG: {
            osg::Vec3d p;
            m_cursor.onTerrain = terrainPoint(*view, ea.getXnormalized(), ea.getYnormalized(), p);
            if (m_cursor.onTerrain && m_sim.terrain()) {
                const MapFrame& f = m_sim.terrain()->frame;
                m_cursor.mapX = f.mapX(p.x());
                m_cursor.mapY = f.mapY(p.z());
                float g = float(p.y());
                m_sim.terrain()->sample(float(p.x()), float(p.z()), g);
                m_cursor.elevation = g;
                // the roughness the bed has there, where a map gives one
                const float ks = m_sim.terrain()->hasBedRoughness()
                                     ? m_sim.terrain()->bedRoughnessAt(float(p.x()), float(p.z()),
                                                                       m_sim.config().contact.bed.roughness)
                                     : -1.f;
                m_cursor.manningN = ks >= 0.f ? stricklerManningN(ks) : -1.0;
            }
            return false;
        }
        default:
            return false;
    }
}

}  // namespace gisfluid::viewer
