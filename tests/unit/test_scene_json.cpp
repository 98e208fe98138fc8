// Tests of gisfluid::io scene files (SceneJson.h) and the synthetic terrains (SyntheticTerrain.h):
// a full scene into its fields, defaults, each class of error message, --set overrides, DEM
// path resolution and the analytic terrain shapes.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <unistd.h>

#include "gisfluid/core/Error.h"
#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/Scene.h"
#include "gisfluid/core/SyntheticTerrain.h"
#include "gisfluid/io/SceneJson.h"

namespace fs = std::filesystem;
using gisfluid::InputError;
using gisfluid::Scene;
using nlohmann::json;
namespace gio = gisfluid::io;

namespace {

const double kPi = 3.14159265358979323846;

/// The message of the InputError `fn` throws ("" when it throws none); any other exception fails.
std::string errorOf(const std::function<void()>& fn) {
    try {
        fn();
    } catch (const InputError& e) {
        return e.what();
    } catch (const std::exception& e) {
        ADD_FAILURE() << "not an InputError: " << e.what();
        return "<other exception>";
    }
    return "";
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

#define EXPECT_ERROR_HAS(message, part)                                                     \
    do {                                                                                    \
        const std::string msg_ = (message);                                                 \
        EXPECT_FALSE(msg_.empty()) << "no InputError thrown";                               \
        EXPECT_TRUE(contains(msg_, part)) << "message: " << msg_ << "\nexpected: " << part; \
        EXPECT_EQ(msg_.find('\n'), std::string::npos) << "not one line: " << msg_;         \
    } while (0)

class SceneJsonTest : public ::testing::Test {
protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        m_dir = fs::temp_directory_path() /
                ("gisfluid_scene_json_" + std::to_string(::getpid()) + "_" + info->name());
        fs::remove_all(m_dir);
        fs::create_directories(m_dir);
    }
    void TearDown() override {
        std::error_code ec;
        fs::remove_all(m_dir, ec);
    }
    /// Writes `text` to dir/name and returns its path.
    std::string write(const std::string& name, const std::string& text) {
        const fs::path p = m_dir / name;
        fs::create_directories(p.parent_path());
        std::ofstream(p, std::ios::binary) << text;
        return p.string();
    }
    std::string write(const std::string& name, const json& doc) { return write(name, doc.dump(2)); }
    /// The message for a scene document (written to a file and loaded), with overrides.
    std::string errorForScene(const json& doc, const std::vector<std::string>& overrides = {}) {
        const std::string path = write("scene.json", doc);
        return errorOf([&] { gio::loadScene(path, overrides); });
    }
    static json minimal() { return {{"terrain", {{"synthetic", {{"type", "flat"}}}}}}; }

    fs::path m_dir;
};

const char* kFullScene = R"({
  "$schema": "https://example.org/gisfluid-scene.json",
  "comment": "every key set",
  "description": "full scene",
  "terrain": {
    "dem": "/abs/dem.tif",
    "band": 2,
    "cell_size_if_no_georef": 5,
    "vertical_scale": 3,
    "k_stiff": 4000,
    "k_damp": 60,
    "contact": "paper",
    "bed_friction": "log_law",
    "manning_n": 0.03,
    "manning_raster": "landcover/manning.tif"
  },
  "fluid": {"method": "paper", "particle_radius": 0.25, "rest_density": 998,
            "stiffness": 1e6, "sound_speed": 40, "viscosity": 0.01, "molecular_viscosity": 1.3e-6,
            "gravity": 9.8},
  "neighbors": {"method": "paper", "reorder_every": 0},
  "emission": {"default_discharge": 3.5, "speed": 4},
  "sources": [
    {"x": 551000.5, "y": 3961000.25, "discharge": 12, "start": 1, "end": 9},
    {"x": -97.5, "y": 33.25}
  ],
  "blocks": [
    {"min": [0, 1, 2], "max": [3, 4, 5], "velocity": [1, 0, -1]},
    {"min": [10, 10, 10], "max": [11, 12, 13]}
  ],
  "box": {"min": [-1, -2, -3], "max": [7, 8, 9]},
  "time": {"max_dt": 0.002, "cfl": 0.3, "frame_dt": 0.05, "frames": 120, "seconds": 6},
  "render": {"surface": "particles", "iso": 0.6, "cell_size": 0.2, "terrain_colour": "roughness", "water_colour": "speed",
             "footprint": "max_depth", "depth_max": 12.5}
})";

// ---- valid scenes --------------------------------------------------------------------------------

