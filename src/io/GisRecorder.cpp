/// @file GisRecorder.cpp
/// Per-cell results over a run, the time series and the exports (see GisRecorder.h).
#include "gisfluid/io/GisRecorder.h"
#include "gisfluid/io/FloodExtent.h"
#include "gisfluid/io/NumberList.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

#include "gisfluid/core/Error.h"
#include "gisfluid/io/LonLat.h"
#include "gisfluid/io/MeshExport.h"
#include "gisfluid/io/OutputFile.h"
#include "gisfluid/io/FileGuard.h"
#include "gisfluid/io/RasterWriter.h"
#include "gisfluid/io/SourcePoints.h"

namespace gisfluid::io {

namespace {

std::string fmt(double v, int precision = 9) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    return buf;
}

}  // namespace

void parseRegion(const std::string& text, double out[4]) {
    const std::string what = "--region " + text;
    const std::vector<double> v =
        parseNumberList(text, what, "four numbers MINX,MINY,MAXX,MAXY in the DEM's CRS", 4, 4);
    if (!(v[0] < v[2]) || !(v[1] < v[3]))
        throw InputError(what + ": empty box (need MINX < MAXX and MINY < MAXY)");
    for (int i = 0; i < 4; ++i) out[i] = v[std::size_t(i)];
}

void applyRegion(const GisOutputOptions& opt, DemReadOptions& options) {
    if (opt.region.empty()) return;
    parseRegion(opt.region, options.region);
    options.hasRegion = true;
    options.regionName = "--region " + opt.region;
}

void addLonLatSources(const GisOutputOptions& opt, Simulation& sim) {
    for (const std::string& text : opt.sourceLonLat) {
        const std::string what = "--source-lonlat " + text;
        if (!sim.terrain())
            throw InputError(what + ": a lon/lat source needs a DEM (the scene has no terrain)");
        const SourceSpec s = sourceFromLonLat(text, *sim.terrain());
        try {
            sim.addSource(s);
        } catch (const InputError& e) {
            throw InputError(what + " (" + fmt(s.x, 10) + "," + fmt(s.y, 10) + " in the DEM's CRS): " + e.what());
        }
    }
}

