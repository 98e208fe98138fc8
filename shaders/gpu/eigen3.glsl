// The eigen-decomposition of a symmetric 3 x 3 matrix in float, for the anisotropic kernels'
// covariances (surface_aniso.comp; test_gpu_aniso_surface checks it against Eigen).
// Cyclic Jacobi (Numerical Recipes §11.1): rotations P_pq with P_pp = P_qq = c, P_pq = s,
// P_qp = -s zero a_pq in A' = P^T A P; V accumulates them (its columns: the eigenvectors).
// A 3 x 3 converges quadratically: a few sweeps reach float's precision.
void jacobiEigen(inout mat3 a, out mat3 v) {
    v = mat3(1.0);
    for (int sweep = 0; sweep < 8; ++sweep) {
        float off = a[1][0] * a[1][0] + a[2][0] * a[2][0] + a[2][1] * a[2][1];
        float diag = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
        if (!(off > 1e-14 * diag)) break;
        for (int k = 0; k < 3; ++k) {
            int p = k == 2 ? 1 : 0, q = k == 0 ? 1 : 2;
            float apq = a[q][p];
            if (apq == 0.0) continue;
            float theta = (a[q][q] - a[p][p]) / (2.0 * apq);
            float t = abs(theta) > 1e18 ? 0.5 / theta : sign(theta) / (abs(theta) + sqrt(theta * theta + 1.0));
            if (theta == 0.0) t = 1.0;
            float c = inversesqrt(t * t + 1.0), s = t * c;
            mat3 r = mat3(1.0);  // column-major: r[col][row]
            r[p][p] = c;
            r[q][q] = c;
            r[q][p] = s;   // row p, column q
            r[p][q] = -s;  // row q, column p
            a = transpose(r) * a * r;
            a[q][p] = a[p][q] = 0.0;
            v = v * r;
        }
    }
}
