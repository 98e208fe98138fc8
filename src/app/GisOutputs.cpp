/// @file GisOutputs.cpp
/// The GIS flags of the command line (see GisOutputs.h, docs/gis-outputs.md).
#include "GisOutputs.h"

#include <CLI/CLI.hpp>

#include "CliChecks.h"

namespace gisfluid::app {

void addGisOutputOptions(CLI::App& cli, GisOutputOptions& opt) {
    const char* group = "GIS outputs";
    cli.add_option("--max-depth", opt.maxDepth,
                   "write the maximum water depth per DEM cell (m) as a GeoTIFF on the DEM's grid")
        ->type_name("FILE.tif")
        ->group(group);
    cli.add_option("--arrival", opt.arrival,
                   "write the first time (s) each cell got wet as a GeoTIFF (nodata: never wet)")
        ->type_name("FILE.tif")
        ->group(group);
    cli.add_option("--max-speed", opt.maxSpeed, "write the maximum cell speed (m/s) as a GeoTIFF")
        ->type_name("FILE.tif")
        ->group(group);
    cli.add_option("--max-dv", opt.maxDv,
                   "write the maximum depth x speed (m^2/s, the flood hazard's depth-velocity product) as a GeoTIFF")
        ->type_name("FILE.tif")
        ->group(group);
    cli.add_option("--extent", opt.extent,
                   "write the flooded extent (the cells ever wet, depth >= --wet-depth) as polygons in the DEM's CRS, "
                   "with each one's area, cells, largest depth and first wet time (GeoPackage or GeoJSON)")
        ->type_name("FILE.{gpkg,geojson}")
        ->group(group);
    cli.add_option("--timeseries", opt.timeseries,
                   "write time, particles, water volume, wetted area, inflow and outflow volume per frame")
        ->type_name("FILE.csv")
        ->group(group);
    cli.add_option("--export-particles", opt.exportParticles,
                   "write the particles (VTK legacy or PLY) at the end, or every N frames with --every")
        ->type_name("FILE.{vtk,ply}")
        ->group(group);
    cli.add_option("--export-mesh", opt.exportMesh,
                   "write the water surface mesh (OBJ or PLY) at the end, or every N frames with --every")
        ->type_name("FILE.{obj,ply}")
        ->group(group);
    cli.add_option("--every", opt.every, "export particles/mesh every N frames, numbered FILE_000N.ext")
        ->type_name("N")
        ->check(CLI::Range(0, 100000000))
        ->group(group);
    cli.add_option("--checkpoint-every", opt.checkpointEvery,
                   "write the result rasters, the extent and the time series every N frames too (atomically), so a killed run "
                   "keeps the last checkpoint")
        ->type_name("N")
        ->check(CLI::Range(0L, 10000000L))
        ->group(group);
    cli.add_option("--wet-depth", opt.wetDepth,
                   "depth (m) from which a cell counts as wet (default: half a particle radius)")
        ->type_name("M")
        ->check(finitePositive(1e4))
        ->group(group);
    cli.add_option("--region", opt.region, "read only this box of the DEM (DEM CRS)")
        ->type_name("MINX,MINY,MAXX,MAXY")
        ->group("GIS input");
    cli.add_option("--source-lonlat", opt.sourceLonLat,
                   "a fluid source at WGS84 longitude, latitude (degrees) with discharge Q m^3/s")
        ->type_name("LON,LAT[,Q]")
        ->allow_extra_args(false)
        ->group("GIS input");
    cli.add_option("--gauge", opt.gauges,
                   "a gauge at DEM-CRS X,Y (named NAME): its cell's depth, water level and speed each frame go to "
                   "--gauge-series")
        ->type_name("X,Y[,NAME]")
        ->allow_extra_args(false)
        ->group(group);
    cli.add_option("--gauges", opt.gaugeLayers,
                   "a gauge at each point of this GIS layer (any CRS, transformed into the DEM's; named by its name field)")
        ->type_name("FILE")
        ->allow_extra_args(false)
        ->group(group);
    cli.add_option("--gauge-series", opt.gaugeSeries,
                   "write each gauge's depth (m), water level (m) and speed (m/s) per frame, a column each, as CSV")
        ->type_name("FILE.csv")
        ->group(group);
    cli.add_option("--sources", opt.sourceLayers,
                   "a source at each point of this GIS layer (GeoPackage, GeoJSON, Shapefile, KML, ...; any CRS, "
                   "transformed into the DEM's), with its fields discharge (m^3/s), start, end (s), radius (m), name")
        ->type_name("FILE")
        ->allow_extra_args(false)
        ->group("GIS input");
}

}  // namespace gisfluid::app