TEST_F(SceneJsonTest, FullSceneFillsEveryField) {
    const std::string path = write("full.json", std::string(kFullScene));
    const Scene s = gio::loadScene(path);
    EXPECT_EQ(s.path, path);
    EXPECT_EQ(s.description, "full scene");
    EXPECT_EQ(s.terrain.dem, "/abs/dem.tif");  // absolute: kept
    EXPECT_FALSE(s.terrain.synthetic);
    EXPECT_EQ(s.terrain.band, 2);
    EXPECT_DOUBLE_EQ(s.terrain.cellSizeIfNoGeoref, 5);
    EXPECT_DOUBLE_EQ(s.terrain.verticalScale, 3);
    EXPECT_DOUBLE_EQ(s.terrain.kStiff, 4000);
    EXPECT_DOUBLE_EQ(s.terrain.kDamp, 60);
    EXPECT_EQ(s.terrain.contact, "paper");
    EXPECT_EQ(s.terrain.bedFriction, "log_law");
    EXPECT_DOUBLE_EQ(s.terrain.manningN, 0.03);
    // relative: against the scene file's folder, as terrain.dem
    EXPECT_EQ(s.terrain.manningRaster, (fs::path(path).parent_path() / "landcover/manning.tif").string());
    EXPECT_DOUBLE_EQ(s.fluid.molecularViscosity, 1.3e-6);
    EXPECT_EQ(s.fluid.method, "paper");
    EXPECT_DOUBLE_EQ(s.fluid.particleRadius, 0.25);
    EXPECT_DOUBLE_EQ(s.fluid.restDensity, 998);
    EXPECT_DOUBLE_EQ(s.fluid.stiffness, 1e6);
    EXPECT_DOUBLE_EQ(s.fluid.soundSpeed, 40);
    EXPECT_DOUBLE_EQ(s.fluid.viscosity, 0.01);
    EXPECT_DOUBLE_EQ(s.fluid.gravity, 9.8);
    EXPECT_EQ(s.neighbors.method, "paper");
    EXPECT_EQ(s.neighbors.reorderEvery, 0);
    EXPECT_DOUBLE_EQ(s.emission.defaultDischarge, 3.5);
    EXPECT_DOUBLE_EQ(s.emission.speed, 4);
    ASSERT_EQ(s.sources.size(), 2u);
    EXPECT_DOUBLE_EQ(s.sources[0].x, 551000.5);
    EXPECT_DOUBLE_EQ(s.sources[0].y, 3961000.25);
    EXPECT_DOUBLE_EQ(s.sources[0].discharge, 12);
    EXPECT_DOUBLE_EQ(s.sources[0].start, 1);
    EXPECT_DOUBLE_EQ(s.sources[0].end, 9);
    EXPECT_DOUBLE_EQ(s.sources[1].x, -97.5);
    EXPECT_DOUBLE_EQ(s.sources[1].y, 33.25);
    EXPECT_LT(s.sources[1].discharge, 0);  // -> emission.default_discharge
    EXPECT_DOUBLE_EQ(s.sources[1].start, 0);
    EXPECT_TRUE(std::isinf(s.sources[1].end));
    ASSERT_EQ(s.blocks.size(), 2u);
    for (int i = 0; i < 3; ++i) {
        EXPECT_DOUBLE_EQ(s.blocks[0].min[i], i);
        EXPECT_DOUBLE_EQ(s.blocks[0].max[i], 3 + i);
        EXPECT_DOUBLE_EQ(s.blocks[1].velocity[i], 0);
        EXPECT_DOUBLE_EQ(s.box.min[i], -1 - i);
        EXPECT_DOUBLE_EQ(s.box.max[i], 7 + i);
    }
    EXPECT_DOUBLE_EQ(s.blocks[0].velocity[0], 1);
    EXPECT_DOUBLE_EQ(s.blocks[0].velocity[2], -1);
    EXPECT_DOUBLE_EQ(s.blocks[1].max[2], 13);
    EXPECT_TRUE(s.box.enabled);
    EXPECT_DOUBLE_EQ(s.time.maxDt, 0.002);
    EXPECT_DOUBLE_EQ(s.time.cfl, 0.3);
    EXPECT_DOUBLE_EQ(s.time.frameDt, 0.05);
    EXPECT_EQ(s.time.frames, 120);
    EXPECT_DOUBLE_EQ(s.time.seconds, 6);
    EXPECT_EQ(s.render.surface, "particles");
    EXPECT_DOUBLE_EQ(s.render.iso, 0.6);
    EXPECT_DOUBLE_EQ(s.render.cellSize, 0.2);
    EXPECT_EQ(s.render.terrainColour, "roughness");
    EXPECT_EQ(s.render.waterColour, "speed");
    EXPECT_EQ(s.render.footprint, "max_depth");
    EXPECT_DOUBLE_EQ(s.render.depthMax, 12.5);
}

TEST_F(SceneJsonTest, AbsentKeysKeepTheDefaults) {
    const Scene s = gio::sceneFromJson(minimal(), "mem.json");
    const Scene d;  // Scene.h defaults
    EXPECT_EQ(s.path, "mem.json");
    EXPECT_TRUE(s.terrain.synthetic);
    EXPECT_EQ(s.terrain.syntheticSpec.type, "flat");
    EXPECT_DOUBLE_EQ(s.terrain.syntheticSpec.sizeX, d.terrain.syntheticSpec.sizeX);
    EXPECT_DOUBLE_EQ(s.terrain.syntheticSpec.spacing, d.terrain.syntheticSpec.spacing);
    EXPECT_DOUBLE_EQ(s.terrain.syntheticSpec.depth, d.terrain.syntheticSpec.depth);
    EXPECT_EQ(s.terrain.dem, "");
    EXPECT_EQ(s.terrain.band, d.terrain.band);
    EXPECT_DOUBLE_EQ(s.terrain.verticalScale, d.terrain.verticalScale);
    EXPECT_DOUBLE_EQ(s.terrain.kStiff, d.terrain.kStiff);
    EXPECT_DOUBLE_EQ(s.terrain.kDamp, d.terrain.kDamp);
    EXPECT_EQ(s.terrain.contact, d.terrain.contact);
    EXPECT_EQ(s.terrain.bedFriction, d.terrain.bedFriction);
    EXPECT_DOUBLE_EQ(s.terrain.manningN, d.terrain.manningN);
    EXPECT_DOUBLE_EQ(s.fluid.molecularViscosity, d.fluid.molecularViscosity);
    EXPECT_EQ(s.fluid.method, d.fluid.method);
    EXPECT_DOUBLE_EQ(s.fluid.particleRadius, d.fluid.particleRadius);
    EXPECT_DOUBLE_EQ(s.fluid.restDensity, d.fluid.restDensity);
    EXPECT_DOUBLE_EQ(s.fluid.stiffness, d.fluid.stiffness);
    EXPECT_DOUBLE_EQ(s.fluid.soundSpeed, d.fluid.soundSpeed);
    EXPECT_DOUBLE_EQ(s.fluid.viscosity, d.fluid.viscosity);
    EXPECT_DOUBLE_EQ(s.fluid.gravity, d.fluid.gravity);
    EXPECT_EQ(s.neighbors.method, d.neighbors.method);
    EXPECT_EQ(s.neighbors.reorderEvery, d.neighbors.reorderEvery);
    EXPECT_DOUBLE_EQ(s.emission.defaultDischarge, d.emission.defaultDischarge);
    EXPECT_DOUBLE_EQ(s.emission.speed, d.emission.speed);
    EXPECT_TRUE(s.sources.empty());
    EXPECT_TRUE(s.blocks.empty());
    EXPECT_FALSE(s.box.enabled);
    EXPECT_DOUBLE_EQ(s.time.maxDt, d.time.maxDt);
    EXPECT_DOUBLE_EQ(s.time.cfl, d.time.cfl);
    EXPECT_DOUBLE_EQ(s.time.frameDt, d.time.frameDt);
    EXPECT_EQ(s.time.frames, d.time.frames);
    EXPECT_DOUBLE_EQ(s.time.seconds, d.time.seconds);
    EXPECT_EQ(s.render.surface, d.render.surface);
    EXPECT_EQ(s.render.terrainColour, "elevation");
    EXPECT_EQ(s.render.waterColour, "depth");
    EXPECT_EQ(s.render.footprint, "none");
    EXPECT_LE(s.render.depthMax, 0.0);  // auto
    EXPECT_DOUBLE_EQ(s.render.iso, d.render.iso);
    EXPECT_DOUBLE_EQ(s.render.cellSize, d.render.cellSize);
}

