// gisfluid: the command-line entry. Only wiring lives here: read the scene or DEM, build the
// simulation, run it, report. See shared/DESIGN.md for the command-line contract.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cctype>
#include <functional>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <new>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "GisOutputs.h"
#include "GpuWindow.h"
#include "CliChecks.h"
#include "Interrupt.h"
#include "Progress.h"
#include "gisfluid/core/Error.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/Timer.h"
#include "gisfluid/core/SyntheticTerrain.h"
#include "gisfluid/gpu/GpuSimulation.h"
#include "gisfluid/gpu/GpuSurface.h"
#include "gisfluid/viewer/GpuWater.h"
#include "gisfluid/viewer/OffscreenContext.h"
#include "gisfluid/io/DemReader.h"
#include "gisfluid/io/FileGuard.h"
#include "gisfluid/io/LonLat.h"
#include "gisfluid/io/ImageryRaster.h"
#include "gisfluid/io/ManningRaster.h"
#include "gisfluid/io/NumberList.h"
#include "gisfluid/io/OutputFile.h"
#include "gisfluid/io/PassiveOpenMp.h"
#include "gisfluid/io/SceneJson.h"
#include "gisfluid/io/SourcePoints.h"
#include "gisfluid/io/StatsJson.h"
#include "gisfluid/viewer/FluidNode.h"
#include "gisfluid/viewer/FrameRecorder.h"
#include "gisfluid/viewer/PngWriter.h"
#include "gisfluid/viewer/SimulationCallback.h"
#include "gisfluid/viewer/ViewerApp.h"

namespace fs = std::filesystem;

