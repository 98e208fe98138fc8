// Tests of gisfluid::io::readDem: the bundled DEMs, nodata, broken inputs and downsampling.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <random>
#include <string>
#include <vector>

#include <sys/stat.h>

// The GDAL C API, to write fixtures at test time (Debian puts the headers in /usr/include/gdal).
#if __has_include(<gdal.h>)
#include <cpl_conv.h>
#include <cpl_string.h>
#include <gdal.h>
#include <ogr_srs_api.h>
#else
#include <gdal/cpl_conv.h>
#include <gdal/cpl_string.h>
#include <gdal/gdal.h>
#include <gdal/ogr_srs_api.h>
#endif

#include "gisfluid/core/Error.h"
#include "gisfluid/core/Heightfield.h"
#include "gisfluid/io/DemReader.h"
#include "gisfluid/io/ImageryRaster.h"
#include "gisfluid/io/ManningRaster.h"
#include "gisfluid/core/SyntheticTerrain.h"

namespace fs = std::filesystem;
using gisfluid::Heightfield;
using gisfluid::InputError;
using gisfluid::io::DemReadOptions;
using gisfluid::io::readDem;

namespace {

const double kPi = 3.14159265358979323846;

std::string dataFile(const std::string& name) {
    return std::string(GISFLUID_SOURCE_DIR) + "/data/" + name;
}
std::string fixture(const std::string& name) {
    return std::string(GISFLUID_SOURCE_DIR) + "/tests/fixtures/" + name;
}

// The standard WGS84 series, as the reader uses them.
double mPerDegLat(double phiDeg) {
    const double p = phiDeg * kPi / 180.0;
    return 111132.92 - 559.82 * std::cos(2 * p) + 1.175 * std::cos(4 * p) -
           0.0023 * std::cos(6 * p);
}
double mPerDegLon(double phiDeg) {
    const double p = phiDeg * kPi / 180.0;
    return 111412.84 * std::cos(p) - 93.5 * std::cos(3 * p) + 0.118 * std::cos(5 * p);
}

/// A fresh folder under the system temp dir, removed with everything in it at the end.
class TempDir {
public:
    TempDir() {
        std::random_device rd;
        path_ = fs::temp_directory_path() /
                ("gisfluid_dem_test_" + std::to_string(rd()) + "_" + std::to_string(rd()));
        fs::create_directories(path_);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path_, ec);
    }
    std::string file(const std::string& name) const { return (path_ / name).string(); }

private:
    fs::path path_;
};

/// Runs @p f, expects an InputError whose message holds every one of @p words, and nothing
/// printed to stderr on the way (GDAL's own error lines are silenced; the message says it all).
void expectInputError(const std::function<void()>& f,
                      std::initializer_list<std::string> words) {
    testing::internal::CaptureStderr();
    std::string msg;
    bool inputError = false;
    try {
        f();
    } catch (const InputError& e) {
        inputError = true;
        msg = e.what();
    } catch (const std::exception& e) {
        msg = std::string("not an InputError: ") + e.what();
    }
    const std::string err = testing::internal::GetCapturedStderr();
    if (!inputError) {
        ADD_FAILURE() << (msg.empty() ? std::string("no InputError was thrown") : msg);
        return;
    }
    for (const auto& w : words)
        EXPECT_NE(msg.find(w), std::string::npos) << "'" << w << "' not in: " << msg;
    EXPECT_EQ(err, "") << "stderr noise while rejecting: " << msg;
}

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

struct TiffSpec {
    int cols = 8, rows = 8, bands = 1;
    GDALDataType type = GDT_Float32;
    const double* gt = nullptr;  ///< nullptr: no geotransform
    int epsg = 0;                ///< 0: no CRS
    bool hasNoData = false;
    double noData = -9999.0;
    std::vector<float> values;   ///< row-major, band 1 (band b gets values + 100 (b-1)); empty: none written
    std::vector<std::string> creationOptions;
    const char* driver = "GTiff";
};

/// Writes a raster with the GDAL C API; asserts on failure.
void writeRaster(const std::string& path, const TiffSpec& s) {
    GDALAllRegister();
    GDALDriverH drv = GDALGetDriverByName(s.driver);
    ASSERT_NE(drv, nullptr);
    char** opts = nullptr;
    for (const auto& o : s.creationOptions) opts = CSLAddString(opts, o.c_str());
    GDALDatasetH ds = GDALCreate(drv, path.c_str(), s.cols, s.rows, s.bands, s.type, opts);
    CSLDestroy(opts);
    ASSERT_NE(ds, nullptr) << CPLGetLastErrorMsg();
    if (s.gt) {
        double gt[6];
        for (int i = 0; i < 6; ++i) gt[i] = s.gt[i];
        ASSERT_EQ(GDALSetGeoTransform(ds, gt), CE_None);
    }
    if (s.epsg) {
        ASSERT_EQ(GDALSetProjection(ds, epsgWkt(s.epsg).c_str()), CE_None);
    }
    for (int b = 1; b <= s.bands; ++b) {
        GDALRasterBandH band = GDALGetRasterBand(ds, b);
        if (s.hasNoData) GDALSetRasterNoDataValue(band, s.noData);
        if (!s.values.empty()) {
            std::vector<float> v = s.values;
            for (float& x : v)
                if (!(s.hasNoData && x == float(s.noData))) x += 100.f * float(b - 1);
            ASSERT_EQ(GDALRasterIO(band, GF_Write, 0, 0, s.cols, s.rows, v.data(), s.cols,
                                   s.rows, GDT_Float32, 0, 0),
                      CE_None);
        }
    }
    GDALClose(ds);
}

/// Copies a raster through the MEM driver into another format (PNG has no Create()).
void writeViaMem(const std::string& path, const char* driver, const TiffSpec& s) {
    GDALAllRegister();
    GDALDriverH mem = GDALGetDriverByName("MEM");
    ASSERT_NE(mem, nullptr);
    GDALDatasetH src = GDALCreate(mem, "", s.cols, s.rows, s.bands, s.type, nullptr);
    ASSERT_NE(src, nullptr);
    if (s.gt) {
        double gt[6];
        for (int i = 0; i < 6; ++i) gt[i] = s.gt[i];
        GDALSetGeoTransform(src, gt);
    }
    if (!s.values.empty()) {
        std::vector<float> v = s.values;
        ASSERT_EQ(GDALRasterIO(GDALGetRasterBand(src, 1), GF_Write, 0, 0, s.cols, s.rows,
                               v.data(), s.cols, s.rows, GDT_Float32, 0, 0),
                  CE_None);
    }
    GDALDriverH drv = GDALGetDriverByName(driver);
    ASSERT_NE(drv, nullptr);
    GDALDatasetH dst = GDALCreateCopy(drv, path.c_str(), src, FALSE, nullptr, nullptr, nullptr);
    ASSERT_NE(dst, nullptr) << CPLGetLastErrorMsg();
    GDALClose(dst);
    GDALClose(src);
}

