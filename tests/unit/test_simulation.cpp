// The simulation as a whole: terrain contact on a slope, a resting pool, emitted volume against
// discharge x time, bad sources, step control, removal at the DEM's edge and over nodata.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "gisfluid/core/Error.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/SyntheticTerrain.h"
#include "TestTerrains.h"

using namespace gisfluid;

namespace {

std::shared_ptr<const Heightfield> slope(double deg, double size = 40.0, double spacing = 1.0) {
    SyntheticTerrain s;
    s.type = "slope";
    s.sizeX = size;
    s.sizeZ = size;
    s.spacing = spacing;
    s.elevation = 50.0;
    s.slopeDeg = deg;
    return std::make_shared<const Heightfield>(makeSyntheticTerrain(s));
}

std::shared_ptr<const Heightfield> flat(double size = 20.0, double spacing = 1.0) {
    return test_terrains::flatTerrain(size, spacing);
}

/// A box over [x0, x1] x [z0, z1] whose bottom and top lie `lo` and `hi` metres above the ground
/// at (gx, gz).
BlockSpec blockOverGround(const Heightfield& t, double x0, double x1, double z0, double z1, double gx,
                          double gz, double lo, double hi) {
    float g = 0.f;
    EXPECT_TRUE(t.sample(float(gx), float(gz), g));
    BlockSpec b;
    b.min[0] = x0;
    b.max[0] = x1;
    b.min[2] = z0;
    b.max[2] = z1;
    b.min[1] = g + lo;
    b.max[1] = g + hi;
    return b;
}

Scene sceneWithRadius(double r) {
    Scene sc;
    sc.fluid.particleRadius = r;
    return sc;
}

/// A tank 0.8 x 1 x 0.8 m holding a 0.8 x 0.4 x 0.8 m block of water at rest spacing.
Scene restingPoolScene(const std::string& method) {
    Scene sc = sceneWithRadius(0.025);
    sc.fluid.method = method;
    sc.box.enabled = true;
    sc.box.min[0] = sc.box.min[1] = sc.box.min[2] = 0.0;
    sc.box.max[0] = 0.4;
    sc.box.max[1] = 1.0;
    sc.box.max[2] = 0.4;
    BlockSpec b;
    b.max[0] = 0.4;
    b.max[1] = 0.3;
    b.max[2] = 0.4;
    sc.blocks.push_back(b);
    return sc;
}

}  // namespace

TEST(Simulation, ParticleDroppedOnA45DegreeSlopeNeverEndsBelowIt) {
    auto terrain = slope(45.0);
    SimulationConfig cfg = resolveConfig(sceneWithRadius(0.25), terrain.get());
    Simulation sim(cfg, terrain);
    BlockSpec drop;  // one particle, 1 m above the slope at x = 10
    drop.min[0] = 10.0 - 0.25;
    drop.max[0] = 10.0 + 0.25;
    float g;
    ASSERT_TRUE(terrain->sample(10.f, 20.f, g));
    drop.min[1] = g + 1.0;
    drop.max[1] = g + 1.5;
    drop.min[2] = 20.0 - 0.25;
    drop.max[2] = 20.0 + 0.25;
    ASSERT_EQ(sim.addBlock(drop), 1u);
    int steps = 0;
    while (sim.time() < 3.0 && !sim.particles().empty()) {
        sim.step(1.0 / 60.0);
        ++steps;
        const Particles& p = sim.particles();
        for (std::size_t i = 0; i < p.size(); ++i) {
            float ground;
            if (!terrain->sample(p.x[i], p.z[i], ground)) continue;
            ASSERT_GE(p.y[i], ground) << "step " << steps << " x " << p.x[i];
        }
    }
    EXPECT_EQ(sim.counters().belowTerrain, 0u);
    EXPECT_EQ(sim.counters().nanParticles, 0u);
    // It slid down the slope (+x), not stuck or bounced back uphill.
    if (!sim.particles().empty()) {
        EXPECT_GT(sim.particles().x[0], 10.5f);
    }
    EXPECT_GT(steps, 50);
}

TEST(Simulation, ABlockPouredOnASteepSlopeStaysAboveItEveryStep) {
    auto terrain = slope(60.0, 30.0, 0.5);
    SimulationConfig cfg = resolveConfig(sceneWithRadius(0.1), terrain.get());
    Simulation sim(cfg, terrain);
    BlockSpec b = blockOverGround(*terrain, 5, 6, 10, 11, 5, 10, 0.5, 1.5);
    b.velocity[1] = -5.0;  // thrown at the ground
    const std::size_t n = sim.addBlock(b);
    EXPECT_GT(n, 100u);
    for (int s = 0; s < 60; ++s) {
        sim.advance(1.0 / 60.0);
        const TerrainContact contact(cfg.contact);
        ASSERT_EQ(contact.countBelow(terrain.get(), cfg.box, sim.particles()), 0u) << "frame " << s;
    }
    EXPECT_EQ(sim.counters().belowTerrain, 0u);
    EXPECT_EQ(sim.counters().nanParticles, 0u);
}

TEST(Simulation, RestingPoolKeepsDensityWithinThreePercentAndConservesMass) {
    Scene sc = restingPoolScene("wcsph");
    SimulationConfig cfg = resolveConfig(sc, nullptr);
    Simulation sim(cfg, nullptr);
    const std::size_t n = sim.addBlock(sc.blocks[0]);
    ASSERT_EQ(n, 8u * 6u * 8u);
    const double mass0 = double(n) * cfg.solver.particleMass;
    for (int f = 0; f < 30; ++f) sim.advance(1.0 / 30.0);  // 1 s
    const Particles& p = sim.particles();
    ASSERT_EQ(p.size(), n);
    EXPECT_DOUBLE_EQ(double(p.size()) * cfg.solver.particleMass, mass0);
    // Weak compressibility: |rho / rho_0 - 1| stays within the ~1% Becker & Teschner aim plus
    // the hydrostatic compression g H / c^2 (0.3 m / 900 m^2/s^2 ~ 0.3%): a 3% bound.
    EXPECT_LT(sim.counters().maxDensityRatio, 1.03);
    double vmax = 0.0, ymax = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        vmax = std::max(vmax, double(std::sqrt(p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i])));
        ymax = std::max(ymax, double(p.y[i]));
    }
    // At rest: no particle is thrown up, the pool does not boil.
    EXPECT_LT(vmax, 0.3);
    EXPECT_LT(ymax, 0.3 + 0.05);
    EXPECT_EQ(sim.counters().belowTerrain, 0u);
    EXPECT_EQ(sim.counters().nanParticles, 0u);
}

