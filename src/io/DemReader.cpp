/// @file DemReader.cpp
/// GDAL raster -> Heightfield in local metres (see DemReader.h).
///
/// Conventions:
///  - Heightfield nodes are PIXEL CENTRES: node (col, row) is the centre of pixel (col, row), so
///    the map coordinates of node (0, 0) are (gt[0] + 0.5 gt[1], gt[3] + 0.5 gt[5]).
///  - Rows always map to +z and columns to +x; a flipped raster (gt[1] < 0 or gt[5] > 0) keeps
///    its signs in MapFrame::unitsPerMetreX/Y.
///  - Horizontal units: projected map units x linear-unit factor (feet become metres);
///    geographic degrees become metres around the DEM's centre latitude (equirectangular);
///    a DEM without CRS runs in its map units taken as metres (one warning line).
///  - Heights: the band values (with the band's scale/offset applied) in the CRS vertical unit
///    are taken as metres as they are; no vertical unit conversion is done.
///  - Memory: the raster is read in strips of rows, each strip's GDAL block cache flushed
///    behind it, straight into the final float buffer; a grid over options.maxCells is read
///    downsampled by GDAL's average resampling, so cols*rows floats are never allocated.
#include "gisfluid/io/DemReader.h"

#include <gdal.h>
#include <gdal_priv.h>
#include <cpl_error.h>
#include <cpl_vsi.h>
#include <ogr_spatialref.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <limits>
#include <memory>
#include <new>
#include <mutex>
#include <sstream>
#include <string>
#include <vector>

#include "gisfluid/core/Error.h"

#include "GdalSupport.h"

namespace gisfluid::io {

using detail::DatasetPtr;
using detail::gdalMessage;
using detail::openRaster;
using detail::quoted;
using detail::QuietGdalErrors;
using detail::readDone;
using detail::readRowsInOrder;
using detail::readsRowsInOrder;
using detail::registerGdalOnce;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kMinNodes = 3;  ///< the smallest DEM accepted is kMinNodes x kMinNodes nodes

std::string fmt(double v) { return detail::formatNumber(v, 6); }

/// Metres per degree of latitude / longitude at latitude phi (degrees): the standard series
/// for the WGS84 ellipsoid.
double metresPerDegreeLat(double phiDeg) {
    const double p = phiDeg * kPi / 180.0;
    return 111132.92 - 559.82 * std::cos(2 * p) + 1.175 * std::cos(4 * p) -
           0.0023 * std::cos(6 * p);
}
double metresPerDegreeLon(double phiDeg) {
    const double p = phiDeg * kPi / 180.0;
    return 111412.84 * std::cos(p) - 93.5 * std::cos(3 * p) + 0.118 * std::cos(5 * p);
}

struct Axes {
    double metresPerUnitX = 1.0;  ///< local metres per CRS unit along map X
    double metresPerUnitY = 1.0;  ///< local metres per CRS unit along map Y
    bool geographic = false;
};

}  // namespace

