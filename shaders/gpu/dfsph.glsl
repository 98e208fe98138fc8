// DFSPH's arrays (Bender & Koschier 2017; DfsphSolver, Dfsph.h), written in the density ratio
// rho^ = rho / rho_0 with pressure values kappa = p / rho_0. The solve's arrays are in slot order
// (the grid's order, Sorted[k] the particle of slot k), as the CPU's: a neighbour's values are
// read where the walk finds it, with no indirection; prepare gathers the velocities and the warm
// starts into slot order once a step, finish scatters them back. Include after common.glsl.
#define DFSPH_GRAD layout(std430, binding = 35) buffer DfsphGrad { vec4 DfGrad[]; };      /* grad rho^_b (the map's), alpha */
#define DFSPH_RHO layout(std430, binding = 36) buffer DfsphRho { vec4 DfRho[]; };        /* rho^, neighbours, rho^ of the fluid */
#define DFSPH_VEL layout(std430, binding = 37) buffer DfsphVel { vec4 DfVel[]; };        /* velocities */
#define DFSPH_KAPPA layout(std430, binding = 38) buffer DfsphKappa { float DfKappa[]; }; /* this iteration's kappa */
#define DFSPH_ERROR layout(std430, binding = 39) buffer DfsphError { float DfError[]; }; /* this iteration's error */
#define DFSPH_SUMS layout(std430, binding = 40) buffer DfsphSums { vec2 DfSums[]; };     /* the sums: kappa, kappa^v */
/* the warm starts in particle order (kept from step to step, compacted with the particles) */
#define DFSPH_WARM layout(std430, binding = 41) buffer DfsphWarmK { float DfWarmK[]; }; layout(std430, binding = 42) buffer DfsphWarmKv { float DfWarmKv[]; };
#define DFSPH_ACC layout(std430, binding = 43) buffer DfsphAcc { vec4 DfAcc[]; };        /* the viscosity's accelerations */
/* the reductions: one vec4 a work group (error sum, max |v|^2, max rho^), then their total */
#define DFSPH_PARTIALS layout(std430, binding = 44) buffer DfsphPartials { vec4 DfPartials[]; };
#define DFSPH_RESULT layout(std430, binding = 45) buffer DfsphResult { vec4 DfResult; };
/* set by dfsph_warm.comp when some warm start is not zero (cleared before it) */
#define DFSPH_WARM_FLAG layout(std430, binding = 46) buffer DfsphWarmFlag { uint DfWarmFlag; };

uniform uint n;
uniform float h;
uniform float invH;
uniform uint tableMask;
uniform int usePairs;  // 1: the step's pairs (SSBO_PAIRS, GpuNeighbors::buildPairs within h); 0: the walk over the grid

// grad W_ij = dfsphGrad(d, r2) for d = x_i - x_j within h: 0 at r = 0 (the particle itself)
vec3 dfsphGrad(vec3 d, float r2) { return cubicGradFactor(sqrt(r2), h) * d; }