std::vector<float> ramp(int cols, int rows) {
    std::vector<float> v(std::size_t(cols) * rows);
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) v[std::size_t(r) * cols + c] = float(r * cols + c);
    return v;
}

/// A field of /proc/self/status in kB (VmRSS, VmHWM), or -1.
long procStatusKb(const std::string& key) {
    std::ifstream in("/proc/self/status");
    std::string line;
    while (std::getline(in, line)) {
        if (line.compare(0, key.size() + 1, key + ":") == 0) return std::stol(line.substr(key.size() + 1));
    }
    return -1;
}

// UTM twin, from gdalinfo: origin (upper-left corner) and 90 m pixels.
constexpr double kUtmX0 = 730939.219465799047612;
constexpr double kUtmY0 = 4069226.162225268781185;
// Geographic twin.
constexpr double kGeoLon0 = -84.413749999999993;
constexpr double kGeoLat0 = 36.732916666666668;
constexpr double kGeoStep = 0.000833333333333;

}  // namespace

// ---------------------------------------------------------------- bundled DEMs

TEST(DemReader, ReadsTheUtmGeoTiffWithItsSizeSpacingHeightsAndMapFrame) {
    const std::string path = dataFile("jacksboro_utm16n_90m.tif");
    const Heightfield hf = readDem(path);
    EXPECT_EQ(hf.cols(), 344);
    EXPECT_EQ(hf.rows(), 363);
    EXPECT_FLOAT_EQ(hf.dx(), 90.f);
    EXPECT_FLOAT_EQ(hf.dz(), 90.f);
    EXPECT_EQ(hf.sourceName, path);
    // Values checked with `gdallocationinfo -valonly jacksboro_utm16n_90m.tif COL ROW`.
    EXPECT_FLOAT_EQ(hf.node(10, 10), 401.f);
    EXPECT_FLOAT_EQ(hf.node(100, 200), 653.f);
    EXPECT_FLOAT_EQ(hf.node(300, 50), 402.f);
    EXPECT_FLOAT_EQ(hf.node(172, 181), 571.f);
    EXPECT_FLOAT_EQ(hf.node(200, 300), 758.f);
    EXPECT_FLOAT_EQ(hf.node(343, 362), 0.f);  // the reprojected corner is filled with 0
    EXPECT_FLOAT_EQ(hf.maxHeight(), 1072.f);
    // Node (0,0) is the centre of the upper-left pixel; rows run south.
    EXPECT_FALSE(hf.frame.geographic);
    EXPECT_NEAR(hf.frame.mapX(0.0), kUtmX0 + 45.0, 1e-6);
    EXPECT_NEAR(hf.frame.mapY(0.0), kUtmY0 - 45.0, 1e-6);
    EXPECT_DOUBLE_EQ(hf.frame.unitsPerMetreX, 1.0);
    EXPECT_DOUBLE_EQ(hf.frame.unitsPerMetreY, -1.0);
    EXPECT_NEAR(hf.frame.mapX(hf.extentX()), kUtmX0 + 343.5 * 90.0, 1e-3);
    EXPECT_NEAR(hf.frame.mapY(hf.extentZ()), kUtmY0 - 362.5 * 90.0, 1e-3);
    EXPECT_NE(hf.frame.crsWkt.find("UTM zone 16N"), std::string::npos) << hf.frame.crsWkt;
}

TEST(DemReader, ReadsTheGeographicGeoTiffInLocalMetresAroundItsCentreLatitude) {
    const Heightfield hf = readDem(dataFile("jacksboro_fault_dem_wgs84.tif"));
    EXPECT_EQ(hf.cols(), 403);
    EXPECT_EQ(hf.rows(), 344);
    EXPECT_TRUE(hf.frame.geographic);
    const double latC = kGeoLat0 - 0.5 * 344 * kGeoStep;
    EXPECT_NEAR(hf.dx(), kGeoStep * mPerDegLon(latC), 1e-3 * kGeoStep * mPerDegLon(latC));
    EXPECT_NEAR(hf.dz(), kGeoStep * mPerDegLat(latC), 1e-3 * kGeoStep * mPerDegLat(latC));
    EXPECT_NEAR(hf.dx(), 74.5, 0.5);  // 3" of longitude at 36.6 N
    EXPECT_NEAR(hf.dz(), 92.5, 0.3);  // 3" of latitude
    EXPECT_NEAR(hf.frame.mapX(0.0), kGeoLon0 + 0.5 * kGeoStep, 1e-9);
    EXPECT_NEAR(hf.frame.mapY(0.0), kGeoLat0 - 0.5 * kGeoStep, 1e-9);
    EXPECT_NEAR(hf.frame.mapX(hf.extentX()), kGeoLon0 + 402.5 * kGeoStep, 1e-7);
    EXPECT_NEAR(hf.frame.mapY(hf.extentZ()), kGeoLat0 - 343.5 * kGeoStep, 1e-7);
    EXPECT_GT(hf.frame.unitsPerMetreX, 0.0);
    EXPECT_LT(hf.frame.unitsPerMetreY, 0.0);
    // gdallocationinfo -valonly jacksboro_fault_dem_wgs84.tif COL ROW
    EXPECT_FLOAT_EQ(hf.node(0, 0), 483.f);
    EXPECT_FLOAT_EQ(hf.node(200, 172), 584.f);
    EXPECT_FLOAT_EQ(hf.node(402, 343), 272.f);
    EXPECT_FLOAT_EQ(hf.minHeight(), 236.f);
    EXPECT_FLOAT_EQ(hf.maxHeight(), 1076.f);
}

TEST(DemReader, GeographicAndUtmTwinsCoverTheSameGroundWithinAFewPercent) {
    const Heightfield geo = readDem(dataFile("jacksboro_fault_dem_wgs84.tif"));
    const Heightfield utm = readDem(dataFile("jacksboro_utm16n_90m.tif"));
    EXPECT_NEAR(geo.extentX() / utm.extentX(), 1.0, 0.05);
    EXPECT_NEAR(geo.extentZ() / utm.extentZ(), 1.0, 0.05);
}

