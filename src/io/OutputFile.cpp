#include "gisfluid/io/OutputFile.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include <unistd.h>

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

void checkOutputPath(const std::string& path) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (path.empty()) throw InputError("an output path is empty");
    const fs::path p(path);
    if (fs::is_directory(p, ec)) throw InputError(path + ": is a folder, not a file name");
    const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
    if (!fs::exists(dir, ec)) throw InputError(path + ": cannot write (folder " + dir.string() + " does not exist)");
    if (!fs::is_directory(dir, ec)) throw InputError(path + ": cannot write (" + dir.string() + " is not a folder)");
    if (::access(dir.c_str(), W_OK) != 0)
        throw InputError(path + ": cannot write (folder " + dir.string() + " is not writable)");
}

}  // namespace gisfluid::io
