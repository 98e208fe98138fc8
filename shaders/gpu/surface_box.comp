// GPU surface, pass 1: the particles' bounding box (GpuSurface.h).
layout(local_size_x = 128) in;
SSBO_POSITIONS
#include "surface.glsl"
SSBO_SURFACE_BOUNDS
uniform uint n;

void main() {
    uint i = globalIndex();
    if (i >= n) return;
    vec3 p = vec3(X[i], Y[i], Z[i]);
    if (any(isnan(p)) || any(isinf(p))) return;
    for (int a = 0; a < 3; ++a) {
        atomicMin(Bounds[a], orderedBits(p[a]));
        atomicMax(Bounds[3 + a], orderedBits(p[a]));
    }
}
