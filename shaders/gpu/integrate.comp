// Symplectic Euler, as Simulation::step: v(t+dt) = v + a dt, x(t+dt) = x + v(t+dt) dt, with the
// acceleration cut to aCap (the floor step's force limit; infinite unless dt hit the floor) and
// the speed to vCap (1.5 x the free fall over the scene); the cuts are counted in StepMax[3]
// (accelerations) and StepMax[4] (speeds).
layout(local_size_x = 128) in;
SSBO_POSITIONS SSBO_VELOCITIES SSBO_ACCELERATIONS SSBO_STEP_MAX
uniform uint n;
uniform float dt, aCap, vCap;

void main() {
    uint i = globalIndex();
    if (i >= n) return;
    vec3 a = vec3(AX[i], AY[i], AZ[i]);
    float a2 = dot(a, a);
    if (a2 > aCap * aCap) {
        a *= aCap / sqrt(a2);
        atomicAdd(StepMax[3], 1u);
    }
    vec3 v = vec3(VX[i], VY[i], VZ[i]) + a * dt;
    float v2 = dot(v, v);
    if (v2 > vCap * vCap) {
        v *= vCap / sqrt(v2);
        atomicAdd(StepMax[4], 1u);
    }
    VX[i] = v.x; VY[i] = v.y; VZ[i] = v.z;
    X[i] += v.x * dt; Y[i] += v.y * dt; Z[i] += v.z * dt;
}
