// GIS outputs (issue 6): result rasters on the DEM's grid (size, geotransform, CRS, nodata read
// back with GDAL), wet exactly around the source, arrival nodata where never wet, atomic writes,
// bad output folders, PLY/VTK/OBJ exports parsed back, --region crops, lon/lat sources.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <array>
#include <string>
#include <vector>

#if __has_include(<gdal.h>)
#include <cpl_conv.h>
#include <cpl_string.h>
#include <gdal.h>
#include <ogr_api.h>
#include <ogr_srs_api.h>
#else
#include <gdal/cpl_conv.h>
#include <gdal/cpl_string.h>
#include <gdal/gdal.h>
#include <gdal/ogr_api.h>
#include <gdal/ogr_srs_api.h>
#endif

#include "gisfluid/core/Error.h"
#include "gisfluid/core/MarchingCubes.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/io/DemReader.h"
#include "gisfluid/io/FloodExtent.h"
#include "gisfluid/io/GisRecorder.h"
#include "gisfluid/io/LonLat.h"
#include "gisfluid/io/MeshExport.h"
#include "gisfluid/io/RasterWriter.h"
#include "gisfluid/io/SourcePoints.h"

namespace fs = std::filesystem;
using namespace gisfluid;
using namespace gisfluid::io;

namespace {

std::string dataFile(const std::string& name) { return std::string(GISFLUID_SOURCE_DIR) + "/data/" + name; }

class TempDir {
public:
    TempDir() {
        std::random_device rd;
        path_ = fs::temp_directory_path() / ("gisfluid_gis_test_" + std::to_string(rd()) + "_" + std::to_string(rd()));
        fs::create_directories(path_);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path_, ec);
    }
    std::string file(const std::string& name) const { return (path_ / name).string(); }
    std::vector<std::string> list() const {
        std::vector<std::string> out;
        for (const auto& e : fs::directory_iterator(path_)) out.push_back(e.path().filename().string());
        return out;
    }

private:
    fs::path path_;
};

std::string epsgWkt(int epsg) {
    OGRSpatialReferenceH srs = OSRNewSpatialReference(nullptr);
    std::string out;
    if (OSRImportFromEPSG(srs, epsg) == OGRERR_NONE) {
        char* wkt = nullptr;
        OSRExportToWkt(srs, &wkt);
        if (wkt) out = wkt;
        CPLFree(wkt);
    }
    OSRDestroySpatialReference(srs);
    return out;
}

bool sameCrs(const std::string& a, const std::string& b) {
    OGRSpatialReferenceH sa = OSRNewSpatialReference(a.c_str()), sb = OSRNewSpatialReference(b.c_str());
    const bool same = sa && sb && OSRIsSame(sa, sb);
    OSRDestroySpatialReference(sa);
    OSRDestroySpatialReference(sb);
    return same;
}

constexpr int kCols = 41, kRows = 31;
const double kGt[6] = {600000.0, 10.0, 0.0, 4000000.0, 0.0, -10.0};
// The same bowl in degrees (WGS84), about 9 x 11 m cells.
const double kGtGeo[6] = {-84.3, 0.0001, 0.0, 36.6, 0.0, -0.0001};

/// A bowl DEM (10 m cells, UTM 16N; or in degrees), lowest at pixel (20, 15), with a 5 x 5
/// nodata corner.
void writeBowlDem(const std::string& path, bool geographic = false) {
    GDALAllRegister();
    GDALDriverH drv = GDALGetDriverByName("GTiff");
    ASSERT_NE(drv, nullptr);
    GDALDatasetH ds = GDALCreate(drv, path.c_str(), kCols, kRows, 1, GDT_Float32, nullptr);
    ASSERT_NE(ds, nullptr);
    double gt[6];
    std::memcpy(gt, geographic ? kGtGeo : kGt, sizeof gt);
    GDALSetGeoTransform(ds, gt);
    GDALSetProjection(ds, epsgWkt(geographic ? 4326 : 32616).c_str());
    GDALRasterBandH band = GDALGetRasterBand(ds, 1);
    GDALSetRasterNoDataValue(band, -9999.0);
    std::vector<float> v(kCols * kRows);
    for (int r = 0; r < kRows; ++r)
        for (int c = 0; c < kCols; ++c) {
            const double dx = (c - 20) * 10.0, dz = (r - 15) * 10.0;
            v[r * kCols + c] = (c < 5 && r < 5) ? -9999.f : float(100.0 + (dx * dx + dz * dz) / 1000.0);
        }
    ASSERT_EQ(GDALRasterIO(band, GF_Write, 0, 0, kCols, kRows, v.data(), kCols, kRows, GDT_Float32, 0, 0), CE_None);
    GDALClose(ds);
}

struct Raster {
    int cols = 0, rows = 0;
    double gt[6] = {};
    std::string wkt;
    int hasNodata = 0;
    double nodata = 0;
    std::vector<float> v;
    float at(int c, int r) const { return v[std::size_t(r) * cols + c]; }
};

Raster readRaster(const std::string& path) {
    Raster out;
    GDALAllRegister();
    GDALDatasetH ds = GDALOpen(path.c_str(), GA_ReadOnly);
    EXPECT_NE(ds, nullptr) << path;
    if (!ds) return out;
    out.cols = GDALGetRasterXSize(ds);
    out.rows = GDALGetRasterYSize(ds);
    GDALGetGeoTransform(ds, out.gt);
    out.wkt = GDALGetProjectionRef(ds) ? GDALGetProjectionRef(ds) : "";
    GDALRasterBandH band = GDALGetRasterBand(ds, 1);
    out.nodata = GDALGetRasterNoDataValue(band, &out.hasNodata);
    out.v.resize(std::size_t(out.cols) * out.rows);
    EXPECT_EQ(GDALRasterIO(band, GF_Read, 0, 0, out.cols, out.rows, out.v.data(), out.cols, out.rows, GDT_Float32, 0, 0),
              CE_None);
    GDALClose(ds);
    return out;
}

void expectInputError(const std::function<void()>& f, std::initializer_list<std::string> words) {
    try {
        f();
        ADD_FAILURE() << "no InputError was thrown";
    } catch (const InputError& e) {
        const std::string msg = e.what();
        for (const auto& w : words) EXPECT_NE(msg.find(w), std::string::npos) << "'" << w << "' not in: " << msg;
    } catch (const std::exception& e) {
        ADD_FAILURE() << "not an InputError: " << e.what();
    }
}

/// The bowl DEM, a source at its lowest point, 4 s of flow; outputs into @p dir.
struct BowlRun {
    std::shared_ptr<const Heightfield> terrain;
    std::unique_ptr<Simulation> sim;
    std::unique_ptr<GisRecorder> rec;
    GisOutputOptions opt;
    long frames = 0;
};

void runBowl(BowlRun& run, const TempDir& dir, GisOutputOptions opt, double seconds = 4.0,
             bool geographic = false) {
    const std::string dem = dir.file("bowl.tif");
    writeBowlDem(dem, geographic);
    run.terrain = std::make_shared<const Heightfield>(readDem(dem));
    Scene sc;
    sc.fluid.particleRadius = 0.5;
    run.sim = std::make_unique<Simulation>(resolveConfig(sc, run.terrain.get()), run.terrain);
    SourceSpec s;
    const double* g = geographic ? kGtGeo : kGt;
    s.x = g[0] + 20.5 * g[1];  // centre of pixel (20, 15)
    s.y = g[3] + 15.5 * g[5];
    s.discharge = 100.0;
    s.end = 3.0;
    run.sim->addSource(s);
    run.opt = opt;
    run.rec = std::make_unique<GisRecorder>(opt, *run.sim, run.terrain.get(), nullptr);
    run.rec->validatePaths();
    run.rec->onFrame(0, *run.sim);
    run.frames = long(std::lround(seconds * 30));
    for (long f = 1; f <= run.frames; ++f) {
        run.sim->advance(1.0 / 30.0);
        run.rec->onFrame(f, *run.sim);
    }
    run.rec->finish(*run.sim);
}

}  // namespace

// ---- rasters on the DEM's grid ----

