#pragma once
/// @file RasterWriter.h
/// Single-band Float32 GeoTIFFs on the DEM's own grid: same size, geotransform and CRS as the
/// raster the Heightfield was read from (or its cropped / downsampled grid), so that a result
/// lies exactly on the DEM in QGIS. Written atomically (to "<path>.partial", renamed when
/// complete): a failed write leaves no file and never clobbers an earlier one.
#include <string>
#include <vector>

#include "gisfluid/core/Heightfield.h"

namespace gisfluid::io {

/// The georeference of a raster grid: pixel (col, row) covers
/// X in [gt[0] + col gt[1], gt[0] + (col+1) gt[1]], Y likewise with gt[3], gt[5].
struct RasterGeoref {
    int cols = 0, rows = 0;
    double geoTransform[6] = {0, 1, 0, 0, 0, 1};
    std::string crsWkt;  ///< "" = no CRS
};

/// The georeference of a Heightfield's grid (its nodes are pixel centres): the DEM reader's
/// geotransform when the frame holds one (MapFrame::geoTransform), else rebuilt from the frame's
/// origin and units-per-metre factors (a synthetic terrain: local metres, no CRS).
RasterGeoref georefOf(const Heightfield& terrain);

/// Nodata value of every raster gisfluid writes.
constexpr double kRasterNodata = -9999.0;

/// Writes @p values (row-major, cols x rows) as a Float32 GeoTIFF (DEFLATE-compressed, tiled)
/// with @p nodata as the band's nodata value and @p description as the band's description.
/// Throws InputError naming @p path when the folder is missing or read-only, the values do not
/// match the grid, or GDAL fails; no file is left behind then.
void writeGeoTiff(const std::string& path, const RasterGeoref& georef,
                  const std::vector<float>& values, double nodata = kRasterNodata,
                  const std::string& description = "");

}  // namespace gisfluid::io