TEST(Simulation, AWcsphPoolAtRestStandsAtTheHeightItWasFilledTo) {
    // wcsph reads the tank's walls and floor through the boundary density map: water beside a
    // wall reads rho_0 at the rest spacing. Without it the wall layers packed closer until their
    // own kernel sum read rho_0, and the pool sank (a 0.2 m column by 4 %, docs/validation.md).
    Scene sc = restingPoolScene("wcsph");
    sc.fluid.viscosity = 0.01;  // settles the start-up waves within the second
    SimulationConfig cfg = resolveConfig(sc, nullptr);
    Simulation sim(cfg, nullptr);
    const std::size_t n = sim.addBlock(sc.blocks[0]);
    ASSERT_EQ(n, 8u * 6u * 8u);
    for (int f = 0; f < 30; ++f) sim.advance(1.0 / 30.0);  // 1 s
    const Particles& p = sim.particles();
    ASSERT_EQ(p.size(), n);
    // the settled surface: the mean height of the top layer (the 64 highest) plus r
    std::vector<float> y(p.y.begin(), p.y.begin() + std::ptrdiff_t(n));
    std::sort(y.begin(), y.end());
    double top = 0;
    for (std::size_t k = n - 64; k < n; ++k) top += y[k];
    const double surface = top / 64.0 + cfg.particleRadius;
    std::printf("wcsph pool: surface %.4f m, filled to 0.3 m\n", surface);
    // 0.2925 m measured (2.5 % short: six layers, the top one read as its mean + r); without
    // the map 0.259 m (14 % short)
    EXPECT_NEAR(surface, 0.3, 0.012);
}

TEST(Simulation, RestingPoolWithThePaperMethodStaysBoundedAndKeepsEveryParticle) {
    Scene sc = restingPoolScene("paper");
    SimulationConfig cfg = resolveConfig(sc, nullptr);
    Simulation sim(cfg, nullptr);
    const std::size_t n = sim.addBlock(sc.blocks[0]);
    for (int f = 0; f < 30; ++f) sim.advance(1.0 / 30.0);
    EXPECT_EQ(sim.particles().size(), n);
    // p = k (rho - rho_0) with k = c^2 has the same compressibility at rho_0 as Tait; poly6's
    // rest sum on the lattice is not exactly rho_0, so the bound is looser: 10%.
    EXPECT_LT(sim.counters().maxDensityRatio, 1.10);
    EXPECT_EQ(sim.counters().nanParticles, 0u);
    EXPECT_EQ(sim.counters().belowTerrain, 0u);
}

TEST(Simulation, EmittedVolumeMatchesDischargeTimesTime) {
    auto terrain = flat(40.0, 1.0);
    SimulationConfig cfg = resolveConfig(sceneWithRadius(0.1), terrain.get());
    Simulation sim(cfg, terrain);
    const double q = 0.25;  // m^3/s: a nozzle of 2 x 2
    sim.addSourceLocal(20.f, 20.f, q, 0.5, 3.5);
    for (int f = 0; f < 150; ++f) sim.advance(1.0 / 30.0);  // 5 s; the source runs 3 s of them
    const Emitter& e = sim.sources()[0];
    const double layer = double(e.nozzle) * e.nozzle * std::pow(2.0 * 0.1, 3.0);
    const double expected = q * 3.0;
    EXPECT_NEAR(sim.counters().scheduledVolume, expected, 1e-9);
    // Whole layers leave the nozzle, and when the release ends the rest leaves as the nearest
    // whole number of particles: the emitted volume is Q t to within half a particle (here
    // 0.75 m^3 is 93.75 particles of 0.008 m^3, 23 layers of 4 and 1.75 more).
    const double particle = std::pow(2.0 * 0.1, 3.0);
    ASSERT_GT(std::fmod(expected, layer), particle);  // the release does not end on a whole layer
    EXPECT_NEAR(e.emittedVolume, expected, 0.5 * particle + 1e-9);
    EXPECT_NEAR(e.emittedVolume, double(e.emittedParticles) * std::pow(0.2, 3.0), 1e-6 * e.emittedVolume);  // float r
    EXPECT_EQ(sim.counters().emitted, e.emittedParticles);
    EXPECT_EQ(sim.counters().belowTerrain, 0u);
}

TEST(Simulation, EmissionFollowsALargeDischargeWithAWiderNozzleAndStillMatchesVolume) {
    auto terrain = flat(60.0, 2.0);
    SimulationConfig cfg = resolveConfig(sceneWithRadius(0.1), terrain.get());
    Simulation sim(cfg, terrain);
    const double q = 0.8;
    sim.addSourceLocal(30.f, 30.f, q);
    for (int f = 0; f < 30; ++f) sim.advance(1.0 / 30.0);
    const Emitter& e = sim.sources()[0];
    EXPECT_GT(e.nozzle, 1);
    // The exit speed is close to the requested 2 m/s (n is an integer: within a factor 2).
    EXPECT_GT(e.exitSpeed, 1.0f);
    EXPECT_LT(e.exitSpeed, 4.0f);
    const double layer = double(e.nozzle) * e.nozzle * std::pow(0.2, 3.0);
    EXPECT_NEAR(e.emittedVolume, q * 1.0, layer + 1e-9);
    EXPECT_EQ(sim.counters().nanParticles, 0u);
}