TEST(DemReader, ReadsTheAsciiGridWithoutCrsAsMetresAndWarnsOnce) {
    const std::string path = dataFile("volcano_maungawhau_10m.asc");
    testing::internal::CaptureStderr();
    Heightfield hf;
    EXPECT_NO_THROW(hf = readDem(path));
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_EQ(err, "warning: DEM '" + path + "' has no CRS; its units are taken as metres\n");
    EXPECT_EQ(hf.cols(), 87);
    EXPECT_EQ(hf.rows(), 61);
    EXPECT_FLOAT_EQ(hf.dx(), 10.f);
    EXPECT_FLOAT_EQ(hf.dz(), 10.f);
    EXPECT_FLOAT_EQ(hf.minHeight(), 94.f);
    EXPECT_FLOAT_EQ(hf.maxHeight(), 195.f);
    EXPECT_EQ(hf.validNodes(), std::size_t(87 * 61));
    EXPECT_FLOAT_EQ(hf.node(0, 0), 103.f);
    EXPECT_FLOAT_EQ(hf.node(43, 30), 161.f);
    EXPECT_FLOAT_EQ(hf.node(86, 60), 97.f);
    EXPECT_TRUE(hf.frame.crsWkt.empty());
    EXPECT_FALSE(hf.frame.geographic);
    EXPECT_DOUBLE_EQ(hf.frame.mapX(0.0), 5.0);    // xllcorner 0 + half a cell
    EXPECT_DOUBLE_EQ(hf.frame.mapY(0.0), 605.0);  // top edge 610 - half a cell
}

// ---------------------------------------------------------------- nodata and frames

TEST(DemReader, MarksNodataNodesInvalidAndSampleFailsOverTrianglesTouchingThem) {
    TempDir tmp;
    const std::string path = tmp.file("holes.tif");
    const double gt[6] = {500000.0, 2.0, 0.0, 4000000.0, 0.0, -3.0};
    TiffSpec s;
    s.gt = gt;
    s.epsg = 32616;
    s.hasNoData = true;
    s.values = ramp(8, 8);
    s.values[3 * 8 + 3] = -9999.f;  // node (3,3)
    s.values[1 * 8 + 6] = -9999.f;  // node (6,1)
    writeRaster(path, s);

    const Heightfield hf = readDem(path);
    ASSERT_EQ(hf.cols(), 8);
    ASSERT_EQ(hf.rows(), 8);
    EXPECT_FLOAT_EQ(hf.dx(), 2.f);
    EXPECT_FLOAT_EQ(hf.dz(), 3.f);
    EXPECT_FALSE(hf.nodeValid(3, 3));
    EXPECT_FALSE(hf.nodeValid(6, 1));
    EXPECT_TRUE(hf.nodeValid(4, 3));
    EXPECT_EQ(hf.validNodes(), 62u);
    EXPECT_FLOAT_EQ(hf.minHeight(), 0.f);
    EXPECT_FLOAT_EQ(hf.maxHeight(), 63.f);

    auto at = [&](double col, double row, float& h) {
        return hf.sample(float(col * hf.dx()), float(row * hf.dz()), h);
    };
    float h = 0.f;
    // Every triangle with node (3,3) as a vertex is a hole.
    EXPECT_FALSE(at(3.5, 3.25, h));  // cell (3,3), triangle 2
    EXPECT_FALSE(at(3.25, 3.5, h));  // cell (3,3), triangle 1
    EXPECT_FALSE(at(2.5, 2.25, h));  // cell (2,2), triangle 2 (holds (3,3))
    EXPECT_FALSE(at(2.25, 2.5, h));  // cell (2,2), triangle 1 (holds (3,3))
    EXPECT_FALSE(at(2.75, 3.25, h));  // cell (2,3), triangle 2: (2,3),(3,3),(3,4)
    EXPECT_FALSE(at(3.25, 2.75, h));  // cell (3,2), triangle 1: (3,2),(3,3),(4,3)
    EXPECT_FALSE(at(5.75, 0.25, h));  // cell (5,0), triangle 2 holds (6,1)
    // The other triangles of the neighbouring cells are ground, on the ramp h = 8 row + col.
    ASSERT_TRUE(at(2.25, 3.75, h));   // cell (2,3), triangle 1
    EXPECT_NEAR(h, 8 * 3.75 + 2.25, 1e-4);
    ASSERT_TRUE(at(3.75, 2.25, h));   // cell (3,2), triangle 2
    EXPECT_NEAR(h, 8 * 2.25 + 3.75, 1e-4);
    ASSERT_TRUE(at(0.5, 0.25, h));
    EXPECT_NEAR(h, 8 * 0.25 + 0.5, 1e-4);
}

TEST(DemReader, ConvertsFeetToMetresForAProjectedCrsInUsFeet) {
    TempDir tmp;
    const std::string path = tmp.file("feet.tif");
    // EPSG:2276, NAD83 / Texas North Central (ftUS); 10 ft pixels.
    const double gt[6] = {2400000.0, 10.0, 0.0, 7000000.0, 0.0, -10.0};
    TiffSpec s;
    s.cols = 4;
    s.rows = 3;
    s.gt = gt;
    s.epsg = 2276;
    s.values = ramp(4, 3);
    writeRaster(path, s);
    const Heightfield hf = readDem(path);
    const double ftUs = 1200.0 / 3937.0;
    EXPECT_NEAR(hf.dx(), 10.0 * ftUs, 1e-5);
    EXPECT_NEAR(hf.dz(), 10.0 * ftUs, 1e-5);
    EXPECT_NEAR(hf.frame.unitsPerMetreX, 1.0 / ftUs, 1e-9);
    EXPECT_NEAR(hf.frame.unitsPerMetreY, -1.0 / ftUs, 1e-9);
    EXPECT_NEAR(hf.frame.mapX(hf.extentX()), 2400000.0 + 3.5 * 10.0, 1e-3);
    EXPECT_NEAR(hf.frame.mapY(hf.extentZ()), 7000000.0 - 2.5 * 10.0, 1e-3);
}

TEST(DemReader, KeepsASouthUpRasterRowsAlongPlusZWithAPositiveYFactor) {
    TempDir tmp;
    const std::string path = tmp.file("south_up.tif");
    const double gt[6] = {500000.0, 10.0, 0.0, 4000000.0, 0.0, 10.0};
    TiffSpec s;
    s.cols = 3;
    s.rows = 4;
    s.gt = gt;
    s.epsg = 32616;
    s.values = ramp(3, 4);
    writeRaster(path, s);
    const Heightfield hf = readDem(path);
    EXPECT_FLOAT_EQ(hf.node(2, 3), 11.f);
    EXPECT_DOUBLE_EQ(hf.frame.unitsPerMetreY, 1.0);
    EXPECT_DOUBLE_EQ(hf.frame.mapY(0.0), 4000005.0);
    EXPECT_DOUBLE_EQ(hf.frame.mapY(hf.extentZ()), 4000035.0);
}

TEST(DemReader, AcceptsAThreeByThreeRaster) {
    TempDir tmp;
    const std::string path = tmp.file("three.tif");
    const double gt[6] = {0.0, 1.0, 0.0, 3.0, 0.0, -1.0};
    TiffSpec s;
    s.cols = 3;
    s.rows = 3;
    s.gt = gt;
    s.epsg = 32616;
    s.values = ramp(3, 3);
    writeRaster(path, s);
    const Heightfield hf = readDem(path);
    EXPECT_EQ(hf.cols(), 3);
    EXPECT_EQ(hf.rows(), 3);
    EXPECT_FLOAT_EQ(hf.node(2, 2), 8.f);
}

