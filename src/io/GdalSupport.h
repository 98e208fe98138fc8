#pragma once
/// @file GdalSupport.h
/// What every GDAL user in gisfluid_io needs (private to the library): driver registration
/// once per process, and a guard that silences GDAL's own error printing so that its last
/// message can go into ours (one clear message per bad input, nothing else on stderr).
#include <cpl_error.h>
#include <gdal.h>
#include <gdal_priv.h>

#include <functional>
#include <memory>
#include <mutex>
#include <string>

#include "gisfluid/core/Heightfield.h"

namespace gisfluid::io::detail {

inline void registerGdalOnce() {
    static std::once_flag once;
    std::call_once(once, [] { GDALAllRegister(); });
}

/// Silences GDAL's error printing for the guard's lifetime (per thread); the last error message
/// stays available through CPLGetLastErrorMsg().
class QuietGdalErrors {
public:
    QuietGdalErrors() {
        CPLPushErrorHandler(CPLQuietErrorHandler);
        CPLErrorReset();
    }
    ~QuietGdalErrors() { CPLPopErrorHandler(); }
    QuietGdalErrors(const QuietGdalErrors&) = delete;
    QuietGdalErrors& operator=(const QuietGdalErrors&) = delete;
};

struct DatasetCloser {
    void operator()(GDALDataset* ds) const {
        if (ds) GDALClose(GDALDataset::ToHandle(ds));
    }
};
using DatasetPtr = std::unique_ptr<GDALDataset, DatasetCloser>;

inline std::string quoted(const std::string& path) { return "'" + path + "'"; }

/// GDAL's last error message, or @p fallback when GDAL said nothing.
std::string gdalMessage(const char* fallback);

/// A number for a message, to `digits` significant digits (%g style).
std::string formatNumber(double v, int digits);

/// Opens a raster for reading. Throws InputError naming it as `noun` (e.g. "DEM") for a
/// missing file, a directory, an empty file, a file GDAL cannot read as a raster, and one
/// with no raster band (a container of subdatasets: naming the first). Call it under
/// QuietGdalErrors.
DatasetPtr openRaster(const std::string& path, const std::string& noun);

/// openRaster() for a raster to be laid on `dem` (a roughness map, an image): first refuses a
/// DEM without a geotransform (a synthetic terrain), naming the file; a text grid's rows are
/// then read once in order (readRowsInOrder), so a file cut short is refused at once, before
/// GDAL's warper reads it. Call it under QuietGdalErrors.
DatasetPtr openRasterForDem(const std::string& path, const std::string& noun, const Heightfield& dem);

/// The end of a write to `partial` (OutputFile.h's preparePartialPath): flushes and closes `ds`,
/// then renames `partial` over `path`. A write that already failed (`ok` false), a flush or a
/// close that GDAL reports failing (a full disk shows there) calls `fail` with the reason, GDAL's
/// message where it gave one; `fail` removes the partial and throws. `verify`, where given, reads
/// the closed partial back and returns why it is not whole ("" when it is): a driver that writes
/// through a stream without checking it (GDAL 3.6's GeoJSON) reports no error on a full disk and
/// leaves a file cut short, or empty.
void closeAndCommit(GDALDataset* ds, bool ok, const std::string& partial, const std::string& path,
                    const std::function<void(const std::string&)>& fail,
                    const std::function<std::string()>& verify = {});

/// A raster whose driver reads its rows only in order (a text grid: Esri ASCII, GRASS ASCII,
/// which finds row k by reading rows 0 .. k-1).
bool readsRowsInOrder(GDALDataset& ds);

/// Reads rows 0 .. rows-1 of `band` in order, one column wide, so that a later read of any
/// window finds its rows' starts, and drops the blocks read. Why: such a driver finds a row by
/// reading every row before it inside the first block read of a window; where the file is cut
/// short before the window, each missing row retries all the rows before it, which is
/// exponential (a 10000-row grid cut after two rows ran for minutes: tests/fuzz/fuzz_dem.cpp,
/// fuzz_raster.cpp). Read in order, a file cut short fails at its first missing row, at once.
/// Throws InputError "cannot read NOUN 'path' (rows a..b WHERE): GDAL's message".
void readRowsInOrder(GDALRasterBand& band, int rows, const std::string& noun, const std::string& path,
                     const char* where);

/// The end of a read of rows firstRow .. firstRow + count - 1: a failure GDAL returned or only
/// reported throws InputError "cannot read NOUN 'path' (rows a..b WHERE): ..."; then the band's
/// blocks are dropped, so the cache never holds the raster.
void readDone(GDALRasterBand& band, CPLErr err, int firstRow, int count, const std::string& noun,
              const std::string& path, const char* where);

}  // namespace gisfluid::io::detail
