#version 120
// A shaded sphere impostor in water blue.
void main() {
    vec2 c = gl_PointCoord * 2.0 - 1.0;
    float r2 = dot(c, c);
    if (r2 > 1.0) discard;
    vec3 n = vec3(c.x, -c.y, sqrt(1.0 - r2));
    float shade = 0.45 + 0.55 * max(dot(n, normalize(vec3(-0.4, 0.5, 0.8))), 0.0);
    vec3 colour = vec3(0.10, 0.40, 0.85) * shade + vec3(0.35) * pow(n.z, 40.0);
    gl_FragColor = vec4(clamp(colour, 0.0, 1.0), 1.0);
}
