#pragma once
/// @file GpuSurface.h
/// Marching Cubes on the GPU (Lorensen & Cline 1987), on the solver's buffers: the free surface
/// the CPU's MarchingCubes extracts, with SurfaceKernel::Isotropic (eq. 2.1 with the poly6
/// kernel) or Anisotropic (below), iso = render.iso x rho_0, the same global lattice: vertex (i, j, k) at (i, j, k) x
/// cellSize), so that a GPU frame never copies particles to the CPU. Passes:
///  1. surface_box.comp: the particles' bounding box (atomicMin/Max on order-preserving bits),
///     6 words read back: the lattice spans it plus the support h and one vertex;
///  1b. (sparse lattice, the default) surface_bricks.comp: the box's lattice is cut into bricks
///     of kBrickEdge^3 cubes, and each particle marks the bricks of the cubes with a corner
///     within h of it, into an open-addressing table on the GPU (atomicCompSwap), each new
///     brick taking the next slot of the active list (atomicAdd; 2 words read back: the count
///     and the cap flag). Only the active bricks hold a field and cubes: memory and work follow
///     the wet volume, not the box (a flood a few metres deep over kilometres of DEM);
///  2. surface_field.comp: each lattice vertex (the dense box's, or the active bricks') sums
///     m W_poly6 of the particles in the 27 cells of the solver's neighbour grid around it
///     (cell edge h: every particle within h is there);
///  3. surface_cases.comp: each cube's case (corner >= iso is inside) and its triangle count
///     from the CPU's own tables (MarchingCubesTables.h, uploaded);
///  4. GpuScan: the exclusive prefix sum of the counts, the total read back (one word);
///  5. surface_emit.comp: each cube's triangles at their offsets, 3 vertices a triangle, 8
///     floats a vertex: the edge crossing by linear interpolation, the normal -grad rho from
///     central differences at both ends of the edge, interpolated (MarchingCubes.cpp's rule),
///     the depth for the water's colours (FluidNode's rule: the height above the terrain,
///     capped by the water of the 3 x 3 columns of 4 r around the vertex, counted by
///     surface_columns.comp in a hashed table; -1 without terrain) and the speed (FluidNode's
///     speed colours, key u: the mean speed of the particles in the vertex's column, or of the
///     3 x 3 around it where its own holds none, summed by the same pass from the solver's
///     velocity buffers; -1 without them), and the deepest of the depths (one word).
/// Why the sparse lattice gives the dense one's triangles: a vertex outside the active bricks
/// has no particle within h (its field is 0, as the dense lattice's is there), every cube with
/// a corner within h is in an active brick, and a vertex sums the same particles in the same
/// order on both: the same cubes give the same triangles, only in another order
/// (tests/gpu/test_gpu_surface.cpp compares them triangle by triangle).
/// Unlike the CPU's mesh the vertices are not shared (a triangle soup); the triangles are the
/// same cases of the same tables on the same field, summed in another order (float): their
/// count, area and enclosed volume agree with the CPU's (tests/gpu/test_gpu_surface.cpp).
/// With SurfaceKernel::Anisotropic (Yu & Turk 2013, the CPU's default: AnisotropicKernels.h) two
/// passes come first and the field is the anisotropic one:
///  0a. GpuNeighbors over a copy of the positions with cell edge r_i = neighbourRadius h (2 h):
///     a second grid rather than the given grid walked over 5^3 cells: the given grid's cell is
///     only known to be >= h, the counting sort is GpuNeighbors' tested code, and the 27-cell
///     walk takes 27 bucket look-ups a particle instead of 125 (it scans (6 h)^3 of particles
///     against (5 h)^3, the distance test rejects the extra ones);
///  0b. surface_aniso.comp: each particle's kernel as computeAnisotropicKernels builds it (the
///     weighted PCA of its neighbours within r_i, a float Jacobi eigen-solver, the smoothed
///     centre), its centre written into a third grid's positions, built with cell edge >=
///     maxStretch h (the largest reach); surface_kernel_slots.comp copies the kernels into
///     that grid's slot order, each one's squared reach in its SPos.w;
/// then passes 1-2 run on the centres: the box with a margin of maxStretch h, each particle
/// marking the bricks within its own reach, and surface_field_aniso.comp summing
/// det G m W_poly6(|G (x - c_j)|) of the 27 cells of the centres' grid (MarchingCubes.cpp's
/// accumulateAniso), a candidate rejected by its reach before its G is read. The isotropic passes are unchanged.
/// Limits: the sparse lattice holds at most kMaxActiveBricks bricks (a fluid whose support
/// reaches more is not extracted: extract() returns 0, skipped() is true and skipReason() says
/// why); the dense one (Lattice::Dense, the reference) at most kMaxVertices vertices.
#include <cstdint>
#include <memory>
#include <string>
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