TEST(GisOutputs, MaxDepthAndArrivalHaveTheDemsSizeGeotransformCrsAndNodataAndAreWetOnlyAroundTheSource) {
    TempDir dir;
    GisOutputOptions opt;
    opt.maxDepth = dir.file("max_depth.tif");
    opt.arrival = dir.file("arrival.tif");
    opt.maxSpeed = dir.file("max_speed.tif");
    opt.maxDv = dir.file("max_dv.tif");
    BowlRun run;
    runBowl(run, dir, opt);
    ASSERT_GT(run.sim->particles().size(), 100u);

    for (const std::string& path : {opt.maxDepth, opt.arrival, opt.maxSpeed, opt.maxDv}) {
        const Raster r = readRaster(path);
        EXPECT_EQ(r.cols, kCols);
        EXPECT_EQ(r.rows, kRows);
        for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(r.gt[i], kGt[i]) << path << " gt[" << i << "]";
        EXPECT_TRUE(sameCrs(r.wkt, epsgWkt(32616))) << r.wkt;
        ASSERT_TRUE(r.hasNodata);
        EXPECT_EQ(r.nodata, kRasterNodata);
        for (int row = 0; row < 5; ++row)
            for (int col = 0; col < 5; ++col) EXPECT_EQ(r.at(col, row), float(kRasterNodata)) << path;
    }
    const Raster depth = readRaster(opt.maxDepth), arrival = readRaster(opt.arrival),
                 speed = readRaster(opt.maxSpeed), dv = readRaster(opt.maxDv);
    // Wet at the source, dry 60 m and more away from it (the bowl holds the water).
    EXPECT_GT(depth.at(20, 15), 0.3f);
    EXPECT_GE(arrival.at(20, 15), 0.f);
    EXPECT_LT(arrival.at(20, 15), 1.0f);  // the source starts at t = 0
    EXPECT_GT(speed.at(20, 15), 0.f);
    EXPECT_GT(dv.at(20, 15), 0.f);
    int wet = 0;
    double volume = 0;
    for (int row = 0; row < kRows; ++row)
        for (int col = 0; col < kCols; ++col) {
            if (col < 5 && row < 5) continue;
            const double d = std::hypot(col - 20, row - 15);
            const float h = depth.at(col, row), a = arrival.at(col, row);
            EXPECT_GE(h, 0.f);
            if (a != float(kRasterNodata)) {
                ++wet;
                EXPECT_GE(h, run.rec->wetDepth()) << "arrival without reaching the wet depth";
            }
            if (d >= 6.0) {
                EXPECT_EQ(h, 0.f) << col << "," << row;
                EXPECT_EQ(a, float(kRasterNodata)) << "never wet: nodata, at " << col << "," << row;
                EXPECT_EQ(speed.at(col, row), 0.f);
                EXPECT_EQ(dv.at(col, row), 0.f);
            }
            // one frame's d v is at most the largest depth times the largest speed, and it
            // counts only while wet, as the speed does
            EXPECT_GE(dv.at(col, row), 0.f);
            EXPECT_LE(dv.at(col, row), h * speed.at(col, row) * (1.f + 1e-6f)) << col << "," << row;
            if (a == float(kRasterNodata)) {
                EXPECT_EQ(dv.at(col, row), 0.f) << col << "," << row;
            }
            volume += h * 100.0;
        }
    EXPECT_GE(wet, 3);
    // The final volume is spread over the cells; the maximum depths hold at least all of it.
    EXPECT_GE(volume, 0.95 * double(run.sim->particles().size()) * run.sim->particleVolume());
    // Nothing but the four rasters and the DEM is left in the folder (no .partial files).
    EXPECT_EQ(dir.list().size(), 5u);
}

// ---- the flooded extent as polygons (--extent) ----

namespace {

/// The groups of a mask by union-find over its 4-neighbour pairs (the brute force labelWetGroups
/// is held to): the representative of each wet cell.
std::vector<std::size_t> unionFindGroups(int cols, int rows, const std::vector<std::uint8_t>& wet) {
    std::vector<std::size_t> parent(wet.size());
    for (std::size_t i = 0; i < parent.size(); ++i) parent[i] = i;
    std::function<std::size_t(std::size_t)> find = [&](std::size_t i) {
        return parent[i] == i ? i : parent[i] = find(parent[i]);
    };
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            const std::size_t i = std::size_t(r) * cols + c;
            if (!wet[i]) continue;
            if (c + 1 < cols && wet[i + 1]) parent[find(i)] = find(i + 1);
            if (r + 1 < rows && wet[i + cols]) parent[find(i)] = find(i + cols);
        }
    for (std::size_t i = 0; i < parent.size(); ++i) parent[i] = find(i);
    return parent;
}

struct ExtentFeature {
    int label = 0;
    double area = 0, geometryArea = 0;
    long long cells = 0;
    double maxDepth = 0, firstWet = 0;
    int interiorRings = 0;
};

std::vector<ExtentFeature> readExtent(const std::string& path, std::string* wkt = nullptr) {
    GDALAllRegister();
    GDALDatasetH ds = GDALOpenEx(path.c_str(), GDAL_OF_VECTOR, nullptr, nullptr, nullptr);
    EXPECT_NE(ds, nullptr) << path;
    std::vector<ExtentFeature> out;
    if (!ds) return out;
    OGRLayerH layer = GDALDatasetGetLayerByName(ds, "flood_extent");
    EXPECT_NE(layer, nullptr);
    if (layer) {
        if (wkt) {
            OGRSpatialReferenceH srs = OGR_L_GetSpatialRef(layer);
            char* text = nullptr;
            if (srs && OSRExportToWkt(srs, &text) == OGRERR_NONE && text) *wkt = text;
            CPLFree(text);
        }
        OGR_L_ResetReading(layer);
        while (OGRFeatureH f = OGR_L_GetNextFeature(layer)) {
            ExtentFeature e;
            e.label = OGR_F_GetFieldAsInteger(f, OGR_F_GetFieldIndex(f, "label"));
            e.area = OGR_F_GetFieldAsDouble(f, OGR_F_GetFieldIndex(f, "area_m2"));
            e.cells = OGR_F_GetFieldAsInteger64(f, OGR_F_GetFieldIndex(f, "cells"));
            e.maxDepth = OGR_F_GetFieldAsDouble(f, OGR_F_GetFieldIndex(f, "max_depth_m"));
            e.firstWet = OGR_F_GetFieldAsDouble(f, OGR_F_GetFieldIndex(f, "first_wet_s"));
            OGRGeometryH g = OGR_F_GetGeometryRef(f);
            e.geometryArea = g ? OGR_G_Area(g) : 0.0;
            e.interiorRings = g ? std::max(0, OGR_G_GetGeometryCount(g) - 1) : 0;
            out.push_back(e);
            OGR_F_Destroy(f);
        }
    }
    GDALClose(ds);
    return out;
}

}  // namespace

// The 4-connected groups of wet cells, against a union-find over the same neighbour pairs, on
// random masks of every density; a diagonal touch is two groups, a ring one.
TEST(FloodExtent, WetGroupsAreTheFourConnectedComponentsOfTheBruteForce) {
    const int cols = 37, rows = 23;
    std::mt19937 rng(11);
    for (const double density : {0.1, 0.45, 0.6, 0.9}) {
        std::bernoulli_distribution wetAt(density);
        std::vector<std::uint8_t> wet(std::size_t(cols) * rows);
        for (auto& w : wet) w = wetAt(rng) ? 1 : 0;
        const WetGroups g = labelWetGroups(cols, rows, wet);
        const std::vector<std::size_t> root = unionFindGroups(cols, rows, wet);
        std::map<std::size_t, std::int32_t> labelOfRoot;
        std::int32_t next = 0;
        for (std::size_t i = 0; i < wet.size(); ++i) {
            if (!wet[i]) {
                EXPECT_EQ(g.label[i], 0);
                continue;
            }
            auto it = labelOfRoot.find(root[i]);
            if (it == labelOfRoot.end()) it = labelOfRoot.emplace(root[i], ++next).first;  // first cell order
            ASSERT_EQ(g.label[i], it->second) << "cell " << i << " at density " << density;
        }
        EXPECT_EQ(g.groups, labelOfRoot.size());
    }
    const std::vector<std::uint8_t> diagonal = {1, 0, 0, 1};
    EXPECT_EQ(labelWetGroups(2, 2, diagonal).groups, 2u);
    const std::vector<std::uint8_t> ring = {1, 1, 1, 1, 0, 1, 1, 1, 1};
    EXPECT_EQ(labelWetGroups(3, 3, ring).groups, 1u);
}

