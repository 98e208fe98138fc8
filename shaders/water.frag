#version 120
// View-dependent water: deep blue seen from above, a Fresnel-like blend towards the sky colour
// at grazing angles, diffuse sun light and a Blinn-Phong highlight.
varying vec3 v_normal;
varying vec3 v_eye;
varying vec3 v_sun;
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
    colour = mix(colour, sky, fresnel);
    colour *= 0.65 + 0.35 * max(dot(n, v_sun), 0.0);
    vec3 h = normalize(v_sun + v);
    colour += vec3(0.9) * pow(max(dot(n, h), 0.0), 90.0);
    gl_FragColor = vec4(clamp(colour, 0.0, 1.0), 1.0);
}
