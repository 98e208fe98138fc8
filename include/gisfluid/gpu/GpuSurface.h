#pragma once
/// @file GpuSurface.h
/// Marching Cubes on the GPU (Lorensen & Cline 1987), on the solver's buffers: the free surface
/// the CPU's MarchingCubes extracts with SurfaceKernel::Isotropic (eq. 2.1 with the poly6
/// kernel, iso = render.iso x rho_0, the same global lattice: vertex (i, j, k) at (i, j, k) x
/// cellSize), so that a GPU frame never copies particles to the CPU. Passes:
///  1. surface_box.comp: the particles' bounding box (atomicMin/Max on order-preserving bits),
///     6 words read back: the dense lattice spans it plus the support h and one vertex;
///  2. surface_field.comp: each lattice vertex sums m W_poly6 of the particles in the 27 cells
///     of the solver's neighbour grid around it (cell edge h: every particle within h is there);
///  3. surface_cases.comp: each cube's case (corner >= iso is inside) and its triangle count
///     from the CPU's own tables (MarchingCubesTables.h, uploaded);
///  4. GpuScan: the exclusive prefix sum of the counts, the total read back (one word);
///  5. surface_emit.comp: each cube's triangles at their offsets, 3 vertices a triangle, 7
///     floats a vertex: the edge crossing by linear interpolation, the normal -grad rho from
///     central differences at both ends of the edge, interpolated (MarchingCubes.cpp's rule),
///     and the depth for the water's colours (FluidNode's rule: the height above the terrain,
///     capped by the water of the 3 x 3 columns of 4 r around the vertex, counted by
///     surface_columns.comp in a hashed table; -1 without terrain).
/// Unlike the CPU's mesh the vertices are not shared (a triangle soup); the triangles are the
/// same cases of the same tables on the same field, summed in another order (float): their
/// count, area and enclosed volume agree with the CPU's (tests/gpu/test_gpu_surface.cpp).
/// The lattice is dense over the box: a fluid spread over more than kMaxVertices lattice
/// vertices is not extracted (extract() returns 0 and skipped() is true).
#include <cstdint>
#include <vector>

#include "gisfluid/core/MarchingCubes.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/gpu/ComputeContext.h"
#include "gisfluid/gpu/ComputeProgram.h"
#include "gisfluid/gpu/GpuBuffer.h"
#include "gisfluid/gpu/GpuNeighbors.h"
#include "gisfluid/gpu/GpuScan.h"
#include "gisfluid/gpu/GpuTerrain.h"

namespace gisfluid::gpu {

class GpuSimulation;

class GpuSurface {
public:
    /// Dense lattices larger than this many vertices are skipped (a float and a word each).
    static constexpr std::uint64_t kMaxVertices = std::uint64_t(1) << 26;

    /// The isotropic surface of a simulation's particles: cell = the particle radius, support
    /// and mass the solver's, iso = isoFraction rho_0 (as viewer::surfaceSettings's defaults).
    static MarchingCubesSettings settingsFor(const SimulationConfig& config, float isoFraction = 0.5f);

    /// Throws GpuError for settings the GPU does not extract (the anisotropic kernel) or that
    /// are not positive and finite.
    /// terrain (may be null; its heights are copied) and particleRadius (<= 0: the cell size)
    /// give the depth colours.
    GpuSurface(ComputeContext& ctx, const MarchingCubesSettings& settings, const Heightfield* terrain = nullptr,
               float particleRadius = 0.f);
    /// The surface of the simulation's particles as they are now (its grid rebuilt on them).
    /// @return triangles
    std::uint32_t extract(GpuSimulation& sim);
    /// The surface of the grid's particles: a GpuNeighbors built (and bound, bindGrid()) on
    /// the current positions with a cell edge >= the settings' support radius.
    std::uint32_t extract(const GpuNeighbors& grid);

    /// The triangles: 3 x triangles() vertices of kFloatsPerVertex floats (x, y, z, nx, ny, nz,
    /// depth), world frame.
    static constexpr unsigned kFloatsPerVertex = 7;
    GLuint vertexBuffer() const { return m_vertices.id(); }
    std::uint32_t triangles() const { return m_triangles; }
    /// The fluid's box needed more than kMaxVertices lattice vertices: nothing was extracted.
    bool skipped() const { return m_skipped; }
    /// Lattice vertices of the last extraction (its dense grid).
    std::uint64_t latticeVertices() const { return m_latticeVertices; }
    /// Read-back of the triangles (tests).
    std::vector<float> downloadVertices() const;

private:
    ComputeContext& m_ctx;
    MarchingCubesSettings m_settings;
    float m_radius;
    ComputeProgram m_box, m_field, m_cases, m_columns, m_emit;
    GpuScan m_scan;
    GpuTerrain m_terrain;
    GpuBuffer m_bounds, m_tables, m_density, m_counts, m_columnCounts, m_vertices;
    std::uint32_t m_triangles = 0;
    std::uint64_t m_latticeVertices = 0;
    bool m_skipped = false;
};

}  // namespace gisfluid::gpu
