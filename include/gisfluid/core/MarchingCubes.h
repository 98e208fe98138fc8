#pragma once
/// @file MarchingCubes.h
/// Free-surface extraction from particles (Wang et al. 2012 §5; Lorensen & Cline 1987).
/// The density field of eq. (2.1), rho(x) = sum_j m W_poly6(x - x_j, h), lives on the grid
/// vertices within h of some particle (sparse blocks, never the whole bounding box), and is
/// summed exactly only in a narrow band around the iso-surface: a cheap lower bound proves the
/// deep interior inside first (the mesh is identical to summing every vertex). Cells are
/// triangulated with the 256-case tables, edge crossings by linear interpolation, vertex
/// normals from central differences of the density, and every edge vertex is shared by the
/// triangles around it (an indexed mesh, no duplicates). The density and the triangulation
/// run in parallel with OpenMP; the result does not depend on the thread count.
/// With SurfaceKernel::Anisotropic each particle's term is Yu & Turk's (2013) anisotropic kernel
/// det(G) m W_poly6(|G (x - x_bar_j)|) about its smoothed centre x_bar_j (AnisotropicKernels.h):
/// a one-layer sheet becomes one slab whose thickness follows the water it holds.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "gisfluid/core/AnisotropicKernels.h"

namespace gisfluid {

/// The kernel of the surface's density field (scene key render.surface_kernel).
enum class SurfaceKernel { Isotropic, Anisotropic };

/// An indexed triangle mesh: positions and normals as xyz triples, three indices a triangle,
/// counter-clockwise seen from outside the fluid (normals point out of the fluid).
struct SurfaceMesh {
    std::vector<float> positions;
    std::vector<float> normals;
    std::vector<std::uint32_t> indices;
    std::size_t vertexCount() const { return positions.size() / 3; }
    std::size_t triangleCount() const { return indices.size() / 3; }
    void clear() { positions.clear(); normals.clear(); indices.clear(); }
};

struct MarchingCubesSettings {
    float cellSize = 0.5f;       ///< grid cell edge (m); about one particle radius
    float supportRadius = 2.0f;  ///< h of the poly6 kernel used for the field (m)
    float particleMass = 1.0f;   ///< m_j (kg)
    float isoDensity = 500.0f;   ///< iso-surface density (kg/m^3), paper eq. (5.1) made configurable
    /// Sum the field exactly only near the iso-surface: a cheap lower bound (the particles
    /// within 0.65 h) proves the deep interior inside first. The mesh is identical to the full
    /// extraction (false: every stored vertex summed exactly, the reference).
    bool narrowBand = true;
    /// The narrow band runs only when at least this fraction of the blocks is estimated to be
    /// interior (below it the bound costs more than it saves: thin or small fluids); 0: always.
    float narrowBandMinInterior = 0.3f;
    /// Isotropic: eq. (2.1) as the paper has it. Anisotropic: Yu & Turk's kernels (the narrow
    /// band's lower bound assumes the isotropic kernel, so it does not run).
    SurfaceKernel kernel = SurfaceKernel::Isotropic;
    AnisotropySettings anisotropy;
};

/// Reusable extractor: buffers are kept between calls (splashsurf's `_inplace` habit), so a
/// per-frame rebuild does not reallocate once the fluid's size is steady.
class MarchingCubes {
public:
    struct Stats {
        std::size_t verticesSampled = 0;  ///< grid vertices whose full density was summed (> 0)
        std::size_t verticesBounded = 0;  ///< grid vertices proved inside by the lower bound only
                                          ///< (narrow band; 0 for the full extraction)
        std::size_t cellsVisited = 0;     ///< cells of the 8^3 blocks that the surface crosses
                                          ///< (those classified against the 256-case table)
        std::size_t triangles = 0;
    };

    explicit MarchingCubes(const MarchingCubesSettings& settings);
    const MarchingCubesSettings& settings() const { return m_settings; }

    /// Extracts the iso-surface of n particles at (x[i], y[i], z[i]) into `out` (cleared first).
    /// Non-finite positions are skipped; invalid settings (cellSize, supportRadius,
    /// particleMass or isoDensity not positive and finite, or supportRadius over 64 cells)
    /// give an empty mesh.
    void extract(const float* x, const float* y, const float* z, std::size_t n, SurfaceMesh& out);

    const Stats& lastStats() const { return m_stats; }

private:
    MarchingCubesSettings m_settings;
    Stats m_stats;
    struct Impl;
    std::shared_ptr<Impl> m_impl;
};

}  // namespace gisfluid
