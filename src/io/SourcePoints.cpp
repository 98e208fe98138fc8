/// @file SourcePoints.cpp
/// Sources from a GIS layer of points (see SourcePoints.h).
#include "gisfluid/io/SourcePoints.h"

#include <ogr_feature.h>
#include <ogr_geometry.h>
#include <ogr_spatialref.h>
#include <ogrsf_frmts.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "gisfluid/core/Error.h"
#include "gisfluid/io/FileGuard.h"
#include "gisfluid/io/Hydrograph.h"

#include "GdalSupport.h"

namespace gisfluid::io {

using detail::DatasetPtr;
using detail::formatNumber;
using detail::gdalMessage;
using detail::QuietGdalErrors;
using detail::quoted;
using detail::registerGdalOnce;

namespace {

/// A CRS that says none is known: a local (engineering) one, or the GeoPackage's placeholders
/// for a layer written without a CRS (srs_id 0 and -1, "Undefined geographic / Cartesian SRS").
bool undefinedCrs(const OGRSpatialReference& srs) {
    if (srs.IsLocal()) return true;
    const char* name = srs.GetName();
    return name && (std::strcmp(name, "Undefined geographic SRS") == 0 || std::strcmp(name, "Undefined Cartesian SRS") == 0);
}

}  // namespace

bool LayerPoint::number(std::initializer_list<const char*> names, double& value, std::string& name) const {
    const OGRFeature& f = *static_cast<const OGRFeature*>(feature);
    for (const char* n : names) {
        const int i = f.GetFieldIndex(n);  // OGR matches field names without regard to case
        if (i < 0) continue;
        // null (or unset: a GeoJSON feature without the property its layer has): the next name
        if (!f.IsFieldSetAndNotNull(i)) continue;
        name = f.GetFieldDefnRef(i)->GetNameRef();
        const OGRFieldType type = f.GetFieldDefnRef(i)->GetType();
        if (type == OFTInteger || type == OFTInteger64 || type == OFTReal) {
            value = f.GetFieldAsDouble(i);
        } else if (type == OFTString) {
            const char* text = f.GetFieldAsString(i);
            char* end = nullptr;
            errno = 0;
            value = std::strtod(text, &end);
            while (end && (*end == ' ' || *end == '\t')) ++end;
            if (end == text || !end || *end != '\0' || errno == ERANGE)
                throw InputError(where + ": field '" + name + "' is '" + text + "', not a number");
        } else {
            throw InputError(where + ": field '" + name + "' is of type " + OGRFieldDefn::GetFieldTypeName(type) +
                             ", not a number");
        }
        if (!std::isfinite(value)) throw InputError(where + ": field '" + name + "' is not a finite number");
        return true;
    }
    return false;
}

std::string LayerPoint::text(std::initializer_list<const char*> names) const {
    const OGRFeature& f = *static_cast<const OGRFeature*>(feature);
    for (const char* n : names) {
        const int i = f.GetFieldIndex(n);
        if (i >= 0 && f.IsFieldSetAndNotNull(i)) return f.GetFieldAsString(i);
    }
    return "";
}

namespace {

/// Whether map point (x, y) has ground under it on @p dem: within the DEM's pixels (the outer
/// half cell counts, as a source placed there moves onto the edge node), with its triangle's
/// ground and its nearest node (a gauge's cell) both valid.
bool onDem(const Heightfield& dem, double x, double y) {
    const double lx = dem.frame.localX(x), lz = dem.frame.localZ(y);
    int col, row;  // the gauge's cell, as GisRecorder finds it
    if (!dem.nearestNode(lx, lz, col, row) || !dem.nodeValid(col, row)) return false;
    double sx = lx, sz = lz;  // the source's ground, as Simulation::addSource finds it
    dem.snapIntoPixels(sx, sz);
    float ground;
    return dem.inside(float(sx), float(sz)) && dem.sample(float(sx), float(sz), ground);
}

}  // namespace

void forEachLayerPoint(const std::string& option, const std::string& path, const Heightfield& dem,
                       std::size_t maxPoints, std::vector<std::string>& notes,
                       const std::function<void(const LayerPoint&)>& each) {
    const std::string what = option + " " + path;
    checkInputFile(option + " layer", path);  // a FIFO would block OGR's open; a device reads forever
    registerGdalOnce();
    QuietGdalErrors quiet;
    DatasetPtr ds(GDALDataset::FromHandle(
        GDALOpenEx(path.c_str(), GDAL_OF_VECTOR | GDAL_OF_READONLY, nullptr, nullptr, nullptr)));
    if (!ds) {
        // as openRaster says it: OGR alone answers a missing file "not a vector format"
        VSIStatBufL st;
        if (VSIStatExL(path.c_str(), &st, VSI_STAT_EXISTS_FLAG) != 0) throw InputError(what + ": no such file");
        throw InputError(what + ": cannot be read as GIS vector data (" + gdalMessage("not a vector format GDAL/OGR knows") + ")");
    }
    // the first layer that holds a feature
    OGRLayer* layer = nullptr;
    for (int i = 0; i < ds->GetLayerCount() && !layer; ++i) {
        OGRLayer* l = ds->GetLayer(i);
        if (!l) continue;
        l->ResetReading();
        if (OGRFeatureUniquePtr first{l->GetNextFeature()}) {
            layer = l;
            if (i > 0) notes.push_back(what + ": layers 0.." + std::to_string(i - 1) + " hold no feature; layer '" +
                                       l->GetName() + "' is read");
        }
    }
    if (!layer) throw InputError(what + ": no layer holds a feature (a point for each)");
    if (ds->GetLayerCount() > 1)
        notes.push_back(what + ": " + std::to_string(ds->GetLayerCount()) + " layers; layer '" + layer->GetName() +
                        "' is read");

    // The layer's CRS into the DEM's; none: the DEM's own (a layer digitised on it).
    std::unique_ptr<OGRCoordinateTransformation> toDem;
    const OGRSpatialReference* layerSrs = layer->GetSpatialRef();
    if (layerSrs && !layerSrs->IsEmpty() && !undefinedCrs(*layerSrs)) {
        if (dem.frame.crsWkt.empty()) {
            // GDAL reads every GeoJSON file as WGS84 (RFC 7946 has no other CRS), so say which formats can do without one
            const bool geojson = ds->GetDriver() && std::strcmp(ds->GetDriver()->GetDescription(), "GeoJSON") == 0;
            throw InputError(what + ": the layer has a CRS and the DEM has none, so its points cannot be placed on "
                                    "it; give them in the DEM's own units (a layer without a CRS" +
                             std::string(geojson ? ": a GeoJSON file is WGS84 by its standard, so a GeoPackage or a "
                                                   "Shapefile without a .prj" : "") + ")");
        }
        OGRSpatialReference src(*layerSrs), dst;
        src.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
        if (dst.importFromWkt(dem.frame.crsWkt.c_str()) != OGRERR_NONE)
            throw InputError(what + ": the DEM's CRS is not understood by GDAL/PROJ");
        dst.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
        if (!src.IsSame(&dst)) {
            toDem.reset(OGRCreateCoordinateTransformation(&src, &dst));
            if (!toDem)
                throw InputError(what + ": no transformation from the layer's CRS to the DEM's (" +
                                 gdalMessage("PROJ found none") + ")");
        }
    } else {
        notes.push_back(what + ": the layer has no CRS; its coordinates are read in the DEM's own");
    }

    std::size_t count = 0, features = 0, off = 0;
    std::string offFeatures;  // the first few left out, by FID
    double firstOffX = 0.0, firstOffY = 0.0;  // where the first of them lands (the DEM's CRS)
    layer->ResetReading();
    for (OGRFeatureUniquePtr f{layer->GetNextFeature()}; f; f.reset(layer->GetNextFeature())) {
        LayerPoint pt;
        pt.where = what + " feature " + std::to_string(f->GetFID());
        if (++features > kMaxLayerFeatures)
            throw InputError(what + ": more than " + std::to_string(kMaxLayerFeatures) + " features");
        const OGRGeometry* g = f->GetGeometryRef();
        if (!g || g->IsEmpty()) throw InputError(pt.where + ": has no geometry (each is a point)");
        const OGRPoint* p = nullptr;
        const OGRwkbGeometryType type = wkbFlatten(g->getGeometryType());
        if (type == wkbPoint) {
            p = g->toPoint();
        } else if (type == wkbMultiPoint && g->toMultiPoint()->getNumGeometries() == 1) {
            p = g->toMultiPoint()->getGeometryRef(0);
        } else {
            throw InputError(pt.where + ": is a " + std::string(OGRGeometryTypeToName(g->getGeometryType())) +
                             ", not a point (each is a point)");
        }
        double x = p->getX(), y = p->getY();
        if (!std::isfinite(x) || !std::isfinite(y)) throw InputError(pt.where + ": its coordinates are not finite");
        if (toDem && (!toDem->Transform(1, &x, &y) || !std::isfinite(x) || !std::isfinite(y)))
            throw InputError(pt.where + ": cannot be transformed into the DEM's CRS (outside its domain?)");
        // A point with no ground under it is left out, not refused: a layer of inflows or of
        // gauges often covers more than the DEM read (a --region of it, one tile of a survey).
        if (!onDem(dem, x, y)) {
            if (off == 0) firstOffX = x, firstOffY = y;
            if (++off <= 5) offFeatures += (off > 1 ? ", " : "") + std::to_string(f->GetFID());
            continue;
        }
        if (++count > maxPoints) throw InputError(what + ": more than " + std::to_string(maxPoints) + " points on the DEM");
        pt.x = x;
        pt.y = y;
        pt.feature = f.get();
        each(pt);
    }
    if (count == 0 && off > 0) {
        const MapFrame& fr = dem.frame;
        const double x0 = fr.mapX(-0.5 * dem.dx()), x1 = fr.mapX(dem.extentX() + 0.5 * dem.dx());
        const double y0 = fr.mapY(-0.5 * dem.dz()), y1 = fr.mapY(dem.extentZ() + 0.5 * dem.dz());
        throw InputError(what + ": none of its " + std::to_string(off) + " points lies on the DEM " + dem.sourceName +
                         " (over ground, not nodata; the DEM spans x " + formatNumber(std::min(x0, x1), 10) + " .. " +
                         formatNumber(std::max(x0, x1), 10) + ", y " + formatNumber(std::min(y0, y1), 10) + " .. " +
                         formatNumber(std::max(y0, y1), 10) + " in its CRS; the first point lands at " +
                         formatNumber(firstOffX, 10) + ", " + formatNumber(firstOffY, 10) + ")");
    }
    if (count == 0) throw InputError(what + ": the layer holds no point");
    if (off > 0)
        notes.push_back(what + ": " + std::to_string(off) + " of its " + std::to_string(off + count) +
                        (off > 1 ? " points lie off the DEM or over its nodata and are left out (features "
                                 : " points lies off the DEM or over its nodata and is left out (feature ") +
                        offFeatures + (off > 5 ? ", ..." : "") + ")");
}

std::vector<SourceSpec> readSourcePoints(const std::string& path, const Heightfield& dem, std::vector<std::string>& notes) {
    std::vector<SourceSpec> out;
    forEachLayerPoint("--sources", path, dem, kMaxSourcePoints, notes, [&](const LayerPoint& pt) {
        const std::string& where = pt.where;
        SourceSpec s;
        s.x = pt.x;
        s.y = pt.y;
        double v;
        std::string name;
        if (pt.number({"discharge", "q"}, v, name)) {
            if (!(v > 0.0 && v <= kMaxDischarge))
                throw InputError(where + ": field '" + name + "' is " + formatNumber(v, 6) +
                                 "; a discharge lies in (0, 1e7] m^3/s");
            s.discharge = v;
        }
        if (pt.number({"start"}, v, name)) {
            if (!(v >= 0.0 && v <= kMaxScheduleSeconds))
                throw InputError(where + ": field '" + name + "' is " + formatNumber(v, 6) + "; a start lies in [0, 1e12] s");
            s.start = v;
        }
        if (pt.number({"end"}, v, name)) {
            if (!(v > s.start && v <= kMaxScheduleSeconds))
                throw InputError(where + ": field '" + name + "' is " + formatNumber(v, 6) + "; an end lies after the start (" +
                                 formatNumber(s.start, 6) + " s) and at most 1e12 s");
            s.end = v;
        }
        if (pt.number({"radius"}, v, name)) {
            if (!(v >= 0.0 && v <= 1e5))
                throw InputError(where + ": field '" + name + "' is " + formatNumber(v, 6) + "; a radius lies in [0, 1e5] m");
            s.radius = v;
        }
        const std::string label = pt.text({"label", "name"});
        s.label = where + (label.empty() ? "" : " (" + label.substr(0, 80) + ")");
        out.push_back(std::move(s));
    });
    return out;
}

}  // namespace gisfluid::io
