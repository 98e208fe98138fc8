// The Manning bed's column depths, pass 1: each particle counted into its column's slot
// (atomicCompSwap claims an empty slot for a key, linear probing past other keys, then
// atomicAdd). Integer counts, so the sum is exact in any order; the CPU adds V / s^2 per
// particle in float.
layout(local_size_x = 128) in;
SSBO_POSITIONS
#include "columns.glsl"
uniform uint n;

void main() {
    uint i = globalIndex();
    if (i >= n) return;
    uint key = columnKey(X[i], Z[i]);
    if (key == 0u) return;
    uint h = columnSlot(key);
    for (;;) {
        uint prev = atomicCompSwap(ColKey[h], 0u, key);
        if (prev == 0u || prev == key) break;
        h = (h + 1u) & colMask;
    }
    atomicAdd(ColCount[h], 1u);
}
