#pragma once
/// @file Footprint.h
/// Where the water has been: the DEM cells water has passed over since the tracking began (a
/// particle's 2r x 2r footprint overlapped the cell, DepthGrid's volume count), each with the
/// largest depth it held, the depth --max-depth writes (DepthGrid::computeSurface, the height of
/// the SPH surface over the ground, averaged over the cell: 0 where the water was too thin for
/// the surface, a lone particle or a sheet of drops), over the bounding box of those cells. The
/// viewer drapes it on the terrain (key w, render.footprint) as a flood map's maximum-depth
/// layer. Where a thin flow runs as scattered drops the surface shows drops, and the footprint
/// the path they took.
#include <cstddef>
#include <vector>

#include "gisfluid/core/DepthGrid.h"
#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/Particles.h"

namespace gisfluid {

/// The largest depths over a box of DEM cells (col0 .. col0 + cols - 1, row0 ..): row-major,
/// -1 where no water has been over the cell. Empty (cols = rows = 0) until water is somewhere.
struct FootprintRaster {
    int col0 = 0, row0 = 0, cols = 0, rows = 0;
    std::vector<float> maxDepth;
    float deepest = 0.f;  ///< the largest of maxDepth (m; 0 while empty)
    bool empty() const { return cols == 0 || rows == 0; }
    /// The largest depth of DEM cell (col, row) (m, >= 0); -1 where no water has been (outside
    /// the box too).
    float at(int col, int row) const {
        if (col < col0 || row < row0 || col >= col0 + cols || row >= row0 + rows) return -1.f;
        return maxDepth[std::size_t(row - row0) * std::size_t(cols) + std::size_t(col - col0)];
    }
};

class FootprintTracker {
public:
    explicit FootprintTracker(const Heightfield& terrain) : m_grid(terrain) {}
    /// Measures the depth of every cell under water from the particles (DepthGrid::
    /// computeSurface) and keeps the larger of it and what each cell held before. Cost
    /// O(particles) plus, when the box grows, O(box).
    void update(const Particles& particles, float particleRadius, double particleVolume, float supportRadius);
    /// Forgets every depth (a reset).
    void clear() { m_raster = FootprintRaster{}; }
    const FootprintRaster& raster() const { return m_raster; }

private:
    /// Grows the box to hold cells (c0, r0) .. (c1, r1), keeping what it held.
    void grow(int c0, int r0, int c1, int r1);
    DepthGrid m_grid;
    FootprintRaster m_raster;
};

}  // namespace gisfluid