TEST_F(SceneJsonTest, BoxOnlySceneIsAValidationTank) {
    const json doc = {{"box", {{"min", {0, 0, 0}}, {"max", {4, 3, 1}}}},
                      {"blocks", {{{"min", {0, 0, 0}}, {"max", {1, 2, 1}}}}}};
    const Scene s = gio::sceneFromJson(doc, "tank.json");
    EXPECT_TRUE(s.box.enabled);
    EXPECT_FALSE(s.terrain.synthetic);
    EXPECT_EQ(s.terrain.dem, "");
    EXPECT_DOUBLE_EQ(s.box.max[0], 4);
    ASSERT_EQ(s.blocks.size(), 1u);
    EXPECT_DOUBLE_EQ(renderIso(s), 0.5);  // a box's splashes keep rho_0 / 2
}

// render.iso's default: a quarter of rho_0 over a terrain (a sheet running down a slope drawn
// as one stream, not drops), a half in a box; the scene's own value wins.
TEST_F(SceneJsonTest, TheIsoLevelIsAQuarterOverATerrainAndAHalfInABox) {
    Scene dem;
    dem.terrain.dem = "volcano.asc";
    EXPECT_DOUBLE_EQ(renderIso(dem), 0.25);
    Scene synthetic;
    synthetic.terrain.synthetic = true;
    EXPECT_DOUBLE_EQ(renderIso(synthetic), 0.25);
    EXPECT_DOUBLE_EQ(renderIso(Scene{}), 0.5);
    const Scene given = gio::sceneFromJson({{"terrain", {{"dem", "v.asc"}}}, {"render", {{"iso", 0.6}}}}, "v.json");
    EXPECT_DOUBLE_EQ(renderIso(given), 0.6);
}

TEST_F(SceneJsonTest, CommentsInTheFileAreAllowed) {
    const std::string path = write("c.json", std::string(R"({
  // a line comment
  "terrain": {"synthetic": {"type": "slope", "slope_deg": 30}}, /* block */
  "fluid": {"method": "wcsph"}
})"));
    const Scene s = gio::loadScene(path);
    EXPECT_EQ(s.terrain.syntheticSpec.type, "slope");
    EXPECT_DOUBLE_EQ(s.terrain.syntheticSpec.slopeDeg, 30);
}

// ---- errors --------------------------------------------------------------------------------------

TEST_F(SceneJsonTest, GaugesAreReadWithTheirNamesAndABadOneIsNamedByItsPath) {
    json doc = minimal();
    doc["gauges"] = {{{"x", 745834.5}, {"y", 4051181.25}, {"name", "release"}}, {{"x", -1}, {"y", 2}}};
    const Scene s = gio::loadScene(write("g.json", doc));
    ASSERT_EQ(s.gauges.size(), 2u);
    EXPECT_DOUBLE_EQ(s.gauges[0].x, 745834.5);
    EXPECT_DOUBLE_EQ(s.gauges[0].y, 4051181.25);
    EXPECT_EQ(s.gauges[0].name, "release");
    EXPECT_EQ(s.gauges[1].name, "");
    doc["gauges"] = {{{"x", 1}}};
    EXPECT_ERROR_HAS(errorForScene(doc), "gauges[0]: missing required key 'y'");
    doc["gauges"] = {{{"x", 1}, {"y", "north"}}};
    EXPECT_ERROR_HAS(errorForScene(doc), "gauges[0].y");
    doc["gauges"] = {{{"x", 1}, {"y", 2}, {"nmae", "a"}}};
    EXPECT_ERROR_HAS(errorForScene(doc), "unknown key 'gauges[0].nmae' (did you mean 'gauges[0].name'?)");
    doc["gauges"] = {{"x", 1}};
    EXPECT_ERROR_HAS(errorForScene(doc), "gauges");
}

TEST_F(SceneJsonTest, UnknownKeySuggestsTheNearestKey) {
    json doc = minimal();
    doc["fluid"] = {{"stifness", 1e6}};
    const std::string path = write("x.json", doc);
    const std::string msg = errorOf([&] { gio::loadScene(path); });
    EXPECT_ERROR_HAS(msg, path + ": unknown key 'fluid.stifness' (did you mean 'fluid.stiffness'?)");

    doc = minimal();
    doc["sources"] = {{{"x", 1}, {"y", 2}, {"dischrge", 3}}};
    EXPECT_ERROR_HAS(errorForScene(doc), "unknown key 'sources[0].dischrge' (did you mean 'sources[0].discharge'?)");

    doc = minimal();
    doc["particle_radius"] = 0.5;  // in the wrong object
    EXPECT_ERROR_HAS(errorForScene(doc), "unknown key 'particle_radius' (did you mean 'fluid.particle_radius'?)");

    doc = minimal();
    doc["render"] = {{"zzzzzzzz", 1}};  // nothing close: the known keys are listed
    EXPECT_ERROR_HAS(errorForScene(doc), "unknown key 'render.zzzzzzzz' (known keys in 'render': surface, iso, cell_size, terrain_colour, water_colour, surface_kernel, footprint, depth_max)");
}

