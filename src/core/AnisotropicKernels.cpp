/// @file AnisotropicKernels.cpp
/// Yu & Turk 2013, §4: weighted PCA of each particle's neighbourhood and Laplacian smoothing of
/// the kernel centres. Every particle reads only its neighbours' original positions, so the
/// kernels are independent and the result does not depend on the thread count.
#include "gisfluid/core/AnisotropicKernels.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "gisfluid/core/NeighborGrid.h"

namespace gisfluid {

bool validAnisotropySettings(const AnisotropySettings& s) {
    return std::isfinite(s.neighbourRadius) && s.neighbourRadius > 0.f && std::isfinite(s.smoothing) &&
           s.smoothing >= 0.f && s.smoothing <= 1.f && std::isfinite(s.maxRatio) && s.maxRatio >= 1.f &&
           s.minNeighbours >= 1 && std::isfinite(s.sparseScale) && s.sparseScale > 0.f && s.sparseScale <= 1.f && std::isfinite(s.maxStretch) && s.maxStretch >= 1.f &&
           s.maxStretch <= 4.f;
}

void computeAnisotropicKernels(const float* x, const float* y, const float* z, std::size_t n, float h,
                               const AnisotropySettings& s, AnisotropicKernels& out) {
    out.cx.assign(x, x + n);
    out.cy.assign(y, y + n);
    out.cz.assign(z, z + n);
    out.g.assign(6 * n, 0.f);
    out.det.assign(n, 1.f);
    out.reach.assign(n, 1.f);
    for (std::size_t i = 0; i < n; ++i) out.g[6 * i] = out.g[6 * i + 3] = out.g[6 * i + 5] = 1.f;
    if (n == 0 || !(h > 0.f) || !validAnisotropySettings(s)) return;
    // the neighbour grid takes finite positions only
    std::vector<std::uint32_t> index;
    std::vector<float> fx, fy, fz;
    index.reserve(n);
    for (std::size_t i = 0; i < n; ++i)
        if (std::isfinite(x[i]) && std::isfinite(y[i]) && std::isfinite(z[i])) {
            index.push_back(std::uint32_t(i));
            fx.push_back(x[i]);
            fy.push_back(y[i]);
            fz.push_back(z[i]);
        }
    const float ri = s.neighbourRadius * h;
    CountingSortGrid grid;
    grid.build(fx.data(), fy.data(), fz.data(), fx.size(), ri);
    const float invRi = 1.f / ri;
    const double kr = s.maxRatio, lambda = s.smoothing, kn = s.sparseScale;
    const std::int64_t m = std::int64_t(index.size());
#pragma omp parallel for schedule(dynamic, 256)
    for (std::int64_t k = 0; k < m; ++k) {
        const std::size_t i = index[std::size_t(k)];
        // eq. (11)-(13) in one pass over the neighbours: w_ij = 1 - (|x_i - x_j| / r_i)^3, the
        // weighted mean x_w and covariance C = sum w (x_j - x_w)(x_j - x_w)^T / sum w, from the
        // weighted moments of d = x_j - x_i (relative: no cancellation far from the origin)
        double sw = 0, m1[3] = {0, 0, 0}, m2[6] = {0, 0, 0, 0, 0, 0};
        int count = 0;
        grid.forEachNeighbor(std::uint32_t(k), [&](std::uint32_t, float dx, float dy, float dz, float r2) {
            const double q = std::sqrt(double(r2)) * invRi;
            const double w = 1.0 - q * q * q;
            const double d[3] = {-double(dx), -double(dy), -double(dz)};  // x_j - x_i
            sw += w;
            for (int a = 0; a < 3; ++a) m1[a] += w * d[a];
            m2[0] += w * d[0] * d[0];
            m2[1] += w * d[0] * d[1];
            m2[2] += w * d[0] * d[2];
            m2[3] += w * d[1] * d[1];
            m2[4] += w * d[1] * d[2];
            m2[5] += w * d[2] * d[2];
            ++count;
        });
        const double mean[3] = {m1[0] / sw, m1[1] / sw, m1[2] / sw};
        // eq. (6): the kernel centre moves towards the weighted mean (smooths the surface)
        out.cx[i] = float(fx[std::size_t(k)] + lambda * mean[0]);
        out.cy[i] = float(fy[std::size_t(k)] + lambda * mean[1]);
        out.cz[i] = float(fz[std::size_t(k)] + lambda * mean[2]);
        float* g = &out.g[6 * i];
        if (count < s.minNeighbours) {
            // too few neighbours for a meaningful PCA (a splash drop): an isotropic kernel of
            // radius k_n h, the paper's k_n I
            const float inv = float(1.0 / kn);
            g[0] = g[3] = g[5] = inv;
            g[1] = g[2] = g[4] = 0.f;
            out.det[i] = inv * inv * inv;
            out.reach[i] = float(kn);
            continue;
        }
        Eigen::Matrix3d C;
        C(0, 0) = m2[0] / sw - mean[0] * mean[0];
        C(0, 1) = C(1, 0) = m2[1] / sw - mean[0] * mean[1];
        C(0, 2) = C(2, 0) = m2[2] / sw - mean[0] * mean[2];
        C(1, 1) = m2[3] / sw - mean[1] * mean[1];
        C(1, 2) = C(2, 1) = m2[4] / sw - mean[1] * mean[2];
        C(2, 2) = m2[5] / sw - mean[2] * mean[2];
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
        es.computeDirect(C);
        Eigen::Vector3d sig = es.eigenvalues().cwiseMax(0.0);  // ascending
        const double s1 = sig[2];
        if (!(s1 > 0.0) || !std::isfinite(s1)) continue;  // all neighbours at one point: G = I
        // eq. (15): clamp the smaller radii to s1 / k_r; then scaled to keep the kernel's volume
        // (det G = 1: as dense as the isotropic kernel, so the bulk keeps its density), the
        // largest radius capped at maxStretch h
        Eigen::Vector3d rad;
        for (int a = 0; a < 3; ++a) rad[a] = std::max(sig[a], s1 / kr) / s1;
        const double scale = std::max(std::cbrt(rad[0] * rad[1] * rad[2]), 1.0 / double(s.maxStretch));
        Eigen::Vector3d inv;
        for (int a = 0; a < 3; ++a) inv[a] = scale / rad[a];
        const Eigen::Matrix3d& R = es.eigenvectors();
        const Eigen::Matrix3d G = R * inv.asDiagonal() * R.transpose();
        g[0] = float(G(0, 0));
        g[1] = float(G(0, 1));
        g[2] = float(G(0, 2));
        g[3] = float(G(1, 1));
        g[4] = float(G(1, 2));
        g[5] = float(G(2, 2));
        out.det[i] = float(inv[0] * inv[1] * inv[2]);
        // the reach rounded up a little: |G r| < h holds within it whatever float rounding
        out.reach[i] = float(1.0001 / std::min({inv[0], inv[1], inv[2]}));
    }
}

}  // namespace gisfluid
