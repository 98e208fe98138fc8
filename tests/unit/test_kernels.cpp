// Tests of the SPH smoothing kernels (Kernels.h): normalisation, sign and support, gradients
// against finite differences, and the viscosity Laplacian.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

#include "gisfluid/core/Kernels.h"

using namespace gisfluid;

namespace {

constexpr double kPiD = 3.14159265358979323846;

/// W as a function of the distance r, for every kernel (Poly6 takes r^2).
using RadialFn = std::function<double(double)>;

RadialFn radialW(const char* which, float h) {
    const std::string k = which;
    if (k == "poly6") {
        Poly6Kernel K(h);
        return [K](double r) { return double(K.W(float(r * r))); };
    }
    if (k == "spiky") {
        SpikyKernel K(h);
        return [K](double r) { return double(K.W(float(r))); };
    }
    if (k == "viscosity") {
        ViscosityKernel K(h);
        return [K](double r) { return double(K.W(float(r))); };
    }
    CubicSplineKernel K(h);
    return [K](double r) { return double(K.W(float(r))); };
}

/// The gradient factor g (∇W = g x) as a function of r, for the kernels that have one.
RadialFn radialG(const char* which, float h) {
    const std::string k = which;
    if (k == "poly6") {
        Poly6Kernel K(h);
        return [K](double r) { return double(K.gradFactor(float(r * r))); };
    }
    if (k == "spiky") {
        SpikyKernel K(h);
        return [K](double r) { return double(K.gradFactor(float(r))); };
    }
    CubicSplineKernel K(h);
    return [K](double r) { return double(K.gradFactor(float(r))); };
}

/// ∫ 4π r² f(r) dr over [0, h] by the composite midpoint rule (fine for the 1/r singularity of
/// the viscosity kernel, where r² W ~ r stays bounded).
double radialIntegral(const RadialFn& f, double h, int steps = 200000) {
    const double dr = h / steps;
    double s = 0.0;
    for (int i = 0; i < steps; ++i) {
        const double r = (i + 0.5) * dr;
        s += 4.0 * kPiD * r * r * f(r);
    }
    return s * dr;
}

const char* const kAllKernels[] = {"poly6", "spiky", "viscosity", "cubic"};
const char* const kGradKernels[] = {"poly6", "spiky", "cubic"};
const float kRadii[] = {0.1f, 1.f, 2.5f};

}  // namespace

TEST(Kernels, AllFourIntegrateToOneOverTheSupportSphere) {
    for (const char* name : kAllKernels)
        for (float h : kRadii) {
            const double integral = radialIntegral(radialW(name, h), h);
            EXPECT_NEAR(integral, 1.0, 1e-3) << name << " h=" << h;
        }
}

TEST(Kernels, NonNegativeInsideAndExactlyZeroBeyondSupport) {
    for (const char* name : kAllKernels)
        for (float h : kRadii) {
            const RadialFn W = radialW(name, h);
            const double peak = std::max(W(0.0), W(0.05 * h));  // viscosity W(0) is defined as 0
            for (int i = 0; i <= 3000; ++i) {
                const double r = 1.5 * h * i / 3000.0;
                const double w = W(r);
                if (r >= h) {
                    EXPECT_EQ(w, 0.0) << name << " h=" << h << " r=" << r;
                } else if (std::string(name) == "viscosity") {
                    // W_visc ~ (1 - q)^3 near q = 1 is a difference of O(1) terms in float:
                    // allow a rounding-size undershoot (1e-6 of the peak), nothing more.
                    EXPECT_GE(w, -1e-6 * peak) << name << " h=" << h << " r=" << r;
                } else {
                    EXPECT_GE(w, 0.0) << name << " h=" << h << " r=" << r;
                }
            }
            EXPECT_EQ(W(double(h)), 0.0) << name;
        }
}

TEST(Kernels, PeakValuesAndMonotoneDecay) {
    const float h = 1.3f;
    EXPECT_NEAR(Poly6Kernel(h).W(0.f), 315.0 / (64.0 * kPiD * std::pow(1.3, 3)), 1e-5);
    EXPECT_NEAR(SpikyKernel(h).W(0.f), 15.0 / (kPiD * std::pow(1.3, 3)), 1e-5);
    EXPECT_NEAR(CubicSplineKernel(h).W(0.f), 8.0 / (kPiD * std::pow(1.3, 3)), 1e-5);
    for (const char* name : {"poly6", "spiky", "cubic"}) {
        const RadialFn W = radialW(name, h);
        for (int i = 1; i <= 1000; ++i) {
            const double r0 = h * (i - 1) / 1000.0, r1 = h * i / 1000.0;
            EXPECT_LE(W(r1), W(r0) * (1 + 1e-6)) << name << " r=" << r1;
        }
    }
}

TEST(Kernels, CubicSplineContinuousAtHalfSupport) {
    const float h = 2.f;
    CubicSplineKernel K(h);
    const float rh = 0.5f * h, e = 1e-4f * h;
    EXPECT_NEAR(K.W(rh - e), K.W(rh + e), 1e-3 * K.W(0.f));
    EXPECT_NEAR(K.W(rh), 0.25f * K.k, 1e-6 * K.k);
    // the gradient magnitude g r is continuous too (C^1 spline)
    EXPECT_NEAR(K.gradFactor(rh - e) * (rh - e), K.gradFactor(rh + e) * (rh + e),
                1e-3 * std::abs(K.gradFactor(rh) * rh));
}

