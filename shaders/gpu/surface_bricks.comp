// GPU surface, sparse lattice pass: the active bricks. Each particle marks the bricks of every
// cube with a corner within h of it (the cubes q with floor((p - h) / c) - 1 <= q <=
// ceil((p + h) / c) on each axis, h grown by 1e-3 against rounding): it inserts their keys into
// the open-addressing table (atomicCompSwap on the key word, linear probing), and the invocation
// that inserts a key takes the next slot of the active list (atomicAdd) and writes the key
// there. Once the list reaches maxBricks the cap is flagged and the pass stops adding.
// anisotropic != 0: the positions are the kernels' smoothed centres and each particle reaches
// its own Kernel[] reach x h (surface_aniso.comp) instead of h.
layout(local_size_x = 128) in;
SSBO_POSITIONS
#include "surface.glsl"
SSBO_SURFACE_BOUNDS SSBO_SURFACE_BRICK_TABLE SSBO_SURFACE_KERNELS
uniform uint n;
uniform float h;
uniform int anisotropic;
uniform uint maxBricks;

void insertBrick(uint key) {
    uint s = brickHash(key);
    for (uint probe = 0u; probe <= brickMask; ++probe) {
        if (BrickTable[2u * s] == key) return;  // seen active already: no atomic needed
        uint was = atomicCompSwap(BrickTable[2u * s], kNoBrick, key);
        if (was == key) return;  // active already
        if (was == kNoBrick) {
            uint slot = atomicAdd(ActiveBricks, 1u);
            BrickTable[2u * s + 1u] = slot;
            if (slot < maxBricks) BrickKey[slot] = key;
            else BrickCapReached = 1u;
            return;
        }
        s = (s + 1u) & brickMask;
    }
    BrickCapReached = 1u;  // the table is full (never below the cap: it has 2 maxBricks entries)
}

void main() {
    uint i = globalIndex();
    if (i >= n || BrickCapReached != 0u) return;
    vec3 p = vec3(X[i], Y[i], Z[i]);
    if (any(isnan(p)) || any(isinf(p))) return;
    float reach = (anisotropic != 0 ? h * Kernel[kKernelFloats * i + 7u] : h) * 1.001;
    // the cubes, in coordinates from lo, kept inside the box's cubes 0 .. dims - 2
    ivec3 cmax = ivec3(dims) - 2;
    ivec3 q0 = clamp(ivec3(floor((p - reach) / cell)) - 1 - lo, ivec3(0), cmax);
    ivec3 q1 = clamp(ivec3(ceil((p + reach) / cell)) - lo, ivec3(0), cmax);
    uvec3 b0 = uvec3(q0) / kBrick, b1 = uvec3(q1) / kBrick;
    for (uint bz = b0.z; bz <= b1.z; ++bz)
        for (uint by = b0.y; by <= b1.y; ++by)
            for (uint bx = b0.x; bx <= b1.x; ++bx) insertBrick(brickKeyOf(uvec3(bx, by, bz)));
}
