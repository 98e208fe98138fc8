/// @file DepthGrid.cpp
/// Per-cell water depth by footprint splatting (see DepthGrid.h for the method and its error).
#include "gisfluid/core/DepthGrid.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "gisfluid/core/Kernels.h"

namespace gisfluid {

DepthGrid::DepthGrid(const Heightfield& terrain)
    : m_terrain(&terrain), m_cols(terrain.cols()), m_rows(terrain.rows()), m_dx(terrain.dx()), m_dz(terrain.dz()) {
    m_slot.assign(std::size_t(m_cols) * std::size_t(m_rows), kDry);
}

double DepthGrid::cellArea(int col, int row) const {
    const double wx = (m_cols == 1) ? 1.0 : (col == 0 || col == m_cols - 1) ? 0.5 : 1.0;
    const double wz = (m_rows == 1) ? 1.0 : (row == 0 || row == m_rows - 1) ? 0.5 : 1.0;
    return double(m_dx) * m_dz * wx * wz;
}

namespace {

/// Overlaps of the interval [a, b] with the pixels of spacing d along an axis of n pixels
/// (pixel k covers [(k - 1/2) d, (k + 1/2) d]; the first and last are open outwards so that
/// nothing is lost at the border). Calls f(k, length) for each pixel with a positive overlap.
template <class F>
void overlaps(double a, double b, double d, int n, F&& f) {
    int k0 = int(std::floor(a / d + 0.5));
    int k1 = int(std::floor(b / d + 0.5));
    k0 = std::clamp(k0, 0, n - 1);
    k1 = std::clamp(k1, 0, n - 1);
    for (int k = k0; k <= k1; ++k) {
        const double lo = (k == 0) ? a : std::max(a, (k - 0.5) * d);
        const double hi = (k == n - 1) ? b : std::min(b, (k + 0.5) * d);
        if (hi > lo) f(k, hi - lo);
    }
}

}  // namespace

std::uint32_t DepthGrid::slotOf(std::size_t c) {
    std::uint32_t k = m_slot[c];
    if (k == kDry) {
        k = m_slot[c] = std::uint32_t(m_touched.size());
        m_touched.push_back(std::uint32_t(c));
        m_acc.emplace_back();
        m_surf.push_back(0.0);
    }
    return k;
}

void DepthGrid::compute(const Particles& p, float particleRadius, double particleVolume) {
    splat(p, particleRadius, particleVolume);
    finish(false);
}

void DepthGrid::splat(const Particles& p, float particleRadius, double particleVolume) {
    for (std::uint32_t c : m_touched) m_slot[c] = kDry;
    m_touched.clear();
    m_acc.clear();
    m_surf.clear();
    if (m_cols <= 0 || m_rows <= 0) return;
    const double r = std::max(1e-9, double(particleRadius));
    const double footprint = 4.0 * r * r;
    const double extentX = double(m_cols - 1) * m_dx, extentZ = double(m_rows - 1) * m_dz;
    const std::size_t n = p.size();
    for (std::size_t i = 0; i < n; ++i) {
        const double x = p.x[i], z = p.z[i];
        if (!std::isfinite(x) || !std::isfinite(z) || !std::isfinite(p.y[i])) continue;
        if (x < -r || z < -r || x > extentX + r || z > extentZ + r) continue;
        const double vx = p.vx[i], vy = p.vy[i], vz = p.vz[i];
        overlaps(z - r, z + r, m_dz, m_rows, [&](int row, double lz) {
            overlaps(x - r, x + r, m_dx, m_cols, [&](int col, double lx) {
                const std::size_t c = index(col, row);
                const double v = particleVolume * (lx * lz / footprint);
                Acc& a = m_acc[slotOf(c)];
                a.vol += v;
                a.mx += v * vx;
                a.my += v * vy;
                a.mz += v * vz;
            });
        });
    }
}

void DepthGrid::finish(bool surface) {
    // Ascending cell order (deterministic output, cache-friendly consumers); slots follow.
    std::vector<std::uint32_t> order(m_touched.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = std::uint32_t(k);
    std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return m_touched[a] < m_touched[b]; });
    std::vector<std::uint32_t> cells(order.size());
    std::vector<Acc> acc(order.size());
    std::vector<double> surf(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) {
        cells[k] = m_touched[order[k]];
        acc[k] = m_acc[order[k]];
        surf[k] = m_surf[order[k]];
        m_slot[cells[k]] = std::uint32_t(k);
    }
    m_touched.swap(cells);
    m_acc.swap(acc);
    m_surf.swap(surf);
    m_depthT.resize(m_touched.size());
    m_speedT.resize(m_touched.size());
    for (std::size_t k = 0; k < m_touched.size(); ++k) {
        const std::uint32_t c = m_touched[k];
        const int col = int(c % std::uint32_t(m_cols)), row = int(c / std::uint32_t(m_cols));
        const Acc& a = m_acc[k];
        m_depthT[k] = float((surface ? m_surf[k] : a.vol) / cellArea(col, row));
        m_speedT[k] = 0.f;
        if (a.vol > 0) {
            const double ux = a.mx / a.vol, uy = a.my / a.vol, uz = a.mz / a.vol;
            m_speedT[k] = float(std::sqrt(ux * ux + uy * uy + uz * uz));
        }
    }
}

