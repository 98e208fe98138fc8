/// @file fuzz_scene.cpp
/// A scene as a careless or hostile user writes it, from its text to the first steps: the text
/// (what the file holds, then after a line "----" one --set assignment a line) through
/// io::sceneFromText, resolveConfig, the Simulation with its sources and blocks, and a few steps.
/// What a bad scene may do is throw InputError (the app's one message and exit 2); anything else
/// (another exception, a crash, a sanitizer's finding, a hang) is a defect, and so is a scene
/// that runs and leaves a particle non-finite or below the terrain (the stats' nan_particles
/// and below_terrain are 0 in every run).
///
/// Two builds of this one file:
///  - libFuzzer's (scripts/fuzz.sh: clang, -fsanitize=fuzzer,address,undefined): explores;
///  - the replay (fuzz_scene_replay, no libFuzzer): main() below runs every file of the corpus
///    directories given, as CTest's fuzz.scene_corpus does in the main and the sanitizer builds,
///    so that whatever the fuzzer found once stays fixed.
///
/// A DEM named by the scene is not read (GDAL's reader has tests of its own, and a file per input
/// would slow the search): the scene runs on a 2 km x 2 km synthetic slope instead, so that the
/// sources, the contact and the bed friction still run on a terrain. Particles and steps are
/// capped (FuzzHarness.h: runBriefly).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "FuzzHarness.h"
#include "gisfluid/core/Error.h"
#include "gisfluid/core/SyntheticTerrain.h"
#include "gisfluid/io/SceneJson.h"

namespace {

/// The scene's text and its --set lines (after a line "----").
void splitInput(const std::string& input, std::string& text, std::vector<std::string>& overrides) {
    const std::string marker = "\n----\n";
    const std::size_t at = input.find(marker);
    text = input.substr(0, at);
    if (at == std::string::npos) return;
    std::istringstream rest(input.substr(at + marker.size()));
    for (std::string line; std::getline(rest, line);)
        if (!line.empty()) overrides.push_back(line);
}

std::shared_ptr<const gisfluid::Heightfield> terrainOf(const gisfluid::Scene& scene) {
    using namespace gisfluid;
    if (scene.terrain.synthetic) return std::make_shared<const Heightfield>(makeSyntheticTerrain(scene.terrain.syntheticSpec));
    if (scene.terrain.dem.empty()) return nullptr;
    SyntheticTerrain slope;  // in place of the DEM (see the file's comment)
    slope.type = "slope";
    slope.sizeX = slope.sizeZ = 2000.0;
    slope.spacing = 20.0;
    slope.slopeDeg = 5.0;
    return std::make_shared<const Heightfield>(makeSyntheticTerrain(slope));
}

/// @return what came of it: "refused: <the message>", or "ran: N particles, S steps"
std::string runScene(const std::string& input) {
    using namespace gisfluid;
    std::string text;
    std::vector<std::string> overrides;
    splitInput(input, text, overrides);
    return fuzz::outcome([&] {
        const Scene scene = io::sceneFromText(text, "fuzz.json", overrides);
        return fuzz::runBriefly(scene, terrainOf(scene));
    });
}

}  // namespace

GISFLUID_FUZZ_ENTRY("fuzz_scene_replay", runScene)
