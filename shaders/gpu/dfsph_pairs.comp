// The step's pairs for the solves' passes (GpuDfsph::buildPairs; DfsphSolver::prepare stores
// its pairs the same way, CSR in slot order): the positions do not move during the solves, so
// the residual, velocity and viscosity passes, a dozen to a few dozen a step, read each slot's
// neighbours from this list instead of walking the 27 cells (about 7 candidates a neighbour).
// fill 0: the counts (dfsph_prepare's DfRho.w) into PairStart[0..n), and 0 at n, for the
//   exclusive scan that makes them the starts (n + 1 invocations);
// fill 1: the walk over the distinct buckets of the 27 cells, writing each slot within h (the
//   particle itself included, as the walks count it) from PairStart[k] on, in walk order.
layout(local_size_x = 128) in;
#include "dfsph.glsl"
SSBO_GRID DFSPH_RHO SSBO_PAIRS
uniform int fill;

void main() {
    uint k = globalIndex();
    if (fill == 0) {
        if (k < n) PairStart[k] = uint(DfRho[k].w);
        else if (k == n) PairStart[n] = 0u;
        return;
    }
    if (k >= n) return;
    vec3 p = SPos[k].xyz;
    uint keys[27];
    int nk = stencilKeys(cellOf(p, invH), tableMask, keys);
    float h2 = h * h;
    uint o = PairStart[k], end = PairStart[k + 1u];
    for (int q = 0; q < nk; ++q) {
        uint b = CellStart[keys[q]], e = b + CellCount[keys[q]];
        for (uint s = b; s < e; ++s) {
            vec3 d = p - SPos[s].xyz;
            if (dot(d, d) < h2 && o < end) Pair[o++] = s;
        }
    }
    // never past this slot's range, and never a hole in it: should another compilation of the
    // distance test have counted a pair at exactly h that this one does not, the slot itself
    // (whose terms are all 0) fills its place
    while (o < end) Pair[o++] = k;
}
