#include "gisfluid/gpu/GpuNeighbors.h"

#include <algorithm>
#include <cmath>

namespace gisfluid::gpu {
namespace {

std::uint32_t nextPowerOfTwo(std::uint64_t v) {
    std::uint64_t p = 1;
    while (p < v) p <<= 1;
    if (p > (std::uint64_t(1) << 31))
        throw GpuError("GPU grid: a hash table of " + std::to_string(v) + " buckets is over 2^31");
    return std::uint32_t(p);
}

}  // namespace

GpuNeighbors::GpuNeighbors(ComputeContext& ctx)
    : m_ctx(ctx), m_gl(ctx.gl()),
      m_count(m_gl, "grid_count.comp"), m_scatter(m_gl, "grid_scatter.comp"),
      m_density(m_gl, "density.comp"), m_listPairs(m_gl, "list_pairs.comp"), m_refresh(m_gl, "grid_refresh.comp"),
      m_scan(m_gl, "grid"), m_pairScan(m_gl, "list"),
      m_x(m_gl), m_y(m_gl), m_z(m_gl), m_keys(m_gl), m_rank(m_gl), m_cellCount(m_gl),
      m_cellStart(m_gl), m_sorted(m_gl), m_spos(m_gl), m_rho(m_gl), m_nbrs(m_gl), m_pairStart(m_gl), m_pairs(m_gl),
      m_listPos(m_gl) {
    // bound by the passes that may read them (density, forces, step_max), read only in use
    m_pairStart.zero(4);
    m_pairs.zero(4);
    m_listPos.zero(16);
}

void GpuNeighbors::upload(const float* x, const float* y, const float* z, std::size_t n) {
    if (n > std::size_t(1) << 30) throw GpuError("GPU grid: " + std::to_string(n) + " particles is over 2^30");
    m_n = n;
    m_x.upload(x, n);
    m_y.upload(y, n);
    m_z.upload(z, n);
    m_ctx.check("uploading the positions");
}

void GpuNeighbors::append(const float* x, const float* y, const float* z, std::size_t count) {
    const std::size_t n = m_n + count;
    if (n > std::size_t(1) << 30) throw GpuError("GPU grid: " + std::to_string(n) + " particles is over 2^30");
    for (GpuBuffer* b : particleBuffers()) b->grow(n * 4);
    m_x.uploadAt(m_n, x, count);
    m_y.uploadAt(m_n, y, count);
    m_z.uploadAt(m_n, z, count);
    const std::vector<float> zeros(count, 0.f);  // a new particle's density, as Particles::push
    m_rho.uploadAt(m_n, zeros.data(), count);
    m_n = n;
    m_ctx.check("appending positions");
}

void GpuNeighbors::build(float h, std::uint32_t tableSize) {
    m_h = h;
    const std::uint32_t table = nextPowerOfTwo(tableSize ? tableSize : std::max<std::uint64_t>(2 * m_n, 1));
    m_tableMask = table - 1;
    const std::size_t n = m_n;
    m_keys.reserve(n * 4);
    m_rank.reserve(n * 4);
    m_sorted.reserve(n * 4);
    m_spos.reserve(n * 16);
    {
        const GpuProfiler::Scope timed(m_gl.profiler, "clear cell counts (grid)");
        m_cellCount.zero(std::size_t(table) * 4);
    }
    m_cellStart.reserve(std::size_t(table) * 4);
    m_x.bind(0); m_y.bind(1); m_z.bind(2);
    m_keys.bind(3); m_rank.bind(4); m_cellCount.bind(5);
    m_count.set("n", unsigned(n));
    m_count.set("invH", 1.f / h);
    m_count.set("tableMask", m_tableMask);
    m_count.run(unsigned(n));
    // The starts are the exclusive scan of the counts; the counts stay (a bucket's end is its
    // start plus its count).
    {
        const GpuProfiler::Scope timed(m_gl.profiler, "copy cell counts (grid)");
        m_gl.CopyNamedBufferSubData(m_cellCount.id(), m_cellStart.id(), 0, 0, GLsizeiptr(table) * 4);
        m_gl.MemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
    }
    m_scan.run(m_cellStart, table);
    m_cellStart.bind(6);
    m_sorted.bind(7);
    m_spos.bind(8);
    m_keys.bind(3); m_rank.bind(4);
    m_scatter.set("n", unsigned(n));
    m_scatter.run(unsigned(n));
    m_ctx.check("the counting sort");
}

void GpuNeighbors::bindGrid() const {
    m_x.bind(0); m_y.bind(1); m_z.bind(2);
    m_cellCount.bind(5); m_cellStart.bind(6); m_sorted.bind(7); m_spos.bind(8);
    m_rho.bind(9); m_nbrs.bind(10);
}

void GpuNeighbors::computeDensity(float mass, float support, bool usePairs) {
    const std::size_t n = m_n;
    m_rho.reserve(n * 4);
    m_nbrs.reserve(n * 4);
    bindGrid();
    bindPairs();
    m_density.set("n", unsigned(n));
    m_density.set("h", support > 0.f ? std::min(support, m_h) : m_h);
    m_density.set("invH", 1.f / m_h);
    m_density.set("tableMask", m_tableMask);
    m_density.set("mass", mass);
    m_density.set("usePairs", usePairs ? 1 : 0);
    m_density.run(unsigned(n));
    m_ctx.check("the density pass");
}

bool GpuNeighbors::buildPairs(float radius, std::size_t capBytes) {
    m_pairCount = 0;
    if (m_n == 0 || capBytes == 0) return false;
    const unsigned n = unsigned(m_n);
    m_pairStart.reserve((m_n + 1) * 4);
    bindGrid();
    bindPairs();
    m_listPairs.set("n", n);
    m_listPairs.set("radius", std::min(radius, m_h));
    m_listPairs.set("invH", 1.f / m_h);
    m_listPairs.set("tableMask", m_tableMask);
    m_listPairs.set("fill", 0);
    m_listPairs.run(n + 1u);
    m_pairScan.run(m_pairStart, n + 1u);
    std::uint32_t total = 0;
    m_gl.GetNamedBufferSubData(m_pairStart.id(), GLintptr(m_n) * 4, 4, &total);  // the list's one word
    if (std::size_t(total) * 4 > capBytes) return false;
    m_pairs.reserve(std::max<std::size_t>(1, total) * 4);
    m_listPos.reserve(m_n * 16);
    bindPairs();
    m_listPairs.set("fill", 1);
    m_listPairs.run(n);
    m_pairCount = total;
    m_ctx.check("the neighbour list");
    return true;
}

void GpuNeighbors::bindPairs() const {
    m_pairStart.bind(49);
    m_pairs.bind(50);
    m_listPos.bind(51);
}

void GpuNeighbors::refreshPositions() {
    if (m_n == 0) return;
    m_x.bind(0); m_y.bind(1); m_z.bind(2);
    m_sorted.bind(7);
    m_spos.bind(8);
    m_refresh.set("n", unsigned(m_n));
    m_refresh.run(unsigned(m_n));
}

void GpuNeighbors::downloadPairs(std::vector<std::uint32_t>& start, std::vector<std::uint32_t>& slots) const {
    m_gl.MemoryBarrier(GL_ALL_BARRIER_BITS);
    m_pairStart.download(start, m_pairCount ? m_n + 1 : 0);
    m_pairs.download(slots, m_pairCount);
}

std::vector<float> GpuNeighbors::densities() const {
    std::vector<float> v;
    m_rho.download(v, m_n);
    return v;
}
std::vector<std::uint32_t> GpuNeighbors::neighbourCounts() const {
    std::vector<std::uint32_t> v;
    m_nbrs.download(v, m_n);
    return v;
}
std::vector<std::uint32_t> GpuNeighbors::sortedOrder() const {
    std::vector<std::uint32_t> v;
    m_sorted.download(v, m_n);
    return v;
}
std::vector<std::uint32_t> GpuNeighbors::cellStarts() const {
    std::vector<std::uint32_t> v;
    m_cellStart.download(v, tableSize());
    return v;
}
void GpuNeighbors::downloadPositions(std::vector<float>& x, std::vector<float>& y, std::vector<float>& z) const {
    m_x.download(x, m_n);
    m_y.download(y, m_n);
    m_z.download(z, m_n);
}
std::vector<std::uint32_t> GpuNeighbors::cellCounts() const {
    std::vector<std::uint32_t> v;
    m_cellCount.download(v, tableSize());
    return v;
}

}  // namespace gisfluid::gpu
