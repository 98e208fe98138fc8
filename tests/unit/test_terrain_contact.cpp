// Tests of the particle-terrain interaction (TerrainContact.h): the rebound of eq. (4.2) in both
// models, the non-penetration guard, box walls and the stable step.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/Particles.h"
#include "gisfluid/core/TerrainContact.h"

using namespace gisfluid;

namespace {

/// y = a x + b z + c over [0, 40] x [0, 30], 1 m cells.
Heightfield planeTerrain(float a, float b, float c) {
    const int cols = 41, rows = 31;
    std::vector<float> h(std::size_t(cols) * rows);
    for (int r = 0; r < rows; ++r)
        for (int col = 0; col < cols; ++col) h[std::size_t(r) * cols + col] = a * col + b * r + c;
    return Heightfield(cols, rows, 1.f, 1.f, std::move(h));
}

ContactParams params(ContactParams::Model model) {
    ContactParams cp;
    cp.model = model;
    cp.radius = 0.5f;
    cp.kStiff = 1.0e4f;
    cp.kDamp = 100.f;
    cp.restitution = 0.3f;
    return cp;
}

const ContactParams::Model kModels[] = {ContactParams::Model::Paper, ContactParams::Model::Penalty};

}  // namespace

TEST(TerrainContact, ReboundOnFlatGroundFollowsEq42InBothModels) {
    const Heightfield flat = planeTerrain(0.f, 0.f, 2.f);
    const WallBox noBox;
    for (auto model : kModels) {
        const ContactParams cp = params(model);
        const TerrainContact tc(cp);
        const float R = cp.radius;
        const float ds[] = {-0.2f, 0.f, 0.1f, 0.25f, 0.49f};
        for (float d : ds) {
            Particles p;
            p.push(10.3f, 2.f + d, 7.7f, 0, 0, 0, 0, 0);
            p.push(10.3f, 2.f + d, 7.7f, 0.7f, -1.5f, 0.2f, 0, 1);  // falling
            tc.applyRebound(&flat, noBox, p);
            const float spring = model == ContactParams::Model::Paper ? cp.kStiff * (2 * R - d)
                                                                       : cp.kStiff * (R - d);
            EXPECT_NEAR(p.ay[0], spring, 1e-3f * spring) << "d=" << d;
            // damping opposes the normal (vertical) velocity only: f = spring - K_damp (u . n)
            EXPECT_NEAR(p.ay[1], spring + cp.kDamp * 1.5f, 1e-3f * spring) << "d=" << d;
            for (int i = 0; i < 2; ++i) {
                EXPECT_EQ(p.ax[i], 0.f);
                EXPECT_EQ(p.az[i], 0.f);
            }
        }
    }
}

TEST(TerrainContact, NoReboundAtOrBeyondTheContactRadius) {
    const Heightfield flat = planeTerrain(0.f, 0.f, -3.f);
    for (auto model : kModels) {
        const ContactParams cp = params(model);
        const TerrainContact tc(cp);
        Particles p;
        // d = R exactly (0.5 is exact in binary), 2R and far above, some falling fast
        p.push(5.f, -3.f + cp.radius, 5.f, 0, -10.f, 0, 0, 0);
        p.push(5.f, -3.f + 2 * cp.radius, 5.f, 0, 0, 0, 0, 1);
        p.push(5.f, 100.f, 5.f, 0, -50.f, 0, 0, 2);
        // over the DEM's edge (no ground): nothing either
        p.push(-1.f, -4.f, 5.f, 0, -1.f, 0, 0, 3);
        p.push(5.f, -4.f, 31.f, 0, -1.f, 0, 0, 4);
        tc.applyRebound(&flat, WallBox{}, p);
        for (std::size_t i = 0; i < p.size(); ++i) {
            EXPECT_EQ(p.ax[i], 0.f) << i;
            EXPECT_EQ(p.ay[i], 0.f) << i;
            EXPECT_EQ(p.az[i], 0.f) << i;
        }
    }
}

