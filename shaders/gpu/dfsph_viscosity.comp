// The explicit viscosity of DFSPH's non-pressure step, as DfsphSolver::viscosityPass: Morris et
// al. 1997's laminar term, as wcsph,
//   a_i = 2 (d + 2) nu V sum_j (v_ij . x_ij) / ((r^2 + 0.01 h^2) rho^_j) grad W_ij
// (coef = 10 nu V); dfsph_kick.comp adds it. One invocation per slot.
layout(local_size_x = 128) in;
#include "dfsph.glsl"
SSBO_GRID SSBO_PAIRS DFSPH_RHO DFSPH_VEL DFSPH_ACC
uniform float coef, eps;

void main() {
    uint k = globalIndex();
    if (k >= n) return;
    vec3 p = SPos[k].xyz, vi = DfVel[k].xyz;
    float h2 = h * h;
    vec3 a = vec3(0.0);
    FOR_EACH_NEIGHBOUR(k, p, s)
        vec3 d = p - SPos[s].xyz;
        float r2 = dot(d, d);
        if (r2 < h2) {
            float f = dot(vi - DfVel[s].xyz, d) / ((r2 + eps) * DfRho[s].x);
            a += f * dfsphGrad(d, r2);
        }
    END_FOR_EACH_NEIGHBOUR
    DfAcc[k] = vec4(coef * a, 0.0);
}
