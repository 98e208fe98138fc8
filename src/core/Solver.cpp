#include "gisfluid/core/Solver.h"

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "gisfluid/core/DensityMap.h"
#include "gisfluid/core/Dfsph.h"
#include "gisfluid/core/Error.h"
#include "gisfluid/core/Kernels.h"
#include "gisfluid/core/Timer.h"
#include "SlotPasses.h"

namespace gisfluid {
namespace {

using Index = std::ptrdiff_t;
using namespace slots;

/// The slot-order fast path (CountingSortGrid): particles are visited in the grid's sort order,
/// the stencil rows are computed once per cell and pruned per particle
/// (CountingSortGrid::forEachSlotWithStencil), and every row is a contiguous range of the
/// grid's sorted positions and of the per-slot scratch below, so the inner loops are
/// branch-free and vectorise (omp simd; AVX-512 with -march=native). The paper's per-cell lists
/// keep the generic forEachNeighbor passes: they are the reference.
template <class G>
constexpr bool kSlotOrder = std::is_same_v<std::decay_t<G>, CountingSortGrid>;

/// Method "paper": Müller et al. 2003 kernels and EOS, as in Wang et al. 2012 §2.
class PaperSolver final : public Solver {
public:
    explicit PaperSolver(const SolverParams& p)
        : Solver(p), m_poly6(p.supportRadius), m_spiky(p.supportRadius), m_visc(p.supportRadius) {}
    const char* name() const override { return "paper"; }
    // p = k (rho - rho_0): dp/drho = k, so c = sqrt(k).
    float soundSpeed() const override { return std::sqrt(m_params.stiffness); }