TEST(TerrainContact, PenaltySpringStartsAtZeroPaperSpringJumps) {
    const Heightfield flat = planeTerrain(0.f, 0.f, 0.f);
    const float R = 0.5f;
    auto force = [&](ContactParams::Model model, float d) {
        const TerrainContact tc(params(model));
        Particles p;
        p.push(3.f, d, 3.f, 0, 0, 0, 0, 0);
        tc.applyRebound(&flat, WallBox{}, p);
        return p.ay[0];
    };
    const float justInside = R - 1e-4f;
    // penalty: continuous at d = R, f = K (R - d) -> 0
    EXPECT_NEAR(force(ContactParams::Model::Penalty, justInside), 1.0e4f * 1e-4f, 0.05f);
    EXPECT_EQ(force(ContactParams::Model::Penalty, R), 0.f);
    // paper (eq. 4.2 as printed): K (2R - d) -> K R just inside, 0 at d = R
    EXPECT_NEAR(force(ContactParams::Model::Paper, justInside), 1.0e4f * R, 2.f);
    EXPECT_EQ(force(ContactParams::Model::Paper, R), 0.f);
    // the penalty spring grows linearly with the penetration
    const float f1 = force(ContactParams::Model::Penalty, 0.4f), f2 = force(ContactParams::Model::Penalty, 0.3f);
    EXPECT_NEAR(f2, 2.f * f1, 1e-3f * f2);
}

TEST(TerrainContact, ReboundNeverPullsTowardsTheSurfaceAndActsAlongTheNormal) {
    const Heightfield slope = planeTerrain(-0.4f, 0.25f, 50.f);
    const Eigen::Vector3f nrm = Eigen::Vector3f(0.4f, 1.f, -0.25f).normalized();
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> ux(1.f, 39.f), uz(1.f, 29.f), ud(-0.3f, 0.6f), uv(-100.f, 100.f);
    for (auto model : kModels) {
        const ContactParams cp = params(model);
        const TerrainContact tc(cp);
        Particles p;
        for (int i = 0; i < 2000; ++i) {
            const float x = ux(rng), z = uz(rng);
            p.push(x, -0.4f * x + 0.25f * z + 50.f + ud(rng), z, uv(rng), uv(rng), uv(rng), 0, i);
            p.ax.back() = 1.f;  // the rebound adds to what is there
            p.ay.back() = -9.81f;
            p.az.back() = -2.f;
        }
        tc.applyRebound(&slope, WallBox{}, p);
        int pushed = 0, cut = 0;
        for (std::size_t i = 0; i < p.size(); ++i) {
            const Eigen::Vector3f da(p.ax[i] - 1.f, p.ay[i] + 9.81f, p.az[i] + 2.f);
            const float f = da.dot(nrm);
            const float d = p.y[i] - (-0.4f * p.x[i] + 0.25f * p.z[i] + 50.f);
            EXPECT_GE(f, 0.f) << i;                                         // never pulls down
            EXPECT_LE((da - f * nrm).norm(), 1e-3f * (1.f + std::abs(f))) << i;  // along n only
            const float un = Eigen::Vector3f(p.vx[i], p.vy[i], p.vz[i]).dot(nrm);
            const float spring = model == ContactParams::Model::Paper ? cp.kStiff * (2 * cp.radius - d)
                                                                       : cp.kStiff * (cp.radius - d);
            if (d >= cp.radius + 1e-4f) {
                EXPECT_EQ(da.norm(), 0.f) << i;
            } else if (d < cp.radius - 1e-4f) {
                const float expect = std::max(0.f, spring - cp.kDamp * un);
                EXPECT_NEAR(f, expect, 2e-3f * (std::abs(spring) + cp.kDamp * std::abs(un)) + 0.05f) << i;
                if (expect > 0.f) ++pushed; else ++cut;
            }
        }
        EXPECT_GT(pushed, 100);  // both regimes were exercised
        EXPECT_GT(cut, 20);
    }
}