TEST_F(SceneJsonTest, WrongTypeNamesTheKeyPathAndTheValue) {
    json doc = minimal();
    doc["sources"] = {{{"x", 1}, {"y", 2}}, {{"x", "abc"}, {"y", 2}}};
    const std::string path = write("x.json", doc);
    EXPECT_ERROR_HAS(errorOf([&] { gio::loadScene(path); }),
                     path + ": sources[1].x: expected a number (got \"abc\")");

    doc = minimal();
    doc["fluid"] = 3;
    EXPECT_ERROR_HAS(errorForScene(doc), "fluid: expected an object (got 3)");
    doc = minimal();
    doc["fluid"] = {{"method", 7}};
    EXPECT_ERROR_HAS(errorForScene(doc), "fluid.method: expected a string (got 7)");
    doc = minimal();
    doc["fluid"] = {{"method", "lbm"}};
    EXPECT_ERROR_HAS(errorForScene(doc), "fluid.method: unknown method 'lbm' (expected one of: paper, wcsph, dfsph)");
    doc["fluid"] = {{"method", "papr"}};
    EXPECT_ERROR_HAS(errorForScene(doc), "fluid.method: unknown method 'papr' (did you mean 'paper'? expected one of: paper, wcsph, dfsph)");
    doc = minimal();
    doc["sources"] = {{"x", 1}};
    EXPECT_ERROR_HAS(errorForScene(doc), "sources: expected an array (got {\"x\":1})");
    doc = minimal();
    doc["time"] = {{"frames", true}};
    EXPECT_ERROR_HAS(errorForScene(doc), "time.frames: expected an integer (got true)");
    doc = minimal();
    doc["blocks"] = {{{"min", {0, 0}}, {"max", {1, 1, 1}}}};
    EXPECT_ERROR_HAS(errorForScene(doc), "blocks[0].min: expected an array of 3 numbers");
    // corners and speeds past float's range (the scene fuzzer's finding: a block corner of 1e76
    // became inf in float, then an undefined conversion to a particle count)
    doc = minimal();
    doc["blocks"] = {{{"min", {18, 8, 20}}, {"max", {30, 1e76, 30}}}};
    EXPECT_ERROR_HAS(errorForScene(doc), "blocks[0].max[1]: must be in [-100000000, 100000000] (got 1e+76)");
    doc = minimal();
    doc["box"] = {{"min", {-1e9, 0, 0}}, {"max", {1, 1, 1}}};
    EXPECT_ERROR_HAS(errorForScene(doc), "box.min[0]: must be in [-100000000, 100000000] (got -1000000000)");
    doc = minimal();
    doc["blocks"] = {{{"min", {0, 0, 0}}, {"max", {1, 1, 1}}, {"velocity", {0, -1e300, 0}}}};
    EXPECT_ERROR_HAS(errorForScene(doc), "blocks[0].velocity[1]: must be in [-10000, 10000] (got -1e+300)");
    doc = minimal();
    doc["blocks"] = {{{"min", {0, 0, 0}}, {"max", {1e8, 1, 1}}, {"velocity", {1e4, 0, -1e4}}}};
    EXPECT_NO_THROW(gio::sceneFromJson(doc, "s.json"));  // the bounds themselves are taken
    doc = minimal();
    doc["sources"] = {{{"x", 1}}};
    EXPECT_ERROR_HAS(errorForScene(doc), "sources[0]: missing required key 'y'");
    doc = minimal();
    doc["description"] = {1, 2};
    EXPECT_ERROR_HAS(errorForScene(doc), "description: expected a string (got [1,2])");
    EXPECT_ERROR_HAS(errorOf([] { gio::sceneFromJson(json::array(), "a.json"); }),
                     "a.json: expected a JSON object at the top level (got [])");
}

TEST_F(SceneJsonTest, OutOfRangeValuesAreRejected) {
    struct Case {
        const char* set;       // an override on a minimal valid scene
        const char* expected;  // part of the message
    };
    const Case cases[] = {
        {"fluid.particle_radius=-1", "fluid.particle_radius: must be in [0.0001, 1000] (got -1)"},
        {"fluid.particle_radius=5000", "fluid.particle_radius: must be in [0.0001, 1000] (got 5000)"},
        {"fluid.rest_density=0", "fluid.rest_density: must be in [1, 100000] (got 0)"},
        {"fluid.stiffness=-1", "fluid.stiffness: must be in (0, 1e+12] (got -1)"},
        {"fluid.sound_speed=1e5", "fluid.sound_speed: must be in (0, 10000]"},
        {"fluid.viscosity=-0.1", "fluid.viscosity: must be in [0, 1000000] (got -0.1)"},
        {"fluid.gravity=2000", "fluid.gravity: must be in [0, 1000] (got 2000)"},
        {"time.cfl=0", "time.cfl: must be in (0, 1] (got 0)"},
        {"time.cfl=1.5", "time.cfl: must be in (0, 1] (got 1.5)"},
        {"time.max_dt=0", "time.max_dt: must be in (0, 3600]"},
        {"time.frame_dt=61", "time.frame_dt: must be in (0, 60]"},
        {"time.frames=2.5", "time.frames: must be an integer (got 2.5)"},
        {"time.frames=-1", "time.frames: must be in [0, 10000000] (got -1)"},
        {"time.frames=1e8", "time.frames: must be in [0, 10000000]"},
        {"time.seconds=0", "time.seconds: must be in (0, 1e+12]"},
        {"render.iso=10", "render.iso: must be in (0, 10) (got 10)"},
        {"render.cell_size=-2", "render.cell_size: must be in (0, 1000]"},
        {"render.surface=wireframe", "render.surface: unknown surface 'wireframe' (expected one of: mesh, particles, none)"},
        {"render.terrain_colour=plaid", "render.terrain_colour: unknown terrain colour 'plaid' (expected one of: elevation, roughness, imagery)"},
        {"render.water_colour=rainbow", "render.water_colour: unknown water colour 'rainbow' (expected one of: depth, speed)"},
        {"render.surface_kernel=gaussian", "render.surface_kernel: unknown surface kernel 'gaussian' (expected one of: anisotropic, isotropic)"},
        {"render.footprint=yes", "render.footprint: unknown footprint 'yes' (expected one of: none, max_depth)"},
        {"render.footprint=true", "render.footprint: expected a string (got true)"},
        {"render.depth_max=0", "render.depth_max: must be in (0, 100000] (got 0)"},
        {"render.depth_max=-3", "render.depth_max: must be in (0, 100000] (got -3)"},
        {"render.depth_max=1e300", "render.depth_max: must be in (0, 100000]"},
        {"render.depth_max=auto", "render.depth_max: expected a number"},
        {"terrain.k_stiff=0", "terrain.k_stiff: must be in (0, 1e+12]"},
        {"terrain.k_damp=-1", "terrain.k_damp: must be in [0, 1000000000]"},
        {"terrain.vertical_scale=0", "terrain.vertical_scale: must be in (0, 100]"},
        {"terrain.band=0", "terrain.band: must be >= 1 (got 0)"},
        {"terrain.cell_size_if_no_georef=0", "terrain.cell_size_if_no_georef: must be in (0, 1000000]"},
        {"terrain.contact=soft", "terrain.contact: unknown contact model 'soft'"},
        {"terrain.bed_friction=chezy", "terrain.bed_friction: unknown bed friction 'chezy' (expected one of: log_law, manning, none)"},
        {"terrain.manning_n=-0.01", "terrain.manning_n: must be in [0, 0.05] (got -0.01)"},
        {"terrain.manning_n=0.1", "terrain.manning_n: must be in [0, 0.05] (got 0.1)"},
        {"terrain.manning_raster=n.tif", "terrain.manning_raster: a roughness raster lies on a DEM: it needs terrain.dem"},
        {"fluid.molecular_viscosity=0", "fluid.molecular_viscosity: must be in (0, 1000000] (got 0)"},
        {"neighbors.reorder_every=-3", "neighbors.reorder_every: must be >= 0 (got -3)"},
        {"neighbors.method=octree", "neighbors.method: unknown method 'octree'"},
        {"emission.speed=0", "emission.speed: must be in (0, 10000]"},
        {"emission.default_discharge=-5", "emission.default_discharge: must be in (0, 10000000] (got -5)"},
        {"terrain.synthetic.spacing=0", "terrain.synthetic.spacing: must be in (0, 10000]"},
        {"terrain.synthetic.size_x=-10", "terrain.synthetic.size_x: must be in (0, 1000000]"},
        {"terrain.synthetic.slope_deg=90", "terrain.synthetic.slope_deg: must be in [0, 89] (got 90)"},
        {"terrain.synthetic.depth=-1", "terrain.synthetic.depth: must be in [0, 100000]"},
        {"terrain.synthetic.type=cone", "terrain.synthetic.type: unknown type 'cone' (expected one of: flat, slope, bowl)"},
        {"terrain.synthetic.spacing=0.01", "terrain.synthetic.size_x: 100 m at spacing 0.01 m gives 10001 nodes, more than 8193 per axis"},
    };
    const std::string path = write("r.json", minimal());
    for (const Case& c : cases) {
        SCOPED_TRACE(c.set);
        const std::string msg = errorOf([&] { gio::loadScene(path, {c.set}); });
        EXPECT_ERROR_HAS(msg, path + ": " + c.expected);
    }
    // The boundaries themselves are accepted where the range is closed.
    EXPECT_NO_THROW(gio::loadScene(path, {"time.cfl=1", "fluid.particle_radius=1000", "fluid.gravity=0",
                                          "time.frames=0", "terrain.synthetic.slope_deg=89",
                                          "terrain.synthetic.spacing=0.0125", "time.frame_dt=60",
                                          "terrain.manning_n=0", "terrain.manning_n=0.05"}));
}

