#pragma once
/// @file FluidNode.h
/// The water as drawn. `render.surface` decides what is built at all:
///   mesh      the Marching Cubes surface (gisfluid::MarchingCubes), shaded by shaders/water.*
///             (Fresnel-like view-dependent colour and a sun highlight); the particles view is
///             built only when the toggle first asks for it;
///   particles point sprites (shaders/particles.*), no surface extraction ever;
///   none      no FluidNode at all (the caller does not create one).
/// update() rebuilds the shown geometry from the simulation in place: the same osg::Geometry,
/// the same vertex/normal/index arrays (std::vector capacity is kept), dirty() on each, so the
/// VBOs are re-filled and no node, geometry or array object is created per frame. The surface
/// time goes to Simulation::stageMs().surface.
#include <osg/Geode>
#include <osg/Geometry>
#include <memory>

#include "gisfluid/core/MarchingCubes.h"
#include "gisfluid/core/Simulation.h"

namespace gisfluid::viewer {

enum class SurfaceMode { None, Particles, Mesh };
/// "mesh" | "particles" | "none" (anything else: Mesh).
SurfaceMode surfaceModeFromName(const std::string& name);
const char* surfaceModeName(SurfaceMode mode);

/// Marching Cubes settings for a simulation: cell = `cellSize` (<= 0: the particle radius),
/// support and mass from the solver, iso = isoFraction * rho_0 (paper eq. 5.1).
MarchingCubesSettings surfaceSettings(const Simulation& sim, double isoFraction, double cellSize);

class FluidNode : public osg::Geode {
public:
    FluidNode(Simulation& sim, SurfaceMode mode, const MarchingCubesSettings& mc);

    /// Re-reads the particles (and extracts the surface when the mesh is shown), unless the
    /// simulation has not stepped since the last update and `force` is false.
    void update(bool force = false);
    /// Mesh <-> particles. @return the mode now shown
    SurfaceMode toggle();
    SurfaceMode shown() const { return m_shown; }
    /// The viewport height in pixels (sizes the particle sprites).
    void setViewportHeight(float px) { if (m_viewportHeight) m_viewportHeight->set(px); m_viewportPx = px; }
    std::size_t triangles() const { return m_mesh.triangleCount(); }
    /// Geometry objects created so far (tests: stays constant across frames).
    int geometriesCreated() const { return m_geometriesCreated; }

private:
    void buildMeshGeometry();
    void buildPointGeometry();
    void updateMesh();
    void updatePoints();

    Simulation& m_sim;
    SurfaceMode m_shown;
    MarchingCubesSettings m_mcSettings;
    std::unique_ptr<MarchingCubes> m_mc;
    SurfaceMesh m_mesh;
    osg::ref_ptr<osg::Geometry> m_meshGeom, m_pointGeom;
    osg::ref_ptr<osg::Vec3Array> m_meshVerts, m_meshNormals, m_pointVerts;
    osg::ref_ptr<osg::DrawElementsUInt> m_meshIndices;
    osg::ref_ptr<osg::DrawArrays> m_pointPrims;
    osg::ref_ptr<osg::Uniform> m_viewportHeight;
    std::uint64_t m_lastSteps = ~0ull;
    std::size_t m_lastCount = ~std::size_t(0);
    int m_geometriesCreated = 0;
    float m_viewportPx = 720.f;
};

}  // namespace gisfluid::viewer
