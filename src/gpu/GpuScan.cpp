#include "gisfluid/gpu/GpuScan.h"

namespace gisfluid::gpu {
namespace {
constexpr unsigned kBlock = 256;  // scan_blocks.comp's local size
}

GpuScan::GpuScan(const GlApi& gl, const std::string& user)
    : m_gl(&gl), m_blocks(gl, "scan_blocks.comp"), m_add(gl, "scan_add.comp") {
    if (!user.empty()) {
        m_blocks.timeAs("scan_blocks.comp (" + user + ")");
        m_add.timeAs("scan_add.comp (" + user + ")");
    }
}

void GpuScan::run(GpuBuffer& values, unsigned count) {
    if (count > 0) level(values, count, 0);
}

void GpuScan::level(GpuBuffer& values, unsigned count, std::size_t depth) {
    const unsigned blocks = (count + kBlock - 1) / kBlock;
    if (m_sums.size() <= depth) m_sums.emplace_back(*m_gl);
    GpuBuffer& sums = m_sums[depth];
    sums.reserve(std::size_t(blocks) * sizeof(unsigned));
    values.bind(11);
    sums.bind(12);
    m_blocks.set("count", count);
    m_blocks.run(count, kBlock);
    if (blocks == 1) return;  // one block: its scan is the whole scan
    level(sums, blocks, depth + 1);
    values.bind(11);
    sums.bind(12);
    m_add.set("count", count);
    m_add.run(count, kBlock);
}

}  // namespace gisfluid::gpu