TEST(TerrainContact, GuardLiftsParticlesBelowASlopeAndReflectsTheirNormalVelocity) {
    const Heightfield slope = planeTerrain(0.3f, -0.2f, 1200.f);  // high elevation: float rounding
    const Eigen::Vector3f nrm = Eigen::Vector3f(-0.3f, 1.f, 0.2f).normalized();
    const ContactParams cp = params(ContactParams::Model::Penalty);
    const TerrainContact tc(cp);
    std::mt19937 rng(2);
    std::uniform_real_distribution<float> ux(0.5f, 39.5f), uz(0.5f, 29.5f), depth(0.001f, 2.f), uv(-5.f, 5.f);
    Particles p;
    std::size_t belowCount = 0;
    for (int i = 0; i < 1000; ++i) {
        const float x = ux(rng), z = uz(rng);
        const bool below = i % 3 != 0;
        const float ground = 0.3f * x - 0.2f * z + 1200.f;
        p.push(x, below ? ground - depth(rng) : ground + 0.1f + depth(rng), z, uv(rng), uv(rng) - 3.f,
               uv(rng), 0, i);
        belowCount += below ? 1 : 0;
    }
    EXPECT_EQ(tc.countBelow(&slope, WallBox{}, p), belowCount);
    const Particles before = p;
    EXPECT_EQ(tc.guard(&slope, WallBox{}, p), belowCount);
    EXPECT_EQ(tc.countBelow(&slope, WallBox{}, p), 0u);
    for (std::size_t i = 0; i < p.size(); ++i) {
        float ground;
        Eigen::Vector3f n;  // the triangle's own normal (node heights are rounded at 1200 m)
        ASSERT_TRUE(slope.sample(p.x[i], p.z[i], ground, &n));
        EXPECT_LE((n - nrm).norm(), 1e-3f);
        EXPECT_GE(p.y[i], ground) << i;
        EXPECT_EQ(p.x[i], before.x[i]);  // moved vertically only
        EXPECT_EQ(p.z[i], before.z[i]);
        const Eigen::Vector3f v0(before.vx[i], before.vy[i], before.vz[i]), v1(p.vx[i], p.vy[i], p.vz[i]);
        if (i % 3 == 0) {  // above the ground: untouched
            EXPECT_EQ(p.y[i], before.y[i]);
            EXPECT_EQ(v1, v0);
            continue;
        }
        EXPECT_LE(p.y[i] - ground, 0.01f * cp.radius) << i;  // put back on, not thrown up
        const float un0 = v0.dot(n), un1 = v1.dot(n);
        const Eigen::Vector3f t0 = v0 - un0 * n, t1 = v1 - un1 * n;
        EXPECT_NEAR((t1 - t0).norm(), 0.f, 1e-4f) << i;  // tangential velocity kept
        if (un0 < 0.f)
            EXPECT_NEAR(un1, -cp.restitution * un0, 1e-4f) << i;  // reflected and damped
        else
            EXPECT_EQ(v1, v0) << i;  // already leaving the surface: not reflected
    }
    // a second guard has nothing to do
    EXPECT_EQ(tc.guard(&slope, WallBox{}, p), 0u);
}

TEST(TerrainContact, GuardIgnoresHolesAndTheOutsideOfTheDem) {
    std::vector<float> h(9, 0.f);
    std::vector<std::uint8_t> valid = {1, 1, 1, 1, 0, 1, 1, 1, 1};
    const Heightfield holed(3, 3, 1.f, 1.f, h, valid);
    const TerrainContact tc(params(ContactParams::Model::Penalty));
    Particles p;
    p.push(0.5f, -1.f, 0.5f, 0, -1, 0, 0, 0);   // over the hole: drains, no ground to guard
    p.push(5.f, -1.f, 0.5f, 0, -1, 0, 0, 1);    // outside the extent
    p.push(1.8f, -1.f, 0.2f, 0, -1, 0, 0, 2);   // over a valid triangle: guarded
    EXPECT_EQ(tc.countBelow(&holed, WallBox{}, p), 1u);
    EXPECT_EQ(tc.guard(&holed, WallBox{}, p), 1u);
    EXPECT_EQ(p.y[0], -1.f);
    EXPECT_EQ(p.y[1], -1.f);
    EXPECT_GE(p.y[2], 0.f);
    tc.applyRebound(&holed, WallBox{}, p);
    EXPECT_EQ(p.ay[0], 0.f);
    EXPECT_EQ(p.ay[1], 0.f);
    EXPECT_GT(p.ay[2], 0.f);
}