TEST_F(SceneJsonTest, NonFiniteValuesViaOverrideAreRejected) {
    const std::string path = write("n.json", minimal());
    EXPECT_ERROR_HAS(errorOf([&] { gio::loadScene(path, {"fluid.viscosity=nan"}); }),
                     path + ": fluid.viscosity: must be a finite number (got nan)");
    EXPECT_ERROR_HAS(errorOf([&] { gio::loadScene(path, {"fluid.particle_radius=inf"}); }),
                     "fluid.particle_radius: must be a finite number (got inf)");
    EXPECT_ERROR_HAS(errorOf([&] { gio::loadScene(path, {"fluid.stiffness=1e999"}); }),
                     "fluid.stiffness: must be a finite number (got inf)");
    EXPECT_ERROR_HAS(errorOf([&] { gio::loadScene(path, {"terrain.synthetic.elevation=-inf"}); }),
                     "terrain.synthetic.elevation: must be a finite number (got -inf)");
    EXPECT_ERROR_HAS(errorOf([&] { gio::loadScene(path, {"sources.0.x=1", "sources.0.y=NaN"}); }),
                     "sources[0].y: must be a finite number (got nan)");
    EXPECT_ERROR_HAS(errorOf([&] { gio::loadScene(path, {"box.min=[0,0,0]", "box.max=[1,nan,1]"}); }),
                     "box.max: expected an array of 3 numbers");  // not JSON: taken as a string
    json doc = minimal();
    doc["time"] = {{"cfl", std::numeric_limits<double>::quiet_NaN()}};
    EXPECT_ERROR_HAS(errorOf([&] { gio::sceneFromJson(doc, "m.json"); }),
                     "m.json: time.cfl: must be a finite number (got nan)");
}

TEST_F(SceneJsonTest, MalformedJsonReportsLineAndColumn) {
    const std::string path = write("bad.json", std::string("{\n  \"fluid\": {\n    \"method\" \"paper\"\n  }\n}\n"));
    const std::string msg = errorOf([&] { gio::loadScene(path); });
    EXPECT_ERROR_HAS(msg, path + ": not valid JSON at line 3, column ");
    EXPECT_TRUE(contains(msg, "syntax error")) << msg;

    const std::string trailing = write("trail.json", std::string("{\"fluid\": {},}"));
    EXPECT_ERROR_HAS(errorOf([&] { gio::loadScene(trailing); }), "not valid JSON at line 1, column ");

    const std::string huge = write("huge.json", std::string("{\"time\": {\"cfl\": 1e999}}"));
    EXPECT_ERROR_HAS(errorOf([&] { gio::loadScene(huge); }), huge + ": not valid JSON: number overflow");
}

TEST_F(SceneJsonTest, DuplicateKeysAreRejected) {
    const std::string path =
        write("dup.json", std::string(R"({"terrain": {"synthetic": {}}, "sources": [{"x": 1, "y": 2}, {"x": 1, "x": 3, "y": 0}]})"));
    EXPECT_ERROR_HAS(errorOf([&] { gio::loadScene(path); }), path + ": duplicate key 'sources[1].x'");
}

