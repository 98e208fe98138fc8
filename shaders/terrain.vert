#version 120
// Terrain: vertices and normals in the world frame (x east, y up, z along DEM rows, metres);
// the scene transform maps them to OSG's z-up frame and scales heights by the display
// exaggeration s. The hillshade uses the normal of the exaggerated surface, (s nx, ny, s nz).
uniform float u_verticalScale;
varying vec3 v_normal;   // world frame, exaggerated surface
varying float v_height;  // true elevation (m)
void main() {
    vec3 n = gl_Normal;
    v_normal = normalize(vec3(n.x * u_verticalScale, n.y, n.z * u_verticalScale));
    v_height = gl_Vertex.y;
    gl_Position = gl_ModelViewProjectionMatrix * gl_Vertex;
}
