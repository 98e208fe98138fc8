#pragma once
/// @file ImageryRaster.h
/// An image draped on the terrain (terrain.imagery, --imagery: an orthophoto, a satellite scene,
/// a scanned map), warped onto the DEM's extent by GDAL's warper like the roughness raster.
#include <cstdint>
#include <string>
#include <vector>

#include "gisfluid/core/Heightfield.h"

namespace gisfluid::io {

/// RGBA, 8 bits a channel, row-major from the DEM's first (northern) row: pixel (i, j) covers
/// the DEM's extent [x0 + i w, x0 + (i + 1) w) (w = extent / width), so node (c, r) of the DEM
/// lies at texture coordinates ((c + 0.5) / cols, (r + 0.5) / rows).
struct ImageryOnGrid {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgba;   ///< alpha 0 where the image has no data (or does not reach)
    int sourceWidth = 0, sourceHeight = 0, bands = 0;
    bool downsampled = false;         ///< the image's resolution over the DEM was over maxSize
    std::string note;                 ///< what was done (size, bands, downsampling), for the log
};

/// Reads `path` (any GDAL raster with 1 band: grey, 3: RGB, 4: RGBA) and warps it onto `dem`'s
/// extent (bilinear; reprojected when both carry a CRS), at about the image's own resolution
/// there, at least the DEM's, and at most maxSize pixels along either side (the texture limit:
/// a finer image is downsampled, with a note). Bytes are taken as they are; other types are
/// stretched from each band's minimum to its maximum. Throws InputError naming the file for: a
/// file GDAL cannot open as a raster (missing, a directory, a FIFO, not a raster), a band count
/// other than 1, 3 or 4, no geotransform, no overlap with the DEM; and for a DEM without a
/// geotransform (a synthetic one).
ImageryOnGrid readImageryOnto(const std::string& path, const Heightfield& dem, int maxSize = 4096);

}  // namespace gisfluid::io
