#pragma once
/// @file TerrainNode.h
/// The DEM as drawn: one indexed triangle mesh over the Heightfield's nodes, split exactly like
/// Heightfield::sample() (eq. 4.1): cell (m, n) is cut along its diagonal from node (m, n) to
/// node (m+1, n+1) into triangle 1 {(m,n), (m,n+1), (m+1,n+1)} and triangle 2
/// {(m,n), (m+1,n), (m+1,n+1)}, so what is seen is what the fluid touches. A triangle that
/// touches a nodata node is not drawn (a hole, as in the solver). Node (c, r) is the vertex
/// (c dx, h, r dz) in the world frame (see SceneFrame.h); normals come from central differences.
/// Shaded by shaders/terrain.*: a hillshade (sun from the north-west, 45 degrees up) times an
/// elevation colour ramp, or (setRoughnessShown) a ramp of the bed's Manning's n, from the
/// terrain's roughness map where it has one and the scene's n elsewhere (0 pale, smooth; 0.05
/// dark green, the roughest the law takes). With a sea level (terrain.sea_level) the terrain at
/// or below it is drawn flat sea-coloured instead (display only). With an image (setImagery:
/// terrain.imagery warped onto the DEM's extent) the terrain can show it instead, lightly
/// hillshaded; texture coordinates come from the world position in the shader, so the one
/// mesh and every paged tile take it alike. The footprint (setFootprint: where the water has
/// been, the largest depth each cell held) is draped the same way, in the water's depth colours
/// over the cells that held water, one square a DEM cell as a raster layer. A k-d tree is built
/// so that picking stays fast.
#include <osg/Geode>
#include <osg/Group>
#include <osg/Geometry>
#include <osg/Uniform>

#include "gisfluid/core/Footprint.h"
#include "gisfluid/core/Heightfield.h"
#include "gisfluid/io/ImageryRaster.h"

namespace gisfluid::viewer {

/// Heightfields of more nodes than this are drawn as a paged quadtree of tiles.
constexpr std::size_t kPagedTerrainNodes = std::size_t(1) << 21;

class TerrainNode : public osg::Group {
public:
    /// @param fallbackManningN the n shown where the terrain's roughness map has none
    /// @param pagedAbove a heightfield of more nodes is drawn as a paged quadtree of tiles
    ///        (level of detail); up to it, as one mesh. @p terrain must outlive the node.
    explicit TerrainNode(const Heightfield& terrain, float fallbackManningN = 0.f,
                         std::size_t pagedAbove = kPagedTerrainNodes);
    ~TerrainNode() override;

    /// Display exaggeration of heights (the hillshade follows it; the geometry is scaled by the
    /// scene transform, not here).
    void setVerticalScale(float s);
    void setRoughnessShown(bool shown);
    bool roughnessShown() const { return m_roughnessShown; }
    /// The image draped on the terrain (texture unit 1; OSG downsamples it further if the GPU's
    /// GL_MAX_TEXTURE_SIZE is smaller still).
    void setImagery(const io::ImageryOnGrid& image);
    bool hasImagery() const { return m_hasImagery; }
    /// The image instead of the colour ramps (needs setImagery).
    void setImageryShown(bool shown);
    bool imageryShown() const { return m_imageryShown; }
    /// The footprint's largest depths (texture unit 2, its box only): a cell water has been over
    /// is tinted with the water's depth ramp, 0 .. @p depthMax (m), as the water's legend reads.
    /// A box over 8192 cells across is drawn at every k-th cell (the largest of each k x k block).
    void setFootprint(const FootprintRaster& footprint, float depthMax);
    void setFootprintShown(bool shown);
    bool footprintShown() const { return m_footprintShown; }
    /// Terrain at or below this height (m, true elevation) is drawn as sea; NaN: no sea.
    void setSeaLevel(double level);
    /// The one mesh's triangles (0 when paged).
    std::size_t triangleCount() const { return m_triangles; }
    /// The one mesh (null when paged).
    osg::Geometry* geometry() { return m_geometry.get(); }
    bool paged() const { return m_source > 0; }
    /// Levels of the quadtree (0: one mesh); the leaves are the full-resolution tiles.
    int levels() const { return m_levels; }

private:
    osg::ref_ptr<osg::Geometry> m_geometry;
    osg::ref_ptr<osg::Uniform> m_verticalScale, m_showRoughness, m_seaLevel, m_showImagery;
    osg::ref_ptr<osg::Uniform> m_showFootprint, m_footprintOrigin, m_footprintSize;
    osg::ref_ptr<osg::Image> m_footprintImage;
    bool m_roughnessShown = false, m_hasImagery = false, m_imageryShown = false, m_footprintShown = false;
    std::size_t m_triangles = 0;
    int m_source = 0, m_levels = 0;
};

}  // namespace gisfluid::viewer
