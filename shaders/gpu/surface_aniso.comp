// GPU surface, anisotropic kernels (Yu & Turk 2013, §4; AnisotropicKernels.cpp is the CPU's
// same construction, in double): for each particle i, the neighbours within r_i =
// neighbourRadius h, from the 27 cells of a grid of cell edge >= r_i built on the positions;
// weights w = 1 - (|d| / r_i)^3 (eq. 11), the weighted mean and covariance (eq. 12-13) from the
// weighted moments of d = x_j - x_i (relative to x_i: no cancellation far from the origin, so
// float holds them), the centre x_i + lambda mean (eq. 6); below N_eps neighbours (self
// included) the isotropic k_n kernel; else the eigen-decomposition of C (cyclic Jacobi: robust
// for the degenerate spectra a sheet, a line or a ball have), the radii clamped to s1 / k_r
// (eq. 15), scaled to det G = 1 with the largest radius capped at maxStretch h, and
// G = R diag(1 / s_k) R^T. A non-finite position keeps G = I, det 1, reach 1, its centre itself.
layout(local_size_x = 128) in;
SSBO_POSITIONS SSBO_CELL_COUNTS SSBO_CELL_STARTS SSBO_SORTED_POS
#include "surface.glsl"
#include "eigen3.glsl"
SSBO_SURFACE_CENTRES SSBO_SURFACE_KERNELS
uniform uint n;
uniform float neighbourRadius;  // r_i (m)
uniform float invCellEdge;      // 1 / the grid's cell edge (>= r_i)
uniform uint tableMask;
uniform float smoothing;        // lambda
uniform float maxRatio;         // k_r
uniform int minNeighbours;      // N_eps
uniform float sparseScale;      // k_n
uniform float maxStretch;

void writeKernel(uint i, vec3 c, mat3 g, float det, float reach) {
    CX[i] = c.x;
    CY[i] = c.y;
    CZ[i] = c.z;
    uint o = kKernelFloats * i;
    Kernel[o] = g[0][0];
    Kernel[o + 1u] = g[1][0];
    Kernel[o + 2u] = g[2][0];
    Kernel[o + 3u] = g[1][1];
    Kernel[o + 4u] = g[2][1];
    Kernel[o + 5u] = g[2][2];
    Kernel[o + 6u] = det;
    Kernel[o + 7u] = reach;
}

void main() {
    uint i = globalIndex();
    if (i >= n) return;
    vec3 x = vec3(X[i], Y[i], Z[i]);
    if (any(isnan(x)) || any(isinf(x))) {
        writeKernel(i, x, mat3(1.0), 1.0, 1.0);
        return;
    }
    uint keys[27];
    int nk = stencilKeys(cellOf(x, invCellEdge), tableMask, keys);
    float ri2 = neighbourRadius * neighbourRadius, invRi = 1.0 / neighbourRadius;
    float sw = 0.0;
    vec3 m1 = vec3(0.0);
    vec3 m2d = vec3(0.0), m2o = vec3(0.0);  // xx yy zz, xy xz yz
    int count = 0;
    for (int qk = 0; qk < nk; ++qk) {
        uint b = CellStart[keys[qk]], e = b + CellCount[keys[qk]];
        for (uint s = b; s < e; ++s) {
            vec3 d = SPos[s].xyz - x;
            float r2 = dot(d, d);
            if (!(r2 < ri2)) continue;
            float q = sqrt(r2) * invRi;
            float w = 1.0 - q * q * q;
            sw += w;
            m1 += w * d;
            m2d += w * d * d;
            m2o += w * vec3(d.x * d.y, d.x * d.z, d.y * d.z);
            ++count;
        }
    }
    vec3 mean = m1 / sw;
    vec3 centre = x + smoothing * mean;
    if (count < minNeighbours) {
        float inv = 1.0 / sparseScale;
        writeKernel(i, centre, mat3(inv), inv * inv * inv, sparseScale);
        return;
    }
    vec3 cd = m2d / sw - mean * mean;
    vec3 co = m2o / sw - vec3(mean.x * mean.y, mean.x * mean.z, mean.y * mean.z);
    mat3 a = mat3(cd.x, co.x, co.y, co.x, cd.y, co.z, co.y, co.z, cd.z);
    mat3 v;
    jacobiEigen(a, v);
    vec3 sig = max(vec3(a[0][0], a[1][1], a[2][2]), vec3(0.0));
    float s1 = max(sig.x, max(sig.y, sig.z));
    if (!(s1 > 0.0) || isinf(s1)) {  // all neighbours at one point: G = I
        writeKernel(i, centre, mat3(1.0), 1.0, 1.0);
        return;
    }
    vec3 rad = max(sig, vec3(s1 / maxRatio)) / s1;
    float scale = max(pow(rad.x * rad.y * rad.z, 1.0 / 3.0), 1.0 / maxStretch);
    vec3 inv = scale / rad;
    mat3 g = v * mat3(inv.x, 0.0, 0.0, 0.0, inv.y, 0.0, 0.0, 0.0, inv.z) * transpose(v);
    // the reach rounded up a little, as the CPU's: |G d| < h holds within it whatever rounding
    writeKernel(i, centre, g, inv.x * inv.y * inv.z, 1.0001 / min(inv.x, min(inv.y, inv.z)));
}