namespace {

using namespace gisfluid;
using app::readable;

/// When the program started (the window's first frame is timed from here).
std::chrono::steady_clock::time_point g_started;

struct Options {
    std::string input;
    app::GisOutputOptions gis;  ///< --max-depth, --arrival, ..., --region, --source-lonlat
    bool headless = false;
    bool gpu = false;  ///< --gpu: fluid.device gpu
    long frames = -1;
    double seconds = -1.0;
    std::vector<std::string> sources;
    std::vector<std::string> sets;
    std::string statsPath;
    bool quiet = false;
    std::string screenshotPath;
    std::string click;  ///< "PX,PY" ("" = none)
    int width = 1280, height = 720;
    bool noSource = false;
    std::string view = "auto";
    std::string recordDir;  ///< --record DIR ("" none)
    long recordEvery = 1;   ///< --record-every N
    std::string video;      ///< --video FILE.mp4 ("" none)
    std::string imagery;    ///< --imagery FILE (terrain.imagery; "" none)
};

/// "--click PX,PY": two integers inside the image.
bool parseClickOption(const std::string& text, int width, int height, int& px, int& py) {
    if (text.empty()) return false;
    const std::size_t comma = text.find(',');
    auto toInt = [&](const std::string& item) {
        std::size_t used = 0;
        long v = -1;
        try {
            v = std::stol(item, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (item.empty() || used != item.size())
            throw InputError("--click " + text + ": '" + item + "' is not a whole number (expected PX,PY)");
        return v;
    };
    if (comma == std::string::npos || text.find(',', comma + 1) != std::string::npos)
        throw InputError("--click " + text + ": expected PX,PY (a window pixel, origin top left)");
    const long x = toInt(text.substr(0, comma)), y = toInt(text.substr(comma + 1));
    if (x < 0 || y < 0 || x >= width || y >= height)
        throw InputError("--click " + text + ": outside the " + std::to_string(width) + " x " +
                         std::to_string(height) + " image");
    px = int(x);
    py = int(y);
    return true;
}

bool endsWithJson(const std::string& path) {
    if (path.size() < 5) return false;
    std::string ext = path.substr(path.size() - 5);
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext == ".json";
}

/// "--source X,Y[,Q]": two or three numbers.
SourceSpec parseSourceOption(const std::string& text) {
    const std::vector<double> v = io::parseNumberList(
        text, "--source " + text, "X,Y or X,Y,Q: DEM CRS coordinates, discharge m^3/s", 2, 3);
    SourceSpec s;
    s.x = v[0];
    s.y = v[1];
    if (v.size() == 3) {
        if (!(v[2] > 0.0)) throw InputError("--source " + text + ": discharge Q must be > 0 m^3/s");
        s.discharge = v[2];
    }
    return s;
}

std::shared_ptr<const Heightfield> loadTerrain(const Scene& scene, const app::GisOutputOptions& gis, bool quiet,
                                               bool sourceAtCentre) {
    if (scene.terrain.synthetic)
        return std::make_shared<const Heightfield>(makeSyntheticTerrain(scene.terrain.syntheticSpec));
    if (scene.terrain.dem.empty()) return nullptr;
    io::DemReadOptions opt;
    opt.band = scene.terrain.band;
    opt.cellSizeIfNoGeoref = scene.terrain.cellSizeIfNoGeoref;
    opt.extraNodata = scene.terrain.nodata;
    opt.quiet = quiet;  // -q: the app's notes say the same once, and -q silences those too
    app::applyRegion(gis, opt);  // --region: crop before reading
    // A DEM over the cell budget is read at full resolution around the sources (the water starts
    // there), or around its centre where the default source will go.
    for (const SourceSpec& s : scene.sources) opt.focus.push_back({s.x, s.y});
    opt.focusOnCentre = sourceAtCentre && scene.sources.empty() && scene.blocks.empty();
    const bool terminal = !quiet && app::stderrIsTerminal();
    if (terminal)
        opt.progress = [&](double f) {
            std::fprintf(stderr, "\rgisfluid: reading %s: %3.0f %%", scene.terrain.dem.c_str(), 100.0 * f);
            if (f >= 1.0) std::fprintf(stderr, "\r\033[K");
        };
    auto terrain = std::make_shared<Heightfield>(io::readDem(scene.terrain.dem, opt));
    if (!scene.terrain.manningRaster.empty()) {
        // the roughness map on the DEM's nodes, as the law of the wall's k_s (Strickler)
        std::vector<float> ks = io::readManningOnto(scene.terrain.manningRaster, *terrain).n;
        for (float& k : ks)
            if (!std::isnan(k)) k = float(stricklerRoughness(k));
        terrain->setBedRoughness(std::move(ks));
        terrain->bedRoughnessName = scene.terrain.manningRaster;
    }
    return terrain;
}

/// The valid node nearest the DEM's centre: where a source goes when none is given.
bool centreSource(const Heightfield& t, float& x, float& z) {
    const int cc = t.cols() / 2, cr = t.rows() / 2;
    long best = -1;
    double bestD = 1e300;
    for (int r = 0; r + 1 < t.rows(); ++r)
        for (int c = 0; c + 1 < t.cols(); ++c) {
            const float px = (float(c) + 0.5f) * t.dx(), pz = (float(r) + 0.5f) * t.dz();
            float g;
            if (!t.sample(px, pz, g)) continue;
            const double d = double(c - cc) * (c - cc) + double(r - cr) * (r - cr);
            if (d < bestD) {
                bestD = d;
                best = long(r) * t.cols() + c;
                x = px;
                z = pz;
            }
        }
    return best >= 0;
}

/// True when the DEM's lowest valid height is exactly 0 and some node of that height borders a
/// nodata node: a coast whose sea was clipped to 0 (and the sea beyond it left out).
bool zeroNextToNodata(const Heightfield& t) {
    if (t.minHeight() != 0.f) return false;
    for (int r = 0; r < t.rows(); ++r)
        for (int c = 0; c < t.cols(); ++c) {
            if (!t.nodeValid(c, r) || t.node(c, r) != 0.f) continue;
            for (int dr = -1; dr <= 1; ++dr)
                for (int dc = -1; dc <= 1; ++dc) {
                    const int cc = c + dc, rr = r + dr;
                    if (cc >= 0 && rr >= 0 && cc < t.cols() && rr < t.rows() && !t.nodeValid(cc, rr)) return true;
                }
        }
    return false;
}

int run(const Options& opt) {
    // ---- the scene ----
    // --source entries are scene sources, appended after the scene's own before the --set
    // overrides, so that --set sources.N.end (or .start, .hydrograph) reaches them.
    std::vector<io::ExtraSource> extraSources;
    for (const std::string& text : opt.sources) {
        const SourceSpec s = parseSourceOption(text);
        extraSources.push_back({s.x, s.y, s.discharge, "--source " + text});
    }
    Scene scene = endsWithJson(opt.input) ? io::loadScene(opt.input, opt.sets, extraSources)
                                          : io::sceneForDem(opt.input, opt.sets, extraSources);
    if (opt.gpu) scene.fluid.device = "gpu";
    if (opt.frames >= 0) {
        scene.time.frames = int(opt.frames);
        scene.time.seconds = -1.0;
    }
    if (opt.seconds > 0.0) scene.time.seconds = opt.seconds;
    if (!opt.imagery.empty()) scene.terrain.imagery = opt.imagery;  // as given: relative to the working directory
    if (!scene.terrain.imagery.empty() && scene.terrain.dem.empty())
        throw InputError("imagery raster '" + scene.terrain.imagery + "' lies on a DEM: it needs terrain.dem");
    const double frameDt = scene.time.frameDt;
    // The frame count in double first: 1e300 s must not overflow into a negative count.
    const double framesWanted = scene.time.seconds > 0.0 ? std::ceil(scene.time.seconds / frameDt - 1e-9)
                                                         : double(scene.time.frames);
    if (!(framesWanted <= 1e7))
        throw InputError(std::string(opt.seconds > 0.0 ? "--seconds " : "time.seconds ") +
                         readable(scene.time.seconds) + ": " + readable(framesWanted) + " frames of " +
                         readable(frameDt) + " s, more than the 10^7 a run may have");
    const long frames = long(framesWanted);

    int clickX = 0, clickY = 0;
    const bool clickGiven = parseClickOption(opt.click, opt.width, opt.height, clickX, clickY);
    if (opt.noSource)  // the scene's own sources go; --source still adds
        scene.sources.erase(std::remove_if(scene.sources.begin(), scene.sources.end(),
                                           [](const SourceSpec& s) { return s.label.rfind("--source", 0) != 0; }),
                            scene.sources.end());

    // Nothing lost: every output checked against every input and every other output, before the
    // DEM is read and before the first step (FileGuard.h).
    {
        io::RunFiles files;
        files.addInput(scene.path.empty() ? "DEM" : "scene", opt.input);
        files.addInput("terrain.dem", scene.terrain.dem);
        files.addInput("terrain.manning_raster", scene.terrain.manningRaster);
        files.addInput("terrain.imagery", scene.terrain.imagery);
        for (std::size_t i = 0; i < scene.sources.size(); ++i)
            files.addInput("sources[" + std::to_string(i) + "].hydrograph", scene.sources[i].hydrograph);
        for (const std::string& layer : opt.gis.sourceLayers) files.addInput("--sources", layer);
        for (const std::string& layer : opt.gis.gaugeLayers) files.addInput("--gauges", layer);
        if (!opt.statsPath.empty()) files.addOutput("--stats", opt.statsPath, {".json"});
        if (!opt.screenshotPath.empty()) files.addOutput("--screenshot", opt.screenshotPath, {".png"});
        if (!opt.video.empty()) files.addOutput("--video", opt.video, {".mp4"});
        if (!opt.recordDir.empty()) files.addOutputFolder("--record", opt.recordDir, "frame", ".png");
        app::declareGisOutputs(opt.gis, files);
        files.check();
    }
    if (!opt.video.empty()) viewer::requireFfmpeg("--video " + opt.video);  // before the run, not after it
    const bool recording = !opt.recordDir.empty() || !opt.video.empty();
    // A window when a display is present (unless --headless); off-screen rendering only when an
    // image is asked for (--screenshot) or a click needs a camera (--click); else no rendering at all.
    bool window = !opt.headless && viewer::displayAvailable();

    std::shared_ptr<const Heightfield> terrain =
        loadTerrain(scene, opt.gis, opt.quiet, !opt.noSource && opt.click.empty());
    // the draped image: read (and refused, exit 2) whether or not a frame is drawn
    std::shared_ptr<const io::ImageryOnGrid> imagery;
    if (terrain && !scene.terrain.imagery.empty())
        imagery = std::make_shared<const io::ImageryOnGrid>(io::readImageryOnto(scene.terrain.imagery, *terrain));
    // --source-lonlat: scene sources too (after --source), so the default radius sees them.
    for (const std::string& text : opt.gis.sourceLonLat) {
        if (!terrain)
            throw InputError("--source-lonlat " + text + ": a lon/lat source needs a DEM (the scene has no terrain)");
        SourceSpec s = io::sourceFromLonLat(text, *terrain);
        char at[80];
        std::snprintf(at, sizeof at, " (%.10g,%.10g in the DEM's CRS)", s.x, s.y);
        s.label = "--source-lonlat " + text + at;
        scene.sources.push_back(s);
    }
    // --sources: each point of a GIS layer, after --source-lonlat (the default radius sees them)
    std::vector<std::string> layerNotes;
    for (const std::string& layer : opt.gis.sourceLayers) {
        if (!terrain)
            throw InputError("--sources " + layer + ": a layer of points needs a DEM (the scene has no terrain)");
        for (SourceSpec& s : io::readSourcePoints(layer, *terrain, layerNotes)) scene.sources.push_back(std::move(s));
    }
    const SimulationConfig config = resolveConfig(scene, terrain.get());
    const bool onGpu = scene.fluid.device == "gpu";
    if (onGpu) {
        // What GpuSimulation does not do yet is refused before anything runs (GpuSimulation.h).
        const std::string why = "fluid.device gpu" + std::string(opt.gpu ? " (--gpu)" : "") + ": ";
        if (clickGiven && !window)
            throw InputError(why + "--click places a source in the window only (no --headless), or run it on the "
                                   "cpu device");
        if (!gpu::GpuSimulation::runsMethod(config.solver.method))
            throw InputError(why + "runs fluid.method wcsph and dfsph only, not '" + config.solver.method + "'");
        // the footprint measures the depth every frame from the particles, which are the GPU's
        if (scene.render.footprint != "none")
            throw InputError(why + "render.footprint '" + scene.render.footprint +
                             "' needs the particles on the CPU every frame; run it on the cpu device");
    }
    Simulation sim(config, terrain);

    for (std::size_t i = 0; i < scene.sources.size(); ++i) {
        const SourceSpec& spec = scene.sources[i];
        try {
            sim.addSource(spec);
        } catch (const InputError& e) {
            // a command-line source is named as it was typed; a scene's by its index
            if (spec.label.rfind("--source", 0) == 0) throw InputError(spec.label + ": " + e.what());
            throw InputError((scene.path.empty() ? std::string() : scene.path + ": ") + "sources[" +
                             std::to_string(i) + "]: " + e.what());
        }
    }
    // GIS outputs: every output path checked now, before anything runs or is printed.
    io::GisOutputOptions recorded = opt.gis;
    recorded.sceneGauges = scene.gauges;  // the scene's gauges[], first
    recorded.surfaceIso = renderIso(scene);
    app::GisRecorder gisRecorder(recorded, sim, terrain.get(), nullptr);
    gisRecorder.validatePaths();
    gisRecorder.checkGaugeBudget(frames);
    for (std::size_t i = 0; i < scene.blocks.size(); ++i)
        sim.addBlock(scene.blocks[i], (scene.path.empty() ? std::string() : scene.path + ": ") + "blocks[" +
                                          std::to_string(i) + "]");

    app::Progress progress(frames, !opt.quiet && app::stderrIsTerminal());
    // From here on Ctrl-C (SIGINT) and SIGTERM end the run after the step in flight and keep
    // every result for the time reached (Interrupt.h).
    app::installInterruptHandlers(opt.quiet);
    sim.setStopFlag(&app::stopRequested());
    std::vector<std::string> notes;
    auto note = [&](const std::string& text) {
        notes.push_back(text);
        if (!opt.quiet) progress.note(text);
    };
    for (const std::string& n : config.notes) note(n);
    for (const std::string& n : layerNotes) note(n);
    for (const std::string& n : gisRecorder.notes()) note(n);
    if (!scene.gauges.empty() && opt.gis.gaugeSeries.empty())
        note("the scene's " + std::to_string(scene.gauges.size()) + " gauge" + (scene.gauges.size() == 1 ? "" : "s") +
             " (gauges[]) record nothing: name --gauge-series FILE.csv to write them");
    if (imagery) note(imagery->note);
    if (terrain && terrain->frame.crsWkt.empty() && !terrain->frame.geographic && !scene.terrain.synthetic)
        notes.push_back(terrain->sourceName + " has no CRS: its units are taken as metres");
    if (terrain && terrain->hasBedRoughness()) {
        if (!config.contact.bed.enabled)
            note(terrain->bedRoughnessName + ": the bed friction is off (terrain.bed_friction none, or "
                 "fluid.method paper), so the roughness raster has no effect");
        const double covered = terrain->bedRoughnessCoverage();
        if (covered < 0.9995) {
            char text[96];
            std::snprintf(text, sizeof text, " covers %.1f %% of the DEM; terrain.manning_n (%g) elsewhere",
                          100.0 * covered, effectiveManningN(scene.terrain));
            note(terrain->bedRoughnessName + text);
        }
    }
    if (terrain && std::isnan(scene.terrain.seaLevel) && zeroNextToNodata(*terrain))
        note(terrain->sourceName + ": its lowest cells are exactly 0 m next to nodata, as where a sea was clipped "
             "to 0; --set terrain.sea_level=0 draws them as sea");
    // The default source at the DEM's centre, unless a click places one (--click) or --no-source
    // asks for none; in a window too, so that a bare DEM shows water from the first frame.
    auto defaultSource = [&]() {
        if (!sim.sources().empty() || !scene.blocks.empty() || !terrain || clickGiven || opt.noSource) return;
        float x, z;
        if (centreSource(*terrain, x, z)) {
            sim.addSourceLocal(x, z, config.defaultDischarge);
            const Emitter& e = sim.sources().back();
            char at[96];
            std::snprintf(at, sizeof at, "%.10g,%.10g", double(e.mapX), double(e.mapY));  // map units, as --source takes them
            note(std::string("no source given: one at the DEM's centre, ") + at + " (use --source X,Y[,Q] to place one)");
        }
    };
    defaultSource();
    for (const std::string& n : sim.takeNotes()) note(n);  // a source too faint to show, now

    if (opt.gis.any()) gisRecorder.onFrame(0, sim);  // the initial state (blocks at t = 0)

    // ---- run ----
    if (!opt.quiet) {
        std::fprintf(stderr, "gisfluid: %s, %ld frames of %.4g s, method %s, r = %.4g m, %zu source(s)\n",
                     terrain ? terrain->sourceName.c_str() : "box", frames, frameDt, sim.solver().name(),
                     double(config.particleRadius), sim.sources().size());
    }
    // What runs after every simulated frame, whichever loop drives the frames (the plain loop,
    // the off-screen viewer or the window): progress and notes now; outputs that sample the run
    // (GIS rasters, exports) add theirs here.
    std::vector<viewer::SimulationCallback::FrameHook> frameHooks;
    frameHooks.push_back([&](long f) {
        for (const std::string& n : sim.takeNotes()) note(n);
        progress.update(f, sim.time(), sim.particles().size(), f == frames);
    });
    // the gauges' last readings for the window's HUD, written on the solver's thread
    std::mutex gaugeTextMutex;
    std::string gaugeText;
    if (opt.gis.any())
        frameHooks.push_back([&](long f) {
            gisfluid::ScopedTimer timer(sim.stageMs().results);
            gisRecorder.onFrame(f, sim);
            if (gisRecorder.gauges().empty()) return;
            std::string text = "gauges";
            std::size_t shown = 0;
            for (const io::Gauge& g : gisRecorder.gauges()) {
                if (++shown > 4) {
                    text += "   +" + std::to_string(gisRecorder.gauges().size() - 4) + " more";
                    break;
                }
                char buf[64];
                if (g.depth > 0.f) std::snprintf(buf, sizeof buf, " %.3g m", double(g.depth));
                else std::snprintf(buf, sizeof buf, " dry");
                text += "   " + g.name.substr(0, 24) + buf;
            }
            std::lock_guard<std::mutex> lock(gaugeTextMutex);
            gaugeText = std::move(text);
        });
    if (opt.gis.checkpointEvery > 0)
        frameHooks.push_back([&](long f) {
            if (f % opt.gis.checkpointEvery == 0 && !app::stopRequested()) {
                gisfluid::ScopedTimer timer(sim.stageMs().results);
                gisRecorder.writeResults(sim);
            }
        });
    // Key o in the window: the GIS outputs named on the command line now, or, when none was
    // named, max depth, arrival and the flooded extent next to the scene (named after it),
    // accumulated from here on.
    io::GisOutputOptions saveOpts;
    std::unique_ptr<app::GisRecorder> saveRecorder;
    std::string saveElsewhere;  // the scene's folder, where it cannot be written (the outputs go to ./)
    long saveLastFrame = 0;  // the last frame run: saveRecorder samples the multiples of saveEvery
    const long saveEvery = windowRecordEvery(frameDt);
    // (not on the gpu device: sampling every frame would read its particles back every frame)
    if (window && terrain && !opt.gis.anyGrid() && !onGpu) {
        fs::path base(scene.path.empty() ? opt.input : scene.path);
        base = fs::absolute(base);
        // A scene on a read-only share (or a DEM in a folder of someone else's) still saves:
        // into the working folder, where key c's screenshots go, and the message says why.
        if (::access(base.parent_path().c_str(), W_OK) != 0 && ::access(".", W_OK) == 0) {
            saveElsewhere = base.parent_path().string();
            base = fs::absolute(base.filename());
        }
        base = base.parent_path() / base.stem();
        saveOpts.maxDepth = base.string() + "_max_depth.tif";
        saveOpts.arrival = base.string() + "_arrival.tif";
        saveOpts.extent = base.string() + "_extent.gpkg";
        saveRecorder = std::make_unique<app::GisRecorder>(saveOpts, sim, terrain.get(), nullptr);
        saveRecorder->onFrame(0, sim);
        // This recorder is the window's own (no output was named), so it samples the run every
        // kWindowRecordSeconds of simulated time, not every frame: its depth pass cost more than
        // the step (the WGS84 Jacksboro DEM at the defaults: 1.5 ms a frame against 0.5). Key o
        // records the frame it saves first.
        frameHooks.push_back([&](long f) {
            saveLastFrame = f;
            if (f % saveEvery != 0) return;
            gisfluid::ScopedTimer timer(sim.stageMs().results);
            saveRecorder->onFrame(f, sim);
        });
    }
    auto saveOutputs = [&](const Simulation& s) -> std::string {
        std::string names, where;  // where: why the default names are not beside the scene
        auto add = [&](const std::string& p) {
            if (!p.empty()) names += (names.empty() ? "" : ", ") + fs::absolute(p).string();
        };
        if (opt.gis.anyGrid() || !opt.gis.timeseries.empty() || !opt.gis.gaugeSeries.empty()) {
            gisRecorder.writeResults(s);
            for (const std::string* p : {&opt.gis.maxDepth, &opt.gis.arrival, &opt.gis.maxSpeed, &opt.gis.maxDv,
                                         &opt.gis.extent, &opt.gis.timeseries, &opt.gis.gaugeSeries})
                add(*p);
        } else if (!saveRecorder) {
            return "not saved: on the gpu device the window records GIS outputs only when they are named "
                   "(--max-depth, --arrival, --max-speed, --max-dv, --extent, --timeseries, --gauge-series)";
        } else {
            // the default names are checked as the named ones are: never over an input
            io::RunFiles files;
            files.addInput(scene.path.empty() ? "DEM" : "scene", opt.input);
            files.addInput("terrain.dem", scene.terrain.dem);
            files.addInput("terrain.manning_raster", scene.terrain.manningRaster);
            files.addInput("terrain.imagery", scene.terrain.imagery);
            files.addOutput("max depth", saveOpts.maxDepth, {".tif"});
            files.addOutput("arrival", saveOpts.arrival, {".tif"});
            files.addOutput("extent", saveOpts.extent, {".gpkg"});
            files.check();
            // the frame saved, where the sampling passed it over (a maximum and a first time:
            // recording a frame twice changes nothing)
            if (saveLastFrame % saveEvery != 0) saveRecorder->onFrame(saveLastFrame, s);
            saveRecorder->writeResults(s);
            add(saveOpts.maxDepth);
            add(saveOpts.arrival);
            add(saveOpts.extent);
            if (!saveElsewhere.empty()) where = "; the scene's folder " + saveElsewhere + " is not writable";
        }
        char t[64];
        std::snprintf(t, sizeof t, " (t = %.1f s)", s.time());
        return "saved " + names + t + where;
    };
    auto runHooks = [&](long f) {
        for (const auto& hook : frameHooks) hook(f);
    };

    viewer::ViewerSettings vs;
    vs.width = opt.width;
    vs.height = opt.height;
    vs.surface = viewer::surfaceModeFromName(scene.render.surface);
    vs.isoFraction = renderIso(scene);
    vs.cellSize = scene.render.cellSize;
    vs.imagery = imagery;
    if (terrain) vs.saveOutputs = saveOutputs;
    for (const io::Gauge& g : gisRecorder.gauges())
        vs.gauges.push_back({float(g.col) * terrain->dx(), float(g.row) * terrain->dz()});
    if (!gisRecorder.gauges().empty())
        vs.gaugeReadout = [&gaugeTextMutex, &gaugeText] {
            std::lock_guard<std::mutex> lock(gaugeTextMutex);
            return gaugeText;
        };
    // an image given is what the terrain shows, unless the roughness was asked for
    vs.imageryColours = imagery && scene.render.terrainColour != "roughness";
    vs.surfaceKernel = scene.render.surfaceKernel == "isotropic" ? SurfaceKernel::Isotropic : SurfaceKernel::Anisotropic;
    vs.verticalScale = scene.terrain.verticalScale;
    vs.roughnessColours = scene.render.terrainColour == "roughness";
    vs.footprint = scene.render.footprint == "max_depth";
    vs.depthMax = scene.render.depthMax;
    vs.waterColour = scene.render.waterColour == "speed" ? viewer::WaterColour::Speed : viewer::WaterColour::Depth;
    vs.seaLevel = scene.terrain.seaLevel;
    vs.frameDt = frameDt;
    vs.defaultDischarge = config.defaultDischarge;
    vs.view = opt.view == "dem" ? viewer::HomeView::Dem
              : opt.view == "sources" ? viewer::HomeView::Sources : viewer::HomeView::Auto;
    vs.title = "gisfluid: " + (scene.path.empty() ? opt.input : scene.path);
    vs.stop = &app::stopRequested();
    vs.quiet = opt.quiet;
    std::unique_ptr<viewer::ViewerApp> app;
    vs.gpuWater = onGpu && window;  // the window draws the GPU run's buffers (GpuWindow.h)
    if (window) {
        try {
            app = std::make_unique<viewer::ViewerApp>(sim, vs);
        } catch (const std::exception& e) {
            note(std::string("no window (") + e.what() + "): running headless");
            window = false;
        }
    }
    long framesRun = frames;
    std::unique_ptr<gpu::ComputeContext> gpuContext;
    std::unique_ptr<gpu::GpuSimulation> gpuSim;
    std::unique_ptr<gpu::GpuSurface> gpuSurface;
    std::uint64_t gpuReadbacks = 0;  // particle read-backs of a GPU run (stats gpu.readbacks)
    app::GpuRun gpuWindowRun;  // fluid.device gpu in the window: made when the window opens
    if (window) {
        // Until the window is closed, unless --frames or --seconds bound the run.
        const long maxFrames = opt.frames >= 0 ? frames : -1;
        const double maxSeconds = opt.seconds > 0.0 ? scene.time.seconds : -1.0;
        std::unique_ptr<app::GpuWindowSolver> gpuWindow;
        if (onGpu) {
            // the GPU run advanced by the window's update traversal (GpuWindow.h); after each
            // frame what the headless GPU run does after one: the GIS outputs named read the
            // particles back once, else only the progress
            const bool sampled = opt.gis.any() || opt.gis.checkpointEvery > 0;
            app::GpuWindowSettings ws;
            ws.config = config;
            ws.terrain = terrain;
            ws.frameDt = frameDt;
            ws.maxFrames = maxFrames;
            ws.maxSeconds = maxSeconds;
            ws.quiet = opt.quiet;
            ws.timePasses = !opt.statsPath.empty();
            ws.surface = vs.surface == viewer::SurfaceMode::Mesh;
            if (ws.surface) ws.surfaceSettings = viewer::surfaceSettings(sim, vs.isoFraction, vs.cellSize, vs.surfaceKernel);
            auto afterFrame = [&, sampled](long f) {
                if (sampled) {
                    gpuWindowRun.sim->mirrorToHost();
                    runHooks(f);
                } else {
                    for (const std::string& n : sim.takeNotes()) note(n);
                    progress.update(f, gpuWindowRun.sim->time(), gpuWindowRun.sim->size(), f == frames);
                }
            };
            gpuWindow = std::make_unique<app::GpuWindowSolver>(gpuWindowRun, sim, ws, afterFrame, note);
            app->setWindowSolver(gpuWindow.get());
        } else {
            for (const auto& hook : frameHooks) app->simulation().addFrameHook(hook);
        }
        if (clickGiven) app->queueClick(clickX, clickY);
        // the window's drawn frames, at most 30 a wall second on the cpu device (each one on
        // the gpu device's, one simulated frame a drawn frame): a video of them plays at 30
        if (recording)
            app->startRecording(opt.recordDir, opt.video, opt.recordEvery, viewer::ViewerApp::kWindowFramesPerSecond);
        app->runWindow(maxFrames, maxSeconds, opt.screenshotPath);
        app->stopRecording();
        framesRun = gpuWindow ? gpuWindow->framesAdvanced() : app->simulation().framesAdvanced();
        if (gpuWindow) {
            app->setWindowSolver(nullptr);
            gpuContext = std::move(gpuWindowRun.context);
            gpuSim = std::move(gpuWindowRun.sim);
            gpuSurface = std::move(gpuWindowRun.surface);
            gpuContext->makeCurrent();
            gpuReadbacks = gpuSim->readbacks();  // the window's frames'; not the final state's below
            gpuSim->mirrorToHost();              // the final state, for the outputs and the stats
        }
        if (!opt.quiet && app->windowSeconds() > 0.0)
            std::printf("gisfluid: window: %ld frames drawn in %.3g s (%.3g FPS) while the simulation ran %ld frames\n",
                        app->windowFramesDrawn(), app->windowSeconds(),
                        double(app->windowFramesDrawn()) / app->windowSeconds(), framesRun);
    } else if (onGpu) {
        // The blocks as the CPU filled them, uploaded; every step on the GPU from here. With
        // --screenshot, --record or --video the solver's context shares its buffers with the
        // viewer's (GpuWater.h), and the images are drawn from them: no particle comes back to
        // the CPU for them.
        // The images' drawing context is the one the passes' context can share with: EGL on the
        // device ComputeContext's Auto rule would take (a hardware renderer), or on any EGL
        // device when GISFLUID_GPU_CONTEXT=egl asks; else OSMesa (llvmpipe), as the cpu device's.
        const bool image = !opt.screenshotPath.empty() || recording;
        if (image) {
            vs.offscreen = true;
            vs.gpuWater = true;
            gpu::ComputeContext::Kind wanted = gpu::ComputeContext::Kind::Auto;
            try {
                wanted = gpu::ComputeContext::requestedKind();
            } catch (const gpu::GpuError& e) {
                throw InputError(std::string("fluid.device gpu: ") + e.what());
            }
            if (wanted == gpu::ComputeContext::Kind::Egl) {
                vs.offscreenEgl = true;
            } else if (wanted == gpu::ComputeContext::Kind::Auto) {
                try {
                    viewer::OffscreenContext probe(16, 16, viewer::OffscreenContext::Kind::Egl, true);
                    vs.offscreenEgl = vs.offscreenHardwareOnly = true;
                } catch (const std::runtime_error&) {
                    // no hardware EGL device: the images and the passes on OSMesa's llvmpipe
                }
            }
            try {
                app = std::make_unique<viewer::ViewerApp>(sim, vs);
            } catch (const InputError&) {
                throw;
            } catch (const std::runtime_error& e) {
                if (!vs.offscreenEgl) throw;
                throw InputError(std::string("fluid.device gpu: the images' EGL drawing context") +
                                 (wanted == gpu::ComputeContext::Kind::Egl ? " (GISFLUID_GPU_CONTEXT=egl)" : "") +
                                 ": " + e.what());
            }
            app->simulation().setAutoAdvance(false);  // the CPU simulation stays as filled
        }
        Particles filled;  // the blocks, before they move to the GPU: the host shows them to the image
        if (image) filled = sim.particles();
        try {
            viewer::OffscreenContext* draw = image ? app->offscreen() : nullptr;
            gpuContext = !image ? std::make_unique<gpu::ComputeContext>()
                         : vs.offscreenEgl
                             ? std::make_unique<gpu::ComputeContext>(
                                   gpu::ComputeContext::ShareEgl{draw->eglDisplay(), draw->eglContext(), draw->eglConfig()})
                             : std::make_unique<gpu::ComputeContext>(gpu::ComputeContext::ShareOsMesa{draw->handle()});
            // the scene's sources stay on the CPU Simulation and emit into the GPU's; its blocks move there
            gpuSim = std::make_unique<gpu::GpuSimulation>(*gpuContext, config, terrain, sim);
            if (image && vs.surface == viewer::SurfaceMode::Mesh) {
                // the scene's render.surface_kernel, as the CPU device's (GpuSurface.h)
                gpuSurface = std::make_unique<gpu::GpuSurface>(
                    *gpuContext, viewer::surfaceSettings(sim, vs.isoFraction, vs.cellSize, vs.surfaceKernel),
                    terrain.get(), sim.particleRadius());
            }
        } catch (const gpu::GpuError& e) {
            throw InputError(std::string("fluid.device gpu: ") + e.what());
        }
        if (!opt.quiet)
            note(std::string("fluid.device gpu: ") + gpuContext->renderer() + " (" + gpuContext->kind() + ")" +
                 (image ? std::string(", images drawn through ") + app->offscreen()->kind() : std::string()));
        // --stats times the passes on the GPU (GL_TIMESTAMP queries, GpuProfiler.h); without
        // it nothing is timed and no query is made
        if (!opt.statsPath.empty() && !gpuContext->profiler().enable(true))
            note("--stats: the GPU passes are not timed (" + gpuContext->profiler().unavailableReason() + ")");
        framesRun = 0;
        const bool sampled = opt.gis.any() || opt.gis.checkpointEvery > 0;
        if (image)
            app->setDeviceLabel(std::string("gpu: ") + gpuContext->renderer() + ", " + gpuContext->kind() +
                                "; draw " + app->offscreen()->kind());
        if (recording) {
            // as on the cpu device: the start view (or the scene's), a video in real time
            app->startRecording(opt.recordDir, opt.video, opt.recordEvery,
                                std::clamp(1.0 / (frameDt * double(opt.recordEvery)), 1.0, 120.0));
            // the host holds the blocks as filled between the GIS outputs' read-backs: the
            // drawable's bound covers them
            if (!sampled) sim.loadState(filled, sim.counters());
        }
        for (long f = 1; f <= frames && !app::stopRequested(); ++f) {
            gpuSim->advance(frameDt);
            if (sampled) {
                // a frame the GIS outputs record reads the particles back, once
                gpuSim->mirrorToHost();
                runHooks(f);
            } else {
                for (const std::string& n : sim.takeNotes()) note(n);
                progress.update(f, gpuSim->time(), gpuSim->size(), f == frames);
            }
            framesRun = f;
            if (recording && f % opt.recordEvery == 0) {
                // drawn from the GPU's buffers (its surface extracted there), no read-back
                app::drawGpuWater(*app, *gpuContext, *gpuSim, gpuSurface.get(), sim, f, note);
                app->renderFrame();
                app->recordFrame();
                gpuContext->makeCurrent();  // the next steps' passes, after the viewer's context
            }
        }
        if (recording) app->stopRecording();  // Ctrl-C too: what was recorded is kept
        if (!opt.screenshotPath.empty()) {
            // the host holds the blocks as filled (or the last recorded frame's water): the
            // drawable's bound covers them; the image itself needs no read-back
            if (!sampled) sim.loadState(filled, sim.counters());
            app::drawGpuWater(*app, *gpuContext, *gpuSim, gpuSurface.get(), sim, framesRun, note);
            if (vs.view == viewer::HomeView::Auto) {
                // on the water where it is now: a strided sample of 4096 positions from the GPU
                // (the particles themselves are not read back); no water, the start view
                std::vector<float> sx, sy, sz;
                gpuContext->makeCurrent();
                gpuSim->positionSample(4096, sx, sy, sz);
                if (!app->focusOn(sx, sy, sz)) app->focusOnWater();
            }
            app->renderFrame();
            app->writeScreenshot(opt.screenshotPath);
        }
        gpuReadbacks = gpuSim->readbacks();  // the run's and the image's; not the final state's below
        gpuSim->mirrorToHost();              // the final state, for the outputs and the stats
    } else if (!opt.screenshotPath.empty() || clickGiven || recording) {
        // Off-screen: draw the first frame only when a click needs the camera, the last only for
        // the screenshot, and the recorded frames (--record, --video); the frames between are
        // simulated without drawing (no surface built).
        vs.offscreen = true;
        app = std::make_unique<viewer::ViewerApp>(sim, vs);
        viewer::SimulationCallback& driver = app->simulation();
        driver.setAutoAdvance(false);
        for (const auto& hook : frameHooks) driver.addFrameHook(hook);
        if (clickGiven) app->click(clickX, clickY);
        // a video plays the simulation in real time (one recorded frame per every x frame_dt)
        if (recording)
            app->startRecording(opt.recordDir, opt.video, opt.recordEvery,
                                std::clamp(1.0 / (frameDt * double(opt.recordEvery)), 1.0, 120.0));
        framesRun = 0;
        for (long f = 1; f <= frames && !app::stopRequested(); ++f) {
            driver.advanceFrame();
            framesRun = f;
            if (recording && f % opt.recordEvery == 0) {
                app->renderFrame();
                app->recordFrame();
            }
        }
        if (recording) app->stopRecording();  // Ctrl-C too: what was recorded is kept
        if (!opt.screenshotPath.empty()) {
            if (vs.view == viewer::HomeView::Auto) app->focusOnWater();
            app->renderFrame();
            app->writeScreenshot(opt.screenshotPath);
        }
    } else {
        framesRun = 0;
        for (long f = 1; f <= frames && !app::stopRequested(); ++f) {
            sim.advance(frameDt);
            runHooks(f);  // a frame cut short by Ctrl-C is still recorded: the state reached
            framesRun = f;
        }
    }
    const int signal = app::stopSignal();
    // Stopped before the end: by a signal, or by closing the window before --frames / --seconds.
    const bool interrupted = signal != 0 || (window && ((opt.frames >= 0 && framesRun < frames) ||
                                                        (opt.seconds > 0.0 && sim.time() < scene.time.seconds - 1e-9)));
    progress.finish();
    if (opt.gis.any()) gisRecorder.finish(sim);
    const double wall = progress.elapsedSeconds();
    SimulationCounters c = sim.counters();
    std::size_t particleCount = sim.particles().size();
    if (gpuSim) {
        // The GPU run's counters, per step as the CPU's: below_terrain from its guard pass,
        // nan_particles from its removal pass (remove_flag.comp); a non-finite particle still in
        // the final state (none is expected: the removal runs each step) is counted as well.
        gpuContext->makeCurrent();  // after an image the viewer's context is current
        c = gpuSim->counters();
        const Particles& p = sim.particles();  // the GPU's, mirrored after the last frame
        particleCount = p.size();
        for (std::size_t i = 0; i < p.size(); ++i)
            if (!std::isfinite(p.x[i] + p.y[i] + p.z[i] + p.vx[i] + p.vy[i] + p.vz[i])) ++c.nanParticles;
    }

    if (!opt.statsPath.empty()) {
        if (gpuSim && gpuContext->profiler().enabled()) {
            // the GPU run's stage times (its passes, GpuSimulation::stageOfPass) where runStats
            // reads the CPU's; render stays the viewer's
            gpuContext->profiler().collect();
            StageTimes st = gpu::GpuSimulation::stageTimes(gpuContext->profiler().passes());
            st.render = sim.stageMs().render;
            st.results = sim.stageMs().results;
            sim.stageMs() = st;
        }
        io::RunInfo info;
        info.frames = framesRun;
        if (app && app->fluid()) info.surfaceTriangles = app->fluid()->triangles();
        if (app && app->gpuFluid()) info.surfaceTriangles = app->gpuFluid()->triangles();
        if (app) info.depthRampTop = app->depthRampTop();
        info.wallSeconds = wall;
        info.scenePath = scene.path;
        info.description = scene.description;
        info.notes = notes;
        info.interrupted = interrupted;
        if (window && app) {
            info.windowFrames = app->windowFramesDrawn();
            info.windowSeconds = app->windowSeconds();
            if (app->firstFrameAt().time_since_epoch().count() != 0)
                info.firstFrameSeconds = std::chrono::duration<double>(app->firstFrameAt() - g_started).count();
        }
        info.interruptedBy = signal == SIGINT ? "SIGINT" : signal == SIGTERM ? "SIGTERM" : interrupted ? "window closed" : "";
        nlohmann::json stats = io::runStats(sim, info);
        stats["fluid"] = {{"device", onGpu ? "gpu" : "cpu"}};
        if (!opt.gis.extent.empty()) {
            const auto& e = gisRecorder.extentWritten();
            stats["flood_extent"] = {{"polygons", e.polygons}, {"cells", e.cells}, {"area_m2", e.areaM2}};
        }
        if (!gisRecorder.gauges().empty()) {
            nlohmann::json gauges = nlohmann::json::array();
            for (const io::Gauge& g : gisRecorder.gauges())
                gauges.push_back({{"name", g.name}, {"x", g.mapX}, {"y", g.mapY}, {"col", g.col}, {"row", g.row},
                                  {"ground_m", g.ground}, {"max_depth_m", g.maxDepth}, {"max_speed_m_s", g.maxSpeed},
                                  {"first_wet_s", g.firstWet >= 0.0 ? nlohmann::json(g.firstWet) : nlohmann::json()}});
            stats["gauges"] = gauges;
        }
        if (gpuSim) {
            // the keys runStats reads from the (idle) CPU simulation, from the GPU's run instead
            stats["particles"] = particleCount;
            stats["emitted"] = c.emitted;
            stats["guard_corrections"] = c.guardCorrections;
            stats["below_terrain"] = c.belowTerrain;
            stats["nan_particles"] = c.nanParticles;
            stats["max_density_ratio"] = c.maxDensityRatio;
            stats["max_speed_m_s"] = c.maxSpeed;
            stats["steps"] = c.steps;
            stats["sim_time_s"] = c.simTime;
            stats["dt_min_s"] = std::isfinite(c.dtMin) ? c.dtMin : 0.0;
            stats["dt_max_s"] = c.dtMax;
            for (int i = 0; i < int(StepLimit::Count); ++i) stats["step_limits"][stepLimitName(StepLimit(i))] = c.stepLimits[i];
            stats["acceleration_clamps"] = c.accelerationClamps;
            stats["speed_clamps"] = c.speedClamps;
            stats["frames_cut"] = c.framesCut;
            stats["neighbor_search"] = "gpu hashed grid";
            stats["gpu"] = {{"renderer", gpuContext->renderer()}, {"context", gpuContext->kind()},
                            {"readbacks", gpuReadbacks}, {"inlet_reads", gpuSim->inletReadBacks()},
                            {"position_samples", gpuSim->positionSamples()}, {"reorders", gpuSim->reorders()},
                            {"list_builds", gpuSim->wcsphListBuilds()}, {"list_steps", gpuSim->wcsphListSteps()}};
            // the images' drawing context (headless): "egl" | "osmesa", and its renderer; the
            // window's is its GLX context's (gpu.context glx)
            if (app && app->offscreen()) {
                stats["gpu"]["draw_context"] = app->offscreen()->kind();
                stats["gpu"]["draw_renderer"] = app->offscreen()->renderer();
            }
            // the passes' GPU time per pass (collected above; stage_ms has them by stage)
            gpu::GpuProfiler& prof = gpuContext->profiler();
            nlohmann::json passMs = nlohmann::json::object(), passCalls = nlohmann::json::object();
            for (const gpu::PassTime& p : prof.totals()) {
                passMs[p.name] = p.ms;
                passCalls[p.name] = p.calls;
            }
            stats["gpu_pass_ms"] = passMs;
            stats["gpu_pass_calls"] = passCalls;
            stats["gpu"]["timed"] = prof.enabled();
            stats["gpu"]["timestamp_bits"] = prof.counterBits();
        }
        io::writeFileAtomically(opt.statsPath, stats.dump(2) + "\n");
    }
    if (!opt.quiet && interrupted)
        std::printf("gisfluid: interrupted at t = %.4g s (%s), frame %ld of %ld; the results are written for that time\n",
                    c.simTime, signal == SIGINT ? "SIGINT" : signal == SIGTERM ? "SIGTERM" : "window closed",
                    framesRun, frames);
    if (!opt.quiet) {
        std::printf("gisfluid: %ld frames, %.3g s simulated in %.3g s wall, %llu steps (dt %.3g .. %.3g s)\n",
                    framesRun, c.simTime, wall, static_cast<unsigned long long>(c.steps),
                    std::isfinite(c.dtMin) ? c.dtMin : 0.0, c.dtMax);
        std::printf("  particles %zu (emitted %llu, left the DEM %llu, drained into nodata %llu)\n",
                    particleCount, static_cast<unsigned long long>(c.emitted),
                    static_cast<unsigned long long>(c.removedOutside),
                    static_cast<unsigned long long>(c.removedNodata));
        std::printf("  volume emitted %.4g m^3 of %.4g m^3 scheduled; max density %.3f rho0, max speed %.3g m/s\n",
                    c.emittedVolume, c.scheduledVolume, c.maxDensityRatio, c.maxSpeed);
        std::printf("  below terrain %llu, guard corrections %llu, non-finite %llu\n",
                    static_cast<unsigned long long>(c.belowTerrain),
                    static_cast<unsigned long long>(c.guardCorrections),
                    static_cast<unsigned long long>(c.nanParticles));
        // where the results went (the numbered exports: their first name's pattern)
        const std::pair<const char*, const std::string*> written[] = {
            {"max depth", &opt.gis.maxDepth}, {"arrival", &opt.gis.arrival}, {"max speed", &opt.gis.maxSpeed},
            {"max d v", &opt.gis.maxDv}, {"extent", &opt.gis.extent}, {"time series", &opt.gis.timeseries},
            {"gauges", &opt.gis.gaugeSeries},
            {"particles", &opt.gis.exportParticles}, {"mesh", &opt.gis.exportMesh}};
        for (const auto& [what, path] : written) {
            if (path->empty()) continue;
            std::printf("  %s: %s", what, path->c_str());
            if (path == &opt.gis.extent) {
                const auto& e = gisRecorder.extentWritten();
                std::printf(" (%zu polygon%s, %zu cells, %.4g m^2 ever wet)", e.polygons, e.polygons == 1 ? "" : "s",
                            e.cells, e.areaM2);
            }
            if (path == &opt.gis.gaugeSeries) {
                // the deepest gauge, as a hydrograph's peak is read off first
                const io::Gauge* deepest = nullptr;
                for (const io::Gauge& g : gisRecorder.gauges())
                    if (!deepest || g.maxDepth > deepest->maxDepth) deepest = &g;
                const std::size_t n = gisRecorder.gauges().size();
                if (deepest)
                    std::printf(" (%zu gauge%s; deepest %s, %.3g m)", n, n == 1 ? "" : "s", deepest->name.c_str(),
                                double(deepest->maxDepth));
            }
            if ((path == &opt.gis.exportParticles || path == &opt.gis.exportMesh) && opt.gis.every > 0)
                std::printf(" (numbered, every %d frames)", opt.gis.every);
            std::printf("\n");
        }
        if (!opt.statsPath.empty()) std::printf("  stats: %s\n", opt.statsPath.c_str());
        if (!opt.screenshotPath.empty()) std::printf("  screenshot: %s\n", opt.screenshotPath.c_str());
    }
    std::fflush(stdout);
    return signal != 0 ? 128 + signal : 0;  // 130 / 143, as shells expect
}

}  // namespace

int main(int argc, char** argv) {
    g_started = std::chrono::steady_clock::now();
    io::reexecWithPassiveOpenMp(argv);  // OpenMP threads wait passively (PassiveOpenMp.h)
    CLI::App cli{"gisfluid: SPH water over real terrain (Wang et al. 2012), headless or in a window"};
    Options opt;
    cli.add_option("input", opt.input, "a scene (.json) or a DEM raster (GeoTIFF, ASCII grid, HGT, ...)")
        ->required();
    cli.add_flag("--headless", opt.headless, "off-screen, no window");
    cli.add_flag("--gpu", opt.gpu, "run the steps on the GPU (fluid.device gpu; wcsph)");
    cli.add_option("--frames", opt.frames, "frames to run (default: the scene's time.frames)")
        ->check(CLI::Range(0L, 10000000L));
    cli.add_option("--seconds", opt.seconds, "simulated seconds to run (instead of --frames)")
        ->check(app::finitePositive(1e12));
    cli.add_option("--source", opt.sources, "a fluid source at DEM-CRS X,Y with discharge Q m^3/s")
        ->type_name("X,Y[,Q]")
        ->allow_extra_args(false);
    cli.add_option("--set", opt.sets, "override a scene field, e.g. fluid.stiffness=1e6")
        ->type_name("KEY=VALUE")
        ->allow_extra_args(false);
    cli.add_option("--stats", opt.statsPath, "write a JSON run summary here")->type_name("FILE.json");
    cli.add_flag("-q,--quiet", opt.quiet, "no progress, notes or summary");
    app::addGisOutputOptions(cli, opt.gis);
    cli.add_option("--screenshot", opt.screenshotPath, "write the last frame here (off-screen when headless)")
        ->type_name("FILE.png");
    cli.add_option("--click", opt.click, "a left click at window pixel PX,PY (origin top left), after the first frame")
        ->type_name("PX,PY");
    cli.add_option("--width", opt.width, "window / image width in pixels (default 1280)")
        ->check(CLI::Range(16, 8192));
    cli.add_option("--height", opt.height, "window / image height in pixels (default 720)")
        ->check(CLI::Range(16, 8192));
    cli.add_option("--view", opt.view, "where the camera starts: auto (the whole DEM; a headless screenshot looks at the water), dem, sources (centred on the sources, at the water's scale)")
        ->check(CLI::IsMember({"auto", "dem", "sources"}));
    cli.add_option("--record", opt.recordDir,
                   "write every recorded frame as DIR/frame_000001.png, ... (the folder is created; off-screen when headless)")
        ->type_name("DIR");
    cli.add_option("--record-every", opt.recordEvery, "record every N-th frame (default 1)")
        ->check(CLI::Range(1L, 1000000L));
    cli.add_option("--imagery", opt.imagery, "drape this raster (1, 3 or 4 bands, any CRS) on the terrain (terrain.imagery)")
        ->type_name("FILE");
    cli.add_option("--video", opt.video, "pipe the recorded frames to ffmpeg into this MP4 (H.264, or MPEG-4)")
        ->type_name("FILE.mp4");
    cli.add_flag("--no-source", opt.noSource,
                 "no fluid source from the scene and none at the DEM's centre (click to place one); --source still adds");
    try {
        cli.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return cli.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return cli.exit(e);
    } catch (const CLI::ParseError& e) {
        std::fprintf(stderr, "gisfluid: %s (see --help)\n", e.what());
        return 2;
    }
    // An output option given an empty path is a mistake, not "no output" (CLI11 stores "").
    for (const char* name : {"--stats", "--screenshot", "--record", "--video", "--imagery", "--max-depth", "--arrival", "--max-speed", "--max-dv",
                             "--timeseries", "--export-particles", "--export-mesh", "--region", "--click"}) {
        if (cli.count(name) > 0) {
            const std::string value = cli.get_option(name)->as<std::string>();
            if (value.empty()) {
                std::fprintf(stderr, "gisfluid: %s: empty value (a file name or value is needed)\n", name);
                return 2;
            }
        }
    }
    try {
        return run(opt);
    } catch (const InputError& e) {
        std::fprintf(stderr, "gisfluid: %s\n", e.what());
        return 2;
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "gisfluid: out of memory for %s; use a larger fluid.particle_radius or a smaller DEM\n",
                     opt.input.c_str());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "gisfluid: internal error: %s\n", e.what());
        return 1;
    }
}
