#pragma once
/// @file NeighborGrid.h
/// Grid-based neighbour search (Wang et al. 2012, §3): cells of edge h, the cell of a particle by
/// eq. (3.1), the cell index by eq. (3.2) Gindex = y_i * W * D + z_i * W + x_i (x fastest, then
/// z, then y), and the 27-cell stencil {x_i ± 1, y_i ± 1, z_i ± 1}.
///
/// Two implementations behind one compile-time interface (both have build(), forEachNeighbor()):
///  - LinkedCellGrid: the paper's method, a particle list per cell (a head per cell and a "next"
///    link per particle, the paper's Particle* pointer). Kept as the reference the benchmarks
///    compare against.
///  - CountingSortGrid: the fast path. Particles are counting-sorted by cell index, so a cell is
///    a contiguous range and, because x is the fastest index, the three cells x_i-1..x_i+1 of a
///    stencil row are one contiguous range: 9 ranges instead of 27 lists. The simulation
///    periodically permutes all particle arrays into this order (Particles::permute) so that
///    neighbours are also neighbours in memory.
/// The grid covers the fluid's bounding box, not the DEM. When that box holds far more cells than
/// there are particles (a flood spread thinly over a valley), cell indices are hashed into a
/// table of about 2N buckets instead (Teschner et al. 2003), so memory stays O(N).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace gisfluid {

/// A box of up to this many cells gets the dense index whatever the particle count (GridGeometry::fit):
/// a 4 MB table, a prefix sum of 0.2-0.4 ms a build (docs/performance.md).
constexpr std::size_t kDenseCellsAlways = 1048576;

/// The cell lattice over a set of points: eq. (3.1) cell coordinates relative to the bounding
/// box's minimum corner (so negative coordinates need no special case), eq. (3.2) index, or its
/// hash when the box is too sparse for a dense index.
struct GridGeometry {
    float cellSize = 1.f, invCell = 1.f;
    float minX = 0.f, minY = 0.f, minZ = 0.f;
    std::int64_t dimX = 1, dimY = 1, dimZ = 1;  ///< GridWidth (x), GridDepth (y), GridHeight (z)
    bool hashed = false;
    std::uint32_t tableSize = 1;                 ///< dense cell count, or hash buckets (power of 2)

    /// Fits the lattice to the bounding box of n points; n may be 0.
    void fit(const float* x, const float* y, const float* z, std::size_t n, float h);

    /// eq. (3.1): cell coordinate along one axis, clamped into the lattice.
    static int coord(float p, float pmin, float inv, std::int64_t dim) {
        const int c = int((p - pmin) * inv);
        return c < 0 ? 0 : (c >= dim ? int(dim - 1) : c);
    }
    void cellOf(float px, float py, float pz, int& ix, int& iy, int& iz) const {
        ix = coord(px, minX, invCell, dimX);
        iy = coord(py, minY, invCell, dimY);
        iz = coord(pz, minZ, invCell, dimZ);
    }
    /// eq. (3.2) Gindex, or its hash into tableSize buckets. Requires 0 <= i < dim on each axis.
    std::uint32_t key(std::int64_t ix, std::int64_t iy, std::int64_t iz) const {
        if (!hashed) return std::uint32_t((iy * dimZ + iz) * dimX + ix);
        const std::uint64_t hsh = std::uint64_t(ix) * 73856093ull ^ std::uint64_t(iy) * 19349663ull ^
                                  std::uint64_t(iz) * 83492791ull;
        return std::uint32_t(hsh & (tableSize - 1));
    }
    /// The distinct keys of the 27-cell stencil around (ix, iy, iz); returns how many.
    int stencilKeys(int ix, int iy, int iz, std::uint32_t keys[27]) const;
};

/// The paper's per-cell particle lists (reference implementation).
class LinkedCellGrid {
public:
    /// Inserts n particles into the cells of edge h (Step 1 and 2 of §3). The arrays must stay
    /// valid and unchanged until the next build().
    void build(const float* x, const float* y, const float* z, std::size_t n, float h);

    /// Calls f(j, dx, dy, dz, r2) for every particle j with r2 = |x_i - x_j|^2 < h^2, j == i
    /// included (dx = x_i - x_j). Step 3 of §3: visit the 27 cells around particle i.
    template <class F>
    void forEachNeighbor(std::uint32_t i, F&& f) const {
        const float xi = m_x[i], yi = m_y[i], zi = m_z[i];
        int ix, iy, iz;
        m_geo.cellOf(xi, yi, zi, ix, iy, iz);
        std::uint32_t keys[27];
        const int nk = m_geo.stencilKeys(ix, iy, iz, keys);
        for (int k = 0; k < nk; ++k) {
            for (std::int32_t j = m_head[keys[k]]; j >= 0; j = m_next[j]) {
                const float dx = xi - m_x[j], dy = yi - m_y[j], dz = zi - m_z[j];
                const float r2 = dx * dx + dy * dy + dz * dz;
                if (r2 < m_h2) f(std::uint32_t(j), dx, dy, dz, r2);
            }
        }
    }

