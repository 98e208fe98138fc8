/// @file GdalSupport.cpp
/// The GDAL helpers gisfluid_io's readers and writers share (GdalSupport.h).
#include "GdalSupport.h"
#include "gisfluid/io/FileGuard.h"
#include "gisfluid/io/OutputFile.h"

#include <cpl_string.h>
#include <cpl_vsi.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <vector>

#include "gisfluid/core/Error.h"

namespace gisfluid::io::detail {

std::string gdalMessage(const char* fallback) {
    const char* msg = CPLGetLastErrorMsg();
    std::string s = (msg && *msg) ? std::string(msg) : std::string(fallback);
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
    // SQLite-based drivers (GeoPackage) quote the whole statement that failed, kilobytes of SQL
    // for a new file's schema, before the reason: keep the reason.
    const std::string sqlite = "sqlite3_exec(";
    const std::size_t failed = s.rfind(") failed: ");
    if (s.compare(0, sqlite.size(), sqlite) == 0 && failed != std::string::npos)
        return "SQLite: " + s.substr(failed + 10);
    // any other message over a few lines: its start and its end, where the reason is
    constexpr std::size_t kLongest = 300;
    if (s.size() > kLongest) s = s.substr(0, 120) + " ... " + s.substr(s.size() - 160);
    return s;
}

std::string formatNumber(double v, int digits) {
    char text[64];
    std::snprintf(text, sizeof text, "%.*g", digits, v);
    return text;
}

DatasetPtr openRasterForDem(const std::string& path, const std::string& noun, const Heightfield& dem) {
    const double* gt = dem.frame.geoTransform;
    if (gt[1] == 0.0 || gt[5] == 0.0)
        throw InputError(noun + " " + quoted(path) + " needs a DEM with a georeference to lie on (terrain.dem), "
                         "not a synthetic terrain");
    DatasetPtr ds = openRaster(path, noun);
    if (readsRowsInOrder(*ds))
        for (int b = 1; b <= ds->GetRasterCount(); ++b)
            readRowsInOrder(*ds->GetRasterBand(b), ds->GetRasterYSize(), noun, path, "");
    return ds;
}

void closeAndCommit(GDALDataset* ds, bool ok, const std::string& partial, const std::string& path,
                    const std::function<void(const std::string&)>& fail,
                    const std::function<std::string()>& verify) {
    if (ok) {
        CPLErrorReset();
        ds->FlushCache(false);
        ok = CPLGetLastErrorType() != CE_Failure && CPLGetLastErrorType() != CE_Fatal;
    }
    const std::string msg = ok ? std::string() : gdalMessage("write error");
    CPLErrorReset();
    GDALClose(GDALDataset::ToHandle(ds));
    if (!ok) fail(msg);
    if (CPLGetLastErrorType() == CE_Failure || CPLGetLastErrorType() == CE_Fatal)
        fail(gdalMessage("write error on close; the disk may be full"));
    if (verify) {
        const std::string why = verify();
        if (!why.empty()) fail(why);
    }
    commitPartialFile(partial, path);
}

bool readsRowsInOrder(GDALDataset& ds) {
    const GDALDriver* driver = ds.GetDriver();
    const char* name = driver ? driver->GetDescription() : "";
    return std::strcmp(name, "AAIGrid") == 0 || std::strcmp(name, "GRASSASCIIGrid") == 0;
}

void readDone(GDALRasterBand& band, CPLErr err, int firstRow, int count, const std::string& noun,
              const std::string& path, const char* where) {
    if (err != CE_None || CPLGetLastErrorType() == CE_Failure || CPLGetLastErrorType() == CE_Fatal)
        throw InputError("cannot read " + noun + " " + quoted(path) + " (rows " + std::to_string(firstRow) + ".." +
                         std::to_string(firstRow + count - 1) + where + "): " +
                         gdalMessage("read error; the file may be truncated or corrupt"));
    band.FlushCache(false);
}

void readRowsInOrder(GDALRasterBand& band, int rows, const std::string& noun, const std::string& path,
                     const char* where) {
    std::vector<float> column(std::size_t(std::clamp(rows, 1, 4096)));
    for (int y0 = 0; y0 < rows; y0 += int(column.size())) {
        const int n = std::min(int(column.size()), rows - y0);
        CPLErrorReset();
        readDone(band, band.RasterIO(GF_Read, 0, y0, 1, n, column.data(), 1, n, GDT_Float32, 0, 0, nullptr), y0, n,
                 noun, path, where);
    }
}

DatasetPtr openRaster(const std::string& path, const std::string& noun) {
    const std::string q = quoted(path);
    checkInputFile(noun, path);  // a FIFO or a device would block or read forever
    DatasetPtr ds(GDALDataset::FromHandle(
        GDALOpenEx(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, nullptr, nullptr, nullptr)));
    if (!ds) {
        VSIStatBufL st;
        if (VSIStatExL(path.c_str(), &st, VSI_STAT_EXISTS_FLAG) != 0)
            throw InputError("cannot open " + noun + " " + q + ": no such file");
        if (VSIStatL(path.c_str(), &st) == 0) {
            if (VSI_ISDIR(st.st_mode))
                throw InputError("cannot read " + noun + " " + q + ": it is a directory, not a raster file");
            if (VSI_ISREG(st.st_mode) && st.st_size == 0)
                throw InputError("cannot read " + noun + " " + q + ": the file is empty");
        }
        throw InputError("cannot read " + noun + " " + q + ": " +
                         gdalMessage("not a raster in any format GDAL knows"));
    }
    if (ds->GetRasterCount() < 1) {
        std::string msg = "cannot read " + noun + " " + q + ": it holds no raster band";
        if (char** sub = ds->GetMetadata("SUBDATASETS"); sub && CSLCount(sub) > 0) {
            const char* first = CSLFetchNameValue(sub, "SUBDATASET_1_NAME");
            msg += " (it is a container of subdatasets; open one of them";
            if (first) msg += std::string(", e.g. '") + first + "'";
            msg += ")";
        }
        throw InputError(msg);
    }
    return ds;
}

}  // namespace gisfluid::io::detail
