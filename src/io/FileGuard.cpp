/// @file FileGuard.cpp
/// Inputs refused when they are not files, outputs that never touch an input (see FileGuard.h).
#include "gisfluid/io/FileGuard.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

#include "gisfluid/core/Error.h"
#include "gisfluid/io/MeshExport.h"

namespace gisfluid::io {

namespace fs = std::filesystem;

namespace {

/// What a path that is not a regular file is, in words.
const char* kindOf(mode_t mode) {
    if (S_ISDIR(mode)) return "a folder";
    if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
    if (S_ISCHR(mode)) return "a character device";
    if (S_ISBLK(mode)) return "a block device";
    if (S_ISSOCK(mode)) return "a socket";
    return "not a regular file";
}

/// A file as the file system knows it: the real path of its folder joined with its name (every
/// symbolic link on the way resolved), and its device and inode where it exists, so that an
/// alias (dir/../dir/a.tif), a symbolic link and a hard link all compare equal.
struct Identity {
    std::string canonical;
    bool exists = false;
    dev_t dev = 0;
    ino_t ino = 0;
};

Identity identify(const std::string& path) {
    Identity id;
    std::error_code ec;
    const fs::path abs = fs::absolute(path, ec);
    fs::path c = fs::weakly_canonical(abs, ec);
    if (ec) c = abs.lexically_normal();
    id.canonical = c.string();
    struct stat st;
    if (::stat(path.c_str(), &st) == 0) {
        id.exists = true;
        id.dev = st.st_dev;
        id.ino = st.st_ino;
    }
    return id;
}

bool sameFile(const Identity& a, const Identity& b) {
    if (a.exists && b.exists && a.dev == b.dev && a.ino == b.ino) return true;
    return a.canonical == b.canonical;
}

/// True when @p name is "<stem>_<six or more digits><ext>": one of the numbered names that an
/// `--every` output "<stem><ext>" writes (numberedPath()).
bool isNumberedName(const std::string& name, const std::string& stem, const std::string& ext) {
    if (name.size() < stem.size() + 1 + 6 + ext.size()) return false;
    if (name.compare(0, stem.size(), stem) != 0 || name[stem.size()] != '_') return false;
    if (name.compare(name.size() - ext.size(), ext.size(), ext) != 0) return false;
    const std::size_t a = stem.size() + 1, b = name.size() - ext.size();
    return b - a >= 6 && std::all_of(name.begin() + long(a), name.begin() + long(b),
                                     [](char ch) { return ch >= '0' && ch <= '9'; });
}

std::string folderOf(const std::string& path) {
    const fs::path p(path);
    return p.has_parent_path() ? p.parent_path().string() : std::string(".");
}

// ---- the .partial registry (read by a signal handler) ------------------------------------------

constexpr int kPartialSlots = 64;
constexpr std::size_t kPartialPathMax = 4096;
char g_partialPaths[kPartialSlots][kPartialPathMax];
// 0 free, 1 being filled, 2 holds a path the handler may unlink
std::atomic<int> g_partialState[kPartialSlots];

}  // namespace

std::string formatBytes(std::size_t bytes) {
    char text[48];
    if (bytes >= (std::size_t(1) << 20) && bytes % (std::size_t(1) << 20) == 0)
        std::snprintf(text, sizeof text, "%zu MiB", bytes >> 20);
    else if (bytes >= 1024 && bytes % 1024 == 0)
        std::snprintf(text, sizeof text, "%zu KiB", bytes >> 10);
    else
        std::snprintf(text, sizeof text, "%zu bytes", bytes);
    return text;
}

void checkInputFile(const std::string& what, const std::string& path) {
    struct stat st;
    if (::stat(path.c_str(), &st) != 0) return;  // missing: the reader says so in its own words
    if (!S_ISREG(st.st_mode))
        throw InputError(path + ": the " + what + " is " + kindOf(st.st_mode) +
                         ", not a regular file (refused before opening it)");
}

std::string readTextInput(const std::string& what, const std::string& path, std::size_t maxBytes) {
    checkInputFile(what, path);
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        const int e = errno;
        throw InputError(path + ": cannot open " + what + " file (" + std::strerror(e) + ")");
    }
    struct stat st;
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        ::close(fd);
        throw InputError(path + ": the " + what + " is not a regular file (refused)");
    }
    if (std::size_t(st.st_size) > maxBytes) {
        ::close(fd);
        throw InputError(path + ": the " + what + " file is " + formatBytes(std::size_t(st.st_size)) +
                         ", more than the " + formatBytes(maxBytes) + " it may have");
    }
    std::string text;
    text.resize(std::size_t(st.st_size));
    std::size_t got = 0;
    while (got < text.size()) {
        const ssize_t n = ::read(fd, &text[got], text.size() - got);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) {
            const int e = errno;
            ::close(fd);
            throw InputError(path + ": cannot read " + what + " file (" + std::strerror(e) + ")");
        }
        if (n == 0) break;  // shrank while read: take what is there
        got += std::size_t(n);
    }
    ::close(fd);
    text.resize(got);
    return text;
}

