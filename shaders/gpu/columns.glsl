// The Manning bed's column table (columnDepths, TerrainContact.h): square columns of side s
// over the DEM, keyed cz' W + cx' + 1 (cx' = floor(x / s) + 2, the 2 so that the 5 x 5 around
// a column never goes negative; 0 = an empty slot), in an open-addressing table of a power-of-
// two size (>= 2 N, as the CPU's) with linear probing; the slot's particle count times V / s^2
// is the column's water depth before the smoothing.
layout(std430, binding = 32) buffer ColumnKeys { uint ColKey[]; };
layout(std430, binding = 33) buffer ColumnCounts { uint ColCount[]; };
uniform uint colMask, colShift, colWidth, colHeight;
uniform float invSpacing;

uint columnSlot(uint key) { return (key * 2654435761u) >> colShift; }
// the packed key of the column over (x, z), 0 when it is off the table's range
uint columnKey(float x, float z) {
    if (isnan(x) || isnan(z) || isinf(x) || isinf(z)) return 0u;
    float cx = floor(x * invSpacing) + 2.0, cz = floor(z * invSpacing) + 2.0;
    if (cx < 0.0 || cz < 0.0 || cx >= float(colWidth) || cz >= float(colHeight)) return 0u;
    return uint(cz) * colWidth + uint(cx) + 1u;
}
