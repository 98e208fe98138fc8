// Tests of the SPH solvers (Solver.h): method selection, rest density of a lattice block,
// momentum conservation of the pressure force, gravity, and robustness to coincident particles.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "gisfluid/core/Error.h"
#include "gisfluid/core/Particles.h"
#include "gisfluid/core/Solver.h"

using namespace gisfluid;

namespace {

constexpr float kR = 0.25f;  ///< particle radius r: spacing 2r, h = 4r

SolverParams baseParams(const std::string& method) {
    SolverParams sp;
    sp.method = method;
    sp.supportRadius = 4.f * kR;
    sp.restDensity = 1000.f;
    sp.particleMass = sp.restDensity * std::pow(2.f * kR, 3.f);
    sp.stiffness = method == "paper" ? 900.f : 1.0e5f;
    sp.viscosity = 0.f;
    sp.gravity = 9.81f;
    return sp;
}

/// An n^3 lattice at spacing 2r starting at `origin`.
Particles latticeBlock(int n, float ox = 0.f, float oy = 0.f, float oz = 0.f) {
    Particles p;
    std::uint32_t id = 0;
    for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k)
            for (int i = 0; i < n; ++i)
                p.push(ox + 2 * kR * i, oy + 2 * kR * j, oz + 2 * kR * k, 0, 0, 0, 0, id++);
    return p;
}

void compute(Solver& s, Particles& p, NeighborSearch::Kind kind = NeighborSearch::Kind::CountingSort) {
    NeighborSearch ns(kind);
    ns.build(p, s.params().supportRadius);
    StageTimes ms;
    s.computeAccelerations(p, ns, ms);
}

const char* const kMethods[] = {"paper", "wcsph"};

}  // namespace

TEST(Solver, MakeSolverKnowsEveryMethodAndRejectsOthers) {
    for (const char* m : kMethods) {
        auto s = makeSolver(baseParams(m));
        ASSERT_NE(s, nullptr);
        EXPECT_EQ(std::string(s->name()), m);
        EXPECT_EQ(s->params().method, m);
    }
    EXPECT_EQ(solverMethods(), (std::vector<std::string>{"paper", "wcsph", "dfsph"}));
    for (const char* bad : {"sph", "", "WCSPH", "paper "}) {
        SolverParams sp = baseParams("wcsph");
        sp.method = bad;
        try {
            makeSolver(sp);
            ADD_FAILURE() << "no throw for '" << bad << "'";
        } catch (const InputError& e) {
            const std::string msg = e.what();
            EXPECT_NE(msg.find("fluid.method"), std::string::npos) << msg;
            EXPECT_NE(msg.find("'" + std::string(bad) + "'"), std::string::npos) << msg;
        }
    }
}

TEST(Solver, SoundSpeedFollowsEachEquationOfState) {
    SolverParams sp = baseParams("paper");
    sp.stiffness = 900.f;  // p = k (rho - rho0): c = sqrt(k)
    EXPECT_FLOAT_EQ(makeSolver(sp)->soundSpeed(), 30.f);
    sp = baseParams("wcsph");
    sp.stiffness = 1000.f * 900.f / 7.f;  // Tait: c = sqrt(7 B / rho0)
    EXPECT_NEAR(makeSolver(sp)->soundSpeed(), 30.f, 1e-4f);
}

