/// @file FloodExtent.cpp
/// The flooded extent as polygons, by GDAL's polygonizer (see FloodExtent.h).
#include "gisfluid/io/FloodExtent.h"

#include <gdal.h>
#include <gdal_alg.h>
#include <gdal_priv.h>
#include <ogr_spatialref.h>
#include <ogrsf_frmts.h>
#include <cpl_string.h>
#include <cpl_vsi.h>

#include <algorithm>
#include <cctype>
#include <memory>

#include "gisfluid/core/Error.h"
#include "gisfluid/io/FileGuard.h"
#include "gisfluid/io/OutputFile.h"

#include "GdalSupport.h"

namespace gisfluid::io {

using detail::DatasetPtr;
using detail::gdalMessage;
using detail::QuietGdalErrors;
using detail::registerGdalOnce;

WetGroups labelWetGroups(int cols, int rows, const std::vector<std::uint8_t>& wet) {
    WetGroups g;
    const std::size_t n = std::size_t(cols) * std::size_t(rows);
    g.label.assign(n, 0);
    std::vector<std::size_t> stack;
    for (std::size_t start = 0; start < n; ++start) {
        if (!wet[start] || g.label[start] != 0) continue;
        const std::int32_t id = std::int32_t(++g.groups);
        g.label[start] = id;
        stack.assign(1, start);
        while (!stack.empty()) {  // flood fill over the 4 neighbours, as GDALPolygonize joins cells
            const std::size_t i = stack.back();
            stack.pop_back();
            const int c = int(i % std::size_t(cols)), r = int(i / std::size_t(cols));
            const std::size_t next[4] = {c > 0 ? i - 1 : n, c + 1 < cols ? i + 1 : n,
                                         r > 0 ? i - std::size_t(cols) : n, r + 1 < rows ? i + std::size_t(cols) : n};
            for (const std::size_t j : next)
                if (j < n && wet[j] && g.label[j] == 0) {
                    g.label[j] = id;
                    stack.push_back(j);
                }
        }
    }
    return g;
}

namespace {

std::string lowerExtension(const std::string& path) {
    const std::size_t dot = path.find_last_of('.');
    std::string e = dot == std::string::npos ? "" : path.substr(dot);
    std::transform(e.begin(), e.end(), e.begin(), [](unsigned char ch) { return char(std::tolower(ch)); });
    return e;
}

}  // namespace

void writeFloodExtent(const std::string& path, const RasterGeoref& georef, const WetGroups& groups,
                      const std::vector<ExtentPiece>& pieces, const std::string& description) {
    const std::size_t n = std::size_t(georef.cols) * std::size_t(georef.rows);
    if (georef.cols <= 0 || georef.rows <= 0 || groups.label.size() != n || pieces.size() != groups.groups)
        throw InputError(path + ": cannot write the flood extent: " + std::to_string(groups.label.size()) +
                         " labels and " + std::to_string(pieces.size()) + " groups for a " +
                         std::to_string(georef.cols) + " x " + std::to_string(georef.rows) + " grid");
    const std::string ext = lowerExtension(path);
    const char* driverName = ext == ".gpkg" ? "GPKG" : (ext == ".geojson" || ext == ".json") ? "GeoJSON" : nullptr;
    if (!driverName)
        throw InputError(path + ": cannot write the flood extent: the extension must be .gpkg or .geojson");
    registerGdalOnce();
    QuietGdalErrors quiet;
    GDALDriver* vectorDriver = GetGDALDriverManager()->GetDriverByName(driverName);
    GDALDriver* mem = GetGDALDriverManager()->GetDriverByName("MEM");
    if (!vectorDriver || !mem)
        throw InputError(path + ": cannot write the flood extent: GDAL has no " + driverName + " driver");

    // The labels as a raster on the DEM's grid, its own mask (0: dry) so that only wet cells
    // become polygons, one per label: a group is 4-connected (labelWetGroups), as GDALPolygonize
    // joins equal cells by default.
    DatasetPtr grid(mem->Create("", georef.cols, georef.rows, 1, GDT_Int32, nullptr));
    if (!grid) throw InputError(path + ": cannot write the flood extent: " + gdalMessage("no memory raster"));
    double gt[6];
    for (int i = 0; i < 6; ++i) gt[i] = georef.geoTransform[i];
    grid->SetGeoTransform(gt);
    GDALRasterBand* band = grid->GetRasterBand(1);
    if (band->RasterIO(GF_Write, 0, 0, georef.cols, georef.rows, const_cast<std::int32_t*>(groups.label.data()),
                       georef.cols, georef.rows, GDT_Int32, 0, 0, nullptr) != CE_None)
        throw InputError(path + ": cannot write the flood extent: " + gdalMessage("raster write failed"));

    const std::string partial = preparePartialPath(path);
    PartialFileRegistration registered(partial);  // a second Ctrl-C removes it
    auto fail = [&](const std::string& why) {
        VSIUnlink(partial.c_str());
        throw InputError(path + ": cannot write the flood extent (" + why + ")");
    };
    // The polygonizer writes into a layer in memory (label only); each polygon then goes to the
    // file with its group's attributes in one CreateFeature, which every vector format takes
    // (GeoJSON writes its features as a stream: no update of a feature once written).
    GDALDriver* memVector = GetGDALDriverManager()->GetDriverByName("Memory");
    DatasetPtr traced(memVector ? memVector->Create("", 0, 0, 0, GDT_Unknown, nullptr) : nullptr);
    OGRLayer* tracedLayer = traced ? traced->CreateLayer("traced", nullptr, wkbPolygon, nullptr) : nullptr;
    OGRFieldDefn labelField("label", OFTInteger);
    if (!tracedLayer || tracedLayer->CreateField(&labelField) != OGRERR_NONE)
        throw InputError(path + ": cannot write the flood extent: " + gdalMessage("no memory layer"));
    CPLErrorReset();
    if (GDALPolygonize(GDALRasterBand::ToHandle(band), GDALRasterBand::ToHandle(band), OGRLayer::ToHandle(tracedLayer),
                       0, nullptr, nullptr, nullptr) != CE_None)
        throw InputError(path + ": cannot write the flood extent: " + gdalMessage("GDAL's polygonizer failed"));

    GDALDataset* out = vectorDriver->Create(partial.c_str(), 0, 0, 0, GDT_Unknown, nullptr);
    if (!out) fail(gdalMessage("GDAL could not create it"));
    std::unique_ptr<OGRSpatialReference> srs;
    if (!georef.crsWkt.empty()) {
        srs = std::make_unique<OGRSpatialReference>();
        srs->SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);  // x east, y north, as the grid
        if (srs->importFromWkt(georef.crsWkt.c_str()) != OGRERR_NONE) srs.reset();
    }
    CPLStringList layerOptions;
    if (!description.empty() && std::string(driverName) == "GPKG") layerOptions.AddNameValue("DESCRIPTION", description.c_str());
    OGRLayer* layer = out->CreateLayer("flood_extent", srs.get(), wkbPolygon, layerOptions.List());
    bool ok = layer != nullptr;
    if (ok) {
        OGRFieldDefn label("label", OFTInteger), area("area_m2", OFTReal), cells("cells", OFTInteger64),
            depth("max_depth_m", OFTReal), first("first_wet_s", OFTReal);
        ok = layer->CreateField(&label) == OGRERR_NONE && layer->CreateField(&area) == OGRERR_NONE &&
             layer->CreateField(&cells) == OGRERR_NONE && layer->CreateField(&depth) == OGRERR_NONE &&
             layer->CreateField(&first) == OGRERR_NONE;
    }
    // one transaction where the format has them: a GeoPackage commits once, not once a polygon
    const bool transaction = ok && out->TestCapability(ODsCTransactions) && out->StartTransaction() == OGRERR_NONE;
    GIntBig written = 0;
    if (ok) {
        tracedLayer->ResetReading();
        for (auto& polygon : *tracedLayer) {
            const int id = polygon->GetFieldAsInteger(0);
            if (id < 1 || std::size_t(id) > pieces.size()) {
                ok = false;
                break;
            }
            const ExtentPiece& p = pieces[std::size_t(id) - 1];
            OGRFeature f(layer->GetLayerDefn());
            f.SetGeometry(polygon->GetGeometryRef());
            f.SetField(0, id);
            f.SetField(1, p.areaM2);
            f.SetField(2, GIntBig(p.cells));
            f.SetField(3, double(p.maxDepthM));
            f.SetField(4, double(p.firstWetS));
            if (layer->CreateFeature(&f) != OGRERR_NONE) {
                ok = false;
                break;
            }
            ++written;
        }
    }
    if (ok && transaction) ok = out->CommitTransaction() == OGRERR_NONE;
    // Read back: the GeoJSON driver writes through an unchecked stream, so a full disk leaves a
    // file cut short (or empty) with no error from GDAL; a file that does not open with every
    // polygon written is not committed.
    auto readBack = [&]() -> std::string {
        const char* const drivers[] = {driverName, nullptr};
        DatasetPtr back(GDALDataset::Open(partial.c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY, drivers));
        OGRLayer* l = back ? back->GetLayerByName("flood_extent") : nullptr;
        if (!l) return "the file written does not read back; the disk may be full";
        const GIntBig n = l->GetFeatureCount(TRUE);
        if (n != written)
            return "the file written reads back " + std::to_string(n) + " of " + std::to_string(written) +
                   " polygons; the disk may be full";
        return "";
    };
    detail::closeAndCommit(out, ok, partial, path, fail, readBack);
}

}  // namespace gisfluid::io