/// The solver's velocity buffers (GL names, n floats each; 0: none), for the speed colours.
struct GpuVelocityBuffers {
    GLuint x = 0, y = 0, z = 0;
    bool present() const { return x && y && z; }
};

class GpuSurface {
public:
    /// Sparse: the active bricks only (the default). Dense: the whole box (the reference the
    /// sparse lattice is checked against; skipped over kMaxVertices).
    enum class Lattice { Sparse, Dense };
    /// Dense lattices larger than this many vertices are skipped (a float and a word each).
    static constexpr std::uint64_t kMaxVertices = std::uint64_t(1) << 26;
    /// The sparse lattice's bricks: kBrickEdge^3 cubes (and vertices) each.
    static constexpr std::uint32_t kBrickEdge = 8;
    /// Sparse lattices of more active bricks than this are skipped: 2^19 bricks are 2^28
    /// vertices, 1 GiB of field and 1 GiB of cube counts.
    static constexpr std::uint32_t kMaxActiveBricks = std::uint32_t(1) << 19;
    /// The speed per vertex is summed in whole units of this (m/s) on the GPU.
    static constexpr float kSpeedUnit = 1e-3f;

    /// The surface of a simulation's particles: cell = the particle radius, support and mass the
    /// solver's, iso = isoFraction rho_0 (as viewer::surfaceSettings's defaults), the kernel
    /// given (the anisotropic one with AnisotropySettings' defaults).
    static MarchingCubesSettings settingsFor(const SimulationConfig& config, float isoFraction = 0.5f,
                                             SurfaceKernel kernel = SurfaceKernel::Isotropic);

    /// Throws GpuError for settings that are not positive and finite (or anisotropy settings
    /// validAnisotropySettings refuses).
    /// terrain (may be null; its heights are copied) and particleRadius (<= 0: the cell size)
    /// give the depth colours.
    GpuSurface(ComputeContext& ctx, const MarchingCubesSettings& settings, const Heightfield* terrain = nullptr,
               float particleRadius = 0.f, Lattice lattice = Lattice::Sparse);
    /// The surface of the simulation's particles as they are now (the isotropic kernel: its
    /// grid rebuilt on them; the anisotropic: its positions, for the kernels' own grids), with
    /// their speeds. @return triangles
    std::uint32_t extract(GpuSimulation& sim);
    /// The surface of the grid's particles: a GpuNeighbors built (and bound, bindGrid()) on
    /// the current positions with a cell edge >= the settings' support radius; the speeds from
    /// `velocities` in the grid's particle order (none: every vertex's speed is -1).
    std::uint32_t extract(const GpuNeighbors& grid, const GpuVelocityBuffers& velocities = {});

