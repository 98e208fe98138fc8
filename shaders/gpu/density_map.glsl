// The boundary's share of the density and its gradient, as HalfSpaceDensity::shareAt
// (DensityMap.h; Koschier & Bender 2017's density maps reduced to one plane's normal): Φ(d)
// and its slope tabulated over [-h, h] at 1024 intervals (the CPU's own tables, uploaded),
// linear in between; near several planes the share is 1 - Π (1 - Φ(d_k)). Include after
// terrain.glsl.
SSBO_BOUNDARY_TABLE
uniform float mapH;       // the tables' support h
uniform float mapScale;   // 1024 / (2 h)
uniform int hasBox;
uniform vec3 boxMin, boxMax;

float mapLookupPhi(float d) {
    float u = (d + mapH) * mapScale;
    if (!(u > 0.0)) return PhiT[0];
    if (u >= 1024.0) return 0.0;
    int k = int(u);
    float f = u - float(k);
    return PhiT[k] + f * (PhiT[k + 1] - PhiT[k]);
}
float mapLookupSlope(float d) {
    float u = (d + mapH) * mapScale;
    if (!(u > 0.0) || u >= 1024.0) return 0.0;
    int k = int(u);
    float f = u - float(k);
    return SlopeT[k] + f * (SlopeT[k + 1] - SlopeT[k]);
}

// one plane at distance dist along unit normal nrm, folded into (share gradient b, keep)
void mapPlane(float dist, vec3 nrm, inout vec3 b, inout float keep) {
    if (!(dist < mapH)) return;
    float phi = mapLookupPhi(dist), sl = mapLookupSlope(dist), rest = 1.0 - phi;
    b = b * rest + keep * sl * nrm;
    keep *= rest;
}

// @return the share; grad gets its gradient (pointing into the boundary)
float boundaryShare(vec3 p, int withTerrain, out vec3 grad) {
    vec3 b = vec3(0.0);
    float keep = 1.0;
    // a tank's floor on the ground is one floor: where both face up the nearer stands for both
    bool floorFromTerrain = false;
    float ground;
    vec3 nrm;
    if (withTerrain != 0 && terrainSample(p.x, p.z, ground, nrm)) {
        float d = (p.y - ground) * nrm.y;
        bool facesUp = nrm.y > 0.7;
        if (!(hasBox != 0 && facesUp && p.y - boxMin.y < d)) {
            mapPlane(d, nrm, b, keep);
            floorFromTerrain = facesUp;
        }
    }
    if (hasBox != 0) {
        mapPlane(p.x - boxMin.x, vec3(1.0, 0.0, 0.0), b, keep);
        mapPlane(boxMax.x - p.x, vec3(-1.0, 0.0, 0.0), b, keep);
        if (!floorFromTerrain) mapPlane(p.y - boxMin.y, vec3(0.0, 1.0, 0.0), b, keep);
        mapPlane(boxMax.y - p.y, vec3(0.0, -1.0, 0.0), b, keep);
        mapPlane(p.z - boxMin.z, vec3(0.0, 0.0, 1.0), b, keep);
        mapPlane(boxMax.z - p.z, vec3(0.0, 0.0, -1.0), b, keep);
    }
    grad = b;
    return 1.0 - keep;
}