// ---------------------------------------------------------------- bad inputs

TEST(DemReader, RejectsAMissingFileSayingNoSuchFile) {
    const std::string path = fixture("there_is_no_such_dem.tif");
    expectInputError([&] { readDem(path); }, {path, "cannot open", "no such file"});
}

TEST(DemReader, RejectsAnEmptyFileNamingIt) {
    const std::string path = fixture("empty.tif");
    expectInputError([&] { readDem(path); }, {path, "cannot read DEM", "empty"});
}

TEST(DemReader, RejectsATextFileThatIsNotARaster) {
    const std::string path = fixture("not_a_raster.txt");
    expectInputError([&] { readDem(path); }, {path, "cannot read DEM"});
}

TEST(DemReader, RejectsATruncatedGeoTiffWhenItsPixelsCannotBeRead) {
    const std::string path = fixture("truncated.tif");
    expectInputError([&] { readDem(path); }, {path, "cannot read DEM"});
}

TEST(DemReader, RejectsARasterWhereEveryCellIsNodata) {
    const std::string path = fixture("all_nodata.tif");
    expectInputError([&] { readDem(path); }, {path, "every cell is nodata"});
}

TEST(DemReader, AsksForABandWhenARasterHasSeveral) {
    const std::string path = fixture("three_band.tif");
    expectInputError([&] { readDem(path); }, {path, "3 bands", "band"});
}

TEST(DemReader, ReadsTheChosenBandOfAThreeBandRaster) {
    DemReadOptions opt;
    opt.band = 2;
    const Heightfield hf = readDem(fixture("three_band.tif"), opt);
    EXPECT_EQ(hf.cols(), 6);
    EXPECT_EQ(hf.rows(), 5);
    EXPECT_FLOAT_EQ(hf.minHeight(), 200.f);
    EXPECT_FLOAT_EQ(hf.maxHeight(), 200.f);
    opt.band = 3;
    EXPECT_FLOAT_EQ(readDem(fixture("three_band.tif"), opt).node(0, 0), 300.f);
}

TEST(DemReader, RejectsABandNumberOutOfRangeNamingIt) {
    const std::string path = fixture("three_band.tif");
    DemReadOptions opt;
    opt.band = 7;
    expectInputError([&] { readDem(path, opt); }, {path, "band 7", "3 bands"});
    opt.band = -1;
    expectInputError([&] { readDem(path, opt); }, {path, "band -1"});
}

TEST(DemReader, RejectsAGeoTiffWithoutGeoreferenceUnlessGivenACellSize) {
    const std::string path = fixture("no_georef.tif");
    expectInputError([&] { readDem(path); }, {path, "georeference"});
    DemReadOptions opt;
    opt.cellSizeIfNoGeoref = 5.0;
    testing::internal::CaptureStderr();
    const Heightfield hf = readDem(path, opt);
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_NE(err.find("warning:"), std::string::npos);
    EXPECT_EQ(hf.cols(), 4);
    EXPECT_EQ(hf.rows(), 3);
    EXPECT_FLOAT_EQ(hf.dx(), 5.f);
    EXPECT_FLOAT_EQ(hf.dz(), 5.f);
    EXPECT_DOUBLE_EQ(hf.frame.mapX(0.0), 0.0);
    EXPECT_DOUBLE_EQ(hf.frame.mapY(0.0), 0.0);
    EXPECT_FLOAT_EQ(hf.node(3, 2), 10.f);
}

TEST(DemReader, RejectsAPngWithoutGeoreferenceUnlessGivenACellSize) {
    TempDir tmp;
    const std::string path = tmp.file("plain.png");
    TiffSpec s;
    s.cols = 5;
    s.rows = 4;
    s.type = GDT_Byte;
    s.values = ramp(5, 4);
    writeViaMem(path, "PNG", s);
    expectInputError([&] { readDem(path); }, {path, "georeference"});
    DemReadOptions opt;
    opt.cellSizeIfNoGeoref = 5.0;
    testing::internal::CaptureStderr();
    const Heightfield hf = readDem(path, opt);
    testing::internal::GetCapturedStderr();
    EXPECT_EQ(hf.cols(), 5);
    EXPECT_FLOAT_EQ(hf.dx(), 5.f);
    EXPECT_FLOAT_EQ(hf.node(4, 3), 19.f);
}

TEST(DemReader, RejectsARotatedGeotransform) {
    TempDir tmp;
    const std::string path = tmp.file("rotated.tif");
    const double gt[6] = {500000.0, 10.0, 2.0, 4000000.0, 2.0, -10.0};
    TiffSpec s;
    s.gt = gt;
    s.epsg = 32616;
    s.values = ramp(8, 8);
    writeRaster(path, s);
    expectInputError([&] { readDem(path); }, {path, "rotated"});
}

TEST(DemReader, RejectsATwoByTwoRasterNamingTheSize) {
    TempDir tmp;
    const std::string path = tmp.file("two.tif");
    const double gt[6] = {0.0, 1.0, 0.0, 2.0, 0.0, -1.0};
    TiffSpec s;
    s.cols = 2;
    s.rows = 2;
    s.gt = gt;
    s.epsg = 32616;
    s.values = {1.f, 2.f, 3.f, 4.f};
    writeRaster(path, s);
    expectInputError([&] { readDem(path); }, {path, "is 2 x 2 nodes", "at least 3 x 3"});
}

TEST(DemReader, RejectsRastersSmallerThanThreeByThreeNamingTheSize) {
    const std::string path = fixture("one_by_five.tif");
    expectInputError([&] { readDem(path); }, {path, "is 1 x 5 nodes", "at least 3 x 3"});

    TempDir tmp;
    const double gt[6] = {0.0, 1.0, 0.0, 1.0, 0.0, -1.0};
    TiffSpec s;
    s.gt = gt;
    s.epsg = 32616;
    const std::string one = tmp.file("one.tif");
    s.cols = s.rows = 1;
    s.values = {7.f};
    writeRaster(one, s);
    expectInputError([&] { readDem(one); }, {one, "is 1 x 1 nodes"});
    const std::string wide = tmp.file("wide.tif");  // long enough, but only 2 rows
    s.cols = 50;
    s.rows = 2;
    s.values = ramp(50, 2);
    writeRaster(wide, s);
    expectInputError([&] { readDem(wide); }, {wide, "is 50 x 2 nodes", "at least 3 x 3"});
}

TEST(DemReader, RejectsADirectoryAndAGarbageTiffWithoutCrashing) {
    TempDir tmp;
    expectInputError([&] { readDem(tmp.file("")); }, {tmp.file(""), "folder"});
    // A TIFF header followed by junk: GDAL recognises the magic and then fails.
    const std::string junk = tmp.file("junk.tif");
    {
        std::ofstream f(junk, std::ios::binary);
        const unsigned char hdr[8] = {'I', 'I', 42, 0, 8, 0, 0, 0};
        f.write(reinterpret_cast<const char*>(hdr), 8);
        std::mt19937 rng(5);
        for (int i = 0; i < 4000; ++i) f.put(char(rng() & 0xff));
    }
    expectInputError([&] { readDem(junk); }, {junk, "DEM"});
}