// A bowl flood's extent as a GeoPackage and as GeoJSON: one polygon a group, in the DEM's CRS,
// whose area is its cells' (exactly, on the 10 m grid) and whose cells are the cells --arrival
// marks wet; a ring around a dry cell is one polygon with a hole.
TEST(FloodExtent, TheRunsExtentIsTheArrivalRastersWetCellsAsPolygonsInTheDemsCrs) {
    TempDir dir;
    GisOutputOptions opt;
    opt.arrival = dir.file("arrival.tif");
    opt.maxDepth = dir.file("max_depth.tif");
    opt.extent = dir.file("extent.gpkg");
    BowlRun run;
    runBowl(run, dir, opt);
    const Raster arrival = readRaster(opt.arrival), depth = readRaster(opt.maxDepth);
    long long wetCells = 0;
    float deepest = 0.f, first = 1e30f;
    for (int row = 0; row < kRows; ++row)
        for (int col = 0; col < kCols; ++col)
            if (arrival.at(col, row) != float(kRasterNodata)) {
                ++wetCells;
                deepest = std::max(deepest, depth.at(col, row));
                first = std::min(first, arrival.at(col, row));
            }
    ASSERT_GE(wetCells, 3);
    std::string wkt;
    const std::vector<ExtentFeature> pieces = readExtent(opt.extent, &wkt);
    ASSERT_FALSE(pieces.empty());
    EXPECT_TRUE(sameCrs(wkt, epsgWkt(32616))) << wkt;
    long long cells = 0;
    double deepestPiece = 0, firstPiece = 1e30;
    for (const ExtentFeature& p : pieces) {
        cells += p.cells;
        EXPECT_NEAR(p.area, 100.0 * double(p.cells), 1e-6) << "10 m cells";
        EXPECT_NEAR(p.geometryArea, p.area, 1e-6) << "the polygon is its cells";
        deepestPiece = std::max(deepestPiece, p.maxDepth);
        firstPiece = std::min(firstPiece, p.firstWet);
    }
    EXPECT_EQ(cells, wetCells);
    EXPECT_FLOAT_EQ(float(deepestPiece), deepest);
    EXPECT_FLOAT_EQ(float(firstPiece), first);
    EXPECT_EQ(dir.list().size(), 4u) << "the DEM, two rasters, the GeoPackage: no .partial, no journal";

    // the writer alone: a ring of 8 cells around a dry one, and a lone cell, as GeoJSON
    RasterGeoref g;
    g.cols = 5;
    g.rows = 4;
    const double gt[6] = {500000, 10, 0, 4100000, 0, -10};
    std::copy(gt, gt + 6, g.geoTransform);
    g.crsWkt = epsgWkt(32616);
    std::vector<std::uint8_t> wet = {1, 1, 1, 0, 0,  //
                                     1, 0, 1, 0, 0,  //
                                     1, 1, 1, 0, 1,  //
                                     0, 0, 0, 0, 0};
    const WetGroups groups = labelWetGroups(g.cols, g.rows, wet);
    ASSERT_EQ(groups.groups, 2u);
    std::vector<ExtentPiece> attrs(2);
    attrs[0] = {800.0, 8, 1.5f, 2.f};
    attrs[1] = {100.0, 1, 0.25f, 7.f};
    const std::string json = dir.file("extent.geojson");
    writeFloodExtent(json, g, groups, attrs, "test");
    const std::vector<ExtentFeature> two = readExtent(json);
    ASSERT_EQ(two.size(), 2u);
    for (const ExtentFeature& p : two) {
        ASSERT_TRUE(p.label == 1 || p.label == 2);
        EXPECT_EQ(p.cells, p.label == 1 ? 8 : 1);
        EXPECT_DOUBLE_EQ(p.geometryArea, p.label == 1 ? 800.0 : 100.0);
        EXPECT_EQ(p.interiorRings, p.label == 1 ? 1 : 0) << "the ring's hole";
        EXPECT_DOUBLE_EQ(p.maxDepth, p.label == 1 ? 1.5 : 0.25);
    }
    // never wet: a valid file with no polygon
    const std::string none = dir.file("none.gpkg");
    writeFloodExtent(none, g, labelWetGroups(g.cols, g.rows, std::vector<std::uint8_t>(20, 0)), {}, "dry");
    EXPECT_TRUE(readExtent(none).empty());
    // a wrong extension or a missing folder: refused naming the file, nothing left
    expectInputError([&] { writeFloodExtent(dir.file("x.shp"), g, groups, attrs, ""); }, {"x.shp", ".gpkg or .geojson"});
    const std::string missing = dir.file("no/such/extent.gpkg");
    expectInputError([&] { writeFloodExtent(missing, g, groups, attrs, ""); }, {missing});
    EXPECT_FALSE(std::filesystem::exists(missing + ".partial"));
}

TEST(GisOutputs, AGeographicDemWithNodataGetsItsRastersBackInDegreesOnItsOwnGrid) {
    TempDir dir;
    GisOutputOptions opt;
    opt.maxDepth = dir.file("max_depth.tif");
    opt.arrival = dir.file("arrival.tif");
    BowlRun run;
    runBowl(run, dir, opt, 3.0, true);
    ASSERT_TRUE(run.terrain->frame.geographic);
    for (const std::string& path : {opt.maxDepth, opt.arrival}) {
        const Raster r = readRaster(path);
        EXPECT_EQ(r.cols, kCols);
        EXPECT_EQ(r.rows, kRows);
        for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(r.gt[i], kGtGeo[i]) << path << " gt[" << i << "]";
        EXPECT_TRUE(sameCrs(r.wkt, epsgWkt(4326))) << r.wkt;
        for (int row = 0; row < 5; ++row)
            for (int col = 0; col < 5; ++col) EXPECT_EQ(r.at(col, row), float(kRasterNodata));
    }
    const Raster depth = readRaster(opt.maxDepth), arrival = readRaster(opt.arrival);
    EXPECT_GT(depth.at(20, 15), 0.3f);
    EXPECT_GE(arrival.at(20, 15), 0.f);
    for (int row = 0; row < kRows; ++row)
        for (int col = 0; col < kCols; ++col)
            if (std::hypot(col - 20, row - 15) >= 7.0 && !(col < 5 && row < 5)) {
                EXPECT_EQ(depth.at(col, row), 0.f) << col << "," << row;
                EXPECT_EQ(arrival.at(col, row), float(kRasterNodata)) << col << "," << row;
            }
}

TEST(GisOutputs, ArrivalIsTheFirstWetTimeAndGrowsAwayFromTheSource) {
    TempDir dir;
    GisOutputOptions opt;
    opt.arrival = dir.file("arrival.tif");
    BowlRun run;
    runBowl(run, dir, opt, 3.0);
    const Raster a = readRaster(opt.arrival);
    const float centre = a.at(20, 15);
    ASSERT_GE(centre, 0.f);
    for (int row = 0; row < kRows; ++row)
        for (int col = 0; col < kCols; ++col) {
            const float t = a.at(col, row);
            if (t == float(kRasterNodata)) continue;
            EXPECT_GE(t, centre) << col << "," << row;
            EXPECT_LE(t, 3.0f + 1e-4f);
        }
}

TEST(GisOutputs, GeorefOfTheBundledDemsIsTheirGdalGeotransformAndCrsAndSurvivesAWrite) {
    TempDir dir;
    for (const char* name : {"jacksboro_utm16n_90m.tif", "volcano_maungawhau_10m.asc", "jacksboro_fault_dem_wgs84.tif"}) {
        const std::string path = dataFile(name);
        const Raster src = readRaster(path);
        const Heightfield hf = readDem(path);
        const RasterGeoref g = georefOf(hf);
        EXPECT_EQ(g.cols, src.cols);
        EXPECT_EQ(g.rows, src.rows);
        for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(g.geoTransform[i], src.gt[i]) << name << " gt[" << i << "]";
        std::vector<float> v(std::size_t(g.cols) * g.rows, 1.5f);
        const std::string out = dir.file(std::string(name) + ".out.tif");
        writeGeoTiff(out, g, v);
        const Raster back = readRaster(out);
        EXPECT_EQ(back.cols, src.cols);
        EXPECT_EQ(back.rows, src.rows);
        for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(back.gt[i], src.gt[i]) << name;
        if (!src.wkt.empty()) {
            EXPECT_TRUE(sameCrs(back.wkt, src.wkt)) << name;
        }
        EXPECT_EQ(back.at(3, 2), 1.5f);
    }
}

// ---- atomic writes and bad paths ----

TEST(GisOutputs, AFailedRasterWriteLeavesNoFileAndKeepsTheEarlierOne) {
    TempDir dir;
    RasterGeoref g;
    g.cols = 4;
    g.rows = 3;
    const std::string path = dir.file("r.tif");
    writeGeoTiff(path, g, std::vector<float>(12, 2.f));
    // Wrong size: refused, the earlier file is intact, no partial file.
    expectInputError([&] { writeGeoTiff(path, g, std::vector<float>(5, 9.f)); }, {path});
    EXPECT_EQ(readRaster(path).at(1, 1), 2.f);
    // The target is a folder: GDAL writes the partial file, the rename fails, it is removed.
    const std::string folder = dir.file("folder.tif");
    fs::create_directories(folder);
    expectInputError([&] { writeGeoTiff(folder, g, std::vector<float>(12, 1.f)); }, {folder});
    // A missing folder.
    expectInputError([&] { writeGeoTiff(dir.file("no/such/r.tif"), g, std::vector<float>(12, 1.f)); }, {"no/such/r.tif"});
    for (const std::string& f : dir.list()) EXPECT_EQ(f.find(".partial"), std::string::npos) << f;
    EXPECT_EQ(dir.list().size(), 2u);
}