// sources[].radius: the discharge enters over a disc, each column on its own ground, and the
// volume balance stays exact (whole layers of the disc's columns, the rest as the nearest whole
// number of particles).
TEST(Simulation, ADiscSourceSpreadsItsDischargeOverTheDiscAndKeepsTheVolumeExact) {
    auto terrain = flat(60.0, 2.0);
    SimulationConfig cfg = resolveConfig(sceneWithRadius(0.1), terrain.get());
    EXPECT_EQ(cfg.sourceRadius, 0.0);  // no DEM file: the square nozzle unless the source says
    Simulation sim(cfg, terrain);
    const double q = 0.8, R = 1.5, s = 0.2, particle = s * s * s;
    sim.addSourceLocal(30.f, 30.f, q, 0.0, 1.3, std::numeric_limits<float>::quiet_NaN(), "", R);
    const Emitter& e = sim.sources()[0];
    // the lattice's columns within the disc: pi (R/s)^2 = 177 to within its rim
    EXPECT_NEAR(double(e.columns()), M_PI * (R / s) * (R / s), 2 * M_PI * R / s);
    EXPECT_NEAR(e.exitSpeed, q / (double(e.columns()) * s * s), 1e-6);
    sim.advance(0.1);
    const Particles& p0 = sim.particles();
    ASSERT_GT(p0.size(), 0u);
    for (std::size_t i = 0; i < p0.size(); ++i)  // released over the disc, not a square nozzle
        EXPECT_LE(std::hypot(p0.x[i] - 30.0, p0.z[i] - 30.0), R + 1e-4) << i;
    for (int f = 0; f < 60; ++f) sim.advance(1.0 / 30.0);
    EXPECT_NEAR(e.emittedVolume, q * 1.3, 0.5 * particle + 1e-9);
    EXPECT_EQ(sim.counters().emitted, e.emittedParticles);
    EXPECT_EQ(sim.counters().belowTerrain, 0u);
    // a bad radius is refused, naming it
    EXPECT_THROW(sim.addSourceLocal(30.f, 30.f, q, 0.0, 1.0, std::numeric_limits<float>::quiet_NaN(), "",
                                    std::nan("")),
                 InputError);
}

namespace {
/// The closest pair among particles (brute force) of which one has an id >= firstId: a new
/// particle may not start closer than a spacing to any other, or a compressed pair pushes them
/// out as spray.
float closestPair(const Particles& p, std::uint64_t firstId) {
    float nearest = 1e30f;
    for (std::size_t i = 0; i < p.size(); ++i) {
        if (p.id[i] < firstId) continue;
        for (std::size_t j = 0; j < p.size(); ++j) {
            if (j == i) continue;
            const float dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
            nearest = std::min(nearest, std::sqrt(dx * dx + dy * dy + dz * dz));
        }
    }
    return nearest;
}

/// A source of discharge q (radius 0: the square nozzle) over `layers` layers of water whose
/// particles sit half a spacing off its columns in x and z, run for four steps of 2 ms (which
/// move the water by far less than a per cent of s): each step releases particles, and each
/// new one starts at least 0.99 s from every other particle.
void newParticlesStartASpacingFromStandingWater(double q, double radius, int layers) {
    auto terrain = flat(60.0, 2.0);
    Simulation sim(resolveConfig(sceneWithRadius(0.1), terrain.get()), terrain);
    const float s = 0.2f;
    sim.addSourceLocal(30.f, 30.f, q, 0.0, 10.0, std::numeric_limits<float>::quiet_NaN(), "", radius);
    const Emitter& e = sim.sources()[0];
    ASSERT_GT(e.nozzle, 1);
    ASSERT_EQ(e.mask.empty(), radius == 0.0);
    float g = 0.f;
    ASSERT_TRUE(terrain->sample(30.f, 30.f, g));
    const double x0 = 30.0 - 0.5 * double(e.nozzle - 1) * s;
    BlockSpec b;
    b.min[0] = x0, b.min[1] = g, b.min[2] = x0;
    b.max[0] = x0 + double(e.nozzle - 1) * s, b.max[1] = g + layers * s, b.max[2] = b.max[0];
    sim.addBlock(b);
    ASSERT_GT(sim.particles().size(), 50u);
    for (int k = 0; k < 4; ++k) {
        const std::uint64_t first = sim.particles().size();  // ids are in emission order
        sim.advance(0.002);
        ASSERT_GT(sim.particles().size(), first) << "step " << k;
        EXPECT_GE(closestPair(sim.particles(), first), 0.99f * s) << "step " << k;
    }
}
}  // namespace

// A disc over standing water: a new particle starts at least a spacing from every water particle
// near its column, also from those that stand between two columns (off the emission lattice),
// so a release into a pool is not pushed out as spray by a compressed pair.
TEST(Simulation, ADiscSourceOverStandingWaterStartsEachNewParticleASpacingFromTheWater) {
    newParticlesStartASpacingFromStandingWater(50.0, 1.0, 1);
}

// The square nozzle too (its columns at one level, the highest ground's): rounded to the column
// it stands in, water that drifted off its column was missed (the bowl of GisOutputs' test,
// whose pairs sprayed out of the pool).
TEST(Simulation, ASquareNozzleOverStandingWaterStartsEachNewParticleASpacingFromTheWater) {
    newParticlesStartASpacingFromStandingWater(10.0, 0.0, 2);
}

// Many sources (from kEmitIndexSources on, a nozzle's particles are found through the step's
// index of them by coarse cell, and those emitted since by the same cells): twelve overlapping
// discs over standing water, several layers a step, each new particle a spacing from every other
// (brute force), as with a scan of every particle; the volume exact.
TEST(Simulation, ManyOverlappingSourcesStartEachNewParticleASpacingFromEveryOther) {
    auto terrain = flat(60.0, 2.0);
    Simulation sim(resolveConfig(sceneWithRadius(0.1), terrain.get()), terrain);
    const float s = 0.2f;
    for (int k = 0; k < 12; ++k)  // a 4 x 3 lattice 0.5 m apart: each disc of 0.5 m overlaps its neighbours'
        sim.addSourceLocal(29.f + 0.5f * float(k % 4), 29.f + 0.5f * float(k / 4), 4.0, 0.0, 0.03,
                           std::numeric_limits<float>::quiet_NaN(), "", 0.5);
    ASSERT_GE(sim.sources().size(), kEmitIndexSources);
    float g = 0.f;
    ASSERT_TRUE(terrain->sample(30.f, 30.f, g));
    BlockSpec b;  // water standing under all of them, off the emission lattice
    b.min[0] = 28.55, b.min[1] = g, b.min[2] = 28.55;
    b.max[0] = 31.15, b.max[1] = g + 2 * s, b.max[2] = 30.15;
    sim.addBlock(b);
    const double particle = double(s) * s * s;
    for (int k = 0; k < 4; ++k) {
        const std::uint64_t first = sim.particles().size();
        sim.advance(0.005);  // 0.02 m^3 a source: 2.5 particles each, some sources a second layer
        ASSERT_GT(sim.particles().size(), first) << "step " << k;
        EXPECT_GE(closestPair(sim.particles(), first), 0.99f * s) << "step " << k;
    }
    for (int f = 0; f < 10; ++f) sim.advance(0.01);
    for (const Emitter& e : sim.sources()) EXPECT_NEAR(e.emittedVolume, 4.0 * 0.03, 0.5 * particle + 1e-9);
}

