#include "gisfluid/io/OutputFile.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "gisfluid/core/Error.h"
#include "gisfluid/io/FileGuard.h"

namespace gisfluid::io {

void commitPartialFile(const std::string& partial, const std::string& path) {
    struct stat st;
    if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
        ::unlink(partial.c_str());
        throw InputError(path + ": is not a regular file; not replaced");
    }
    if (std::rename(partial.c_str(), path.c_str()) != 0) {
        const int e = errno;
        ::unlink(partial.c_str());
        throw InputError(path + ": cannot write (" + std::strerror(e) + ")");
    }
}

void writeFileAtomically(const std::string& path, const std::string& contents) {
    const std::string partial = preparePartialPath(path);
    PartialFileRegistration registered(partial);  // a second Ctrl-C removes it
    // O_EXCL | O_NOFOLLOW: a new file of our own, never one reached through a link
    const int fd = ::open(partial.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd < 0) {
        const int e = errno;
        throw InputError(path + ": cannot write (" + std::strerror(e) + ")");
    }
    std::size_t done = 0;
    int err = 0;
    while (done < contents.size()) {
        const ssize_t n = ::write(fd, contents.data() + done, contents.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            err = n < 0 ? errno : ENOSPC;
            break;
        }
        done += std::size_t(n);
    }
    if (::close(fd) != 0 && err == 0) err = errno;
    if (err != 0) {
        ::unlink(partial.c_str());
        throw InputError(path + ": write failed (" + std::strerror(err) + ")");
    }
    commitPartialFile(partial, path);
}

}  // namespace gisfluid::io
