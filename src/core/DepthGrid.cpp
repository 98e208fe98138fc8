/// @file DepthGrid.cpp
/// Per-cell water depth by footprint splatting (see DepthGrid.h for the method and its error).
#include "gisfluid/core/DepthGrid.h"

#include <algorithm>
#include <cmath>

namespace gisfluid {

DepthGrid::DepthGrid(const Heightfield& terrain)
    : m_cols(terrain.cols()), m_rows(terrain.rows()), m_dx(terrain.dx()), m_dz(terrain.dz()) {
    const std::size_t n = std::size_t(m_cols) * std::size_t(m_rows);
    m_depth.assign(n, 0.f);
    m_speed.assign(n, 0.f);
    m_vol.assign(n, 0.0);
    m_mx.assign(n, 0.0);
    m_my.assign(n, 0.0);
    m_mz.assign(n, 0.0);
    m_isTouched.assign(n, 0);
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
    for (std::uint32_t i : m_touched) {
        m_depth[i] = 0.f;
        m_speed[i] = 0.f;
        m_vol[i] = m_mx[i] = m_my[i] = m_mz[i] = 0.0;
        m_isTouched[i] = 0;
    }
    m_touched.clear();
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
                if (!m_isTouched[c]) {
                    m_isTouched[c] = 1;
                    m_touched.push_back(std::uint32_t(c));
                }
                m_vol[c] += v;
                m_mx[c] += v * vx;
                m_my[c] += v * vy;
                m_mz[c] += v * vz;
            });
        });
    }
    std::sort(m_touched.begin(), m_touched.end());
    for (std::uint32_t c : m_touched) {
        const int col = int(c % std::uint32_t(m_cols)), row = int(c / std::uint32_t(m_cols));
        const double vol = m_vol[c];
        m_depth[c] = float(vol / cellArea(col, row));
        if (vol > 0) {
            const double ux = m_mx[c] / vol, uy = m_my[c] / vol, uz = m_mz[c] / vol;
            m_speed[c] = float(std::sqrt(ux * ux + uy * uy + uz * uz));
        }
    }
}

double DepthGrid::totalVolume() const {
    double v = 0.0;
    for (std::uint32_t c : m_touched) v += m_vol[c];
    return v;
}

std::size_t DepthGrid::wetCells(float wetDepth, double* area) const {
    std::size_t n = 0;
    double a = 0.0;
    for (std::uint32_t c : m_touched) {
        if (m_depth[c] >= wetDepth && m_depth[c] > 0.f) {
            ++n;
            a += cellArea(int(c % std::uint32_t(m_cols)), int(c / std::uint32_t(m_cols)));
        }
    }
    if (area) *area = a;
    return n;
}

}  // namespace gisfluid