GisRecorder::GisRecorder(const GisOutputOptions& opt, const Simulation& sim,
                         const Heightfield* terrain, const MarchingCubesSettings* surface)
    : m_opt(opt), m_terrain(terrain) {
    const float r = sim.particleRadius();
    m_wetDepth = opt.wetDepth > 0.0 ? float(opt.wetDepth) : 0.5f * r;
    if (surface) {
        m_mcSettings = *surface;
    } else {
        m_mcSettings.cellSize = r;
        m_mcSettings.supportRadius = sim.supportRadius();
        m_mcSettings.particleMass = sim.particleMass();
        m_mcSettings.isoDensity = float(opt.surfaceIso) * sim.restDensity();
    }
    if (m_terrain && (opt.anyGrid() || !opt.timeseries.empty())) {
        m_grid = std::make_unique<DepthGrid>(*m_terrain);
        const std::size_t n = std::size_t(m_terrain->cols()) * std::size_t(m_terrain->rows());
        // the extent is the cells --arrival marks wet, with their largest depths: it shares the
        // two rasters' accumulators
        if (!opt.maxDepth.empty() || !opt.extent.empty()) m_maxDepth.assign(n, 0.f);
        if (!opt.arrival.empty() || !opt.extent.empty()) m_arrival.assign(n, -1.f);
        if (!opt.maxSpeed.empty()) m_maxSpeed.assign(n, 0.f);
        if (!opt.maxDv.empty()) m_maxDv.assign(n, 0.f);
    }
    if (!opt.timeseries.empty())
        m_csv = "time_s,particles,water_volume_m3,wetted_area_m2,inflow_volume_m3,outflow_volume_m3\n";
    // the scene's own gauges are recorded only where a series is named (a scene is run many ways);
    // the command line's ask for one
    const bool gaugesGiven = !opt.gauges.empty() || !opt.gaugeLayers.empty();
    if (gaugesGiven && opt.gaugeSeries.empty())
        throw InputError(std::string(opt.gauges.empty() ? "--gauges " + opt.gaugeLayers.front() : "--gauge " + opt.gauges.front()) +
                         ": no --gauge-series FILE.csv to write what the gauges record");
    if (!opt.gaugeSeries.empty() && !gaugesGiven && opt.sceneGauges.empty())
        throw InputError("--gauge-series " + opt.gaugeSeries + ": no gauge to record (--gauge X,Y[,NAME], --gauges FILE or the scene's gauges[])");
    if (!opt.gaugeSeries.empty() && !m_terrain)
        throw InputError("--gauge-series " + opt.gaugeSeries + ": gauges lie on the DEM's cells; the scene has no terrain");
    if (m_terrain && !opt.gaugeSeries.empty()) {
        if (!m_grid) m_grid = std::make_unique<DepthGrid>(*m_terrain);
        std::unordered_set<std::string> names;            // the gauges' names so far
        std::unordered_map<std::string, int> nextCount;   // a name given again: its next count
        auto add = [&](double x, double y, std::string name, const std::string& what) {
            const MapFrame& f = m_terrain->frame;
            int col, row;
            if (!m_terrain->nearestNode(f.localX(x), f.localZ(y), col, row)) {
                const double x0 = f.mapX(0.0), x1 = f.mapX(m_terrain->extentX()), y0 = f.mapY(0.0),
                             y1 = f.mapY(m_terrain->extentZ());
                throw InputError(what + ": lies outside the DEM (its cells' centres span x " + fmt(std::min(x0, x1), 10) +
                                 " .. " + fmt(std::max(x0, x1), 10) + ", y " + fmt(std::min(y0, y1), 10) + " .. " +
                                 fmt(std::max(y0, y1), 10) + ")");
            }
            if (!m_terrain->nodeValid(col, row)) throw InputError(what + ": lies over nodata in " + m_terrain->sourceName);
            if (m_gauges.size() >= kMaxSourcePoints)
                throw InputError(what + ": more than " + std::to_string(kMaxSourcePoints) + " gauges");
            Gauge g;
            // a name in a CSV header: no comma, quote or line break in it
            for (char& c : name)
                if (c == ',' || c == '"' || c == '\n' || c == '\r') c = ' ';
            if (name.size() > 80) {  // at most 80 bytes, not cutting a UTF-8 character
                std::size_t n = 80;
                while (n > 0 && (static_cast<unsigned char>(name[n]) & 0xC0) == 0x80) --n;
                name.resize(n);
            }
            g.name = name.empty() ? "gauge " + std::to_string(m_gauges.size() + 1) : name;
            // one column a gauge: a name given twice gets its count ("weir (2)"), as a CSV reader
            // keys the columns by name (a set of the names and each name's next count: a layer
            // of 10 000 gauges all named alike stays linear)
            if (!names.insert(g.name).second) {
                int& k = nextCount.try_emplace(g.name, 2).first->second;
                while (!names.insert(g.name + " (" + std::to_string(k) + ")").second) ++k;
                g.name += " (" + std::to_string(k++) + ")";
            }
            g.mapX = x;
            g.mapY = y;
            g.col = col;
            g.row = row;
            g.ground = m_terrain->node(col, row);
            m_gauges.push_back(g);
        };
        for (std::size_t i = 0; i < opt.sceneGauges.size(); ++i)
            add(opt.sceneGauges[i].x, opt.sceneGauges[i].y, opt.sceneGauges[i].name, "gauges[" + std::to_string(i) + "]");
        for (const std::string& text : opt.gauges) {
            double x, y;
            std::string name;
            parseGauge(text, x, y, name);
            add(x, y, name, "--gauge " + text);
        }
        for (const std::string& layer : opt.gaugeLayers)
            forEachLayerPoint("--gauges", layer, *m_terrain, kMaxSourcePoints, m_notes, [&](const LayerPoint& p) {
                add(p.x, p.y, p.text({"name", "label"}), p.where);
            });
        m_gaugeCsv = "time_s";
        for (const Gauge& g : m_gauges) m_gaugeCsv += "," + g.name + " depth_m," + g.name + " level_m," + g.name + " speed_m_s";
        m_gaugeCsv += "\n";
    }
}