    const GridGeometry& geometry() const { return m_geo; }
    float supportRadius() const { return m_h; }
    std::size_t size() const { return m_n; }
    std::size_t memoryBytes() const {
        return m_head.capacity() * sizeof(std::int32_t) + m_next.capacity() * sizeof(std::int32_t);
    }

private:
    GridGeometry m_geo;
    const float *m_x = nullptr, *m_y = nullptr, *m_z = nullptr;
    std::size_t m_n = 0;
    float m_h = 1.f, m_h2 = 1.f;
    std::vector<std::int32_t> m_head;  ///< first particle of each cell, -1 if empty
    std::vector<std::int32_t> m_next;  ///< next particle in the same cell, -1 at the end
};

/// Counting sort by cell (the fast path).
class CountingSortGrid {
public:
    /// Sorts n particles by cell. The arrays must stay valid until the next build() or
    /// markReordered().
    void build(const float* x, const float* y, const float* z, std::size_t n, float h);

    /// Particle indices in cell order: sortedOrder()[k] is the k-th particle of the sort.
    const std::vector<std::uint32_t>& sortedOrder() const { return m_sorted; }
    /// Call after the particle arrays were permuted by sortedOrder() (Particles::permute):
    /// the grid then indexes particles directly, with the new array pointers.
    void markReordered(const float* x, const float* y, const float* z);
    /// True when the particle arrays are in cell order (no indirection).
    bool reordered() const { return m_identity; }

    template <class F>
    void forEachNeighbor(std::uint32_t i, F&& f) const {
        const float xi = m_x[i], yi = m_y[i], zi = m_z[i];
        int ix, iy, iz;
        m_geo.cellOf(xi, yi, zi, ix, iy, iz);
        // x is the fastest index of eq. (3.2): cells x_i-1 .. x_i+1 of each (y, z) row of the
        // stencil are consecutive, so their particles form one range in the sorted order.
        std::uint32_t ranges[27][2];
        const int nr = stencilRanges(ix, iy, iz, ranges);
        for (int r = 0; r < nr; ++r) visitRange(ranges[r][0], ranges[r][1], xi, yi, zi, f);
    }

    // ---- cell-order access: the fast path of the solver passes ----
    // build() also keeps a copy of the positions in sort order ("slots" k = 0..n-1), so a pass
    // that walks the slots in order reads each stencil row as three contiguous float arrays,
    // whether or not the particle arrays themselves were permuted, and the stencil ranges are
    // computed once per cell instead of once per particle.

    /// The sorted position arrays hold kSlotPad extra slots past n, so that a vectorised pass
    /// may read whole vectors of kSlotPad lanes from any range start (masking lanes >= end).
    static constexpr std::size_t kSlotPad = 16;
    /// Positions of sort slot k (sortedX()[k] == x[particleOf(k)]).
    const float* sortedX() const { return m_sx.data(); }
    const float* sortedY() const { return m_sy.data(); }
    const float* sortedZ() const { return m_sz.data(); }
    /// The particle index (into the arrays given to build() or markReordered()) of slot k.
    std::uint32_t particleOf(std::uint32_t k) const { return m_identity ? k : m_sorted[k]; }

