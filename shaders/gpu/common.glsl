// Shared by every compute pass (ComputeProgram puts it after the #version line).
// Buffers are structure-of-arrays, as the CPU's Particles; each has one fixed binding. A pass
// names the ones it uses (a declared block counts against the 16 blocks a compute shader may
// have, used or not), e.g. SSBO_POSITIONS.
#define SSBO_POSITIONS layout(std430, binding = 0) buffer PosX { float X[]; }; layout(std430, binding = 1) buffer PosY { float Y[]; }; layout(std430, binding = 2) buffer PosZ { float Z[]; };
#define SSBO_CELL_KEYS layout(std430, binding = 3) buffer CellKeys { uint Keys[]; };  /* bucket of particle i */
#define SSBO_CELL_RANKS layout(std430, binding = 4) buffer CellRanks { uint Rank[]; };  /* i's place in its bucket */
#define SSBO_CELL_COUNTS layout(std430, binding = 5) buffer CellCounts { uint CellCount[]; };
#define SSBO_CELL_STARTS layout(std430, binding = 6) buffer CellStarts { uint CellStart[]; };  /* exclusive scan of counts */
#define SSBO_SORTED layout(std430, binding = 7) buffer SortedIndex { uint Sorted[]; };  /* particle of slot k */
#define SSBO_SORTED_POS layout(std430, binding = 8) buffer SortedPos { vec4 SPos[]; };  /* its position, slot order */
#define SSBO_DENSITY layout(std430, binding = 9) buffer Densities { float Density[]; };
#define SSBO_NEIGHBOUR_COUNT layout(std430, binding = 10) buffer NeighbourCounts { uint NeighbourCount[]; };
#define SSBO_SCAN layout(std430, binding = 11) buffer ScanValues { uint ScanData[]; }; layout(std430, binding = 12) buffer ScanBlockSums { uint ScanSums[]; };
#define SSBO_VELOCITIES layout(std430, binding = 13) buffer VelX { float VX[]; }; layout(std430, binding = 14) buffer VelY { float VY[]; }; layout(std430, binding = 15) buffer VelZ { float VZ[]; };
#define SSBO_PRESSURE layout(std430, binding = 16) buffer Pressures { float Pressure[]; };
#define SSBO_ACCELERATIONS layout(std430, binding = 17) buffer AccX { float AX[]; }; layout(std430, binding = 18) buffer AccY { float AY[]; }; layout(std430, binding = 19) buffer AccZ { float AZ[]; };
#define SSBO_TERRAIN layout(std430, binding = 20) buffer TerrainHeights { float TerrainH[]; };  /* row-major, NaN = nodata */
#define SSBO_GUARD_COUNTS layout(std430, binding = 21) buffer GuardCounts { uint Corrected; uint StillOutside; };  /* contact_guard.comp */
#define SSBO_BOUNDARY_TABLE layout(std430, binding = 22) buffer BoundaryTable { float PhiT[1025]; float SlopeT[1025]; };
#define SSBO_BOUNDARY_ACC layout(std430, binding = 23) buffer BoundaryAccs { vec4 BAcc[]; };  /* the wall's pressure push */
#define SSBO_RHO_TOTAL layout(std430, binding = 24) buffer RhoTotals { float RhoTotal[]; };  /* with the boundary's share */
/* wcsph's neighbour data in slot order (wcsph_pressure.comp writes them, wcsph_forces.comp reads
   them where its walk finds the neighbour): the velocity and p / rho^2, and rho */
#define SSBO_SLOT_NEIGHBOURS layout(std430, binding = 47) buffer SlotNeighbours { vec4 SNbr[]; }; layout(std430, binding = 48) buffer SlotRho { float SRho[]; };
#define SSBO_STEP_MAX layout(std430, binding = 25) buffer StepMaxima { uint StepMax[8]; };  /* max |v|^2, |a|^2, rho bits; clamp counts; max displacement^2 bits */
/* A neighbour list in slot order (CSR): slot k's neighbours are the slots
   Pair[PairStart[k] .. PairStart[k + 1]), in the order of the 27-cell walk that listed them
   (dfsph's pairs within h for one step; wcsph's within h + skin for several) */
