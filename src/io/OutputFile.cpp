#include "gisfluid/io/OutputFile.h"

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "gisfluid/core/Error.h"

namespace gisfluid::io {

void writeFileAtomically(const std::string& path, const std::string& contents) {
    const std::string partial = path + ".partial";
    std::FILE* f = std::fopen(partial.c_str(), "wb");
    if (!f) throw InputError(path + ": cannot write (" + std::strerror(errno) + ")");
    const bool wrote = std::fwrite(contents.data(), 1, contents.size(), f) == contents.size();
    const int err = errno;
    const bool closed = std::fclose(f) == 0;
    if (!wrote || !closed) {
        std::remove(partial.c_str());
        throw InputError(path + ": write failed (" + std::strerror(wrote ? errno : err) + ")");
    }
    if (std::rename(partial.c_str(), path.c_str()) != 0) {
        const int e = errno;
        std::remove(partial.c_str());
        throw InputError(path + ": cannot write (" + std::strerror(e) + ")");
    }
}

}  // namespace gisfluid::io
