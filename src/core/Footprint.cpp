/// @file Footprint.cpp
/// The largest depth each cell has held (see Footprint.h).
#include "gisfluid/core/Footprint.h"

#include <algorithm>
#include <limits>

namespace gisfluid {

void FootprintTracker::update(const Particles& p, float particleRadius, double particleVolume, float supportRadius) {
    m_grid.computeSurface(p, particleRadius, particleVolume, supportRadius);
    const std::vector<std::uint32_t>& wet = m_grid.wetIndices();
    const std::size_t cols = std::size_t(m_grid.cols());
    int c0 = std::numeric_limits<int>::max(), r0 = c0, c1 = -1, r1 = -1;
    for (const std::uint32_t cell : wet) {  // every cell a particle's volume reached
        const int c = int(cell % cols), r = int(cell / cols);
        c0 = std::min(c0, c), c1 = std::max(c1, c), r0 = std::min(r0, r), r1 = std::max(r1, r);
    }
    if (c1 < 0) return;  // no water: nothing to keep
    grow(c0, r0, c1, r1);
    FootprintRaster& f = m_raster;
    for (std::size_t k = 0; k < wet.size(); ++k) {
        const float d = std::max(0.f, m_grid.wetDepthAt(k));
        const int c = int(wet[k] % cols), r = int(wet[k] / cols);
        float& m = f.maxDepth[std::size_t(r - f.row0) * std::size_t(f.cols) + std::size_t(c - f.col0)];
        m = std::max(m, d);
        f.deepest = std::max(f.deepest, m);
    }
}

void FootprintTracker::grow(int c0, int r0, int c1, int r1) {
    FootprintRaster& f = m_raster;
    if (!f.empty()) {
        if (c0 >= f.col0 && r0 >= f.row0 && c1 < f.col0 + f.cols && r1 < f.row0 + f.rows) return;
        c0 = std::min(c0, f.col0), r0 = std::min(r0, f.row0);
        c1 = std::max(c1, f.col0 + f.cols - 1), r1 = std::max(r1, f.row0 + f.rows - 1);
    }
    FootprintRaster g;
    g.col0 = c0, g.row0 = r0, g.cols = c1 - c0 + 1, g.rows = r1 - r0 + 1;
    g.maxDepth.assign(std::size_t(g.cols) * std::size_t(g.rows), -1.f);  // no water yet
    g.deepest = f.deepest;
    for (int r = 0; r < f.rows; ++r)
        std::copy_n(f.maxDepth.begin() + std::ptrdiff_t(std::size_t(r) * std::size_t(f.cols)), f.cols,
                    g.maxDepth.begin() + std::ptrdiff_t(std::size_t(r + f.row0 - g.row0) * std::size_t(g.cols) +
                                                        std::size_t(f.col0 - g.col0)));
    f = std::move(g);
}

}  // namespace gisfluid
