#pragma once
/// @file GdalSupport.h
/// What every GDAL user in gisfluid_io needs (private to the library): driver registration
/// once per process, and a guard that silences GDAL's own error printing so that its last
/// message can go into ours (one clear message per bad input, nothing else on stderr).
#include <cpl_error.h>
#include <gdal.h>

#include <mutex>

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

}  // namespace gisfluid::io::detail
