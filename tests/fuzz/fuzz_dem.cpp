/// @file fuzz_dem.cpp
/// A DEM file as a careless or hostile user hands it over (an Esri ASCII grid mostly: a header
/// and its numbers, the text libFuzzer mutates best; any format GDAL recognises in the bytes is
/// read as that), through io::readDem and a source at its centre for a few steps. What a bad DEM
/// may do is throw InputError (the app's one message naming the file, exit 2); anything else
/// (another exception, a crash, a sanitizer's finding, a hang, a run that leaves a particle
/// non-finite or below the terrain) is a defect.
///
/// The bytes go to a file of their own (FuzzHarness.h: writeInputFile). The reader runs with a
/// cell budget of 2^12 (so that the averaging down and the window around the centre run on small
/// inputs: the bundled volcano's 87 x 61 is over it), a cell size for a raster with no
/// georeference, and its notes silenced.
///
/// Two builds of this file, as fuzz_scene.cpp: scripts/fuzz.sh dem (libFuzzer) and
/// fuzz_dem_replay, which CTest's fuzz.dem_corpus runs over tests/fuzz/dem_corpus.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "FuzzHarness.h"
#include "gisfluid/core/Error.h"
#include "gisfluid/io/DemReader.h"

namespace {

/// @return what came of it: "refused: <the message>", or "ran: N particles, S steps"
std::string runDem(const std::string& input) {
    using namespace gisfluid;
    const std::string& path = fuzz::writeInputFile(input, ".asc");
    return fuzz::outcome([&] {
        io::DemReadOptions opt;
        opt.quiet = true;
        opt.maxCells = std::size_t(1) << 12;
        opt.cellSizeIfNoGeoref = 10.0;
        opt.focusOnCentre = true;
        const auto terrain = std::make_shared<const Heightfield>(io::readDem(path, opt));
        Scene scene;
        SourceSpec centre;  // the app's default source: at the DEM's centre
        centre.x = terrain->frame.mapX(0.5 * double(terrain->extentX()));
        centre.y = terrain->frame.mapY(0.5 * double(terrain->extentZ()));
        scene.sources.push_back(centre);
        return fuzz::runBriefly(scene, terrain);
    });
}

}  // namespace

GISFLUID_FUZZ_ENTRY("fuzz_dem_replay", runDem)