// Every layer leaves particle by particle as its volume comes due, not only the first: a disc
// of 317 columns at 50 particles a second (the bare DEM's default source) emitted a sheet every
// 6.3 s and nothing between, and its emitted volume fell up to a layer behind the schedule.
TEST(Simulation, EveryLayerOfADiscLeavesParticleByParticleWithinAParticleOfTheSchedule) {
    auto terrain = flat(80.0, 1.0);
    Simulation sim(resolveConfig(sceneWithRadius(0.5), terrain.get()), terrain);
    const double particle = 1.0, q = 50.0;  // (2r)^3 = 1 m^3; 50 particles a second
    sim.addSourceLocal(40.f, 40.f, q, 0.0, std::numeric_limits<double>::infinity(),
                       std::numeric_limits<float>::quiet_NaN(), "", 10.0);
    const Emitter& e = sim.sources()[0];
    ASSERT_GT(e.columns(), 300u);  // pi (10 / 1)^2: a layer is 6.3 s of this discharge
    std::uint64_t before = 0;
    int silentFrames = 0;
    for (int f = 0; f < 600; ++f) {  // 20 s: three layers and more
        sim.advance(1.0 / 30.0);
        // never ahead of the schedule, never a particle behind it
        ASSERT_LE(e.emittedVolume, sim.counters().scheduledVolume + 1e-6) << "frame " << f;
        ASSERT_GT(e.emittedVolume, sim.counters().scheduledVolume - particle - 1e-6) << "frame " << f;
        silentFrames += e.emittedParticles == before;  // 1.67 particles are due a frame
        before = e.emittedParticles;
    }
    EXPECT_EQ(silentFrames, 0);
    EXPECT_GT(e.emittedParticles, 3 * e.columns());
    EXPECT_EQ(sim.counters().belowTerrain, 0u);
}

// A discharge of several layers a frame: the rest of the layer under way, then the next ones,
// each stacked on the last a spacing apart, the volume exact.
TEST(Simulation, ADischargeOfSeveralLayersAFrameStacksThemASpacingApartAndKeepsTheVolume) {
    auto terrain = flat(60.0, 2.0);
    Simulation sim(resolveConfig(sceneWithRadius(0.1), terrain.get()), terrain);
    const float s = 0.2f;
    const double particle = double(s) * s * s;
    sim.addSourceLocal(30.f, 30.f, 40.0, 0.0, 0.05, std::numeric_limits<float>::quiet_NaN(), "", 0.5);
    const Emitter& e = sim.sources()[0];
    const double layer = double(e.columns()) * particle;
    sim.advance(0.01);  // 0.4 m^3: 2.4 layers of the 21 columns' 0.168 m^3
    ASSERT_GT(e.emittedVolume, 2.0 * layer);
    EXPECT_GT(closestPair(sim.particles(), 0), 0.99f * s);
    for (int f = 0; f < 10; ++f) sim.advance(0.01);
    EXPECT_NEAR(e.emittedVolume, 40.0 * 0.05, 0.5 * particle + 1e-9);
    EXPECT_EQ(sim.counters().emitted, e.emittedParticles);
}

TEST(Simulation, SourceOutsideTheDemIsRejectedNamingItsPositionAndTheExtent) {
    auto terrain = flat();
    const Scene defaults;
    Simulation sim(resolveConfig(defaults, terrain.get()), terrain);
    SourceSpec s;
    s.x = 500.0;
    s.y = 3.0;
    try {
        sim.addSource(s);
        FAIL() << "no error";
    } catch (const InputError& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find("500"), std::string::npos) << m;
        EXPECT_NE(m.find("outside"), std::string::npos) << m;
    }
    EXPECT_TRUE(sim.sources().empty());
}

// A block given straight to the API (no scene bounds) with corners at float's end or NaN: the
// particle counts are refused or zero, never an undefined conversion (UBSan checks it).
TEST(Simulation, ABlockPastFloatsRangeIsRefusedNotConverted) {
    Scene tank;
    tank.box.enabled = true;
    tank.box.max[0] = tank.box.max[1] = tank.box.max[2] = 1.0;
    tank.fluid.particleRadius = 0.05;
    Simulation sim(resolveConfig(tank, nullptr), nullptr);
    BlockSpec huge;
    huge.max[0] = huge.max[2] = 1.0;
    huge.max[1] = 1e76;  // inf as a float
    try {
        sim.addBlock(huge, "huge");
        FAIL() << "no error";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("huge: holds"), std::string::npos) << e.what();
    }
    BlockSpec flatHuge = huge;  // no layer fits on y, a count past long's range on x
    flatHuge.max[1] = 0.01;
    flatHuge.max[0] = 1e38;
    flatHuge.min[0] = -1e38;
    EXPECT_THROW(sim.addBlock(flatHuge, "flat"), InputError);
    BlockSpec nan = huge;
    nan.max[1] = std::nan("");
    try {
        sim.addBlock(nan, "nan");
        FAIL() << "no error";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("nan: no particle fits"), std::string::npos) << e.what();
    }
    EXPECT_EQ(sim.particles().size(), 0u);
}

// A block half behind a tank's wall (the scene fuzzer's finding): before, the guard stacked its
// outside half on the wall's plane, 105 rho0, and every particle went non-finite. The lattice
// behind the walls is left out with a note, the rest falls and settles as any block does.
TEST(Simulation, ABlockHalfOutsideTheBoxKeepsItsInsideHalfAndStaysFinite) {
    Scene tank;
    tank.box.enabled = true;
    tank.box.min[0] = 1.0;
    tank.box.max[0] = 2.0;
    tank.box.max[1] = 1.0;
    tank.box.max[2] = 0.2;
    tank.fluid.method = "dfsph";
    tank.fluid.particleRadius = 0.03;
    Simulation sim(resolveConfig(tank, nullptr), nullptr);
    BlockSpec b;
    b.min[0] = 0.6;
    b.max[0] = 2.0;
    b.max[1] = 0.2;
    b.max[2] = 0.5;
    const std::size_t added = sim.addBlock(b, "blocks[0]");
    // 0.6 .. 2 x 0 .. 0.2 x 0 .. 0.5 at 0.06 m: 23 x 3 x 8 = 552 sites, centres x 0.63 .. 1.95
    // (16 of them past x = 1) and z 0.03 .. 0.45 (3 of them up to z = 0.2): 16 x 3 x 3 inside
    EXPECT_EQ(added, std::size_t(16 * 3 * 3));
    const std::vector<std::string> notes = sim.takeNotes();
    ASSERT_EQ(notes.size(), 1u);
    EXPECT_NE(notes[0].find("blocks[0]: 408 of its particles lie outside the box (1 .. 2, 0 .. 1, 0 .. 0.2 m)"),
              std::string::npos) << notes[0];
    for (int f = 0; f < 15; ++f) sim.advance(1.0 / 50.0);
    const Particles& p = sim.particles();
    EXPECT_EQ(p.size(), added);
    EXPECT_EQ(sim.counters().nanParticles, 0u);
    EXPECT_LT(sim.counters().maxDensityRatio, 1.2);
    for (std::size_t i = 0; i < p.size(); ++i) {
        ASSERT_TRUE(p.x[i] >= 1.f && p.x[i] <= 2.f && p.z[i] >= 0.f && p.z[i] <= 0.2f) << i;
    }
    // wholly behind a wall: refused, naming the box
    BlockSpec out = b;
    out.max[0] = 0.9;
    try {
        sim.addBlock(out, "blocks[1]");
        FAIL() << "no error";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("blocks[1]: no particle fits (the block is thinner than one spacing 0.06 m, "
                                             "lies outside the box"),
                  std::string::npos) << e.what();
    }
}