void GisRecorder::checkGaugeBudget(long frames) const {
    if (m_gauges.empty()) return;
    const double bytes = double(m_gauges.size()) * (double(std::max(0L, frames)) + 1.0) * kGaugeBytesPerRow;
    if (bytes > kMaxGaugeSeriesBytes)
        throw InputError("--gauge-series " + m_opt.gaugeSeries + ": " + std::to_string(m_gauges.size()) + " gauges over " +
                         std::to_string(frames) + " frames would hold about " + fmt(bytes / (1024.0 * 1024.0 * 1024.0), 3) +
                         " GiB, more than the 1 GiB a series may (it is written whole, atomically); record fewer gauges or "
                         "frames");
}

void parseGauge(const std::string& text, double& x, double& y, std::string& name) {
    const std::string what = "--gauge " + text;
    // X,Y then the name: the name may hold anything but is not a number list
    std::size_t second = text.find(',');
    if (second != std::string::npos) second = text.find(',', second + 1);
    const std::vector<double> v = parseNumberList(text.substr(0, second), what, "X,Y or X,Y,NAME in the DEM's CRS", 2, 2);
    x = v[0];
    y = v[1];
    name = second == std::string::npos ? std::string() : text.substr(second + 1);
}

GisRecorder::~GisRecorder() = default;

namespace {

struct OutputKind {
    const char* option;
    const std::string GisOutputOptions::*path;
    std::vector<std::string> extensions;
    bool raster;
    bool numbered;  ///< written as numbered copies with --every
};

const std::vector<OutputKind>& outputKinds() {
    static const std::vector<OutputKind> kinds = {
        {"--max-depth", &GisOutputOptions::maxDepth, {".tif", ".tiff"}, true, false},
        {"--arrival", &GisOutputOptions::arrival, {".tif", ".tiff"}, true, false},
        {"--max-speed", &GisOutputOptions::maxSpeed, {".tif", ".tiff"}, true, false},
        {"--max-dv", &GisOutputOptions::maxDv, {".tif", ".tiff"}, true, false},
        {"--extent", &GisOutputOptions::extent, {".gpkg", ".geojson", ".json"}, true, false},
        {"--timeseries", &GisOutputOptions::timeseries, {".csv"}, false, false},
        {"--gauge-series", &GisOutputOptions::gaugeSeries, {".csv"}, true, false},
        {"--export-particles", &GisOutputOptions::exportParticles, {".vtk", ".ply"}, false, true},
        {"--export-mesh", &GisOutputOptions::exportMesh, {".obj", ".ply"}, false, true},
    };
    return kinds;
}

}  // namespace

void GisRecorder::validatePaths() const {
    if (m_opt.every < 0) throw InputError("--every " + std::to_string(m_opt.every) + ": must be >= 0");
    if (m_opt.checkpointEvery < 0)
        throw InputError("--checkpoint-every " + std::to_string(m_opt.checkpointEvery) + ": must be >= 0");
    for (const OutputKind& o : outputKinds()) {
        const std::string& p = m_opt.*o.path;
        if (o.raster && !p.empty() && !m_terrain)
            throw InputError(std::string(o.option) + " " + p + ": a result on the DEM's cells needs a DEM (the scene has no terrain)");
    }
}

void declareGisOutputs(const GisOutputOptions& opt, RunFiles& files) {
    for (const OutputKind& o : outputKinds())
        if (!(opt.*o.path).empty())
            files.addOutput(o.option, opt.*o.path, o.extensions, o.numbered ? opt.every : 0);
}

std::string GisRecorder::comment(const Simulation& sim) const {
    std::string c = "t=" + fmt(sim.time(), 6) + " s; local metres: x east, y up, z along DEM rows";
    if (m_terrain) {
        const MapFrame& f = m_terrain->frame;
        c += "; node (0,0) at map " + fmt(f.originX, 12) + "," + fmt(f.originY, 12) +
             "; map units per metre " + fmt(f.unitsPerMetreX, 9) + "," + fmt(f.unitsPerMetreY, 9);
    }
    return c;
}