// ---------------------------------------------------------------- downsampling

TEST(DemReader, DownsamplesByAveragingAndKeepsNodataOutOfTheAverage) {
    TempDir tmp;
    const std::string path = tmp.file("small.tif");
    const double gt[6] = {500000.0, 1.0, 0.0, 4000000.0, 0.0, -1.0};
    TiffSpec s;
    s.gt = gt;
    s.epsg = 32616;
    s.hasNoData = true;
    s.values = std::vector<float>(64, 10.f);
    for (int r = 0; r < 8; ++r)
        for (int c = 0; c < 8; ++c) s.values[r * 8 + c] = float(c % 2 == 0 ? 10 : 20);
    // output node (1,0) <- source 2x2 block (2..3, 0..1): all nodata
    s.values[0 * 8 + 2] = s.values[0 * 8 + 3] = s.values[1 * 8 + 2] = s.values[1 * 8 + 3] =
        -9999.f;
    // output node (0,1) <- block (0..1, 2..3): one nodata of a 20 -> mean of 10, 10, 20
    s.values[2 * 8 + 1] = -9999.f;
    writeRaster(path, s);
    DemReadOptions opt;
    opt.maxCells = 16;
    testing::internal::CaptureStderr();
    const Heightfield hf = readDem(path, opt);
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_NE(err.find("8 x 8"), std::string::npos) << err;
    EXPECT_NE(err.find("4 x 4"), std::string::npos) << err;
    ASSERT_EQ(hf.cols(), 4);
    ASSERT_EQ(hf.rows(), 4);
    EXPECT_FLOAT_EQ(hf.dx(), 2.f);
    EXPECT_FLOAT_EQ(hf.dz(), 2.f);
    EXPECT_FLOAT_EQ(hf.node(0, 0), 15.f);
    EXPECT_FALSE(hf.nodeValid(1, 0));
    EXPECT_NEAR(hf.node(0, 1), 40.f / 3.f, 1e-4);
    EXPECT_DOUBLE_EQ(hf.frame.mapX(0.0), 500001.0);  // centre of the first 2x2 block
    EXPECT_DOUBLE_EQ(hf.frame.mapY(0.0), 3999999.0);
    EXPECT_DOUBLE_EQ(hf.frame.mapX(hf.extentX()), 500007.0);
}

// An ASCII grid over the budget, read in the window around its centre: a text grid finds a row
// by reading every row before it, so the rows above the window are read first, in order. The
// window's nodes are the full read's; a grid cut short above the window is refused at once
// (tests/fuzz/fuzz_dem.cpp's finding: GDAL retried every missing row from the top, exponential,
// and a 2000 x 2000 header with two rows of data did not finish).
TEST(DemReader, ReadsAnAsciiGridsWindowAfterTheRowsAboveItAndRefusesOneCutShortAtOnce) {
    const std::string volcano = dataFile("volcano_maungawhau_10m.asc");
    DemReadOptions quiet;
    quiet.quiet = true;
    const Heightfield full = readDem(volcano, quiet);
    DemReadOptions window = quiet;
    window.maxCells = 40 * 40;
    window.focusOnCentre = true;
    const Heightfield part = readDem(volcano, window);
    ASSERT_EQ(part.cols(), 40);
    ASSERT_EQ(part.rows(), 40);
    const double c0 = (part.frame.mapX(0.0) - full.frame.mapX(0.0)) / 10.0;
    const double r0 = (part.frame.mapY(0.0) - full.frame.mapY(0.0)) / -10.0;  // rows run south
    ASSERT_GT(r0, 5.0);  // the window starts below the grid's top: its rows above are read first
    const int ic0 = int(std::lround(c0)), ir0 = int(std::lround(r0));
    for (int r = 0; r < part.rows(); ++r)
        for (int c = 0; c < part.cols(); ++c)
            ASSERT_FLOAT_EQ(part.node(c, r), full.node(c + ic0, r + ir0)) << c << "," << r;

    TempDir tmp;
    const std::string cut = tmp.file("cut.asc");
    {
        std::ofstream f(cut);
        f << "ncols 2000\nnrows 2000\nxllcorner 0\nyllcorner 0\ncellsize 10\n";
        for (int r = 0; r < 2; ++r) {
            for (int c = 0; c < 2000; ++c) f << (c ? " " : "") << 100 - r;
            f << "\n";
        }
    }
    DemReadOptions centre = quiet;
    centre.maxCells = 100 * 100;
    centre.focusOnCentre = true;
    expectInputError([&] { readDem(cut, centre); }, {cut, "above the part read", "line 2"});
}

// Elevations a DEM cannot hold (tests/fuzz/fuzz_dem.cpp's finding: a cell of 3.4e38 made a
// cliff whose normals and contact went non-finite): the float's limit, the nodata some GIS tools
// write without declaring it, is read as nodata with a note; anything else past +-1e7 is refused
// naming the cell.
TEST(DemReader, ReadsTheFloatLimitAsNodataAndRefusesElevationsPastTenThousandKilometres) {
    TempDir tmp;
    auto grid = [&](const std::string& name, const std::string& odd) {
        const std::string path = tmp.file(name);
        std::ofstream f(path);
        f << "ncols 4\nnrows 4\nxllcorner 100\nyllcorner 200\ncellsize 10\n"
          << "5 4 3 2\n5 " << odd << " 3 2\n6 5 4 3\n-3.4028235e+38 6 5 4\n";
        return path;
    };
    const std::string limit = grid("limit.asc", "3.4028235e+38");
    testing::internal::CaptureStderr();
    const Heightfield hf = readDem(limit);
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_NE(err.find("2 cell(s) at +-3.4e38"), std::string::npos) << err;
    EXPECT_FALSE(hf.nodeValid(1, 1));
    EXPECT_FALSE(hf.nodeValid(0, 3));
    EXPECT_EQ(hf.validNodes(), 14u);
    EXPECT_FLOAT_EQ(hf.maxHeight(), 6.f);
    const std::string far = grid("far.asc", "2e7");
    DemReadOptions quiet;
    quiet.quiet = true;  // (no warning of the missing CRS beside the message)
    expectInputError([&] { readDem(far, quiet); }, {far, "the cell at 115, 225 holds 2e+07", "terrain.nodata"});
    const std::string edge = grid("edge.asc", "-1e7");  // the bound itself is taken
    testing::internal::CaptureStderr();
    EXPECT_FLOAT_EQ(readDem(edge).minHeight(), -1e7f);
    testing::internal::GetCapturedStderr();
}

