// GPU surface, pass 5: each cube's triangles at its offset (the scanned counts), 3 vertices a
// triangle, 8 floats a vertex. As MarchingCubes.cpp: the crossing by linear interpolation kept
// off the corners (1e-4), the normal -grad rho from central differences at the edge's two
// ends, interpolated along it and normalised (the edge's own direction where it vanishes).
// The 7th float is the vertex's depth for the water's colours, as FluidNode::updateMesh: its
// height above the terrain under it, capped by the water of the 3 x 3 columns around it
// (perParticle = (2r)^3 / (9 columnEdge^2) a particle); -1 without terrain there. The 8th is
// its speed, FluidNode's speed colours: the mean speed of the particles in its column, or of
// the 3 x 3 columns around it where its own holds none; -1 where those hold none, or without
// the velocities. The deepest of the depths goes to DeepestBits (the viewer's depth ramp grows
// with it): one shared atomicMax an invocation, one global atomicMax a workgroup.
layout(local_size_x = 128) in;
#include "surface.glsl"
#include "terrain.glsl"
SSBO_SURFACE_FIELD SSBO_SURFACE_COUNTS SSBO_SURFACE_TABLES SSBO_SURFACE_VERTICES SSBO_SURFACE_COLUMNS SSBO_SURFACE_BOUNDS SSBO_SURFACE_BRICK_TABLE
#include "surface_lattice.glsl"
uniform uint nCubes;
uniform float iso;
uniform int hasTerrain;
uniform int hasSpeed;
uniform float perParticle;
uniform float speedUnit;

float depthAt(vec3 p) {
    float ground;
    vec3 normal;
    if (hasTerrain == 0 || !terrainSample(p.x, p.z, ground, normal)) return -1.0;
    uint count = 0u;
    for (int dz = -1; dz <= 1; ++dz)
        for (int dx = -1; dx <= 1; ++dx) count += Columns[2u * columnKey(p.x, p.z, ivec2(dx, dz))];
    return min(max(0.0, p.y - ground), float(count) * perParticle);
}

float speedAt(vec3 p) {
    if (hasSpeed == 0) return -1.0;
    uint k = columnKey(p.x, p.z, ivec2(0));
    uint count = Columns[2u * k], sum = Columns[2u * k + 1u];
    if (count == 0u) {
        for (int dz = -1; dz <= 1; ++dz)
            for (int dx = -1; dx <= 1; ++dx) {
                uint j = columnKey(p.x, p.z, ivec2(dx, dz));
                count += Columns[2u * j];
                sum += Columns[2u * j + 1u];
            }
    }
    return count == 0u ? -1.0 : float(sum) * speedUnit / float(count);
}

// The dense lattice's cube c, or the brick's (surface_cases.comp).
ivec3 cubeCoords(uint c) {
    if (sparse != 0) return latticeCoords(c);
    return ivec3(c % (dims.x - 1u), (c / (dims.x - 1u)) % (dims.y - 1u), c / ((dims.x - 1u) * (dims.y - 1u)));
}

uint g_slot;
ivec3 g_origin;
float at(ivec3 v) { return fieldNear(g_slot, g_origin, v); }
vec3 gradient(ivec3 v) {
    return vec3(at(v + ivec3(1, 0, 0)) - at(v - ivec3(1, 0, 0)), at(v + ivec3(0, 1, 0)) - at(v - ivec3(0, 1, 0)),
                at(v + ivec3(0, 0, 1)) - at(v - ivec3(0, 0, 1)));
}

shared uint s_deepest;

// Cube c's triangles; returns the deepest of their vertices' depths (0: none above the ground).
float emitCube(uint c) {
    if (c >= nCubes) return 0.0;
    uint first = Counts[c], tris = Counts[c + 1u] - first;
    if (tris == 0u) return 0.0;
    float deepest = 0.0;
    ivec3 q = cubeCoords(c);
    g_slot = c / kBrickCells;
    g_origin = q - ivec3(localCoords(c % kBrickCells));
    uint index = 0u;
    for (int k = 0; k < 8; ++k)
        if (at(q + ivec3(Corner[3 * k], Corner[3 * k + 1], Corner[3 * k + 2])) >= iso) index |= 1u << k;
    for (uint t = 0u; t < 3u * tris; ++t) {
        int e = Tri[int(index) * 16 + int(t)];
        int l = EdgeLower[e], axis = EdgeAxis[e];
        ivec3 v0 = q + ivec3(Corner[3 * l], Corner[3 * l + 1], Corner[3 * l + 2]);
        ivec3 step = ivec3(axis == 0 ? 1 : 0, axis == 1 ? 1 : 0, axis == 2 ? 1 : 0);
        ivec3 v1 = v0 + step;
        float d0 = at(v0), d1 = at(v1);
        float s = clamp((iso - d0) / (d1 - d0), 1e-4, 1.0 - 1e-4);
        vec3 p = (vec3(v0 + lo) + s * vec3(step)) * cell;
        vec3 nrm = -((1.0 - s) * gradient(v0) + s * gradient(v1));
        float len = length(nrm);
        if (!(len > 0.0) || isinf(len)) {
            nrm = vec3(step) * (d0 > d1 ? 1.0 : -1.0);
            len = 1.0;
        }
        nrm /= len;
        uint o = 8u * (3u * first + t);
        Verts[o] = p.x; Verts[o + 1u] = p.y; Verts[o + 2u] = p.z;
        Verts[o + 3u] = nrm.x; Verts[o + 4u] = nrm.y; Verts[o + 5u] = nrm.z;
        float depth = depthAt(p);
        Verts[o + 6u] = depth;
        Verts[o + 7u] = speedAt(p);
        if (depth > deepest && !isinf(depth)) deepest = depth;  // (a NaN fails the test)
    }
    return deepest;
}

void main() {
    if (gl_LocalInvocationIndex == 0u) s_deepest = 0u;
    barrier();
    float deepest = emitCube(globalIndex());
    if (deepest > 0.0) atomicMax(s_deepest, floatBitsToUint(deepest));
    memoryBarrierShared();
    barrier();
    if (gl_LocalInvocationIndex == 0u && s_deepest != 0u) atomicMax(DeepestBits, s_deepest);
}