    void computeAccelerations(Particles& p, const NeighborSearch& ns, StageTimes& ms) override {
        if (ns.kind() == NeighborSearch::Kind::CountingSort) {
            ns.dispatch([&](const auto& grid) {
                if constexpr (kSlotOrder<decltype(grid)>) slotOrder(p, grid, ms);
            });
            return;
        }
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
            const float g = m_params.gravity;
            ns.dispatch([&](const auto& grid) {
                // the constants the neighbour lambda reads, declared here: clang 14 refuses a
                // lambda's use of the enclosing function's locals in an OpenMP loop of a
                // generic lambda
                const float mass = m_params.particleMass, nu = m_params.viscosity;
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
                        const float fp = -mass * (pi + p.pressure[j]) * 0.5f * invRhoj / rhoi *
                                         m_spiky.gradFactor(r);
                        // nu sum_j m / rho_j (v_j - v_i) lap W_visc
                        const float fv = nu * mass * invRhoj * m_visc.laplacian(r);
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
    /// The same three passes in slot order; density and EOS fused into one pass.
    void slotOrder(Particles& p, const CountingSortGrid& grid, StageTimes& ms) {
        const std::size_t n = p.size();
        const float m = m_params.particleMass, rho0 = m_params.restDensity, k = m_params.stiffness;
        const float h = m_params.supportRadius, h2 = h * h, tiny2 = 1e-18f * h2, tinyR = 1e-9f * h;
        const float poly6 = m_poly6.coef, spiky3 = -3.f * m_spiky.coef;
        const float lap = 45.f / (kPi * std::pow(h, 6.f));
        const float *X = grid.sortedX(), *Y = grid.sortedY(), *Z = grid.sortedZ();
        m_slots.resize(n);
        float *SVX = m_slots.vx.data(), *SVY = m_slots.vy.data(), *SVZ = m_slots.vz.data();
        float *SP = m_slots.a.data(), *SIR = m_slots.b.data();
        {  // density (2.1) with poly6, EOS p = k (rho - rho_0) without tension, and the gathers
            ScopedTimer t(ms.density);
            forEachSlotParallel(grid, n, [&](std::uint32_t s, const std::uint32_t (*rng)[2], int nr) {
                // captured constants as locals: invariant registers, not loads in the loop
                const float h2_ = h2;
                const float xi = X[s], yi = Y[s], zi = Z[s];
                alignas(64) float Lw[kLanes] = {};
                forEachLaneBlock(rng, nr, [&](std::uint32_t j0, int cnt) {
                    // contiguous rows: pointer + lane, so the loads are plain vector loads
                    const float* Xr = X + j0;
                    const float* Yr = Y + j0;
                    const float* Zr = Z + j0;
#pragma omp simd
                    for (int l = 0; l < kLanes; ++l) {
                        const bool valid = l < cnt;
                        const float dx = xi - Xr[l], dy = yi - Yr[l], dz = zi - Zr[l];
                        const float r2 = dx * dx + dy * dy + dz * dz;
                        const float d = h2_ - r2;
                        Lw[l] += (valid && r2 < h2_) ? d * d * d : 0.f;
                    }
                });
                const float w = hsum16(Lw);
                const std::uint32_t i = grid.particleOf(s);
                const float rho = m * (poly6 * w);
                const float pr = std::max(0.f, k * (rho - rho0));
                p.density[i] = rho;
                p.pressure[i] = pr;
                SP[s] = pr;
                SIR[s] = 1.f / rho;
                SVX[s] = p.vx[i];
                SVY[s] = p.vy[i];
                SVZ[s] = p.vz[i];
            }, kPruneDensity);
            // periodic ghosts: the neighbours' values are their sources'
            m_ghosts.build(grid, n, m_realCount, m_ghostSource);
            m_ghosts.copy(SP);
            m_ghosts.copy(SIR);
        }
        {  // forces (2.2): symmetric spiky pressure gradient, viscosity Laplacian, gravity
            ScopedTimer t(ms.forces);
            const float nu = m_params.viscosity, g = m_params.gravity;
            forEachSlotParallel(grid, n, [&](std::uint32_t s, const std::uint32_t (*rng)[2], int nr) {
                if (m_ghosts.ghostSlot(s)) return;  // a ghost is not integrated
                const float xi = X[s], yi = Y[s], zi = Z[s];
                const float vxi = SVX[s], vyi = SVY[s], vzi = SVZ[s];
                const float pi = SP[s], cp = -0.5f * m * SIR[s], cv = nu * m * lap;
                const float hl = h, h2l = h2, tiny2l = tiny2, tinyRl = tinyR, sp3 = spiky3;
                alignas(64) float Lax[kLanes] = {}, Lay[kLanes] = {}, Laz[kLanes] = {};
                forEachLaneBlock(rng, nr, [&](std::uint32_t j0, int cnt) {
                    // contiguous rows: pointer + lane, so the loads are plain vector loads
                    const float* SIRr = SIR + j0;
                    const float* SPr = SP + j0;
                    const float* SVXr = SVX + j0;
                    const float* SVYr = SVY + j0;
                    const float* SVZr = SVZ + j0;
                    const float* Xr = X + j0;
                    const float* Yr = Y + j0;
                    const float* Zr = Z + j0;
#pragma omp simd
                    for (int l = 0; l < kLanes; ++l) {
                        const bool valid = l < cnt;
                        const float dx = xi - Xr[l], dy = yi - Yr[l], dz = zi - Zr[l];
                        const float r2 = dx * dx + dy * dy + dz * dz;
                        const bool in = valid & (r2 < h2l);
                        const float rr = slotSqrt(r2);
                        const float d = hl - rr;
                        // spiky gradient factor -3 coef (h - r)^2 / r, 0 at r = 0 and outside h
                        // every load and division unconditional, then selects: no branch
                        const float pj = SPr[l], irj = SIRr[l];
                        const float vxj = SVXr[l], vyj = SVYr[l], vzj = SVZr[l];
                        const float invR = 1.f / (rr > tinyRl ? rr : tinyRl);
                        const float mIn = in ? 1.f : 0.f, mGrad = (in & (r2 > tiny2l)) ? 1.f : 0.f;
                        const float gs = mGrad * (sp3 * d * d * invR);
                        const float fp = cp * (pi + pj) * irj * gs;
                        const float fv = mIn * (cv * irj * d);
                        Lax[l] += fp * dx + fv * (vxj - vxi);
                        Lay[l] += fp * dy + fv * (vyj - vyi);
                        Laz[l] += fp * dz + fv * (vzj - vzi);
                    }
                });
                const float ax = hsum16(Lax);
                const float ay = hsum16(Lay);
                const float az = hsum16(Laz);
                const std::uint32_t i = grid.particleOf(s);
                p.ax[i] = ax;
                p.ay[i] = ay - g;
                p.az[i] = az;
            }, true);
        }
    }

    Poly6Kernel m_poly6;
    SpikyKernel m_spiky;
    ViscosityKernel m_visc;
    SlotScratch m_slots;
    GhostSlots m_ghosts;
};

/// Method "wcsph": Becker & Teschner 2007.
class WcsphSolver final : public Solver {
public:
    explicit WcsphSolver(const SolverParams& p)
        : Solver(p), m_kernel(p.supportRadius), m_phi(p.supportRadius, 0.5f * p.supportRadius) {}
    const char* name() const override { return "wcsph"; }
    // Tait: dp/drho at rho_0 = 7 B / rho_0, so c = sqrt(7 B / rho_0).
    float soundSpeed() const override {
        return std::sqrt(7.f * m_params.stiffness / m_params.restDensity);
    }

    void computeAccelerations(Particles& p, const NeighborSearch& ns, StageTimes& ms) override {
        if (ns.kind() == NeighborSearch::Kind::CountingSort) {
            ns.dispatch([&](const auto& grid) {
                if constexpr (kSlotOrder<decltype(grid)>) slotOrder(p, grid, ms);
            });
            return;
        }
        const Index n = Index(p.size());
        const float m = m_params.particleMass, rho0 = m_params.restDensity;
        m_rho.resize(std::size_t(n));
        m_bax.resize(std::size_t(n));
        m_bay.resize(std::size_t(n));
        m_baz.resize(std::size_t(n));
        {  // density, eq. (2.1) with the cubic spline, plus the boundary's share (density map)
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
        {  // Tait EOS, Becker & Teschner 2007 eq. (7): p = B ((rho / rho_0)^7 - 1), no tension,
           // on the density with the boundary's share; and the boundary's pressure push
            ScopedTimer t(ms.pressure);
            const float B = m_params.stiffness;
#pragma omp parallel for schedule(static) if (n >= 1024)
            for (Index i = 0; i < n; ++i) {
                float share, bgx, bgy, bgz;  // 0 without terrain or tank
                m_phi.shareAt(m_terrain, m_box, p.x[i], p.y[i], p.z[i], share, bgx, bgy, bgz);
                const float rho = p.density[i] + rho0 * share;
                const float ratio = rho / rho0;
                const float r2 = ratio * ratio, r7 = r2 * r2 * r2 * ratio;
                const float pr = std::max(0.f, B * (r7 - 1.f));
                p.pressure[i] = pr;
                m_rho[std::size_t(i)] = rho;
                const float push = kBoundaryPressure * pr / (rho * rho) * rho0;
                m_bax[std::size_t(i)] = push * bgx;
                m_bay[std::size_t(i)] = push * bgy;
                m_baz[std::size_t(i)] = push * bgz;
            }
        }
        {  // forces: pressure (B&T eq. 6), laminar viscosity (Morris 1997), gravity
            ScopedTimer t(ms.forces);
            const float g = m_params.gravity;
            ns.dispatch([&](const auto& grid) {
                // declared here, not outside the generic lambda: as PaperSolver's (clang 14)
                const float mass = m_params.particleMass, h = m_params.supportRadius, eps = 0.01f * h * h;
                // Morris: a_i = 2 (d + 2) nu sum_j m / rho_j (v_ij . x_ij) / (|x_ij|^2 + 0.01 h^2) grad W
                const float viscCoef = 10.f * m_params.viscosity;
#pragma omp parallel for schedule(static) if (n >= 1024)
                for (Index i = 0; i < n; ++i) {
                    const float rhoi = m_rho[std::size_t(i)];
                    const float pri = p.pressure[i] / (rhoi * rhoi);
                    const float vxi = p.vx[i], vyi = p.vy[i], vzi = p.vz[i];
                    float ax = 0.f, ay = 0.f, az = 0.f;
                    grid.forEachNeighbor(std::uint32_t(i), [&](std::uint32_t j, float dx, float dy,
                                                               float dz, float r2) {
                        if (j == std::uint32_t(i)) return;
                        const float gw = m_kernel.gradFactor(std::sqrt(r2));
                        const float rhoj = m_rho[j];
                        const float prj = p.pressure[j] / (rhoj * rhoj);
                        const float vdx = vxi - p.vx[j], vdy = vyi - p.vy[j], vdz = vzi - p.vz[j];
                        const float vDotX = vdx * dx + vdy * dy + vdz * dz;
                        const float f = -mass * (pri + prj) * gw +
                                        viscCoef * (mass / rhoj) * vDotX / (r2 + eps) * gw;
                        ax += f * dx;
                        ay += f * dy;
                        az += f * dz;
                    });
                    p.ax[i] = ax - m_bax[std::size_t(i)];
                    p.ay[i] = ay - m_bay[std::size_t(i)] - g;
                    p.az[i] = az - m_baz[std::size_t(i)];
                }
            });
        }
    }

private:
    /// The boundary (Koschier & Bender 2017's density map, as dfsph has it: HalfSpaceDensity)
    /// enters the density, so water beside a wall or on the ground reads ρ0 where it stands at
    /// the rest spacing, and the wall pushes with the particle's own pressure once,
    /// -(p_i / ρ_i²) ∇ρ_b (Akinci et al. 2012, SPlisHSPlasH). Without the map the first layers
    /// had to pack closer until their own sum read ρ0: a settled 0.2 m column stood 4 % short
    /// and the axis pressure read 4.6 % low; with it the column stands within 0.4 % and the
    /// pressure within 1.3 %. The mirrored 2 p_i (p_b = p_i in the symmetric force) was measured
    /// too: the pressure read 3.9 % low (docs/validation.md).
    static constexpr float kBoundaryPressure = 1.f;

    /// The same passes in slot order; density and the Tait EOS fused into one pass.
    void slotOrder(Particles& p, const CountingSortGrid& grid, StageTimes& ms) {
        const std::size_t n = p.size();
        const float m = m_params.particleMass, rho0 = m_params.restDensity, B = m_params.stiffness;
        const float h = m_params.supportRadius, h2 = h * h, tiny2 = 1e-18f * h2, tinyR = 1e-9f * h;
        const float invH = m_kernel.invH, kk = m_kernel.k, lk = m_kernel.l;
        const float *X = grid.sortedX(), *Y = grid.sortedY(), *Z = grid.sortedZ();
        m_slots.resize(n);
        float *SVX = m_slots.vx.data(), *SVY = m_slots.vy.data(), *SVZ = m_slots.vz.data();
        float *SPR = m_slots.a.data(), *SVR = m_slots.b.data();
        m_bax.resize(n + CountingSortGrid::kSlotPad);
        m_bay.resize(n + CountingSortGrid::kSlotPad);
        m_baz.resize(n + CountingSortGrid::kSlotPad);
        float *BAX = m_bax.data(), *BAY = m_bay.data(), *BAZ = m_baz.data();
        const float nu = m_params.viscosity, g = m_params.gravity, eps = 0.01f * h * h;
        const float viscCoef = 10.f * nu;  // Morris: 2 (d + 2) nu
        {  // density (2.1) with the cubic spline, Tait EOS (no tension), and the gathers
            ScopedTimer t(ms.density);
            forEachSlotParallel(grid, n, [&](std::uint32_t s, const std::uint32_t (*rng)[2], int nr) {
                // captured constants as locals: invariant registers, not loads in the loop
                const float h2_ = h2, invH_ = invH, kk_ = kk;
                const float xi = X[s], yi = Y[s], zi = Z[s];
                alignas(64) float Lw[kLanes] = {};
                forEachLaneBlock(rng, nr, [&](std::uint32_t j0, int cnt) {
                    // contiguous rows: pointer + lane, so the loads are plain vector loads
                    const float* Xr = X + j0;
                    const float* Yr = Y + j0;
                    const float* Zr = Z + j0;
#pragma omp simd
                    for (int l = 0; l < kLanes; ++l) {
                        const bool valid = l < cnt;
                        const float dx = xi - Xr[l], dy = yi - Yr[l], dz = zi - Zr[l];
                        const float r2 = dx * dx + dy * dy + dz * dz;
                        const float q = slotSqrt(r2) * invH_;
                        const float d = 1.f - q;
                        const float wn = q <= 0.5f ? kk_ * (6.f * q * q * q - 6.f * q * q + 1.f) : kk_ * 2.f * d * d * d;
                        Lw[l] += (valid && r2 < h2_) ? wn : 0.f;
                    }
                });
                const float w = hsum16(Lw);
                const std::uint32_t i = grid.particleOf(s);
                float share, bgx, bgy, bgz;  // 0 without terrain or tank
                m_phi.shareAt(m_terrain, m_box, xi, yi, zi, share, bgx, bgy, bgz);
                const float rhoFluid = m * w, rho = rhoFluid + rho0 * share;
                const float ratio = rho / rho0;
                const float q2 = ratio * ratio, r7 = q2 * q2 * q2 * ratio;
                const float pr = std::max(0.f, B * (r7 - 1.f));
                p.density[i] = rhoFluid;  // as dfsph reports it: the boundary's share is the solver's
                p.pressure[i] = pr;
                SPR[s] = pr / (rho * rho);
                const float push = kBoundaryPressure * SPR[s] * rho0;
                BAX[s] = push * bgx;
                BAY[s] = push * bgy;
                BAZ[s] = push * bgz;
                SVR[s] = viscCoef * (m / rho);
                SVX[s] = p.vx[i];
                SVY[s] = p.vy[i];
                SVZ[s] = p.vz[i];
            }, kPruneDensity);
            // periodic ghosts: the neighbours' values are their sources' (a ghost's own sum
            // misses the particles beyond its band)
            m_ghosts.build(grid, n, m_realCount, m_ghostSource);
            m_ghosts.copy(SPR);
            m_ghosts.copy(SVR);
        }
        {  // forces: pressure (B&T eq. 6), laminar viscosity (Morris 1997), gravity
            ScopedTimer t(ms.forces);
            const float gl = lk * invH;
            forEachSlotParallel(grid, n, [&](std::uint32_t s, const std::uint32_t (*rng)[2], int nr) {
                if (m_ghosts.ghostSlot(s)) return;  // a ghost is not integrated
                // captured constants as locals: invariant registers, not loads in the loop
                const float h2_ = h2, tiny2_ = tiny2, tinyR_ = tinyR, invH_ = invH, gl_ = gl, eps_ = eps, m_ = m;
                const float xi = X[s], yi = Y[s], zi = Z[s];
                const float vxi = SVX[s], vyi = SVY[s], vzi = SVZ[s];
                const float pri = SPR[s];
                alignas(64) float Lax[kLanes] = {}, Lay[kLanes] = {}, Laz[kLanes] = {};
                forEachLaneBlock(rng, nr, [&](std::uint32_t j0, int cnt) {
                    // contiguous rows: pointer + lane, so the loads are plain vector loads
                    const float* SPRr = SPR + j0;
                    const float* SVRr = SVR + j0;
                    const float* SVXr = SVX + j0;
                    const float* SVYr = SVY + j0;
                    const float* SVZr = SVZ + j0;
                    const float* Xr = X + j0;
                    const float* Yr = Y + j0;
                    const float* Zr = Z + j0;
#pragma omp simd
                    for (int l = 0; l < kLanes; ++l) {
                        const bool valid = l < cnt;
                        const float dx = xi - Xr[l], dy = yi - Yr[l], dz = zi - Zr[l];
                        const float r2 = dx * dx + dy * dy + dz * dz;
                        const float rr = slotSqrt(r2);
                        const float q = rr * invH_;
                        const float d = 1.f - q;
                        // cubic spline gradient factor (grad W = gw x), 0 at r = 0 and outside h
                        const float gq = q <= 0.5f ? q * (3.f * q - 2.f) : -d * d;
                        const bool in = valid & (r2 < h2_);
                        // every load and division unconditional, then selects: no branch
                        const float prj = SPRr[l], vrj = SVRr[l];
                        const float vxj = SVXr[l], vyj = SVYr[l], vzj = SVZr[l];
                        // f = (vr v.x / (r^2 + eps) - m (pr_i + pr_j)) gl gq / r with one
                        // division: 1 / (r (r^2 + eps))
                        const float re = r2 + eps_;
                        const float inv = 1.f / ((rr > tinyR_ ? rr : tinyR_) * re);
                        const float mGrad = (in & (r2 > tiny2_)) ? 1.f : 0.f;
                        const float vdx = vxi - vxj, vdy = vyi - vyj, vdz = vzi - vzj;
                        const float vDotX = vdx * dx + vdy * dy + vdz * dz;
                        const float f = mGrad * (gl_ * gq * inv) * (vrj * vDotX - m_ * (pri + prj) * re);
                        Lax[l] += f * dx;
                        Lay[l] += f * dy;
                        Laz[l] += f * dz;
                    }
                });
                const float ax = hsum16(Lax);
                const float ay = hsum16(Lay);
                const float az = hsum16(Laz);
                const std::uint32_t i = grid.particleOf(s);
                p.ax[i] = ax - BAX[s];
                p.ay[i] = ay - BAY[s] - g;
                p.az[i] = az - BAZ[s];
            }, true);
        }
    }

    CubicSplineKernel m_kernel;
    HalfSpaceDensity m_phi;
    SlotScratch m_slots;
    GhostSlots m_ghosts;
    std::vector<float> m_rho;                ///< per particle: the density with the boundary's share (lists path)
    std::vector<float> m_bax, m_bay, m_baz;  ///< the boundary's pressure push (per slot, or per particle)
};

}  // namespace

const std::vector<std::string>& solverMethods() {
    static const std::vector<std::string> methods = {"paper", "wcsph", "dfsph"};
    return methods;
}

std::size_t appendPeriodicGhosts(Particles& p, int axis, float lo, float hi, float h,
                                 std::vector<std::uint32_t>& ghostSource) {
    ghostSource.clear();
    const std::size_t n = p.size();
    const float L = hi - lo;
    const std::vector<float>& c = axis == 0 ? p.x : axis == 1 ? p.y : p.z;
    // the band within h of the low face is copied beyond the high face (+L), then the band
    // within h of the high face beyond the low one (-L)
    for (std::size_t i = 0; i < n; ++i)
        if (c[i] < lo + h) ghostSource.push_back(std::uint32_t(i));
    const std::size_t up = ghostSource.size();
    for (std::size_t i = 0; i < n; ++i)
        if (c[i] >= hi - h) ghostSource.push_back(std::uint32_t(i));
    const std::size_t g = ghostSource.size();
    auto copy = [&](auto& a) {
        a.resize(n + g);
        for (std::size_t k = 0; k < g; ++k) a[n + k] = a[ghostSource[k]];
    };
    p.forEachArray(copy, copy);
    std::vector<float>& cc = axis == 0 ? p.x : axis == 1 ? p.y : p.z;
    for (std::size_t k = 0; k < g; ++k) cc[n + k] += k < up ? L : -L;
    return g;
}

std::unique_ptr<Solver> makeSolver(const SolverParams& params) {
    if (params.method == "paper") return std::make_unique<PaperSolver>(params);
    if (params.method == "wcsph") return std::make_unique<WcsphSolver>(params);
    if (params.method == "dfsph") return std::make_unique<DfsphSolver>(params);
    throw InputError("fluid.method: unknown method '" + params.method +
                     "' (expected one of: paper, wcsph, dfsph)");
}

}  // namespace gisfluid
