#pragma once
/// @file SourcePoints.h
/// Sources from a GIS layer of points (`--sources FILE`): the inflow points a flood modeller
/// keeps as a GeoPackage, GeoJSON, Shapefile, KML or any vector format OGR reads, each point
/// one source on the DEM. The layer's CRS is transformed into the DEM's (OGR), so points
/// digitised in WGS84 land on a UTM DEM; a layer without a CRS is read in the DEM's own.
///
/// Fields, matched by name without regard to case (each optional):
///   discharge (or q): m^3/s, in (0, 1e7]; none or null: the scene's emission.default_discharge
///   start, end:       s, the release's window (end > start)
///   radius:           m, the disc inlet's radius (sources[].radius; 0: the square nozzle)
///   label (or name):  how messages name the source
/// A field of another name is ignored; a field of these names holding something that is not
/// a finite number in range is refused, naming the file, the feature and the field.
#include <functional>
#include <initializer_list>
#include <string>
#include <vector>

#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/Scene.h"

namespace gisfluid::io {

/// One point feature of a layer read by forEachLayerPoint(): where it lies in the DEM's CRS,
/// and its fields.
class LayerPoint {
public:
    double x = 0.0, y = 0.0;  ///< DEM CRS
    std::string where;        ///< "OPTION FILE feature FID": how messages name it
    /// The first of the fields @p names (matched without regard to case) that holds a value, as a
    /// number; false when it holds none of them. A text field must hold one whole finite number.
    /// Throws InputError naming the feature and the field otherwise. @p field: its name.
    bool number(std::initializer_list<const char*> names, double& value, std::string& field) const;
    /// The first of the fields @p names that holds a value, as text ("" when none).
    std::string text(std::initializer_list<const char*> names) const;
    const void* feature = nullptr;  ///< the OGRFeature (gisfluid_io's own)
};

/// Calls @p each for every point feature of the first layer of @p path holding any, in the
/// layer's order, its point transformed into @p dem's CRS. @p option names the input in
/// messages ("--sources"); at most @p maxPoints points on the DEM. A point with no ground under
/// it (off the DEM, over its nodata) is left out, and a note counts them; a layer none of whose
/// points lies on the DEM is refused. Notes and refusals as readSourcePoints().
void forEachLayerPoint(const std::string& option, const std::string& path, const Heightfield& dem,
                       std::size_t maxPoints, std::vector<std::string>& notes,
                       const std::function<void(const LayerPoint&)>& each);

/// At most this many points on the DEM (each source keeps its own nozzle: a layer of a million
/// points would hold gigabytes before the first step).
constexpr std::size_t kMaxSourcePoints = 10000;
/// At most this many features read, on the DEM or off it (a statewide layer over one DEM's
/// tile: its reading stays a few seconds).
constexpr std::size_t kMaxLayerFeatures = 1000000;

/// The point features of the first layer of @p path holding any, as sources in @p dem's CRS,
/// each labelled "--sources PATH feature FID" (and its label or name field where it has one),
/// in the layer's order. @p notes gets what the reader has to say (a layer read in the DEM's
/// CRS for want of its own, layers passed over). Throws InputError naming the file (and the
/// feature and field) for: a path that is not a regular file, a file OGR cannot read as vector
/// data, no layer with a feature, a feature whose geometry is not one point (empty, a line, a
/// polygon, a multipoint of several), a coordinate that is not finite or not transformable, a
/// bad field value, more than kMaxSourcePoints points on the DEM (kMaxLayerFeatures in all), no
/// point on the DEM, and a layer with a CRS over a DEM without one.
std::vector<SourceSpec> readSourcePoints(const std::string& path, const Heightfield& dem, std::vector<std::string>& notes);

}  // namespace gisfluid::io
