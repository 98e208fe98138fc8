// The time step's inputs, as Simulation::step reads them before it chooses dt: the largest
// |v|^2, |a|^2 and fluid density over the particles (non-finite values skipped, as there), and
// with wcsph's neighbour list the largest displacement of a slot since it was listed.
// Each work group reduces in shared memory, then one atomicMax per group on the float's bits:
// non-negative IEEE floats order as their unsigned bit patterns, so the max of the bits is the
// bits of the max. StepMax[0..2] are zeroed before the pass and read back after it (one read a
// step).
layout(local_size_x = 128) in;
SSBO_VELOCITIES SSBO_ACCELERATIONS SSBO_DENSITY SSBO_STEP_MAX SSBO_SORTED_POS SSBO_LIST_POS
uniform uint n;
uniform int withDisplacement;  // also the largest |SPos - LPos|^2 (wcsph's list in use) into StepMax[5]
shared vec4 s[128];

float finiteOrZero(float v) { return (isnan(v) || isinf(v)) ? 0.0 : v; }

void main() {
    uint l = gl_LocalInvocationID.x;
    uint i = globalIndex();
    vec4 m = vec4(0.0);
    if (i < n) {
        vec3 v = vec3(VX[i], VY[i], VZ[i]), a = vec3(AX[i], AY[i], AZ[i]);
        // slot i's displacement since the list (a non-finite one is infinite: the list goes)
        float moved = 0.0;
        if (withDisplacement != 0) {
            vec3 d = SPos[i].xyz - LPos[i].xyz;
            moved = dot(d, d);
            if (isnan(moved) || isinf(moved)) moved = 3.0e38;
        }
        m = vec4(finiteOrZero(dot(v, v)), finiteOrZero(dot(a, a)), max(0.0, finiteOrZero(Density[i])), moved);
    }
    s[l] = m;
    barrier();
    for (uint off = 64u; off > 0u; off >>= 1) {
        if (l < off) s[l] = max(s[l], s[l + off]);
        barrier();
    }
    if (l == 0u) {
        atomicMax(StepMax[0], floatBitsToUint(s[0].x));
        atomicMax(StepMax[1], floatBitsToUint(s[0].y));
        atomicMax(StepMax[2], floatBitsToUint(s[0].z));
        atomicMax(StepMax[5], floatBitsToUint(s[0].w));
    }
}
