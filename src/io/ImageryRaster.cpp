/// @file ImageryRaster.cpp
/// Imagery -> an RGBA texture over the DEM's extent, by GDAL's warper (ImageryRaster.h).
#include "gisfluid/io/ImageryRaster.h"

#include <gdal_alg.h>
#include <gdal_utils.h>
#include <ogr_spatialref.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "gisfluid/core/Error.h"

#include "GdalSupport.h"

namespace gisfluid::io {

using namespace detail;

ImageryOnGrid readImageryOnto(const std::string& path, const Heightfield& dem, int maxSize) {
    registerGdalOnce();
    QuietGdalErrors quiet;
    const std::string noun = "imagery raster", q = quoted(path);
    const double* gt = dem.frame.geoTransform;
    DatasetPtr src = openRasterForDem(path, noun, dem);
    const int bands = src->GetRasterCount();
    if (bands != 1 && bands != 3 && bands != 4)
        throw InputError(noun + " " + q + " has " + std::to_string(bands) +
                         " bands; it must hold 1 (grey), 3 (RGB) or 4 (RGBA)");
    double sgt[6];
    if (src->GetGeoTransform(sgt) != CE_None)
        throw InputError(noun + " " + q + " has no georeference (geotransform), so it cannot be "
                         "laid on the DEM");
    ImageryOnGrid im;
    im.sourceWidth = src->GetRasterXSize();
    im.sourceHeight = src->GetRasterYSize();
    im.bands = bands;
    const OGRSpatialReference* srs = src->GetSpatialRef();
    const bool srcCrs = srs && !srs->IsEmpty();
    const bool reproject = srcCrs && !dem.frame.crsWkt.empty();

    // The resolution: the image's pixels over the DEM (its own pixel size where both share a
    // CRS; its pixel count scaled by the extents' ratio otherwise, GDAL's suggestion), at least
    // the DEM's nodes, at most maxSize along the longer side.
    double pix = std::min(std::abs(sgt[1]), std::abs(sgt[5]));
    if (reproject) {
        // GDAL's suggestion for the image's pixel size in the DEM's CRS
        const std::string dstSrs = "DST_SRS=" + dem.frame.crsWkt;
        const char* topts[] = {dstSrs.c_str(), nullptr};
        void* tr = GDALCreateGenImgProjTransformer2(GDALDataset::ToHandle(src.get()), nullptr, const_cast<char**>(topts));
        double ogt[6];
        int ox = 0, oy = 0;
        if (tr && GDALSuggestedWarpOutput(GDALDataset::ToHandle(src.get()), GDALGenImgProjTransform, tr, ogt, &ox, &oy) ==
                      CE_None)
            pix = std::min(std::abs(ogt[1]), std::abs(ogt[5]));
        if (tr) GDALDestroyGenImgProjTransformer(tr);
    }
    double scale = (pix > 0.0 && std::isfinite(pix)) ? std::max(std::abs(gt[1]), std::abs(gt[5])) / pix : 1.0;
    scale = std::max(1.0, scale);
    int w = int(std::lround(dem.cols() * scale)), h = int(std::lround(dem.rows() * scale));
    if (std::max(w, h) > maxSize) {
        const double f = double(maxSize) / double(std::max(w, h));
        im.downsampled = true;
        w = std::max(1, int(std::floor(w * f)));
        h = std::max(1, int(std::floor(h * f)));
    }
    const int fullW = int(std::lround(dem.cols() * scale)), fullH = int(std::lround(dem.rows() * scale));

    GDALDriver* mem = GetGDALDriverManager()->GetDriverByName("MEM");
    DatasetPtr dst(mem ? mem->Create("", w, h, bands, GDT_Float32, nullptr) : nullptr);
    if (!dst) throw InputError("cannot resample " + noun + " " + q + ": " + gdalMessage("no memory raster"));
    double dgt[6] = {gt[0], gt[1] * dem.cols() / w, gt[2], gt[3], gt[4], gt[5] * dem.rows() / h};
    dst->SetGeoTransform(dgt);
    if (reproject) dst->SetProjection(dem.frame.crsWkt.c_str());
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (int b = 1; b <= bands; ++b) {
        dst->GetRasterBand(b)->SetNoDataValue(double(nan));
        dst->GetRasterBand(b)->Fill(double(nan));
    }
    const char* args[] = {"-r", "bilinear", "-dstnodata", "nan", nullptr};
    GDALWarpAppOptions* options = GDALWarpAppOptionsNew(const_cast<char**>(args), nullptr);
    GDALDatasetH srcH = GDALDataset::ToHandle(src.get());
    int usageError = 0;
    const GDALDatasetH out =
        options ? GDALWarp(nullptr, GDALDataset::ToHandle(dst.get()), 1, &srcH, options, &usageError) : nullptr;
    GDALWarpAppOptionsFree(options);
    if (!out || usageError)
        throw InputError("cannot lay " + noun + " " + q + " on the DEM: " + gdalMessage("GDAL's warper failed"));

    const std::size_t n = std::size_t(w) * std::size_t(h);
    std::vector<float> v(n * std::size_t(bands));
    for (int b = 0; b < bands; ++b)
        if (dst->GetRasterBand(b + 1)->RasterIO(GF_Read, 0, 0, w, h, v.data() + std::size_t(b) * n, w, h, GDT_Float32, 0,
                                                0) != CE_None)
            throw InputError("cannot read " + noun + " " + q + ": " + gdalMessage("read error"));
    // bytes as they are; other types stretched over each band's range
    std::vector<double> lo(std::size_t(bands), 0.0), span(std::size_t(bands), 1.0);
    for (int b = 0; b < bands; ++b) {
        if (src->GetRasterBand(b + 1)->GetRasterDataType() == GDT_Byte) continue;
        double mn = std::numeric_limits<double>::infinity(), mx = -mn;
        for (std::size_t k = 0; k < n; ++k) {
            const float x = v[std::size_t(b) * n + k];
            if (std::isnan(x)) continue;
            mn = std::min(mn, double(x));
            mx = std::max(mx, double(x));
        }
        if (mn < mx) {
            lo[std::size_t(b)] = mn;
            span[std::size_t(b)] = (mx - mn) / 255.0;
        }
    }
    im.width = w;
    im.height = h;
    im.rgba.assign(n * 4, 0);
    std::size_t covered = 0;
    for (std::size_t k = 0; k < n; ++k) {
        std::uint8_t c[4] = {0, 0, 0, 255};
        bool ok = true;
        for (int b = 0; b < bands; ++b) {
            const float x = v[std::size_t(b) * n + k];
            if (std::isnan(x)) ok = false;
            const double t = (double(x) - lo[std::size_t(b)]) / span[std::size_t(b)];
            c[b] = std::uint8_t(std::clamp(std::lround(std::isnan(t) ? 0.0 : t), 0L, 255L));
        }
        if (!ok) continue;  // alpha 0: the terrain's own colour shows
        if (bands == 1) c[1] = c[2] = c[0];
        std::copy(c, c + 4, &im.rgba[4 * k]);
        covered += c[3] > 0;
    }
    if (covered == 0)
        throw InputError(noun + " " + q + " does not overlap the DEM (" + dem.sourceName + "): no pixel of it lies there");
    im.note = noun + " " + path + ": " + std::to_string(im.sourceWidth) + " x " + std::to_string(im.sourceHeight) +
              ", " + std::to_string(bands) + (bands == 1 ? " band" : " bands") + ", drawn at " + std::to_string(w) + " x " +
              std::to_string(h) + " over the DEM, " + formatNumber(100.0 * double(covered) / double(n), 3) + " % covered";
    if (im.downsampled)
        im.note += " (downsampled from " + std::to_string(fullW) + " x " + std::to_string(fullH) + ": the texture limit is " +
                   std::to_string(maxSize) + " pixels a side)";
    return im;
}

}  // namespace gisfluid::io
