// GPU surface, pass 2 with the anisotropic kernels (Yu & Turk 2013, eq. 5; MarchingCubes.cpp's
// accumulateAniso): rho(x_v) = m 315 / (64 pi h^9) sum_j det G_j (h^2 - |G_j (x_v - c_j)|^2)^3
// over the particles whose kernel reaches x_v, about their smoothed centres c_j. The grid walked
// is built on the centres with a cell edge >= the largest reach (maxStretch h): every kernel
// reaching x_v is in the 27 cells around it. The kernels are in slot order
// (surface_kernel_slots.comp), with each one's squared reach in SPos.w: a candidate out of
// reach is rejected before its G is read.
layout(local_size_x = 128) in;
SSBO_GRID
#include "surface.glsl"
SSBO_SURFACE_FIELD SSBO_SURFACE_BOUNDS SSBO_SURFACE_BRICK_TABLE SSBO_SURFACE_SLOT_KERNELS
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
            vec4 c = SPos[s];
            vec3 d = p - c.xyz;
            if (!(dot(d, d) < c.w)) continue;
            vec4 ga = SlotKernel[2u * s], gb = SlotKernel[2u * s + 1u];
            // G's rows times d (G symmetric: xx xy xz / xy yy yz / xz yz zz)
            float g0 = ga.x * d.x + ga.y * d.y + ga.z * d.z;
            float g1 = ga.y * d.x + ga.w * d.y + gb.x * d.z;
            float g2 = ga.z * d.x + gb.x * d.y + gb.y * d.z;
            float rem = h2 - (g0 * g0 + g1 * g1 + g2 * g2);
            if (rem > 0.0) sum += gb.z * (rem * rem * rem);
        }
    }
    Field[v] = coef * sum;
}
