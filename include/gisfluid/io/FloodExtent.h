#pragma once
/// @file FloodExtent.h
/// The flooded extent as vector polygons (--extent FILE.gpkg or FILE.geojson): the DEM cells that
/// were ever wet (depth >= the wet depth, as --arrival counts them), each 4-connected group of
/// them one polygon traced along the cells' edges by GDAL's polygonizer (GDALPolygonize), holes
/// included, in the DEM's own CRS, so that it lies on the DEM and on the result rasters in QGIS.
/// Each polygon carries its area, its cell count, its largest depth and its first wet time.
/// Written atomically (to "<path>.partial", renamed when complete), as the rasters are.
#include <cstdint>
#include <string>
#include <vector>

#include "gisfluid/io/RasterWriter.h"

namespace gisfluid::io {

/// The groups of 4-connected wet cells of a grid: label[i] = the group of cell i (1, 2, ... in
/// the order of each group's first cell, row-major), 0 where the cell is dry.
struct WetGroups {
    std::vector<std::int32_t> label;
    std::size_t groups = 0;
};

/// Labels the 4-connected groups of cells where wet[i] != 0 (row-major, cols x rows).
WetGroups labelWetGroups(int cols, int rows, const std::vector<std::uint8_t>& wet);

/// One group's attributes, index = label - 1.
struct ExtentPiece {
    double areaM2 = 0.0;       ///< the sum of its cells' areas (m^2)
    std::size_t cells = 0;
    float maxDepthM = 0.f;     ///< the largest depth any of its cells held (m)
    float firstWetS = -1.f;    ///< the earliest time one of its cells got wet (s)
};

/// Writes the groups' polygons (layer "flood_extent", fields area_m2, cells, max_depth_m,
/// first_wet_s) as a GeoPackage (.gpkg) or GeoJSON (.geojson, .json) by the path's extension,
/// the grid's CRS on the layer. No group: a valid file with no feature. Throws InputError naming
/// @p path when the folder is missing or read-only or GDAL fails; no file is left behind then.
void writeFloodExtent(const std::string& path, const RasterGeoref& georef, const WetGroups& groups,
                      const std::vector<ExtentPiece>& pieces, const std::string& description);

}  // namespace gisfluid::io
