/// @file DepthGrid.cpp
/// Per-cell water depth by footprint splatting (see DepthGrid.h for the method and its error).
#include "gisfluid/core/DepthGrid.h"

#include <algorithm>
#include <cmath>

namespace gisfluid {

DepthGrid::DepthGrid(const Heightfield& terrain)
    : m_cols(terrain.cols()), m_rows(terrain.rows()), m_dx(terrain.dx()), m_dz(terrain.dz()) {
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

void DepthGrid::compute(const Particles& p, float particleRadius, double particleVolume) {
    for (std::uint32_t c : m_touched) m_slot[c] = kDry;
    m_touched.clear();
    m_acc.clear();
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
                std::uint32_t k = m_slot[c];
                if (k == kDry) {
                    k = m_slot[c] = std::uint32_t(m_touched.size());
                    m_touched.push_back(std::uint32_t(c));
                    m_acc.emplace_back();
                }
                Acc& a = m_acc[k];
                a.vol += v;
                a.mx += v * vx;
                a.my += v * vy;
                a.mz += v * vz;
            });
        });
    }
    // Ascending cell order (deterministic output, cache-friendly consumers); slots follow.
    std::vector<std::uint32_t> order(m_touched.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = std::uint32_t(k);
    std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return m_touched[a] < m_touched[b]; });
    std::vector<std::uint32_t> cells(order.size());
    std::vector<Acc> acc(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) {
        cells[k] = m_touched[order[k]];
        acc[k] = m_acc[order[k]];
        m_slot[cells[k]] = std::uint32_t(k);
    }
    m_touched.swap(cells);
    m_acc.swap(acc);
    m_depthT.resize(m_touched.size());
    m_speedT.resize(m_touched.size());
    for (std::size_t k = 0; k < m_touched.size(); ++k) {
        const std::uint32_t c = m_touched[k];
        const int col = int(c % std::uint32_t(m_cols)), row = int(c / std::uint32_t(m_cols));
        const Acc& a = m_acc[k];
        m_depthT[k] = float(a.vol / cellArea(col, row));
        m_speedT[k] = 0.f;
        if (a.vol > 0) {
            const double ux = a.mx / a.vol, uy = a.my / a.vol, uz = a.mz / a.vol;
            m_speedT[k] = float(std::sqrt(ux * ux + uy * uy + uz * uz));
        }
    }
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