TEST(DemReader, DownsamplesNoFurtherThanThreeByThreeForATinyBudget) {
    TempDir tmp;
    const std::string path = tmp.file("budget.tif");
    const double gt[6] = {500000.0, 1.0, 0.0, 4000000.0, 0.0, -1.0};
    TiffSpec s;
    s.cols = 9;
    s.rows = 12;
    s.gt = gt;
    s.epsg = 32616;
    s.values = std::vector<float>(9 * 12, 5.f);
    writeRaster(path, s);
    for (std::size_t budget : {std::size_t(0), std::size_t(1), std::size_t(9), std::size_t(20)}) {
        DemReadOptions opt;
        opt.maxCells = budget;
        testing::internal::CaptureStderr();
        const Heightfield hf = readDem(path, opt);
        testing::internal::GetCapturedStderr();
        EXPECT_GE(hf.cols(), 3) << "budget " << budget;
        EXPECT_GE(hf.rows(), 3) << "budget " << budget;
        EXPECT_LE(std::size_t(hf.cols()) * std::size_t(hf.rows()), std::max<std::size_t>(budget, 9));
        EXPECT_FLOAT_EQ(hf.node(1, 1), 5.f);
    }
}

TEST(DemReader, BundledFixturesAreSmall) {
    // They are regenerated, byte for byte, by tests/fixtures/make_fixtures.sh.
    std::size_t count = 0;
    for (const auto& entry : fs::directory_iterator(fixture(""))) {
        if (!entry.is_regular_file()) continue;
        ++count;
        EXPECT_LT(entry.file_size(), 200u * 1024) << entry.path();
    }
    EXPECT_GE(count, 7u);
}

TEST(DemReader, OpensAHugeSparseGeoTiffDownsampledWithinTheCellBudget) {
    TempDir tmp;
    const std::string path = tmp.file("huge_sparse.tif");
    const int n = 24000;  // 576e6 cells, 9 x the default budget; sparse, so tiny on disk
    const double gt[6] = {500000.0, 1.0, 0.0, 4100000.0, 0.0, -1.0};
    TiffSpec s;
    s.cols = s.rows = n;
    s.type = GDT_Int16;
    s.gt = gt;
    s.epsg = 32616;
    s.creationOptions = {"SPARSE_OK=TRUE", "TILED=YES", "BLOCKXSIZE=256", "BLOCKYSIZE=256"};
    writeRaster(path, s);
    {   // one written tile of 100 m at the upper-left corner; the rest is sparse (0)
        GDALDatasetH ds = GDALOpen(path.c_str(), GA_Update);
        ASSERT_NE(ds, nullptr);
        std::vector<std::int16_t> tile(256 * 256, 100);
        ASSERT_EQ(GDALRasterIO(GDALGetRasterBand(ds, 1), GF_Write, 0, 0, 256, 256, tile.data(),
                               256, 256, GDT_Int16, 0, 0),
                  CE_None);
        GDALClose(ds);
    }
    ASSERT_LT(fs::file_size(path), 4u << 20) << "the sparse GeoTIFF should be tiny on disk";

    const long rssBefore = procStatusKb("VmRSS");
    // Reset the peak-RSS counter so that VmHWM measures this read only (Linux >= 4.0).
    const bool hwmReset = [] {
        std::ofstream f("/proc/self/clear_refs");
        f << "5";
        return bool(f);
    }();
    const auto t0 = std::chrono::steady_clock::now();
    testing::internal::CaptureStderr();
    DemReadOptions opt;  // default maxCells
    const Heightfield hf = readDem(path, opt);
    const std::string err = testing::internal::GetCapturedStderr();
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const long hwmAfter = procStatusKb("VmHWM");

    EXPECT_LE(std::size_t(hf.cols()) * std::size_t(hf.rows()), opt.maxCells);
    EXPECT_EQ(hf.cols(), 8000);  // factor 3: 8000^2 = 64e6 <= 64 Mi cells (factor 2 is too big)
    EXPECT_EQ(hf.rows(), 8000);
    EXPECT_FLOAT_EQ(hf.dx(), 3.f);
    EXPECT_FLOAT_EQ(hf.dz(), 3.f);
    EXPECT_FLOAT_EQ(hf.node(10, 10), 100.f);
    EXPECT_FLOAT_EQ(hf.node(4000, 4000), 0.f);
    EXPECT_NEAR(hf.frame.mapX(hf.extentX()), 500000.0 + n - 1.5, 1e-3);
    EXPECT_NEAR(hf.frame.mapY(hf.extentZ()), 4100000.0 - n + 1.5, 1e-3);
    EXPECT_NE(err.find("24000 x 24000"), std::string::npos) << err;
    EXPECT_NE(err.find("8000 x 8000"), std::string::npos) << err;
    EXPECT_LT(seconds, 60.0);
    std::printf("[ info ] 24000^2 sparse read: %.1f s, peak RSS %ld MB over %ld MB before%s\n",
                seconds, hwmAfter / 1024, rssBefore / 1024, hwmReset ? "" : " (HWM not reset)");
    if (rssBefore > 0 && hwmAfter > 0) {
        EXPECT_LT(hwmAfter - rssBefore, 600L * 1024);
    }
}

namespace {

/// UTM zone 16N (the Jacksboro DEM's CRS) to lon/lat with OGR, independently of the warper.
class UtmToLonLat {
public:
    UtmToLonLat() {
        OSRImportFromEPSG(m_utm, 32616);
        OSRImportFromEPSG(m_ll, 4326);
        OSRSetAxisMappingStrategy(m_utm, OAMS_TRADITIONAL_GIS_ORDER);
        OSRSetAxisMappingStrategy(m_ll, OAMS_TRADITIONAL_GIS_ORDER);
        m_tr = OCTNewCoordinateTransformation(m_utm, m_ll);
    }
    ~UtmToLonLat() {
        if (m_tr) OCTDestroyCoordinateTransformation(m_tr);
        OSRDestroySpatialReference(m_utm);
        OSRDestroySpatialReference(m_ll);
    }
    UtmToLonLat(const UtmToLonLat&) = delete;
    UtmToLonLat& operator=(const UtmToLonLat&) = delete;
    bool ok() const { return m_tr != nullptr; }
    bool operator()(double& x, double& y, double& z) const { return OCTTransform(m_tr, 1, &x, &y, &z); }

private:
    OGRSpatialReferenceH m_utm = OSRNewSpatialReference(nullptr), m_ll = OSRNewSpatialReference(nullptr);
    OGRCoordinateTransformationH m_tr = nullptr;
};

}  // namespace

// ---- terrain.manning_raster: a roughness map laid on the DEM's nodes ----

