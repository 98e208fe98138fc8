// One evaluation of a DFSPH solve's residual, as DfsphSolver's divergencePass and residuals:
//   d rho^_i / dt = sum_j V (v_i - v_j) . grad W_ij + v_i . grad rho^_b   (the boundary is static)
// divergence (densityMode 0): e_i = min(max(d rho^/dt, 0), cap) where the particle has a full
//   neighbourhood (minNeighbours), kappa^v_i = e_i alpha_i (only compression is corrected);
// density (1): e_i = max(rho^_i + dt d rho^/dt - max(1, rho^_i - cap), 0),
//   kappa_i = e_i alpha_i / dt^2 (the target: rest, or cap below the present density: the rate limit).
// coldKeepsNoKappa (the density solve's residual after its warm start): where no warm start was
// applied (DfWarmFlag 0) kappa stays 0, as on the CPU, whose kappa the warm start overwrote with
// dt kappa_sum = 0 and which then skips the residual: its first iteration applies nothing.
// Each work group reduces its error sum, largest |v|^2 and largest rho^ (non-finite skipped) into
// DfPartials[group] (dfsph_reduce.comp adds those up: the few words the CPU reads back).
layout(local_size_x = 128) in;
#include "dfsph.glsl"
SSBO_GRID SSBO_PAIRS DFSPH_GRAD DFSPH_RHO DFSPH_VEL DFSPH_KAPPA DFSPH_ERROR DFSPH_PARTIALS DFSPH_WARM_FLAG
uniform float volume;
uniform int densityMode, coldKeepsNoKappa;
uniform float dt, cap, invDt2, minNeighbours;
shared vec4 red[128];

float finiteOrZero(float v) { return (isnan(v) || isinf(v)) ? 0.0 : v; }

void main() {
    uint l = gl_LocalInvocationID.x;
    uint k = globalIndex();
    vec4 m = vec4(0.0);
    if (k < n) {
        vec3 p = SPos[k].xyz, vi = DfVel[k].xyz;
        float h2 = h * h, div = 0.0;
        FOR_EACH_NEIGHBOUR(k, p, s)
            vec3 d = p - SPos[s].xyz;
            float r2 = dot(d, d);
            if (r2 < h2) div += dot(vi - DfVel[s].xyz, dfsphGrad(d, r2));
        END_FOR_EACH_NEIGHBOUR
        vec4 gr = DfGrad[k], rh = DfRho[k];
        float rate = volume * div + dot(vi, gr.xyz);
        float e, kap;
        if (densityMode == 0) {
            e = (rh.y >= minNeighbours && rate > 0.0) ? min(rate, cap) : 0.0;
            kap = e * gr.w;
        } else {
            float target = max(1.0, rh.x - cap);
            e = max(rh.x + dt * rate - target, 0.0);
            kap = (coldKeepsNoKappa != 0 && DfWarmFlag == 0u) ? 0.0 : e * gr.w * invDt2;
        }
        DfError[k] = e;
        DfKappa[k] = kap;
        m = vec4(e, finiteOrZero(dot(vi, vi)), max(0.0, finiteOrZero(rh.x)), 0.0);
    }
    red[l] = m;
    barrier();
    for (uint off = 64u; off > 0u; off >>= 1) {
        if (l < off) {
            vec4 o = red[l + off];
            red[l] = vec4(red[l].x + o.x, max(red[l].yz, o.yz), 0.0);
        }
        barrier();
    }
    if (l == 0u) DfPartials[groupIndex()] = red[0];
}
