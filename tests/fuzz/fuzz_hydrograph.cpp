/// @file fuzz_hydrograph.cpp
/// A source's hydrograph CSV as a careless or hostile user writes it (`sources[].hydrograph`:
/// rows of time_s,discharge_m3s), read by the scene's parser for a source on a 400 m synthetic
/// slope, which then emits for a few steps. What a bad file may do is throw InputError (the
/// app's one message naming the file and the row, exit 2); anything else (another exception, a
/// crash, a sanitizer's finding, a hang, a run that leaves a particle non-finite or below the
/// terrain) is a defect.
///
/// Two builds of this file, as fuzz_scene.cpp: scripts/fuzz.sh hydrograph (libFuzzer) and
/// fuzz_hydrograph_replay, which CTest's fuzz.hydrograph_corpus runs over
/// tests/fuzz/hydrograph_corpus.
#include <cstddef>
#include <cstdint>
#include <string>

#include "FuzzHarness.h"
#include "gisfluid/core/Error.h"
#include "gisfluid/core/SyntheticTerrain.h"
#include "gisfluid/io/SceneJson.h"

namespace {

/// @return what came of it: "refused: <the message>", or "ran: N particles, S steps"
std::string runHydrograph(const std::string& input) {
    using namespace gisfluid;
    const std::string& path = fuzz::writeInputFile(input, ".csv");
    return fuzz::outcome([&] {
        // the path as a JSON string: it holds only the harness's own characters
        const std::string text = R"({"terrain": {"synthetic": {"type": "slope", "size_x": 400, "size_z": 400,
                                       "spacing": 5, "elevation": 50, "slope_deg": 5}},
                                     "fluid": {"particle_radius": 0.5},
                                     "time": {"frame_dt": 0.5},
                                     "sources": [{"x": 100, "y": 200, "hydrograph": ")" +
                                 path + R"("}]})";
        const Scene scene = io::sceneFromText(text, "fuzz.json");
        const auto terrain = std::make_shared<const Heightfield>(makeSyntheticTerrain(scene.terrain.syntheticSpec));
        return fuzz::runBriefly(scene, terrain) + " (" + std::to_string(scene.sources.at(0).hydroTime.size()) + " rows)";
    });
}

}  // namespace

GISFLUID_FUZZ_ENTRY("fuzz_hydrograph_replay", runHydrograph)
