#include "gisfluid/viewer/FrameRecorder.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <sstream>

#include "gisfluid/core/Error.h"
#include "gisfluid/io/FileGuard.h"
#include "gisfluid/viewer/PngWriter.h"

extern char** environ;

namespace gisfluid::viewer {

namespace fs = std::filesystem;

std::string findOnPath(const std::string& exe) {
    const char* path = std::getenv("PATH");
    if (!path) return "";
    std::stringstream ss(path);
    std::string dir;
    while (std::getline(ss, dir, ':')) {
        if (dir.empty()) dir = ".";
        const std::string p = dir + "/" + exe;
        struct stat st;
        if (::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(p.c_str(), X_OK) == 0) return p;
    }
    return "";
}

void requireFfmpeg(const std::string& option) {
    if (findOnPath("ffmpeg").empty())
        throw InputError(option + ": ffmpeg is not installed (not found on PATH); install the Debian package "
                                  "ffmpeg (scripts/deps.sh does), or record PNG frames with --record DIR");
}

namespace {
/// libx264 where this ffmpeg has it (H.264 plays everywhere), else its own MPEG-4 part 2.
std::string pickCodec(const std::string& ffmpeg) {
    const std::string cmd = "'" + ffmpeg + "' -hide_banner -encoders 2>/dev/null";
    std::unique_ptr<FILE, int (*)(FILE*)> p(::popen(cmd.c_str(), "r"), ::pclose);
    if (!p) return "mpeg4";
    char line[512];
    while (std::fgets(line, sizeof line, p.get()))
        if (std::strstr(line, " libx264 ")) return "libx264";
    return "mpeg4";
}
}  // namespace

struct FrameRecorder::Registration {
    explicit Registration(const std::string& path) : reg(path) {}
    io::PartialFileRegistration reg;
};

FrameRecorder::FrameRecorder(const std::string& dir, const std::string& video, int width, int height, double fps)
    : m_width(width), m_height(height) {
    if (!dir.empty()) {
        std::error_code ec;
        fs::create_directories(dir, ec);
        if (ec || !fs::is_directory(dir))
            throw InputError("--record " + dir + ": cannot create the folder (" + ec.message() + ")");
        m_dir = fs::absolute(dir).lexically_normal().string();
        if (m_dir.size() > 1 && m_dir.back() == '/') m_dir.pop_back();
    }
    if (!video.empty()) {
        const std::string ffmpeg = findOnPath("ffmpeg");
        if (ffmpeg.empty()) requireFfmpeg("--video " + video);
        m_video = video;
        m_codec = pickCodec(ffmpeg);
        m_partial = io::preparePartialPath(video);
        m_registration = new Registration(m_partial);
        int fds[2];
        if (::pipe(fds) != 0) throw InputError("--video " + video + ": cannot make a pipe to ffmpeg");
        ::fcntl(fds[1], F_SETFD, FD_CLOEXEC);
        // a pipe whose reader has gone must be an error to report, not a SIGPIPE that kills the run
        std::signal(SIGPIPE, SIG_IGN);
        char size[32], rate[32];
        std::snprintf(size, sizeof size, "%dx%d", width, height);
        std::snprintf(rate, sizeof rate, "%.6g", fps > 0 ? fps : 30.0);
        // yuv420p (what players read) needs even sizes: pad by one pixel where odd
        std::vector<std::string> args = {ffmpeg, "-hide_banner", "-loglevel", "error", "-nostdin", "-y",
                                         "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", size, "-r", rate, "-i", "-",
                                         "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", m_codec,
                                         "-pix_fmt", "yuv420p"};
        if (m_codec == "mpeg4") args.insert(args.end(), {"-q:v", "3"});
        args.insert(args.end(), {"-f", "mp4", m_partial});
        std::vector<char*> argv;
        for (std::string& a : args) argv.push_back(a.data());
        argv.push_back(nullptr);
        posix_spawn_file_actions_t fa;
        posix_spawn_file_actions_init(&fa);
        posix_spawn_file_actions_adddup2(&fa, fds[0], 0);
        posix_spawn_file_actions_addclose(&fa, fds[0]);
        posix_spawnattr_t attr;
        posix_spawnattr_init(&attr);
        // its own process group: Ctrl-C stops gisfluid, which then ends the video itself
        posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP | POSIX_SPAWN_SETSIGDEF);
        posix_spawnattr_setpgroup(&attr, 0);
        sigset_t def;
        sigemptyset(&def);
        sigaddset(&def, SIGPIPE);
        posix_spawnattr_setsigdefault(&attr, &def);
        const int rc = posix_spawn(&m_pid, ffmpeg.c_str(), &fa, &attr, argv.data(), environ);
        posix_spawn_file_actions_destroy(&fa);
        posix_spawnattr_destroy(&attr);
        ::close(fds[0]);
        if (rc != 0) {
            ::close(fds[1]);
            m_pid = -1;
            abortVideo();
            throw InputError("--video " + video + ": cannot start " + ffmpeg + " (" + std::strerror(rc) + ")");
        }
        m_pipe = fds[1];
    }
}

