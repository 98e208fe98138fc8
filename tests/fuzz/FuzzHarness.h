#pragma once
/// @file FuzzHarness.h
/// What the fuzz harnesses (fuzz_scene.cpp, fuzz_dem.cpp, fuzz_hydrograph.cpp) share: the file
/// an input is written to, the few steps each input that is taken runs, with the stats' contract
/// checked after them, and the replay of a corpus without libFuzzer (their main() where
/// GISFLUID_LIBFUZZER is not defined).
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <memory>
#include <stdexcept>
#include <vector>

#include "gisfluid/core/Error.h"
#include "gisfluid/core/Simulation.h"

namespace gisfluid::fuzz {

/// Particles a harness's simulation may hold (SimulationConfig::maxParticles: a block over it
/// is refused as the app refuses one over 4 Mi), and the steps it runs: an input runs in well
/// under a second, sanitizers and all.
constexpr std::size_t kMaxParticles = 3000;
constexpr int kSteps = 3;

/// The bytes as the file a reader opens (the readers check and open real files, as for the app):
/// one file per process (libFuzzer's jobs are processes), in /dev/shm where there is one, named
/// with `extension` (the first call's), removed at exit. @return its path
inline const std::string& writeInputFile(const std::string& bytes, const char* extension) {
    static const std::string path = [extension] {
        const std::filesystem::path dir = std::filesystem::is_directory("/dev/shm") ? "/dev/shm" : "/tmp";
        return (dir / ("gisfluid-fuzz-" + std::to_string(::getpid()) + extension)).string();
    }();
    // registered once `path` is made, so it runs before `path` is destroyed
    static const bool removedAtExit = std::atexit([] { std::remove(path.c_str()); }) == 0;
    (void)removedAtExit;
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
    return path;
}

/// The scene's simulation on `terrain` (may be null), with its sources and blocks, kSteps steps
/// of at most frameDt. Throws InputError as the app does for what it refuses, and
/// std::logic_error where the run breaks the stats' contract: a particle left non-finite or
/// below the terrain (nan_particles and below_terrain are 0 in every run, docs/stability.md).
/// @return "ran: N particles, S steps"
inline std::string runBriefly(const Scene& scene, const std::shared_ptr<const Heightfield>& terrain) {
    SimulationConfig config = resolveConfig(scene, terrain.get());
    config.maxParticles = std::min(config.maxParticles, kMaxParticles);
    Simulation sim(config, terrain);
    for (const SourceSpec& s : scene.sources) sim.addSource(s);
    for (const BlockSpec& b : scene.blocks) sim.addBlock(b, "blocks[]");
    for (int k = 0; k < kSteps; ++k) sim.step(scene.time.frameDt);
    const SimulationCounters& c = sim.counters();
    if (c.nanParticles != 0 || c.belowTerrain != 0)
        throw std::logic_error(std::to_string(c.nanParticles) + " non-finite particles, " +
                               std::to_string(c.belowTerrain) + " below the terrain");
    return "ran: " + std::to_string(sim.particles().size()) + " particles, " + std::to_string(kSteps) + " steps";
}

/// What came of an input: run()'s own answer, or "refused: <the message>" where it threw the
/// InputError a bad input should get (the app's one message and exit 2).
template <class Run>
std::string outcome(Run&& run) {
    try {
        return run();
    } catch (const InputError& e) {
        return std::string("refused: ") + e.what();
    }
}

/// run: one input's bytes -> what came of it ("refused: ...", "ran: ..."). @return the exit code
inline int replayCorpus(int argc, char** argv, const char* name, std::string (*run)(const std::string&)) {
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
        std::fprintf(stderr, "%s: no input under the paths given\n", name);
        return 2;
    }
    for (const fs::path& p : inputs) {
        std::ifstream in(p, std::ios::binary);
        const std::string input((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        try {
            std::printf("%s: %s\n", p.filename().c_str(), run(input).c_str());
        } catch (const std::exception& e) {
            std::fprintf(stderr, "%s: %s: %s (not an InputError)\n", name, p.c_str(), e.what());
            return 1;
        }
    }
    std::printf("%s: %zu inputs, each refused with an InputError or run\n", name, inputs.size());
    return 0;
}

}  // namespace gisfluid::fuzz

/// A harness's entry: libFuzzer's LLVMFuzzerTestOneInput (built with GISFLUID_LIBFUZZER), or the
/// replay's main(). run: std::string(const std::string& input).
#ifdef GISFLUID_LIBFUZZER
#define GISFLUID_FUZZ_ENTRY(name, run)                                                        \
    extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {       \
        run(std::string(reinterpret_cast<const char*>(data), size));                           \
        return 0;                                                                              \
    }
#else
#define GISFLUID_FUZZ_ENTRY(name, run) \
    int main(int argc, char** argv) { return gisfluid::fuzz::replayCorpus(argc, argv, name, run); }
#endif