TEST(Solver, LatticeBlockHasRestDensityInTheInterior) {
    // Spacing 2r, h = 4r, m = rho0 (2r)^3: the lattice sum m sum_j W(x_i - x_j) over the 2-spacing
    // support is a quadrature of ∫ W = 1. Measured: cubic spline 0.99997 rho0, poly6 1.0098 rho0
    // (the smooth but narrow-peaked poly6 is integrated less accurately by a 2-spacing lattice,
    // and overshoots). Bounds: 0.5% for wcsph, 2% for paper; a wrong normalisation, a missing
    // self-contribution (~10%) or a missed neighbour cell would exceed both.
    const int n = 12;
    for (const char* m : kMethods) {
        auto s = makeSolver(baseParams(m));
        Particles p = latticeBlock(n, -1.3f, 10.f, 4.f);
        compute(*s, p);
        const float rho0 = s->params().restDensity, h = s->params().supportRadius;
        const float lo[3] = {-1.3f, 10.f, 4.f};
        const float hi[3] = {-1.3f + 2 * kR * (n - 1), 10.f + 2 * kR * (n - 1), 4.f + 2 * kR * (n - 1)};
        const float tol = std::string(m) == "wcsph" ? 0.005f : 0.02f;
        int interior = 0;
        double minRho = 1e30, maxRho = 0;
        for (std::size_t i = 0; i < p.size(); ++i) {
            const float c[3] = {p.x[i], p.y[i], p.z[i]};
            bool inside = true;
            for (int a = 0; a < 3; ++a) inside &= c[a] - lo[a] >= h - 1e-4f && hi[a] - c[a] >= h - 1e-4f;
            EXPECT_GT(p.density[i], 0.f);
            if (!inside) {
                // a surface particle misses neighbours: lower density, no tension (p >= 0)
                EXPECT_LT(p.density[i], rho0 * (1 + tol)) << m;
                EXPECT_GE(p.pressure[i], 0.f) << m;
                continue;
            }
            ++interior;
            minRho = std::min(minRho, double(p.density[i]));
            maxRho = std::max(maxRho, double(p.density[i]));
            EXPECT_NEAR(p.density[i] / rho0, 1.f, tol) << m << " particle " << i;
        }
        EXPECT_EQ(interior, (n - 4) * (n - 4) * (n - 4));
        // a perfect lattice: every interior particle sees the same neighbourhood
        EXPECT_LE(maxRho - minRho, 1e-4 * rho0) << m;
        // the corner particle sees one octant of its neighbours (plus its own peak weight):
        // measured 0.52 rho0 (paper), 0.61 rho0 (wcsph)
        EXPECT_LT(p.density[0], 0.7f * rho0) << m;
        EXPECT_GT(p.density[0], 0.3f * rho0) << m;
    }
}

TEST(Solver, SymmetricPairFeelsEqualAndOppositePressureForces) {
    for (const char* m : kMethods) {
        SolverParams sp = baseParams(m);
        sp.gravity = 0.f;
        sp.restDensity = 10.f;  // an isolated pair is compressed with respect to this
        auto s = makeSolver(sp);
        Particles p;
        p.push(1.f, 2.f, 3.f, 0, 0, 0, 0, 0);
        p.push(1.f + 0.3f, 2.f - 0.2f, 3.f + 0.1f, 0, 0, 0, 0, 1);
        compute(*s, p);
        EXPECT_GT(p.pressure[0], 0.f) << m;
        EXPECT_FLOAT_EQ(p.density[0], p.density[1]) << m;
        const Eigen::Vector3f a0(p.ax[0], p.ay[0], p.az[0]), a1(p.ax[1], p.ay[1], p.az[1]);
        const Eigen::Vector3f d01(-0.3f, 0.2f, -0.1f);  // x_0 - x_1
        EXPECT_GT(a0.norm(), 0.f) << m;
        EXPECT_NEAR((a0 + a1).norm(), 0.f, 1e-5f * a0.norm()) << m;
        // repulsive, along the line of centres
        EXPECT_GT(a0.dot(d01), 0.f) << m;
        EXPECT_NEAR((a0 - a0.dot(d01.normalized()) * d01.normalized()).norm(), 0.f, 1e-5f * a0.norm()) << m;
    }
}

TEST(Solver, PressureForcesConserveMomentum) {
    // A jittered, compressed block: sum_i m a_i must vanish (pairwise antisymmetric forces) for both
    // the symmetric (p_i + p_j) / (2 rho_i rho_j) form of `paper` and the p / rho^2 form of `wcsph`.
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> jit(-0.3f * kR, 0.3f * kR);
    for (const char* m : kMethods) {
        SolverParams sp = baseParams(m);
        sp.gravity = 0.f;
        sp.restDensity = 800.f;  // the block at 1000 kg/m^3 is compressed: p > 0 everywhere
        auto s = makeSolver(sp);
        Particles p = latticeBlock(8);
        for (std::size_t i = 0; i < p.size(); ++i) {
            p.x[i] += jit(rng); p.y[i] += jit(rng); p.z[i] += jit(rng);
        }
        for (auto kind : {NeighborSearch::Kind::CountingSort, NeighborSearch::Kind::PaperLists}) {
            compute(*s, p, kind);
            double sum[3] = {0, 0, 0}, mag = 0;
            for (std::size_t i = 0; i < p.size(); ++i) {
                const double mi = sp.particleMass;
                sum[0] += mi * p.ax[i]; sum[1] += mi * p.ay[i]; sum[2] += mi * p.az[i];
                mag += mi * std::sqrt(double(p.ax[i]) * p.ax[i] + double(p.ay[i]) * p.ay[i] + double(p.az[i]) * p.az[i]);
            }
            ASSERT_GT(mag, 0.0);
            for (int a = 0; a < 3; ++a) EXPECT_NEAR(sum[a] / mag, 0.0, 1e-5) << m << " axis " << a;
        }
    }
}

