// The non-penetration guard after integration, as TerrainContact::guard: a particle outside the
// tank or below the terrain is put back a small lift inside, the velocity's component into the
// surface reflected and damped by the restitution e; each corrected particle counted once. Then
// the particles still outside the tank or under the terrain are counted, as
// TerrainContact::countBelow after the CPU's guard (Simulation's below_terrain, summed per step).
layout(local_size_x = 128) in;
SSBO_POSITIONS SSBO_VELOCITIES SSBO_GUARD_COUNTS
#include "terrain.glsl"
uniform uint n;
uniform int hasTerrain, hasBox;
uniform vec3 boxMin, boxMax;
uniform float radius, restitution;

// a lift above the surface that survives float rounding at its elevation (liftAbove)
float liftAbove(float ground) { return max(1e-3 * radius, 8.0 * abs(ground) * 1.1920929e-7); }

vec3 reflectInto(vec3 v, vec3 nrm) {
    float un = dot(v, nrm);
    return un < 0.0 ? v - (1.0 + restitution) * un * nrm : v;
}

void main() {
    uint i = globalIndex();
    if (i >= n) return;
    vec3 p = vec3(X[i], Y[i], Z[i]), v = vec3(VX[i], VY[i], VZ[i]);
    bool corrected = false;
    if (hasBox != 0) {
        for (int ax = 0; ax < 3; ++ax) {
            vec3 nrm = vec3(0.0);
            if (p[ax] < boxMin[ax]) {
                p[ax] = boxMin[ax] + liftAbove(boxMin[ax]);
                nrm[ax] = 1.0;
            } else if (p[ax] > boxMax[ax]) {
                p[ax] = boxMax[ax] - liftAbove(boxMax[ax]);
                nrm[ax] = -1.0;
            } else {
                continue;
            }
            v = reflectInto(v, nrm);
            corrected = true;
        }
    }
    float ground;
    vec3 nrm;
    bool onTerrain = hasTerrain != 0 && terrainSample(p.x, p.z, ground, nrm);
    if (onTerrain && p.y < ground) {
        p.y = ground + liftAbove(ground);
        v = reflectInto(v, nrm);
        corrected = true;
    }
    if (corrected) {
        X[i] = p.x; Y[i] = p.y; Z[i] = p.z;
        VX[i] = v.x; VY[i] = v.y; VZ[i] = v.z;
        atomicAdd(Corrected, 1u);
    }
    // x and z are final before the terrain's sample, so its ground is the one at p
    bool outside = hasBox != 0 && (any(lessThan(p, boxMin)) || any(greaterThan(p, boxMax)));
    if (outside || (onTerrain && p.y < ground)) atomicAdd(StillOutside, 1u);
}