    /// The triangles: 3 x triangles() vertices of kFloatsPerVertex floats (x, y, z, nx, ny, nz,
    /// depth, speed), world frame.
    static constexpr unsigned kFloatsPerVertex = 8;
    static constexpr unsigned kDepthFloat = 6, kSpeedFloat = 7;
    GLuint vertexBuffer() const { return m_vertices.id(); }
    std::uint32_t triangles() const { return m_triangles; }
    /// The deepest vertex depth of the last extraction (m; the kDepthFloat values, reduced on the
    /// GPU by surface_emit.comp); 0 without triangles or terrain. One word read back, at the
    /// first call after an extraction (the app's frame has waited for the GPU by then: no stall);
    /// later calls return it again.
    float deepestDepth();
    Lattice lattice() const { return m_lattice; }
    /// Nothing was extracted: the sparse lattice needed more than kMaxActiveBricks bricks (or
    /// its box more bricks than a 32-bit key names, or an axis over 10^7 cells), or the dense
    /// one more than kMaxVertices vertices (skipReason() says which, with the numbers).
    bool skipped() const { return m_skipped; }
    const std::string& skipReason() const { return m_skipReason; }
    /// Lattice vertices the last extraction evaluated: the dense box's, or the active bricks'
    /// (activeBricks() x kBrickEdge^3).
    std::uint64_t latticeVertices() const { return m_latticeVertices; }
    /// The vertices of the dense lattice over the last extraction's box (what Lattice::Dense
    /// needs), whichever lattice ran.
    std::uint64_t boxVertices() const { return m_boxVertices; }
    /// Active bricks of the last sparse extraction (past the cap: how many were found before
    /// the pass stopped); 0 on the dense lattice.
    std::uint64_t activeBricks() const { return m_activeBricks; }
    /// Read-back of the triangles (tests).
    std::vector<float> downloadVertices() const;
    /// Read-back of the last anisotropic extraction's kernels, in the grid's particle order
    /// (tests: against computeAnisotropicKernels). Empty before one.
    AnisotropicKernels downloadKernels() const;
    /// The anisotropic kernels alone (passes 0a-0c) of the grid's particles: what extract()
    /// runs first. Throws GpuError on the isotropic kernel.
    void computeKernels(const GpuNeighbors& grid);

private:
    /// m_bounds' words before the brick keys (surface.glsl's SurfaceLattice): the box (6), the
    /// brick count, the cap flag, the deepest depth.
    static constexpr unsigned kBoundsHeader = 9, kDeepestWord = 8;
    std::uint32_t skip(std::string reason);
    /// The centre grid's cell edge: just over maxStretch h, the largest reach.
    float centreCellEdge() const;
    ComputeContext& m_ctx;
    MarchingCubesSettings m_settings;
    float m_radius;
    Lattice m_lattice;
    ComputeProgram m_box, m_bricks, m_field, m_cases, m_columns, m_emit;
    /// The anisotropic kernel's passes and grids (compiled and made with that kernel only):
    /// m_kernelGrid over the positions (cell r_i), m_centreGrid over the smoothed centres (cell
    /// >= maxStretch h); m_kernels: 8 floats a particle (surface.glsl's SSBO_SURFACE_KERNELS);
    /// m_slotKernels: the same in the centre grid's slot order (SSBO_SURFACE_SLOT_KERNELS).
    bool m_anisotropic = false;
    ComputeProgram m_anisoPass, m_kernelSlots, m_fieldAniso;
    std::unique_ptr<GpuNeighbors> m_kernelGrid, m_centreGrid;
    GpuScan m_scan;
    GpuTerrain m_terrain;
    /// m_bounds: the box and the active brick list (surface.glsl's SurfaceLattice);
    /// m_brickTable: the open-addressing table of the active bricks.
    GpuBuffer m_bounds, m_brickTable, m_tables, m_density, m_counts, m_columnCounts, m_vertices, m_kernels, m_slotKernels;
    std::uint32_t m_triangles = 0;
    std::uint64_t m_latticeVertices = 0, m_boxVertices = 0, m_activeBricks = 0;
    bool m_skipped = false;
    std::string m_skipReason;
    float m_deepest = 0.f;       ///< deepestDepth(), once read back
    bool m_deepestKnown = true;  ///< m_deepest holds the last extraction's
};

}  // namespace gisfluid::gpu
