#include "gisfluid/core/SyntheticTerrain.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "gisfluid/core/Error.h"

namespace gisfluid {

namespace {

const double kPi = 3.14159265358979323846;

std::string fmt(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return buf;
}

// Nodes along one axis, or throws naming the key.
int nodesAlong(double size, double spacing, const char* sizeKey) {
    if (!std::isfinite(size) || !(size > 0.0))
        throw InputError(std::string("terrain.synthetic.") + sizeKey + ": must be > 0 (got " +
                         fmt(size) + ")");
    const double n = std::round(size / spacing) + 1.0;
    if (!(n <= double(kMaxSyntheticNodesPerAxis)))
        throw InputError(std::string("terrain.synthetic.") + sizeKey + ": " + fmt(size) + " m at spacing " +
                         fmt(spacing) + " m gives " + fmt(n) + " nodes, more than " +
                         std::to_string(kMaxSyntheticNodesPerAxis) + " per axis");
    return std::max(2, int(n));
}

}  // namespace

Heightfield makeSyntheticTerrain(const SyntheticTerrain& spec) {
    if (spec.type != "flat" && spec.type != "slope" && spec.type != "bowl")
        throw InputError("terrain.synthetic.type: unknown type '" + spec.type +
                         "' (expected one of: flat, slope, bowl)");
    if (!std::isfinite(spec.spacing) || !(spec.spacing > 0.0))
        throw InputError("terrain.synthetic.spacing: must be > 0 (got " + fmt(spec.spacing) + ")");
    if (!std::isfinite(spec.elevation))
        throw InputError("terrain.synthetic.elevation: must be a finite number (got " +
                         fmt(spec.elevation) + ")");
    if (!(spec.slopeDeg >= 0.0 && spec.slopeDeg <= 89.0))
        throw InputError("terrain.synthetic.slope_deg: must be in [0, 89] (got " + fmt(spec.slopeDeg) + ")");
    if (!std::isfinite(spec.depth) || !(spec.depth >= 0.0))
        throw InputError("terrain.synthetic.depth: must be >= 0 (got " + fmt(spec.depth) + ")");

    const int cols = nodesAlong(spec.sizeX, spec.spacing, "size_x");
    const int rows = nodesAlong(spec.sizeZ, spec.spacing, "size_z");
    const double dx = spec.sizeX / double(cols - 1);
    const double dz = spec.sizeZ / double(rows - 1);

    std::vector<float> h(std::size_t(cols) * std::size_t(rows));
    std::string name;
    if (spec.type == "flat") {
        std::fill(h.begin(), h.end(), float(spec.elevation));
        name = "synthetic flat";
    } else if (spec.type == "slope") {
        const double t = std::tan(spec.slopeDeg * kPi / 180.0);
        for (int r = 0; r < rows; ++r)
            for (int c = 0; c < cols; ++c)
                h[std::size_t(r) * cols + c] = float(spec.elevation - double(c) * dx * t);
        name = "synthetic slope " + fmt(spec.slopeDeg) + "\xC2\xB0";
    } else {  // bowl
        const double cx = 0.5 * spec.sizeX, cz = 0.5 * spec.sizeZ;
        const double R = 0.5 * std::min(spec.sizeX, spec.sizeZ);
        const double R2 = R * R;
        for (int r = 0; r < rows; ++r)
            for (int c = 0; c < cols; ++c) {
                const double ddx = double(c) * dx - cx, ddz = double(r) * dz - cz;
                const double q = (ddx * ddx + ddz * ddz) / R2;
                h[std::size_t(r) * cols + c] =
                    float(q < 1.0 ? spec.elevation - spec.depth * (1.0 - q) : spec.elevation);
            }
        name = "synthetic bowl " + fmt(spec.depth) + " m deep";
    }
    name += " (" + fmt(spec.sizeX) + " x " + fmt(spec.sizeZ) + " m, " + std::to_string(cols) + " x " +
            std::to_string(rows) + " nodes)";

    Heightfield hf(cols, rows, float(dx), float(dz), std::move(h));
    hf.frame.originX = 0.0;
    hf.frame.originY = 0.0;
    hf.frame.unitsPerMetreX = 1.0;
    hf.frame.unitsPerMetreY = 1.0;
    hf.frame.geographic = false;
    hf.frame.crsWkt.clear();
    hf.sourceName = name;
    return hf;
}

}  // namespace gisfluid
