// Density, eq. (2.1) with the cubic spline: rho_i = m sum_j W(|x_i - x_j|, h), the particle
// itself included, over the distinct buckets of its 27 cells; one invocation per slot (slot
// order: the neighbours of consecutive invocations overlap). Also the neighbour count.
layout(local_size_x = 128) in;
SSBO_GRID SSBO_DENSITY SSBO_NEIGHBOUR_COUNT
uniform uint n;
uniform float h;
uniform float invH;
uniform uint tableMask;
uniform float mass;

void main() {
    uint k = globalIndex();
    if (k >= n) return;
    vec3 p = SPos[k].xyz;
    uint keys[27];
    int nk = stencilKeys(cellOf(p, invH), tableMask, keys);
    float h2 = h * h, rho = 0.0;
    uint count = 0u;
    for (int q = 0; q < nk; ++q) {
        uint b = CellStart[keys[q]], e = b + CellCount[keys[q]];
        for (uint s = b; s < e; ++s) {
            vec3 d = p - SPos[s].xyz;
            float r2 = dot(d, d);
            if (r2 < h2) {
                rho += cubicW(sqrt(r2), h);
                ++count;
            }
        }
    }
    uint i = Sorted[k];
    Density[i] = mass * rho;
    NeighbourCount[i] = count;
}