Heightfield readDem(const std::string& path, const DemReadOptions& options) {
    registerGdalOnce();
    QuietGdalErrors quiet;
    const std::string q = quoted(path);

    // ---- open ----
    DatasetPtr ds = openRaster(path, "DEM");
    const int nBands = ds->GetRasterCount();
    int bandIndex = options.band;
    if (bandIndex == 0) {
        if (nBands > 1)
            throw InputError("DEM " + q + " has " + std::to_string(nBands) +
                             " bands; choose one with terrain.band (1.." +
                             std::to_string(nBands) + ")");
        bandIndex = 1;
    }
    if (bandIndex < 1 || bandIndex > nBands)
        throw InputError("DEM " + q + ": band " + std::to_string(bandIndex) +
                         " is out of range; the DEM has " + std::to_string(nBands) +
                         (nBands == 1 ? " band" : " bands"));
    GDALRasterBand* band = ds->GetRasterBand(bandIndex);
    if (!band) throw InputError("cannot read DEM " + q + ": " + gdalMessage("no such band"));

    int cols = ds->GetRasterXSize();  // of the window read: the whole raster or the region
    int rows = ds->GetRasterYSize();
    int winX0 = 0, winY0 = 0;         // the window's first pixel (column, row) in the raster
    // Nodes are pixel centres; 3 x 3 is the smallest grid with an interior node, anything
    // smaller is a strip or a point rather than terrain.
    if (cols < kMinNodes || rows < kMinNodes)
        throw InputError("DEM " + q + " is " + std::to_string(cols) + " x " +
                         std::to_string(rows) + " nodes; a DEM needs at least " +
                         std::to_string(kMinNodes) + " x " + std::to_string(kMinNodes));

    // ---- CRS ----
    const OGRSpatialReference* srs = ds->GetSpatialRef();
    if (srs && srs->IsEmpty()) srs = nullptr;
    std::string crsWkt;
    if (srs) {
        char* wkt = nullptr;
        if (srs->exportToWkt(&wkt) == OGRERR_NONE && wkt) crsWkt = wkt;
        CPLFree(wkt);
    }

    // ---- geotransform ----
    double gt[6] = {0, 1, 0, 0, 0, 1};
    bool georef = ds->GetGeoTransform(gt) == CE_None;
    // Some drivers report the default identity transform for an unreferenced image.
    if (georef && !srs && gt[0] == 0 && gt[1] == 1 && gt[2] == 0 && gt[3] == 0 && gt[4] == 0 &&
        gt[5] == 1)
        georef = false;
    bool warnedNoCrs = false;
    if (!georef) {
        if (!(options.cellSizeIfNoGeoref > 0)) {
            std::string msg = "DEM " + q +
                              " has no georeference (geotransform); georeference it (e.g. "
                              "gdal_translate -a_ullr ... -a_srs ...) or give a cell size to "
                              "read it as an unreferenced grid";
            if (ds->GetGCPCount() > 0)
                msg += " (it has ground control points only: warp it with gdalwarp first)";
            throw InputError(msg);
        }
        const double cs = options.cellSizeIfNoGeoref;
        // Origin 0,0 at node (0,0); rows run towards -Y as in an image.
        gt[0] = -0.5 * cs;
        gt[1] = cs;
        gt[2] = 0;
        gt[3] = 0.5 * cs;
        gt[4] = 0;
        gt[5] = -cs;
        if (!options.quiet) std::cerr << "warning: DEM " << q << " has no georeference; using a cell size of "
                  << fmt(cs) << (srs ? " CRS units" : " m") << "\n";
        warnedNoCrs = true;
    }
    if (gt[2] != 0.0 || gt[4] != 0.0)
        throw InputError("DEM " + q +
                         " has a rotated geotransform; warp it north-up first (gdalwarp)");
    if (!(gt[1] != 0.0) || !(gt[5] != 0.0) || !std::isfinite(gt[1]) || !std::isfinite(gt[5]) ||
        !std::isfinite(gt[0]) || !std::isfinite(gt[3]))
        throw InputError("DEM " + q + " has an invalid geotransform (pixel size " + fmt(gt[1]) +
                         " x " + fmt(gt[5]) + ")");

    // ---- region (a crop before reading): the pixels the box touches ----
    if (options.hasRegion) {
        const double* b = options.region;
        auto span = [](double lo, double hi, double o, double d, int n, int& i0, int& i1) {
            const double a = (lo - o) / d, c = (hi - o) / d;
            i0 = std::max(0, int(std::floor(std::min(a, c) + 1e-9)));
            i1 = std::min(n, int(std::ceil(std::max(a, c) - 1e-9)));
        };
        int c0, c1, r0, r1;
        span(b[0], b[2], gt[0], gt[1], cols, c0, c1);
        span(b[1], b[3], gt[3], gt[5], rows, r0, r1);
        const double ex0 = std::min(gt[0], gt[0] + cols * gt[1]), ex1 = std::max(gt[0], gt[0] + cols * gt[1]);
        const double ey0 = std::min(gt[3], gt[3] + rows * gt[5]), ey1 = std::max(gt[3], gt[3] + rows * gt[5]);
        auto coord = [](double v) {
            char buf[40];
            std::snprintf(buf, sizeof buf, "%.10g", v);
            return std::string(buf);
        };
        const std::string extent = "the DEM covers X " + coord(ex0) + " .. " + coord(ex1) + ", Y " +
                                   coord(ey0) + " .. " + coord(ey1);
        if (!(b[0] < b[2]) || !(b[1] < b[3]) || c1 <= c0 || r1 <= r0)
            throw InputError(options.regionName + " lies outside DEM " + q + " (" + extent + ")");
        if (c1 - c0 < kMinNodes || r1 - r0 < kMinNodes)
            throw InputError(options.regionName + " covers only " + std::to_string(c1 - c0) + " x " +
                             std::to_string(r1 - r0) + " pixels of DEM " + q + "; a DEM needs at least " +
                             std::to_string(kMinNodes) + " x " + std::to_string(kMinNodes) + " (" + extent + ")");
        winX0 = c0;
        winY0 = r0;
        cols = c1 - c0;
        rows = r1 - r0;
        gt[0] += c0 * gt[1];
        gt[3] += r0 * gt[5];
    }

    // ---- around the sources: a DEM over the budget is read at full resolution where the water
    // starts, rather than averaged down everywhere (a region chosen by hand wins) ----
    const int fullCols = cols, fullRows = rows;
    std::string focusNote;
    std::vector<std::pair<double, double>> focusPoints = options.focus;
    if (focusPoints.empty() && options.focusOnCentre)  // the default source goes there
        focusPoints.push_back({gt[0] + 0.5 * cols * gt[1], gt[3] + 0.5 * rows * gt[5]});
    if (!options.hasRegion && !focusPoints.empty()) {
        const std::size_t cap = std::max<std::size_t>(options.maxCells, std::size_t(kMinNodes) * kMinNodes);
        if (std::size_t(cols) * std::size_t(rows) > cap) {
            double px0 = 1e300, px1 = -1e300, py0 = 1e300, py1 = -1e300;
            for (const auto& f : focusPoints) {
                const double px = (f.first - gt[0]) / gt[1], py = (f.second - gt[3]) / gt[5];
                px0 = std::min(px0, px); px1 = std::max(px1, px);
                py0 = std::min(py0, py); py1 = std::max(py1, py);
            }
            // the largest window of the budget's shape: square, or the DEM's width and a band
            int wc = std::min(cols, int(std::sqrt(double(cap))));
            int wr = std::min(rows, int(std::min<double>(double(cap) / wc, 2147483647.0)));
            wc = std::min(cols, int(std::min<double>(double(cap) / wr, double(cols))));
            const bool inside = px1 >= 0 && py1 >= 0 && px0 <= cols && py0 <= rows;
            if (inside && px1 - px0 <= 0.8 * wc && py1 - py0 <= 0.8 * wr) {
                const int c0 = std::clamp(int(std::lround(0.5 * (px0 + px1) - 0.5 * wc)), 0, cols - wc);
                const int r0 = std::clamp(int(std::lround(0.5 * (py0 + py1) - 0.5 * wr)), 0, rows - wr);
                focusNote = "DEM " + q + " is " + std::to_string(cols) + " x " + std::to_string(rows) +
                            " cells; reading the " + std::to_string(wc) + " x " + std::to_string(wr) +
                            " cells around the sources at full resolution (" + std::to_string(cap) +
                            "-cell budget; --region chooses another part)";
                winX0 = c0;
                winY0 = r0;
                cols = wc;
                rows = wr;
                gt[0] += c0 * gt[1];
                gt[3] += r0 * gt[5];
            }
        }
    }

    Axes axes;
    if (srs && srs->IsGeographic()) {
        double radPerUnit = srs->GetAngularUnits(nullptr);
        if (!(radPerUnit > 0)) radPerUnit = kPi / 180.0;
        const double degPerUnit = radPerUnit * 180.0 / kPi;
        // The geotransform is in GDAL's traditional GIS order: X = longitude, Y = latitude.
        const double latCentre = (gt[3] + 0.5 * rows * gt[5]) * degPerUnit;
        if (!(std::fabs(latCentre) <= 90.0))
            throw InputError("DEM " + q + " is geographic but its centre latitude is " +
                             fmt(latCentre) + " degrees");
        axes.geographic = true;
        axes.metresPerUnitX = metresPerDegreeLon(latCentre) * degPerUnit;
        axes.metresPerUnitY = metresPerDegreeLat(latCentre) * degPerUnit;
        if (!(axes.metresPerUnitX > 0))
            throw InputError("DEM " + q + " is geographic and lies at a pole (latitude " +
                             fmt(latCentre) + "); reproject it to a projected CRS first");
    } else if (srs) {
        // Projected (or local/engineering): linear units, e.g. 0.3048 for international feet.
        double f = srs->GetLinearUnits(nullptr);
        if (!(f > 0) || !std::isfinite(f)) f = 1.0;
        axes.metresPerUnitX = axes.metresPerUnitY = f;
    } else if (!warnedNoCrs && !options.quiet) {
        std::cerr << "warning: DEM " << q << " has no CRS; its units are taken as metres\n";
    }

    // ---- output grid (downsampled when over the cell budget) ----
    // The budget cannot go below the smallest DEM; the factor f is the smallest integer that
    // fits (each output node averages f x f source pixels, fewer along an axis kept at the
    // minimum), so neither the output nor any temporary ever holds cols * rows values.
    const std::size_t budget =
        std::max<std::size_t>(options.maxCells, std::size_t(kMinNodes) * kMinNodes);
    const std::size_t fullCells = std::size_t(cols) * std::size_t(rows);
    int outCols = cols, outRows = rows;
    if (fullCells > budget) {
        auto dimFor = [](int n, int f) { return std::max(std::min(n, kMinNodes), (n + f - 1) / f); };
        int f = std::max(2, int(std::floor(std::sqrt(double(fullCells) / double(budget)))));
        while (std::size_t(dimFor(cols, f)) * std::size_t(dimFor(rows, f)) > budget &&
               (dimFor(cols, f) > kMinNodes || dimFor(rows, f) > kMinNodes))
            ++f;
        outCols = dimFor(cols, f);
        outRows = dimFor(rows, f);
    }
    const double ratioX = double(cols) / double(outCols);  // source pixels per output node
    const double ratioY = double(rows) / double(outRows);
    const double px = gt[1] * ratioX;  // output pixel size, CRS units (signed)
    const double py = gt[5] * ratioY;
    const float dx = float(std::fabs(px) * axes.metresPerUnitX);
    const float dz = float(std::fabs(py) * axes.metresPerUnitY);
    // A DEM's cells from 1 cm (a lab flume's scan) to 20 km (a continent): the default particle
    // (cell / 20) stays within fluid.particle_radius's range, and a wrong unit (a pixel of 1e-9
    // or 1e7 m) is named instead of running, or crawling, at a radius nobody asked for.
    const double cellMin = std::min(std::fabs(gt[1]) * axes.metresPerUnitX, std::fabs(gt[5]) * axes.metresPerUnitY);
    const double cellMax = std::max(std::fabs(gt[1]) * axes.metresPerUnitX, std::fabs(gt[5]) * axes.metresPerUnitY);
    if (!(cellMin >= kMinDemCellMetres) || !(cellMax <= kMaxDemCellMetres))
        throw InputError("DEM " + q + ": its cells are " + fmt(std::fabs(gt[1]) * axes.metresPerUnitX) + " x " +
                         fmt(std::fabs(gt[5]) * axes.metresPerUnitY) + " m; gisfluid takes cells from " +
                         fmt(kMinDemCellMetres) + " m to " + fmt(kMaxDemCellMetres) +
                         " m (is the georeference in the right unit?)");
    if (!focusNote.empty() && !options.quiet) std::cerr << "note: " << focusNote << "\n";
    if (outCols != cols || outRows != rows) {
        if (!options.quiet) std::cerr << "note: DEM " << q << " is " << cols << " x " << rows << " cells at "
                  << fmt(std::fabs(gt[1]) * axes.metresPerUnitX) << " x "
                  << fmt(std::fabs(gt[5]) * axes.metresPerUnitY) << " m; reading it at "
                  << outCols << " x " << outRows << " cells at " << fmt(dx) << " x " << fmt(dz)
                  << " m to stay within " << budget << " cells\n";
    }

    // ---- read, in strips of rows, into the final buffer ----
    const std::size_t outCells = std::size_t(outCols) * std::size_t(outRows);
    std::vector<float> heights;
    std::vector<std::uint8_t> valid;
    try {
        heights.resize(outCells);
        valid.assign(outCells, 1);
    } catch (const std::bad_alloc&) {
        throw InputError("DEM " + q + ": " + std::to_string(outCols) + " x " +
                         std::to_string(outRows) +
                         " nodes do not fit in memory; lower the cell budget (maxCells)");
    }
    const bool resample = (outCols != cols || outRows != rows);
    int blockX = 0, blockY = 0;
    band->GetBlockSize(&blockX, &blockY);
    blockY = std::max(1, blockY);
    const int srcBytes = std::max(1, GDALGetDataTypeSizeBytes(band->GetRasterDataType()));
    // Source rows per strip: at least two block rows, about 64 MB of source data, block-aligned.
    const double rowBytes = double(cols) * srcBytes;
    int srcStripRows = int(std::min<double>(rows, std::max(2.0 * blockY, (64.0 * 1024 * 1024) / rowBytes)));
    srcStripRows = std::max(1, (srcStripRows + blockY - 1) / blockY * blockY);
    const int outStripRows = std::max(1, int(std::floor(srcStripRows / ratioY)));

    // A text grid finds a row by reading every row before it (readRowsInOrder): the rows above
    // the window first, in order, so that a file cut short before it fails at once.
    if (winY0 > 0 && readsRowsInOrder(*ds)) readRowsInOrder(*band, winY0, "DEM", path, ", above the part read");
    for (int r0 = 0; r0 < outRows; r0 += outStripRows) {
        const int r1 = std::min(outRows, r0 + outStripRows);
        GDALRasterIOExtraArg extra;
        INIT_RASTERIO_EXTRA_ARG(extra);
        int yOff = r0, ySize = r1 - r0;
        if (resample) {
            extra.eResampleAlg = GRIORA_Average;
            extra.bFloatingPointWindowValidity = TRUE;
            extra.dfXOff = double(winX0);
            extra.dfXSize = double(cols);
            extra.dfYOff = double(r0) * ratioY;
            extra.dfYSize = std::min(double(rows), double(r1) * ratioY) - extra.dfYOff;
            yOff = std::max(0, int(std::floor(extra.dfYOff)));
            const int yEnd = std::min(rows, int(std::ceil(extra.dfYOff + extra.dfYSize - 1e-9)));
            ySize = std::max(1, yEnd - yOff);
            extra.dfYOff += double(winY0);
        }
        CPLErrorReset();
        readDone(*band,
                 band->RasterIO(GF_Read, winX0, winY0 + yOff, cols, ySize, heights.data() + std::size_t(r0) * outCols,
                                outCols, r1 - r0, GDT_Float32, sizeof(float), GSpacing(sizeof(float)) * outCols, &extra),
                 yOff, ySize, "DEM", path, "");
        if (options.progress) options.progress(double(r1) / double(outRows));
    }

    // ---- nodata, scale/offset ----
    int hasNoData = 0;
    const double noData = band->GetNoDataValue(&hasNoData);
    const float noDataF = float(noData);
    const bool noDataIsNan = hasNoData && std::isnan(noData);
    const bool hasExtraNodata = !std::isnan(options.extraNodata);
    const float extraNodataF = float(options.extraNodata);
    int hasScale = 0, hasOffset = 0;
    const double scale = band->GetScale(&hasScale);
    const double offset = band->GetOffset(&hasOffset);
    const bool scaled = (hasScale && scale != 1.0) || (hasOffset && offset != 0.0);
    std::size_t validCount = 0, floatLimit = 0;
    for (std::size_t i = 0; i < outCells; ++i) {
        float& h = heights[i];
        if (std::isnan(h) || (hasNoData && !noDataIsNan && h == noDataF) || !std::isfinite(h) ||
            (hasExtraNodata && h == extraNodataF)) {
            valid[i] = 0;
            continue;
        }
        // +-3.4028235e38, the float's limit: the nodata some GIS tools write without declaring it
        if (std::fabs(h) >= 3.4e38f) {
            valid[i] = 0;
            ++floatLimit;
            continue;
        }
        if (scaled) h = float(double(h) * (hasScale ? scale : 1.0) + (hasOffset ? offset : 0.0));
        if (!(std::fabs(h) <= kMaxElevationMetres)) {
            // a cliff of 10^38 m made the normals and the contact non-finite (tests/fuzz/fuzz_dem.cpp)
            const double x = gt[0] + (double(i % std::size_t(outCols)) + 0.5) * px;
            const double y = gt[3] + (double(i / std::size_t(outCols)) + 0.5) * py;
            throw InputError("DEM " + q + ": the cell at " + fmt(x) + ", " + fmt(y) + " holds " + fmt(h) +
                             "; elevations beyond +-" + fmt(kMaxElevationMetres) +
                             " are not terrain (an undeclared nodata value? terrain.nodata sets one)");
        }
        ++validCount;
    }
    if (floatLimit > 0 && !options.quiet)
        std::cerr << "note: DEM " << q << ": " << floatLimit << " cell(s) at +-3.4e38 (the float's limit, which "
                  << "some GIS tools write for nodata) are read as nodata\n";
    if (validCount == 0)
        throw InputError("DEM " + q + " holds no elevation: every cell is nodata");

    Heightfield hf(outCols, outRows, dx, dz, std::move(heights), std::move(valid));
    hf.sourceName = path;
    hf.frame.originX = gt[0] + 0.5 * px;
    hf.frame.originY = gt[3] + 0.5 * py;
    hf.frame.unitsPerMetreX = (px < 0 ? -1.0 : 1.0) / axes.metresPerUnitX;
    hf.frame.unitsPerMetreY = (py < 0 ? -1.0 : 1.0) / axes.metresPerUnitY;
    hf.frame.geographic = axes.geographic;
    hf.frame.crsWkt = crsWkt;
    const double gtOut[6] = {gt[0], px, 0.0, gt[3], 0.0, py};  // the grid read (crop, downsampling)
    for (int i = 0; i < 6; ++i) hf.frame.geoTransform[i] = gtOut[i];
    hf.read.sourceCols = fullCols;
    hf.read.sourceRows = fullRows;
    hf.read.firstCol = winX0;
    hf.read.firstRow = winY0;
    hf.read.pixelsPerNode = ratioX;
    hf.read.aroundSources = !focusNote.empty();
    return hf;
}

}  // namespace gisfluid::io
