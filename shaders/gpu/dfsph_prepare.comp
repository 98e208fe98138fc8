// DFSPH's per-step factors, as DfsphSolver::prepare: rho^_i = sum_j V W_ij + the boundary's share
// (density_map.glsl: the terrain's and the tank's planes), the factor
//   alpha_i = 1 / (|sum_j V grad W_ij + grad rho^_b|^2 + sum_j |V grad W_ij|^2)   (eq. 11, in rho^)
// (0 for an isolated particle), the neighbours within h with the boundary counted as the lattice
// points it stands in for; and the gather of the velocities and warm starts into slot order.
// One invocation per slot, over the distinct buckets of its 27 cells.
layout(local_size_x = 128) in;
#include "dfsph.glsl"
SSBO_GRID SSBO_VELOCITIES DFSPH_GRAD DFSPH_RHO DFSPH_VEL DFSPH_SUMS DFSPH_WARM
#include "terrain.glsl"
#include "density_map.glsl"
uniform float volume;               // V = m / rho_0
uniform float boundaryPressure;     // DfsphSolver::kBoundaryPressure
uniform float latticeNeighbours;    // DfsphSolver::latticeNeighbours()
uniform int hasTerrain;

void main() {
    uint k = globalIndex();
    if (k >= n) return;
    vec3 p = SPos[k].xyz;
    uint keys[27];
    int nk = stencilKeys(cellOf(p, invH), tableMask, keys);
    float h2 = h * h, w = 0.0, count = 0.0, g2 = 0.0;
    vec3 gs = vec3(0.0);
    for (int q = 0; q < nk; ++q) {
        uint b = CellStart[keys[q]], e = b + CellCount[keys[q]];
        for (uint s = b; s < e; ++s) {
            vec3 d = p - SPos[s].xyz;
            float r2 = dot(d, d);
            if (r2 < h2) {
                float r = sqrt(r2), gf = cubicGradFactor(r, h);
                w += cubicW(r, h);
                count += 1.0;
                gs += gf * d;
                g2 += gf * gf * r2;
            }
        }
    }
    float rhoFluid = volume * w;
    vec3 gb;
    float share = boundaryShare(p, hasTerrain, gb);
    // the particle's own velocity change is -dt kappa_i (G_f + kBoundaryPressure grad rho^_b),
    // its density rate sees G_f + grad rho^_b: hence the product
    vec3 gf = volume * gs;
    float denom = max(0.0, dot(gf + gb, gf + boundaryPressure * gb)) + volume * volume * g2;
    DfGrad[k] = vec4(gb, denom > 1e-6 / h2 ? 1.0 / denom : 0.0);
    DfRho[k] = vec4(rhoFluid + share, count + share * latticeNeighbours, rhoFluid, 0.0);
    uint i = Sorted[k];
    DfVel[k] = vec4(VX[i], VY[i], VZ[i], 0.0);
    DfSums[k] = vec2(DfWarmK[i], DfWarmKv[i]);
}
