/// @file RasterWriter.cpp
/// GeoTIFF output on the DEM's grid (see RasterWriter.h).
#include "gisfluid/io/RasterWriter.h"

#include <gdal.h>
#include <gdal_priv.h>
#include <cpl_error.h>
#include <cpl_string.h>
#include <cpl_vsi.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>

#include "gisfluid/core/Error.h"
#include "gisfluid/io/FileGuard.h"
#include "gisfluid/io/OutputFile.h"

#include "GdalSupport.h"

namespace gisfluid::io {

using detail::gdalMessage;
using detail::QuietGdalErrors;
using detail::registerGdalOnce;

namespace {

bool geoTransformSet(const double* gt) {
    return gt[1] != 0.0 && gt[5] != 0.0 && std::isfinite(gt[0]) && std::isfinite(gt[1]) &&
           std::isfinite(gt[3]) && std::isfinite(gt[5]);
}

}  // namespace

RasterGeoref georefOf(const Heightfield& t) {
    RasterGeoref g;
    g.cols = t.cols();
    g.rows = t.rows();
    g.crsWkt = t.frame.crsWkt;
    if (geoTransformSet(t.frame.geoTransform)) {
        for (int i = 0; i < 6; ++i) g.geoTransform[i] = t.frame.geoTransform[i];
        return g;
    }
    // Nodes are pixel centres: the pixel corner lies half a pixel before node (0, 0).
    const double px = double(t.dx()) * t.frame.unitsPerMetreX;
    const double py = double(t.dz()) * t.frame.unitsPerMetreY;
    g.geoTransform[0] = t.frame.originX - 0.5 * px;
    g.geoTransform[1] = px;
    g.geoTransform[2] = 0.0;
    g.geoTransform[3] = t.frame.originY - 0.5 * py;
    g.geoTransform[4] = 0.0;
    g.geoTransform[5] = py;
    return g;
}

void writeGeoTiff(const std::string& path, const RasterGeoref& georef,
                  const std::vector<float>& values, double nodata, const std::string& description) {
    if (georef.cols <= 0 || georef.rows <= 0 ||
        values.size() != std::size_t(georef.cols) * std::size_t(georef.rows))
        throw InputError(path + ": cannot write: " + std::to_string(values.size()) +
                         " values for a " + std::to_string(georef.cols) + " x " +
                         std::to_string(georef.rows) + " grid");
    registerGdalOnce();
    QuietGdalErrors quiet;
    const std::string partial = preparePartialPath(path);
    PartialFileRegistration registered(partial);  // a second Ctrl-C removes it
    GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
    if (!drv) throw InputError(path + ": cannot write: GDAL has no GTiff driver");

    auto fail = [&](const std::string& why) {
        VSIUnlink(partial.c_str());
        throw InputError(path + ": cannot write GeoTIFF (" + why + ")");
    };

    CPLStringList opts;
    opts.AddNameValue("COMPRESS", "DEFLATE");
    opts.AddNameValue("PREDICTOR", "3");
    opts.AddNameValue("TILED", "YES");
    opts.AddNameValue("BIGTIFF", "IF_SAFER");
    GDALDataset* ds = drv->Create(partial.c_str(), georef.cols, georef.rows, 1, GDT_Float32,
                                  opts.List());
    if (!ds) fail(gdalMessage("GDAL could not create it"));
    double gt[6];
    for (int i = 0; i < 6; ++i) gt[i] = georef.geoTransform[i];
    bool ok = ds->SetGeoTransform(gt) == CE_None;
    if (ok && !georef.crsWkt.empty()) ok = ds->SetProjection(georef.crsWkt.c_str()) == CE_None;
    GDALRasterBand* band = ds->GetRasterBand(1);
    if (ok) ok = band->SetNoDataValue(nodata) == CE_None;
    if (ok && !description.empty()) band->SetDescription(description.c_str());
    if (ok)
        ok = band->RasterIO(GF_Write, 0, 0, georef.cols, georef.rows,
                            const_cast<float*>(values.data()), georef.cols, georef.rows,
                            GDT_Float32, 0, 0, nullptr) == CE_None;
    detail::closeAndCommit(ds, ok, partial, path, fail);
}

}  // namespace gisfluid::io