FrameRecorder::~FrameRecorder() {
    if (m_pipe >= 0 || m_pid > 0) abortVideo();  // unfinished: no half-written video
    delete m_registration;
}

void FrameRecorder::abortVideo() {
    if (m_pipe >= 0) ::close(m_pipe);
    m_pipe = -1;
    if (m_pid > 0) {
        ::kill(m_pid, SIGTERM);
        int st;
        ::waitpid(m_pid, &st, 0);
    }
    m_pid = -1;
    if (!m_partial.empty()) ::unlink(m_partial.c_str());
}

void FrameRecorder::addFrame(const unsigned char* rgba, int width, int height) {
    if (width != m_width || height != m_height) {
        if (!m_sizeNoted)
            std::fprintf(stderr, "gisfluid: recording: the window is %d x %d now, the recording %d x %d: "
                                 "frames of another size are skipped\n", width, height, m_width, m_height);
        m_sizeNoted = true;
        return;
    }
    ++m_frames;
    if (!m_dir.empty()) {
        char name[32];
        std::snprintf(name, sizeof name, "/frame_%06ld.png", m_frames);
        writePng(m_dir + name, rgba, width, height, true);
    }
    if (m_pipe >= 0) {
        // RGBA bottom-up -> RGB top-down, as ffmpeg's rawvideo reads it
        m_rgb.resize(std::size_t(width) * std::size_t(height) * 3);
        for (int y = 0; y < height; ++y) {
            const unsigned char* src = rgba + std::size_t(height - 1 - y) * std::size_t(width) * 4;
            unsigned char* dst = m_rgb.data() + std::size_t(y) * std::size_t(width) * 3;
            for (int x = 0; x < width; ++x) {
                dst[3 * x] = src[4 * x];
                dst[3 * x + 1] = src[4 * x + 1];
                dst[3 * x + 2] = src[4 * x + 2];
            }
        }
        std::size_t done = 0;
        while (done < m_rgb.size()) {
            const ssize_t n = ::write(m_pipe, m_rgb.data() + done, m_rgb.size() - done);
            if (n < 0 && errno == EINTR) continue;
            if (n <= 0) {
                const int e = errno;
                abortVideo();
                throw InputError("--video " + m_video + ": ffmpeg stopped reading frames (" + std::strerror(e) + ")");
            }
            done += std::size_t(n);
        }
    }
}

void FrameRecorder::finish() {
    if (m_pipe < 0 && m_pid <= 0) return;
    ::close(m_pipe);
    m_pipe = -1;
    int st = 0;
    pid_t r;
    do r = ::waitpid(m_pid, &st, 0);
    while (r < 0 && errno == EINTR);
    m_pid = -1;
    if (r < 0 || !WIFEXITED(st) || WEXITSTATUS(st) != 0 || m_frames == 0) {
        ::unlink(m_partial.c_str());
        throw InputError("--video " + m_video + ": " +
                         (m_frames == 0 ? std::string("no frame was recorded")
                                        : "ffmpeg failed (" + std::string(WIFEXITED(st) ? "exit " + std::to_string(WEXITSTATUS(st)) : "killed") + ")") +
                         "; no video written");
    }
    if (std::rename(m_partial.c_str(), m_video.c_str()) != 0) {
        const int e = errno;
        ::unlink(m_partial.c_str());
        throw InputError("--video " + m_video + ": cannot rename " + m_partial + " (" + std::strerror(e) + ")");
    }
    delete m_registration;
    m_registration = nullptr;
    m_partial.clear();
}

}  // namespace gisfluid::viewer
