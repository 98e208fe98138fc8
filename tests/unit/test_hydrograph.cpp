// Sources driven by a hydrograph CSV: the file is read strictly, and the emitted volume follows
// the integral of the piecewise-linear Q(t).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "gisfluid/core/Error.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/SyntheticTerrain.h"
#include "gisfluid/io/Hydrograph.h"
#include "gisfluid/io/SceneJson.h"

using namespace gisfluid;
namespace fs = std::filesystem;

namespace {
fs::path writeFile(const std::string& name, const std::string& text) {
    const fs::path d = fs::temp_directory_path() / ("gisfluid_hydro_" + std::to_string(::getpid()));
    fs::create_directories(d);
    std::ofstream(d / name) << text;
    return d / name;
}
std::string errorOf(const std::string& path) {
    std::vector<double> t, q;
    try {
        io::readHydrograph(path, t, q);
    } catch (const InputError& e) {
        return e.what();
    }
    return "";
}
}  // namespace

TEST(Hydrograph, ReadsRowsWithHeaderCommentsAndBlankLines) {
    const fs::path p = writeFile("ok.csv", "time_s,discharge_m3s\n# rising limb\n0,0\n\n10,5\r\n30,1\n");
    std::vector<double> t, q;
    io::readHydrograph(p.string(), t, q);
    EXPECT_EQ(t, (std::vector<double>{0, 10, 30}));
    EXPECT_EQ(q, (std::vector<double>{0, 5, 1}));
}

TEST(Hydrograph, BadRowsNameTheFileAndLine) {
    EXPECT_NE(errorOf(writeFile("a.csv", "0,1\n5,abc\n").string()).find("a.csv:2"), std::string::npos);
    EXPECT_NE(errorOf(writeFile("b.csv", "0,1\n5,2\n5,3\n").string()).find("b.csv:3"), std::string::npos);
    EXPECT_NE(errorOf(writeFile("c.csv", "0,1\n5,-2\n").string()).find("c.csv:2: discharge must be in [0, 10000000] m^3/s (got -2)"),
              std::string::npos);
    // past the bounds a constant discharge and a source's start have (tests/fuzz/fuzz_hydrograph.cpp:
    // a row of 1e303 m^3/s overflowed the emission's particle count)
    EXPECT_NE(errorOf(writeFile("f.csv", "0,100\n0.5,1.01e302\n").string()).find("f.csv:2: discharge must be in [0, 10000000] m^3/s (got 1.01e+302)"),
              std::string::npos);
    EXPECT_NE(errorOf(writeFile("g.csv", "-1,0\n5,2\n").string()).find("g.csv:1: time must be in [0, 1e+12] s (got -1)"),
              std::string::npos);
    EXPECT_NE(errorOf(writeFile("h.csv", "0,0\n2e12,2\n").string()).find("h.csv:2: time must be in [0, 1e+12] s (got 2e+12)"),
              std::string::npos);
    std::vector<double> t, q;  // the bound itself is taken
    EXPECT_NO_THROW(io::readHydrograph(writeFile("i.csv", "0,0\n1e12,1e7\n").string(), t, q));
    EXPECT_NE(errorOf(writeFile("d.csv", "0,1\n").string()).find("two rows"), std::string::npos);
    EXPECT_NE(errorOf(writeFile("e.csv", "0,1,2\n3,4\n").string()).find("e.csv:1"), std::string::npos);
    EXPECT_NE(errorOf("/no/such/hydro.csv").find("/no/such/hydro.csv"), std::string::npos);
}

TEST(Hydrograph, ScheduledVolumeIsTheExactIntegralOfTheLinearRows) {
    Emitter e;
    e.hydroTime = {0, 10, 30};
    e.hydroDischarge = {0, 5, 1};
    EXPECT_NEAR(e.scheduledVolume(0, 30), 0.5 * 5 * 10 + 0.5 * (5 + 1) * 20, 1e-12);  // 85 m^3
    EXPECT_NEAR(e.scheduledVolume(0, 5), 0.5 * 2.5 * 5, 1e-12);
    EXPECT_NEAR(e.scheduledVolume(30, 100), 0.0, 1e-12);  // 0 after the last row
    double sum = 0;  // additive over sub-intervals, as the steps use it
    for (int k = 0; k < 300; ++k) sum += e.scheduledVolume(k * 0.1, (k + 1) * 0.1);
    EXPECT_NEAR(sum, 85.0, 1e-9);
}

TEST(Hydrograph, ASceneSourceFollowsItsHydrographAndEmitsItsVolume) {
    const fs::path csv = writeFile("flood.csv", "time_s,discharge_m3s\n0,0\n1,0.2\n2,0\n");
    const fs::path scene = writeFile("scene.json", R"({"terrain":{"synthetic":{"type":"flat","size_x":20,"size_z":20}},
        "fluid":{"particle_radius":0.1},"sources":[{"x":10,"y":10,"hydrograph":"flood.csv"}]})");
    const Scene sc = io::loadScene(scene.string());
    ASSERT_EQ(sc.sources.size(), 1u);
    EXPECT_EQ(sc.sources[0].hydroTime.size(), 3u);
    auto terrain = std::make_shared<const Heightfield>(makeSyntheticTerrain(sc.terrain.syntheticSpec));
    Simulation sim(resolveConfig(sc, terrain.get()), terrain);
    sim.addSource(sc.sources[0]);
    EXPECT_DOUBLE_EQ(sim.sources()[0].discharge, 0.2);  // the nozzle is sized for the peak
    for (int f = 0; f < 90; ++f) sim.advance(1.0 / 30.0);
    const Emitter& e = sim.sources()[0];
    const double layer = double(e.nozzle) * e.nozzle * std::pow(0.2, 3.0);
    EXPECT_NEAR(sim.counters().scheduledVolume, 0.2, 1e-9);  // the triangle's area
    // after the hydrograph's last row the rest leaves too: within half a particle of its area
    EXPECT_NEAR(e.emittedVolume, 0.2, 0.5 * std::pow(0.2, 3.0) + 1e-9);
    EXPECT_GT(layer, std::pow(0.2, 3.0));  // a layer of several particles: the rest is a part of one
}

TEST(Hydrograph, ASceneWithBothDischargeAndHydrographOrABadFileIsRefusedNamingTheKey) {
    writeFile("h.csv", "0,1\n1,1\n");
    const fs::path both = writeFile("both.json", R"({"terrain":{"synthetic":{"type":"flat"}},
        "sources":[{"x":1,"y":1,"discharge":2,"hydrograph":"h.csv"}]})");
    try {
        io::loadScene(both.string());
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("sources[0]"), std::string::npos) << e.what();
    }
    const fs::path missing = writeFile("missing.json", R"({"terrain":{"synthetic":{"type":"flat"}},
        "sources":[{"x":1,"y":1,"hydrograph":"gone.csv"}]})");
    try {
        io::loadScene(missing.string());
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("sources[0].hydrograph"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("gone.csv"), std::string::npos) << e.what();
    }
}