#define SSBO_PAIRS layout(std430, binding = 49) buffer PairStarts { uint PairStart[]; }; layout(std430, binding = 50) buffer PairList { uint Pair[]; };
/* wcsph's list: the slots' positions when it was built (the displacement since bounds its use) */
#define SSBO_LIST_POS layout(std430, binding = 51) buffer ListPos { vec4 LPos[]; };
/* The 27-cell walk: the grid and the slot-order positions. */
#define SSBO_GRID SSBO_CELL_COUNTS SSBO_CELL_STARTS SSBO_SORTED SSBO_SORTED_POS

const float kPi = 3.14159265358979;

// Work groups beyond 65535 fold into y (ComputeProgram::run); this unfolds them. A macro, since
// gl_WorkGroupSize exists only after the pass's own layout(local_size_x) line.
uint groupIndex() { return gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x; }
#define globalIndex() (groupIndex() * gl_WorkGroupSize.x + gl_LocalInvocationID.x)

// The grid: cells of edge h (the kernel support), so every neighbour within h is in the 27
// cells around a particle's; cells hash into a power-of-two table (Teschner et al. 2003's
// primes), so the grid needs no bounding box and its memory follows the particle count.
ivec3 cellOf(vec3 p, float invH) { return ivec3(floor(p * invH)); }
uint cellKey(ivec3 c, uint tableMask) {
    return ((uint(c.x) * 73856093u) ^ (uint(c.y) * 19349663u) ^ (uint(c.z) * 83492791u)) & tableMask;
}

// Cubic spline of support h, as CubicSplineKernel (Kernels.h; Monaghan 1992):
// W = k (6q^3 - 6q^2 + 1) for q <= 1/2, 2k (1 - q)^3 for q <= 1, k = 8 / (pi h^3).
float cubicW(float r, float h) {
    float q = r / h;
    float k = 8.0 / (kPi * h * h * h);
    if (q >= 1.0) return 0.0;
    if (q <= 0.5) return k * (6.0 * q * q * q - 6.0 * q * q + 1.0);
    float d = 1.0 - q;
    return k * 2.0 * d * d * d;
}

// g with grad W = g x for the cubic spline (CubicSplineKernel::gradFactor): 0 at r = 0.
float cubicGradFactor(float r, float h) {
    float q = r / h;
    if (q >= 1.0 || r <= 1e-9 * h) return 0.0;
    float l = 48.0 / (kPi * h * h * h);
    float gradq = 1.0 / (h * r);
    if (q <= 0.5) return l * q * (3.0 * q - 2.0) * gradq;
    float d = 1.0 - q;
    return -l * d * d * gradq;
}

// The distinct buckets of the 27 cells around c (two cells may share a bucket: visiting it
// twice would count its particles twice). @return how many
int stencilKeys(ivec3 c, uint tableMask, out uint keys[27]) {
    int nk = 0;
    for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz)
            for (int dx = -1; dx <= 1; ++dx) {
                uint k = cellKey(c + ivec3(dx, dy, dz), tableMask);
                bool seen = false;
                for (int q = 0; q < nk; ++q) seen = seen || keys[q] == k;
                if (!seen) keys[nk++] = k;
            }
    return nk;
}


// The neighbour slots s of slot k at p for a pass that declares SSBO_GRID and SSBO_PAIRS and has
// the uniforms usePairs, invH (1 / the grid's cell edge) and tableMask: the list's slots
// (usePairs 1), or the walk over the distinct buckets of the 27 cells. A list holds the slots
// the walk finds, in its order, so a sum over either is the same; the body still tests its
// distance (a list may be longer than the pass's reach). Between the two macros: the body,
// using s.
#define FOR_EACH_NEIGHBOUR(k, p, s) \
    uint keys_[27]; \
    int nk_ = usePairs != 0 ? 1 : stencilKeys(cellOf(p, invH), tableMask, keys_); \
    for (int q_ = 0; q_ < nk_; ++q_) { \
        uint b_ = usePairs != 0 ? PairStart[k] : CellStart[keys_[q_]]; \
        uint e_ = usePairs != 0 ? PairStart[k + 1u] : b_ + CellCount[keys_[q_]]; \
        for (uint j_ = b_; j_ < e_; ++j_) { \
            uint s = usePairs != 0 ? Pair[j_] : j_;
#define END_FOR_EACH_NEIGHBOUR } }