TEST(TerrainContact, BoxWallsPushInwardAndGuardKeepsParticlesInside) {
    WallBox box;
    box.enabled = true;
    box.min[0] = -2.f; box.min[1] = 0.f; box.min[2] = 1.f;
    box.max[0] = 3.f;  box.max[1] = 4.f; box.max[2] = 5.f;
    for (auto model : kModels) {
        const ContactParams cp = params(model);
        const TerrainContact tc(cp);
        // rebound: 0.25 from each wall in turn, at rest
        const float c[3] = {0.5f, 2.f, 3.f};
        for (int a = 0; a < 3; ++a)
            for (int side = 0; side < 2; ++side) {
                Particles p;
                float pos[3] = {c[0], c[1], c[2]};
                pos[a] = side == 0 ? box.min[a] + 0.25f : box.max[a] - 0.25f;
                p.push(pos[0], pos[1], pos[2], 0, 0, 0, 0, 0);
                tc.applyRebound(nullptr, box, p);
                const float acc[3] = {p.ax[0], p.ay[0], p.az[0]};
                const float spring = model == ContactParams::Model::Paper ? cp.kStiff * (2 * cp.radius - 0.25f)
                                                                           : cp.kStiff * (cp.radius - 0.25f);
                for (int b = 0; b < 3; ++b) {
                    if (b != a) EXPECT_EQ(acc[b], 0.f);
                    else EXPECT_NEAR(acc[b], side == 0 ? spring : -spring, 1e-3f * spring);
                }
            }
        // the centre is free
        Particles centre;
        centre.push(c[0], c[1], c[2], 1, 1, 1, 0, 0);
        tc.applyRebound(nullptr, box, centre);
        EXPECT_EQ(centre.ax[0], 0.f); EXPECT_EQ(centre.ay[0], 0.f); EXPECT_EQ(centre.az[0], 0.f);

        // guard: outside on one axis, on two axes (counted once), inside
        Particles p;
        p.push(-2.5f, 2.f, 3.f, -4.f, 1.f, 0.5f, 0, 0);  // beyond x min, moving out
        p.push(3.2f, 4.5f, 3.f, 2.f, 3.f, 0.f, 0, 1);    // beyond x max and y max
        p.push(0.f, -0.1f, 6.f, 0.f, 1.f, 1.f, 0, 2);    // below y min (moving in) and beyond z max
        p.push(0.f, 1.f, 2.f, 9.f, 9.f, 9.f, 0, 3);      // inside
        EXPECT_EQ(tc.countBelow(nullptr, box, p), 3u);
        EXPECT_EQ(tc.guard(nullptr, box, p), 3u);
        EXPECT_EQ(tc.countBelow(nullptr, box, p), 0u);
        for (std::size_t i = 0; i < p.size(); ++i) {
            EXPECT_GE(p.x[i], box.min[0]); EXPECT_LE(p.x[i], box.max[0]);
            EXPECT_GE(p.y[i], box.min[1]); EXPECT_LE(p.y[i], box.max[1]);
            EXPECT_GE(p.z[i], box.min[2]); EXPECT_LE(p.z[i], box.max[2]);
        }
        const float e = cp.restitution;
        EXPECT_NEAR(p.vx[0], 4.f * e, 1e-6f);  EXPECT_EQ(p.vy[0], 1.f); EXPECT_EQ(p.vz[0], 0.5f);
        EXPECT_NEAR(p.vx[1], -2.f * e, 1e-6f); EXPECT_NEAR(p.vy[1], -3.f * e, 1e-6f); EXPECT_EQ(p.vz[1], 0.f);
        EXPECT_EQ(p.vy[2], 1.f);  // already moving inward through y: not reflected
        EXPECT_NEAR(p.vz[2], -1.f * e, 1e-6f);
        EXPECT_EQ(p.x[3], 0.f); EXPECT_EQ(p.y[3], 1.f); EXPECT_EQ(p.z[3], 2.f);
        EXPECT_EQ(p.vx[3], 9.f); EXPECT_EQ(p.vy[3], 9.f); EXPECT_EQ(p.vz[3], 9.f);
    }
}

TEST(TerrainContact, StableDtIsPositiveFiniteAndBoundedBySpringAndDamper) {
    for (auto model : kModels) {
        ContactParams cp = params(model);
        const float dt = TerrainContact(cp).stableDt();
        EXPECT_TRUE(std::isfinite(dt));
        EXPECT_GT(dt, 0.f);
        // symplectic Euler: dt < 2 / sqrt(K_stiff) and dt K_damp < 2, with a factor 2 margin
        EXPECT_LE(dt, 1.f / std::sqrt(cp.kStiff) * (1 + 1e-6f));
        EXPECT_LE(dt * cp.kDamp, 1.f + 1e-6f);
        EXPECT_FLOAT_EQ(dt, 0.01f);  // both limits are 0.01 s for 1e4 / s^2 and 100 / s
        cp.kStiff = 4.0e6f;
        cp.kDamp = 10.f;
        EXPECT_FLOAT_EQ(TerrainContact(cp).stableDt(), 5e-4f);  // spring-limited
        cp.kStiff = 1.f;
        cp.kDamp = 1000.f;
        EXPECT_FLOAT_EQ(TerrainContact(cp).stableDt(), 1e-3f);  // damper-limited
        cp.kDamp = 0.f;
        EXPECT_FLOAT_EQ(TerrainContact(cp).stableDt(), 1.f);
    }
}

// ---- bed friction: the law of the wall (TerrainContact.h) ----

