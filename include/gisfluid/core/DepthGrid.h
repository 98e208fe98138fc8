#pragma once
/// @file DepthGrid.h
/// Water depth per DEM cell from the particles: the quantity flood maps show (HEC-RAS,
/// LISFLOOD-FP and ANUGA report a cell-average depth per raster cell).
///
/// Cells are the DEM's pixels: the Heightfield's node (col, row) is the centre of pixel
/// (col, row), which covers x in [(col - 1/2) dx, (col + 1/2) dx], z likewise (clipped to the
/// grid's extent [0, (cols-1) dx] x [0, (rows-1) dz] for the border pixels, whose inside part is
/// half or a quarter of a pixel).
///
/// Method (volume per area): every particle stands for a column of water of its rest volume
/// V = (2r)^3 with a square footprint 2r x 2r centred under it. The footprint is split among the
/// pixels it overlaps in proportion to the overlap area, so volume is conserved exactly; the
/// depth of a pixel is the water volume over it divided by its (inside) area:
///     depth(c, r) = sum_i V * overlap_i(c, r) / area(c, r),
/// i.e. the height of the water surface above the terrain, averaged over the cell. The water
/// surface elevation is terrain + depth. The cell velocity is the volume-weighted mean
/// velocity of the same particles; its magnitude is the cell speed.
///
/// Error (docs/gis-outputs.md): for still water the estimate is exact up to the footprint
/// spread at the water's edge: a flat-bottom pool of depth H at rest spacing gives H in every
/// cell whose pixel it covers (to float rounding; tests/unit/test_depth_grid.cpp), and after
/// settling under SPH the interior cells stay within a few per cent of H (sloshing moves volume
/// between cells; the total over the pool stays exact). The depth counts rest volume: a
/// compressed particle (WCSPH, about g H / c^2, 1-2 %) still counts its rest volume, so the
/// depth is that of the incompressible water the particles stand for. A flow narrower than a
/// cell is averaged over the cell, as in any raster model.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/Particles.h"

namespace gisfluid {

class DepthGrid {
public:
    /// A grid of terrain.cols() x terrain.rows() cells (the DEM's pixels), all dry.
    explicit DepthGrid(const Heightfield& terrain);

    /// Recomputes depth and velocity from the particles (positions in local metres).
    /// @param particleRadius r: footprint half-width (m)
    /// @param particleVolume the volume a particle stands for (m^3), normally (2r)^3
    /// Cost O(particles + cells touched last time); the grid is never swept in full.
    void compute(const Particles& particles, float particleRadius, double particleVolume);

    int cols() const { return m_cols; }
    int rows() const { return m_rows; }
    std::size_t index(int col, int row) const { return std::size_t(row) * m_cols + col; }

    /// Depth of cell (col, row) in metres: water volume over the cell / the cell's area.
    float depth(int col, int row) const { return m_depth[index(col, row)]; }
    /// Magnitude of the volume-weighted mean velocity in the cell (m/s); 0 when dry.
    float speed(int col, int row) const { return m_speed[index(col, row)]; }
    const std::vector<float>& depths() const { return m_depth; }
    const std::vector<float>& speeds() const { return m_speed; }
    /// The cells that hold water after the last compute() (row-major indices, each once).
    const std::vector<std::uint32_t>& wetIndices() const { return m_touched; }

    /// Area of the part of pixel (col, row) inside the grid's extent (m^2).
    double cellArea(int col, int row) const;
    /// Sum of the depth x area over all cells (m^3): the particles' volume over the grid.
    double totalVolume() const;
    /// Number of cells with depth >= wetDepth, and their area (m^2).
    std::size_t wetCells(float wetDepth, double* area = nullptr) const;

private:
    int m_cols = 0, m_rows = 0;
    float m_dx = 1.f, m_dz = 1.f;
    std::vector<float> m_depth, m_speed;
    std::vector<double> m_vol, m_mx, m_mz, m_my;  // accumulators (volume, momentum x vol)
    std::vector<std::uint32_t> m_touched;
    std::vector<std::uint8_t> m_isTouched;
};

}  // namespace gisfluid