    /// The slot ranges [ranges[r][0], ranges[r][1]) holding the particles of the 27-cell stencil
    /// around cell (ix, iy, iz): one range per (y, z) row in a dense grid (at most 9), one per
    /// distinct bucket in a hashed one (at most 27). Empty ranges are left out. @return count
    int stencilRanges(int ix, int iy, int iz, std::uint32_t ranges[27][2]) const {
        int nr = 0;
        if (!m_geo.hashed) {
            const int x0 = ix > 0 ? ix - 1 : 0;
            const int x1 = ix + 1 < m_geo.dimX ? ix + 1 : int(m_geo.dimX - 1);
            const int y0 = iy > 0 ? iy - 1 : 0, y1 = iy + 1 < m_geo.dimY ? iy + 1 : int(m_geo.dimY - 1);
            const int z0 = iz > 0 ? iz - 1 : 0, z1 = iz + 1 < m_geo.dimZ ? iz + 1 : int(m_geo.dimZ - 1);
            for (int cy = y0; cy <= y1; ++cy)
                for (int cz = z0; cz <= z1; ++cz) {
                    const std::uint32_t b = m_cellStart[m_geo.key(x0, cy, cz)];
                    const std::uint32_t e = m_cellStart[m_geo.key(x1, cy, cz) + 1];
                    if (b < e) { ranges[nr][0] = b; ranges[nr][1] = e; ++nr; }
                }
        } else {
            std::uint32_t keys[27];
            const int nk = m_geo.stencilKeys(ix, iy, iz, keys);
            for (int k = 0; k < nk; ++k) {
                const std::uint32_t b = m_cellStart[keys[k]], e = m_cellStart[keys[k] + 1];
                if (b < e) { ranges[nr][0] = b; ranges[nr][1] = e; ++nr; }
            }
        }
        return nr;
    }

    /// Walks slots kb..ke-1 in order and calls f(k, ranges, nRanges) with slot ranges that hold
    /// every particle within h of slot k. In a dense grid the stencil rows are computed once
    /// per cell (slots of one cell are consecutive) and then pruned for the particle itself: a
    /// row whose (y, z) slab lies h or more away is dropped, and so are the row's first or last
    /// cell when the particle is h or more from that cell's face (a cell has edge h, so this
    /// needs no sort inside cells). A hashed grid gives its 27 bucket ranges unpruned. With
    /// prune = false every slot of a cell gets the cell's full rows: more candidates, but the
    /// same loop trip counts for the whole cell (better branch prediction for a cheap pass).
    template <class F>
    void forEachSlotWithStencil(std::size_t kb, std::size_t ke, F&& f, bool prune = true) const {
        struct Row {
            int oy, oz;                  ///< row offset in y and z, 0..2 (stencil -1..+1)
            std::uint32_t b0, b1, b2, b3;  ///< starts of x-1, x, x+1 cells, end of the row
        };
        int lx = -1, ly = -1, lz = -1, nrows = 0, nr = 0;
        Row rows[9];
        std::uint32_t ranges[27][2];
        float cx0 = 0.f, cy0 = 0.f, cz0 = 0.f;  // lower corner of the current cell
        const float hc = m_geo.cellSize, h2 = m_h2;
        // Distances to cell faces are shortened by this much, so that float rounding (cellOf(),
        // the face positions) can never prune a particle that is within h: 0.1 % of a cell
        // plus 8 float ulps of the largest coordinate of the lattice.
        const float mag = std::max(std::max(std::fabs(m_geo.minX), std::fabs(m_geo.minY)), std::fabs(m_geo.minZ)) +
                          float(std::max(std::max(m_geo.dimX, m_geo.dimY), m_geo.dimZ)) * hc;
        const float pad = 1e-3f * hc + 8.f * mag * 1.1920929e-7f;
        for (std::size_t k = kb; k < ke; ++k) {
            const float xi = m_sx[k], yi = m_sy[k], zi = m_sz[k];
            int ix, iy, iz;
            m_geo.cellOf(xi, yi, zi, ix, iy, iz);
            if (ix != lx || iy != ly || iz != lz) {
                lx = ix; ly = iy; lz = iz;
                if (m_geo.hashed) {
                    nr = stencilRanges(ix, iy, iz, ranges);
                } else {
                    nrows = 0;
                    const int x0 = ix > 0 ? ix - 1 : 0;
                    const int x1 = ix + 1 < m_geo.dimX ? ix + 1 : int(m_geo.dimX - 1);
                    const int y0 = iy > 0 ? iy - 1 : 0, y1 = iy + 1 < m_geo.dimY ? iy + 1 : int(m_geo.dimY - 1);
                    const int z0 = iz > 0 ? iz - 1 : 0, z1 = iz + 1 < m_geo.dimZ ? iz + 1 : int(m_geo.dimZ - 1);
                    for (int cy = y0; cy <= y1; ++cy)
                        for (int cz = z0; cz <= z1; ++cz) {
                            Row& r = rows[nrows];
                            r.oy = cy - iy + 1;
                            r.oz = cz - iz + 1;
                            r.b0 = m_cellStart[m_geo.key(x0, cy, cz)];
                            r.b1 = m_cellStart[m_geo.key(ix, cy, cz)];
                            r.b2 = m_cellStart[m_geo.key(ix, cy, cz) + 1];
                            r.b3 = m_cellStart[m_geo.key(x1, cy, cz) + 1];
                            if (r.b0 < r.b3) ++nrows;
                        }
                    if (!prune) {
                        nr = 0;
                        for (int q = 0; q < nrows; ++q) {
                            ranges[nr][0] = rows[q].b0;
                            ranges[nr][1] = rows[q].b3;
                            ++nr;
                        }
                    }
                    cx0 = m_geo.minX + float(ix) * hc;
                    cy0 = m_geo.minY + float(iy) * hc;
                    cz0 = m_geo.minZ + float(iz) * hc;
                }
            }
            if (!m_geo.hashed && prune) {
                auto sq0 = [](float d) { return d > 0.f ? d * d : 0.f; };  // NaN -> 0: no pruning
                const float dy2[3] = {sq0(yi - cy0 - pad), 0.f, sq0(cy0 + hc - yi - pad)};
                const float dz2[3] = {sq0(zi - cz0 - pad), 0.f, sq0(cz0 + hc - zi - pad)};
                const float ul2 = sq0(xi - cx0 - pad), ur2 = sq0(cx0 + hc - xi - pad);
                nr = 0;
                for (int q = 0; q < nrows; ++q) {  // branch-free: selects, not jumps
                    const Row& r = rows[q];
                    const float d2 = dy2[r.oy] + dz2[r.oz];
                    const std::uint32_t b = ul2 + d2 < h2 ? r.b0 : r.b1;
                    std::uint32_t e = ur2 + d2 < h2 ? r.b3 : r.b2;
                    e = d2 < h2 ? e : b;  // the whole row out of reach: empty
                    ranges[nr][0] = b;
                    ranges[nr][1] = e;
                    nr += b < e ? 1 : 0;
                }
            }
            f(std::uint32_t(k), static_cast<const std::uint32_t(*)[2]>(ranges), nr);
        }
    }

