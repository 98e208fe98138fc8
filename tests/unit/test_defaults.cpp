// Defaults that show the water: the default particle radius from the DEM cell and the sources'
// discharges (a tiny source gets a smaller radius, the particle budget binds, the bundled
// scenes keep theirs), the note for a source under one particle a frame, and a source's first
// particles in its first step with the volume balance kept.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/SyntheticTerrain.h"
#include "TestTerrains.h"
#include "gisfluid/io/DemReader.h"
#include "gisfluid/io/SceneJson.h"

using namespace gisfluid;

namespace {

/// A flat DEM of `spacing` m cells.
std::shared_ptr<const Heightfield> flat(double size, double spacing) { return test_terrains::flatTerrain(size, spacing); }

Scene withSource(double q, double seconds, double frameDt = 1.0 / 30.0) {
    Scene sc;
    SourceSpec s;
    s.x = 50;
    s.y = 50;
    s.discharge = q;
    sc.sources.push_back(s);
    sc.time.seconds = seconds;
    sc.time.frameDt = frameDt;
    return sc;
}

const std::string kData = std::string(GISFLUID_SOURCE_DIR) + "/data/";

std::shared_ptr<const Heightfield> readDem(const std::string& path, double extraNodata = NAN) {
    io::DemReadOptions opt;
    opt.quiet = true;
    opt.extraNodata = extraNodata;
    return std::make_shared<const Heightfield>(io::readDem(path, opt));
}

}  // namespace

TEST(DefaultRadius, WithoutSourcesItIsTheCellOverTwenty) {
    auto t = flat(100.0, 10.0);
    const Scene scene;  // a named default scene: GCC 12 warns on a temporary's strings here
    const RadiusChoice c = defaultParticleRadius(scene, t.get());
    EXPECT_FLOAT_EQ(c.radius, 0.5f);
    EXPECT_EQ(c.rule, "cell/20");
    EXPECT_TRUE(c.note.empty());
    EXPECT_EQ(resolveConfig(scene, t.get()).particleRadiusRule, "cell/20");
}

TEST(DefaultRadius, ATinySourceGetsARadiusThatShowsItAsAStream) {
    auto t = flat(900.0, 90.0);  // cell / 20 = 4.5 m, a 729 m^3 particle
    // 5 m^3/s at 30 frames a second: r_Q = (5 / (8 * 30))^(1/3) = 0.2752 m, 30 particles a second
    const RadiusChoice c = defaultParticleRadius(withSource(5.0, 10.0), t.get());
    EXPECT_EQ(c.rule, "smallest source");
    EXPECT_NEAR(c.radius, 0.999 * std::cbrt(5.0 / 240.0), 1e-6);
    EXPECT_LT(c.radius, 4.5f);
    EXPECT_NEAR(5.0 / std::pow(2.0 * c.radius, 3.0), 30.0 / std::pow(0.999, 3.0), 1e-3);  // particles a second
    EXPECT_NEAR(c.expectedParticles, 300.0 / std::pow(0.999, 3.0), 1e-2);                  // 50 m^3 over the run
    // at a frame of 0.25 s the rate is the 20 a second floor: r_Q = (5 / 160)^(1/3)
    EXPECT_NEAR(defaultParticleRadius(withSource(5.0, 10.0, 0.25), t.get()).radius, 0.999 * std::cbrt(5.0 / 160.0), 1e-6);
    // the smallest of several sources sets it; a hydrograph counts with its peak
    Scene two = withSource(50.0, 10.0);
    SourceSpec h;
    h.hydroTime = {0.0, 5.0, 10.0};
    h.hydroDischarge = {0.0, 2.0, 0.0};
    two.sources.push_back(h);
    const RadiusChoice c2 = defaultParticleRadius(two, t.get());
    EXPECT_NEAR(c2.radius, 0.999 * std::cbrt(2.0 / 240.0), 1e-6);
    EXPECT_NEAR(c2.expectedParticles, (50.0 * 10.0 + 10.0) / std::pow(2.0 * c2.radius, 3.0), 1e-3);
    // a set fluid.particle_radius wins
    Scene set = withSource(5.0, 10.0);
    set.fluid.particleRadius = 2.0;
    const SimulationConfig cfg = resolveConfig(set, t.get());
    EXPECT_FLOAT_EQ(cfg.particleRadius, 2.f);
    EXPECT_EQ(cfg.particleRadiusRule, "scene");
}