TEST_F(SceneJsonTest, MissingAndEmptyFiles) {
    const std::string missing = (m_dir / "nope.json").string();
    EXPECT_ERROR_HAS(errorOf([&] { gio::loadScene(missing); }),
                     missing + ": cannot open scene file (No such file or directory)");
    EXPECT_ERROR_HAS(errorOf([&] { gio::loadScene(m_dir.string()); }), "the scene is a folder, not a regular file");
    const std::string empty = write("empty.json", std::string());
    EXPECT_ERROR_HAS(errorOf([&] { gio::loadScene(empty); }), empty + ": the scene file is empty");
    const std::string blank = write("blank.json", std::string(" \n\t\n"));
    EXPECT_ERROR_HAS(errorOf([&] { gio::loadScene(blank); }), blank + ": the scene file is empty");
}

TEST_F(SceneJsonTest, TerrainMustBeDemOrSyntheticOrABox) {
    const std::string none = write("none.json", json{{"fluid", {{"method", "paper"}}}});
    EXPECT_ERROR_HAS(errorOf([&] { gio::loadScene(none); }), none + ": terrain: a scene needs terrain.dem");
    EXPECT_ERROR_HAS(errorForScene(json{{"terrain", {{"k_stiff", 10}}}}), "terrain: a scene needs");
    EXPECT_ERROR_HAS(errorForScene(json::object()), "terrain: a scene needs");

    const json both = {{"terrain", {{"dem", "a.tif"}, {"synthetic", {{"type", "flat"}}}}}};
    EXPECT_ERROR_HAS(errorForScene(both), "terrain: give either terrain.dem or terrain.synthetic, not both");
    EXPECT_ERROR_HAS(errorForScene(json{{"terrain", {{"dem", ""}}}}), "terrain.dem: must not be empty");
}

TEST_F(SceneJsonTest, SourceEndMustFollowStart) {
    json doc = minimal();
    doc["sources"] = {{{"x", 1}, {"y", 2}, {"start", 5}, {"end", 5}}};
    EXPECT_ERROR_HAS(errorForScene(doc), "sources[0].end: must be > start (got end 5, start 5");
    doc["sources"] = {{{"x", 1}, {"y", 2}}, {{"x", 1}, {"y", 2}, {"start", 3}, {"end", 1}}};
    EXPECT_ERROR_HAS(errorForScene(doc), "sources[1].end: must be > start (got end 1, start 3");
    doc["sources"] = {{{"x", 1}, {"y", 2}, {"start", -1}}};
    EXPECT_ERROR_HAS(errorForScene(doc), "sources[0].start: must be in [0, 1e+12] (got -1)");
    doc["sources"] = {{{"x", 1}, {"y", 2}, {"discharge", 0}}};
    EXPECT_ERROR_HAS(errorForScene(doc), "sources[0].discharge: must be in (0, 10000000] (got 0)");
    doc["sources"] = {{{"x", 1}, {"y", 2}, {"radius", -1}}};
    EXPECT_ERROR_HAS(errorForScene(doc), "sources[0].radius: must be in [0, 100000] (got -1)");
    doc["sources"] = {{{"x", 1}, {"y", 2}, {"radius", "wide"}}};
    EXPECT_ERROR_HAS(errorForScene(doc), "sources[0].radius");
}

TEST_F(SceneJsonTest, SourceRadiusIsReadAndDefaultsToTheDemCell) {
    json doc = minimal();
    doc["sources"] = {{{"x", 1}, {"y", 2}, {"radius", 45.5}}, {{"x", 1}, {"y", 2}}};
    const Scene sc = gio::sceneFromJson(doc, "mem.json");
    ASSERT_EQ(sc.sources.size(), 2u);
    EXPECT_DOUBLE_EQ(sc.sources[0].radius, 45.5);
    EXPECT_LT(sc.sources[1].radius, 0.0);  // unset: one DEM cell for a DEM scene (resolveConfig)
}

TEST_F(SceneJsonTest, BlockAndBoxNeedMinBelowMax) {
    json doc = minimal();
    doc["blocks"] = {{{"min", {0, 0, 0}}, {"max", {1, 1, 1}}}, {{"min", {0, 2, 0}}, {"max", {1, 2, 1}}}};
    EXPECT_ERROR_HAS(errorForScene(doc), "blocks[1]: min must be < max on every axis (got y: min 2, max 2)");
    doc = minimal();
    doc["box"] = {{"min", {5, 0, 0}}, {"max", {1, 1, 1}}};
    EXPECT_ERROR_HAS(errorForScene(doc), "box: min must be < max on every axis (got x: min 5, max 1)");
    doc = minimal();
    doc["box"] = {{"min", {0, 0, 0}}};
    EXPECT_ERROR_HAS(errorForScene(doc), "box: missing required key 'max'");
    doc = minimal();
    doc["blocks"] = {{{"min", {0, 0, 0}}, {"max", {1, 1, 1}}, {"velocity", {1, "fast", 0}}}};
    EXPECT_ERROR_HAS(errorForScene(doc), "blocks[0].velocity[1]: expected a number (got \"fast\")");
}

// ---- overrides -----------------------------------------------------------------------------------

TEST_F(SceneJsonTest, OverridesSetNestedKeysAndArrayElements) {
    json doc = minimal();
    doc["sources"] = {{{"x", 1}, {"y", 2}}, {{"x", 3}, {"y", 4}}};
    gio::applyOverride(doc, "fluid.stiffness=1e6");
    gio::applyOverride(doc, "fluid.method=paper");
    gio::applyOverride(doc, "sources.1.discharge=5");
    gio::applyOverride(doc, "sources.2.x=7");  // index == size appends
    gio::applyOverride(doc, "sources.2.y=8");
    gio::applyOverride(doc, "box.min=[0,0,0]");
    gio::applyOverride(doc, "box.max=[1, 2, 3]");
    gio::applyOverride(doc, "render.surface=\"none\"");
    gio::applyOverride(doc, "blocks.0.min=[0,0,0]");  // missing array created
    gio::applyOverride(doc, "blocks.0.max=[1,1,1]");
    EXPECT_TRUE(doc["fluid"]["stiffness"].is_number());
    EXPECT_EQ(doc["fluid"]["method"], "paper");
    const Scene s = gio::sceneFromJson(doc, "o.json");
    EXPECT_DOUBLE_EQ(s.fluid.stiffness, 1e6);
    EXPECT_EQ(s.fluid.method, "paper");
    ASSERT_EQ(s.sources.size(), 3u);
    EXPECT_DOUBLE_EQ(s.sources[1].discharge, 5);
    EXPECT_LT(s.sources[0].discharge, 0);
    EXPECT_DOUBLE_EQ(s.sources[2].x, 7);
    EXPECT_TRUE(s.box.enabled);
    EXPECT_DOUBLE_EQ(s.box.max[2], 3);
    EXPECT_EQ(s.render.surface, "none");
    ASSERT_EQ(s.blocks.size(), 1u);

    // Through loadScene: the override wins over the file, applied before validation.
    json file = minimal();
    file["time"] = {{"frames", 10}, {"cfl", 5}};  // invalid in the file, fixed by --set
    const std::string path = write("o.json", file);
    const Scene l = gio::loadScene(path, {"time.cfl=0.25", "time.frames=1e6"});
    EXPECT_DOUBLE_EQ(l.time.cfl, 0.25);
    EXPECT_EQ(l.time.frames, 1000000);
}