TEST(Solver, BothNeighborSearchesGiveTheSameAccelerations) {
    std::mt19937 rng(4);
    std::uniform_real_distribution<float> jit(-0.4f * kR, 0.4f * kR), uv(-1.f, 1.f);
    for (const char* m : kMethods) {
        SolverParams sp = baseParams(m);
        sp.viscosity = 0.05f;
        auto s = makeSolver(sp);
        Particles a = latticeBlock(7, -3.f, 1.f, -2.f);
        for (std::size_t i = 0; i < a.size(); ++i) {
            a.x[i] += jit(rng); a.y[i] += jit(rng); a.z[i] += jit(rng);
            a.vx[i] = uv(rng); a.vy[i] = uv(rng); a.vz[i] = uv(rng);
        }
        Particles b = a;
        compute(*s, a, NeighborSearch::Kind::CountingSort);
        compute(*s, b, NeighborSearch::Kind::PaperLists);
        double scale = 0;
        for (std::size_t i = 0; i < a.size(); ++i) scale = std::max(scale, double(std::abs(a.ax[i])) + std::abs(a.ay[i]));
        for (std::size_t i = 0; i < a.size(); ++i) {
            ASSERT_NEAR(a.density[i], b.density[i], 1e-5f * a.density[i]) << m << " " << i;
            ASSERT_NEAR(a.ax[i], b.ax[i], 1e-5 * scale) << m << " " << i;
            ASSERT_NEAR(a.ay[i], b.ay[i], 1e-5 * scale) << m << " " << i;
            ASSERT_NEAR(a.az[i], b.az[i], 1e-5 * scale) << m << " " << i;
        }
    }
}

TEST(Solver, GravityAloneForIsolatedParticles) {
    for (const char* m : kMethods) {
        SolverParams sp = baseParams(m);
        sp.viscosity = 0.1f;
        sp.gravity = 9.81f;
        auto s = makeSolver(sp);
        Particles p;
        // farther apart than h: each one alone, its density m W(0) below rho0, so p = 0
        p.push(0.f, 0.f, 0.f, 1.f, -2.f, 3.f, 0, 0);
        p.push(5.f, 0.f, 0.f, 0.f, 0.f, 0.f, 0, 1);
        p.push(5.f, 1.01f * sp.supportRadius, 0.f, -4.f, 0.f, 0.f, 0, 2);
        compute(*s, p);
        for (std::size_t i = 0; i < p.size(); ++i) {
            EXPECT_GT(p.density[i], 0.f) << m;
            EXPECT_LT(p.density[i], sp.restDensity) << m;
            EXPECT_EQ(p.pressure[i], 0.f) << m;
            EXPECT_EQ(p.ax[i], 0.f) << m;
            EXPECT_FLOAT_EQ(p.ay[i], -9.81f) << m;
            EXPECT_EQ(p.az[i], 0.f) << m;
        }
        // the density of an isolated particle is its self-contribution m W(0)
        const float w0 = std::string(m) == "paper" ? 315.f / (64.f * 3.14159265f * std::pow(sp.supportRadius, 3.f))
                                                   : 8.f / (3.14159265f * std::pow(sp.supportRadius, 3.f));
        EXPECT_NEAR(p.density[0], sp.particleMass * w0, 1e-4f * sp.particleMass * w0) << m;
    }
}

TEST(Solver, CoincidentParticlesGiveNoNaN) {
    for (const char* m : kMethods) {
        SolverParams sp = baseParams(m);
        sp.viscosity = 0.05f;
        sp.restDensity = 100.f;  // so the pile is compressed and has pressure
        auto s = makeSolver(sp);
        Particles p;
        for (int k = 0; k < 4; ++k) p.push(1.f, 1.f, 1.f, float(k), 0.f, -float(k), 0, k);  // one spot
        p.push(1.f + 0.5f * kR, 1.f, 1.f, 0, 0, 0, 0, 4);
        p.push(1.f, 1.f - 0.5f * kR, 1.f, 0, 1, 0, 0, 5);
        compute(*s, p);
        for (std::size_t i = 0; i < p.size(); ++i) {
            EXPECT_TRUE(std::isfinite(p.density[i])) << m << " " << i;
            EXPECT_TRUE(std::isfinite(p.pressure[i])) << m << " " << i;
            EXPECT_TRUE(std::isfinite(p.ax[i]) && std::isfinite(p.ay[i]) && std::isfinite(p.az[i])) << m << " " << i;
        }
        EXPECT_GT(p.pressure[0], 0.f) << m;
        // the neighbours at +x and -y are pushed away from the pile
        EXPECT_GT(p.ax[4], 0.f) << m;
        EXPECT_LT(p.ay[5], -sp.gravity) << m;
    }
}
