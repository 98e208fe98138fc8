#pragma once
/// @file LonLat.h
/// WGS84 longitude/latitude -> the DEM's CRS (OGRCoordinateTransformation), for sources given
/// as `--source-lonlat LON,LAT[,Q]`.
#include <string>

#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/Scene.h"

namespace gisfluid::io {

/// Transforms WGS84 (lon, lat) in degrees into the CRS given as WKT; writes map X, Y.
/// Throws InputError (naming @p what) when the CRS is empty or unknown, or the point cannot
/// be transformed (outside the projection's domain).
void lonLatToCrs(double lon, double lat, const std::string& crsWkt, double& x, double& y,
                 const std::string& what = "lon,lat");

/// Parses "LON,LAT" or "LON,LAT,Q" (degrees, discharge m^3/s > 0) and returns a source at that
/// place in the DEM's CRS, ready for Simulation::addSource(). Throws InputError naming the text
/// for bad syntax, a latitude outside [-90, 90], a longitude outside [-180, 360], Q <= 0, or a
/// DEM without a CRS.
SourceSpec sourceFromLonLat(const std::string& text, const Heightfield& dem);

}  // namespace gisfluid::io