TEST_F(SceneJsonTest, OverrideCreatingAnUnknownKeyIsRejectedByValidation) {
    const std::string path = write("u.json", minimal());
    EXPECT_ERROR_HAS(errorOf([&] { gio::loadScene(path, {"fluid.viscosty=0.1"}); }),
                     path + ": unknown key 'fluid.viscosty' (did you mean 'fluid.viscosity'?)");
    EXPECT_ERROR_HAS(errorOf([&] { gio::loadScene(path, {"solver.method=paper"}); }),
                     "unknown key 'solver'");
}

TEST_F(SceneJsonTest, MalformedOverridesNameTheAssignment) {
    json doc = minimal();
    doc["sources"] = {{{"x", 1}, {"y", 2}}};
    EXPECT_ERROR_HAS(errorOf([&] { gio::applyOverride(doc, "fluid.stiffness"); }),
                     "--set 'fluid.stiffness': expected key=value");
    EXPECT_ERROR_HAS(errorOf([&] { gio::applyOverride(doc, "=5"); }), "--set '=5': empty key");
    EXPECT_ERROR_HAS(errorOf([&] { gio::applyOverride(doc, "fluid..stiffness=5"); }),
                     "--set 'fluid..stiffness=5': empty key segment");
    EXPECT_ERROR_HAS(errorOf([&] { gio::applyOverride(doc, "sources.5.x=1"); }),
                     "--set 'sources.5.x=1': index 5 is out of range ('sources' has 1 elements)");
    EXPECT_ERROR_HAS(errorOf([&] { gio::applyOverride(doc, "sources.first.x=1"); }),
                     "'sources' is an array; use an index");
    EXPECT_ERROR_HAS(errorOf([&] { gio::applyOverride(doc, "sources.0.x.y=1"); }),
                     "'sources.0.x' is a number, not an object or array");
    // A malformed --set through loadScene throws before anything else.
    const std::string path = write("m.json", minimal());
    EXPECT_ERROR_HAS(errorOf([&] { gio::loadScene(path, {"noequals"}); }), "--set 'noequals'");
    // Values: JSON when they parse, strings otherwise.
    json v = json::object();
    gio::applyOverride(v, "a=true");
    gio::applyOverride(v, "b=[1,2,3]");
    gio::applyOverride(v, "c=hello world");
    gio::applyOverride(v, "d=x=y");
    gio::applyOverride(v, "e=");
    EXPECT_EQ(v["a"], true);
    EXPECT_EQ(v["b"], json({1, 2, 3}));
    EXPECT_EQ(v["c"], "hello world");
    EXPECT_EQ(v["d"], "x=y");
    EXPECT_EQ(v["e"], "");
}

// ---- DEM paths -----------------------------------------------------------------------------------

TEST_F(SceneJsonTest, RelativeDemIsResolvedAgainstTheSceneDirectory) {
    const std::string path = write("scenes/sub/rel.json", json{{"terrain", {{"dem", "../dems/hill.tif"}}}});
    const Scene s = gio::loadScene(path);
    EXPECT_EQ(fs::path(s.terrain.dem), (m_dir / "scenes" / "dems" / "hill.tif").lexically_normal());
    EXPECT_EQ(s.path, path);

    const std::string abs = write("abs.json", json{{"terrain", {{"dem", "/data/x.tif"}}}});
    EXPECT_EQ(gio::loadScene(abs).terrain.dem, "/data/x.tif");
    // A scene path without a directory leaves the DEM relative to the working directory.
    EXPECT_EQ(gio::sceneFromJson(json{{"terrain", {{"dem", "d.tif"}}}}, "s.json").terrain.dem, "d.tif");
}

TEST_F(SceneJsonTest, SceneForDemKeepsThePathAndAppliesOverrides) {
    const Scene s = gio::sceneForDem("data/some dem.tif", {"fluid.method=paper", "sources.0.x=551000",
                                                           "sources.0.y=3961000", "sources.0.discharge=20"});
    EXPECT_EQ(s.terrain.dem, "data/some dem.tif");
    EXPECT_FALSE(s.terrain.synthetic);
    EXPECT_EQ(s.path, "");
    EXPECT_EQ(s.fluid.method, "paper");
    ASSERT_EQ(s.sources.size(), 1u);
    EXPECT_DOUBLE_EQ(s.sources[0].x, 551000);
    EXPECT_DOUBLE_EQ(s.sources[0].discharge, 20);
    const std::string msg = errorOf([] { gio::sceneForDem("d.tif", {"fluid.particle_radius=-1"}); });
    EXPECT_ERROR_HAS(msg, "d.tif (--set): fluid.particle_radius: must be in [0.0001, 1000] (got -1)");
    EXPECT_ERROR_HAS(errorOf([] { gio::sceneForDem("d.tif", {"terrain.synthetic.type=flat"}); }),
                     "not both");
}

// ---- synthetic terrains --------------------------------------------------------------------------

