#pragma once
/// @file FluidNode.h
/// The water as drawn. `render.surface` decides what is built at all:
///   mesh      the Marching Cubes surface (gisfluid::MarchingCubes), shaded by shaders/water.*
///             (Fresnel-like view-dependent colour and a sun highlight); the particles view is
///             built only when the toggle first asks for it;
///   particles point sprites (shaders/particles.*), no surface extraction ever;
///   none      no FluidNode at all (the caller does not create one).
/// update() rebuilds the shown geometry from a SimulationSnapshot in place: the same
/// osg::Geometry, the same vertex/normal/index arrays (std::vector capacity is kept), dirty() on
/// each, so the VBOs are re-filled and no node, geometry or array object is created per frame.
/// The surface itself is built where the snapshot is taken (SimulationRunner, on the solver's
/// thread in the window), so the mesh drawn and the particles drawn are always of one step.
#include <osg/Geode>
#include <osg/Geometry>
#include <memory>
#include <vector>

#include "gisfluid/core/MarchingCubes.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/SimulationRunner.h"

namespace gisfluid::viewer {

enum class SurfaceMode { None, Particles, Mesh };
/// "mesh" | "particles" | "none" (anything else: Mesh).
SurfaceMode surfaceModeFromName(const std::string& name);
const char* surfaceModeName(SurfaceMode mode);

/// Marching Cubes settings for a simulation: cell = `cellSize` (<= 0: the particle radius),
/// support and mass from the solver, iso = isoFraction * rho_0 (paper eq. 5.1).
MarchingCubesSettings surfaceSettings(const Simulation& sim, double isoFraction, double cellSize,
                                      SurfaceKernel kernel = SurfaceKernel::Anisotropic);

/// A depth colour ramp of 0 .. depthRampMax(r) metres (light to dark; deeper: the darkest): ten
/// particle radii (about five layers of particles), rounded up to 1, 2 or 5 x 10^k: the top a
/// water node and the HUD start with, until the viewer's DepthRamp sets theirs.
float depthRampMax(float particleRadius);
/// The depth ramp's top as the viewer uses it (the water's colours, the footprint's, the HUD's
/// legend): fixed (render.depth_max > 0: the scene says), or grown with the water (auto): the
/// nice number (1, 2 or 5 x 10^k m) at or above the deepest water seen so far, one particle
/// diameter at the least (the thinnest layer the surface resolves), so that the ramp spans the
/// depths the run has, a 9 m deep flood of 4.5 m particles as a 1 m deep pool of 0.5 m ones. It
/// only grows while the run goes on, so a colour keeps its meaning from frame to frame, and
/// starts again from its least on a reset.
class DepthRamp {
public:
    /// fixedTop > 0: always that (m); <= 0: auto.
    DepthRamp(float particleRadius, double fixedTop);
    float top() const { return m_top; }
    bool fixed() const { return m_fixed; }
    /// Water @p depth m deep was seen. @return true when the top grew.
    bool see(float depth);
    /// Back to its least (auto) after the water was taken away.
    void reset();

private:
    float m_least;
    float m_top;
    bool m_fixed;
};
/// The speed ramp (key u): 0 .. twice the speed of a free fall through ten particle radii,
/// sqrt(2 g 10 r), rounded up to 1, 2 or 5 x 10^k m/s.
float speedRampMax(float particleRadius);

/// What the water's colour tells (key u): its depth (the default) or its speed.
enum class WaterColour { Depth, Speed };
/// The top of the water's colour ramp (water.frag's u_valueMax): speedRampMax(r) for the speed
/// colours, the depth ramp's top for the depth colours.
float waterRampTop(WaterColour colour, float particleRadius, float depthTop);

class FluidNode : public osg::Geode {
public:
    FluidNode(const Simulation& sim, SurfaceMode mode);

    /// Shows @p snapshot's particles or its surface (when it carries one), unless it is the one
    /// shown already and `force` is false.
    void update(const std::shared_ptr<const SimulationSnapshot>& snapshot, bool force = false);
    /// Mesh <-> particles. @return the mode now shown
    SurfaceMode toggle();
    SurfaceMode shown() const { return m_shown; }
    /// The viewport height in pixels (sizes the particle sprites).
    void setViewportHeight(float px) { if (m_viewportHeight) m_viewportHeight->set(px); m_viewportPx = px; }
    std::size_t triangles() const { return m_triangles; }
    /// Depth <-> speed colours (the shown snapshot is recoloured at once). @return the new one
    WaterColour toggleWaterColour();
    WaterColour waterColour() const { return m_colour; }
    /// The depth ramp's top (m; DepthRamp); the shown surface takes it at once (its vertices carry
    /// metres, the shader divides).
    void setDepthRampMax(float top);
    /// The deepest vertex of the fine surface last built (m; the depth it is coloured by); 0 with
    /// none, or while the water is coloured by speed.
    float deepestShown() const { return m_deepest; }
    /// The serial of the snapshot shown (0: none yet).
    std::uint64_t shownSerial() const { return m_lastSerial; }
    /// Geometry objects created so far (tests: stays constant across frames).
    int geometriesCreated() const { return m_geometriesCreated; }
    /// The surface level a view draws where a pixel covers @p metresPerPixel at the water's
    /// nearest point: 0 the fine surface, k the k-th far level of the shown snapshot (the
    /// coarsest whose cube is no wider than that pixel).
    int levelFor(double metresPerPixel) const;
    /// The level the last cull drew (-1: none drawn yet).
    int levelDrawn() const { return m_levelDrawn; }


protected:
    ~FluidNode() override;  // where LevelDrawable is whole

private:
    void buildMeshGeometry();
    void buildPointGeometry();
    void updateMesh(const SimulationSnapshot& s);
    struct LevelDrawable;
    class WantedLevel;
    class LevelCull;
    LevelDrawable& levelDrawable(std::size_t k);  ///< the k-th far level's (made on first use)
    void updatePoints(const SimulationSnapshot& s);

    static constexpr unsigned kDepthAttrib = 6;  ///< a_value (not a fixed-function alias in use)
    float m_radius;
    const Heightfield* m_terrain;  ///< the terrain under the water (null: a tank)
    osg::ref_ptr<osg::FloatArray> m_meshDepth;   ///< per vertex: depth or speed (a_value)
    osg::ref_ptr<osg::Uniform> m_valueMax;       ///< u_valueMax: the ramp's top
    WaterColour m_colour = WaterColour::Depth;
    float m_depthTop;          ///< the depth ramp's top (setDepthRampMax)
    float m_deepest = 0.f;     ///< deepestShown()
    SurfaceMode m_shown;
    std::shared_ptr<const SimulationSnapshot> m_snapshot;
    std::size_t m_triangles = 0;
    osg::ref_ptr<osg::Geometry> m_meshGeom, m_pointGeom;
    osg::ref_ptr<osg::Vec3Array> m_meshVerts, m_meshNormals, m_pointVerts;
    osg::ref_ptr<osg::DrawElementsUInt> m_meshIndices;
    osg::ref_ptr<osg::DrawArrays> m_pointPrims;
    osg::ref_ptr<osg::Uniform> m_viewportHeight;
    std::vector<std::unique_ptr<LevelDrawable>> m_levels;  ///< the far levels' drawables
    std::vector<float> m_levelCells;  ///< of the shown snapshot's levels (m)
    int m_levelWanted = 0;  ///< by this cull traversal's view (WantedLevel)
    mutable int m_levelDrawn = -1;
    std::uint64_t m_lastSerial = 0;
    int m_geometriesCreated = 0;
    float m_viewportPx = 720.f;
};

}  // namespace gisfluid::viewer
