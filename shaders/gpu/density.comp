// Density, eq. (2.1) with the cubic spline: rho_i = m sum_j W(|x_i - x_j|, h), the particle
// itself included, over the distinct buckets of its 27 cells or wcsph's neighbour list; one invocation per slot (slot
// order: the neighbours of consecutive invocations overlap). Also the neighbour count.
layout(local_size_x = 128) in;
SSBO_GRID SSBO_PAIRS SSBO_DENSITY SSBO_NEIGHBOUR_COUNT
uniform uint n;
uniform float h;        // the kernel's support
uniform float invH;     // 1 / the grid's cell edge (>= h)
uniform uint tableMask;
uniform float mass;
uniform int usePairs;   // 1: wcsph's neighbour list (FOR_EACH_NEIGHBOUR)

void main() {
    uint k = globalIndex();
    if (k >= n) return;
    vec3 p = SPos[k].xyz;
    float h2 = h * h, rho = 0.0;
    uint count = 0u;
    FOR_EACH_NEIGHBOUR(k, p, s)
        vec3 d = p - SPos[s].xyz;
        float r2 = dot(d, d);
        if (r2 < h2) {
            rho += cubicW(sqrt(r2), h);
            ++count;
        }
    END_FOR_EACH_NEIGHBOUR
    uint i = Sorted[k];
    Density[i] = mass * rho;
    NeighbourCount[i] = count;
}
