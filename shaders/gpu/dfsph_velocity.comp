// The velocity update of one Jacobi iteration, as DfsphSolver::velocityPass:
//   v_i -= sum_j V (k_i + k_j) grad W_ij + kBoundaryPressure k_i grad rho^_b,   k = kScale kappa
// (kScale dt for the density solve's kappa, 1 for the divergence solve's kappa^v), and, where
// accumulate says, kappa_i into the solve's sum (1: the density's, 2: the divergence's) - the
// CPU's "sum += kappa" before the pass, here in it: no pass reads the sums meanwhile.
layout(local_size_x = 128) in;
#include "dfsph.glsl"
SSBO_GRID SSBO_PAIRS DFSPH_GRAD DFSPH_VEL DFSPH_KAPPA DFSPH_SUMS
uniform float volume, kScale, boundaryPressure;
uniform int accumulate;

void main() {
    uint k = globalIndex();
    if (k >= n) return;
    vec3 p = SPos[k].xyz;
    float kappa = DfKappa[k], ki = kScale * kappa;
    float h2 = h * h;
    vec3 a = vec3(0.0);
    FOR_EACH_NEIGHBOUR(k, p, s)
        vec3 d = p - SPos[s].xyz;
        float r2 = dot(d, d);
        if (r2 < h2) a += (ki + kScale * DfKappa[s]) * dfsphGrad(d, r2);
    END_FOR_EACH_NEIGHBOUR
    DfVel[k].xyz -= volume * a + boundaryPressure * ki * DfGrad[k].xyz;
    if (accumulate == 1) DfSums[k].x += kappa;
    else if (accumulate == 2) DfSums[k].y += kappa;
}
