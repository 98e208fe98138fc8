// The GPU surface's buffers (GpuSurface.h), included by its passes. Their bindings follow the
// solver's (common.glsl); each pass binds what it uses right before it runs.
#define SSBO_SURFACE_BOUNDS layout(std430, binding = 26) buffer SurfaceBounds { uint Bounds[6]; };  /* min xyz, max xyz: orderedBits */
#define SSBO_SURFACE_FIELD layout(std430, binding = 27) buffer SurfaceField { float Field[]; };  /* per lattice vertex */
#define SSBO_SURFACE_COUNTS layout(std430, binding = 11) buffer SurfaceCounts { uint Counts[]; };  /* per cube; GpuScan's ScanValues */
#define SSBO_SURFACE_TABLES layout(std430, binding = 28) buffer SurfaceTables { int Tri[4096]; int Corner[24]; int EdgeLower[12]; int EdgeAxis[12]; };
#define SSBO_SURFACE_VERTICES layout(std430, binding = 29) buffer SurfaceVertices { float Verts[]; };  /* 7 floats a vertex */
#define SSBO_SURFACE_COLUMNS layout(std430, binding = 30) buffer SurfaceColumns { uint Columns[]; };  /* particles per column */

// The water's columns for the depth colours: x, z cells of edge columnEdge (4 r), hashed with
// the grid's primes into columnMask + 1 buckets; d offsets the column.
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
