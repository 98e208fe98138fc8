#include "gisfluid/core/Solver.h"

#include <algorithm>
#include <cmath>

#include "gisfluid/core/Error.h"
#include "gisfluid/core/Kernels.h"
#include "gisfluid/core/Timer.h"

namespace gisfluid {
namespace {

using Index = std::ptrdiff_t;

/// Method "paper": Müller et al. 2003 kernels and EOS, as in Wang et al. 2012 §2.
class PaperSolver final : public Solver {
public:
    explicit PaperSolver(const SolverParams& p)
        : Solver(p), m_poly6(p.supportRadius), m_spiky(p.supportRadius), m_visc(p.supportRadius) {}
    const char* name() const override { return "paper"; }
    // p = k (rho - rho_0): dp/drho = k, so c = sqrt(k).
    float soundSpeed() const override { return std::sqrt(m_params.stiffness); }

    void computeAccelerations(Particles& p, const NeighborSearch& ns, StageTimes& ms) override {
        const Index n = Index(p.size());
        const float m = m_params.particleMass, rho0 = m_params.restDensity;
        {  // density, eq. (2.1) with A = rho: rho_i = sum_j m W_poly6(x_i - x_j, h)
            ScopedTimer t(ms.density);
            ns.dispatch([&](const auto& grid) {
#pragma omp parallel for schedule(static) if (n >= 1024)
                for (Index i = 0; i < n; ++i) {
                    float rho = 0.f;
                    grid.forEachNeighbor(std::uint32_t(i), [&](std::uint32_t, float, float, float,
                                                               float r2) { rho += m_poly6.W(r2); });
                    p.density[i] = m * rho;
                }
            });
        }
        {  // EOS p = k (rho - rho_0), no tension
            ScopedTimer t(ms.pressure);
            const float k = m_params.stiffness;
#pragma omp parallel for schedule(static) if (n >= 1024)
            for (Index i = 0; i < n; ++i) p.pressure[i] = std::max(0.f, k * (p.density[i] - rho0));
        }
        {  // forces, eq. (2.2): symmetric pressure gradient + viscosity Laplacian + gravity
            ScopedTimer t(ms.forces);
            const float nu = m_params.viscosity, g = m_params.gravity;
            ns.dispatch([&](const auto& grid) {
#pragma omp parallel for schedule(static) if (n >= 1024)
                for (Index i = 0; i < n; ++i) {
                    const float pi = p.pressure[i], rhoi = p.density[i];
                    const float vxi = p.vx[i], vyi = p.vy[i], vzi = p.vz[i];
                    float ax = 0.f, ay = 0.f, az = 0.f;
                    grid.forEachNeighbor(std::uint32_t(i), [&](std::uint32_t j, float dx, float dy,
                                                               float dz, float r2) {
                        if (j == std::uint32_t(i)) return;
                        const float r = std::sqrt(r2);
                        const float invRhoj = 1.f / p.density[j];
                        // -(1/rho_i) sum_j m (p_i + p_j) / (2 rho_j) grad W_spiky
                        const float fp = -m * (pi + p.pressure[j]) * 0.5f * invRhoj / rhoi *
                                         m_spiky.gradFactor(r);
                        // nu sum_j m / rho_j (v_j - v_i) lap W_visc
                        const float fv = nu * m * invRhoj * m_visc.laplacian(r);
                        ax += fp * dx + fv * (p.vx[j] - vxi);
                        ay += fp * dy + fv * (p.vy[j] - vyi);
                        az += fp * dz + fv * (p.vz[j] - vzi);
                    });
                    p.ax[i] = ax;
                    p.ay[i] = ay - g;
                    p.az[i] = az;
                }
            });
        }
    }

private:
    Poly6Kernel m_poly6;
    SpikyKernel m_spiky;
    ViscosityKernel m_visc;
};

/// Method "wcsph": Becker & Teschner 2007.
class WcsphSolver final : public Solver {
public:
    explicit WcsphSolver(const SolverParams& p) : Solver(p), m_kernel(p.supportRadius) {}
    const char* name() const override { return "wcsph"; }
    // Tait: dp/drho at rho_0 = 7 B / rho_0, so c = sqrt(7 B / rho_0).
    float soundSpeed() const override {
        return std::sqrt(7.f * m_params.stiffness / m_params.restDensity);
    }

