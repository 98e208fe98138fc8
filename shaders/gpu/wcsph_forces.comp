// wcsph's accelerations, as WcsphSolver: the symmetric pressure force of Becker & Teschner 2007
// eq. (6), -m (p_i / rho_i^2 + p_j / rho_j^2) grad W, the laminar viscosity of Morris et al. 1997,
// 2 (d + 2) nu (m / rho_j) (v_ij . x_ij) / (|x_ij|^2 + 0.01 h^2) grad W, the boundary's push
// (wcsph_pressure.comp) and gravity along -y; rho with the boundary's share.
// One invocation per slot, over the distinct buckets of its 27 cells or the neighbour list; each neighbour's v, p / rho^2
// and rho read in slot order (SNbr, SRho: wcsph_pressure.comp gathered them), as its position.
layout(local_size_x = 128) in;
SSBO_GRID SSBO_PAIRS SSBO_SLOT_NEIGHBOURS SSBO_ACCELERATIONS SSBO_BOUNDARY_ACC
uniform uint n;
uniform float h;        // the kernel's support
uniform float invH;     // 1 / the grid's cell edge (>= h)
uniform int usePairs;   // 1: the neighbour list (FOR_EACH_NEIGHBOUR)
uniform uint tableMask;
uniform float mass;
uniform float viscosity;  // nu (m^2/s)
uniform float gravity;

void main() {
    uint k = globalIndex();
    if (k >= n) return;
    vec3 p = SPos[k].xyz;
    uint i = Sorted[k];
    vec4 own = SNbr[k];
    float pri = own.w;
    vec3 vi = own.xyz;
    float h2 = h * h, eps = 0.01 * h2, viscCoef = 10.0 * viscosity;
    vec3 a = vec3(0.0);
    FOR_EACH_NEIGHBOUR(k, p, s)
        vec3 d = p - SPos[s].xyz;
        float r2 = dot(d, d);
        if (r2 >= h2 || s == k) continue;
        float gw = cubicGradFactor(sqrt(r2), h);
        vec4 nj = SNbr[s];
        float rhoj = SRho[s];
        float prj = nj.w;
        float vDotX = dot(vi - nj.xyz, d);
        float f = -mass * (pri + prj) * gw + viscCoef * (mass / rhoj) * vDotX / (r2 + eps) * gw;
        a += f * d;
    END_FOR_EACH_NEIGHBOUR
    vec3 push = BAcc[i].xyz;
    AX[i] = a.x - push.x;
    AY[i] = a.y - push.y - gravity;
    AZ[i] = a.z - push.z;
}