TEST(BedFriction, FrictionVelocitySolvesTheLawOfTheWallInEachRegime) {
    BedFriction smooth;
    smooth.viscosity = 1e-6f;
    // smooth log layer: u_t / u* = (1/0.41) ln(9 y u* / nu), y+ well above 11
    for (float ut : {0.3f, 1.f, 3.f})
        for (float y : {1e-3f, 0.01f, 0.5f}) {
            const float us = frictionVelocity(ut, y, smooth);
            ASSERT_GT(y * us / smooth.viscosity, 11.f) << ut << " " << y;
            EXPECT_NEAR(ut / us, std::log(9.f * y * us / smooth.viscosity) / 0.41f, 2e-3f * ut / us) << ut << " " << y;
        }
    // viscous sublayer: u+ = y+, so u* = sqrt(nu u_t / y) (a slow film a tenth of a millimetre deep)
    const float ut = 0.01f, y = 1e-4f;
    EXPECT_NEAR(frictionVelocity(ut, y, smooth), std::sqrt(1e-6f * ut / y), 1e-6f);
    // fully rough (k_s+ >> 70): u_t / u* = (1/0.41) ln(30 y / k_s), whatever the viscosity
    BedFriction rough = smooth;
    rough.roughness = 0.05f;
    const float usRough = frictionVelocity(2.f, 0.5f, rough);
    EXPECT_NEAR(2.f / usRough, std::log(30.f * 0.5f / 0.05f) / 0.41f, 0.01f * 2.f / usRough);
    EXPECT_GT(usRough, frictionVelocity(2.f, 0.5f, smooth));  // a rough bed holds harder
    EXPECT_EQ(frictionVelocity(0.f, 0.5f, rough), 0.f);       // no slip, no stress
}

TEST(BedFriction, StricklerRoughnessOfManningsN) {
    EXPECT_EQ(stricklerRoughness(0.0), 0.0);
    // n = k_s^(1/6) / 21.1 back again, at a river's 0.035 and glass's 0.010
    for (double n : {0.010, 0.035}) EXPECT_NEAR(std::pow(stricklerRoughness(n), 1.0 / 6.0) / 21.1, n, 1e-12);
}

TEST(BedFriction, ShearActsOnTheFirstLayerOverTheFloorAndTheTerrainOnly) {
    ContactParams cp = params(ContactParams::Model::Penalty);
    cp.bed.enabled = true;
    cp.bed.layer = 2.f * cp.radius;  // spacing s
    const float s = cp.bed.layer;
    const TerrainContact tc(cp);
    WallBox box;
    box.enabled = true;
    box.min[0] = 0.f; box.min[1] = 0.f; box.min[2] = 0.f;
    box.max[0] = 10.f; box.max[1] = 10.f; box.max[2] = 10.f;
    Particles p;
    p.push(5.f, 0.6f * s, 5.f, 1.2f, 0.f, -0.5f, 0, 0);   // first layer over the floor, sliding
    p.push(5.f, 1.2f * s, 5.f, 1.2f, 0.f, -0.5f, 0, 1);   // second layer: none
    p.push(0.6f * s, 5.f, 5.f, 0.f, 1.2f, 0.f, 0, 2);     // beside a side wall: free-slip
    tc.applyRebound(nullptr, box, p);
    const float ut = std::sqrt(1.2f * 1.2f + 0.5f * 0.5f);
    const float us = frictionVelocity(ut, 0.6f * s, cp.bed), a = us * us / s;
    EXPECT_NEAR(p.ax[0], -a * 1.2f / ut, 1e-6f);  // against the tangential velocity
    EXPECT_NEAR(p.az[0], a * 0.5f / ut, 1e-6f);
    EXPECT_EQ(p.ax[1], 0.f);
    EXPECT_EQ(p.az[1], 0.f);
    EXPECT_EQ(p.ay[2], 0.f);
    // over the terrain: the tangent of a 20 % slope, no normal part
    const Heightfield slope = planeTerrain(0.2f, 0.f, 1.f);
    const WallBox noBox;
    Particles q;
    const float ground = 0.2f * 10.3f + 1.f;
    q.push(10.3f, ground + 0.6f * s, 7.7f, 1.f, 0.2f, 0.f, 0, 0);  // along the slope
    tc.applyRebound(&slope, noBox, q);
    const Eigen::Vector3f n = Eigen::Vector3f(-0.2f, 1.f, 0.f).normalized();
    const Eigen::Vector3f acc(q.ax[0], q.ay[0], q.az[0]);
    const float spring = cp.kStiff * std::max(0.f, cp.radius - 0.6f * s);  // the rebound (0 here)
    EXPECT_NEAR(acc.dot(n), spring, 1e-3f);
    EXPECT_LT(acc.x(), 0.f);
    // a pool's floor laid just under the terrain: the water feels one bed, the nearer
    const Heightfield flat = planeTerrain(0.f, 0.f, 1.f);
    WallBox pool = box;
    pool.min[1] = 1.f - 0.1f * s;
    Particles both;
    both.push(5.f, 1.f + 0.6f * s, 5.f, 1.2f, 0.f, 0.f, 0, 0);
    tc.applyRebound(&flat, pool, both);
    EXPECT_NEAR(both.ax[0], -frictionVelocity(1.2f, 0.6f * s, cp.bed) * frictionVelocity(1.2f, 0.6f * s, cp.bed) / s,
                1e-6f);
    // a stop bound: within one step the friction never reverses the slide
    ContactParams slow = cp;
    slow.step = 1.f;
    Particles r;
    r.push(5.f, 0.6f * s, 5.f, 1e-3f, 0.f, 0.f, 0, 0);
    TerrainContact(slow).applyRebound(nullptr, box, r);
    EXPECT_GE(r.vx[0] + r.ax[0] * slow.step, -1e-7f);
}

