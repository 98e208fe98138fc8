#pragma once
/// @file Heightfield.h
/// A regular DEM grid in local metres and its height/normal by the paper's triangle split
/// (Wang et al. 2012, §4 step 1, eq. 4.1).
///
/// World frame as in the paper: x east (along DEM columns), y up, z along DEM rows (south for a
/// north-up raster). Node (col, row) lies at (col * dx, h[row][col], row * dz).
#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace gisfluid {

/// The linear map between local metres and the DEM's own CRS (map units):
///   mapX = originX + x * unitsPerMetreX,   mapY = originY + z * unitsPerMetreY.
/// For a north-up projected raster unitsPerMetreY is negative (rows go south). For a geographic
/// raster the io layer converts degrees to local metres around the DEM's centre, so the factors
/// are degrees per metre there (an equirectangular approximation, exact enough at DEM scale).
struct MapFrame {
    double originX = 0.0;           ///< map X of node (0, 0), DEM CRS units
    double originY = 0.0;           ///< map Y of node (0, 0), DEM CRS units
    double unitsPerMetreX = 1.0;    ///< map units per local metre along +x
    double unitsPerMetreY = -1.0;   ///< map units per local metre along +z
    bool geographic = false;        ///< the DEM's CRS is in degrees
    std::string crsWkt;             ///< the DEM's CRS as WKT ("" when it has none)
    /// The GDAL geotransform of the grid's pixels (DEM CRS; node (c, r) is the centre of pixel
    /// (c, r)), as the DEM reader read it (after a crop or a downsampling: of the grid read).
    /// All zero when unknown (a synthetic terrain); outputs then rebuild it from the factors.
    double geoTransform[6] = {0, 0, 0, 0, 0, 0};

    double mapX(double x) const { return originX + x * unitsPerMetreX; }
    double mapY(double z) const { return originY + z * unitsPerMetreY; }
    double localX(double mx) const { return (mx - originX) / unitsPerMetreX; }
    double localZ(double my) const { return (my - originY) / unitsPerMetreY; }
};

/// Elevation grid with spacing, origin and a nodata mask.
///
/// Nodata rule (documented in docs/architecture.md): a triangle that touches a nodata node is a
/// *hole*: there is no ground there, and a particle over it drains out of the simulation and is
/// counted in `removed_nodata`. `sample()` returns false over such a triangle.
class Heightfield {
public:
    Heightfield() = default;
    /// @param heights row-major, heights[row * cols + col], metres
    /// @param valid   same layout, 1 where the node holds an elevation, 0 for nodata; empty = all valid
    Heightfield(int cols, int rows, float dx, float dz, std::vector<float> heights,
                std::vector<std::uint8_t> valid = {});

    int cols() const { return m_cols; }
    int rows() const { return m_rows; }
    float dx() const { return m_dx; }
    float dz() const { return m_dz; }
    float extentX() const { return float(m_cols - 1) * m_dx; }
    float extentZ() const { return float(m_rows - 1) * m_dz; }
    float minHeight() const { return m_minHeight; }  ///< over valid nodes
    float maxHeight() const { return m_maxHeight; }  ///< over valid nodes
    std::size_t validNodes() const { return m_validCount; }

    float node(int col, int row) const { return m_h[std::size_t(row) * m_cols + col]; }
    bool nodeValid(int col, int row) const { return m_valid[std::size_t(row) * m_cols + col] != 0; }
    const std::vector<float>& heights() const { return m_h; }
    const std::vector<std::uint8_t>& validMask() const { return m_valid; }

    /// True when (x, z) lies inside the grid's extent (whether or not there is data there).
    bool inside(float x, float z) const {
        return x >= 0.f && z >= 0.f && x <= extentX() && z <= extentZ();
    }
    /// Nodes are pixel centres: the raster reaches half a cell beyond them. A point in that outer
    /// half cell (a click on the DEM's very edge) moves onto the edge; any other stays (inside()
    /// then says whether it is on the grid).
    void snapIntoPixels(double& x, double& z) const {
        const double hx = 0.5 * m_dx, hz = 0.5 * m_dz;
        if (x >= -hx && x < 0.0) x = 0.0;
        if (x > extentX() && x <= extentX() + hx) x = extentX();
        if (z >= -hz && z < 0.0) z = 0.0;
        if (z > extentZ() && z <= extentZ() + hz) z = extentZ();
    }
    /// The node nearest (x, z), the pixel the point lies in; false for a point off the pixels
    /// (or not finite).
    bool nearestNode(double x, double z, int& col, int& row) const {
        if (!std::isfinite(x) || !std::isfinite(z)) return false;
        col = int(std::lround(x / double(m_dx)));
        row = int(std::lround(z / double(m_dz)));
        return col >= 0 && row >= 0 && col < m_cols && row < m_rows;
    }