namespace {

/// The occupied columns of computeSurface by key (row-major, `stride` keys a row), for visiting
/// those of one row between two keys: through a dense table of the occupied columns' bounding
/// box where that box is small against their number (a flood's stream or lake), else by a
/// binary search of the sorted keys (particles strewn over a large DEM). A column's lookup was
/// a binary search for each of the (2 reach + 1)^2 columns around it, the pass's largest cost
/// after the candidates' sort.
class OccupiedColumns {
public:
    /// @param table storage for the table (its capacity reused between calls)
    OccupiedColumns(const std::vector<std::int64_t>& keys, std::int64_t stride, std::vector<std::int32_t>& table)
        : m_keys(keys), m_stride(stride), m_table(table) {
        m_table.clear();
        if (keys.empty()) return;
        std::int64_t colMin = stride, colMax = -1;
        for (std::int64_t k : keys) {
            colMin = std::min(colMin, k % stride);
            colMax = std::max(colMax, k % stride);
        }
        const std::int64_t rowMin = keys.front() / stride, rows = keys.back() / stride - rowMin + 1,
                           cols = colMax - colMin + 1;
        const std::int64_t budget = std::max<std::int64_t>(1 << 16, 32 * std::int64_t(keys.size()));
        if (rows > budget / cols) return;  // the box is large against the columns: binary search
        m_rowMin = rowMin;
        m_rows = rows;
        m_colMin = colMin;
        m_cols = cols;
        m_table.assign(std::size_t(rows * cols), -1);
        for (std::size_t q = 0; q < keys.size(); ++q)
            m_table[std::size_t((keys[q] / stride - rowMin) * cols + keys[q] % stride - colMin)] = std::int32_t(q);
    }

    /// f(q) for each q with lo <= keys[q] <= hi, ascending; lo and hi lie in one row.
    template <class F>
    void forEach(std::int64_t lo, std::int64_t hi, F&& f) const {
        if (m_table.empty()) {
            for (auto it = std::lower_bound(m_keys.begin(), m_keys.end(), lo); it != m_keys.end() && *it <= hi; ++it)
                f(std::size_t(it - m_keys.begin()));
            return;
        }
        const std::int64_t row = lo / m_stride - m_rowMin;
        if (row < 0 || row >= m_rows) return;
        const std::int32_t* line = m_table.data() + row * m_cols;
        const std::int64_t c0 = std::max<std::int64_t>(lo % m_stride - m_colMin, 0),
                           c1 = std::min<std::int64_t>(hi % m_stride - m_colMin, m_cols - 1);
        for (std::int64_t col = c0; col <= c1; ++col)
            if (line[col] >= 0) f(std::size_t(line[col]));
    }

private:
    const std::vector<std::int64_t>& m_keys;
    std::int64_t m_stride;
    std::int64_t m_rowMin = 0, m_rows = 0, m_colMin = 0, m_cols = 0;
    std::vector<std::int32_t>& m_table;  // per column of the box: its index in m_keys, or -1 (empty: search)
};

}  // namespace

