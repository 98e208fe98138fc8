#pragma once
/// @file GpuProfiler.h
/// Where a GPU step's time goes, pass by pass, measured on the GPU: each ComputeProgram::run
/// (and each timed copy or clear: the counting sort's copy of the counts, the compaction's
/// copies) is bracketed by two GL_TIMESTAMP queries (glQueryCounter, GL 3.3 core), and the
/// difference is that pass's GPU time, summed per pass name (the .comp file's name, or the
/// copy's label) with its call count.
///
/// Timestamps, not GL_TIME_ELAPSED: a GL_TIME_ELAPSED query cannot nest or overlap another of
/// its target, so one around a step and one around each pass cannot both be open; a timestamp
/// is a point, any number of intervals can be made from them, and reading them never changes
/// what the driver does in between (no Begin/End pair that some drivers serialise around).
///
/// Off by default, and costing nothing then: ComputeProgram::run tests one pointer and one
/// flag. On, it never stalls a dispatch on a hardware driver (a software renderer: see
/// waitsForEachPass()): the queries come from a pool, are read only once
/// their GL_QUERY_RESULT_AVAILABLE says so (poll(), which the profiler runs itself every
/// kPollEvery intervals, a few words read back then), or all at once, waiting, at collect().
/// The timestamps of the first pass of a step include nothing of the CPU's work between steps:
/// only what lies between a pass's two queries is counted, so the totals are GPU busy time,
/// never more than the wall time around them.
///
/// Available only where GL_QUERY_COUNTER_BITS of GL_TIMESTAMP is > 0 (the GL allows 0: a
/// context with no usable clock); elsewhere enable(true) leaves it off and unavailableReason()
/// says why.
#include <cstdint>
#include <deque>
#include <string>
#include <unordered_map>
#include <vector>

#include "gisfluid/gpu/GlApi.h"

namespace gisfluid::gpu {

/// One pass's accumulated GPU time.
struct PassTime {
    std::string name;  ///< the pass's .comp file name, or a timed copy's label
    double ms = 0.0;   ///< GPU time summed over its calls (milliseconds)
    std::uint64_t calls = 0;
};

class GpuProfiler {
public:
    /// The profiler of gl's passes: it sets gl.profiler to itself, so every ComputeProgram made
    /// with gl reports to it, and issues its queries through gl (whose context must be current
    /// when it is used). Its queries belong to that context and go with it (never deleted
    /// here: a query can only be deleted with its context current, and the context, which owns
    /// the profiler, is gone before its members are).
    explicit GpuProfiler(GlApi& gl) : m_gl(&gl) { gl.profiler = this; }
    GpuProfiler(const GpuProfiler&) = delete;
    GpuProfiler& operator=(const GpuProfiler&) = delete;

    /// Whether the context's GL_TIMESTAMP counter has bits (read once, on the first call).
    bool available();
    /// Why not available() ("" when it is): the counter's bit count.
    const std::string& unavailableReason();
    /// GL_QUERY_COUNTER_BITS of GL_TIMESTAMP (read with available()).
    int counterBits();
    /// Whether the profiler glFinish()es after each of its glQueryCounter calls: on a software
    /// renderer (llvmpipe, softpipe, swrast). llvmpipe runs a dispatch inside the
    /// glDispatchCompute call but writes a timestamp only when its draw queue is flushed, which
    /// a dispatch does not do: measured, a 48000-particle wcsph_pressure dispatch took 2.0 to
    /// 3.4 ms in the call while its two timestamps were 0.04 to 0.08 ms apart, the first
    /// written after the dispatch had run. A glFinish after each glQueryCounter writes it then
    /// (the same dispatch: 2.34 ms between them, 2.33 ms by glGetInteger64v(GL_TIMESTAMP)), at
    /// 0.07 to 0.15 ms a query. A hardware driver's timestamps follow the GL (recorded once the
    /// commands before have completed, on the GPU's own clock): no wait there.
    bool waitsForEachPass();
    /// Turns the timing on (when available()) or off. @return whether it is on now
    bool enable(bool on);
    bool enabled() const { return m_enabled; }

    /// One interval: the first timestamp now, the second at close(). Used through Scope.
    struct Open {
        int pass = -1;  ///< index of the pass's name; -1: not timed (the profiler is off)
        GLuint start = 0;
    };
    Open open(const char* pass);
    void close(const Open& o);

    /// Brackets what runs in its lifetime (a dispatch, a copy) under `pass`. A null or disabled
    /// profiler: nothing (no GL call, and no string made: a step's dispatches allocate nothing).
    class Scope {
    public:
        Scope(GpuProfiler* p, const char* pass) : m_p(p && p->enabled() ? p : nullptr) {
            if (m_p) m_open = m_p->open(pass);
        }
        ~Scope() {
            if (m_p) m_p->close(m_open);
        }
        Scope(const Scope&) = delete;
        Scope& operator=(const Scope&) = delete;

    private:
        GpuProfiler* m_p;
        Open m_open;
    };

    /// Reads the intervals whose end is available, oldest first, without waiting.
    void poll();
    /// Waits for every open interval and adds it to the totals (a glFinish's worth of waiting).
    void collect();
    /// The totals read so far (collect() first for all of them), in the order the passes were
    /// first timed. Every entry has calls > 0.
    std::vector<PassTime> totals() const;
    /// The same without the copy (for a per-frame reader): every pass timed since reset(),
    /// one whose intervals are not read yet with 0 ms and 0 calls.
    const std::vector<PassTime>& passes() const { return m_passes; }
    /// Sum of totals()' ms.
    double totalMs() const;
    /// Intervals issued and not yet read (collect() makes it 0).
    std::size_t pending() const { return m_pending.size(); }
    /// Forgets the totals and the intervals not yet read (their queries go back to the pool).
    void reset();

    /// poll() runs by itself once this many intervals have been issued since the last read.
    static constexpr std::size_t kPollEvery = 256;

private:
    struct Interval {
        int pass;
        GLuint start, end;
    };
    GLuint take();
    /// Adds `it` to the totals (both of its timestamps must be available) and frees its queries.
    void resolve(const Interval& it);
    void readLimits();
    const GlApi* m_gl;
    bool m_enabled = false;
    bool m_limitsRead = false;
    bool m_waitsForEachPass = false;
    int m_bits = 0;
    std::string m_why;
    std::vector<GLuint> m_free;      ///< the pool: queries made and not in use
    std::deque<Interval> m_pending;  ///< issued, not yet read, oldest first
    std::size_t m_sincePoll = 0;
    std::unordered_map<std::string, int> m_index;  ///< pass name -> m_passes index
    std::vector<PassTime> m_passes;
};

}  // namespace gisfluid::gpu