// The Manning bed (terrain bed_friction "manning"): a sheet of 1, 2 or 4 particle layers sliding
// down a 2 % slope at Manning's normal-flow speed u = h^(2/3) S^(1/2) / n for its depth h = k 2r
// is held there: on every particle inside the sheet the bed's deceleration equals gravity's pull
// along the slope, g S, to 1 % — the stress of the whole column shared by its particles, where
// the law of the wall on the first layer left a one-layer sheet under-braked and a thick one
// braked only at its base.
TEST(BedFriction, ManningHoldsASheetOfAnyThicknessAtItsNormalFlowSpeed) {
    const float slope = 0.02f, n = 0.03f, g = 9.81f, r = 0.25f, s = 2.f * r;
    const Heightfield plane = planeTerrain(slope, 0.f, 1.f);
    const Eigen::Vector3f down = Eigen::Vector3f(-1.f, -slope, 0.f).normalized();
    const float S = -down.y();  // sin of the slope's angle: the energy slope
    ContactParams cp = params(ContactParams::Model::Penalty);
    cp.radius = r;
    cp.bed.enabled = true;
    cp.bed.manning = true;
    cp.bed.layer = s;
    cp.bed.gravity = g;
    cp.bed.roughness = float(stricklerRoughness(n));
    const TerrainContact tc(cp);
    for (int layers : {1, 2, 4}) {
        const float h = float(layers) * s, u = std::pow(h, 2.f / 3.f) * std::sqrt(S) / n;
        Particles p;
        std::uint32_t id = 0;
        for (int i = 0; i < 40; ++i)
            for (int k = 0; k < 28; ++k)
                for (int j = 0; j < layers; ++j) {
                    const float x = 10.f + (i + 0.5f) * s, z = 8.f + (k + 0.5f) * s;
                    p.push(x, slope * x + 1.f + (j + 0.6f) * s, z, u * down.x(), u * down.y(), 0.f, 0, id++);
                }
        std::vector<float> depth;
        columnDepths(p, s, double(s) * s * s, depth);
        ContactParams run = cp;
        run.columnDepth = depth.data();
        tc.applyRebound(&plane, WallBox{}, p, run);
        int inner = 0;
        for (std::size_t i = 0; i < p.size(); ++i) {
            if (p.x[i] < 11.f || p.x[i] > 29.f || p.z[i] < 9.f || p.z[i] > 21.f) continue;  // off the sheet's edge
            ++inner;
            EXPECT_NEAR(depth[i], h, 1e-4f * h);
            const Eigen::Vector3f a(p.ax[i], p.ay[i], p.az[i]);
            EXPECT_NEAR(-a.dot(down), g * S, 0.01f * g * S) << layers << " layers, particle " << i;
            EXPECT_NEAR((a + a.dot(-down) * down).norm(), 0.f, 1e-4f * g * S);  // along the flow only
        }
        EXPECT_GT(inner, 300);
    }
    // a lone particle stands for the thin film it would spread into over the kernel's support:
    // (6/16)² of its column's 2r, 0.28 r deep, braked harder
    Particles one;
    one.push(20.f, slope * 20.f + 1.f + r, 15.f, 1.f, 0.f, 0.f, 0, 0);
    std::vector<float> depth;
    columnDepths(one, s, double(s) * s * s, depth);
    EXPECT_NEAR(depth[0], 36.f / 256.f * 2.f * r, 1e-6f);
    // spray above the column's water feels no bed
    Particles spray = one;
    spray.y[0] += 3.f * s;
    ContactParams run = cp;
    run.columnDepth = depth.data();
    tc.applyRebound(&plane, WallBox{}, spray, run);
    EXPECT_EQ(spray.ax[0], 0.f);
}

