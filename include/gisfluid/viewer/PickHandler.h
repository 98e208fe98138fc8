#pragma once
/// @file PickHandler.h
/// Mouse on the terrain. A left click without drag (a drag still orbits the camera) casts an
/// osgUtil::LineSegmentIntersector through the pixel against the terrain only (kTerrainMask) and
/// adds a fluid source there with the click discharge (the scene's default discharge until keys
/// `,` and `.` halve or double it); it prints one stdout line
///     source placed at X Y Z (Q m^3/s)
/// in the DEM's CRS (X, Y map coordinates, Z elevation in metres, Q the source's discharge). A right click without drag
/// removes the source nearest to the terrain point under the cursor. Mouse moves update the
/// cursor read-out (map coordinates and elevation) shown by the Hud.
/// The same handler serves a real window and `--click PX,PY` (events pushed into the viewer's
/// event queue), so a scripted click takes exactly the path of a mouse click.
#include <osgGA/GUIEventHandler>
#include <osgViewer/View>
#include <string>

#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/SimulationRunner.h"

namespace gisfluid::viewer {

/// The bounds of a clicked source's discharge (m^3/s): the scene's `sources[].discharge` upper
/// bound, and a millilitre a second below (halving past it would only ever emit nothing).
constexpr double kMinClickDischarge = 1e-3;
constexpr double kMaxClickDischarge = 1e7;

struct CursorInfo {
    bool onTerrain = false;
    double mapX = 0.0, mapY = 0.0, elevation = 0.0;
    double manningN = -1.0;  ///< the bed's n there when the terrain has a roughness map (<0: none)
};

class PickHandler : public osgGA::GUIEventHandler {
public:
    /// Sources placed and removed by clicks go to @p runner as commands (the solver may be
    /// mid-step on its own thread); the terrain, which never changes, is read directly.
    PickHandler(SimulationRunner& runner, double defaultDischarge);

    bool handle(const osgGA::GUIEventAdapter& ea, osgGA::GUIActionAdapter& aa) override;

    /// The terrain point (world frame, metres) under a window position in normalized [-1, 1]
    /// coordinates of `view`'s camera. @return false when the ray misses the terrain
    static bool terrainPoint(osgViewer::View& view, float xNorm, float yNorm, osg::Vec3d& world);

    const CursorInfo& cursor() const { return m_cursor; }
    /// The discharge (m^3/s) the next clicked source gets.
    double discharge() const { return m_discharge; }
    /// Multiplies the next clicks' discharge by @p factor (keys `,` 0.5 and `.` 2), kept within
    /// [kMinClickDischarge, kMaxClickDischarge]; sources already placed keep theirs.
    void scaleDischarge(double factor);
    std::size_t placed() const { return m_placed; }
    /// The last message (a placement, a removal or why a click placed nothing), for the Hud.
    const std::string& lastMessage() const { return m_message; }

private:
    void place(const osg::Vec3d& p);
    void remove(const osg::Vec3d& p);

    SimulationRunner& m_runner;
    const Simulation& m_sim;
    double m_discharge;
    float m_pushX = 0.f, m_pushY = 0.f;
    int m_pushButton = 0;
    CursorInfo m_cursor;
    std::size_t m_placed = 0;
    std::string m_message;
};

}  // namespace gisfluid::viewer
