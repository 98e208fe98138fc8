#version 120
// Terrain: vertices and normals in the world frame (x east, y up, z along DEM rows, metres);
// the scene transform maps them to OSG's z-up frame and scales heights by the display
// exaggeration s. The hillshade uses the normal of the exaggerated surface, (s nx, ny, s nz).
uniform float u_verticalScale;
varying vec3 v_normal;   // world frame, exaggerated surface
varying vec2 v_slopeUv;  // the node's texel in the tile's slope texture (unit 1's s, t)
varying float v_height;  // true elevation (m)
varying float v_manning; // the bed's Manning's n at the node (texture unit 0's s)
uniform vec2 u_nodeCell;   // dx, dz (m)
uniform vec2 u_nodeCount;  // cols, rows
varying vec2 v_imageryUv;  // the draped image's coordinates: node (c, r) at ((c + 0.5) / cols, (r + 0.5) / rows)
uniform vec2 u_footprintOrigin;  // the footprint's box: its first cell (col, row) ...
uniform vec2 u_footprintSize;    // ... and its size in cells
varying vec2 v_footprintUv;      // node (c, r) at ((c - col0 + 0.5) / cols, (r - row0 + 0.5) / rows)
void main() {
    vec3 n = gl_Normal;
    v_normal = normalize(vec3(n.x * u_verticalScale, n.y, n.z * u_verticalScale));
    v_height = gl_Vertex.y;
    v_manning = gl_MultiTexCoord0.x;
    v_slopeUv = gl_MultiTexCoord1.xy;
    v_imageryUv = (gl_Vertex.xz / u_nodeCell + 0.5) / u_nodeCount;
    v_footprintUv = (gl_Vertex.xz / u_nodeCell - u_footprintOrigin + 0.5) / max(u_footprintSize, vec2(1e-6));
    gl_Position = gl_ModelViewProjectionMatrix * gl_Vertex;
}