TEST(DefaultRadius, TheParticleBudgetBindsWithANote) {
    auto t = flat(900.0, 90.0);
    // 1000 m^3/s and 0.001 m^3/s for an hour: r_Q = (0.001 / 240)^(1/3) = 1.6 cm would make
    // 3.6e6 m^3 / (3.2 cm)^3 = 1.1e11 particles; the budget's r = (3.6e6 / (8 * 2e5))^(1/3) = 1.31 m
    Scene sc = withSource(1000.0, 3600.0);
    SourceSpec small;
    small.discharge = 0.001;
    sc.sources.push_back(small);
    const RadiusChoice c = defaultParticleRadius(sc, t.get());
    EXPECT_EQ(c.rule, "particle budget");
    const double volume = 1000.0 * 3600.0 + 0.001 * 3600.0;
    EXPECT_NEAR(c.radius, std::cbrt(volume / (8.0 * kDefaultParticleBudget)), 1e-4);
    EXPECT_NEAR(c.expectedParticles, kDefaultParticleBudget, 1.0);
    EXPECT_LT(c.radius, 4.5f);  // still below cell / 20
    EXPECT_NE(c.note.find("smallest source (0.001 m^3/s)"), std::string::npos) << c.note;
    EXPECT_NE(c.note.find("200000"), std::string::npos) << c.note;
    const SimulationConfig cfg = resolveConfig(sc, t.get());
    EXPECT_EQ(cfg.particleRadiusRule, "particle budget");
    ASSERT_EQ(cfg.notes.size(), 1u);
    // The budget never enlarges r past cell / 20: with 1e5 m^3/s beside the small source the
    // run costs 3.6e8 / 729 = 494k particles even at cell / 20, and keeps it.
    Scene big = withSource(1.0e5, 3600.0);
    big.sources.push_back(small);
    const RadiusChoice b = defaultParticleRadius(big, t.get());
    EXPECT_EQ(b.rule, "particle budget");
    EXPECT_FLOAT_EQ(b.radius, 4.5f);
}

TEST(DefaultRadius, StaysInTheSceneKeysRange) {
    auto t = flat(1.0, 0.01);  // cell / 20 = 0.5 mm
    const RadiusChoice c = defaultParticleRadius(withSource(1e-12, 1.0), t.get());
    EXPECT_FLOAT_EQ(c.radius, 1e-4f);
}

TEST(DefaultRadius, TheBundledScenesKeepTheirRadius) {
    // jacksboro_utm.json: 20000 m^3/s on 90 m cells, no radius: r_Q = (20000/160)^(1/3) = 5 m > 4.5
    const Scene j = io::loadScene(kData + "scenes/jacksboro_utm.json");
    auto tj = readDem(j.terrain.dem, j.terrain.nodata);
    const SimulationConfig cj = resolveConfig(j, tj.get());
    EXPECT_FLOAT_EQ(cj.particleRadius, 4.5f);
    EXPECT_EQ(cj.particleRadiusRule, "cell/20");
    const Scene w = io::loadScene(kData + "scenes/jacksboro_wgs84.json");
    auto tw = readDem(w.terrain.dem);
    EXPECT_EQ(resolveConfig(w, tw.get()).particleRadiusRule, "cell/20");
    EXPECT_FLOAT_EQ(resolveConfig(w, tw.get()).particleRadius, std::min(tw->dx(), tw->dz()) / 20.f);
    // volcano_crater.json: 100 m^3/s on 10 m cells: r_Q = 0.85 m > 0.5
    const Scene v = io::loadScene(kData + "scenes/volcano_crater.json");
    auto tv = readDem(v.terrain.dem);
    EXPECT_FLOAT_EQ(resolveConfig(v, tv.get()).particleRadius, 0.5f);
    // dam_break_box.json sets its own
    const Scene d = io::loadScene(kData + "scenes/dam_break_box.json");
    EXPECT_FLOAT_EQ(resolveConfig(d, nullptr).particleRadius, 0.01f);
    EXPECT_EQ(resolveConfig(d, nullptr).particleRadiusRule, "scene");
}