TEST(GisOutputs, ValidatePathsNamesAMissingOrReadOnlyFolderAWrongExtensionAndDuplicatesBeforeTheRun) {
    TempDir dir;
    const std::string dem = dir.file("bowl.tif");
    writeBowlDem(dem);
    auto terrain = std::make_shared<const Heightfield>(readDem(dem));
    Scene sc;
    sc.fluid.particleRadius = 0.5;
    Simulation sim(resolveConfig(sc, terrain.get()), terrain);
    auto check = [&](GisOutputOptions o, std::initializer_list<std::string> words) {
        expectInputError(
            [&] {
                GisRecorder(o, sim, terrain.get()).validatePaths();
                RunFiles files;  // the paths are checked with the run's other files
                declareGisOutputs(o, files);
                files.check();
            },
            words);
    };
    GisOutputOptions o;
    o.maxDepth = dir.file("missing/depth.tif");
    check(o, {"--max-depth", "missing/depth.tif", "does not exist"});
    o = {};
    o.arrival = "/proc/gisfluid_arrival.tif";  // a read-only folder, even for root
    check(o, {"--arrival", "/proc/gisfluid_arrival.tif", "cannot write"});
    if (::geteuid() != 0) {
        const std::string ro = dir.file("ro");
        fs::create_directories(ro);
        ::chmod(ro.c_str(), 0555);
        o = {};
        o.timeseries = ro + "/ts.csv";
        check(o, {"--timeseries", "ro/ts.csv"});
        ::chmod(ro.c_str(), 0755);
    }
    o = {};
    o.maxDepth = dir.file("depth.png");
    check(o, {"--max-depth", "depth.png", ".tif"});
    o = {};
    o.exportParticles = dir.file("p.obj");
    check(o, {"--export-particles", ".vtk", ".ply"});
    o = {};
    o.exportMesh = dir.file("m.vtk");
    check(o, {"--export-mesh", ".obj"});
    o = {};
    o.timeseries = dir.file("t.txt");
    check(o, {"--timeseries", ".csv"});
    o = {};
    o.exportParticles = dir.file("same.ply");
    o.exportMesh = dir.file("same.ply");
    check(o, {"same.ply", "--export-particles"});
    o = {};
    o.maxDepth = dir.file("file.tif/depth.tif");
    std::ofstream(dir.file("file.tif")) << "x";
    check(o, {"file.tif", "not a folder"});
    // A box-only scene has no grid for rasters.
    o = {};
    o.maxDepth = dir.file("d.tif");
    expectInputError([&] { GisRecorder(o, sim, nullptr).validatePaths(); }, {"--max-depth", "DEM"});
    // Good paths: nothing is created by the check.
    o = {};
    o.maxDepth = dir.file("ok.tif");
    o.exportParticles = dir.file("ok.vtk");
    GisRecorder(o, sim, terrain.get()).validatePaths();
    RunFiles files;
    declareGisOutputs(o, files);
    files.check();
    for (const std::string& name : dir.list())  // the check creates nothing, its probe included
        EXPECT_TRUE(name.rfind("ok", 0) != 0 && name.rfind(".gisfluid-probe", 0) != 0) << name;
    EXPECT_FALSE(fs::exists(dir.file("ok.tif")));
    EXPECT_FALSE(fs::exists(dir.file("ok.tif.partial")));
}

// ---- exports parsed back ----

namespace {

std::string slurp(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

template <class T>
T getLE(const std::string& s, std::size_t off) {
    T v;
    std::memcpy(&v, s.data() + off, 4);
    return v;
}
template <class T>
T getBE(const std::string& s, std::size_t off) {
    unsigned char b[4];
    std::memcpy(b, s.data() + off, 4);
    std::swap(b[0], b[3]);
    std::swap(b[1], b[2]);
    T v;
    std::memcpy(&v, b, 4);
    return v;
}

/// A tiny PLY header reader: elements with their counts and property names; body offset.
struct PlyHeader {
    std::string format;
    std::vector<std::pair<std::string, long>> elements;
    std::vector<std::vector<std::string>> properties;
    std::size_t bodyOffset = 0;
};

PlyHeader parsePly(const std::string& s) {
    PlyHeader h;
    std::size_t pos = 0;
    bool first = true;
    while (pos < s.size()) {
        const std::size_t nl = s.find('\n', pos);
        if (nl == std::string::npos) break;
        const std::string line = s.substr(pos, nl - pos);
        pos = nl + 1;
        std::istringstream ls(line);
        std::string word;
        ls >> word;
        if (first) {
            EXPECT_EQ(word, "ply");
            first = false;
        } else if (word == "format") {
            ls >> h.format;
        } else if (word == "element") {
            std::string name;
            long n;
            ls >> name >> n;
            h.elements.push_back({name, n});
            h.properties.emplace_back();
        } else if (word == "property") {
            std::string rest, last;
            while (ls >> rest) last = rest;
            h.properties.back().push_back(last);
        } else if (word == "end_header") {
            h.bodyOffset = pos;
            break;
        }
    }
    return h;
}

Particles someParticles(std::size_t n) {
    Particles p;
    for (std::uint32_t i = 0; i < n; ++i) {
        p.push(1.f + i, 2.f * i, -0.5f * i, 0.1f * i, -1.f, 3.f, 0.f, 1000 + i);
        p.density[i] = 990.f + i;
        p.pressure[i] = 5.f * i;
    }
    return p;
}

}  // namespace

TEST(GisOutputs, ParticlePlyParsesWithOneVertexPerParticleAndTheirValues) {
    TempDir dir;
    const Particles p = someParticles(37);
    const std::string path = dir.file("p.ply");
    writeParticles(path, p, "t=1 s");
    const std::string s = slurp(path);
    const PlyHeader h = parsePly(s);
    EXPECT_EQ(h.format, "binary_little_endian");
    ASSERT_EQ(h.elements.size(), 1u);
    EXPECT_EQ(h.elements[0].first, "vertex");
    EXPECT_EQ(h.elements[0].second, 37);
    const std::vector<std::string> props = {"x", "y", "z", "vx", "vy", "vz", "density", "pressure", "id"};
    EXPECT_EQ(h.properties[0], props);
    ASSERT_EQ(s.size(), h.bodyOffset + 37 * 9 * 4);
    for (std::size_t i = 0; i < 37; ++i) {
        const std::size_t o = h.bodyOffset + i * 36;
        EXPECT_EQ(getLE<float>(s, o), p.x[i]);
        EXPECT_EQ(getLE<float>(s, o + 4), p.y[i]);
        EXPECT_EQ(getLE<float>(s, o + 12), p.vx[i]);
        EXPECT_EQ(getLE<float>(s, o + 24), p.density[i]);
        EXPECT_EQ(getLE<std::uint32_t>(s, o + 32), p.id[i]);
    }
}

TEST(GisOutputs, ParticleVtkParsesAsLegacyPolydataWithCountsMatchingTheParticles) {
    TempDir dir;
    const Particles p = someParticles(23);
    const std::string path = dir.file("p.vtk");
    writeParticles(path, p, "t=1 s\nsecond line folded");
    const std::string s = slurp(path);
    std::istringstream in(s);
    std::string l1, l2, l3, l4;
    std::getline(in, l1);
    std::getline(in, l2);
    std::getline(in, l3);
    std::getline(in, l4);
    EXPECT_EQ(l1, "# vtk DataFile Version 3.0");
    EXPECT_LE(l2.size(), 256u);
    EXPECT_EQ(l3, "BINARY");
    EXPECT_EQ(l4, "DATASET POLYDATA");
    // Walk the sections: each keyword line is followed by its binary block of known size.
    std::size_t pos = std::size_t(in.tellg());
    auto line = [&]() {
        while (pos < s.size() && s[pos] == '\n') ++pos;
        const std::size_t nl = s.find('\n', pos);
        std::string l = s.substr(pos, nl - pos);
        pos = nl + 1;
        return l;
    };
    EXPECT_EQ(line(), "POINTS 23 float");
    for (std::size_t i = 0; i < 23; ++i) {
        EXPECT_EQ(getBE<float>(s, pos + 12 * i), p.x[i]);
        EXPECT_EQ(getBE<float>(s, pos + 12 * i + 8), p.z[i]);
    }
    pos += 23 * 12;
    EXPECT_EQ(line(), "VERTICES 23 46");
    for (std::size_t i = 0; i < 23; ++i) {
        EXPECT_EQ(getBE<std::int32_t>(s, pos + 8 * i), 1);
        EXPECT_EQ(getBE<std::int32_t>(s, pos + 8 * i + 4), std::int32_t(i));
    }
    pos += 23 * 8;
    EXPECT_EQ(line(), "POINT_DATA 23");
    EXPECT_EQ(line(), "VECTORS velocity float");
    EXPECT_EQ(getBE<float>(s, pos + 12 * 5), p.vx[5]);
    pos += 23 * 12;
    EXPECT_EQ(line(), "SCALARS density float 1");
    EXPECT_EQ(line(), "LOOKUP_TABLE default");
    EXPECT_EQ(getBE<float>(s, pos + 4 * 7), p.density[7]);
    pos += 23 * 4;
    EXPECT_EQ(line(), "SCALARS pressure float 1");
    EXPECT_EQ(line(), "LOOKUP_TABLE default");
    pos += 23 * 4;
    EXPECT_EQ(line(), "SCALARS id int 1");
    EXPECT_EQ(line(), "LOOKUP_TABLE default");
    EXPECT_EQ(getBE<std::int32_t>(s, pos + 4 * 22), std::int32_t(p.id[22]));
    pos += 23 * 4;
    EXPECT_EQ(pos + 1, s.size());
}

TEST(GisOutputs, MeshObjAndPlyParseWithTheMeshesVertexAndTriangleCounts) {
    // A real surface: marching cubes over a small block of particles.
    Particles p;
    std::uint32_t id = 0;
    for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j)
            for (int k = 0; k < 6; ++k) p.push(0.5f * i, 0.5f * j, 0.5f * k, 0, 0, 0, 0, id++);
    MarchingCubesSettings ms;
    ms.cellSize = 0.25f;
    ms.supportRadius = 1.0f;
    ms.particleMass = 125.f;
    ms.isoDensity = 500.f;
    MarchingCubes mc(ms);
    SurfaceMesh mesh;
    mc.extract(p.x.data(), p.y.data(), p.z.data(), p.size(), mesh);
    ASSERT_GT(mesh.triangleCount(), 10u);
    TempDir dir;
    writeMesh(dir.file("m.obj"), mesh, "test");
    writeMesh(dir.file("m.ply"), mesh, "test");
    {
        std::ifstream f(dir.file("m.obj"));
        std::string l;
        std::size_t v = 0, vn = 0, faces = 0;
        while (std::getline(f, l)) {
            if (l.rfind("v ", 0) == 0) ++v;
            if (l.rfind("vn ", 0) == 0) ++vn;
            if (l.rfind("f ", 0) == 0) {
                ++faces;
                unsigned long a, b, c, d, e, g;
                ASSERT_EQ(std::sscanf(l.c_str(), "f %lu//%lu %lu//%lu %lu//%lu", &a, &b, &c, &d, &e, &g), 6) << l;
                EXPECT_GE(a, 1u);
                EXPECT_LE(std::max({a, c, e}), mesh.vertexCount());
            }
        }
        EXPECT_EQ(v, mesh.vertexCount());
        EXPECT_EQ(vn, mesh.vertexCount());
        EXPECT_EQ(faces, mesh.triangleCount());
    }
    {
        const std::string s = slurp(dir.file("m.ply"));
        const PlyHeader h = parsePly(s);
        ASSERT_EQ(h.elements.size(), 2u);
        EXPECT_EQ(h.elements[0].second, long(mesh.vertexCount()));
        EXPECT_EQ(h.elements[1].first, "face");
        EXPECT_EQ(h.elements[1].second, long(mesh.triangleCount()));
        const std::size_t faceStart = h.bodyOffset + mesh.vertexCount() * 24;
        ASSERT_EQ(s.size(), faceStart + mesh.triangleCount() * 13);
        for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
            ASSERT_EQ(s[faceStart + 13 * t], char(3));
            for (int a = 0; a < 3; ++a)
                EXPECT_EQ(getLE<std::int32_t>(s, faceStart + 13 * t + 1 + 4 * a), std::int32_t(mesh.indices[3 * t + a]));
        }
        EXPECT_EQ(getLE<float>(s, h.bodyOffset + 24 * 3 + 4), mesh.positions[3 * 3 + 1]);
    }
}