TEST(Simulation, SourceInsideTheTerrainIsRejectedNamingTheGround) {
    auto terrain = flat();
    const Scene defaults;
    Simulation sim(resolveConfig(defaults, terrain.get()), terrain);
    SourceSpec s;
    s.x = 10.0;
    s.y = 10.0;
    s.elevation = 1.0;  // the ground is at 5 m
    try {
        sim.addSource(s);
        FAIL() << "no error";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("inside the terrain"), std::string::npos) << e.what();
    }
    s.elevation = 8.0;
    EXPECT_NO_THROW(sim.addSource(s));
}

TEST(Simulation, SourceOverNodataIsRejectedAndWaterOverAHoleDrainsAndIsCounted) {
    const int n = 21;
    std::vector<float> h(std::size_t(n) * n, 0.f);
    std::vector<std::uint8_t> valid(h.size(), 1);
    for (int r = 8; r <= 12; ++r)
        for (int c = 8; c <= 12; ++c) valid[std::size_t(r) * n + c] = 0;
    auto terrain = std::make_shared<const Heightfield>(n, n, 1.f, 1.f, h, valid);
    SimulationConfig cfg = resolveConfig(sceneWithRadius(0.1), terrain.get());
    Simulation sim(cfg, terrain);
    EXPECT_THROW(sim.addSourceLocal(10.f, 10.f, 0.01), InputError);
    BlockSpec b;  // a block over the hole and beside it
    b.min[0] = 6;
    b.max[0] = 11;
    b.min[1] = 0.2;
    b.max[1] = 0.6;
    b.min[2] = 9;
    b.max[2] = 11;
    const std::size_t added = sim.addBlock(b);
    EXPECT_GT(added, 0u);
    for (int f = 0; f < 30; ++f) sim.advance(1.0 / 30.0);
    EXPECT_GT(sim.counters().removedNodata, 0u);
    EXPECT_EQ(sim.counters().nanParticles, 0u);
    EXPECT_EQ(sim.particles().size() + sim.counters().removedNodata + sim.counters().removedOutside, added);
}

TEST(Simulation, ParticlesThatLeaveTheDemAreRemovedAndCounted) {
    auto terrain = slope(30.0, 10.0, 0.5);
    SimulationConfig cfg = resolveConfig(sceneWithRadius(0.1), terrain.get());
    Simulation sim(cfg, terrain);
    BlockSpec b = blockOverGround(*terrain, 8.5, 9.5, 4, 5, 9.5, 4, 0.3, 0.8);
    b.velocity[0] = 3.0;
    const std::size_t added = sim.addBlock(b);
    for (int f = 0; f < 60; ++f) sim.advance(1.0 / 30.0);
    EXPECT_GT(sim.counters().removedOutside, added / 2);
    EXPECT_EQ(sim.particles().size() + sim.counters().removedOutside, added);
}

TEST(Simulation, AStiffSettingShortensTheStepInsteadOfExploding) {
    Scene soft = restingPoolScene("paper");
    Scene stiff = soft;
    stiff.fluid.stiffness = 1.0e6;  // c = sqrt(k) = 1000 m/s instead of 30
    Simulation a(resolveConfig(soft, nullptr), nullptr), b(resolveConfig(stiff, nullptr), nullptr);
    a.addBlock(soft.blocks[0]);
    b.addBlock(stiff.blocks[0]);
    a.advance(1.0 / 30.0);
    b.advance(1.0 / 30.0);
    EXPECT_LT(b.counters().dtMax, a.counters().dtMin);
    EXPECT_GT(b.counters().stepLimits[int(StepLimit::Cfl)], 0u);
    EXPECT_EQ(b.counters().nanParticles, 0u);
    EXPECT_LT(b.counters().maxDensityRatio, 1.05);
    EXPECT_NEAR(b.time(), 1.0 / 30.0, 1e-9);
}

TEST(Simulation, MaxDtIsAnUpperBoundNeverForced) {
    Scene sc = restingPoolScene("wcsph");
    sc.time.maxDt = 1.0e-4;
    Simulation sim(resolveConfig(sc, nullptr), nullptr);
    sim.addBlock(sc.blocks[0]);
    sim.advance(1.0 / 30.0);
    EXPECT_LE(sim.counters().dtMax, 1.0e-4 + 1e-12);
    sc.time.maxDt = 10.0;  // larger than stable: the CFL limit wins
    Simulation loose(resolveConfig(sc, nullptr), nullptr);
    loose.addBlock(sc.blocks[0]);
    loose.advance(1.0 / 30.0);
    const double cflDt = 0.4 * 0.05 / 30.0;
    EXPECT_LE(loose.counters().dtMax, cflDt * 1.0001);
    EXPECT_EQ(loose.counters().nanParticles, 0u);
}

