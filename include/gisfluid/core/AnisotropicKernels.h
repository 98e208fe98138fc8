#pragma once
/// @file AnisotropicKernels.h
/// Anisotropic kernels for surface reconstruction (Yu & Turk 2013, "Reconstructing surfaces of
/// particle-based fluids using anisotropic kernels", ACM TOG 32(1)): each particle's kernel is
/// stretched along its neighbourhood's principal directions (a weighted PCA of the neighbours,
/// §4.1-4.2) and its centre moved towards its neighbours' weighted mean (Laplacian smoothing,
/// §4.3), so a one-particle-thick sheet becomes one flat slab and a pool's surface stays flat.
///
/// The paper's scaling k_s is chosen so that det G = 1: a kernel keeps the isotropic kernel's
/// volume (a sheet's kernel is wider along the sheet and thinner across it), with its largest
/// radius capped at maxStretch h, the reach MarchingCubes bins for. The kernel keeps unit
/// integral through det G, so a flattened kernel is denser inside its thinner support.
#include <cstddef>
#include <vector>

namespace gisfluid {

/// Parameters of Yu & Turk's construction (their names in brackets).
struct AnisotropySettings {
    /// r_i / h: the PCA and smoothing neighbourhood, the paper's 2h. Within h a thin stream's
    /// particle sees too few others (the bundled Jacksboro flood at 75 s: median 9, 17% under
    /// N_eps, whose kernels shrink to k_n h), so the stream breaks into patches and holes;
    /// within 2h (median 33, 0.9% under N_eps) it sees the stream beyond its gaps and its
    /// kernel stretches along it: one connected sheet.
    float neighbourRadius = 2.0f;
    float smoothing = 0.9f;         ///< lambda, eq. (6): x_bar = (1 - lambda) x + lambda x_w
    /// k_r, eq. (15): largest / smallest principal radius. The paper's 4 needs a lattice finer
    /// than one particle radius: at a cell of r a kernel 4 times thinner spans about one cell,
    /// and linear interpolation loses it (sheets 0.76 of their water, bubbles); 2 keeps a
    /// one-layer sheet at 0.95 of its water (test_marching_cubes, AnisotropicSurface).
    float maxRatio = 2.0f;
    int minNeighbours = 6;          ///< N_eps: below it (self included) the kernel is isotropic, scaled by k_n
    float sparseScale = 0.5f;       ///< k_n: radius of a sparse particle's kernel, a fraction of h
    /// The largest principal radius, a multiple of h (the paper's k_s keeps the kernel's volume,
    /// det G = 1; a sheet's radii are then k_r^(1/3) h along it; capped here so the blocks a
    /// particle reaches stay few)
    float maxStretch = 1.6f;
};

/// Per-particle kernels: the smoothed centres (cx, cy, cz), the symmetric dimensionless matrix
/// G = R diag(1/s_k) R^T (6 entries a particle: xx, xy, xz, yy, yz, zz; s_k <= maxStretch the
/// principal radii in units of h) whose support is |G r| < h, and det G (its density factor).
struct AnisotropicKernels {
    std::vector<float> cx, cy, cz;
    std::vector<float> g;    ///< 6 floats a particle
    std::vector<float> det;  ///< det G
    std::vector<float> reach;  ///< the largest principal radius / h (the support's reach)
    std::size_t size() const { return det.size(); }
};

/// Computes the kernels of n particles with support h (non-finite positions are copied and get
/// G = I). Parallel (OpenMP) over particles; the result does not depend on the thread count.
void computeAnisotropicKernels(const float* x, const float* y, const float* z, std::size_t n, float h,
                               const AnisotropySettings& s, AnisotropicKernels& out);

/// True when the settings are usable (every value finite and in range): neighbourRadius > 0,
/// smoothing in [0, 1], maxRatio >= 1, minNeighbours >= 1, sparseScale in (0, 1],
/// maxStretch in [1, 4].
bool validAnisotropySettings(const AnisotropySettings& s);

}  // namespace gisfluid
