#include "gisfluid/core/NeighborGrid.h"

#include <algorithm>
#include <limits>

namespace gisfluid {

void GridGeometry::fit(const float* x, const float* y, const float* z, std::size_t n, float h) {
    cellSize = h;
    invCell = 1.f / h;
    float lo[3] = {std::numeric_limits<float>::max(), std::numeric_limits<float>::max(),
                   std::numeric_limits<float>::max()};
    float hi[3] = {std::numeric_limits<float>::lowest(), std::numeric_limits<float>::lowest(),
                   std::numeric_limits<float>::lowest()};
    for (std::size_t i = 0; i < n; ++i) {
        // NaN positions fail both comparisons and do not widen the box; they land in a
        // clamped cell and never pass a distance test.
        if (x[i] < lo[0]) lo[0] = x[i];
        if (x[i] > hi[0]) hi[0] = x[i];
        if (y[i] < lo[1]) lo[1] = y[i];
        if (y[i] > hi[1]) hi[1] = y[i];
        if (z[i] < lo[2]) lo[2] = z[i];
        if (z[i] > hi[2]) hi[2] = z[i];
    }
    if (n == 0 || lo[0] > hi[0]) {
        for (int a = 0; a < 3; ++a) lo[a] = hi[a] = 0.f;
    }
    minX = lo[0]; minY = lo[1]; minZ = lo[2];
    auto dim = [&](int a) {
        const double d = std::floor(double(hi[a] - lo[a]) * invCell) + 1.0;
        return std::int64_t(std::min(d, 1.0e9));
    };
    dimX = dim(0); dimY = dim(1); dimZ = dim(2);
    const double cells = double(dimX) * double(dimY) * double(dimZ);
    // Dense eq. (3.2) indexing while the box holds at most ~8 cells per particle, or at most
    // kDenseCellsAlways cells (a 4 MB table, a prefix sum of 0.2-0.4 ms a build: a stream over a
    // wide valley keeps the dense grid's contiguous, pruned stencil rows); beyond that a
    // hashed table of ~2n buckets keeps memory O(n).
    const double denseLimit = std::max(8.0 * double(n), double(kDenseCellsAlways)) + 4096.0;
    if (cells <= denseLimit) {
        hashed = false;
        tableSize = std::uint32_t(cells);
    } else {
        hashed = true;
        std::uint32_t m = 1024;
        while (m < 2 * n && m < (1u << 30)) m <<= 1;
        tableSize = m;
    }
}

int GridGeometry::stencilKeys(int ix, int iy, int iz, std::uint32_t keys[27]) const {
    int nk = 0;
    // Two stencil cells of a hashed grid may share a bucket, which must be visited once. A
    // 128-bit filter of the keys seen tells most new keys at once: 27 keys set ~2.7 of its bits
    // twice, so the linear search over the keys so far runs ~3 times a stencil, not 27.
    std::uint64_t seenBits[2] = {0, 0};
    for (int dy = -1; dy <= 1; ++dy) {
        const std::int64_t cy = iy + dy;
        if (cy < 0 || cy >= dimY) continue;
        for (int dz = -1; dz <= 1; ++dz) {
            const std::int64_t cz = iz + dz;
            if (cz < 0 || cz >= dimZ) continue;
            for (int dx = -1; dx <= 1; ++dx) {
                const std::int64_t cx = ix + dx;
                if (cx < 0 || cx >= dimX) continue;
                const std::uint32_t k = key(cx, cy, cz);
                bool seen = false;
                if (hashed) {
                    const std::uint32_t bit = (k ^ (k >> 7) ^ (k >> 14)) & 127u;
                    std::uint64_t& word = seenBits[bit >> 6];
                    const std::uint64_t mask = std::uint64_t(1) << (bit & 63u);
                    if (word & mask)
                        for (int q = 0; q < nk; ++q) seen |= (keys[q] == k);
                    word |= mask;
                }
                if (!seen) keys[nk++] = k;
            }
        }
    }
    return nk;
}

void LinkedCellGrid::build(const float* x, const float* y, const float* z, std::size_t n,
                           float h) {
    m_x = x; m_y = y; m_z = z; m_n = n;
    m_h = h; m_h2 = h * h;
    m_geo.fit(x, y, z, n, h);
    m_head.assign(m_geo.tableSize, -1);
    m_next.resize(n);
    // Step 2: insert each particle at the head of its cell's list.
    for (std::size_t i = 0; i < n; ++i) {
        int ix, iy, iz;
        m_geo.cellOf(x[i], y[i], z[i], ix, iy, iz);
        const std::uint32_t k = m_geo.key(ix, iy, iz);
        m_next[i] = m_head[k];
        m_head[k] = std::int32_t(i);
    }
}

void CountingSortGrid::build(const float* x, const float* y, const float* z, std::size_t n,
                             float h) {
    m_x = x; m_y = y; m_z = z; m_n = n;
    m_h = h; m_h2 = h * h;
    m_identity = false;
    m_geo.fit(x, y, z, n, h);
    m_keys.resize(n);
    m_sorted.resize(n);
    m_cellStart.assign(std::size_t(m_geo.tableSize) + 1, 0u);
    const GridGeometry geo = m_geo;
#pragma omp parallel for schedule(static) if (n >= 4096)
    for (std::ptrdiff_t i = 0; i < std::ptrdiff_t(n); ++i) {
        int ix, iy, iz;
        geo.cellOf(x[i], y[i], z[i], ix, iy, iz);
        m_keys[i] = geo.key(ix, iy, iz);
    }
    // counting sort: histogram, exclusive prefix sum, stable scatter
    for (std::size_t i = 0; i < n; ++i) ++m_cellStart[m_keys[i] + 1];
    for (std::size_t c = 0; c < geo.tableSize; ++c) m_cellStart[c + 1] += m_cellStart[c];
    // Stable backward scatter: m_cellStart[k + 1] (the end of cell k) counts down to the start
    // of cell k; shifting the array by one then gives start(k) = m_cellStart[k].
    for (std::size_t i = n; i-- > 0;) m_sorted[--m_cellStart[m_keys[i] + 1]] = std::uint32_t(i);
    for (std::size_t c = 0; c < geo.tableSize; ++c) m_cellStart[c] = m_cellStart[c + 1];
    m_cellStart[geo.tableSize] = std::uint32_t(n);
    // positions in sort order, for the slot-order passes (contiguous stencil rows)
    // kSlotPad slots of padding: a pass may read a full vector past the end of a range.
    m_sx.resize(n + kSlotPad, 0.f);
    m_sy.resize(n + kSlotPad, 0.f);
    m_sz.resize(n + kSlotPad, 0.f);
    const std::uint32_t* order = m_sorted.data();
    float *sx = m_sx.data(), *sy = m_sy.data(), *sz = m_sz.data();
#pragma omp parallel for schedule(static) if (n >= 4096)
    for (std::ptrdiff_t k = 0; k < std::ptrdiff_t(n); ++k) {
        const std::uint32_t i = order[k];
        sx[k] = x[i];
        sy[k] = y[i];
        sz[k] = z[i];
    }
}

void CountingSortGrid::markReordered(const float* x, const float* y, const float* z) {
    m_x = x; m_y = y; m_z = z;
    m_identity = true;
}

}  // namespace gisfluid
