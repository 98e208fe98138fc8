/// @file fuzz_layer.cpp
/// A GIS layer of points as a careless or hostile user hands it over: `--sources FILE` (each
/// point a source, its discharge, start, end and radius from its fields) and `--gauges FILE`
/// (each point a gauge), read by OGR (io::forEachLayerPoint). Mostly GeoJSON, the text libFuzzer
/// mutates best; any vector format GDAL recognises in the bytes is read as that.
///
/// Each input is read on two DEMs: the bundled Maunga Whau grid (no CRS: a layer with one is
/// refused, a layer without one is placed by its numbers) and the Jacksboro UTM DEM at a cell
/// budget of 2^12 (EPSG:32616: a layer in another CRS is transformed). Where sources are taken,
/// they run a few steps on that DEM; where gauges are, a GisRecorder places them on its cells.
/// What a bad layer may do is throw InputError (the app's one message naming the file, exit 2);
/// anything else (another exception, a crash, a sanitizer's finding, a hang, a source with a
/// non-finite place or a discharge out of its range, a gauge off the DEM's cells, a run that
/// leaves a particle non-finite or below the terrain) is a defect.
///
/// Two builds of this file, as fuzz_scene.cpp: scripts/fuzz.sh layer (libFuzzer) and
/// fuzz_layer_replay, which CTest's fuzz.layer_corpus runs over tests/fuzz/layer_corpus.
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "FuzzHarness.h"
#include "gisfluid/core/Error.h"
#include "gisfluid/io/DemReader.h"
#include "gisfluid/io/GisRecorder.h"
#include "gisfluid/io/Hydrograph.h"
#include "gisfluid/io/SourcePoints.h"

#ifndef GISFLUID_SOURCE_DIR
#error "GISFLUID_SOURCE_DIR: the repository, whose data/ holds the DEMs the layers are read on"
#endif

namespace {

using namespace gisfluid;

std::shared_ptr<const Heightfield> bundledDem(const char* name) {
    io::DemReadOptions opt;
    opt.quiet = true;
    opt.maxCells = std::size_t(1) << 12;
    opt.focusOnCentre = true;
    return std::make_shared<const Heightfield>(io::readDem(std::string(GISFLUID_SOURCE_DIR) + "/data/" + name, opt));
}

/// The layer's points as sources on `dem`, each within the reader's contract, then a few steps.
std::string sourcesOn(const std::string& path, const std::shared_ptr<const Heightfield>& dem) {
    return fuzz::outcome([&] {
        std::vector<std::string> notes;
        Scene scene;
        scene.sources = io::readSourcePoints(path, *dem, notes);
        if (scene.sources.empty()) throw std::logic_error("a layer taken with no source");
        for (const SourceSpec& s : scene.sources) {
            if (!std::isfinite(s.x) || !std::isfinite(s.y)) throw std::logic_error("a source at a non-finite place");
            if (!(s.discharge < 0.0 || (s.discharge > 0.0 && s.discharge <= io::kMaxDischarge)))
                throw std::logic_error("a source's discharge " + std::to_string(s.discharge) + " out of its range");
            if (!(s.end > s.start) || !(s.start >= 0.0)) throw std::logic_error("a source's window is not a window");
            if (s.label.empty()) throw std::logic_error("a source without a name for the messages");
        }
        return std::to_string(scene.sources.size()) + " sources; " + fuzz::runBriefly(scene, dem);
    });
}

/// The layer's points as gauges on `dem`'s cells.
std::string gaugesOn(const std::string& path, const std::shared_ptr<const Heightfield>& dem) {
    return fuzz::outcome([&] {
        Scene scene;
        scene.fluid.particleRadius = 4.5;
        const SimulationConfig config = resolveConfig(scene, dem.get());
        Simulation sim(config, dem);
        io::GisOutputOptions opt;
        opt.gaugeLayers = {path};
        opt.gaugeSeries = "unwritten.csv";  // placed only: the recorder writes nothing until asked
        io::GisRecorder rec(opt, sim, dem.get(), nullptr);
        for (const io::Gauge& g : rec.gauges())
            if (g.col < 0 || g.row < 0 || g.col >= dem->cols() || g.row >= dem->rows() || !dem->nodeValid(g.col, g.row))
                throw std::logic_error("a gauge off the DEM's valid cells");
        return std::to_string(rec.gauges().size()) + " gauges";
    });
}

std::string runLayer(const std::string& input) {
    const std::string& path = fuzz::writeInputFile(input, ".geojson");
    static const std::shared_ptr<const Heightfield> volcano = bundledDem("volcano_maungawhau_10m.asc");
    static const std::shared_ptr<const Heightfield> utm = bundledDem("jacksboro_utm16n_90m.tif");
    return "volcano: " + sourcesOn(path, volcano) + "; " + gaugesOn(path, volcano) + " | utm: " + sourcesOn(path, utm) +
           "; " + gaugesOn(path, utm);
}

}  // namespace

GISFLUID_FUZZ_ENTRY("fuzz_layer_replay", runLayer)