    const GridGeometry& geometry() const { return m_geo; }
    float supportRadius() const { return m_h; }
    std::size_t size() const { return m_n; }
    std::size_t memoryBytes() const {
        return (m_cellStart.capacity() + m_sorted.capacity() + m_keys.capacity()) *
                   sizeof(std::uint32_t) +
               (m_sx.capacity() + m_sy.capacity() + m_sz.capacity()) * sizeof(float);
    }

private:
    template <class F>
    void visitRange(std::uint32_t b, std::uint32_t e, float xi, float yi, float zi, F& f) const {
        if (m_identity) {
            for (std::uint32_t j = b; j < e; ++j) {
                const float dx = xi - m_x[j], dy = yi - m_y[j], dz = zi - m_z[j];
                const float r2 = dx * dx + dy * dy + dz * dz;
                if (r2 < m_h2) f(j, dx, dy, dz, r2);
            }
        } else {
            for (std::uint32_t k = b; k < e; ++k) {
                const std::uint32_t j = m_sorted[k];
                const float dx = xi - m_x[j], dy = yi - m_y[j], dz = zi - m_z[j];
                const float r2 = dx * dx + dy * dy + dz * dz;
                if (r2 < m_h2) f(j, dx, dy, dz, r2);
            }
        }
    }

    GridGeometry m_geo;
    const float *m_x = nullptr, *m_y = nullptr, *m_z = nullptr;
    std::size_t m_n = 0;
    float m_h = 1.f, m_h2 = 1.f;
    bool m_identity = false;
    std::vector<std::uint32_t> m_cellStart;  ///< tableSize + 1 offsets into the sorted order
    std::vector<std::uint32_t> m_sorted;     ///< particle index of each sorted slot
    std::vector<std::uint32_t> m_keys;       ///< cell key of each particle (scratch)
    std::vector<float> m_sx, m_sy, m_sz;     ///< positions in sort order (slot k)
};

/// O(n^2) reference for tests only.
class BruteForceNeighbors {
public:
    void build(const float* x, const float* y, const float* z, std::size_t n, float h) {
        m_x = x; m_y = y; m_z = z; m_n = n; m_h2 = h * h;
    }
    template <class F>
    void forEachNeighbor(std::uint32_t i, F&& f) const {
        for (std::uint32_t j = 0; j < m_n; ++j) {
            const float dx = m_x[i] - m_x[j], dy = m_y[i] - m_y[j], dz = m_z[i] - m_z[j];
            const float r2 = dx * dx + dy * dy + dz * dz;
            if (r2 < m_h2) f(j, dx, dy, dz, r2);
        }
    }

private:
    const float *m_x = nullptr, *m_y = nullptr, *m_z = nullptr;
    std::size_t m_n = 0;
    float m_h2 = 1.f;
};

}  // namespace gisfluid
