#version 120
// The GPU solver's particles as point sprites, sized as particles.vert does; the position comes
// from the solver's three float buffers bound as vertex attributes (GpuParticleDrawable).
attribute float a_x;  // location 0: a compatibility context draws only with attribute 0 enabled
attribute float a_y;
attribute float a_z;
uniform float u_radius;          // m
uniform float u_viewportHeight;  // px
void main() {
    vec4 eye = gl_ModelViewMatrix * vec4(a_x, a_y, a_z, 1.0);
    gl_Position = gl_ProjectionMatrix * eye;
    float px = u_viewportHeight * gl_ProjectionMatrix[1][1] * u_radius / max(-eye.z, 1e-3);
    gl_PointSize = clamp(px, 2.0, 64.0);
}
