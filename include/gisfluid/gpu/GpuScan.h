#pragma once
/// @file GpuScan.h
/// Exclusive prefix sum of a uint buffer on the GPU, in place: blocks of 256 scanned in shared
/// memory, their totals scanned the same way (recursively, 256^L values at L levels), and added
/// back (scan_blocks.comp, scan_add.comp). The counting sort's cell starts come from it.
#include <deque>

#include "gisfluid/gpu/ComputeProgram.h"
#include "gisfluid/gpu/GpuBuffer.h"

namespace gisfluid::gpu {

class GpuScan {
public:
    /// user: whose scan it is ("grid", "compaction", "surface"): the profiler times its passes
    /// as "scan_blocks.comp (user)" and "scan_add.comp (user)" (plain names when empty).
    explicit GpuScan(const GlApi& gl, const std::string& user = "");
    /// values[0..count) := their exclusive prefix sums. Binds ScanValues and ScanBlockSums.
    void run(GpuBuffer& values, unsigned count);

private:
    void level(GpuBuffer& values, unsigned count, std::size_t depth);
    const GlApi* m_gl;
    ComputeProgram m_blocks, m_add;
    std::deque<GpuBuffer> m_sums;  ///< one block-total buffer per level (a deque: a deeper level must not move a shallower one)
};

}  // namespace gisfluid::gpu
