#pragma once
/// @file Scene.h
/// The scene as plain data: what the terrain is, what the fluid is, where it comes from, how time
/// advances and what is drawn. Parsed from JSON by gisfluid_io (SceneJson.h), documented key by
/// key in docs/scene-format.md. Units: metres, seconds, kilograms; source positions in the DEM's
/// own CRS, blocks and box walls in local metres (x east, y up, z along rows from DEM node (0,0)).
#include <limits>
#include <string>
#include <vector>

namespace gisfluid {

/// A synthetic terrain for validation and tests (no DEM file).
struct SyntheticTerrain {
    std::string type = "flat";  ///< "flat" | "slope" | "bowl"
    double sizeX = 100.0;       ///< extent along x (m)
    double sizeZ = 100.0;       ///< extent along z (m)
    double spacing = 1.0;       ///< node spacing (m)
    double elevation = 0.0;     ///< height of node (0,0) / of the flat plane (m)
    double slopeDeg = 0.0;      ///< "slope": the plane falls along +x at this angle
    double depth = 10.0;        ///< "bowl": paraboloid depth at the centre (m)
};

struct TerrainSpec {
    std::string dem;            ///< path of a GDAL raster ("" = none)
    bool synthetic = false;     ///< use `syntheticSpec` instead of a DEM
    SyntheticTerrain syntheticSpec;
    int band = 0;               ///< 1-based raster band; 0 = the only one
    double nodata = std::numeric_limits<double>::quiet_NaN();  ///< extra nodata value (e.g. a
                                ///< reprojection's 0 fill); NaN: only the raster's own
    double cellSizeIfNoGeoref = 0.0;
    double verticalScale = 1.0; ///< display exaggeration only; physics uses true heights
    double kStiff = -1.0;       ///< rebound stiffness (1/s^2, per unit mass); <0: from the sound speed
    double kDamp = -1.0;        ///< rebound damping (1/s, per unit mass); <0: critical-ish default
    std::string contact = "penalty";  ///< "paper" (eq. 4.2 as printed) | "penalty"
    std::string bedFriction;    ///< "log_law" | "none"; "": log_law, none for method paper
    std::string sheetPressure = "depth_averaged";  ///< "depth_averaged" | "none": -g ∇h on sheets thinner
                                ///< than two layers, with the manning bed (BedFriction::columnPressure)
    double manningN = -1.0;     ///< bed roughness as Manning's n (s/m^(1/3)); 0 = hydraulically smooth;
                                ///< <0: kDemManningN for a scene with a DEM, 0 otherwise (effectiveManningN)
    std::string imagery;        ///< a raster (1, 3, 4 bands) draped on the DEM (display only)
    std::string manningRaster;  ///< a raster of Manning's n on the DEM (land cover); manningN
                                ///< where it has none ("" = none)
    double seaLevel = std::numeric_limits<double>::quiet_NaN();  ///< display only: cells at or below
                                ///< it are drawn as sea (m); NaN: none
};

/// A DEM scene's bed when the scene does not say: Manning's n of a natural channel, clean and
/// straight to winding with some weeds (Chow 1959, Table 5-6: 0.025-0.033 for main channels;
/// 0.030 is the usual first guess of a flood study and the n of the ANUGA reference,
/// docs/validation.md). A tank or a synthetic terrain keeps the smooth bed (0).
constexpr double kDemManningN = 0.03;

/// The bed's Manning's n the scene resolves to: terrain.manning_n when given (>= 0), else
/// kDemManningN over a DEM and 0 (hydraulically smooth) over a tank or a synthetic terrain.
inline double effectiveManningN(const TerrainSpec& t) {
    if (t.manningN >= 0.0) return t.manningN;
    return !t.dem.empty() && !t.synthetic ? kDemManningN : 0.0;
}

struct FluidSpec {
    std::string method = "dfsph";     ///< "paper" | "wcsph" | "dfsph" (default: where it wins, docs/validation.md)
    std::string device = "cpu";       ///< "cpu" | "gpu" (GpuSimulation: wcsph or dfsph, headless or in the window)
    double particleRadius = -1.0;     ///< r (m); rest spacing 2r; <0: from the DEM cell and the
                                      ///< sources' discharges (resolveConfig)
    double restDensity = 1000.0;      ///< rho_0 (kg/m^3)
    double stiffness = -1.0;          ///< EOS constant; <0: from soundSpeed (paper: k = c^2 [m^2/s^2];
                                      ///< wcsph: Tait B = rho_0 c^2 / 7 [Pa])
    double soundSpeed = -1.0;         ///< numerical sound speed c (m/s), used when stiffness < 0;
                                      ///< <0: max(30, 10 sqrt(g 40 r)), see resolveConfig()
    double viscosity = 0.05;          ///< kinematic viscosity nu (m^2/s)
    double molecularViscosity = 1.0e-6;  ///< the real fluid's nu (m^2/s; water at 20 C): the bed's wall law
    double gravity = 9.81;            ///< m/s^2, pointing -y
    // dfsph (Dfsph.h), in percent as SPlisHSPlasH states them
    double maxDensityErrorPercent = 0.05;     ///< average density error the solve stops under (%)
    double maxDivergenceErrorPercent = 0.1;   ///< average dt drho/dt / rho_0 bound (%)
    int maxIterations = 100;                  ///< per solve; hitting it is noted once
};

struct NeighborSpec {
    std::string method = "grid";      ///< "grid" (counting sort) | "paper" (per-cell lists)
    int reorderEvery = 16;            ///< permute particle arrays into cell order every N steps (0 = never)
};

struct SourceSpec {
    double x = 0.0, y = 0.0;          ///< DEM CRS (or local metres for a synthetic terrain)
    double discharge = -1.0;          ///< m^3/s; <0: emission.defaultDischarge
    double start = 0.0;               ///< s
    double end = std::numeric_limits<double>::infinity();  ///< s
    double elevation = std::numeric_limits<double>::quiet_NaN();  ///< nozzle height (m); NaN: just above the ground
    double radius = -1.0;             ///< m: the discharge enters over a disc of this radius; 0: the square
                                      ///< nozzle (area Q / emission.speed); <0: one DEM cell for a DEM scene
    std::string hydrograph;           ///< CSV file (time_s,discharge_m3s) instead of a constant Q ("" = none)
    std::vector<double> hydroTime, hydroDischarge;  ///< its rows, read by gisfluid_io
    std::string label;                ///< how messages name it: "sources[i]" from the scene file,
                                      ///< "--source X,Y[,Q]" from the command line ("" = "sources[i]")
};

/// A gauge of the scene (`gauges[]`): a place whose DEM cell's water a run records every frame
/// when `--gauge-series FILE.csv` is named (io::GisRecorder).
struct GaugeSpec {
    double x = 0.0, y = 0.0;          ///< DEM CRS
    std::string name;                 ///< "" = "gauge K"
};

struct EmissionSpec {
    double defaultDischarge = -1.0;   ///< m^3/s for sources without one; <0: 50 particle volumes/s
    double speed = 2.0;               ///< exit speed at the nozzle (m/s), sets its area A = Q / speed
};

struct BlockSpec {                    ///< an initial box of fluid at rest spacing (local metres)
    double min[3] = {0, 0, 0};
    double max[3] = {1, 1, 1};
    double velocity[3] = {0, 0, 0};
    double spacing = -1.0;            ///< lattice spacing (m); <0: the rest spacing 2r (a smaller one starts compressed)
};

struct BoxSpec {                      ///< axis-aligned walls (a tank), local metres
    bool enabled = false;
    double min[3] = {0, 0, 0};
    double max[3] = {1, 1, 1};
};

struct TimeSpec {
    double maxDt = -1.0;              ///< upper bound of the step (s); <0: the frame time
    double cfl = 0.4;                 ///< Courant number
    double frameDt = 1.0 / 30.0;      ///< simulated seconds per frame
    int frames = 300;                 ///< how long a headless run lasts (frames)
    double seconds = -1.0;            ///< or simulated seconds (overrides frames when > 0)
};

struct RenderSpec {
    std::string surface = "mesh";     ///< "mesh" | "particles" | "none"
    double iso = -1.0;                ///< iso-surface density as a fraction of rho_0 (eq. 5.1); <0: renderIso()
    double cellSize = -1.0;           ///< marching cubes cell (m); <0: the particle radius
    std::string terrainColour = "elevation";  ///< "elevation" | "roughness" (the bed's Manning's n) | "imagery"
    std::string waterColour = "depth";        ///< "depth" | "speed": the surface's colours at the start (key u)
    /// "anisotropic" (Yu & Turk 2013 kernels: one continuous sheet from a thin layer) |
    /// "isotropic" (eq. 2.1's poly6 about each particle)
    std::string surfaceKernel = "anisotropic";
    /// "none" | "max_depth": the terrain tinted where the water has been, with the largest depth
    /// each DEM cell held (the viewer's key w; Footprint.h)
    std::string footprint = "none";
    /// The depth colour ramp's top (m), the water's and the footprint's; <= 0 (absent): auto,
    /// grown with the water (the viewer's DepthRamp)
    double depthMax = -1.0;
};

struct Scene {
    std::string description;
    std::string path;                 ///< the scene file ("" when built from a DEM alone)
    TerrainSpec terrain;
    FluidSpec fluid;
    NeighborSpec neighbors;
    EmissionSpec emission;
    std::vector<SourceSpec> sources;
    std::vector<GaugeSpec> gauges;
    std::vector<BlockSpec> blocks;
    BoxSpec box;
    TimeSpec time;
    RenderSpec render;
};

/// The surface's iso level as a fraction of rho_0 (render.iso): the scene's, else 0.25 over a
/// terrain and 0.5 in a box. Why lower over a terrain: water running down a slope is a sheet one
/// or two particles thick with gaps wider than 2r between them, where the density between
/// particles stays under rho_0/2, so at 0.5 the sheet is drawn as drops; at 0.25 it is one
/// stream (a sparse chain of clumps holds 1.5 times its water at 0.25 and 0.44 at 0.5,
/// AnisotropicSurface.SparseChainOfClumpsIsOneSheetHoldingItsWater), while a pool's surface
/// moves by a fraction of r. A box's splashes keep 0.5.
inline double renderIso(const Scene& s) {
    if (s.render.iso > 0.0) return s.render.iso;
    return (!s.terrain.dem.empty() || s.terrain.synthetic) ? 0.25 : 0.5;
}

}  // namespace gisfluid
