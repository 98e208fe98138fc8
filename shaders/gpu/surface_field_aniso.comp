// GPU surface, pass 2 with the anisotropic kernels (Yu & Turk 2013, eq. 5; MarchingCubes.cpp's
// accumulateAniso): rho(x_v) = m 315 / (64 pi h^9) sum_j det G_j (h^2 - |G_j (x_v - c_j)|^2)^3
// over the particles whose kernel reaches x_v, about their smoothed centres c_j. The grid walked
// is built on the centres with a cell edge >= the largest reach (maxStretch h): every kernel
// reaching x_v is in the 27 cells around it. Kernel[] (surface_aniso.comp) is in particle
// order: the slot's particle is Sorted[s].
layout(local_size_x = 128) in;
SSBO_GRID
#include "surface.glsl"
SSBO_SURFACE_FIELD SSBO_SURFACE_BOUNDS SSBO_SURFACE_BRICK_TABLE SSBO_SURFACE_KERNELS
#include "surface_lattice.glsl"
uniform uint nVertices;
uniform float h;
uniform float invCellEdge;  // 1 / the grid's cell edge
uniform uint tableMask;
uniform float coef;         // m 315 / (64 pi h^9)

void main() {
    uint v = globalIndex();
    if (v >= nVertices) return;
    vec3 p = vec3(latticeCoords(v) + lo) * cell;
    uint keys[27];
    int nk = stencilKeys(cellOf(p, invCellEdge), tableMask, keys);
    float h2 = h * h, sum = 0.0;
    for (int q = 0; q < nk; ++q) {
        uint b = CellStart[keys[q]], e = b + CellCount[keys[q]];
        for (uint s = b; s < e; ++s) {
            vec3 d = p - SPos[s].xyz;
            uint o = kKernelFloats * Sorted[s];
            // G's rows times d (G symmetric)
            float g0 = Kernel[o] * d.x + Kernel[o + 1u] * d.y + Kernel[o + 2u] * d.z;
            float g1 = Kernel[o + 1u] * d.x + Kernel[o + 3u] * d.y + Kernel[o + 4u] * d.z;
            float g2 = Kernel[o + 2u] * d.x + Kernel[o + 4u] * d.y + Kernel[o + 5u] * d.z;
            float rem = h2 - (g0 * g0 + g1 * g1 + g2 * g2);
            if (rem > 0.0) sum += Kernel[o + 6u] * (rem * rem * rem);
        }
    }
    Field[v] = coef * sum;
}
