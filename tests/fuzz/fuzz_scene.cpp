/// @file fuzz_scene.cpp
/// A scene as a careless or hostile user writes it, from its text to the first steps: the text
/// (what the file holds, then after a line "----" one --set assignment a line) through
/// io::sceneFromText, resolveConfig, the Simulation with its sources and blocks, and a few steps.
/// What a bad scene may do is throw InputError (the app's one message and exit 2); anything else
/// (another exception, a crash, a sanitizer's finding, a hang) is a defect.
///
/// Two builds of this one file:
///  - libFuzzer's (scripts/fuzz.sh: clang, -fsanitize=fuzzer,address,undefined): explores;
///  - the replay (fuzz_scene_replay, no libFuzzer): main() below runs every file of the corpus
///    directories given, as CTest's fuzz.scene_corpus does in the main and the sanitizer builds,
///    so that whatever the fuzzer found once stays fixed.
///
/// A DEM named by the scene is not read (GDAL's reader has tests of its own, and a file per input
/// would slow the search): the scene runs on a 2 km x 2 km synthetic slope instead, so that the
/// sources, the contact and the bed friction still run on a terrain. Particles are capped at
/// kMaxFuzzParticles (SimulationConfig::maxParticles: a block over it is refused as the app
/// refuses one over 4 Mi) and the steps at kMaxFuzzSteps, so an input runs in well under a second.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "gisfluid/core/Error.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/SyntheticTerrain.h"
#include "gisfluid/io/SceneJson.h"

namespace {

constexpr std::size_t kMaxFuzzParticles = 3000;
constexpr int kMaxFuzzSteps = 3;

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
    try {
        const Scene scene = io::sceneFromText(text, "fuzz.json", overrides);
        const std::shared_ptr<const Heightfield> terrain = terrainOf(scene);
        SimulationConfig config = resolveConfig(scene, terrain.get());
        config.maxParticles = std::min(config.maxParticles, kMaxFuzzParticles);
        Simulation sim(config, terrain);
        for (const SourceSpec& s : scene.sources) sim.addSource(s);
        for (const BlockSpec& b : scene.blocks) sim.addBlock(b, "blocks[]");
        for (int k = 0; k < kMaxFuzzSteps; ++k) sim.step(scene.time.frameDt);
        return "ran: " + std::to_string(sim.particles().size()) + " particles, " + std::to_string(kMaxFuzzSteps) +
               " steps";
    } catch (const InputError& e) {
        // the app's one message and exit 2: what a bad scene should get
        return std::string("refused: ") + e.what();
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    runScene(std::string(reinterpret_cast<const char*>(data), size));
    return 0;
}

#ifndef GISFLUID_LIBFUZZER
#include <filesystem>
#include <fstream>
#include <iterator>

/// The replay: every regular file under the directories (or the files) given, in name order.
int main(int argc, char** argv) {
    namespace fs = std::filesystem;
    std::vector<fs::path> inputs;
    for (int i = 1; i < argc; ++i) {
        const fs::path p(argv[i]);
        if (fs::is_directory(p)) {
            for (const auto& e : fs::recursive_directory_iterator(p))
                if (e.is_regular_file()) inputs.push_back(e.path());
        } else {
            inputs.push_back(p);
        }
    }
    std::sort(inputs.begin(), inputs.end());
    if (inputs.empty()) {
        std::fprintf(stderr, "fuzz_scene_replay: no input under the paths given\n");
        return 2;
    }
    for (const fs::path& p : inputs) {
        std::ifstream in(p, std::ios::binary);
        const std::string input((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        try {
            std::printf("%s: %s\n", p.filename().c_str(), runScene(input).c_str());
        } catch (const std::exception& e) {
            std::fprintf(stderr, "fuzz_scene_replay: %s: %s (not an InputError)\n", p.c_str(), e.what());
            return 1;
        }
    }
    std::printf("fuzz_scene_replay: %zu inputs, each refused with an InputError or run\n", inputs.size());
    return 0;
}
#endif
