/// @file ManningRaster.cpp
/// Manning's n raster -> the DEM's nodes, by GDAL's warper (ManningRaster.h).
#include "gisfluid/io/ManningRaster.h"

#include <gdal_utils.h>
#include <ogr_spatialref.h>

#include <cmath>
#include <limits>

#include "gisfluid/core/Error.h"

#include "GdalSupport.h"

namespace gisfluid::io {

using namespace detail;

namespace {

bool hasCrs(GDALDataset& ds) {
    const OGRSpatialReference* srs = ds.GetSpatialRef();
    return srs && !srs->IsEmpty();
}

}  // namespace

ManningOnGrid readManningOnto(const std::string& path, const Heightfield& dem) {
    registerGdalOnce();
    QuietGdalErrors quiet;
    const std::string noun = "roughness raster", q = quoted(path);
    const double* gt = dem.frame.geoTransform;
    DatasetPtr src = openRasterForDem(path, noun, dem);
    if (src->GetRasterCount() != 1)
        throw InputError(noun + " " + q + " has " + std::to_string(src->GetRasterCount()) +
                         " bands; it must hold one, Manning's n");
    double sgt[6];
    if (src->GetGeoTransform(sgt) != CE_None)
        throw InputError(noun + " " + q + " has no georeference (geotransform), so it cannot be "
                         "laid on the DEM");

    // The destination: the DEM's own grid (its pixels' centres are the nodes), in memory.
    GDALDriver* mem = GetGDALDriverManager()->GetDriverByName("MEM");
    DatasetPtr dst(mem ? mem->Create("", dem.cols(), dem.rows(), 1, GDT_Float32, nullptr) : nullptr);
    if (!dst) throw InputError("cannot resample " + noun + " " + q + ": " + gdalMessage("no memory raster"));
    double dgt[6];
    for (int i = 0; i < 6; ++i) dgt[i] = gt[i];
    dst->SetGeoTransform(dgt);
    // both CRSs or neither: with one alone the warper would have nothing to reproject between
    if (!dem.frame.crsWkt.empty() && hasCrs(*src)) dst->SetProjection(dem.frame.crsWkt.c_str());
    const float nan = std::numeric_limits<float>::quiet_NaN();
    GDALRasterBand* band = dst->GetRasterBand(1);
    band->SetNoDataValue(double(nan));
    band->Fill(double(nan));

    // the destination is filled with nodata above: what the raster does not reach stays NaN
    const char* args[] = {"-r", "near", "-dstnodata", "nan", nullptr};
    GDALWarpAppOptions* options = GDALWarpAppOptionsNew(const_cast<char**>(args), nullptr);
    GDALDatasetH srcH = GDALDataset::ToHandle(src.get());
    int usageError = 0;
    const GDALDatasetH out = options ? GDALWarp(nullptr, GDALDataset::ToHandle(dst.get()), 1, &srcH,
                                                options, &usageError)
                                     : nullptr;
    GDALWarpAppOptionsFree(options);
    if (!out || usageError)
        throw InputError("cannot lay " + noun + " " + q + " on the DEM: " +
                         gdalMessage("GDAL's warper failed"));

    ManningOnGrid m;
    m.n.assign(std::size_t(dem.cols()) * std::size_t(dem.rows()), nan);
    if (band->RasterIO(GF_Read, 0, 0, dem.cols(), dem.rows(), m.n.data(), dem.cols(), dem.rows(),
                       GDT_Float32, 0, 0) != CE_None)
        throw InputError("cannot read " + noun + " " + q + ": " + gdalMessage("read error"));
    m.minN = std::numeric_limits<double>::infinity();
    m.maxN = -m.minN;
    for (int r = 0; r < dem.rows(); ++r)
        for (int c = 0; c < dem.cols(); ++c) {
            const float v = m.n[std::size_t(r) * dem.cols() + c];
            if (std::isnan(v)) continue;
            if (!(v >= 0.f && v <= float(kMaxManningN)))
                throw InputError(noun + " " + q + ": Manning's n " + formatNumber(v, 6) + " at (" +
                                 formatNumber(gt[0] + (c + 0.5) * gt[1], 10) + ", " + formatNumber(gt[3] + (r + 0.5) * gt[5], 10) +
                                 ") in the DEM's CRS is outside [0, " + formatNumber(kMaxManningN, 6) +
                                 "] s/m^(1/3)" +
                                 // a land-cover class code or an n stored x 1000 is the usual mistake
                                 (v >= 1.f ? " (it looks like a land-cover class or a scaled n: give n itself)" : ""));
            ++m.covered;
            m.minN = std::min(m.minN, double(v));
            m.maxN = std::max(m.maxN, double(v));
        }
    if (m.covered == 0)
        throw InputError(noun + " " + q + " does not overlap the DEM (" + dem.sourceName +
                         "): no node of it has a value");
    return m;
}

}  // namespace gisfluid::io
