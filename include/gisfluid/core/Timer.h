#pragma once
/// @file Timer.h
/// Adds the wall time of a scope, in milliseconds, to a counter (per-stage timings).
#include <chrono>

namespace gisfluid {

class ScopedTimer {
public:
    explicit ScopedTimer(double& accumulatorMs)
        : m_acc(accumulatorMs), m_start(std::chrono::steady_clock::now()) {}
    ~ScopedTimer() {
        m_acc += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - m_start)
                     .count();
    }
    ScopedTimer(const ScopedTimer&) = delete;
    ScopedTimer& operator=(const ScopedTimer&) = delete;

private:
    double& m_acc;
    std::chrono::steady_clock::time_point m_start;
};

}  // namespace gisfluid
