// The terrain under (x, z), as Heightfield::sample (eq. 4.1): the triangle of cell
// (m, n) = (int(x / dx), int(z / dz)) that holds the point, its height and unit normal. False
// outside the DEM and over a triangle with a nodata (NaN) node. A pass that includes this file
// (#include "terrain.glsl", expanded by ComputeProgram) gets the heights and their uniforms.
SSBO_TERRAIN
uniform int terrainCols, terrainRows;
uniform float terrainDx, terrainDz;

bool terrainSample(float x, float z, out float height, out vec3 normal) {
    height = 0.0;
    normal = vec3(0.0, 1.0, 0.0);
    if (!(x >= 0.0) || !(z >= 0.0)) return false;
    float fx = x / terrainDx, fz = z / terrainDz;
    if (fx > float(terrainCols - 1) || fz > float(terrainRows - 1)) return false;
    int m = min(int(fx), terrainCols - 2), n = min(int(fz), terrainRows - 2);
    float u = fx - float(m), w = fz - float(n);
    int i00 = n * terrainCols + m, i10 = i00 + 1, i01 = i00 + terrainCols, i11 = i01 + 1;
    float dhdu, dhdw;
    if (w >= u) {
        if (isnan(TerrainH[i00]) || isnan(TerrainH[i01]) || isnan(TerrainH[i11])) return false;
        dhdu = TerrainH[i11] - TerrainH[i01];
        dhdw = TerrainH[i01] - TerrainH[i00];
    } else {
        if (isnan(TerrainH[i00]) || isnan(TerrainH[i10]) || isnan(TerrainH[i11])) return false;
        dhdu = TerrainH[i10] - TerrainH[i00];
        dhdw = TerrainH[i11] - TerrainH[i10];
    }
    height = TerrainH[i00] + u * dhdu + w * dhdw;
    normal = normalize(vec3(-dhdu / terrainDx, 1.0, -dhdw / terrainDz));
    return true;
}
