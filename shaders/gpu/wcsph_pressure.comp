// wcsph's equation of state, Becker & Teschner 2007 eq. (7), as WcsphSolver: on the density with
// the boundary's share (density_map.glsl), rho = rho_fluid + rho_0 share,
//   p = B ((rho / rho_0)^7 - 1), cut at 0 (no tension at the free surface),
// and the boundary's pressure push -(p / rho^2) rho_0 grad(share) (Akinci et al. 2012), kept
// for the forces pass. One invocation per slot k (particle i = Sorted[k]): it also gathers what
// the forces pass reads of each neighbour (v, p / rho^2, rho) into slot order, so that pass's
// walk reads consecutive memory instead of gathering through Sorted (particles mix as they flow).
layout(local_size_x = 128) in;
SSBO_POSITIONS SSBO_DENSITY SSBO_PRESSURE SSBO_BOUNDARY_ACC SSBO_RHO_TOTAL SSBO_SORTED SSBO_VELOCITIES
SSBO_SLOT_NEIGHBOURS
#include "terrain.glsl"
#include "density_map.glsl"
uniform uint n;
uniform float restDensity;
uniform float stiffness;
uniform int hasTerrain;

void main() {
    uint k = globalIndex();
    if (k >= n) return;
    uint i = Sorted[k];
    vec3 grad;
    float share = boundaryShare(vec3(X[i], Y[i], Z[i]), hasTerrain, grad);
    float rho = Density[i] + restDensity * share;
    float ratio = rho / restDensity;
    float r2 = ratio * ratio, r7 = r2 * r2 * r2 * ratio;
    float pr = max(0.0, stiffness * (r7 - 1.0));
    Pressure[i] = pr;
    RhoTotal[i] = rho;
    BAcc[i] = vec4(pr / (rho * rho) * restDensity * grad, 0.0);
    SNbr[k] = vec4(VX[i], VY[i], VZ[i], pr / (rho * rho));
    SRho[k] = rho;
}
