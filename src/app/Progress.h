#pragma once
/// @file Progress.h
/// One updating status line on a terminal (frames, simulated time, particles, ETA), nothing when
/// stderr is piped; notes are printed on their own lines either way.
#include <chrono>
#include <cstddef>
#include <string>

namespace gisfluid::app {

class Progress {
public:
    /// @param totalFrames 0 when unknown
    Progress(long totalFrames, bool enabled);
    /// Redraws the line at most ~10 times a second.
    void update(long frame, double simTime, std::size_t particles, bool force = false);
    /// A line of its own ("note: ..."), clearing the status line first.
    void note(const std::string& text);
    /// Clears the status line.
    void finish();
    double elapsedSeconds() const;

private:
    long m_total;
    bool m_enabled;
    bool m_drawn = false;
    std::chrono::steady_clock::time_point m_start, m_last;
};

/// True when stderr is a terminal.
bool stderrIsTerminal();

}  // namespace gisfluid::app
