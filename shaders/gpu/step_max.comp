// The time step's inputs, as Simulation::step reads them before it chooses dt: the largest
// |v|^2, |a|^2 and fluid density over the particles (non-finite values skipped, as there).
// Each work group reduces in shared memory, then one atomicMax per group on the float's bits:
// non-negative IEEE floats order as their unsigned bit patterns, so the max of the bits is the
// bits of the max. StepMax[0..2] are zeroed before the pass and read back after it (one read a
// step).
layout(local_size_x = 128) in;
SSBO_VELOCITIES SSBO_ACCELERATIONS SSBO_DENSITY SSBO_STEP_MAX
uniform uint n;
shared vec3 s[128];

float finiteOrZero(float v) { return (isnan(v) || isinf(v)) ? 0.0 : v; }

void main() {
    uint l = gl_LocalInvocationID.x;
    uint i = globalIndex();
    vec3 m = vec3(0.0);
    if (i < n) {
        vec3 v = vec3(VX[i], VY[i], VZ[i]), a = vec3(AX[i], AY[i], AZ[i]);
        m = vec3(finiteOrZero(dot(v, v)), finiteOrZero(dot(a, a)), max(0.0, finiteOrZero(Density[i])));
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
    }
}
