// GPU surface, pass 3: each cube's case (bit i set when corner i is inside, density >= iso:
// MarchingCubesTables.h) and its triangle count from the uploaded table; one word past the
// last cube stays 0, so the scan leaves the total there.
layout(local_size_x = 128) in;
#include "surface.glsl"
SSBO_SURFACE_FIELD SSBO_SURFACE_COUNTS SSBO_SURFACE_TABLES
uniform uint nCubes;
uniform float iso;

void main() {
    uint c = globalIndex();
    if (c > nCubes) return;
    if (c == nCubes) {
        Counts[c] = 0u;
        return;
    }
    uvec3 q = uvec3(c % (dims.x - 1u), (c / (dims.x - 1u)) % (dims.y - 1u), c / ((dims.x - 1u) * (dims.y - 1u)));
    uint index = 0u;
    for (int k = 0; k < 8; ++k)
        if (Field[vertexIndex(q + uvec3(Corner[3 * k], Corner[3 * k + 1], Corner[3 * k + 2]))] >= iso) index |= 1u << k;
    uint tris = 0u;
    while (tris < 5u && Tri[int(index) * 16 + 3 * int(tris)] >= 0) ++tris;
    Counts[c] = tris;
}