TEST(GisOutputs, EveryNFramesWritesNumberedExportsAndTheTimeSeriesHasOneRowAFrame) {
    TempDir dir;
    GisOutputOptions opt;
    opt.exportParticles = dir.file("flow.vtk");
    opt.exportMesh = dir.file("surface.ply");
    opt.timeseries = dir.file("ts.csv");
    opt.every = 30;
    BowlRun run;
    runBowl(run, dir, opt, 2.0);  // frames 0..60: exports at 0, 30, 60
    for (const char* f : {"flow_000000.vtk", "flow_000030.vtk", "flow_000060.vtk", "surface_000030.ply",
                          "surface_000060.ply"})
        EXPECT_TRUE(fs::exists(dir.file(f))) << f;
    EXPECT_FALSE(fs::exists(dir.file("flow.vtk")));
    EXPECT_FALSE(fs::exists(dir.file("flow_000031.vtk")));
    const PlyHeader h = parsePly(slurp(dir.file("surface_000060.ply")));
    EXPECT_GT(h.elements[1].second, 0);
    // The time series: header, one row a frame (0..60), volumes that add up.
    std::ifstream f(opt.timeseries);
    std::string l;
    std::getline(f, l);
    EXPECT_EQ(l, "time_s,particles,water_volume_m3,wetted_area_m2,inflow_volume_m3,outflow_volume_m3");
    int rows = 0;
    double lastIn = -1, lastT = -1;
    while (std::getline(f, l)) {
        double t, n, vol, area, in, out;
        ASSERT_EQ(std::sscanf(l.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf", &t, &n, &vol, &area, &in, &out), 6) << l;
        EXPECT_GT(t, lastT);
        EXPECT_GE(in, lastIn);
        EXPECT_NEAR(vol, n * run.sim->particleVolume(), 1e-6 * (1 + vol));
        EXPECT_NEAR(in - out, vol, 1e-6 * (1 + in));  // nothing else leaves
        if (n > 50) {
            EXPECT_GT(area, 0.0);
        }
        lastT = t;
        lastIn = in;
        ++rows;
    }
    EXPECT_EQ(rows, 61);
    EXPECT_NEAR(lastIn, 100.0 * 2.0, 4.0);  // 100 m^3/s for 2 s
}

// ---- --region and lon/lat sources ----

TEST(GisOutputs, RegionCropsTheDemAndTheOutputsLieOnTheCrop) {
    TempDir dir;
    const std::string dem = dir.file("bowl.tif");
    writeBowlDem(dem);
    DemReadOptions ro;
    GisOutputOptions opt;
    // Pixels 10..29 x 5..24 (edges inside pixels snap outwards to whole pixels).
    opt.region = "600101,3999751,600299,3999949";
    applyRegion(opt, ro);
    ASSERT_TRUE(ro.hasRegion);
    const Heightfield hf = readDem(dem, ro);
    EXPECT_EQ(hf.cols(), 20);
    EXPECT_EQ(hf.rows(), 20);
    const RasterGeoref g = georefOf(hf);
    EXPECT_DOUBLE_EQ(g.geoTransform[0], 600100.0);
    EXPECT_DOUBLE_EQ(g.geoTransform[3], 3999950.0);
    EXPECT_DOUBLE_EQ(g.geoTransform[1], 10.0);
    EXPECT_DOUBLE_EQ(g.geoTransform[5], -10.0);
    // Node (10, 10) of the crop is pixel (20, 15) of the DEM: the bowl's lowest point, 100 m.
    EXPECT_FLOAT_EQ(hf.node(10, 10), 100.f);
    EXPECT_DOUBLE_EQ(hf.frame.mapX(10 * hf.dx()), 600205.0);
}

TEST(GisOutputs, RegionThenDownsamplingGivesTheGeotransformOfTheGridReadAndDegreesWork) {
    TempDir dir;
    const std::string dem = dir.file("bowl.tif");
    writeBowlDem(dem);
    DemReadOptions ro;
    ro.hasRegion = true;
    const double box[4] = {600100, 3999750, 600300, 3999950};  // exactly pixels 10..29 x 5..24
    std::copy(box, box + 4, ro.region);
    ro.maxCells = 100;  // 20 x 20 -> 10 x 10 at 20 m
    testing::internal::CaptureStderr();
    const Heightfield hf = readDem(dem, ro);
    testing::internal::GetCapturedStderr();
    EXPECT_EQ(hf.cols(), 10);
    EXPECT_EQ(hf.rows(), 10);
    const RasterGeoref g = georefOf(hf);
    const double want[6] = {600100, 20, 0, 3999950, 0, -20};
    for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(g.geoTransform[i], want[i]) << i;
    // A box in degrees on the geographic DEM.
    const std::string geo = dataFile("jacksboro_fault_dem_wgs84.tif");
    const Raster full = readRaster(geo);
    DemReadOptions rg;
    GisOutputOptions opt;
    opt.region = "-84.30,36.55,-84.20,36.60";
    applyRegion(opt, rg);
    const Heightfield crop = readDem(geo, rg);
    const RasterGeoref cg = georefOf(crop);
    EXPECT_NEAR(cg.geoTransform[0], -84.30, full.gt[1]);
    EXPECT_NEAR(cg.geoTransform[3], 36.60, -full.gt[5]);
    EXPECT_DOUBLE_EQ(cg.geoTransform[1], full.gt[1]);
    EXPECT_NEAR(cg.cols, 0.10 / full.gt[1], 1.5);
    EXPECT_NEAR(cg.rows, 0.05 / -full.gt[5], 1.5);
    // Pixel-exact: the crop's origin is a pixel corner of the full DEM.
    const double k = (cg.geoTransform[0] - full.gt[0]) / full.gt[1];
    EXPECT_NEAR(k, std::round(k), 1e-6);
}

TEST(GisOutputs, RegionOutsideTheDemOrMalformedIsAnInputErrorNamingIt) {
    TempDir dir;
    const std::string dem = dir.file("bowl.tif");
    writeBowlDem(dem);
    DemReadOptions ro;
    GisOutputOptions opt;
    opt.region = "0,0,10,10";
    applyRegion(opt, ro);
    expectInputError([&] { readDem(dem, ro); }, {"region", "outside", "bowl.tif"});
    double box[4];
    expectInputError([&] { parseRegion("1,2,3", box); }, {"--region 1,2,3"});
    expectInputError([&] { parseRegion("1,2,x,4", box); }, {"'x'"});
    expectInputError([&] { parseRegion("5,2,3,4", box); }, {"empty"});
    // A region covering less than 3 x 3 pixels.
    opt.region = "600101,3999751,600115,3999765";
    DemReadOptions tiny;
    applyRegion(opt, tiny);
    expectInputError([&] { readDem(dem, tiny); }, {"region", "3 x 3"});
}

/// UTM 16N (x, y) -> WGS84 (lon, lat) by GDAL/PROJ.
void utm16nToLonLat(double x, double y, double& lon, double& lat) {
    OGRSpatialReferenceH utm = OSRNewSpatialReference(epsgWkt(32616).c_str());
    OGRSpatialReferenceH wgs = OSRNewSpatialReference(nullptr);
    OSRSetWellKnownGeogCS(wgs, "WGS84");
    OSRSetAxisMappingStrategy(utm, OAMS_TRADITIONAL_GIS_ORDER);
    OSRSetAxisMappingStrategy(wgs, OAMS_TRADITIONAL_GIS_ORDER);
    OGRCoordinateTransformationH ct = OCTNewCoordinateTransformation(utm, wgs);
    lon = x;
    lat = y;
    const bool ok = ct && OCTTransform(ct, 1, &lon, &lat, nullptr);
    if (ct) OCTDestroyCoordinateTransformation(ct);
    OSRDestroySpatialReference(utm);
    OSRDestroySpatialReference(wgs);
    if (!ok) lon = lat = std::nan("");
}

TEST(GisOutputs, LonLatSourcesLandOnTheSamePlaceAsTheirUtmCoordinates) {
    TempDir dir;
    const std::string dem = dir.file("bowl.tif");
    writeBowlDem(dem);
    const Heightfield hf = readDem(dem);
    // The lon/lat of UTM 16N (600205, 3999845) by GDAL/PROJ, back again through the source.
    double lon, lat;
    utm16nToLonLat(600205.0, 3999845.0, lon, lat);
    EXPECT_NEAR(lon, -85.9, 0.1);
    EXPECT_NEAR(lat, 36.1, 0.1);
    char text[128];
    std::snprintf(text, sizeof text, "%.10f,%.10f,12.5", lon, lat);
    const SourceSpec s = sourceFromLonLat(text, hf);
    EXPECT_NEAR(s.x, 600205.0, 1e-3);
    EXPECT_NEAR(s.y, 3999845.0, 1e-3);
    EXPECT_EQ(s.discharge, 12.5);
    // Into the simulation through the option.
    auto terrain = std::make_shared<const Heightfield>(hf);
    Scene sc;
    sc.fluid.particleRadius = 0.5;
    Simulation sim(resolveConfig(sc, terrain.get()), terrain);
    GisOutputOptions opt;
    opt.sourceLonLat.push_back(text);
    addLonLatSources(opt, sim);
    ASSERT_EQ(sim.sources().size(), 1u);
    EXPECT_NEAR(sim.sources()[0].mapX, 600205.0, 0.01);
    EXPECT_NEAR(sim.sources()[0].mapY, 3999845.0, 0.01);
    // Bad ones.
    expectInputError([&] { sourceFromLonLat("-85.9", hf); }, {"LON,LAT"});
    expectInputError([&] { sourceFromLonLat("-85.9,abc", hf); }, {"'abc'"});
    expectInputError([&] { sourceFromLonLat("-85.9,95", hf); }, {"latitude"});
    expectInputError([&] { sourceFromLonLat("-85.9,36.1,0", hf); }, {"discharge"});
    opt.sourceLonLat = {"-87,0"};  // on the equator: far outside this DEM
    expectInputError([&] { addLonLatSources(opt, sim); }, {"--source-lonlat -87,0", "outside"});
    opt.sourceLonLat = {"36.1,-85.9"};  // LAT,LON swapped
    expectInputError([&] { addLonLatSources(opt, sim); }, {"--source-lonlat 36.1,-85.9"});
    Heightfield noCrs = hf;
    noCrs.frame.crsWkt.clear();
    expectInputError([&] { sourceFromLonLat("-85.9,36.1", noCrs); }, {"no CRS"});
}

TEST(GisOutputs, LonLatOnAGeographicDemIsTheLonLatItself) {
    const Heightfield hf = readDem(dataFile("jacksboro_fault_dem_wgs84.tif"));
    ASSERT_TRUE(hf.frame.geographic);
    const double lon = hf.frame.mapX(0.5 * hf.extentX()), lat = hf.frame.mapY(0.5 * hf.extentZ());
    char text[128];
    std::snprintf(text, sizeof text, "%.10f,%.10f", lon, lat);
    const SourceSpec s = sourceFromLonLat(text, hf);
    EXPECT_NEAR(s.x, lon, 1e-9);
    EXPECT_NEAR(s.y, lat, 1e-9);
}

namespace {

void writeText(const std::string& path, const std::string& text) {
    std::ofstream f(path, std::ios::binary);
    f << text;
}

/// A GeoJSON FeatureCollection of @p features (each a JSON object's text), in WGS84 lon/lat
/// (crs84 true) or with no CRS member (GDAL's GeoJSON driver then reads it as WGS84 too, so
/// the layers without a CRS are GeoPackages below).
std::string featureCollection(const std::vector<std::string>& features) {
    std::string out = "{\"type\":\"FeatureCollection\",\"features\":[";
    for (std::size_t i = 0; i < features.size(); ++i) out += (i ? "," : "") + features[i];
    return out + "]}";
}

std::string pointFeature(double x, double y, const std::string& properties) {
    char buf[512];
    std::snprintf(buf, sizeof buf, "{\"type\":\"Feature\",\"properties\":{%s},\"geometry\":{\"type\":\"Point\",\"coordinates\":[%.12f,%.12f]}}",
                  properties.c_str(), x, y);
    return buf;
}

/// A GeoPackage layer of points (x, y) with a Real field DISCHARGE, in EPSG @p epsg (0: no CRS).
void writePointsGpkg(const std::string& path, int epsg, const std::vector<std::array<double, 3>>& points) {
    GDALAllRegister();
    GDALDriverH drv = GDALGetDriverByName("GPKG");
    ASSERT_NE(drv, nullptr);
    GDALDatasetH ds = GDALCreate(drv, path.c_str(), 0, 0, 0, GDT_Unknown, nullptr);
    ASSERT_NE(ds, nullptr);
    OGRSpatialReferenceH srs = epsg ? OSRNewSpatialReference(epsgWkt(epsg).c_str()) : nullptr;
    OGRLayerH layer = GDALDatasetCreateLayer(ds, "inflows", srs, wkbPoint, nullptr);
    ASSERT_NE(layer, nullptr);
    OGRFieldDefnH fd = OGR_Fld_Create("DISCHARGE", OFTReal);
    OGR_L_CreateField(layer, fd, TRUE);
    OGR_Fld_Destroy(fd);
    for (const auto& p : points) {
        OGRFeatureH f = OGR_F_Create(OGR_L_GetLayerDefn(layer));
        OGR_F_SetFieldDouble(f, 0, p[2]);
        OGRGeometryH g = OGR_G_CreateGeometry(wkbPoint);
        OGR_G_SetPoint_2D(g, 0, p[0], p[1]);
        OGR_F_SetGeometryDirectly(f, g);
        EXPECT_EQ(OGR_L_CreateFeature(layer, f), OGRERR_NONE);
        OGR_F_Destroy(f);
    }
    if (srs) OSRDestroySpatialReference(srs);
    GDALClose(ds);
}

}  // namespace

/// The bowl DEM written in a folder of its own and read back: the layers' tests place points on it.
struct BowlOnDisk {
    TempDir dir;
    std::string path = dir.file("bowl.tif");
    Heightfield hf = (writeBowlDem(path), readDem(path));
};

TEST(SourcePoints, AWgs84LayerLandsOnTheUtmDemWhereProjPutsItWithItsFields) {
    const BowlOnDisk bowl;
    double lon0, lat0, lon1, lat1;
    utm16nToLonLat(600205.0, 3999845.0, lon0, lat0);
    utm16nToLonLat(600155.0, 3999905.0, lon1, lat1);
    const std::string layer = bowl.dir.file("inflows.geojson");
    writeText(layer, featureCollection({
                         pointFeature(lon0, lat0, "\"name\":\"gauge A\",\"discharge\":12.5,\"start\":2,\"end\":9,\"radius\":0"),
                         pointFeature(lon1, lat1, "\"Q\":\"7.5\""),  // another name, as text
                         pointFeature(lon1, lat1, ""),               // none: the default discharge
                     }));
    std::vector<std::string> notes;
    const std::vector<SourceSpec> s = readSourcePoints(layer, bowl.hf, notes);
    ASSERT_EQ(s.size(), 3u);
    EXPECT_NEAR(s[0].x, 600205.0, 1e-3);
    EXPECT_NEAR(s[0].y, 3999845.0, 1e-3);
    EXPECT_NEAR(s[1].x, 600155.0, 1e-3);
    EXPECT_NEAR(s[1].y, 3999905.0, 1e-3);
    EXPECT_EQ(s[0].discharge, 12.5);
    EXPECT_EQ(s[0].start, 2.0);
    EXPECT_EQ(s[0].end, 9.0);
    EXPECT_EQ(s[0].radius, 0.0);
    EXPECT_EQ(s[1].discharge, 7.5);
    EXPECT_LT(s[2].discharge, 0.0);  // the scene's emission.default_discharge
    EXPECT_LT(s[2].radius, 0.0);     // one DEM cell
    EXPECT_TRUE(std::isinf(s[2].end));
    EXPECT_NE(s[0].label.find("--sources " + layer + " feature 0 (gauge A)"), std::string::npos) << s[0].label;
    EXPECT_NE(s[2].label.find("feature 2"), std::string::npos) << s[2].label;
    EXPECT_TRUE(notes.empty()) << notes.front();

    // Into the simulation: each source where its point is, releasing its own discharge.
    auto terrain = std::make_shared<const Heightfield>(bowl.hf);
    Scene sc;
    sc.fluid.particleRadius = 0.5;
    sc.sources = s;
    Simulation sim(resolveConfig(sc, terrain.get()), terrain);
    for (const SourceSpec& spec : sc.sources) sim.addSource(spec);
    ASSERT_EQ(sim.sources().size(), 3u);
    EXPECT_NEAR(sim.sources()[0].mapX, 600205.0, 0.01);
    EXPECT_NEAR(sim.sources()[0].mapY, 3999845.0, 0.01);
    EXPECT_EQ(sim.sources()[0].discharge, 12.5);

    // A GeoPackage in the DEM's own CRS: its coordinates as they are, the field's name in capitals.
    const std::string gpkg = bowl.dir.file("inflows.gpkg");
    writePointsGpkg(gpkg, 32616, {{600205.0, 3999845.0, 3.0}, {600255.5, 3999801.25, 4.0}});
    notes.clear();
    const std::vector<SourceSpec> g = readSourcePoints(gpkg, bowl.hf, notes);
    ASSERT_EQ(g.size(), 2u);
    EXPECT_EQ(g[1].x, 600255.5);
    EXPECT_EQ(g[1].y, 3999801.25);
    EXPECT_EQ(g[0].discharge, 3.0);
    EXPECT_EQ(g[1].discharge, 4.0);
    EXPECT_TRUE(notes.empty());

    // No CRS: read in the DEM's, and said.
    const std::string bare = bowl.dir.file("bare.gpkg");
    writePointsGpkg(bare, 0, {{600205.0, 3999845.0, 3.0}});
    notes.clear();
    const std::vector<SourceSpec> b = readSourcePoints(bare, bowl.hf, notes);
    ASSERT_EQ(b.size(), 1u);
    EXPECT_EQ(b[0].x, 600205.0);
    ASSERT_EQ(notes.size(), 1u);
    EXPECT_NE(notes[0].find("no CRS"), std::string::npos) << notes[0];
}

// A layer of inflows or gauges often covers more than the DEM read (a --region, one tile of a
// survey): its points with no ground under them are left out with a note that counts them and
// names the first; a layer none of whose points lies on the DEM is refused, giving its extent.
TEST(SourcePoints, PointsOffTheDemAreLeftOutWithANoteAndALayerWithNoneOnItIsRefused) {
    const BowlOnDisk bowl;
    double lon, lat, farLon, farLat;
    utm16nToLonLat(600205.0, 3999845.0, lon, lat);
    utm16nToLonLat(640000.0, 3999845.0, farLon, farLat);  // 40 km east
    const std::string layer = bowl.dir.file("county.geojson");
    writeText(layer, featureCollection({pointFeature(farLon, farLat, "\"discharge\":3"),
                                        pointFeature(lon, lat, "\"discharge\":12.5"),
                                        pointFeature(farLon, farLat + 0.1, "\"discharge\":4")}));
    std::vector<std::string> notes;
    const std::vector<SourceSpec> s = readSourcePoints(layer, bowl.hf, notes);
    ASSERT_EQ(s.size(), 1u);
    EXPECT_EQ(s[0].discharge, 12.5);
    EXPECT_NE(s[0].label.find("feature 1"), std::string::npos) << s[0].label;
    ASSERT_EQ(notes.size(), 1u);
    EXPECT_NE(notes[0].find("2 of its 3 points lie off the DEM"), std::string::npos) << notes[0];
    EXPECT_NE(notes[0].find("features 0, 2"), std::string::npos) << notes[0];
    // the gauges read the same way
    std::size_t gauges = 0;
    notes.clear();
    forEachLayerPoint("--gauges", layer, bowl.hf, kMaxSourcePoints, notes, [&](const LayerPoint&) { ++gauges; });
    EXPECT_EQ(gauges, 1u);
    ASSERT_EQ(notes.size(), 1u);
    EXPECT_NE(notes[0].find("--gauges " + layer), std::string::npos) << notes[0];

    const std::string away = bowl.dir.file("away.geojson");
    writeText(away, featureCollection({pointFeature(farLon, farLat, ""), pointFeature(farLon, farLat + 0.1, "")}));
    expectInputError([&] { readSourcePoints(away, bowl.hf, notes); },
                     {"away.geojson", "none of its 2 points lies on the DEM", "spans x",
                      "the first point lands at 640000, 3999845"});  // a CRS mismatch shows there
}

TEST(SourcePoints, BadLayersAreRefusedNamingTheFileTheFeatureAndTheField) {
    const BowlOnDisk bowl;
    const TempDir& dir = bowl.dir;
    const std::string& dem = bowl.path;
    const Heightfield& hf = bowl.hf;
    double lon, lat;
    utm16nToLonLat(600205.0, 3999845.0, lon, lat);
    std::vector<std::string> notes;
    auto refused = [&](const std::string& name, const std::string& text, std::initializer_list<std::string> words) {
        const std::string path = dir.file(name);
        writeText(path, text);
        expectInputError([&] { readSourcePoints(path, hf, notes); }, words);
    };
    const std::string ok = pointFeature(lon, lat, "\"discharge\":1");
    refused("line.geojson",
            featureCollection({ok, "{\"type\":\"Feature\",\"properties\":{},\"geometry\":{\"type\":\"LineString\","
                                   "\"coordinates\":[[-85.9,36.1],[-85.8,36.2]]}}"}),
            {"line.geojson feature 1", "Line String", "not a point"});
    refused("multi.geojson",
            featureCollection({"{\"type\":\"Feature\",\"properties\":{},\"geometry\":{\"type\":\"MultiPoint\","
                               "\"coordinates\":[[-85.9,36.1],[-85.8,36.2]]}}"}),
            {"multi.geojson feature 0", "Multi Point"});
    refused("nogeom.geojson", featureCollection({"{\"type\":\"Feature\",\"properties\":{\"discharge\":1},\"geometry\":null}"}),
            {"nogeom.geojson feature 0", "no geometry"});
    refused("negative.geojson", featureCollection({pointFeature(lon, lat, "\"discharge\":-5")}),
            {"negative.geojson feature 0", "field 'discharge'", "-5", "(0, 1e7]"});
    refused("huge.geojson", featureCollection({pointFeature(lon, lat, "\"discharge\":1e300")}),
            {"huge.geojson feature 0", "field 'discharge'"});
    refused("text.geojson", featureCollection({pointFeature(lon, lat, "\"q\":\"lots\"")}),
            {"text.geojson feature 0", "field 'q'", "'lots'", "not a number"});
    refused("window.geojson", featureCollection({pointFeature(lon, lat, "\"start\":10,\"end\":5")}),
            {"window.geojson feature 0", "field 'end'", "after the start"});
    refused("radius.geojson", featureCollection({pointFeature(lon, lat, "\"radius\":-1")}), {"field 'radius'"});
    refused("empty.geojson", featureCollection({}), {"empty.geojson", "no layer holds a feature"});
    refused("garbage.geojson", "{\"type\":\"FeatureCollection\",\"features\":[{", {"garbage.geojson", "GIS vector data"});
    expectInputError([&] { readSourcePoints(dem, hf, notes); }, {dem, "GIS vector data"});  // a raster
    expectInputError([&] { readSourcePoints(dir.file("missing.gpkg"), hf, notes); }, {"missing.gpkg"});
    const std::string fifo = dir.file("pipe.geojson");
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    expectInputError([&] { readSourcePoints(fifo, hf, notes); }, {"pipe.geojson", "FIFO"});
    // A layer with a CRS on a DEM without one.
    Heightfield noCrs = hf;
    noCrs.frame.crsWkt.clear();
    const std::string fine = dir.file("fine.geojson");
    writeText(fine, featureCollection({ok}));
    expectInputError([&] { readSourcePoints(fine, noCrs, notes); },
                     {"fine.geojson", "the DEM has none", "a GeoJSON file is WGS84 by its standard"});
    // More points than sources may be.
    std::vector<std::string> many(kMaxSourcePoints + 1, ok);
    refused("many.geojson", featureCollection(many), {"many.geojson", "more than 10000 points"});
}

// ---- gauges ----

namespace {

/// The map point of node (col, row) of the bowl DEM (a pixel's centre), as "X,Y".
std::string bowlNode(int col, int row) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "%.6f,%.6f", kGt[0] + (col + 0.5) * kGt[1], kGt[3] + (row + 0.5) * kGt[5]);
    return buf;
}

std::vector<std::vector<std::string>> readCsv(const std::string& path) {
    std::ifstream f(path);
    std::vector<std::vector<std::string>> rows;
    for (std::string line; std::getline(f, line);) {
        std::vector<std::string> cells;
        std::stringstream ss(line);
        for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
        rows.push_back(cells);
    }
    return rows;
}

}  // namespace

