#pragma once
/// @file SceneFrame.h
/// How the simulation's world frame is placed in OpenSceneGraph's.
///
/// The core's world frame (paper, Heightfield.h) is x east, y up, z along DEM rows (south for a
/// north-up raster), in local metres from DEM node (0, 0). OSG's manipulators expect z up. Every
/// drawable of the terrain, the fluid and the source markers is built in the world frame and
/// hung under one osg::MatrixTransform whose matrix is worldToOsg(verticalScale):
///
///     (x, y, z)_world  ->  (x, -z, s * y)_osg      s = display vertical exaggeration
///
/// i.e. OSG x = east, OSG y = north (= -z), OSG z = up. The map is a proper rotation (det +1, so
/// triangle winding is kept) times a scale of the height; `terrain.vertical_scale` and the +/-
/// keys change only s, never the geometry or the physics. Intersections read back in the
/// drawables' local coordinates (getLocalIntersectPoint) are world-frame metres, unscaled.
#include <osg/Matrixd>
#include <osg/Node>

namespace gisfluid::viewer {

/// World frame -> OSG frame, with the height scaled by verticalScale.
inline osg::Matrixd worldToOsg(double verticalScale) {
    // Row-vector convention of osg::Matrixd: p_osg = p_world * M.
    return osg::Matrixd(1.0, 0.0, 0.0, 0.0,
                        0.0, 0.0, verticalScale, 0.0,
                        0.0, -1.0, 0.0, 0.0,
                        0.0, 0.0, 0.0, 1.0);
}

/// Node masks: intersections (picking, the cursor read-out) visit only the terrain.
enum NodeMask : osg::Node::NodeMask {
    kTerrainMask = 0x1,
    kFluidMask = 0x2,
    kMarkerMask = 0x4,
    kHudMask = 0x8,
};

}  // namespace gisfluid::viewer