void DepthGrid::computeSurface(const Particles& p, float particleRadius, double particleVolume,
                               float supportRadius) {
    splat(p, particleRadius, particleVolume);
    if (m_cols <= 0 || m_rows <= 0 || p.empty() || !m_terrain) {
        finish(true);
        return;
    }
    const double r = std::max(1e-9, double(particleRadius)), h = std::max(2.0 * r, double(supportRadius));
    // columns: a whole number to a pixel, no wider than the particle spacing, aligned with the
    // pixels' edges (pixel col covers [(col - 1/2) dx, (col + 1/2) dx])
    const int mx = std::max(1, int(std::ceil(m_dx / (2.0 * r) - 1e-6)));
    const int mz = std::max(1, int(std::ceil(m_dz / (2.0 * r) - 1e-6)));
    const double sx = double(m_dx) / mx, sz = double(m_dz) / mz;
    const double x0 = -0.5 * m_dx, z0 = -0.5 * m_dz;
    const int ncx = m_cols * mx, ncz = m_rows * mz;  // columns over the grid's pixels
    const int reach = int(std::ceil(h / std::min(sx, sz)));
    // every particle's column and height above its own ground
    std::vector<SurfaceItem>& items = m_items;
    items.clear();
    items.reserve(p.size());
    const std::int64_t stride = std::int64_t(ncx) + 2 * reach + 2;
    auto keyOf = [&](int cx, int cz) { return (std::int64_t(cz) + reach + 1) * stride + (cx + reach + 1); };
    for (std::size_t i = 0; i < p.size(); ++i) {
        const float x = p.x[i], y = p.y[i], z = p.z[i];
        if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) continue;
        const int cx = int(std::floor((x - x0) / sx)), cz = int(std::floor((z - z0) / sz));
        if (cx < -reach || cz < -reach || cx >= ncx + reach || cz >= ncz + reach) continue;
        float g;
        if (!m_terrain->sample(x, z, g)) continue;
        items.push_back({keyOf(cx, cz), x, z, y - g});
    }
    std::sort(items.begin(), items.end(), [](const SurfaceItem& a, const SurfaceItem& b) { return a.key < b.key; });
    std::vector<std::int64_t>& keys = m_keys;  // occupied columns and where their particles start
    std::vector<std::size_t>& start = m_start;
    keys.clear();
    start.clear();
    for (std::size_t k = 0; k < items.size(); ++k)
        if (k == 0 || items[k].key != items[k - 1].key) {
            keys.push_back(items[k].key);
            start.push_back(k);
        }
    start.push_back(items.size());
    // the columns read: the occupied ones and their 8 neighbours (a disordered sheet leaves
    // columns without a particle centre that its water still covers)
    // In sorted order without a sort: the keys are sorted, so the union of [k-1, k+1] over them
    // comes out sorted, and the rows above and below are that union shifted by a stride; three
    // sorted sequences merge in linear time. (Sorting the 9 x keys candidates was the pass's
    // largest cost.)
    std::vector<std::int64_t>& across = m_across;  // the union of [k - 1, k + 1]
    across.clear();
    across.reserve(keys.size() * 3);
    for (std::int64_t k : keys)
        for (std::int64_t c = k - 1; c <= k + 1; ++c)
            if (across.empty() || c > across.back()) across.push_back(c);
    std::vector<std::int64_t>& cand = m_cand;
    cand.clear();
    cand.reserve(across.size() * 3);
    {
        std::size_t a = 0, b = 0, c = 0;  // indices into across - stride, across, across + stride
        const std::size_t n = across.size();
        const std::int64_t none = std::numeric_limits<std::int64_t>::max();
        while (a < n || b < n || c < n) {
            const std::int64_t va = a < n ? across[a] - stride : none, vb = b < n ? across[b] : none,
                               vc = c < n ? across[c] + stride : none;
            const std::int64_t v = std::min(va, std::min(vb, vc));
            cand.push_back(v);
            a += va == v;
            b += vb == v;
            c += vc == v;
        }
    }
    const OccupiedColumns occupied(keys, stride, m_occupiedTable);
    const CubicSplineKernel W{float(h)};
    const double V = particleVolume;
    const double extentX = double(m_cols - 1) * m_dx, extentZ = double(m_rows - 1) * m_dz;
    std::vector<float>& colDepth = m_colDepth;
    colDepth.assign(cand.size(), 0.f);
    const std::ptrdiff_t nc = std::ptrdiff_t(cand.size());
