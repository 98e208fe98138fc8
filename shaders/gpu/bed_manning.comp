// The bed's friction over a DEM, depth-averaged Manning (TerrainContact::applyRebound's column
// branch, TerrainContact.h): the column depth h at the particle, its column's and the 24 around
// it smoothed by the binomial weights (1 4 6 4 1)^2 / 256 (columnDepths), then on a particle
// within h + s of the ground a = g n^2 |u_t| u_t / h^(4/3) against its velocity along the bed,
// n^2 = k_s^(1/3) / 21.1^2 (Strickler), never more than stops it within `stepBound`. With
// columnPressure, first the sheet pressure -w g grad(h) on a particle within a layer of the
// ground (BedFriction::columnPressure): grad(h) the central difference of the smoothed depth
// over the two neighbouring columns, w = clamp(2 - h / s, 0, 1).
layout(local_size_x = 128) in;
SSBO_POSITIONS SSBO_VELOCITIES SSBO_ACCELERATIONS
#include "terrain.glsl"
#include "columns.glsl"
layout(std430, binding = 34) buffer ColumnDepthOut { float DepthOut[]; };  /* depthOnly: the depths (tests) */
uniform uint n;
uniform int depthOnly, columnPressure;
uniform float share, layer, roughness, gravity, stepBound;

float columnCount(uint key) {
    uint h = columnSlot(key);
    for (;;) {
        uint k = ColKey[h];
        if (k == key) return float(ColCount[h]);
        if (k == 0u) return 0.0;
        h = (h + 1u) & colMask;
    }
}

// the binomial weights (1 4 6 4 1) / 16 at offsets -2..2, zero beyond
float binomial(int k) {
    const float w[5] = float[5](1.0, 4.0, 6.0, 4.0, 1.0);
    return abs(k) <= 2 ? w[k + 2] / 16.0 : 0.0;
}

// The column's depth smoothed over the 5 x 5 columns around it (xyz.x), and with `grad` its
// gradient (y, z): the central difference of the smoothed depth over the two neighbouring
// columns, the raw counts weighed by w(k-1) - w(k+1) over offsets -3..3 (columnDepths' stencil).
vec3 smoothedDepth(int cx, int cz, bool grad) {
    vec3 sum = vec3(0.0);
    int reach = grad ? 3 : 2;
    for (int dz = -reach; dz <= reach; ++dz)
        for (int dx = -reach; dx <= reach; ++dx) {
            int x = cx + dx, z = cz + dz;
            if (x < 0 || z < 0 || x >= int(colWidth) || z >= int(colHeight)) continue;
            float wx = binomial(dx), wz = binomial(dz);
            float dwx = binomial(dx - 1) - binomial(dx + 1), dwz = binomial(dz - 1) - binomial(dz + 1);
            if (wx * wz == 0.0 && dwx * wz == 0.0 && wx * dwz == 0.0) continue;
            float c = columnCount(uint(z) * colWidth + uint(x) + 1u);
            sum += c * vec3(wx * wz, dwx * wz, wx * dwz);
        }
    return share * sum * vec3(1.0, 0.5 * invSpacing, 0.5 * invSpacing);
}

void main() {
    uint i = globalIndex();
    if (i >= n) return;
    vec3 p = vec3(X[i], Y[i], Z[i]);
    uint key = columnKey(p.x, p.z);
    vec3 column = vec3(0.0);  // the smoothed depth and its gradient (x, z)
    if (key != 0u) column = smoothedDepth(int((key - 1u) % colWidth), int((key - 1u) / colWidth),
                                          columnPressure != 0 && depthOnly == 0);
    float depth = column.x;
    if (depthOnly != 0) {
        DepthOut[i] = depth;
        return;
    }
    float ground;
    vec3 nrm;
    if (key == 0u || !terrainSample(p.x, p.z, ground, nrm)) return;  // no bed under it
    float hc = max(depth, 1e-3 * layer);
    float d = p.y - ground;
    if (columnPressure != 0 && d < layer) {
        float wgt = clamp(2.0 - depth / layer, 0.0, 1.0);
        AX[i] -= wgt * gravity * column.y;
        AZ[i] -= wgt * gravity * column.z;
    }
    if (!(d < hc + layer)) return;  // spray above the column: Manning acts on the column's water
    vec3 v = vec3(VX[i], VY[i], VZ[i]);
    vec3 t = v - dot(v, nrm) * nrm;
    float ut = length(t);
    if (!(ut > 0.0)) return;
    float a = gravity * pow(roughness, 1.0 / 3.0) / (21.1 * 21.1) * ut * ut / (hc * pow(hc, 1.0 / 3.0));
    if (stepBound > 0.0) a = min(a, ut / stepBound);
    AX[i] -= a * t.x / ut;
    AY[i] -= a * t.y / ut;
    AZ[i] -= a * t.z / ut;
}