TEST(Gauges, EachGaugesSeriesIsItsCellsDepthEveryFrameAndItsPeakAndFirstWetTimeAreTheRastersThere) {
    TempDir dir;
    GisOutputOptions opt;
    opt.maxDepth = dir.file("max_depth.tif");
    opt.arrival = dir.file("arrival.tif");
    opt.maxSpeed = dir.file("max_speed.tif");
    opt.gaugeSeries = dir.file("gauges.csv");
    opt.gauges = {bowlNode(20, 15) + ",sump", bowlNode(22, 15) + ",flank, east", bowlNode(38, 28)};
    BowlRun run;
    runBowl(run, dir, opt);
    const std::vector<Gauge>& g = run.rec->gauges();
    ASSERT_EQ(g.size(), 3u);
    EXPECT_EQ(g[0].name, "sump");
    EXPECT_EQ(g[1].name, "flank  east");  // a comma would split the CSV header
    EXPECT_EQ(g[2].name, "gauge 3");
    EXPECT_EQ(g[0].col, 20);
    EXPECT_EQ(g[0].row, 15);
    EXPECT_EQ(g[1].col, 22);
    EXPECT_EQ(g[2].col, 38);
    EXPECT_EQ(g[2].row, 28);

    const auto csv = readCsv(opt.gaugeSeries);
    ASSERT_EQ(csv.size(), std::size_t(run.frames) + 2);  // the header, frame 0 and every frame
    ASSERT_EQ(csv[0].size(), 10u);
    EXPECT_EQ(csv[0][0], "time_s");
    EXPECT_EQ(csv[0][1], "sump depth_m");
    EXPECT_EQ(csv[0][2], "sump level_m");
    EXPECT_EQ(csv[0][3], "sump speed_m_s");
    const Raster maxDepth = readRaster(opt.maxDepth), arrival = readRaster(opt.arrival), maxSpeed = readRaster(opt.maxSpeed);
    const float wet = run.rec->wetDepth();
    for (std::size_t k = 0; k < g.size(); ++k) {
        double peak = 0.0, first = -1.0, fastest = 0.0;
        for (std::size_t r = 1; r < csv.size(); ++r) {
            ASSERT_EQ(csv[r].size(), 10u);
            const double t = std::stod(csv[r][0]), d = std::stod(csv[r][1 + 3 * k]), level = std::stod(csv[r][2 + 3 * k]),
                         v = std::stod(csv[r][3 + 3 * k]);
            EXPECT_NEAR(t, double(r - 1) / 30.0, 1e-6);
            EXPECT_NEAR(level, double(g[k].ground) + d, 1e-4) << "row " << r;
            EXPECT_GE(d, 0.0);
            peak = std::max(peak, d);
            if (d >= wet && first < 0.0) first = t;
            if (d >= wet) fastest = std::max(fastest, v);
        }
        // the gauge's record is its cell's, from the rasters' own depth pass
        const float rasterPeak = maxDepth.at(g[k].col, g[k].row);
        EXPECT_NEAR(peak, rasterPeak, 1e-6 * std::max(1.0, double(rasterPeak))) << g[k].name;
        EXPECT_NEAR(g[k].maxDepth, rasterPeak, 1e-6) << g[k].name;
        const float rasterArrival = arrival.at(g[k].col, g[k].row);
        if (first < 0.0) {
            EXPECT_EQ(rasterArrival, float(arrival.nodata)) << g[k].name;
            EXPECT_LT(g[k].firstWet, 0.0);
        } else {
            EXPECT_NEAR(first, rasterArrival, 1e-5) << g[k].name;
            EXPECT_NEAR(g[k].firstWet, rasterArrival, 1e-5) << g[k].name;
        }
        EXPECT_NEAR(fastest, maxSpeed.at(g[k].col, g[k].row), 1e-5 * std::max(1.0, fastest)) << g[k].name;
    }
    // the sump fills (100 m^3/s for 3 s into 10 m cells), the far corner stays dry
    EXPECT_GT(g[0].maxDepth, 0.5f);
    EXPECT_GE(g[0].firstWet, 0.0);
    EXPECT_EQ(g[2].maxDepth, 0.f);
    EXPECT_NEAR(g[0].ground, 100.0f, 1e-4f);  // the bowl's lowest node
}