/// A Manning's n map in geographic WGS84 over part of the UTM Jacksboro DEM (another CRS and
/// another cell size): columns of n = 0.010, 0.011, ... 0.039, its top 5 rows nodata.
TiffSpec manningLonLat(std::vector<float>& values, double* gt) {
    TiffSpec s;
    s.cols = 60;
    s.rows = 50;
    gt[0] = -84.36; gt[1] = 0.004; gt[2] = 0; gt[3] = 36.64; gt[4] = 0; gt[5] = -0.004;
    s.gt = gt;
    s.epsg = 4326;
    s.hasNoData = true;
    values.assign(std::size_t(s.cols) * s.rows, 0.f);
    for (int r = 0; r < s.rows; ++r)
        for (int c = 0; c < s.cols; ++c)
            values[std::size_t(r) * s.cols + c] = r < 5 ? -9999.f : 0.010f + 0.001f * float(c % 30);
    s.values = values;
    return s;
}

TEST(ManningRaster, LaysAGeographicMapOnTheUtmDemByNearestNeighbour) {
    TempDir dir;
    std::vector<float> values;
    double gt[6];
    const TiffSpec spec = manningLonLat(values, gt);
    const std::string path = dir.file("manning_ll.tif");
    writeRaster(path, spec);
    const Heightfield dem = readDem(dataFile("jacksboro_utm16n_90m.tif"));
    const gisfluid::io::ManningOnGrid m = gisfluid::io::readManningOnto(path, dem);
    ASSERT_EQ(m.n.size(), std::size_t(dem.cols()) * dem.rows());
    // Each node's value is the raster's pixel under it: the node's UTM centre taken to lon/lat
    // with OGR here, independently of the warper.
    const UtmToLonLat toLl;
    ASSERT_TRUE(toLl.ok());
    int checked = 0, inside = 0, nodata = 0, outside = 0;
    std::size_t covered = 0;
    for (int r = 0; r < dem.rows(); ++r)
        for (int c = 0; c < dem.cols(); ++c) {
            const float got = m.n[std::size_t(r) * dem.cols() + c];
            if (!std::isnan(got)) ++covered;
            if ((r * 7 + c * 3) % 11) continue;  // a sample of the nodes
            double x = dem.frame.mapX(c * dem.dx()), y = dem.frame.mapY(r * dem.dz()), z = 0;
            ASSERT_TRUE(toLl(x, y, z));
            const double fc = (x - gt[0]) / gt[1], fr = (y - gt[3]) / gt[5];
            // a node within 2 % of a pixel's edge may fall either way (the warper's own
            // approximation of the transform); those are left out
            const double ec = fc - std::floor(fc), er = fr - std::floor(fr);
            if (ec < 0.02 || ec > 0.98 || er < 0.02 || er > 0.98) continue;
            ++checked;
            const int pc = int(std::floor(fc)), pr = int(std::floor(fr));
            if (pc < 0 || pr < 0 || pc >= spec.cols || pr >= spec.rows) {
                EXPECT_TRUE(std::isnan(got)) << c << "," << r;
                ++outside;
            } else if (pr < 5) {
                EXPECT_TRUE(std::isnan(got)) << c << "," << r;  // the raster's nodata
                ++nodata;
            } else {
                EXPECT_FLOAT_EQ(got, values[std::size_t(pr) * spec.cols + pc]) << c << "," << r;
                ++inside;
            }
        }
    EXPECT_GT(inside, 1000);
    EXPECT_GT(nodata, 50);
    EXPECT_GT(outside, 1000);
    EXPECT_EQ(m.covered, covered);
    EXPECT_FLOAT_EQ(float(m.minN), 0.010f);
    EXPECT_FLOAT_EQ(float(m.maxN), 0.039f);
}

TEST(ManningRaster, RefusesWhatCannotBeARoughnessMapNamingTheFile) {
    TempDir dir;
    const Heightfield dem = readDem(dataFile("jacksboro_utm16n_90m.tif"));
    using gisfluid::io::readManningOnto;
    const std::string missing = dir.file("no_such_manning.tif");
    expectInputError([&] { readManningOnto(missing, dem); }, {missing, "roughness raster", "no such file"});
    const std::string bands = fixture("three_band.tif");
    expectInputError([&] { readManningOnto(bands, dem); }, {bands, "3 bands", "Manning"});
    const std::string noGeoref = fixture("no_georef.tif");
    expectInputError([&] { readManningOnto(noGeoref, dem); }, {noGeoref, "georeference"});
    // a value of n out of range, with where it is
    std::vector<float> values;
    double gt[6];
    TiffSpec spec = manningLonLat(values, gt);
    spec.values[std::size_t(20) * spec.cols + 40] = 0.2f;
    const std::string bad = dir.file("manning_bad.tif");
    writeRaster(bad, spec);
    expectInputError([&] { readManningOnto(bad, dem); }, {bad, "Manning's n 0.2", "outside [0, 0.05]"});
    // a map of the other side of the world
    gt[0] = 120.0;
    spec.values = values;
    const std::string far = dir.file("manning_far.tif");
    writeRaster(far, spec);
    expectInputError([&] { readManningOnto(far, dem); }, {far, "does not overlap the DEM"});
    // a synthetic terrain has no georeference to lay a map on
    gisfluid::SyntheticTerrain st;
    const Heightfield synthetic = gisfluid::makeSyntheticTerrain(st);
    const std::string good = dir.file("manning_ok.tif");
    gt[0] = -84.36;
    writeRaster(good, spec);
    expectInputError([&] { readManningOnto(good, synthetic); }, {good, "synthetic"});
}

// A text grid laid on the DEM, cut short (tests/fuzz/fuzz_raster.cpp's finding: GDAL's warper
// read such a roughness raster or image as the DEM reader once did, each missing row retrying
// every row above it, and the app ran on past a minute): both readers read its rows once in
// order and refuse it at once, naming the file and the line; a whole text grid is read as before.
TEST(RastersOnTheDem, ATextGridCutShortIsRefusedAtOnceAndAWholeOneIsLaidOnTheDem) {
    DemReadOptions quiet;
    quiet.quiet = true;
    const Heightfield volcano = readDem(dataFile("volcano_maungawhau_10m.asc"), quiet);
    TempDir tmp;
    auto textGrid = [&](const std::string& name, int rowsWritten, const char* value) {
        const std::string path = tmp.file(name);
        std::ofstream f(path);
        f << "ncols 400\nnrows 3000\nxllcorner 0\nyllcorner 0\ncellsize 2\n";
        for (int r = 0; r < rowsWritten; ++r) {
            for (int c = 0; c < 400; ++c) f << (c ? " " : "") << value;
            f << "\n";
        }
        return path;
    };
    const std::string cut = textGrid("cut.asc", 2, "0.03");
    expectInputError([&] { gisfluid::io::readManningOnto(cut, volcano); }, {cut, "roughness raster", "line 2"});
    expectInputError([&] { gisfluid::io::readImageryOnto(cut, volcano); }, {cut, "imagery raster", "line 2"});
    const std::string whole = textGrid("whole.asc", 3000, "0.03");
    const gisfluid::io::ManningOnGrid m = gisfluid::io::readManningOnto(whole, volcano);
    // 800 x 6000 m from the origin: every node of the volcano's 870 x 610 m but its last columns
    EXPECT_EQ(m.covered, std::size_t(volcano.rows()) * std::size_t(80));
    EXPECT_FLOAT_EQ(float(m.maxN), 0.03f);
    const gisfluid::io::ImageryOnGrid im = gisfluid::io::readImageryOnto(whole, volcano);
    EXPECT_GT(im.width, 0);
}

