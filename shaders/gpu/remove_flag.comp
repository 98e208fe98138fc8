// What Simulation::removeLost removes, flagged for the compaction: a particle with a non-finite
// position or velocity (FlagCount[0], nan_particles), one fallen below killY or off the DEM's
// extent (FlagCount[1], removed_outside), one over a triangle with a nodata node (FlagCount[2],
// removed_nodata: the water drains through the hole). Keep[i] = 1 for the rest.
layout(local_size_x = 128) in;
SSBO_POSITIONS SSBO_VELOCITIES
#include "terrain.glsl"
#include "compact.glsl"
uniform uint n;
uniform int hasTerrain;
uniform float killY, extentX, extentZ;

bool finite(float v) { return !isnan(v) && !isinf(v); }

void main() {
    uint i = globalIndex();
    if (i >= n) return;
    float x = X[i], y = Y[i], z = Z[i];
    uint why = 3u;  // kept
    if (!finite(x) || !finite(y) || !finite(z) || !finite(VX[i]) || !finite(VY[i]) || !finite(VZ[i])) {
        why = 0u;
    } else if (y < killY) {
        why = 1u;
    } else if (hasTerrain != 0) {
        float ground;
        vec3 nrm;
        // Heightfield::inside, then Heightfield::sample
        if (!(x >= 0.0 && z >= 0.0 && x <= extentX && z <= extentZ)) why = 1u;
        else if (!terrainSample(x, z, ground, nrm)) why = 2u;
    }
    Keep[i] = why == 3u ? 1u : 0u;
    if (why != 3u) atomicAdd(FlagCount[why], 1u);
}
