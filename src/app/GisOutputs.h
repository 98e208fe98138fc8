#pragma once
/// @file GisOutputs.h
/// The GIS options of the command line (issue 6). The recorder, the crop and the lon/lat
/// sources live in gisfluid_io (gisfluid/io/GisRecorder.h, unit-tested there); this adds their
/// flags to the CLI and brings the names into gisfluid::app. See docs/gis-outputs.md.
#include "gisfluid/io/GisRecorder.h"

namespace CLI {
class App;
}

namespace gisfluid::app {

using io::GisOutputOptions;
using io::GisRecorder;
using io::addLonLatSources;
using io::applyRegion;
using io::declareGisOutputs;
using io::parseRegion;

/// Adds --max-depth, --arrival, --max-speed, --max-dv, --timeseries, --export-particles, --export-mesh,
/// --every, --wet-depth, --region and --source-lonlat to @p cli, storing into @p opt.
void addGisOutputOptions(CLI::App& cli, GisOutputOptions& opt);

}  // namespace gisfluid::app