    /// Height of the terrain surface under (x, z) by eq. (4.1): the cell (m, n) with
    /// m = floor(x / dx), n = floor(z / dz) is split along its diagonal from Ver1 = node (m, n) to
    /// node (m+1, n+1); with the cell fractions u = (x - m dx)/dx, w = (z - n dz)/dz, triangle 1
    /// (w >= u: nodes (m,n), (m,n+1), (m+1,n+1)) or triangle 2 (w < u: nodes (m,n), (m+1,n),
    /// (m+1,n+1)) is interpolated linearly. The paper tests (z_i - z)/(x_i - x) >= 1; we compare
    /// cell fractions so that non-square cells split on their true diagonal.
    /// @param normal if given, the triangle's unit normal (pointing up, n.y > 0)
    /// @return false outside the extent or over a triangle touching nodata (a hole)
    bool sample(float x, float z, float& height, Eigen::Vector3f* normal = nullptr) const;

    /// The bed's roughness on the DEM's nodes, as Nikuradse's sand roughness k_s (m), from a
    /// roughness raster (terrain.manning_raster): row-major like the heights, NaN where the
    /// raster gave none. Empty clears it. Throws InputError on a wrong size or a negative k_s.
    void setBedRoughness(std::vector<float> ks);
    bool hasBedRoughness() const { return !m_roughness.empty(); }
    const std::vector<float>& bedRoughness() const { return m_roughness; }
    /// The share of the valid nodes the roughness map has a value at (0 without a map).
    double bedRoughnessCoverage() const;
    /// The largest k_s of the map (m; 0 without a map).
    float bedRoughnessMax() const;
    /// k_s at the node nearest (x, z) (clamped to the grid), or `fallback` where the map has none
    /// (no map, or NaN there). Nearest, not interpolated: a roughness map is land-cover classes.
    float bedRoughnessAt(float x, float z, float fallback) const {
        if (m_roughness.empty()) return fallback;
        // clamped as floats first: a NaN or a far-off coordinate never reaches the int cast
        const int c = int(std::fmin(std::fmax(std::floor(x / m_dx + 0.5f), 0.f), float(m_cols - 1)));
        const int r = int(std::fmin(std::fmax(std::floor(z / m_dz + 0.5f), 0.f), float(m_rows - 1)));
        const float ks = m_roughness[std::size_t(r) * m_cols + c];
        return ks == ks ? ks : fallback;
    }

    /// The map frame (DEM CRS <-> local metres) this grid came with.
    MapFrame frame;
    /// Where the grid came from (file name or "synthetic ..."), for messages.
    std::string sourceName;
    /// Where its bed roughness came from (a roughness raster's file name; "" = none).
    std::string bedRoughnessName;
    /// What of the source raster this grid is (for the stats): the raster's size, the first
    /// pixel read, source pixels per node (1: full resolution), and whether the window was
    /// chosen around the sources because the whole raster was over the cell budget.
    struct RasterRead {
        int sourceCols = 0, sourceRows = 0, firstCol = 0, firstRow = 0;
        double pixelsPerNode = 1.0;
        bool aroundSources = false;
    } read;

private:
    int m_cols = 0, m_rows = 0;
    float m_dx = 1.f, m_dz = 1.f;
    float m_minHeight = 0.f, m_maxHeight = 0.f;
    std::size_t m_validCount = 0;
    std::vector<float> m_h;
    std::vector<std::uint8_t> m_valid;
    std::vector<float> m_roughness;  ///< k_s per node (m), NaN = none; empty: no map
};

}  // namespace gisfluid
