// The reorder's gather (GpuSimulation::reorder): slot k takes the value of the particle the
// counting sort put there, Dst[k] = Src[Sorted[k]], so after it particle k sits in slot k's
// cell order. The CPU's Particles::permute with the same order (CompactNSearch's z-sort idea,
// on the grid's buckets): a pass then reads its own particle's arrays in the order it walks
// the cells, and neighbouring invocations read neighbouring memory. Copied as bits (uint), so
// one pass serves the float and the integer arrays.
layout(local_size_x = 128) in;
SSBO_SORTED
layout(std430, binding = 28) buffer PermuteSrc { uint Src[]; };
layout(std430, binding = 29) buffer PermuteDst { uint Dst[]; };
uniform uint n;

void main() {
    uint k = globalIndex();
    if (k >= n) return;
    Dst[k] = Src[Sorted[k]];
}