TEST(Simulation, TheNeighbourGridCoversTheFluidNotTheWholeDem) {
    auto terrain = flat(2000.0, 10.0);  // 2 km DEM
    SimulationConfig cfg = resolveConfig(sceneWithRadius(0.5), terrain.get());
    Simulation sim(cfg, terrain);
    BlockSpec b;
    b.min[0] = 100;
    b.max[0] = 104;
    b.min[1] = 5.5;
    b.max[1] = 7.5;
    b.min[2] = 100;
    b.max[2] = 104;
    sim.addBlock(b);
    sim.step(1e-3);
    const GridGeometry& g = sim.neighborSearch().geometry();
    const double h = cfg.solver.supportRadius;
    EXPECT_LE(double(g.dimX), 4.0 / h + 2.0);
    EXPECT_LE(double(g.dimZ), 4.0 / h + 2.0);
    EXPECT_LE(double(g.dimY), 2.0 / h + 2.0);
}

TEST(Simulation, ReorderingParticleArraysDoesNotChangeTheFlow) {
    Scene sc = restingPoolScene("wcsph");
    sc.blocks[0].velocity[0] = 0.5;
    Scene never = sc;
    sc.neighbors.reorderEvery = 1;
    never.neighbors.reorderEvery = 0;
    Simulation a(resolveConfig(sc, nullptr), nullptr), b(resolveConfig(never, nullptr), nullptr);
    a.addBlock(sc.blocks[0]);
    b.addBlock(never.blocks[0]);
    for (int s = 0; s < 20; ++s) {
        a.step(1e-3);
        b.step(1e-3);
    }
    std::map<std::uint32_t, std::size_t> where;
    for (std::size_t i = 0; i < b.particles().size(); ++i) where[b.particles().id[i]] = i;
    ASSERT_EQ(a.particles().size(), b.particles().size());
    bool permuted = false;
    double worst = 0.0;
    for (std::size_t i = 0; i < a.particles().size(); ++i) {
        const std::size_t j = where.at(a.particles().id[i]);
        permuted |= (j != i);
        worst = std::max(worst, double(std::abs(a.particles().x[i] - b.particles().x[j])));
        worst = std::max(worst, double(std::abs(a.particles().y[i] - b.particles().y[j])));
    }
    EXPECT_TRUE(permuted);
    // Only the summation order differs: float round-off, far below a particle radius.
    EXPECT_LT(worst, 1e-4);
}

TEST(Simulation, PaperCellListsAndCountingSortGiveTheSameDensities) {
    Scene sc = restingPoolScene("wcsph");
    Scene lists = sc;
    lists.neighbors.method = "paper";
    sc.neighbors.reorderEvery = 0;
    Simulation a(resolveConfig(sc, nullptr), nullptr), b(resolveConfig(lists, nullptr), nullptr);
    a.addBlock(sc.blocks[0]);
    b.addBlock(lists.blocks[0]);
    a.step(1e-3);
    b.step(1e-3);
    ASSERT_EQ(a.particles().size(), b.particles().size());
    for (std::size_t i = 0; i < a.particles().size(); ++i)
        ASSERT_NEAR(a.particles().density[i], b.particles().density[i], 1e-3f * 1000.f) << i;
}

TEST(Simulation, BothMethodsSurviveADamBreakWithoutNanOrEscape) {
    for (const char* method : {"paper", "wcsph"}) {
        Scene sc = restingPoolScene(method);
        sc.box.max[0] = 1.2;
        sc.blocks[0].max[1] = 0.5;
        Simulation sim(resolveConfig(sc, nullptr), nullptr);
        const std::size_t n = sim.addBlock(sc.blocks[0]);
        for (int f = 0; f < 12; ++f) sim.advance(1.0 / 30.0);  // 0.4 s: the front runs ~2 sqrt(g H) t
        EXPECT_EQ(sim.particles().size(), n) << method;
        EXPECT_EQ(sim.counters().nanParticles, 0u) << method;
        EXPECT_EQ(sim.counters().belowTerrain, 0u) << method;
        double xmax = 0;
        for (float x : sim.particles().x) xmax = std::max(xmax, double(x));
        EXPECT_GT(xmax, 0.6) << method << ": the column did not collapse";
    }
}

TEST(Simulation, ResolveConfigDerivesRadiusMassAndStiffnessFromTheDemAndSoundSpeed) {
    auto terrain = flat(100.0, 10.0);
    Scene sc;
    sc.fluid.method = "wcsph";  // the EOS methods' sound speed and stiffness
    SimulationConfig c = resolveConfig(sc, terrain.get());
    EXPECT_FLOAT_EQ(c.particleRadius, 0.5f);
    EXPECT_FLOAT_EQ(c.solver.supportRadius, 2.0f);
    // m = rho_0 / sum W on the rest lattice: within 0.01% of rho_0 (2r)^3 for the cubic spline
    EXPECT_NEAR(c.solver.particleMass, 1000.f, 0.1f);
    EXPECT_NEAR(restLatticeKernelSum("wcsph", 2.f, 1.f) * c.solver.particleMass, 1000.0, 1e-3);
    // c = 10 sqrt(g 40 r) = 10 sqrt(9.81 * 20) for r = 0.5 m
    EXPECT_NEAR(c.soundSpeed, 10.0 * std::sqrt(9.81 * 20.0), 0.01);
    sc.fluid.method = "paper";
    sc.fluid.soundSpeed = 30.0;
    EXPECT_NEAR(resolveConfig(sc, terrain.get()).solver.stiffness, 900.f, 1e-3f);
    // poly6 over-reads the lattice by ~1%: the paper method's particle is lighter by as much
    EXPECT_NEAR(resolveConfig(sc, terrain.get()).solver.particleMass, 1000.f / 1.0098f, 1.0f);
    EXPECT_NEAR(resolveConfig(sc, terrain.get()).soundSpeed, 30.f, 1e-3f);
    sc.fluid.particleRadius = 0.01;  // a small tank keeps the 30 m/s floor
    EXPECT_NEAR(resolveConfig(sc, terrain.get()).soundSpeed, 30.f, 1e-3f);
    EXPECT_GT(c.contact.kStiff, 0.f);
    // The contact never limits the step below the CFL step.
    const TerrainContact contact(c.contact);
    EXPECT_GE(contact.stableDt(), c.cfl * 2.f * c.particleRadius / c.soundSpeed);
}

TEST(Simulation, ASourceInTheRastersOuterHalfCellMovesOntoTheEdgeNode) {
    auto terrain = flat(20.0, 1.0);  // nodes at 0..20 m, the raster's pixels reach -0.5..20.5 m
    const Scene defaults;
    Simulation sim(resolveConfig(defaults, terrain.get()), terrain);
    SourceSpec s;
    s.x = -0.4;
    s.y = 20.3;
    ASSERT_NO_THROW(sim.addSource(s));
    EXPECT_FLOAT_EQ(sim.sources()[0].x, 0.f);
    EXPECT_FLOAT_EQ(sim.sources()[0].z, 20.f);
    s.x = -0.6;  // beyond the pixel's edge
    EXPECT_THROW(sim.addSource(s), InputError);
}