TEST(Gauges, AGaugeOffTheDemOrOverNodataOrWithoutItsSeriesIsRefusedNamingIt) {
    TempDir dir;
    const std::string dem = dir.file("bowl.tif");
    writeBowlDem(dem);
    auto terrain = std::make_shared<const Heightfield>(readDem(dem));
    Scene sc;
    sc.fluid.particleRadius = 0.5;
    Simulation sim(resolveConfig(sc, terrain.get()), terrain);
    auto make = [&](const GisOutputOptions& o) { GisRecorder rec(o, sim, terrain.get(), nullptr); };
    GisOutputOptions opt;
    opt.gaugeSeries = dir.file("g.csv");
    opt.gauges = {"700000,3999845"};
    expectInputError([&] { make(opt); }, {"--gauge 700000,3999845", "outside the DEM"});
    opt.gauges = {bowlNode(2, 2) + ",corner"};
    expectInputError([&] { make(opt); }, {"--gauge " + bowlNode(2, 2), "nodata"});
    opt.gauges = {"600205"};
    expectInputError([&] { make(opt); }, {"--gauge 600205", "X,Y"});
    opt.gauges = {"600205,abc"};
    expectInputError([&] { make(opt); }, {"'abc'"});
    opt.gauges.clear();
    expectInputError([&] { make(opt); }, {"--gauge-series", "no gauge"});
    opt.gaugeSeries.clear();
    opt.gauges = {bowlNode(20, 15)};
    expectInputError([&] { make(opt); }, {"--gauge " + bowlNode(20, 15), "--gauge-series"});
    opt.gaugeSeries = dir.file("g.csv");
    EXPECT_NO_THROW(make(opt));
    expectInputError([&] { GisRecorder r(opt, sim, nullptr, nullptr); }, {"--gauge-series", "no terrain"});
    // the scene's gauges[]: recorded where a series is named, first, and named by their path
    GisOutputOptions fromScene;
    fromScene.sceneGauges = {GaugeSpec{kGt[0] + 20.5 * kGt[1], kGt[3] + 15.5 * kGt[5], "sump"}};
    EXPECT_TRUE(GisRecorder(fromScene, sim, terrain.get(), nullptr).gauges().empty());  // no series: nothing
    fromScene.gaugeSeries = dir.file("scene.csv");
    fromScene.gauges = {bowlNode(22, 15)};
    {
        GisRecorder rec(fromScene, sim, terrain.get(), nullptr);
        ASSERT_EQ(rec.gauges().size(), 2u);
        EXPECT_EQ(rec.gauges()[0].name, "sump");
        EXPECT_EQ(rec.gauges()[0].col, 20);
        EXPECT_EQ(rec.gauges()[1].col, 22);
    }
    {
        // the series is kept whole: 3 gauges over 1e7 frames would be ~1.3 GiB, refused before the run
        GisOutputOptions three = fromScene;
        three.gauges.push_back(bowlNode(23, 15));
        GisRecorder rec(three, sim, terrain.get(), nullptr);
        EXPECT_NO_THROW(rec.checkGaugeBudget(100000));
        expectInputError([&] { rec.checkGaugeBudget(10000000); }, {"--gauge-series", "3 gauges over 10000000 frames", "GiB"});
    }
    {
        // one column a gauge: a name given twice gets its count; a long name is cut at 80 bytes
        // on a UTF-8 character's boundary
        GisOutputOptions twice = fromScene;
        twice.gauges = {bowlNode(22, 15) + ",sump", bowlNode(23, 15) + ",sump", bowlNode(24, 15) + "," +
                                                                             std::string(79, 'x') + "\xc3\xa9"};
        GisRecorder rec(twice, sim, terrain.get(), nullptr);
        ASSERT_EQ(rec.gauges().size(), 4u);
        EXPECT_EQ(rec.gauges()[1].name, "sump (2)");
        EXPECT_EQ(rec.gauges()[2].name, "sump (3)");
        EXPECT_EQ(rec.gauges()[3].name, std::string(79, 'x'));  // the two-byte é would end past 80
    }
    fromScene.sceneGauges.push_back(GaugeSpec{700000.0, 3999845.0, "far"});
    expectInputError([&] { GisRecorder r(fromScene, sim, terrain.get(), nullptr); }, {"gauges[1]", "outside the DEM"});
    // a layer of gauges: each point named by its name field
    double lon, lat;
    utm16nToLonLat(kGt[0] + 20.5 * kGt[1], kGt[3] + 15.5 * kGt[5], lon, lat);
    const std::string layer = dir.file("gauges.geojson");
    writeText(layer, featureCollection({pointFeature(lon, lat, "\"name\":\"weir\"")}));
    opt.gauges.clear();
    opt.gaugeLayers = {layer};
    GisRecorder fromLayer(opt, sim, terrain.get(), nullptr);
    ASSERT_EQ(fromLayer.gauges().size(), 1u);
    EXPECT_EQ(fromLayer.gauges()[0].name, "weir");
    EXPECT_EQ(fromLayer.gauges()[0].col, 20);
    EXPECT_EQ(fromLayer.gauges()[0].row, 15);
}
