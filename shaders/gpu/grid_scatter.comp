// Counting sort, pass 3: each particle to its slot, CellStart[bucket] + its rank; its position
// is copied there too, so a neighbour loop reads consecutive memory.
layout(local_size_x = 128) in;
SSBO_POSITIONS SSBO_CELL_KEYS SSBO_CELL_RANKS SSBO_CELL_STARTS SSBO_SORTED SSBO_SORTED_POS
uniform uint n;

void main() {
    uint i = globalIndex();
    if (i >= n) return;
    uint slot = CellStart[Keys[i]] + Rank[i];
    Sorted[slot] = i;
    SPos[slot] = vec4(X[i], Y[i], Z[i], 0.0);
}
