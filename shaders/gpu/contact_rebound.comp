// The terrain's and the tank's rebound, eq. (4.2), as TerrainContact::applyRebound (without the
// bed friction): for each surface within R along its normal n, with d the signed distance,
//   f = [K_stiff (R - d) - K_damp (u . n)] n    (model penalty; paper: 2R - d),
// cut at 0 (the ground never pulls), added to the acceleration (K per unit mass).
layout(local_size_x = 128) in;
SSBO_POSITIONS SSBO_VELOCITIES SSBO_ACCELERATIONS
#include "terrain.glsl"
uniform uint n;
uniform int hasTerrain, hasBox, paperModel;
uniform vec3 boxMin, boxMax;
uniform float radius, kStiff, kDamp;

vec3 rebound(vec3 v, float d, vec3 nrm) {
    if (!(d < radius)) return vec3(0.0);
    float spring = paperModel != 0 ? kStiff * (2.0 * radius - d) : kStiff * (radius - d);
    return max(0.0, spring - kDamp * dot(v, nrm)) * nrm;
}

void main() {
    uint i = globalIndex();
    if (i >= n) return;
    vec3 p = vec3(X[i], Y[i], Z[i]), v = vec3(VX[i], VY[i], VZ[i]);
    vec3 a = vec3(0.0);
    float ground;
    vec3 nrm;
    // Step 1: T_i straight below X_i, on the triangle of eq. (4.1); Step 2: d = y_i - T_i.y
    if (hasTerrain != 0 && terrainSample(p.x, p.z, ground, nrm)) a += rebound(v, p.y - ground, nrm);
    if (hasBox != 0) {
        a += rebound(v, p.x - boxMin.x, vec3(1.0, 0.0, 0.0));
        a += rebound(v, boxMax.x - p.x, vec3(-1.0, 0.0, 0.0));
        a += rebound(v, p.y - boxMin.y, vec3(0.0, 1.0, 0.0));
        a += rebound(v, boxMax.y - p.y, vec3(0.0, -1.0, 0.0));
        a += rebound(v, p.z - boxMin.z, vec3(0.0, 0.0, 1.0));
        a += rebound(v, boxMax.z - p.z, vec3(0.0, 0.0, -1.0));
    }
    AX[i] += a.x;
    AY[i] += a.y;
    AZ[i] += a.z;
}
