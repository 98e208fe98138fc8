#pragma once
/// @file SourceMarkers.h
/// A red vertical mark over every fluid source (from the ground up), refreshed when the sources
/// change; the same geometry and arrays are reused. And a yellow flag at every gauge
/// (--gauge, --gauges): half a source's mark high, its pennant pointing east, so that the
/// places a run records read apart from the places it releases water.
#include <osg/Geode>
#include <array>
#include <vector>
#include <osg/Geometry>

#include "gisfluid/core/Simulation.h"

namespace gisfluid::viewer {

class SourceMarkers : public osg::Geode {
public:
    explicit SourceMarkers(const Simulation& sim);
    /// Rebuilds the marks when the number or places of the sources changed.
    void update(const std::vector<Emitter>& sources);
    /// Flags at these places (local x, z on the terrain); replaces the ones shown.
    void setGauges(const std::vector<std::array<float, 2>>& xz);

private:
    const Simulation& m_sim;
    osg::ref_ptr<osg::Geometry> m_geom;
    osg::ref_ptr<osg::Vec3Array> m_verts;
    osg::ref_ptr<osg::DrawArrays> m_prims;
    osg::ref_ptr<osg::Geometry> m_gaugeGeom;
    std::vector<float> m_shownXz;  ///< x, z of the sources marked
    bool m_built = false;
    float m_height = 1.f;
};

}  // namespace gisfluid::viewer
