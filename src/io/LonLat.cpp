/// @file LonLat.cpp
/// lon/lat sources -> DEM CRS (see LonLat.h).
#include "gisfluid/io/LonLat.h"
#include "gisfluid/io/NumberList.h"

#include <cpl_error.h>
#include <ogr_spatialref.h>

#include <cctype>
#include <cmath>
#include <memory>
#include <sstream>
#include <vector>

#include "gisfluid/core/Error.h"

#include "GdalSupport.h"

namespace gisfluid::io {

using detail::QuietGdalErrors;
using detail::registerGdalOnce;

namespace {

}  // namespace

void lonLatToCrs(double lon, double lat, const std::string& crsWkt, double& x, double& y,
                 const std::string& what) {
    if (crsWkt.empty())
        throw InputError(what + ": the DEM has no CRS, so a longitude/latitude cannot be placed on it; "
                                "give the source in the DEM's own units with --source X,Y");
    QuietGdalErrors quiet;
    OGRSpatialReference wgs84, dem;
    wgs84.SetWellKnownGeogCS("WGS84");
    wgs84.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    if (dem.importFromWkt(crsWkt.c_str()) != OGRERR_NONE)
        throw InputError(what + ": the DEM's CRS is not understood by GDAL/PROJ");
    dem.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    std::unique_ptr<OGRCoordinateTransformation> ct(OGRCreateCoordinateTransformation(&wgs84, &dem));
    if (!ct) {
        const char* m = CPLGetLastErrorMsg();
        throw InputError(what + ": no transformation from WGS84 to the DEM's CRS" +
                         ((m && *m) ? std::string(" (") + m + ")" : std::string()));
    }
    double px = lon, py = lat;
    if (!ct->Transform(1, &px, &py) || !std::isfinite(px) || !std::isfinite(py))
        throw InputError(what + ": cannot be transformed into the DEM's CRS (outside its domain?)");
    x = px;
    y = py;
}

SourceSpec sourceFromLonLat(const std::string& text, const Heightfield& dem) {
    const std::string what = "--source-lonlat " + text;
    const std::vector<double> v =
        parseNumberList(text, what, "LON,LAT or LON,LAT,Q: WGS84 degrees, discharge m^3/s", 2, 3);
    if (!(v[1] >= -90.0 && v[1] <= 90.0))
        throw InputError(what + ": latitude must lie in [-90, 90] (got " + std::to_string(v[1]) +
                         "); the order is LON,LAT");
    if (!(v[0] >= -180.0 && v[0] <= 360.0))
        throw InputError(what + ": longitude must lie in [-180, 360]");
    SourceSpec s;
    if (v.size() == 3) {
        if (!(v[2] > 0.0)) throw InputError(what + ": discharge Q must be > 0 m^3/s");
        s.discharge = v[2];
    }
    lonLatToCrs(v[0], v[1], dem.frame.crsWkt, s.x, s.y, what);
    return s;
}

}  // namespace gisfluid::io
