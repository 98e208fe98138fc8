#pragma once
/// @file SurfaceLod.h
/// Coarser copies of the water surface for a far view. A Marching Cubes mesh has a vertex or
/// two per cell of about one particle radius; seen from a view in which a pixel covers many
/// cells, its triangles are far below a pixel and a software renderer still sets up and bins
/// every one of them (at 100k particles on the Jacksboro DEM's start view, the water took as
/// long to draw as the whole terrain). Vertex clustering (Rossignac & Borrel 1993, "Multi-
/// resolution 3D approximations for rendering complex scenes"): the vertices of each cube of a
/// coarser grid merge into one at their mean. A triangle whose three corners stay apart stays
/// a triangle (a second copy of it goes: the top and the bottom of a sheet thinner than the
/// cube meet there; the water's shader is two-sided); one that collapses to an edge becomes a
/// line, one that collapses to a point a point, as in Rossignac & Borrel: a rivulet or a drop
/// narrower than a pixel still shows, as a line or a dot a pixel wide.
#include <cstdint>
#include <vector>

#include "gisfluid/core/MarchingCubes.h"

namespace gisfluid {

/// One coarser copy of the surface, good where a pixel covers at least @ref cell metres.
struct SurfaceLevel {
    float cell = 0.f;                   ///< the clustering cube's edge (m)
    SurfaceMesh mesh;                   ///< its vertices and triangles
    std::vector<std::uint32_t> lines;   ///< pairs of vertices: collapsed triangles, no triangle's edge
    std::vector<std::uint32_t> points;  ///< vertices in no triangle nor line
    std::size_t lineCount() const { return lines.size() / 2; }
};

/// @p level's triangles, lines and points with their vertices merged per cube of edge @p cell
/// (m; > 0), the grid anchored at the world origin. Normals are the normalised sums of the
/// merged vertices' normals; every kept triangle keeps its corners' order (its winding).
SurfaceLevel clusterVertices(const SurfaceLevel& level, float cell);
/// The same, from a mesh of triangles only (a Marching Cubes surface).
SurfaceLevel clusterVertices(const SurfaceMesh& mesh, float cell);

/// The coarser copies of @p mesh at cubes of @p cells (m, ascending, each a whole multiple of
/// the one before), each clustered from the one before at a fraction of the work: the grids
/// nest, so the clusters and what they keep are those of clustering the original (the
/// positions are means of means).
std::vector<SurfaceLevel> surfaceLevels(const SurfaceMesh& mesh, const std::vector<float>& cells);

}  // namespace gisfluid
