// The GPU surface's buffers (GpuSurface.h), included by its passes. Their bindings follow the
// solver's (common.glsl); each pass binds what it uses right before it runs.
// SurfaceLattice: the box (min xyz, max xyz: orderedBits), then the sparse lattice's active
// bricks: their count (it keeps counting past the cap), a flag set once the cap is reached, the
// deepest vertex depth surface_emit.comp wrote (floatBitsToUint of a depth >= 0, which orders
// as the floats do), and the key of each brick (brickKey) in the order they were found.
// Coherent: the brick pass reads the flag other invocations set, to stop early.
#define SSBO_SURFACE_BOUNDS layout(std430, binding = 26) coherent buffer SurfaceLattice { uint Bounds[6]; uint ActiveBricks; uint BrickCapReached; uint DeepestBits; uint BrickKey[]; };
#define SSBO_SURFACE_FIELD layout(std430, binding = 27) buffer SurfaceField { float Field[]; };  /* per lattice vertex */
#define SSBO_SURFACE_COUNTS layout(std430, binding = 11) buffer SurfaceCounts { uint Counts[]; };  /* per cube; GpuScan's ScanValues */
#define SSBO_SURFACE_TABLES layout(std430, binding = 28) buffer SurfaceTables { int Tri[4096]; int Corner[24]; int EdgeLower[12]; int EdgeAxis[12]; };
#define SSBO_SURFACE_VERTICES layout(std430, binding = 29) buffer SurfaceVertices { float Verts[]; };  /* 8 floats a vertex */
#define SSBO_SURFACE_COLUMNS layout(std430, binding = 30) buffer SurfaceColumns { uint Columns[]; };  /* per column: particles, summed speed */
/* the active bricks' open-addressing table: 2 words an entry, the brick's key (kNoBrick: empty) and its slot */
#define SSBO_SURFACE_BRICK_TABLE layout(std430, binding = 31) buffer SurfaceBrickTable { uint BrickTable[]; };

// The water's columns for the colours: x, z cells of edge columnEdge (4 r), hashed with the
// grid's primes into columnMask + 1 buckets of two words (Columns[2 k]: the particles in it,
// Columns[2 k + 1]: their summed speed in units of speedUnit m/s); d offsets the column.
uniform float columnEdge;
uniform uint columnMask;
uint columnKey(float x, float z, ivec2 d) {
    ivec2 c = ivec2(floor(vec2(x, z) / columnEdge)) + d;
    return ((uint(c.x) * 73856093u) ^ (uint(c.y) * 83492791u)) & columnMask;
}

// A float's bits as a uint that orders as the floats do (negative ones included), so that
// atomicMin/atomicMax find the box; GpuSurface::extract turns them back.
uint orderedBits(float f) {
    uint b = floatBitsToUint(f);
    return (b & 0x80000000u) != 0u ? ~b : (b | 0x80000000u);
}

// The lattice: dims vertices from lattice index lo, vertex v = ix + dims.x (iy + dims.y iz)
// (as scalars: ComputeProgram sets int, uint and float uniforms).
uniform int loX, loY, loZ;
uniform uint dimX, dimY, dimZ;
uniform float cell;
#define lo ivec3(loX, loY, loZ)
#define dims uvec3(dimX, dimY, dimZ)
uint vertexIndex(uvec3 c) { return c.x + dims.x * (c.y + dims.y * c.z); }
uvec3 vertexCoords(uint v) { return uvec3(v % dims.x, (v / dims.x) % dims.y, v / (dims.x * dims.y)); }

// The sparse lattice (sparse != 0): the box's lattice cut into bricks of kBrick^3 cubes, brick b
// holding the field of its own vertices b kBrick + (0 .. kBrick - 1)^3 and the cubes whose
// lowest corner they are; a brick's key is its index in the box's brick grid (brickDimX x
// brickDimY x ..., over all dims vertices), and only the active bricks (those a particle's
// support reaches) have a slot: vertex and cube index slot kBrickCells + local. sparse == 0:
// the dense lattice above.
const uint kBrick = 8u;
const uint kBrickCells = kBrick * kBrick * kBrick;
const uint kNoBrick = 0xffffffffu;
uniform int sparse;
uniform uint brickDimX, brickDimY;
uniform uint brickMask;  // the table's entries - 1 (a power of two)
uint brickKeyOf(uvec3 b) { return b.x + brickDimX * (b.y + brickDimY * b.z); }
uvec3 brickOfKey(uint k) { return uvec3(k % brickDimX, (k / brickDimX) % brickDimY, k / (brickDimX * brickDimY)); }
uvec3 localCoords(uint l) { return uvec3(l % kBrick, (l / kBrick) % kBrick, l / (kBrick * kBrick)); }
uint localIndex(uvec3 l) { return l.x + kBrick * (l.y + kBrick * l.z); }
// Knuth's multiplicative hash: neighbouring bricks' keys land far apart in the table.
uint brickHash(uint key) { return (key * 2654435761u) & brickMask; }

// The anisotropic kernels (Yu & Turk 2013; surface_aniso.comp writes them, AnisotropicKernels.h
// is the CPU's construction): per particle, in the grid's particle order, its smoothed centre
// (three float buffers: the positions of the grid the field walks) and 8 floats: G's xx, xy,
// xz, yy, yz, zz (dimensionless, support |G d| < h), det G and the reach (the largest principal
// radius / h).
#define SSBO_SURFACE_CENTRES layout(std430, binding = 16) buffer CentreX { float CX[]; }; layout(std430, binding = 17) buffer CentreY { float CY[]; }; layout(std430, binding = 18) buffer CentreZ { float CZ[]; };
#define SSBO_SURFACE_KERNELS layout(std430, binding = 19) buffer AnisoKernels { float Kernel[]; };
const uint kKernelFloats = 8u;
// The same kernels in the centre grid's slot order (surface_kernel_slots.comp), two vec4 a slot:
// G's xx, xy, xz, yy, then yz, zz, det G, 0; the slot's SPos.w holds (reach h)^2, so the field
// rejects the kernels that cannot reach a vertex before it reads them. (Binding 21, the contact
// guard's counts, is rebound by that pass before it runs.)
#define SSBO_SURFACE_SLOT_KERNELS layout(std430, binding = 21) buffer AnisoSlotKernels { vec4 SlotKernel[]; };
