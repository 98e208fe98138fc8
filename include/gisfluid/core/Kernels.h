#pragma once
/// @file Kernels.h
/// SPH smoothing kernels, all with compact support radius h (W = 0 for r >= h).
///  - Müller, Charypar & Gross 2003, "Particle-based fluid simulation for interactive
///    applications" (SCA'03): poly6 (density), spiky (pressure gradient), viscosity (Laplacian).
///    These are the kernels of method `paper`.
///  - Monaghan 1992 cubic spline in the support-radius form used by SPlisHSPlasH
///    (CubicKernel), for method `wcsph` (Becker & Teschner 2007).
/// Functions take r^2 or r and return scalars; a gradient is returned as the factor g with
/// ∇W(x_ij) = g * x_ij, so callers multiply by the difference vector and no sqrt is wasted.
#include <cmath>

namespace gisfluid {

constexpr float kPi = 3.14159265358979323846f;

/// W_poly6(r) = 315 / (64 π h^9) (h^2 - r^2)^3  for r < h   [Müller 2003, eq. 20]
struct Poly6Kernel {
    float h, h2, coef;
    explicit Poly6Kernel(float h_) : h(h_), h2(h_ * h_), coef(315.f / (64.f * kPi * std::pow(h_, 9.f))) {}
    float W(float r2) const {
        const float d = h2 - r2;
        return r2 < h2 ? coef * d * d * d : 0.f;
    }
    /// ∇W = -6 * 315/(64 π h^9) (h^2 - r^2)^2 x   (factor g with ∇W = g x)
    float gradFactor(float r2) const {
        const float d = h2 - r2;
        return r2 < h2 ? -6.f * coef * d * d : 0.f;
    }
};

/// W_spiky(r) = 15 / (π h^6) (h - r)^3,  ∇W = -45 / (π h^6) (h - r)^2 x / r   [Müller 2003, eq. 21]
struct SpikyKernel {
    float h, coef;
    explicit SpikyKernel(float h_) : h(h_), coef(15.f / (kPi * std::pow(h_, 6.f))) {}
    float W(float r) const {
        const float d = h - r;
        return r < h ? coef * d * d * d : 0.f;
    }
    /// factor g with ∇W = g x (0 at r = 0 where the direction is undefined)
    float gradFactor(float r) const {
        const float d = h - r;
        return (r < h && r > 1e-9f * h) ? -3.f * coef * d * d / r : 0.f;
    }
};

/// Viscosity kernel [Müller 2003, eq. 22]: ∇²W_visc(r) = 45 / (π h^6) (h - r).
struct ViscosityKernel {
    float h, coef;
    explicit ViscosityKernel(float h_) : h(h_), coef(15.f / (2.f * kPi * std::pow(h_, 3.f))) {}
    /// W(r) = 15/(2π h^3) (-r^3/(2h^3) + r^2/h^2 + h/(2r) - 1); singular at r = 0 (never used
    /// for density, only its Laplacian enters the force).
    float W(float r) const {
        if (r >= h || r <= 0.f) return 0.f;
        const float q = r / h;
        return coef * (-0.5f * q * q * q + q * q + 0.5f / q - 1.f);
    }
    float laplacian(float r) const { return r < h ? 45.f / (kPi * std::pow(h, 6.f)) * (h - r) : 0.f; }
};

/// Cubic spline, support radius h, q = r/h  [Monaghan 1992; SPlisHSPlasH CubicKernel]:
///   W = k (6q^3 - 6q^2 + 1) for q <= 1/2,  W = 2k (1 - q)^3 for q <= 1,  k = 8 / (π h^3).
struct CubicSplineKernel {
    float h, invH, k, l;
    explicit CubicSplineKernel(float h_)
        : h(h_), invH(1.f / h_), k(8.f / (kPi * h_ * h_ * h_)), l(48.f / (kPi * h_ * h_ * h_)) {}
    float W(float r) const {
        const float q = r * invH;
        if (q >= 1.f) return 0.f;
        if (q <= 0.5f) return k * (6.f * q * q * q - 6.f * q * q + 1.f);
        const float d = 1.f - q;
        return k * 2.f * d * d * d;
    }
    /// factor g with ∇W = g x
    float gradFactor(float r) const {
        const float q = r * invH;
        if (q >= 1.f || r <= 1e-9f * h) return 0.f;
        const float gradq = invH / r;  // ∇q = x / (r h)
        if (q <= 0.5f) return l * q * (3.f * q - 2.f) * gradq;
        const float d = 1.f - q;
        return -l * d * d * gradq;
    }
};

}  // namespace gisfluid