// The sheet pressure's gradient (BedFriction::columnPressure): a sheet whose columns hold
// 1, 2, ..., 12 particles along x has a depth linear in x, which the binomial smoothing keeps
// and the central difference reads exactly: dh/dx = V / s² / s, and 0 across. Then on a flat
// bed the pressure pushes each bed particle by -w g dh/dx, w = 1 below one layer, 0 from two.
TEST(BedFriction, SheetPressurePushesFromDeepToShallowWater) {
    const float r = 0.25f, s = 2.f * r, g = 9.81f;
    const double V = 0.15 * double(s) * s * s;  // 0.15 of a layer a particle: 0.6 to 1.35 layers inside
    Particles p;
    std::uint32_t id = 0;
    for (int i = 0; i < 12; ++i)
        for (int k = 0; k < 12; ++k)
            for (int c = 0; c <= i; ++c)  // column (i, k) holds i + 1 particles
                p.push((i + 0.3f + 0.4f * float(c) / float(i + 1)) * s, 1.f + 0.2f * r, (k + 0.5f) * s, 0, 0, 0, 0, id++);
    std::vector<float> depth, gx, gz;
    ColumnDepthTable table;
    columnDepths(p, s, V, depth, table, &gx, &gz);
    const float slope = float(V) / (s * s) / s;  // dh/dx
    int inner = 0;
    for (std::size_t q = 0; q < p.size(); ++q) {
        const int i = int(std::floor(p.x[q] / s)), k = int(std::floor(p.z[q] / s));
        if (i < 3 || i > 8 || k < 3 || k > 8) continue;  // the stencil (7 x 7 columns) inside the sheet
        ++inner;
        EXPECT_NEAR(depth[q], float(i + 1) * float(V) / (s * s), 1e-5f) << q;
        EXPECT_NEAR(gx[q], slope, 1e-4f * slope) << q;
        EXPECT_NEAR(gz[q], 0.f, 1e-4f * slope) << q;
    }
    EXPECT_GT(inner, 200);
    // the push on a flat bed (k_s > 0: the Manning bed's column regime)
    const Heightfield flat = planeTerrain(0.f, 0.f, 1.f);
    ContactParams cp = params(ContactParams::Model::Penalty);
    cp.radius = 0.1f * r;  // no rebound: the particles stand 0.2 r above the bed
    cp.bed.enabled = true;
    cp.bed.manning = true;
    cp.bed.columnPressure = true;
    cp.bed.layer = s;
    cp.bed.gravity = g;
    cp.bed.roughness = float(stricklerRoughness(0.03));
    cp.columnDepth = depth.data();
    cp.columnGradX = gx.data();
    cp.columnGradZ = gz.data();
    const TerrainContact tc(cp);
    Particles still = p;  // at rest: the Manning stress is zero, only the pressure acts
    tc.applyRebound(&flat, WallBox{}, still, cp);
    for (std::size_t q = 0; q < p.size(); ++q) {
        const int i = int(std::floor(p.x[q] / s)), k = int(std::floor(p.z[q] / s));
        if (i < 3 || i > 8 || k < 3 || k > 8) continue;
        const float w = std::clamp(2.f - depth[q] / s, 0.f, 1.f);
        EXPECT_NEAR(still.ax[q], -w * g * slope, 1e-4f * g * slope) << q;
        EXPECT_NEAR(still.az[q], 0.f, 1e-4f * g * slope);
        EXPECT_EQ(still.ay[q], 0.f);
    }
    // the blend is met on both sides: full below one layer (i = 3: 0.6 layers), partial above (i = 8: 1.35)
    for (std::size_t q = 0; q < p.size(); ++q) {
        const int i = int(std::floor(p.x[q] / s)), k = int(std::floor(p.z[q] / s));
        if (k != 5) continue;
        if (i == 3) {
            EXPECT_NEAR(still.ax[q], -g * slope, 1e-4f * g * slope);
        }
        if (i == 8) {
            EXPECT_NEAR(still.ax[q], -0.65f * g * slope, 1e-3f * g * slope);
        }
    }
    // without it (sheet_pressure none), or above the bed's first layer, no push
    ContactParams off = cp;
    off.bed.columnPressure = false;
    Particles none = p;
    tc.applyRebound(&flat, WallBox{}, none, off);
    Particles high = p;
    for (float& y : high.y) y += 1.5f * s;
    tc.applyRebound(&flat, WallBox{}, high, cp);
    for (std::size_t q = 0; q < p.size(); ++q) {
        EXPECT_EQ(none.ax[q], 0.f);
        EXPECT_EQ(high.ax[q], 0.f);
    }
}