// ---- terrain.imagery: an image draped on the DEM ----

namespace {

/// An RGB byte GeoTIFF in geographic WGS84 over the UTM Jacksboro DEM (another CRS): green,
/// with a red square lon -84.30 .. -84.20, lat 36.55 .. 36.65 (pixels of 0.001 degree).
void writeRedSquareLonLat(const std::string& path, double lon0 = -84.45, int bands = 3) {
    GDALAllRegister();
    const int cols = 420, rows = 340;
    GDALDatasetH ds = GDALCreate(GDALGetDriverByName("GTiff"), path.c_str(), cols, rows, bands, GDT_Byte, nullptr);
    ASSERT_NE(ds, nullptr);
    double gt[6] = {lon0, 0.001, 0, 36.77, 0, -0.001};
    ASSERT_EQ(GDALSetGeoTransform(ds, gt), CE_None);
    ASSERT_EQ(GDALSetProjection(ds, epsgWkt(4326).c_str()), CE_None);
    const unsigned char red[3] = {255, 0, 0}, green[3] = {40, 160, 60};
    for (int b = 0; b < bands; ++b) {
        std::vector<unsigned char> v(std::size_t(cols) * rows);
        for (int r = 0; r < rows; ++r)
            for (int c = 0; c < cols; ++c) {
                const double lon = lon0 + (c + 0.5) * 0.001, lat = 36.77 - (r + 0.5) * 0.001;
                const bool in = lon > -84.30 && lon < -84.20 && lat > 36.55 && lat < 36.65;
                const unsigned char* colour = in ? red : green;
                v[std::size_t(r) * cols + c] = colour[b % 3];
            }
        ASSERT_EQ(GDALRasterIO(GDALGetRasterBand(ds, b + 1), GF_Write, 0, 0, cols, rows, v.data(), cols, rows,
                               GDT_Byte, 0, 0),
                  CE_None);
    }
    GDALClose(ds);
}

}  // namespace

TEST(ImageryRaster, DrapesAGeographicImageOnTheUtmDemWhereItBelongs) {
    TempDir dir;
    const std::string path = dir.file("red_square_ll.tif");
    writeRedSquareLonLat(path);
    const Heightfield dem = readDem(dataFile("jacksboro_utm16n_90m.tif"));
    const gisfluid::io::ImageryOnGrid im = gisfluid::io::readImageryOnto(path, dem);
    ASSERT_GE(im.width, dem.cols());
    ASSERT_GE(im.height, dem.rows());
    ASSERT_EQ(im.rgba.size(), std::size_t(im.width) * im.height * 4);
    EXPECT_FALSE(im.downsampled);
    // The texel under each node (the texture coordinates TerrainNode gives it), against the
    // node's UTM position taken to lon/lat with OGR here, independently of the warper: red
    // inside the square, green outside, leaving out 3 pixels (0.003 degree) around its edge.
    const UtmToLonLat toLl;
    ASSERT_TRUE(toLl.ok());
    int red = 0, green = 0;
    for (int r = 0; r < dem.rows(); r += 3)
        for (int c = 0; c < dem.cols(); c += 3) {
            double x = dem.frame.mapX(c * dem.dx()), y = dem.frame.mapY(r * dem.dz()), z = 0;
            ASSERT_TRUE(toLl(x, y, z));
            const double m = 0.003;
            const bool in = x > -84.30 + m && x < -84.20 - m && y > 36.55 + m && y < 36.65 - m;
            const bool out = x < -84.30 - m || x > -84.20 + m || y < 36.55 - m || y > 36.65 + m;
            if (!in && !out) continue;
            const int px = int((c + 0.5) / dem.cols() * im.width), py = int((r + 0.5) / dem.rows() * im.height);
            const std::uint8_t* t = &im.rgba[(std::size_t(py) * im.width + px) * 4];
            EXPECT_EQ(t[3], 255) << c << "," << r;
            if (in) {
                EXPECT_TRUE(t[0] > 240 && t[1] < 15 && t[2] < 15) << c << "," << r << ": " << int(t[0]) << " " << int(t[1]);
                ++red;
            } else {
                EXPECT_TRUE(t[0] < 55 && t[1] > 145) << c << "," << r << ": " << int(t[0]) << " " << int(t[1]);
                ++green;
            }
        }
    EXPECT_GT(red, 500);
    EXPECT_GT(green, 5000);
    // a single band is grey, and a texture limit below the image's size downsamples it (noted)
    const gisfluid::io::ImageryOnGrid small = gisfluid::io::readImageryOnto(path, dem, 200);
    EXPECT_TRUE(small.downsampled);
    EXPECT_LE(std::max(small.width, small.height), 200);
    EXPECT_NE(small.note.find("downsampled"), std::string::npos) << small.note;
}

TEST(ImageryRaster, RefusesWhatCannotBeAnImageNamingTheFile) {
    TempDir dir;
    const Heightfield dem = readDem(dataFile("jacksboro_utm16n_90m.tif"));
    using gisfluid::io::readImageryOnto;
    const std::string missing = dir.file("no_such_image.tif");
    expectInputError([&] { readImageryOnto(missing, dem); }, {missing, "imagery raster", "no such file"});
    const std::string text = fixture("not_a_raster.txt");
    expectInputError([&] { readImageryOnto(text, dem); }, {text, "imagery raster"});
    const std::string noGeoref = fixture("no_georef.tif");
    expectInputError([&] { readImageryOnto(noGeoref, dem); }, {noGeoref, "georeference"});
    const std::string two = dir.file("two_bands.tif");
    writeRedSquareLonLat(two, -84.45, 2);
    expectInputError([&] { readImageryOnto(two, dem); }, {two, "2 bands", "1 (grey), 3 (RGB) or 4 (RGBA)"});
    const std::string far = dir.file("far.tif");
    writeRedSquareLonLat(far, 120.0);
    expectInputError([&] { readImageryOnto(far, dem); }, {far, "does not overlap the DEM"});
    const std::string fifo = dir.file("image.fifo");
    ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
    expectInputError([&] { readImageryOnto(fifo, dem); }, {fifo, "FIFO"});
    gisfluid::SyntheticTerrain st;
    const Heightfield synthetic = gisfluid::makeSyntheticTerrain(st);
    const std::string good = dir.file("ok.tif");
    writeRedSquareLonLat(good);
    expectInputError([&] { readImageryOnto(good, synthetic); }, {good, "synthetic"});
}
