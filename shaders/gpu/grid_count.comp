// Counting sort, pass 1: each particle's bucket, and its place in it (atomic count).
layout(local_size_x = 128) in;
SSBO_POSITIONS SSBO_CELL_KEYS SSBO_CELL_RANKS SSBO_CELL_COUNTS
uniform uint n;
uniform float invH;
uniform uint tableMask;

void main() {
    uint i = globalIndex();
    if (i >= n) return;
    uint k = cellKey(cellOf(vec3(X[i], Y[i], Z[i]), invH), tableMask);
    Keys[i] = k;
    Rank[i] = atomicAdd(CellCount[k], 1u);
}