#pragma omp parallel for schedule(dynamic, 64) if (nc >= 2048)
    for (std::ptrdiff_t c = 0; c < nc; ++c) {
        const int cx = int(cand[c] % stride) - reach - 1, cz = int(cand[c] / stride) - reach - 1;
        if (cx < 0 || cz < 0 || cx >= ncx || cz >= ncz) continue;
        const double x = x0 + (cx + 0.5) * sx, z = z0 + (cz + 0.5) * sz;
        if (x < 0.0 || z < 0.0 || x > extentX || z > extentZ) continue;
        // the particles within h across (height above their ground, horizontal distance²),
        // sorted by height: a density at height η reads only those within h of η (and the
        // images of those within h of the ground), so a deep column costs what a shallow one does
        thread_local std::vector<std::pair<float, float>> near;
        near.clear();
        float ownTop = -1.f;  // the highest particle over this column's own square
        for (int dz = -reach; dz <= reach; ++dz) {
            // the row's occupied columns within reach, in ascending order
            const std::int64_t rowMid = cand[c] + dz * stride;
            occupied.forEach(rowMid - reach, rowMid + reach, [&](std::size_t q) {
                const bool own = keys[q] == cand[c];
                for (std::size_t j = start[q]; j < start[q + 1]; ++j) {
                    const double ex = items[j].x - x, ez = items[j].z - z, rho2 = ex * ex + ez * ez;
                    if (rho2 < h * h) near.emplace_back(items[j].d, float(rho2));
                    if (own) ownTop = std::max(ownTop, items[j].d);
                }
            });
        }
        // a column over nodata reads dry (asked once the column has water: most candidates have none)
        float g;
        if (near.empty() || !m_terrain->sample(float(x), float(z), g)) continue;
        // (a shallow column's few particles are cheaper read all than sorted)
        const bool sorted = near.size() > 64;
        if (sorted) std::sort(near.begin(), near.end());
        auto density = [&](double eta) {
            double sum = 0.0;
            auto j = sorted ? std::lower_bound(near.begin(), near.end(), std::make_pair(float(eta - h), -1.f))
                            : near.begin();
            for (; j != near.end() && (!sorted || j->first < eta + h); ++j) {
                const double a = eta - j->first;
                sum += W.W(float(std::sqrt(j->second + a * a)));
            }
            for (auto m = near.begin(); m != near.end() && (!sorted || m->first < h - eta); ++m) {  // the images
                const double b = eta + m->first;
                sum += W.W(float(std::sqrt(m->second + b * b)));
            }
            return V * sum;
        };
        // up from the ground while the water holds ρ̂ >= 1/2, in steps of r, then bisection; a
        // column standing to its highest particle starts its steps there
        if (density(0.0) < 0.5) continue;
        double lo = 0.0;
        if (ownTop > r && density(ownTop) >= 0.5) lo = ownTop;
        double hi = lo + r;
        while (density(hi) >= 0.5) {
            lo = hi;
            hi += r;
        }
        for (int it = 0; it < 7; ++it) {
            const double mid = 0.5 * (lo + hi);
            (density(mid) >= 0.5 ? lo : hi) = mid;
        }
        colDepth[c] = float(0.5 * (lo + hi));
    }
    for (std::size_t c = 0; c < cand.size(); ++c) {
        if (!(colDepth[c] > 0.f)) continue;
        const int cx = int(cand[c] % stride) - reach - 1, cz = int(cand[c] / stride) - reach - 1;
        const int col = std::clamp(cx / mx, 0, m_cols - 1), row = std::clamp(cz / mz, 0, m_rows - 1);
        // a column centred on the grid's edge counts its inside half
        const double x = x0 + (cx + 0.5) * sx, z = z0 + (cz + 0.5) * sz;
        const double wx = (x < 1e-6 * sx || x > extentX - 1e-6 * sx) ? 0.5 : 1.0;
        const double wz = (z < 1e-6 * sz || z > extentZ - 1e-6 * sz) ? 0.5 : 1.0;
        m_surf[slotOf(index(col, row))] += double(colDepth[c]) * sx * sz * wx * wz;
    }
    finish(true);
}

double DepthGrid::totalVolume() const {
    double v = 0.0;
    for (const Acc& a : m_acc) v += a.vol;
    return v;
}

std::size_t DepthGrid::wetCells(float wetDepth, double* area) const {
    std::size_t n = 0;
    double a = 0.0;
    for (std::size_t k = 0; k < m_touched.size(); ++k) {
        if (m_depthT[k] >= wetDepth && m_depthT[k] > 0.f) {
            ++n;
            const std::uint32_t c = m_touched[k];
            a += cellArea(int(c % std::uint32_t(m_cols)), int(c / std::uint32_t(m_cols)));
        }
    }
    if (area) *area = a;
    return n;
}

}  // namespace gisfluid