TEST(Kernels, GradientIsAntisymmetricInThePair) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    for (const char* name : kGradKernels) {
        const float h = 1.f;
        const RadialFn G = radialG(name, h);
        for (int t = 0; t < 500; ++t) {
            const float xi[3] = {u(rng), u(rng), u(rng)}, xj[3] = {u(rng), u(rng), u(rng)};
            float dij[3], dji[3];
            for (int a = 0; a < 3; ++a) { dij[a] = xi[a] - xj[a]; dji[a] = xj[a] - xi[a]; }
            const double rij = std::sqrt(double(dij[0]) * dij[0] + double(dij[1]) * dij[1] + double(dij[2]) * dij[2]);
            const double rji = std::sqrt(double(dji[0]) * dji[0] + double(dji[1]) * dji[1] + double(dji[2]) * dji[2]);
            const double gij = G(rij), gji = G(rji);
            for (int a = 0; a < 3; ++a) EXPECT_EQ(gij * dij[a], -(gji * dji[a])) << name;
        }
    }
}

TEST(Kernels, GradientMatchesFiniteDifferencesOfW) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (const char* name : kGradKernels)
        for (float h : kRadii) {
            const RadialFn W = radialW(name, h), G = radialG(name, h);
            // scale of the gradient: its largest magnitude over the support
            double gmax = 0.0;
            for (int i = 1; i < 1000; ++i) {
                const double r = h * i / 1000.0;
                gmax = std::max(gmax, std::abs(G(r) * r));
            }
            const double step = 1e-3 * h;
            int tested = 0;
            while (tested < 200) {
                double x[3] = {u(rng) * h, u(rng) * h, u(rng) * h};
                const double r = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
                // away from r = 0 (spiky is a cone there) and from the support edge
                if (r < 0.05 * h || r > 0.97 * h) continue;
                ++tested;
                const double g = G(r);
                for (int a = 0; a < 3; ++a) {
                    double xp[3] = {x[0], x[1], x[2]}, xm[3] = {x[0], x[1], x[2]};
                    xp[a] += step;
                    xm[a] -= step;
                    const double rp = std::sqrt(xp[0] * xp[0] + xp[1] * xp[1] + xp[2] * xp[2]);
                    const double rm = std::sqrt(xm[0] * xm[0] + xm[1] * xm[1] + xm[2] * xm[2]);
                    const double fd = (W(rp) - W(rm)) / (2.0 * step);
                    EXPECT_NEAR(g * x[a], fd, 3e-3 * gmax) << name << " h=" << h << " r=" << r;
                }
            }
        }
}

TEST(Kernels, GradientPointsTowardTheCentreAndVanishesOutside) {
    for (const char* name : kGradKernels)
        for (float h : kRadii) {
            const RadialFn G = radialG(name, h);
            for (int i = 1; i < 1000; ++i) {
                const double r = h * i / 1000.0;
                // ∇W . x = g r^2 < 0: W falls outward, the gradient points at the centre
                EXPECT_LT(G(r), 0.0) << name << " h=" << h << " r=" << r;
            }
            EXPECT_EQ(G(h), 0.0) << name;
            EXPECT_EQ(G(1.2 * h), 0.0) << name;
            EXPECT_TRUE(std::isfinite(G(0.0))) << name;
        }
    // at r = 0 the direction is undefined: spiky and cubic return exactly 0 (no NaN from 1/r)
    EXPECT_EQ(SpikyKernel(1.f).gradFactor(0.f), 0.f);
    EXPECT_EQ(CubicSplineKernel(1.f).gradFactor(0.f), 0.f);
}

TEST(Kernels, ViscosityLaplacianIsPositiveAndMatchesW) {
    for (float h : kRadii) {
        ViscosityKernel K(h);
        // ∇²W = 45 / (π h^6) (h - r) >= 0, zero at and beyond h
        for (int i = 0; i < 1000; ++i) {
            const float r = h * i / 1000.f;
            EXPECT_GT(K.laplacian(r), 0.f) << "h=" << h << " r=" << r;
        }
        EXPECT_EQ(K.laplacian(h), 0.f);
        EXPECT_EQ(K.laplacian(1.5f * h), 0.f);
        // ∫ 4π r² ∇²W dr over (0, h) = 15 / h²: by Gauss, the flux of ∇W through r = h (zero, W' = 0
        // there) minus the flux into the 1/r singularity at the centre (-2π coef h = -15 / h²).
        const double integral =
            radialIntegral([&](double r) { return double(K.laplacian(float(r))); }, h);
        EXPECT_NEAR(integral * h * h, 15.0, 15.0 * 1e-4) << "h=" << h;
        // the Laplacian really is that of W: W'' + 2 W' / r by finite differences (double precision
        // evaluation of the float W would be too noisy, so use its closed form in double)
        const double c = 15.0 / (2.0 * kPiD * std::pow(double(h), 3));
        auto Wd = [&](double r) {
            const double q = r / h;
            return c * (-0.5 * q * q * q + q * q + 0.5 / q - 1.0);
        };
        for (int i = 1; i < 20; ++i) {
            const double r = h * (0.05 + 0.9 * i / 20.0), e = 1e-4 * h;
            const double w1 = (Wd(r + e) - Wd(r - e)) / (2 * e);
            const double w2 = (Wd(r + e) - 2 * Wd(r) + Wd(r - e)) / (e * e);
            const double lap = w2 + 2.0 * w1 / r;
            EXPECT_NEAR(K.laplacian(float(r)), lap, 1e-4 * K.laplacian(0.f)) << "h=" << h << " r=" << r;
            // and the float W agrees with the closed form
            EXPECT_NEAR(K.W(float(r)), Wd(r), 1e-5 * Wd(0.05 * h));
        }
    }
}