TEST(Simulation, ABlockAtHalfTheRestSpacingStartsCompressedAndStaysFinite) {
    Scene sc = restingPoolScene("wcsph");
    Scene dense = sc;
    dense.blocks[0].spacing = 0.025;  // half of 2r = 0.05
    Simulation a(resolveConfig(sc, nullptr), nullptr), b(resolveConfig(dense, nullptr), nullptr);
    const std::size_t na = a.addBlock(sc.blocks[0]), nb = b.addBlock(dense.blocks[0]);
    EXPECT_EQ(nb, 8 * na);
    b.step(1e-5);
    EXPECT_GT(b.counters().maxDensityRatio, 5.0);  // eight particles where one rests
    for (int f = 0; f < 6; ++f) b.advance(1.0 / 30.0);
    EXPECT_EQ(b.counters().nanParticles, 0u);
    EXPECT_EQ(b.counters().belowTerrain, 0u);
    EXPECT_EQ(b.particles().size(), nb);  // the tank holds them all
}

TEST(Simulation, AFlowFasterThanTwiceTheSoundSpeedIsNotedOnce) {
    Scene sc = restingPoolScene("wcsph");
    sc.blocks[0].velocity[0] = 100.0;  // thrown at 100 m/s, c ~ 31 m/s
    Simulation sim(resolveConfig(sc, nullptr), nullptr);
    sim.addBlock(sc.blocks[0]);
    sim.advance(1.0 / 30.0);
    // the impact on the wall may also trip the speed cap (its own note); the sound speed's is one
    auto soundSpeedNotes = [](const std::vector<std::string>& notes) {
        return std::count_if(notes.begin(), notes.end(),
                             [](const std::string& s) { return s.find("sound speed") != std::string::npos; });
    };
    const std::vector<std::string> notes = sim.takeNotes();
    EXPECT_EQ(soundSpeedNotes(notes), 1) << (notes.empty() ? "" : notes[0]);
    sim.advance(1.0 / 30.0);
    EXPECT_EQ(soundSpeedNotes(sim.takeNotes()), 0);  // once
}

// The bed friction (TerrainContact.h) on by default for wcsph and dfsph, off for paper and when
// the scene says none; a sheet sliding over a tank's floor loses its momentum at the law of the
// wall's rate, and without friction keeps it.
TEST(Simulation, BedFrictionSlowsASlidingSheetAtTheWallLawRate) {
    Scene base = sceneWithRadius(0.0025);
    EXPECT_TRUE(resolveConfig(base, nullptr).contact.bed.enabled);  // dfsph
    base.fluid.method = "paper";
    EXPECT_FALSE(resolveConfig(base, nullptr).contact.bed.enabled);
    base.terrain.bedFriction = "log_law";
    EXPECT_TRUE(resolveConfig(base, nullptr).contact.bed.enabled);
    base.terrain.manningN = 0.012;
    EXPECT_NEAR(resolveConfig(base, nullptr).contact.bed.roughness, std::pow(21.1 * 0.012, 6.0), 1e-9);

    const double r = 0.0025, s = 2 * r, u0 = 1.0, t = 0.05;
    for (const char* method : {"dfsph", "wcsph"})
        for (const char* law : {"log_law", "none"}) {
            SCOPED_TRACE(std::string(method) + " " + law);
            Scene sc = sceneWithRadius(r);
            sc.fluid.method = method;
            sc.terrain.bedFriction = law;
            sc.box.enabled = true;
            sc.box.max[0] = 0.4;
            sc.box.max[1] = 0.1;
            sc.box.max[2] = 4 * s;
            BlockSpec b;  // 20 x 4 x 4 particles in the middle of the tank, four layers deep
            b.min[0] = 0.15;
            b.max[0] = 0.25;
            b.max[1] = 4 * s;
            b.max[2] = 4 * s;
            b.velocity[0] = u0;
            const SimulationConfig cfg = resolveConfig(sc, nullptr);
            Simulation sim(cfg, nullptr);
            const std::size_t n = sim.addBlock(b);
            ASSERT_EQ(n, 320u);
            sim.advance(t);
            double u = 0;
            for (std::size_t i = 0; i < n; ++i) u += sim.particles().vx[i] / double(n);
            if (std::string(law) == "none") {
                EXPECT_NEAR(u, u0, 1e-4);  // nothing pushes along the floor
                continue;
            }
            // the plug (viscous diffusion across the sheet takes s^2/nu = 0.5 ms) loses
            // u*^2 / s on its first layer, a quarter of it: between the law at 0.4 r and at r
            double lo = 1e9, hi = 0;
            for (double y : {0.4 * r, r}) {
                const double us = frictionVelocity(float(u0), float(y), cfg.contact.bed);
                lo = std::min(lo, us * us / s / 4 * t);
                hi = std::max(hi, us * us / s / 4 * t);
            }
            EXPECT_GT(u0 - u, 0.85 * lo);
            EXPECT_LT(u0 - u, 1.15 * hi);
        }
}

