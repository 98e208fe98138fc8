#pragma once
/// @file DemReader.h
/// Reads a single-band GDAL raster (GeoTIFF, Esri ASCII grid, SRTM .hgt, VRT, ...) into a
/// Heightfield in local metres, with its geotransform, nodata mask and CRS.
#include <cstddef>
#include <limits>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "gisfluid/core/Heightfield.h"

namespace gisfluid::io {

/// The range of DEM cell sizes gisfluid takes (m, after degrees are converted): from a lab
/// flume's scan to a continent's grid; outside it the DEM is refused, naming its cell size.
constexpr double kMinDemCellMetres = 0.01;
constexpr double kMaxDemCellMetres = 20000.0;
/// Elevations (after the band's scale and offset) beyond +-this are refused, naming the cell:
/// ten thousand km, past any relief in any unit a DEM is kept in (metres, feet, millimetres),
/// and far enough under float's limit for the normals and the contact to stay finite. Cells at
/// the limit itself (+-3.4028235e38, the nodata some GIS tools write without declaring it) are
/// read as nodata, with a note.
constexpr double kMaxElevationMetres = 1e7;

struct DemReadOptions {
    int band = 0;                     ///< 1-based band; 0 = the only band (error if several)
    double cellSizeIfNoGeoref = 0.0;  ///< >0: accept a raster without geotransform, in these units
    double extraNodata = std::numeric_limits<double>::quiet_NaN();  ///< one more value read as
                                      ///< nodata (terrain.nodata); NaN: only the raster's own
    std::size_t maxCells = 64u << 20; ///< larger grids are downsampled (a message says so);
                                      ///< values below 9 act as 9 (the 3 x 3 minimum)
    bool hasRegion = false;           ///< read only the pixels that `region` touches (--region)
    double region[4] = {0, 0, 0, 0};  ///< minX, minY, maxX, maxY in the DEM's CRS
    std::string regionName = "region";  ///< how messages name the region (e.g. "--region ...")
    bool quiet = false;               ///< no warning or note lines on stderr (gisfluid -q)
    /// Places in the DEM's CRS where the water starts (the sources). A DEM over maxCells is then
    /// read at full resolution in the largest window of the budget around them (a note says
    /// so), instead of averaged down everywhere; without them, or when they spread wider than
    /// such a window, it is averaged down. A region (hasRegion) wins.
    std::vector<std::pair<double, double>> focus;
    bool focusOnCentre = false;  ///< no focus given: the DEM's centre is one (the default source's place)
    /// Called with the fraction read so far (0..1] after each strip of rows (a progress line).
    std::function<void(double)> progress;
};

/// Throws gisfluid::InputError naming the file for: a missing/empty/unreadable/non-raster
/// file, a truncated or corrupt raster, several bands with no band chosen, an all-nodata
/// raster, fewer than 3 x 3 nodes, a raster without georeference (unless
/// cellSizeIfNoGeoref > 0), a rotated geotransform. GDAL's own error output is silenced
/// during the read; its last message goes into the exception. A grid over maxCells nodes is
/// read averaged down to fit (never at full size; at least 3 x 3). Prints one warning line to
/// stderr for a DEM without a CRS, one note line when it downsamples.
/// With a region, only the pixels the box touches are read (a box edge inside a pixel takes
/// the whole pixel), before any downsampling; InputError naming the region and the DEM's
/// extent when the box misses the DEM or covers fewer than 3 x 3 of its pixels. The result's
/// MapFrame::geoTransform is the geotransform of the grid read (cropped, downsampled).
Heightfield readDem(const std::string& path, const DemReadOptions& options = {});

}  // namespace gisfluid::io
