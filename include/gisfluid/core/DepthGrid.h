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
/// Two measures. computeSurface(), what the result rasters use: the height of the SPH water
/// surface over the ground, averaged over the cell (see there). compute(), the volume count:
/// every particle stands for a column of water of its rest volume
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
    /// Cost O(particles + cells wet last time); the grid is never swept in full.
    void compute(const Particles& particles, float particleRadius, double particleVolume);

    /// Recomputes depth from the SPH water surface, the way a flood model means depth: on a
    /// lattice of columns (spacing the particle spacing 2r or less, a whole number of them to a
    /// cell) the column's depth is the height above the ground up to which the interpolated
    /// density ρ̂(η) = Σ_j V [W(|x - x_j|) + W(|x - x_j'|)] stays >= 1/2 (x_j' the particle
    /// mirrored in the ground, the ground's share for the water actually present, as the
    /// solver's boundary density counts a full lattice); the cell's depth is the mean of its
    /// columns' depths. Water on the rest lattice reads its nominal surface (the top layer + r);
    /// a lone particle (ρ̂ <= 0.46) reads dry, a sheet one particle thick about 2r. Heights are measured along the vertical from each particle's
    /// own ground (terrain-following), spray detached from the ground's water does not count.
    /// Velocity and volume as compute(). Cost O(particles) (the columns within h of a
    /// particle), never a grid sweep.
    /// @param supportRadius h of the cubic spline the solver uses (m)
    void computeSurface(const Particles& particles, float particleRadius, double particleVolume,
                        float supportRadius);

    int cols() const { return m_cols; }
    int rows() const { return m_rows; }
    std::size_t index(int col, int row) const { return std::size_t(row) * m_cols + col; }

    /// Depth of cell (col, row) in metres: water volume over the cell / the cell's area.
    float depth(int col, int row) const { return depthOfCell(index(col, row)); }
    /// Magnitude of the volume-weighted mean velocity in the cell (m/s); 0 when dry.
    float speed(int col, int row) const { return speedOfCell(index(col, row)); }
    float depthOfCell(std::size_t cell) const {
        const std::uint32_t k = m_slot[cell];
        return k == kDry ? 0.f : m_depthT[k];
    }
    float speedOfCell(std::size_t cell) const {
        const std::uint32_t k = m_slot[cell];
        return k == kDry ? 0.f : m_speedT[k];
    }
    /// The cells that hold water after the last compute() (row-major indices, ascending, each
    /// once); wetDepthAt(k) / wetSpeedAt(k) are the depth and speed of the k-th of them.
    const std::vector<std::uint32_t>& wetIndices() const { return m_touched; }
    float wetDepthAt(std::size_t k) const { return m_depthT[k]; }
    float wetSpeedAt(std::size_t k) const { return m_speedT[k]; }

    /// Area of the part of pixel (col, row) inside the grid's extent (m^2).
    double cellArea(int col, int row) const;
    /// Sum of the depth x area over all cells (m^3): the particles' volume over the grid.
    double totalVolume() const;
    /// Number of cells with depth >= wetDepth, and their area (m^2).
    std::size_t wetCells(float wetDepth, double* area = nullptr) const;

private:
    static constexpr std::uint32_t kDry = 0xffffffffu;
    struct Acc {
        double vol = 0, mx = 0, my = 0, mz = 0;  // volume, volume x velocity
    };
    void splat(const Particles& p, float particleRadius, double particleVolume);
    std::uint32_t slotOf(std::size_t cell);
    void finish(bool surface);

    const Heightfield* m_terrain = nullptr;
    int m_cols = 0, m_rows = 0;
    float m_dx = 1.f, m_dz = 1.f;
    std::vector<double> m_surf;  // per wet cell: Σ column depth x column area (computeSurface)
    // Memory: 4 bytes a DEM cell (the slot), the rest per wet cell only.
    std::vector<std::uint32_t> m_slot;     // per cell: index into the per-wet-cell arrays, or kDry
    std::vector<std::uint32_t> m_touched;  // per wet cell: its cell index
    std::vector<Acc> m_acc;
    std::vector<float> m_depthT, m_speedT;
    // computeSurface's working arrays, rebuilt each call and kept for their capacity (the pass
    // runs every recorded frame)
    struct SurfaceItem {
        std::int64_t key;  // the particle's column
        float x, z, d;     // where it is, and its height above its own ground
    };
    std::vector<SurfaceItem> m_items;
    std::vector<std::int64_t> m_keys, m_across, m_cand;  // occupied, their row unions, candidates
    std::vector<std::size_t> m_start;                    // each occupied column's first item
    std::vector<std::int32_t> m_occupiedTable;           // OccupiedColumns's table
    std::vector<float> m_colDepth;                       // each candidate's depth
};

}  // namespace gisfluid
