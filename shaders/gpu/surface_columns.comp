// GPU surface, depth colours: the particles per column (x, z cells of 4 r, hashed into a
// power-of-two table), as FluidNode::updateMesh counts them on the CPU; two columns sharing a
// bucket add up (rare with >= 2 n buckets).
layout(local_size_x = 128) in;
SSBO_POSITIONS
#include "surface.glsl"
SSBO_SURFACE_COLUMNS
uniform uint n;

void main() {
    uint i = globalIndex();
    if (i >= n) return;
    if (isnan(X[i] + Z[i]) || isinf(X[i] + Z[i])) return;
    atomicAdd(Columns[columnKey(X[i], Z[i], ivec2(0))], 1u);
}