void GisRecorder::exportFrame(long frame, const Simulation& sim, const SurfaceMesh* surface,
                              bool numbered) {
    const std::string c = comment(sim);
    if (!m_opt.exportParticles.empty())
        writeParticles(numbered ? numberedPath(m_opt.exportParticles, frame) : m_opt.exportParticles,
                       sim.particles(), c);
    if (!m_opt.exportMesh.empty()) {
        const SurfaceMesh* mesh = surface;
        if (!mesh) {
            if (!m_mc) m_mc = std::make_unique<MarchingCubes>(m_mcSettings);
            const Particles& p = sim.particles();
            m_mc->extract(p.x.data(), p.y.data(), p.z.data(), p.size(), m_mesh);
            mesh = &m_mesh;
        }
        writeMesh(numbered ? numberedPath(m_opt.exportMesh, frame) : m_opt.exportMesh, *mesh, c);
    }
    m_lastExported = frame;
}

void GisRecorder::onFrame(long frame, const Simulation& sim, const SurfaceMesh* surface) {
    m_lastFrame = frame;
    const double t = sim.time();
    double wetArea = 0.0;
    if (m_grid) {
        m_grid->computeSurface(sim.particles(), sim.particleRadius(), double(sim.particleVolume()), sim.supportRadius());
        const std::vector<std::uint8_t>& valid = m_terrain->validMask();
        const std::vector<std::uint32_t>& wet = m_grid->wetIndices();
        for (std::size_t k = 0; k < wet.size(); ++k) {
            const std::uint32_t i = wet[k];
            if (!valid[i]) continue;
            const float d = m_grid->wetDepthAt(k);
            if (!m_maxDepth.empty()) m_maxDepth[i] = std::max(m_maxDepth[i], d);
            if (d < m_wetDepth || !(d > 0.f)) continue;
            const int cols = m_grid->cols();
            wetArea += m_grid->cellArea(int(i % std::uint32_t(cols)), int(i / std::uint32_t(cols)));
            if (!m_arrival.empty() && m_arrival[i] < 0.f) m_arrival[i] = float(t);
            if (!m_maxSpeed.empty()) m_maxSpeed[i] = std::max(m_maxSpeed[i], m_grid->wetSpeedAt(k));
            // the depth-velocity product of the same frame (flood hazard maps take its maximum,
            // not the product of the two maxima, which need not come at one time)
            if (!m_maxDv.empty()) m_maxDv[i] = std::max(m_maxDv[i], d * m_grid->wetSpeedAt(k));
        }
    }
    if (!m_gauges.empty()) {
        // each gauge's cell, from the same depth pass as the rasters: its maximum is the
        // --max-depth raster's value there, its first wet time the --arrival raster's
        m_gaugeCsv += fmt(t, 10);
        for (Gauge& g : m_gauges) {
            const float d = m_grid->depth(g.col, g.row), v = d > 0.f ? m_grid->speed(g.col, g.row) : 0.f;
            g.depth = d;
            g.maxDepth = std::max(g.maxDepth, d);
            if (d >= m_wetDepth && d > 0.f) {
                if (g.firstWet < 0.0) g.firstWet = t;
                g.maxSpeed = std::max(g.maxSpeed, v);
            }
            m_gaugeCsv += "," + fmt(d, 7) + "," + fmt(double(g.ground) + double(d), 9) + "," + fmt(v, 7);
        }
        m_gaugeCsv += "\n";
    }
    if (!m_opt.timeseries.empty()) {
        const SimulationCounters& c = sim.counters();
        const double v = double(sim.particleVolume());
        m_csv += fmt(t, 10) + "," + std::to_string(sim.particles().size()) + "," +
                 fmt(double(sim.particles().size()) * v, 10) + "," +
                 (m_grid ? fmt(wetArea, 10) : std::string("nan")) + "," + fmt(c.emittedVolume, 10) + "," +
                 fmt(double(c.removedOutside + c.removedNodata) * v, 10) + "\n";
    }
    if (m_opt.every > 0 && frame % m_opt.every == 0 &&
        (!m_opt.exportParticles.empty() || !m_opt.exportMesh.empty()))
        exportFrame(frame, sim, surface, true);
}

