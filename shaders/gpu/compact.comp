// Stream compaction, the scatter: a kept particle's value to its place among the kept,
// Offset[i] (the exclusive scan of the keep flags), so the order of the kept is kept. The
// values are copied as bits (uint), so one pass serves the float and the integer arrays.
layout(local_size_x = 128) in;
#include "compact.glsl"
layout(std430, binding = 28) buffer CompactSrc { uint Src[]; };
layout(std430, binding = 29) buffer CompactDst { uint Dst[]; };
uniform uint n;

void main() {
    uint i = globalIndex();
    if (i >= n) return;
    if (Keep[i] != 0u) Dst[Offset[i]] = Src[i];
}
