#version 120
// Particles as point sprites: each point is sized to the particle radius on screen.
uniform float u_radius;          // m
uniform float u_viewportHeight;  // px
void main() {
    vec4 eye = gl_ModelViewMatrix * gl_Vertex;
    gl_Position = gl_ProjectionMatrix * eye;
    float px = u_viewportHeight * gl_ProjectionMatrix[1][1] * u_radius / max(-eye.z, 1e-3);
    gl_PointSize = clamp(px, 2.0, 64.0);
}
