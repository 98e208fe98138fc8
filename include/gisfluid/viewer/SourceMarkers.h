#pragma once
/// @file SourceMarkers.h
/// A red vertical mark over every fluid source (from the ground up), refreshed when the sources
/// change; the same geometry and arrays are reused.
#include <osg/Geode>
#include <vector>
#include <osg/Geometry>

#include "gisfluid/core/Simulation.h"

namespace gisfluid::viewer {

class SourceMarkers : public osg::Geode {
public:
    explicit SourceMarkers(const Simulation& sim);
    /// Rebuilds the marks when the number or places of the sources changed.
    void update(const std::vector<Emitter>& sources);

private:
    const Simulation& m_sim;
    osg::ref_ptr<osg::Geometry> m_geom;
    osg::ref_ptr<osg::Vec3Array> m_verts;
    osg::ref_ptr<osg::DrawArrays> m_prims;
    std::vector<float> m_shownXz;  ///< x, z of the sources marked
    bool m_built = false;
    float m_height = 1.f;
};

}  // namespace gisfluid::viewer
