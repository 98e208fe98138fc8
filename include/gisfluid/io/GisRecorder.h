#pragma once
/// @file GisRecorder.h
/// The GIS side of the command line (issue 6): result rasters on the DEM's grid, a time series,
/// particle and mesh exports, a DEM crop and sources in lon/lat. See docs/gis-outputs.md.
///
/// The options are set by the command line (src/app/GisOutputs.h: addGisOutputOptions).
/// Wiring in main():
///   GisOutputOptions gis;            addGisOutputOptions(cli, gis);        // before parse
///   applyRegion(gis, demReadOptions);                                      // before readDem
///   addLonLatSources(gis, sim);                                            // with the sources
///   GisRecorder rec(gis, sim, terrain.get(), &mcSettings /* or nullptr */);
///   rec.validatePaths();                                                   // before the run
///   rec.onFrame(0, sim);                                                   // initial state (optional)
///   for (f = 1..frames) { sim.advance(dt); rec.onFrame(f, sim, surfaceOrNull); }
///   rec.finish(sim);                                                       // after the run
#include <memory>
#include <string>
#include <vector>

#include "gisfluid/core/DepthGrid.h"
#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/MarchingCubes.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/io/DemReader.h"
#include "gisfluid/io/FileGuard.h"

namespace gisfluid::io {

struct GisOutputOptions {
    std::string maxDepth;         ///< --max-depth FILE.tif
    std::string arrival;          ///< --arrival FILE.tif
    std::string maxSpeed;         ///< --max-speed FILE.tif
    std::string maxDv;            ///< --max-dv FILE.tif: the depth-velocity product (flood hazard)
    std::string extent;           ///< --extent FILE.{gpkg,geojson}: the cells ever wet as polygons
    std::string timeseries;       ///< --timeseries FILE.csv
    std::string exportParticles;  ///< --export-particles FILE.{vtk,ply}
    std::string exportMesh;       ///< --export-mesh FILE.{obj,ply}
    int every = 0;                ///< --every N: exports every N frames, numbered; 0 = at the end
    long checkpointEvery = 0;     ///< --checkpoint-every N: rasters and time series every N frames
    double surfaceIso = 0.5;      ///< the exported mesh's iso level / rho_0 without a viewer's surface (renderIso)
    double wetDepth = -1.0;       ///< --wet-depth M: a cell is wet from this depth (m);
                                  ///< <= 0: half a particle radius (see docs/gis-outputs.md)
    std::string region;           ///< --region minx,miny,maxx,maxy (DEM CRS)
    std::vector<std::string> sourceLonLat;  ///< --source-lonlat LON,LAT[,Q]
    std::vector<std::string> sourceLayers;  ///< --sources FILE (a GIS layer of points, SourcePoints.h)
    std::vector<GaugeSpec> sceneGauges;     ///< the scene's gauges[] (first, named gauges[i] in messages)
    std::vector<std::string> gauges;        ///< --gauge X,Y[,NAME] (DEM CRS)
    std::vector<std::string> gaugeLayers;   ///< --gauges FILE (a GIS layer of points, named by their name field)
    std::string gaugeSeries;                ///< --gauge-series FILE.csv: depth, level, speed at each gauge a frame

    bool anyGrid() const {
        return !maxDepth.empty() || !arrival.empty() || !maxSpeed.empty() || !maxDv.empty() || !extent.empty();
    }
    bool any() const {
        return anyGrid() || !timeseries.empty() || !exportParticles.empty() || !exportMesh.empty() ||
               !gaugeSeries.empty();
    }
};

/// Parses "minx,miny,maxx,maxy" (DEM CRS); throws InputError naming --region on bad syntax or
/// an empty box. @param out minX, minY, maxX, maxY
void parseRegion(const std::string& text, double out[4]);

/// Sets options.region from --region (nothing when it was not given).
void applyRegion(const GisOutputOptions& opt, DemReadOptions& options);

/// Adds every --source-lonlat source (transformed into the DEM's CRS) to the simulation.
/// Throws InputError naming the option for bad syntax, a DEM without CRS or terrain, or a place
/// outside the DEM / over nodata (Simulation::addSource's checks).
void addLonLatSources(const GisOutputOptions& opt, Simulation& sim);

/// Adds every GIS output path of @p opt to @p files (their options, accepted extensions and the
/// numbered --every names), to be checked with the run's inputs before the first step.
void declareGisOutputs(const GisOutputOptions& opt, RunFiles& files);

/// A gauge (--gauge, --gauges): a point whose DEM cell's water the run records every frame, as
/// a flood model's gauges (ANUGA's, TUFLOW's plot points) do, for a hydrograph of depth and level
/// to hold against a measured one.
struct Gauge {
    std::string name;           ///< its NAME or name field, else "gauge K" (K from 1)
    double mapX = 0.0, mapY = 0.0;  ///< where it was given (DEM CRS)
    int col = 0, row = 0;       ///< the DEM cell it lies in (the node nearest to it)
    float ground = 0.f;         ///< that cell's elevation (m)
    float depth = 0.f;          ///< its depth at the last frame recorded (m)
    float maxDepth = 0.f;       ///< the largest depth there so far (m)
    float maxSpeed = 0.f;       ///< the largest speed there while wet (m/s)
    double firstWet = -1.0;     ///< the first time its depth reached the wet depth (s); < 0: never
};

/// The most a gauges' series may hold (bytes): a row a frame of about kGaugeBytesPerRow a gauge.
constexpr double kMaxGaugeSeriesBytes = 1024.0 * 1024.0 * 1024.0;
constexpr double kGaugeBytesPerRow = 48.0;

/// Parses "X,Y" or "X,Y,NAME" (DEM CRS; NAME the rest of the text). Throws InputError naming
/// --gauge for bad syntax.
void parseGauge(const std::string& text, double& x, double& y, std::string& name);

/// Accumulates the per-cell results over the run and writes them at the end.
class GisRecorder {
public:
    /// @param terrain the DEM (null for a box-only scene: no rasters then)
    /// Throws InputError for a gauge that lies outside the DEM or over nodata, a bad --gauge or
    /// --gauges, gauges without --gauge-series or --gauge-series without a gauge.
    /// @param surface marching-cubes settings for --export-mesh; null: cell = r, iso = rho0 / 2
    GisRecorder(const GisOutputOptions& opt, const Simulation& sim, const Heightfield* terrain,
                const MarchingCubesSettings* surface = nullptr);
    ~GisRecorder();