TEST(SourceNote, ASourceUnderOneParticleAFrameIsNotedWithTheRadiusThatShowsIt) {
    auto t = flat(900.0, 90.0);
    Scene sc;
    sc.fluid.particleRadius = 4.5;  // a 729 m^3 particle
    Simulation sim(resolveConfig(sc, t.get()), t);
    SourceSpec s;
    s.x = 500;
    s.y = 400;
    s.discharge = 5.0;
    s.label = "--source 500,400,5";
    sim.addSource(s);
    const std::vector<std::string> notes = sim.takeNotes();
    ASSERT_EQ(notes.size(), 1u);
    const std::string& n = notes[0];
    EXPECT_NE(n.find("--source 500,400,5 at (500, 400)"), std::string::npos) << n;
    EXPECT_NE(n.find("5 m^3/s"), std::string::npos) << n;
    EXPECT_NE(n.find("0.000229 particles a frame"), std::string::npos) << n;  // 5 / 30 / 729
    EXPECT_NE(n.find("one every 146 s"), std::string::npos) << n;
    EXPECT_NE(n.find("fluid.particle_radius 0.275"), std::string::npos) << n;
    // one at a discharge that shows (100 particles a second) says nothing; an unnamed one is "source i"
    sim.addSourceLocal(100.f, 100.f, 729.0 * 100.0);
    EXPECT_TRUE(sim.takeNotes().empty());
    sim.addSourceLocal(200.f, 200.f, 1.0);
    const std::vector<std::string> n2 = sim.takeNotes();
    ASSERT_EQ(n2.size(), 1u);
    EXPECT_EQ(n2[0].rfind("source 2 at (", 0), 0u) << n2[0];
}

TEST(FirstLayer, ASourceEmitsInItsFirstFrameAndKeepsTheVolumeBalance) {
    auto t = flat(200.0, 10.0);
    Scene sc;
    sc.fluid.particleRadius = 0.5;  // a 1 m^3 particle
    Simulation sim(resolveConfig(sc, t.get()), t);
    // 50 m^3/s: a nozzle of 5 x 5 at 2 m/s, a layer (25 m^3) every 0.5 s, which leaves particle
    // by particle; as whole layers, nothing left for the first 0.5 s (15 frames)
    sim.addSourceLocal(100.f, 100.f, 50.0, 0.0, 3.0);
    ASSERT_EQ(sim.sources()[0].nozzle, 5);
    sim.advance(1.0 / 30.0);
    EXPECT_GE(sim.particles().size(), 1u);  // 50 / 30 = 1.67 m^3 due: one particle
    EXPECT_LE(double(sim.particles().size()), 50.0 / 30.0 + 1e-9);
    for (int f = 1; f < 150; ++f) {
        sim.advance(1.0 / 30.0);
        const Emitter& e = sim.sources()[0];
        // never ahead of the schedule, never a particle behind it
        ASSERT_LE(e.emittedVolume, sim.counters().scheduledVolume + 1e-6) << "frame " << f;
        if (sim.time() < 3.0 - 1e-9) {
            ASSERT_GT(e.emittedVolume, sim.counters().scheduledVolume - 1.0 - 1e-6) << "frame " << f;
        }
    }
    const Emitter& e = sim.sources()[0];
    EXPECT_NEAR(sim.counters().scheduledVolume, 150.0, 1e-9);
    EXPECT_NEAR(e.emittedVolume, 150.0, 0.5 + 1e-6);  // to half a particle
    EXPECT_EQ(sim.counters().belowTerrain, 0u);
    // after a reset the first frame emits again
    sim.reset();
    sim.advance(1.0 / 30.0);
    EXPECT_GE(sim.particles().size(), 1u);
}