void GisRecorder::finish(const Simulation& sim, const SurfaceMesh* surface) {
    writeResults(sim);
    if (!m_opt.exportParticles.empty() || !m_opt.exportMesh.empty()) {
        if (m_opt.every <= 0)
            exportFrame(m_lastFrame, sim, surface, false);
        else if (m_lastExported != m_lastFrame || m_lastFrame < 0)
            exportFrame(std::max(0L, m_lastFrame), sim, surface, true);
    }
}

void GisRecorder::writeExtent(const std::string& upTo) {
    // the cells ever wet as --arrival counts them (depth >= the wet depth), in 4-connected groups
    const std::size_t n = m_arrival.size();
    const std::vector<std::uint8_t>& valid = m_terrain->validMask();
    std::vector<std::uint8_t> wet(n, 0);
    for (std::size_t i = 0; i < n; ++i) wet[i] = valid[i] && m_arrival[i] >= 0.f;
    const int cols = m_terrain->cols();
    const WetGroups groups = labelWetGroups(cols, m_terrain->rows(), wet);
    std::vector<ExtentPiece> pieces(groups.groups);
    ExtentSummary written;
    written.polygons = pieces.size();
    for (std::size_t i = 0; i < n; ++i) {
        if (groups.label[i] == 0) continue;
        ExtentPiece& p = pieces[std::size_t(groups.label[i]) - 1];
        const double area = m_grid->cellArea(int(i % std::size_t(cols)), int(i / std::size_t(cols)));
        p.areaM2 += area;
        ++p.cells;
        p.maxDepthM = std::max(p.maxDepthM, m_maxDepth[i]);
        p.firstWetS = p.firstWetS < 0.f ? m_arrival[i] : std::min(p.firstWetS, m_arrival[i]);
        written.areaM2 += area;
        ++written.cells;
    }
    writeFloodExtent(m_opt.extent, georefOf(*m_terrain), groups, pieces,
                     "the cells ever wet, depth >= " + fmt(m_wetDepth, 4) + " m" + upTo);
    m_extentWritten = written;
}

void GisRecorder::writeResults(const Simulation& sim) {
    if (m_terrain && m_grid) {
        // the time reached is in each band's description: a checkpoint or an interrupted run says
        // how far it got
        const std::string upTo = "; up to t = " + fmt(sim.time(), 6) + " s";
        const RasterGeoref g = georefOf(*m_terrain);
        const std::vector<std::uint8_t>& valid = m_terrain->validMask();
        const float nd = float(kRasterNodata);
        auto masked = [&](const std::vector<float>& v, bool arrival) {
            std::vector<float> out(v.size());
            for (std::size_t i = 0; i < v.size(); ++i)
                out[i] = !valid[i] ? nd : (arrival && v[i] < 0.f) ? nd : v[i];
            return out;
        };
        if (!m_opt.maxDepth.empty())
            writeGeoTiff(m_opt.maxDepth, g, masked(m_maxDepth, false), kRasterNodata,
                         "maximum water depth (m)" + upTo);
        if (!m_opt.arrival.empty())
            writeGeoTiff(m_opt.arrival, g, masked(m_arrival, true), kRasterNodata,
                         "first time wet (s), depth >= " + fmt(m_wetDepth, 4) + " m" + upTo);
        if (!m_opt.maxSpeed.empty())
            writeGeoTiff(m_opt.maxSpeed, g, masked(m_maxSpeed, false), kRasterNodata,
                         "maximum cell speed (m/s)" + upTo);
        if (!m_opt.maxDv.empty())
            writeGeoTiff(m_opt.maxDv, g, masked(m_maxDv, false), kRasterNodata,
                         "maximum depth x speed (m^2/s), the flood hazard's depth-velocity product" + upTo);
        if (!m_opt.extent.empty()) writeExtent(upTo);
    }
    if (!m_opt.timeseries.empty()) writeFileAtomically(m_opt.timeseries, m_csv);
    if (!m_opt.gaugeSeries.empty()) writeFileAtomically(m_opt.gaugeSeries, m_gaugeCsv);
}

}  // namespace gisfluid::io