void RunFiles::addInput(const std::string& what, const std::string& path) {
    if (!path.empty()) m_inputs.push_back({what, path});
}

void RunFiles::addOutput(const std::string& option, const std::string& path, std::vector<std::string> extensions,
                         long every) {
    m_outputs.push_back({option, path, std::move(extensions), every});
}

void RunFiles::addOutputFolder(const std::string& option, const std::string& dir, const std::string& stem,
                               const std::string& ext) {
    m_folders.push_back({option, dir, stem, ext});
}

namespace {
/// Throws unless a file can be created in @p dir (a probe with a name of its own: it holds for
/// root and for read-only mounts too, and replaces nothing).
void probeWritable(const std::string& named, const std::string& dir) {
    static std::atomic<int> probes{0};
    const std::string probe = dir + "/.gisfluid-probe-" + std::to_string(::getpid()) + "-" +
                              std::to_string(probes.fetch_add(1));
    const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0600);
    if (fd < 0) {
        const int e = errno;
        throw InputError(named + ": cannot write in the folder '" + dir + "' (" + std::strerror(e) + ")");
    }
    ::close(fd);
    ::unlink(probe.c_str());
}
}  // namespace

void RunFiles::check() const {
    std::vector<Identity> inputIds;
    for (const Input& in : m_inputs) inputIds.push_back(identify(in.path));
    std::vector<Identity> outputIds;
    for (const Output& o : m_outputs) {
        const std::string named = o.option + " " + o.path;
        if (o.path.empty()) throw InputError(o.option + ": empty file name");
        if (o.path.back() == '/') throw InputError(named + ": not a file name (it ends in '/')");
        if (!o.extensions.empty()) {
            const std::string ext = extensionOf(o.path);
            if (std::find(o.extensions.begin(), o.extensions.end(), ext) == o.extensions.end()) {
                std::string list;
                for (const std::string& e : o.extensions) list += (list.empty() ? "" : ", ") + e;
                throw InputError(named + ": the file name must end in " + list);
            }
        }
        struct stat st;
        if (::stat(o.path.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
            throw InputError(named + ": is " + std::string(kindOf(st.st_mode)) +
                             "; gisfluid writes only regular files and never replaces anything else");
        const std::string partial = o.path + ".partial";
        if (::lstat(partial.c_str(), &st) == 0 && !S_ISREG(st.st_mode) && !S_ISLNK(st.st_mode))
            throw InputError(named + ": " + partial + " (the name it is written under first) is " +
                             kindOf(st.st_mode));
        const std::string dir = folderOf(o.path);
        if (::stat(dir.c_str(), &st) != 0)
            throw InputError(named + ": the folder '" + dir + "' does not exist");
        if (!S_ISDIR(st.st_mode)) throw InputError(named + ": '" + dir + "' is not a folder");
        probeWritable(named, dir);
        outputIds.push_back(identify(o.path));
    }

    for (std::size_t i = 0; i < m_outputs.size(); ++i) {
        const Output& o = m_outputs[i];
        const Identity& id = outputIds[i];
        for (std::size_t k = 0; k < m_inputs.size(); ++k)
            if (sameFile(id, inputIds[k]))
                throw InputError(o.option + " " + o.path + ": is the input " + m_inputs[k].what + " (" +
                                 m_inputs[k].path + "); an output never replaces an input");
        for (std::size_t j = 0; j < i; ++j)
            if (sameFile(id, outputIds[j]))
                throw InputError(o.option + " " + o.path + " and " + m_outputs[j].option + " " +
                                 m_outputs[j].path + " are the same file");
    }
    // The numbered names an --every output writes, against every other file of the run.
    for (std::size_t i = 0; i < m_outputs.size(); ++i) {
        const Output& o = m_outputs[i];
        if (o.every <= 0) continue;
        const std::string ext = o.path.substr(o.path.size() - extensionOf(o.path).size());
        const std::string& c = outputIds[i].canonical;
        const std::string stem = c.substr(0, c.size() - ext.size());
        auto clash = [&](const Identity& other) {
            return isNumberedName(other.canonical, stem, ext);
        };
        const std::string numbered = o.option + " " + o.path + " --every " + std::to_string(o.every) + " (" +
                                     numberedPath(o.path, o.every) + ", ...)";
        for (std::size_t k = 0; k < m_inputs.size(); ++k)
            if (clash(inputIds[k]))
                throw InputError(numbered + ": a numbered name is the input " + m_inputs[k].what + " (" +
                                 m_inputs[k].path + ")");
        for (std::size_t j = 0; j < m_outputs.size(); ++j)
            if (j != i && clash(outputIds[j]))
                throw InputError(numbered + ": a numbered name is the same file as " + m_outputs[j].option + " " +
                                 m_outputs[j].path);
    }
    // Folders of numbered frames: a folder (or creatable), holding no input, its names no output's.
    for (const Folder& f : m_folders) {
        const std::string named = f.option + " " + f.dir;
        if (f.dir.empty()) throw InputError(f.option + ": empty folder name");
        std::string trimmed = f.dir;  // "dir/" and "dir" are one folder
        while (trimmed.size() > 1 && trimmed.back() == '/') trimmed.pop_back();
        struct stat st;
        if (::stat(f.dir.c_str(), &st) == 0) {
            if (!S_ISDIR(st.st_mode))
                throw InputError(named + ": is " + std::string(S_ISREG(st.st_mode) ? "a file" : kindOf(st.st_mode)) +
                                 ", not a folder");
            probeWritable(named, f.dir);
        } else {
            const std::string parent = folderOf(trimmed);
            if (::stat(parent.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
                throw InputError(named + ": cannot be created: '" + parent + "' is not a folder");
            probeWritable(named, parent);
        }
        std::string d = identify(trimmed).canonical;
        while (d.size() > 1 && d.back() == '/') d.pop_back();
        for (std::size_t k = 0; k < m_inputs.size(); ++k) {
            const std::string& c = inputIds[k].canonical;
            if (c == d || folderOf(c) == d)
                throw InputError(named + ": holds the input " + m_inputs[k].what + " (" + m_inputs[k].path +
                                 "); the frames go to a folder of their own");
        }
        for (std::size_t j = 0; j < m_outputs.size(); ++j) {
            const std::string& c = outputIds[j].canonical;
            if (c == d || (folderOf(c) == d && isNumberedName(fs::path(c).filename().string(), f.stem, f.ext)))
                throw InputError(named + ": " + m_outputs[j].option + " " + m_outputs[j].path +
                                 " is one of its frames' names");
        }
    }
}

PartialFileRegistration::PartialFileRegistration(const std::string& path) {
    if (path.size() >= kPartialPathMax) return;  // not removable by a second Ctrl-C; still written whole
    for (int i = 0; i < kPartialSlots; ++i) {
        int expected = 0;
        if (g_partialState[i].compare_exchange_strong(expected, 1)) {
            std::memcpy(g_partialPaths[i], path.c_str(), path.size() + 1);
            g_partialState[i].store(2);
            m_slot = i;
            return;
        }
    }
}

PartialFileRegistration::~PartialFileRegistration() {
    if (m_slot >= 0) g_partialState[m_slot].store(0);
}

void removePartialFilesNow() {
    for (int i = 0; i < kPartialSlots; ++i)
        if (g_partialState[i].load() == 2) ::unlink(g_partialPaths[i]);
}

std::string preparePartialPath(const std::string& path) {
    const std::string partial = path + ".partial";
    struct stat st;
    if (::lstat(partial.c_str(), &st) == 0) {
        if (!S_ISREG(st.st_mode) && !S_ISLNK(st.st_mode))
            throw InputError(path + ": cannot write: " + partial + " is " + kindOf(st.st_mode));
        ::unlink(partial.c_str());  // a stale one of ours, or a link: never written through
    }
    return partial;
}

}  // namespace gisfluid::io