    /// Throws InputError before the run for a raster asked for without a DEM, --every < 0 or
    /// --checkpoint-every < 0. The paths themselves are checked with the run's other files
    /// (declareGisOutputs(), RunFiles::check()).
    void validatePaths() const;

    /// Writes the result rasters and the time series for the time reached (atomically), as
    /// finish() does, without the exports: a checkpoint that a killed run leaves behind.
    void writeResults(const Simulation& sim);

    /// Records the state after frame @p frame (0 = the initial state, optional): per-cell
    /// maximum depth, first wet time, maximum speed; one time-series row; the numbered exports
    /// every N frames. @param surface the frame's surface when the caller built one (else the
    /// recorder extracts its own when an export is due).
    void onFrame(long frame, const Simulation& sim, const SurfaceMesh* surface = nullptr);

    /// Writes every requested output, each atomically. @param surface as in onFrame().
    void finish(const Simulation& sim, const SurfaceMesh* surface = nullptr);

    /// True when --export-mesh asks for a surface (the caller may pass its own to onFrame()).
    bool needsSurface() const { return !m_opt.exportMesh.empty(); }
    /// The wet threshold in use (m).
    float wetDepth() const { return m_wetDepth; }
    /// The per-cell accumulators (row-major, DEM grid; for tests). Arrival < 0: never wet.
    const std::vector<float>& maxDepth() const { return m_maxDepth; }
    const std::vector<float>& arrival() const { return m_arrival; }
    const std::vector<float>& maxSpeed() const { return m_maxSpeed; }
    const std::vector<float>& maxDv() const { return m_maxDv; }
    /// What the last write of --extent held (all 0 before one).
    struct ExtentSummary {
        std::size_t polygons = 0, cells = 0;
        double areaM2 = 0.0;
    };
    const ExtentSummary& extentWritten() const { return m_extentWritten; }
    const DepthGrid* depthGrid() const { return m_grid.get(); }
    /// Throws InputError before the run when the gauges' series of @p frames frames would hold
    /// more than kMaxGaugeSeriesBytes (it is kept whole in memory, to be written atomically).
    void checkGaugeBudget(long frames) const;
    /// The gauges of --gauge and --gauges, in that order, with what they recorded so far.
    const std::vector<Gauge>& gauges() const { return m_gauges; }
    /// What reading the gauges had to say (a layer without a CRS), for the app to print.
    const std::vector<std::string>& notes() const { return m_notes; }

private:
    void exportFrame(long frame, const Simulation& sim, const SurfaceMesh* surface, bool numbered);
    std::string comment(const Simulation& sim) const;
    void writeExtent(const std::string& upTo);

    GisOutputOptions m_opt;
    const Heightfield* m_terrain = nullptr;
    MarchingCubesSettings m_mcSettings;
    std::unique_ptr<MarchingCubes> m_mc;
    SurfaceMesh m_mesh;
    std::unique_ptr<DepthGrid> m_grid;
    std::vector<float> m_maxDepth, m_arrival, m_maxSpeed, m_maxDv;
    ExtentSummary m_extentWritten;
    std::string m_csv;
    std::vector<Gauge> m_gauges;
    std::string m_gaugeCsv;
    std::vector<std::string> m_notes;
    float m_wetDepth = 0.f;
    long m_lastFrame = -1;
    long m_lastExported = -1;
};

}  // namespace gisfluid::io