    void computeAccelerations(Particles& p, const NeighborSearch& ns, StageTimes& ms) override {
        const Index n = Index(p.size());
        const float m = m_params.particleMass, rho0 = m_params.restDensity;
        {  // density, eq. (2.1) with the cubic spline
            ScopedTimer t(ms.density);
            ns.dispatch([&](const auto& grid) {
#pragma omp parallel for schedule(static) if (n >= 1024)
                for (Index i = 0; i < n; ++i) {
                    float rho = 0.f;
                    grid.forEachNeighbor(std::uint32_t(i),
                                         [&](std::uint32_t, float, float, float, float r2) {
                                             rho += m_kernel.W(std::sqrt(r2));
                                         });
                    p.density[i] = m * rho;
                }
            });
        }
        {  // Tait EOS, Becker & Teschner 2007 eq. (7): p = B ((rho / rho_0)^7 - 1), no tension;
           // p / rho^2 is stored for the force pass
            ScopedTimer t(ms.pressure);
            const float B = m_params.stiffness;
#pragma omp parallel for schedule(static) if (n >= 1024)
            for (Index i = 0; i < n; ++i) {
                const float ratio = p.density[i] / rho0;
                const float r2 = ratio * ratio, r7 = r2 * r2 * r2 * ratio;
                p.pressure[i] = std::max(0.f, B * (r7 - 1.f));
            }
        }
        {  // forces: pressure (B&T eq. 6), laminar viscosity (Morris 1997), gravity
            ScopedTimer t(ms.forces);
            const float nu = m_params.viscosity, g = m_params.gravity;
            const float h = m_params.supportRadius, eps = 0.01f * h * h;
            // Morris: a_i = 2 (d + 2) nu sum_j m / rho_j (v_ij . x_ij) / (|x_ij|^2 + 0.01 h^2) grad W
            const float viscCoef = 10.f * nu;
            ns.dispatch([&](const auto& grid) {
#pragma omp parallel for schedule(static) if (n >= 1024)
                for (Index i = 0; i < n; ++i) {
                    const float rhoi = p.density[i];
                    const float pri = p.pressure[i] / (rhoi * rhoi);
                    const float vxi = p.vx[i], vyi = p.vy[i], vzi = p.vz[i];
                    float ax = 0.f, ay = 0.f, az = 0.f;
                    grid.forEachNeighbor(std::uint32_t(i), [&](std::uint32_t j, float dx, float dy,
                                                               float dz, float r2) {
                        if (j == std::uint32_t(i)) return;
                        const float gw = m_kernel.gradFactor(std::sqrt(r2));
                        const float rhoj = p.density[j];
                        const float prj = p.pressure[j] / (rhoj * rhoj);
                        const float vdx = vxi - p.vx[j], vdy = vyi - p.vy[j], vdz = vzi - p.vz[j];
                        const float vDotX = vdx * dx + vdy * dy + vdz * dz;
                        const float f = -m * (pri + prj) * gw +
                                        viscCoef * (m / rhoj) * vDotX / (r2 + eps) * gw;
                        ax += f * dx;
                        ay += f * dy;
                        az += f * dz;
                    });
                    p.ax[i] = ax;
                    p.ay[i] = ay - g;
                    p.az[i] = az;
                }
            });
        }
    }

private:
    CubicSplineKernel m_kernel;
};

}  // namespace

const std::vector<std::string>& solverMethods() {
    static const std::vector<std::string> methods = {"paper", "wcsph"};
    return methods;
}

std::unique_ptr<Solver> makeSolver(const SolverParams& params) {
    if (params.method == "paper") return std::make_unique<PaperSolver>(params);
    if (params.method == "wcsph") return std::make_unique<WcsphSolver>(params);
    throw InputError("fluid.method: unknown method '" + params.method +
                     "' (expected one of: paper, wcsph)");
}

}  // namespace gisfluid