// The column depths and their gradient, over the tiles and over the table of occupied columns
// (the same water, and with spray scattered far away, a tile a particle, which the tiles leave
// to the table), against a brute force over every pair of particles: the binomial weights of
// their columns' offsets, w(dx) w(dz) V / s², and the central difference of that sum.
TEST(BedFriction, ColumnDepthsOverTheTilesAndTheTableAreTheBruteForces) {
    const float s = 0.5f;
    const double V = double(s) * s * s;
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    Particles p;
    for (std::uint32_t i = 0; i < 2500; ++i) {  // uneven columns over 30 x 20 of them, some deep
        const float x = -3.f + 15.f * u(rng) * u(rng) + 4.f * u(rng), z = 2.f + 10.f * u(rng);
        p.push(x, 1.f, z, 0, 0, 0, 0, i);
    }
    auto w = [](int k) { return k >= -2 && k <= 2 ? std::array<float, 5>{1, 4, 6, 4, 1}[std::size_t(k + 2)] / 16.f : 0.f; };
    auto col = [&](float v) { return int(std::floor(v / s)); };
    auto brute = [&](std::size_t i, int ox, int oz) {  // the smoothed depth at column offset (ox, oz) from i's
        double sum = 0.0;
        for (std::size_t j = 0; j < p.size(); ++j)
            sum += double(w(col(p.x[j]) - col(p.x[i]) - ox)) * w(col(p.z[j]) - col(p.z[i]) - oz) * V / (double(s) * s);
        return sum;
    };
    std::vector<float> depth, gx, gz;
    ColumnDepthTable table;
    columnDepths(p, s, V, depth, table, &gx, &gz);
    ASSERT_TRUE(table.tiled);
    Particles far = p;  // + spray: 4000 drops 20 columns apart, each its own tile
    for (std::uint32_t k = 0; k < 4000; ++k)
        far.push(500.f + 10.f * float(k % 64), 1.f, -300.f + 10.f * float(k / 64), 0, 0, 0, 0, 10000 + k);
    std::vector<float> depthT, gxT, gzT;
    ColumnDepthTable hashed;
    columnDepths(far, s, V, depthT, hashed, &gxT, &gzT);
    ASSERT_FALSE(hashed.tiled) << "a tile a drop is more cells than the tiles take";
    // the same water over the table, asked for
    std::vector<float> depthA, gxA, gzA;
    ColumnDepthTable asked;
    asked.useTiles = false;
    columnDepths(p, s, V, depthA, asked, &gxA, &gzA);
    ASSERT_FALSE(asked.tiled);
    // a drop alone reads the lone particle's film, (6/16)² of a layer, on both paths
    EXPECT_NEAR(depthT[p.size()], 36.f / 256.f * s, 1e-6f);
    double deepest = 0.0;
    for (std::size_t i = 0; i < p.size(); i += 7) {
        const double h = brute(i, 0, 0);
        const double dx = (brute(i, 1, 0) - brute(i, -1, 0)) / (2.0 * s), dz = (brute(i, 0, 1) - brute(i, 0, -1)) / (2.0 * s);
        deepest = std::max(deepest, h);
        EXPECT_NEAR(depth[i], h, 1e-5 * std::max(1.0, h)) << i;
        EXPECT_NEAR(gx[i], dx, 1e-4 * std::max(1.0, std::abs(dx))) << i;
        EXPECT_NEAR(gz[i], dz, 1e-4 * std::max(1.0, std::abs(dz))) << i;
        EXPECT_NEAR(depthT[i], h, 1e-5 * std::max(1.0, h)) << i;
        EXPECT_NEAR(gxT[i], dx, 1e-4 * std::max(1.0, std::abs(dx))) << i;
        EXPECT_NEAR(gzT[i], dz, 1e-4 * std::max(1.0, std::abs(dz))) << i;
        EXPECT_NEAR(depthA[i], h, 1e-5 * std::max(1.0, h)) << i;
        EXPECT_NEAR(gxA[i], dx, 1e-4 * std::max(1.0, std::abs(dx))) << i;
    }
    EXPECT_GT(deepest, 4.0 * s) << "the columns are uneven: some hold several layers";
    // without the gradient, the depth alone on both paths
    std::vector<float> d2;
    columnDepths(p, s, V, d2, table);
    EXPECT_TRUE(table.tiled);
    for (std::size_t i = 0; i < p.size(); ++i) EXPECT_NEAR(d2[i], depth[i], 1e-6f * std::max(1.f, depth[i]));
    // a non-finite particle reads 0 and moves no one else's depth
    Particles bad = p;
    bad.x[0] = std::nanf("");
    std::vector<float> d3;
    columnDepths(bad, s, V, d3, table);
    EXPECT_EQ(d3[0], 0.f);
}
