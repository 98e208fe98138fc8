// A neighbour list (GpuNeighbors::buildPairs): the slots within `radius` of each slot, from a
// grid of cell edge >= radius. dfsph lists its step's pairs within h once, for the solves'
// passes (the positions do not move during them); wcsph lists those within h + skin and keeps
// the list for several steps (a Verlet list: Verlet 1967) while no particle has moved half the
// skin from where it was listed, so a pair now within h is in it (GpuWcsph: the displacement
// comes back with the step's maxima, step_max.comp).
// fill 0: each slot's count into PairStart[k], and 0 at n, for the exclusive scan that makes them
//   the starts (n + 1 invocations);
// fill 1: the walk again, writing the slots in walk order from PairStart[k] on, and the slot's
//   position into LPos (the listing's positions).
layout(local_size_x = 128) in;
SSBO_GRID SSBO_PAIRS SSBO_LIST_POS
uniform uint n;
uniform float radius;
uniform float invH;  // 1 / the grid's cell edge
uniform uint tableMask;
uniform int fill;

void main() {
    uint k = globalIndex();
    if (k > n || (fill != 0 && k == n)) return;
    if (k == n) {
        PairStart[n] = 0u;
        return;
    }
    vec3 p = SPos[k].xyz;
    uint keys[27];
    int nk = stencilKeys(cellOf(p, invH), tableMask, keys);
    float r2max = radius * radius;
    uint count = 0u, o = fill != 0 ? PairStart[k] : 0u, end = fill != 0 ? PairStart[k + 1u] : 0u;
    for (int q = 0; q < nk; ++q) {
        uint b = CellStart[keys[q]], e = b + CellCount[keys[q]];
        for (uint s = b; s < e; ++s) {
            vec3 d = p - SPos[s].xyz;
            if (dot(d, d) < r2max) {
                if (fill == 0) ++count;
                else if (o < end) Pair[o++] = s;
            }
        }
    }
    if (fill == 0) {
        PairStart[k] = count;
        return;
    }
    // never past this slot's range, and never a hole in it: should another compilation of the
    // distance test count a pair at exactly the radius that this one does not, the slot itself
    // (whose terms are all 0) fills its place
    while (o < end) Pair[o++] = k;
    LPos[k] = SPos[k];
}