// A roughness map (terrain.manning_raster) acts where it has values and leaves the scene's
// k_s elsewhere: two sheets slide on one flat bed, one over its rough half (k_s = 1 cm, fully
// rough at a/2r scale) and one over its half without values; each loses the momentum it loses
// on a bed that is rough, or smooth, everywhere.
TEST(Simulation, ARoughnessMapActsWhereItHasValues) {
    const double r = 0.0025, s = 2 * r, u0 = 1.0, t = 0.05, split = 0.2;
    const float ksRough = 0.01f;
    auto bed = [&](const char* kind) {
        SyntheticTerrain spec;
        spec.sizeX = 0.4;
        spec.sizeZ = 0.1;
        spec.spacing = 0.01;
        auto terrain = std::make_shared<Heightfield>(makeSyntheticTerrain(spec));
        if (std::string(kind) == "uniform")
            terrain->setBedRoughness(std::vector<float>(terrain->heights().size(), ksRough));
        if (std::string(kind) == "map") {
            std::vector<float> ks(std::size_t(terrain->cols()) * terrain->rows(), std::nanf(""));
            for (int row = 0; row < terrain->rows(); ++row)
                for (int col = 0; col < terrain->cols(); ++col)
                    if (col < 20) ks[std::size_t(row) * terrain->cols() + col] = ksRough;
            terrain->setBedRoughness(ks);
            EXPECT_NEAR(terrain->bedRoughnessCoverage(), 20.0 / 41.0, 1e-9);  // columns 0..19 of 41
            EXPECT_FLOAT_EQ(terrain->bedRoughnessMax(), ksRough);
        }
        return std::shared_ptr<const Heightfield>(terrain);
    };
    struct Loss { double left, right; std::vector<float> x; };
    auto run = [&](const char* kind, float ksScene) {
        Scene sc = sceneWithRadius(r);
        sc.fluid.method = "dfsph";
        const auto terrain = bed(kind);
        SimulationConfig cfg = resolveConfig(sc, terrain.get());
        cfg.contact.bed.roughness = ksScene;
        Simulation sim(cfg, terrain);
        for (double x0 : {0.05, 0.25}) {  // 16 x 4 x 4 particles each, four layers deep
            BlockSpec b;
            b.min[0] = x0;
            b.max[0] = x0 + 16 * s;
            b.min[2] = 0.04;
            b.max[2] = 0.04 + 4 * s;
            b.max[1] = 4 * s;
            b.velocity[0] = u0;
            EXPECT_EQ(sim.addBlock(b), 256u);
        }
        sim.advance(t);
        double u[2] = {0, 0};
        int count[2] = {0, 0};
        const Particles& p = sim.particles();
        for (std::size_t i = 0; i < p.size(); ++i) {
            const int side = p.x[i] < split ? 0 : 1;
            u[side] += p.vx[i];
            ++count[side];
        }
        EXPECT_EQ(count[0], 256);
        EXPECT_EQ(count[1], 256);
        return Loss{u0 - u[0] / count[0], u0 - u[1] / count[1], p.x};
    };
    const Loss rough = run("none", ksRough), smooth = run("none", 0.f), mixed = run("map", 0.f);
    EXPECT_GT(rough.left, 5 * smooth.left);  // the rough bed brakes several times harder
    EXPECT_GT(smooth.left, 0.0);
    // measured: 0.171 and 0.0088 m/s lost; the mixed bed within 0.3 % and 0.05 % of them
    EXPECT_NEAR(mixed.left, rough.left, 0.02 * rough.left);
    EXPECT_NEAR(mixed.right, smooth.right, 0.02 * smooth.right);
    // a map of k_s = 1 cm everywhere is the scene's k_s = 1 cm, to the bit
    EXPECT_EQ(run("uniform", 0.f).x, rough.x);
    // the lookup: the nearest node, clamped; a wrong map is refused
    auto uniform = std::make_shared<Heightfield>(*bed("none"));
    uniform->setBedRoughness(std::vector<float>(std::size_t(uniform->cols()) * uniform->rows(), ksRough));
    EXPECT_EQ(uniform->bedRoughnessAt(0.1f, 0.05f, 0.f), ksRough);
    EXPECT_EQ(uniform->bedRoughnessAt(std::nanf(""), 1e30f, 0.f), ksRough);  // clamped, never UB
    EXPECT_THROW(uniform->setBedRoughness(std::vector<float>(3, ksRough)), InputError);
    EXPECT_THROW(uniform->setBedRoughness(std::vector<float>(uniform->heights().size(), -1.f)), InputError);
}

// The sheet pressure (terrain.sheet_pressure, BedFriction::columnPressure) is what makes a sheet
// thinner than a particle behave as shallow water: a dam of one layer (h0 = 2r, the column depth
// of a sheet at rest spacing) on a flat, nearly frictionless bed collapses as Ritter's (1892) dam
// break, the water at the dam's site running at (2/3) sqrt(g h0). Without it the sheet's
// particles, all at its free surface, carry almost no pressure and the dam barely moves.
// Measured (dfsph): 0.649 m/s at the dam against Ritter's 0.660 (0.262 without). The front lags
// Ritter's 2 sqrt(g h0) t: 0.34 of its advance at 0.5 s, 0.48 at 1 s, 0.58 at 2 s, as the depth
// smoothed over 5 columns cannot give the dam's first, infinitely steep, push.
TEST(Simulation, ASheetThinnerThanAParticleCollapsesAsRittersDamBreak) {
    const auto terrain = flat(20.0, 0.5);
    const double r = 0.05, s = 2 * r, t = 0.5, g = 9.81;
    const double ritterFront = 2.0 * std::sqrt(g * s) * t, ritterDam = 2.0 / 3.0 * std::sqrt(g * s);
    double front[2] = {0, 0}, dam[2] = {0, 0};
    for (int on = 0; on < 2; ++on) {
        Scene sc = sceneWithRadius(r);
        sc.fluid.method = "dfsph";
        sc.terrain.bedFriction = "manning";
        sc.terrain.manningN = 1e-4;  // the column regime with a bed that barely brakes
        sc.terrain.sheetPressure = on ? "depth_averaged" : "none";
        const SimulationConfig cfg = resolveConfig(sc, terrain.get());
        Simulation sim(cfg, terrain);
        const std::size_t n = sim.addBlock(blockOverGround(*terrain, 5.0, 9.0, 8.0, 12.0, 7.0, 10.0, 0.0, s));
        ASSERT_EQ(n, 40u * 40u);  // one layer
        sim.advance(t);
        const Particles& p = sim.particles();
        ASSERT_EQ(p.size(), n);
        std::vector<float> xs;  // along the middle of the dam, away from its ends in z
        double u = 0;
        int atDam = 0;
        for (std::size_t i = 0; i < p.size(); ++i) {
            if (!(p.z[i] > 9.f && p.z[i] < 11.f)) continue;
            xs.push_back(p.x[i]);
            if (std::abs(p.x[i] - 9.f) < 1.5f * float(s)) {
                u += p.vx[i];
                ++atDam;
            }
        }
        ASSERT_GT(atDam, 10);
        std::sort(xs.begin(), xs.end());
        front[on] = double(xs[xs.size() - 1 - xs.size() / 100]) + r - 9.0;  // the leading 1 %
        dam[on] = u / atDam;
    }
    EXPECT_NEAR(dam[1], ritterDam, 0.1 * ritterDam);
    EXPECT_LT(dam[0], 0.5 * ritterDam);
    EXPECT_GT(front[1], 2.0 * front[0]);
    EXPECT_LT(front[1], ritterFront);
}