TEST(SyntheticTerrain, FlatPlane) {
    gisfluid::SyntheticTerrain spec;
    spec.type = "flat";
    spec.sizeX = 40;
    spec.sizeZ = 20;
    spec.spacing = 2;
    spec.elevation = 12.5;
    const gisfluid::Heightfield hf = gisfluid::makeSyntheticTerrain(spec);
    EXPECT_EQ(hf.cols(), 21);
    EXPECT_EQ(hf.rows(), 11);
    EXPECT_FLOAT_EQ(hf.dx(), 2.f);
    EXPECT_FLOAT_EQ(hf.extentX(), 40.f);
    EXPECT_FLOAT_EQ(hf.extentZ(), 20.f);
    EXPECT_FLOAT_EQ(hf.minHeight(), 12.5f);
    EXPECT_FLOAT_EQ(hf.maxHeight(), 12.5f);
    EXPECT_EQ(hf.validNodes(), std::size_t(21 * 11));
    EXPECT_DOUBLE_EQ(hf.frame.originX, 0);
    EXPECT_DOUBLE_EQ(hf.frame.originY, 0);
    EXPECT_DOUBLE_EQ(hf.frame.unitsPerMetreX, 1);
    EXPECT_DOUBLE_EQ(hf.frame.unitsPerMetreY, 1);
    EXPECT_FALSE(hf.frame.geographic);
    EXPECT_TRUE(contains(hf.sourceName, "synthetic flat")) << hf.sourceName;
}

TEST(SyntheticTerrain, SlopeFallsAlongX) {
    gisfluid::SyntheticTerrain spec;
    spec.type = "slope";
    spec.sizeX = 50;
    spec.sizeZ = 10;
    spec.spacing = 0.5;
    spec.elevation = 100;
    spec.slopeDeg = 30;
    const gisfluid::Heightfield hf = gisfluid::makeSyntheticTerrain(spec);
    const double t = std::tan(30.0 * kPi / 180.0);
    for (int col : {0, 1, 17, hf.cols() - 1})
        for (int row : {0, 5, hf.rows() - 1}) {
            const double x = col * double(hf.dx());
            EXPECT_NEAR(hf.node(col, row), 100.0 - x * t, 1e-4) << col << "," << row;
        }
    EXPECT_NEAR(hf.minHeight(), 100.0 - 50.0 * t, 1e-4);
    EXPECT_TRUE(contains(hf.sourceName, "synthetic slope 30\xC2\xB0")) << hf.sourceName;
    float h = 0;
    ASSERT_TRUE(hf.sample(10.25f, 3.3f, h));
    EXPECT_NEAR(h, 100.0 - 10.25 * t, 1e-3);
}

TEST(SyntheticTerrain, BowlIsLowestAtTheCentre) {
    gisfluid::SyntheticTerrain spec;
    spec.type = "bowl";
    spec.sizeX = 40;
    spec.sizeZ = 20;
    spec.spacing = 1;
    spec.elevation = 5;
    spec.depth = 8;
    const gisfluid::Heightfield hf = gisfluid::makeSyntheticTerrain(spec);
    ASSERT_EQ(hf.cols(), 41);
    ASSERT_EQ(hf.rows(), 21);
    EXPECT_FLOAT_EQ(hf.node(20, 10), -3.f);  // elevation - depth at the centre
    EXPECT_FLOAT_EQ(hf.minHeight(), -3.f);
    EXPECT_FLOAT_EQ(hf.maxHeight(), 5.f);
    // R = 10 (half the smaller extent): 5 m from the centre, h = 5 - 8 (1 - 1/4) = -1.
    EXPECT_FLOAT_EQ(hf.node(25, 10), -1.f);
    EXPECT_FLOAT_EQ(hf.node(20, 15), -1.f);
    // Outside R the plane stays at the rim elevation.
    EXPECT_FLOAT_EQ(hf.node(0, 10), 5.f);
    EXPECT_FLOAT_EQ(hf.node(35, 10), 5.f);
    // Heights grow monotonically away from the centre along a row.
    for (int c = 20; c < 30; ++c) EXPECT_LE(hf.node(c, 10), hf.node(c + 1, 10));
}

TEST(SyntheticTerrain, BadSpecsThrowInputError) {
    gisfluid::SyntheticTerrain spec;
    spec.type = "cone";
    EXPECT_THROW(gisfluid::makeSyntheticTerrain(spec), InputError);
    spec = {};
    spec.spacing = 0;
    EXPECT_THROW(gisfluid::makeSyntheticTerrain(spec), InputError);
    spec = {};
    spec.sizeX = 1e6;
    EXPECT_ERROR_HAS(errorOf([&] { gisfluid::makeSyntheticTerrain(spec); }), "terrain.synthetic.size_x");
    spec = {};
    spec.slopeDeg = std::numeric_limits<double>::quiet_NaN();
    EXPECT_THROW(gisfluid::makeSyntheticTerrain(spec), InputError);
}

TEST_F(SceneJsonTest, SyntheticSceneBuildsItsTerrain) {
    const std::string path = write("syn.json", json{{"terrain", {{"synthetic", {{"type", "slope"}, {"size_x", 20}, {"size_z", 10}, {"spacing", 0.5}, {"slope_deg", 10}, {"elevation", 3}}}}}});
    const Scene s = gio::loadScene(path);
    ASSERT_TRUE(s.terrain.synthetic);
    const gisfluid::Heightfield hf = gisfluid::makeSyntheticTerrain(s.terrain.syntheticSpec);
    EXPECT_EQ(hf.cols(), 41);
    EXPECT_EQ(hf.rows(), 21);
    EXPECT_NEAR(hf.node(40, 0), 3.0 - 20.0 * std::tan(10.0 * kPi / 180.0), 1e-4);
}

}  // namespace

namespace {

// Every ```json example in docs/scene-format.md must be a valid scene.
TEST(SceneFormatDoc, ExamplesAreValidScenes) {
    const std::string docPath = std::string(GISFLUID_SOURCE_DIR) + "/docs/scene-format.md";
    std::ifstream in(docPath);
    ASSERT_TRUE(in) << docPath;
    std::string line, block;
    bool inJson = false;
    int examples = 0;
    while (std::getline(in, line)) {
        if (!inJson && line.rfind("```json", 0) == 0) {
            inJson = true;
            block.clear();
        } else if (inJson && line.rfind("```", 0) == 0) {
            inJson = false;
            ++examples;
            SCOPED_TRACE(block);
            EXPECT_NO_THROW(gio::sceneFromJson(json::parse(block, nullptr, true, true), docPath));
        } else if (inJson) {
            block += line + "\n";
        }
    }
    EXPECT_GE(examples, 3);
}

}  // namespace
