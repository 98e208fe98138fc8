#include "Progress.h"

#include <unistd.h>

#include <cstdio>

namespace gisfluid::app {

bool stderrIsTerminal() { return ::isatty(STDERR_FILENO) == 1; }

Progress::Progress(long totalFrames, bool enabled)
    : m_total(totalFrames), m_enabled(enabled), m_start(std::chrono::steady_clock::now()), m_last(m_start) {}

double Progress::elapsedSeconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - m_start).count();
}

void Progress::update(long frame, double simTime, std::size_t particles, bool force) {
    if (!m_enabled) return;
    const auto now = std::chrono::steady_clock::now();
    if (!force && now - m_last < std::chrono::milliseconds(100)) return;
    m_last = now;
    const double wall = elapsedSeconds();
    char eta[32] = "";
    if (m_total > 0 && frame > 0) {
        const double left = wall / double(frame) * double(m_total - frame);
        std::snprintf(eta, sizeof eta, "  ETA %.0fs", left);
    }
    if (m_total > 0)
        std::fprintf(stderr, "\r\033[Kframe %ld/%ld  t=%.2fs  %zu particles  %.1fs%s", frame, m_total, simTime,
                     particles, wall, eta);
    else
        std::fprintf(stderr, "\r\033[Kframe %ld  t=%.2fs  %zu particles  %.1fs", frame, simTime, particles, wall);
    std::fflush(stderr);
    m_drawn = true;
}

void Progress::note(const std::string& text) {
    if (m_drawn) std::fprintf(stderr, "\r\033[K");
    std::fprintf(stderr, "note: %s\n", text.c_str());
    m_drawn = false;
}

void Progress::finish() {
    if (m_drawn) std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
    m_drawn = false;
}

}  // namespace gisfluid::app
