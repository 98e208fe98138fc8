#pragma once
/// @file DemReader.h
/// Reads a single-band GDAL raster (GeoTIFF, Esri ASCII grid, SRTM .hgt, VRT, ...) into a
/// Heightfield in local metres, with its geotransform, nodata mask and CRS.
#include <cstddef>
#include <string>

#include "gisfluid/core/Heightfield.h"

namespace gisfluid::io {

struct DemReadOptions {
    int band = 0;                     ///< 1-based band; 0 = the only band (error if several)
    double cellSizeIfNoGeoref = 0.0;  ///< >0: accept a raster without geotransform, in these units
    std::size_t maxCells = 64u << 20; ///< larger grids are downsampled (a message says so)
};

/// Throws gisfluid::InputError naming the file for: a missing/unreadable/non-raster file, a
/// truncated or corrupt raster, several bands with no band chosen, an all-nodata raster,
/// fewer than 2x2 nodes, a raster without georeference (unless cellSizeIfNoGeoref > 0),
/// a rotated geotransform. Prints one warning line to stderr for a DEM without a CRS.
Heightfield readDem(const std::string& path, const DemReadOptions& options = {});

}  // namespace gisfluid::io
