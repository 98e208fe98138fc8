// Output files are whole or absent; the --stats summary carries every contract key.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "gisfluid/core/Error.h"
#include "gisfluid/core/SyntheticTerrain.h"
#include "gisfluid/io/OutputFile.h"
#include "gisfluid/io/StatsJson.h"

using namespace gisfluid;
namespace fs = std::filesystem;

namespace {
fs::path tempDir(const std::string& name) {
    fs::path d = fs::temp_directory_path() / ("gisfluid_test_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}
std::string slurp(const fs::path& p) {
    std::ifstream f(p);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
}
}  // namespace

TEST(OutputFile, WritesTheWholeTextAndLeavesNoPartialFile) {
    const fs::path d = tempDir("atomic");
    const std::string text(100000, 'x');
    io::writeFileAtomically((d / "a.json").string(), text);
    EXPECT_EQ(slurp(d / "a.json"), text);
    EXPECT_FALSE(fs::exists(d / "a.json.partial"));
    io::writeFileAtomically((d / "a.json").string(), "short");  // replaces, never appends
    EXPECT_EQ(slurp(d / "a.json"), "short");
    fs::remove_all(d);
}

TEST(OutputFile, AMissingFolderIsAnInputErrorNamingThePathAndLeavesNothing) {
    const fs::path d = tempDir("missing");
    const std::string path = (d / "no" / "such" / "stats.json").string();
    try {
        io::writeFileAtomically(path, "{}");
        FAIL() << "no error";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
    EXPECT_TRUE(fs::is_empty(d));
    fs::remove_all(d);
}

TEST(StatsJson, HoldsEveryContractKeyWithTheSimulationsValues) {
    SyntheticTerrain st;
    st.sizeX = st.sizeZ = 20.0;
    auto terrain = std::make_shared<const Heightfield>(makeSyntheticTerrain(st));
    Scene sc;
    sc.fluid.particleRadius = 0.1;
    Simulation sim(resolveConfig(sc, terrain.get()), terrain);
    sim.addSourceLocal(10.f, 10.f, 0.05);
    for (int f = 0; f < 20; ++f) sim.advance(1.0 / 30.0);
    io::RunInfo info;
    info.frames = 20;
    info.wallSeconds = 0.5;
    const nlohmann::json j = io::runStats(sim, info);
    for (const char* k : {"particles", "emitted", "removed_outside", "guard_corrections", "below_terrain",
                          "nan_particles", "max_density_ratio", "steps", "sim_time_s", "wall_s", "stage_ms"})
        EXPECT_TRUE(j.contains(k)) << k;
    for (const char* k : {"neighbors", "density", "pressure", "forces", "terrain", "integrate", "surface", "render"})
        EXPECT_TRUE(j["stage_ms"].contains(k)) << k;
    EXPECT_EQ(j["particles"].get<std::size_t>(), sim.particles().size());
    EXPECT_GT(j["particles"].get<std::size_t>(), 0u);
    EXPECT_EQ(j["emitted"].get<std::uint64_t>(), sim.counters().emitted);
    EXPECT_EQ(j["steps"].get<std::uint64_t>(), sim.counters().steps);
    EXPECT_NEAR(j["sim_time_s"].get<double>(), 20.0 / 30.0, 1e-9);
    EXPECT_DOUBLE_EQ(j["wall_s"].get<double>(), 0.5);
    EXPECT_EQ(j["below_terrain"].get<std::uint64_t>(), 0u);
    // nothing built a surface or rendered: those stages are 0
    EXPECT_EQ(j["stage_ms"]["surface"].get<double>(), 0.0);
    EXPECT_EQ(j["stage_ms"]["render"].get<double>(), 0.0);
    EXPECT_GT(j["stage_ms"]["density"].get<double>(), 0.0);
    // step limits add up to the steps
    std::uint64_t limited = 0;
    for (auto& [k, v] : j["step_limits"].items()) limited += v.get<std::uint64_t>();
    EXPECT_EQ(limited, sim.counters().steps);
}

