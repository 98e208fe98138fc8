#version 120
// View-dependent water coloured by depth (or, key u, speed): light where shallow (slow), dark
// where deep (fast), the ramp of the HUD's water legend, 0 .. u_valueMax; a Fresnel-like blend
// towards the sky colour at grazing angles, diffuse sun light and a Blinn-Phong highlight.
// Without a value (no terrain under the vertex) the colour follows the view angle only.
uniform float u_valueMax;
varying vec3 v_normal;
varying vec3 v_eye;
varying vec3 v_sun;
varying float v_value;
void main() {
    vec3 n = normalize(v_normal);
    vec3 v = normalize(-v_eye);
    if (dot(n, v) < 0.0) n = -n;  // two-sided
    float ndv = clamp(dot(n, v), 0.0, 1.0);
    float fresnel = 0.04 + 0.96 * pow(1.0 - ndv, 5.0);
    const vec3 deep = vec3(0.03, 0.20, 0.45);
    const vec3 shallow = vec3(0.10, 0.48, 0.78);
    const vec3 sky = vec3(0.70, 0.84, 0.97);
    vec3 colour = mix(shallow, deep, ndv);
    if (v_value >= 0.0) {
        // the legend's stops (Hud.cpp kDepthRamp): 0, 0.5, 1 of u_valueMax
        float t = clamp(v_value / u_valueMax, 0.0, 1.0);
        const vec3 d0 = vec3(0.42, 0.72, 0.95), d1 = vec3(0.16, 0.52, 0.82), d2 = vec3(0.02, 0.12, 0.38);
        colour = t < 0.5 ? mix(d0, d1, 2.0 * t) : mix(d1, d2, 2.0 * t - 1.0);
        fresnel *= 0.5;  // the depth colour stays readable towards the horizon
    }
    colour = mix(colour, sky, fresnel);
    colour *= 0.65 + 0.35 * max(dot(n, v_sun), 0.0);
    vec3 h = normalize(v_sun + v);
    colour += vec3(0.9) * pow(max(dot(n, h), 0.0), 90.0);
    gl_FragColor = vec4(clamp(colour, 0.0, 1.0), 1.0);
}
