// wcsph's equation of state, Becker & Teschner 2007 eq. (7): p = B ((rho / rho_0)^7 - 1), cut
// at 0 (no tension at the free surface), as WcsphSolver.
layout(local_size_x = 128) in;
SSBO_DENSITY SSBO_PRESSURE
uniform uint n;
uniform float restDensity;
uniform float stiffness;

void main() {
    uint i = globalIndex();
    if (i >= n) return;
    float ratio = Density[i] / restDensity;
    float r2 = ratio * ratio, r7 = r2 * r2 * r2 * ratio;
    Pressure[i] = max(0.0, stiffness * (r7 - 1.0));
}
