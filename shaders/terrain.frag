#version 120
// Hillshade (sun from the north-west, 45 degrees above the horizon, as in GIS hillshades) times
// an elevation colour ramp from u_minHeight (green lowland) to u_maxHeight (pale summit). The ramp
// holds no blue, so water is the only blue in the image. With u_showRoughness the colour is the
// bed's Manning's n instead (key g, render.terrain_colour): pale for a smooth bed (n = 0) through
// ochre to dark green at n = 0.05, the roughest the law of the wall takes; no blue either.
// Terrain at or below u_seaLevel (terrain.sea_level) is the sea: one flat grey-teal, unshaded
// (the sea is level), bluish but not the water's blue (blue over green by less than 25/255, so
// tests/render/pngstats.py never counts it as water). With u_showImagery the colour is the
// draped image (terrain.imagery), lightly hillshaded, the ramp where the image has no data.
// With u_showFootprint (key w, render.footprint) each cell that has held water is tinted with
// the largest depth it held, in the water's depth ramp (the legend's; red: depth over the ramp's
// maximum, alpha: water has been over the cell), over whichever colours are below it.
uniform float u_minHeight;
uniform float u_maxHeight;
uniform float u_showRoughness;
uniform float u_seaLevel;
uniform float u_showImagery;
uniform sampler2D u_imagery;
uniform float u_showFootprint;
uniform sampler2D u_footprint;
uniform float u_slopeTexture;  // 1: the tile has a slope texture (TerrainNode.cpp's buildTile)
uniform sampler2D u_slopes;    // (dh/dx, dh/dz) at the tile's nodes, sampled bilinearly
uniform float u_verticalScale;
varying vec2 v_slopeUv;
varying vec2 v_footprintUv;
varying vec2 v_imageryUv;
varying vec3 v_normal;
varying float v_height;
varying float v_manning;

vec3 roughnessRamp(float t) {
    const vec3 r0 = vec3(0.92, 0.90, 0.84);
    const vec3 r1 = vec3(0.85, 0.66, 0.30);
    const vec3 r2 = vec3(0.10, 0.32, 0.12);
    t = clamp(t, 0.0, 1.0);
    if (t < 0.5) return mix(r0, r1, t / 0.5);
    return mix(r1, r2, (t - 0.5) / 0.5);
}

vec3 ramp(float t) {
    const vec3 c0 = vec3(0.16, 0.40, 0.18);
    const vec3 c1 = vec3(0.46, 0.60, 0.26);
    const vec3 c2 = vec3(0.80, 0.74, 0.42);
    const vec3 c3 = vec3(0.62, 0.44, 0.28);
    const vec3 c4 = vec3(0.93, 0.91, 0.88);
    t = clamp(t, 0.0, 1.0);
    if (t < 0.25) return mix(c0, c1, t / 0.25);
    if (t < 0.50) return mix(c1, c2, (t - 0.25) / 0.25);
    if (t < 0.80) return mix(c2, c3, (t - 0.50) / 0.30);
    return mix(c3, c4, (t - 0.80) / 0.20);
}

void main() {
    if (v_height <= u_seaLevel) {
        gl_FragColor = vec4(0.30, 0.50, 0.56, 1.0);
        return;
    }
    // The slope per pixel, bilinear over the cell's four nodes, where the tile has its texture:
    // the normals interpolated per vertex are linear over each of the cell's two triangles and
    // shade a ridge across the diagonals as a zigzag. The same exaggerated normal as the vertex
    // shader's, (s nx, ny, s nz), from the slope (-dh/dx, 1, -dh/dz).
    vec3 n = normalize(v_normal);
    if (u_slopeTexture > 0.5) {
        vec2 g = texture2D(u_slopes, v_slopeUv).rg;
        n = normalize(vec3(-u_verticalScale * g.x, 1.0, -u_verticalScale * g.y));
    }
    // World frame: west is -x, north is -z (rows run south), up is +y.
    vec3 sun = normalize(vec3(-0.5, 0.70711, -0.5));
    float shade = max(dot(n, sun), 0.0);
    float t = (v_height - u_minHeight) / (u_maxHeight - u_minHeight);
    vec3 base = u_showRoughness > 0.5 ? roughnessRamp(v_manning / 0.05) : ramp(t);
    vec3 colour = base * (0.22 + 1.05 * shade);
    if (u_showImagery > 0.5) {
        vec4 img = texture2D(u_imagery, v_imageryUv);
        colour = mix(colour, img.rgb * (0.75 + 0.35 * shade), img.a);
    }
    if (u_showFootprint > 0.5 && v_footprintUv.x >= 0.0 && v_footprintUv.y >= 0.0 && v_footprintUv.x <= 1.0 &&
        v_footprintUv.y <= 1.0) {
        vec4 f = texture2D(u_footprint, v_footprintUv);
        if (f.a > 0.5) {
            // the legend's stops (Hud.cpp kDepthRamp, water.frag): 0, 0.5, 1 of the ramp's maximum
            const vec3 d0 = vec3(0.42, 0.72, 0.95), d1 = vec3(0.16, 0.52, 0.82), d2 = vec3(0.02, 0.12, 0.38);
            vec3 w = f.r < 0.5 ? mix(d0, d1, 2.0 * f.r) : mix(d1, d2, 2.0 * f.r - 1.0);
            colour = mix(colour, w * (0.55 + 0.55 * shade), 0.8);
        }
    }
    gl_FragColor = vec4(clamp(colour, 0.0, 1.0), 1.0);
}
