#version 120
// Water surface (Marching Cubes mesh, world frame; normals point out of the fluid).
uniform mat4 osg_ViewMatrix;
attribute float a_value;  // the vertex's depth above the terrain under it, capped by its column's water (m), or speed (m/s); < 0: unknown
varying vec3 v_normal;  // eye space
varying vec3 v_eye;     // eye-space position
varying vec3 v_sun;     // eye-space direction to the sun
varying float v_value;
void main() {
    v_normal = normalize(gl_NormalMatrix * gl_Normal);
    v_eye = (gl_ModelViewMatrix * gl_Vertex).xyz;
    // The sun in OSG's frame (x east, y north, z up): from the north-west, 45 degrees up.
    v_sun = normalize((osg_ViewMatrix * vec4(-0.5, 0.5, 0.70711, 0.0)).xyz);
    v_value = a_value;
    gl_Position = gl_ModelViewProjectionMatrix * gl_Vertex;
}
