/// @file fuzz_raster.cpp
/// A raster laid on a DEM as a careless or hostile user hands it over: the roughness raster
/// (terrain.manning_raster, Manning's n from land cover) and the imagery (terrain.imagery,
/// --imagery), both warped onto the DEM's nodes by GDAL's warper (io::readManningOnto,
/// io::readImageryOnto). Mostly an Esri ASCII grid, the text libFuzzer mutates best; any format
/// GDAL recognises in the bytes is read as that.
///
/// Each input is laid on two DEMs: the bundled Maunga Whau grid (no CRS, 870 x 610 m from the
/// origin: a raster without a CRS is placed by its numbers) and the Jacksboro UTM DEM read at a
/// cell budget of 2^12 (EPSG:32616: a raster with a CRS is reprojected). Where the roughness
/// raster is taken, the volcano's run with it as the bed (Strickler's k_s per node, as main.cpp
/// sets it) and a source at the centre takes a few steps. What a bad raster may do is throw
/// InputError (the app's one message naming the file, exit 2); anything else (another exception,
/// a crash, a sanitizer's finding, a hang, a run that leaves a particle non-finite or below the
/// terrain, an image whose size is not what it says) is a defect.
///
/// Two builds of this file, as fuzz_scene.cpp: scripts/fuzz.sh raster (libFuzzer) and
/// fuzz_raster_replay, which CTest's fuzz.raster_corpus runs over tests/fuzz/raster_corpus.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

#include "FuzzHarness.h"
#include "gisfluid/core/TerrainContact.h"
#include "gisfluid/core/Error.h"
#include "gisfluid/io/DemReader.h"
#include "gisfluid/io/ImageryRaster.h"
#include "gisfluid/io/ManningRaster.h"

#ifndef GISFLUID_SOURCE_DIR
#error "GISFLUID_SOURCE_DIR: the repository, whose data/ holds the DEMs the rasters are laid on"
#endif

namespace {

using namespace gisfluid;

/// A bundled DEM (data/NAME), at a cell budget of 2^12 around its centre.
Heightfield bundledDem(const char* name) {
    io::DemReadOptions opt;
    opt.quiet = true;
    opt.maxCells = std::size_t(1) << 12;
    opt.focusOnCentre = true;
    return io::readDem(std::string(GISFLUID_SOURCE_DIR) + "/data/" + name, opt);
}

/// The imagery on `terrain` at a texture limit of 256: its size and buffer agree with each other.
std::string imageryOn(const std::string& path, const Heightfield& terrain) {
    return fuzz::outcome([&] {
        const io::ImageryOnGrid im = io::readImageryOnto(path, terrain, 256);
        if (im.width <= 0 || im.height <= 0 || im.width > 256 || im.height > 256 ||
            im.rgba.size() != std::size_t(im.width) * std::size_t(im.height) * 4)
            throw std::logic_error("imagery of " + std::to_string(im.width) + " x " + std::to_string(im.height) +
                                   " with " + std::to_string(im.rgba.size()) + " bytes");
        return "image " + std::to_string(im.width) + " x " + std::to_string(im.height);
    });
}

/// The roughness raster on `terrain`; on the volcano, a few steps on the bed it makes.
std::string roughnessOn(const std::string& path, const Heightfield& terrain, bool run) {
    return fuzz::outcome([&] {
        io::ManningOnGrid m = io::readManningOnto(path, terrain);
        if (m.n.size() != std::size_t(terrain.cols()) * std::size_t(terrain.rows()) || m.covered == 0 ||
            !(m.minN >= 0.0 && m.maxN <= double(float(io::kMaxManningN))))  // the reader checks floats
            throw std::logic_error("a roughness raster taken with n in [" + std::to_string(m.minN) + ", " +
                                   std::to_string(m.maxN) + "] over " + std::to_string(m.covered) + " nodes");
        std::string said = "n " + std::to_string(m.minN) + " .. " + std::to_string(m.maxN);
        if (!run) return said;
        auto bed = std::make_shared<Heightfield>(terrain);
        for (float& n : m.n)
            if (!std::isnan(n)) n = float(stricklerRoughness(n));
        bed->setBedRoughness(std::move(m.n));
        bed->bedRoughnessName = path;
        Scene scene;
        scene.terrain.bedFriction = "log_law";
        SourceSpec centre;
        centre.x = bed->frame.mapX(0.5 * double(bed->extentX()));
        centre.y = bed->frame.mapY(0.5 * double(bed->extentZ()));
        scene.sources.push_back(centre);
        return said + "; " + fuzz::runBriefly(scene, bed);
    });
}

/// @return what came of it on each DEM
std::string runRaster(const std::string& input) {
    const std::string& path = fuzz::writeInputFile(input, ".asc");
    static const Heightfield volcano = bundledDem("volcano_maungawhau_10m.asc");  // read once a process
    static const Heightfield utm = bundledDem("jacksboro_utm16n_90m.tif");
    return "volcano: roughness " + roughnessOn(path, volcano, true) + "; imagery " + imageryOn(path, volcano) +
           " | utm: roughness " + roughnessOn(path, utm, false) + "; imagery " + imageryOn(path, utm);
}

}  // namespace

GISFLUID_FUZZ_ENTRY("fuzz_raster_replay", runRaster)
