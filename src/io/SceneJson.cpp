#include "gisfluid/io/SceneJson.h"
#include "gisfluid/io/Hydrograph.h"
#include "gisfluid/io/ManningRaster.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "gisfluid/core/Error.h"
#include "gisfluid/io/FileGuard.h"
#include "gisfluid/core/Solver.h"
#include "gisfluid/core/SyntheticTerrain.h"

namespace gisfluid::io {

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

const double kInf = std::numeric_limits<double>::infinity();

// ---- formatting -------------------------------------------------------------------------------

std::string fmtBound(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return buf;
}

std::string fmtNumber(double v) {
    if (std::isnan(v)) return "nan";
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    char buf[64];
    for (int prec = 15; prec <= 17; ++prec) {  // the shortest form that reads back exactly
        std::snprintf(buf, sizeof buf, "%.*g", prec, v);
        if (std::strtod(buf, nullptr) == v) break;
    }
    return buf;
}

/// A JSON value as the user wrote it, short enough for a one-line message.
std::string show(const json& v) {
    if (v.is_number_float()) return fmtNumber(v.get<double>());
    std::string s = v.dump(-1, ' ', false, json::error_handler_t::replace);
    if (s.size() > 60) s = s.substr(0, 57) + "...";
    return s;
}

std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
}

std::string lower(std::string s) {
    for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

std::string trim(const std::string& s) {
    std::size_t a = 0, b = s.size();
    while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
    while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
    return s.substr(a, b - a);
}

std::size_t editDistance(const std::string& a, const std::string& b) {
    std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
    for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
    for (std::size_t i = 1; i <= a.size(); ++i) {
        cur[0] = i;
        for (std::size_t j = 1; j <= b.size(); ++j) {
            const std::size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
            cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
        }
        std::swap(prev, cur);
    }
    return prev[b.size()];
}

// ---- the keys each object may hold ------------------------------------------------------------

struct Section {
    const char* id;                 // "" = top level, "sources[]" = an element of sources
    std::vector<const char*> keys;
};

const std::vector<Section>& sections() {
    static const std::vector<Section> s = {
        {"", {"$schema", "comment", "description", "terrain", "fluid", "neighbors", "emission",
              "sources", "gauges", "blocks", "box", "time", "render"}},
        {"terrain", {"dem", "synthetic", "band", "nodata", "cell_size_if_no_georef", "vertical_scale",
                     "k_stiff", "k_damp", "contact", "bed_friction", "sheet_pressure", "manning_n", "manning_raster", "sea_level", "imagery"}},
        {"terrain.synthetic", {"type", "size_x", "size_z", "spacing", "elevation", "slope_deg", "depth"}},
        {"fluid", {"method", "device", "particle_radius", "rest_density", "stiffness", "sound_speed",
                   "viscosity", "molecular_viscosity", "gravity", "max_density_error", "max_divergence_error", "max_iterations"}},
        {"neighbors", {"method", "reorder_every"}},
        {"emission", {"default_discharge", "speed"}},
        {"sources[]", {"x", "y", "elevation", "discharge", "start", "end", "hydrograph", "radius"}},
        {"gauges[]", {"x", "y", "name"}},
        {"blocks[]", {"min", "max", "velocity", "spacing"}},
        {"box", {"min", "max"}},
        {"time", {"max_dt", "cfl", "frame_dt", "frames", "seconds"}},
        {"render", {"surface", "iso", "cell_size", "terrain_colour", "water_colour", "surface_kernel", "footprint",
                    "depth_max"}},
    };
    return s;
}

const Section& section(const std::string& id) {
    for (const Section& s : sections())
        if (id == s.id) return s;
    return sections().front();  // not reached
}

/// The key a misspelt `key` most likely meant, as a full path ("" when nothing is close).
std::string suggest(const std::string& key, const std::string& displayPath, const Section& here) {
    const std::string k = lower(key);
    const std::size_t limit = std::max<std::size_t>(2, k.size() / 3);
    std::size_t best = limit + 1;
    std::string bestKey;
    for (const char* cand : here.keys) {
        const std::size_t d = editDistance(k, cand);
        if (d < best) best = d, bestKey = cand;
    }
    if (!bestKey.empty()) return join(displayPath, bestKey);
    // Not a sibling: the same name in another object (e.g. a top-level "particle_radius").
    best = 2;
    std::string bestPath;
    for (const Section& s : sections()) {
        const std::string id = s.id;
        if (&s == &here || id.find("[]") != std::string::npos) continue;
        for (const char* cand : s.keys) {
            const std::size_t d = editDistance(k, cand);
            if (d < best) best = d, bestPath = join(id, cand);
        }
    }
    return bestPath;
}

// ---- value rules ------------------------------------------------------------------------------

struct Range {
    double lo = -kInf;
    bool loOpen = false;
    double hi = kInf;
    bool hiOpen = false;

    bool ok(double v) const {
        if (loOpen ? !(v > lo) : !(v >= lo)) return false;
        if (hiOpen ? !(v < hi) : !(v <= hi)) return false;
        return true;
    }
    std::string text() const {
        const bool hasLo = std::isfinite(lo), hasHi = std::isfinite(hi);
        if (hasLo && hasHi)
            return std::string("must be in ") + (loOpen ? "(" : "[") + fmtBound(lo) + ", " +
                   fmtBound(hi) + (hiOpen ? ")" : "]");
        if (hasLo) return std::string("must be ") + (loOpen ? "> " : ">= ") + fmtBound(lo);
        if (hasHi) return std::string("must be ") + (hiOpen ? "< " : "<= ") + fmtBound(hi);
        return "";
    }
};

Range anyValue() { return {}; }
Range within(double lo, bool loOpen, double hi, bool hiOpen) { return {lo, loOpen, hi, hiOpen}; }

/// The blocks' and the box's corners, local metres: +-10^8 m holds a DEM of the whole Earth
/// (4 x 10^7 m round) and stays a finite float with room for the lattice's arithmetic.
constexpr double kMaxCoordinate = 1e8;
/// A block's initial speed on each axis (m/s): the emission's nozzle speed has the same bound.
constexpr double kMaxBlockSpeed = 1e4;

/// Reads and checks values of one document; every failure is one line naming file and key.
class Validator {
public:
    explicit Validator(std::string file) : m_file(std::move(file)) {}

    [[noreturn]] void fail(const std::string& key, const std::string& msg) const {
        throw InputError(m_file + ": " + (key.empty() ? std::string() : key + ": ") + msg);
    }

    void requireObject(const json& v, const std::string& path) const {
        if (!v.is_object())
            fail(path, "expected an object (got " + show(v) + ")");
    }
    void requireArray(const json& v, const std::string& path) const {
        if (!v.is_array())
            fail(path, "expected an array (got " + show(v) + ")");
    }

    /// Each element of the array doc[key] (none when absent) as an object of the section
    /// "key[]" holding `required`, given to `each` with its path ("key[i]").
    template <class Each>
    void forEachElement(const json& doc, const char* key, std::initializer_list<const char*> required, Each&& each) const {
        if (!doc.contains(key)) return;
        const json& arr = doc.at(key);
        requireArray(arr, key);
        for (std::size_t i = 0; i < arr.size(); ++i) {
            const std::string P = std::string(key) + "[" + std::to_string(i) + "]";
            const json& e = arr[i];
            requireObject(e, P);
            checkKeys(e, P, std::string(key) + "[]");
            for (const char* k : required)
                if (!e.contains(k)) fail(P, std::string("missing required key '") + k + "'");
            each(e, P);
        }
    }

    /// Rejects keys that `sectionId` does not know, with a suggestion.
    void checkKeys(const json& obj, const std::string& displayPath, const std::string& sectionId) const {
        const Section& sec = section(sectionId);
        for (auto it = obj.begin(); it != obj.end(); ++it) {
            const std::string& key = it.key();
            bool known = false;
            for (const char* k : sec.keys)
                if (key == k) known = true;
            if (known) continue;
            const std::string full = join(displayPath, key);
            const std::string hint = suggest(key, displayPath, sec);
            std::string msg = m_file + ": unknown key '" + full + "'";
            if (!hint.empty()) {
                msg += " (did you mean '" + hint + "'?)";
            } else {
                msg += " (known keys";
                msg += displayPath.empty() ? std::string(" at the top level") : " in '" + displayPath + "'";
                msg += ":";
                for (std::size_t i = 0; i < sec.keys.size(); ++i)
                    msg += std::string(i ? ", " : " ") + sec.keys[i];
                msg += ")";
            }
            throw InputError(msg);
        }
    }

    /// A finite number in `range`; false (out untouched) when the key is absent.
    bool number(const json& obj, const std::string& objPath, const char* key, double& out,
                const Range& range) const {
        auto it = obj.find(key);
        if (it == obj.end()) return false;
        out = numberValue(*it, join(objPath, key), range);
        return true;
    }

    double numberValue(const json& v, const std::string& path, const Range& range) const {
        if (!v.is_number()) fail(path, "expected a number (got " + show(v) + ")");
        const double d = v.get<double>();
        if (!std::isfinite(d)) fail(path, "must be a finite number (got " + show(v) + ")");
        if (!range.ok(d)) fail(path, range.text() + " (got " + show(v) + ")");
        return d;
    }

    /// An integral number in [lo, hi] (1e6 counts as an integer).
    bool integer(const json& obj, const std::string& objPath, const char* key, int& out,
                 long long lo, long long hi) const {
        auto it = obj.find(key);
        if (it == obj.end()) return false;
        const std::string path = join(objPath, key);
        const json& v = *it;
        if (!v.is_number()) fail(path, "expected an integer (got " + show(v) + ")");
        const double d = v.get<double>();
        if (!std::isfinite(d)) fail(path, "must be a finite number (got " + show(v) + ")");
        if (d != std::floor(d)) fail(path, "must be an integer (got " + show(v) + ")");
        if (d < double(lo) || d > double(hi)) {
            std::string rule = hi >= INT_MAX ? "must be >= " + std::to_string(lo)
                                             : "must be in [" + std::to_string(lo) + ", " +
                                                   std::to_string(hi) + "]";
            fail(path, rule + " (got " + show(v) + ")");
        }
        out = int(d);
        return true;
    }

    bool string(const json& obj, const std::string& objPath, const char* key, std::string& out) const {
        auto it = obj.find(key);
        if (it == obj.end()) return false;
        if (!it->is_string()) fail(join(objPath, key), "expected a string (got " + show(*it) + ")");
        out = it->get<std::string>();
        return true;
    }

    bool choice(const json& obj, const std::string& objPath, const char* key, std::string& out,
                const std::vector<std::string>& choices, const char* what = "value") const {
        std::string s;
        if (!string(obj, objPath, key, s)) return false;
        if (std::find(choices.begin(), choices.end(), s) == choices.end()) {
            std::string msg = std::string("unknown ") + what + " '" + s + "' (";
            std::size_t best = 3;
            std::string near;
            for (const std::string& c : choices) {
                const std::size_t d = editDistance(lower(s), c);
                if (d < best) best = d, near = c;
            }
            if (!near.empty()) msg += "did you mean '" + near + "'? ";
            msg += "expected one of:";
            for (std::size_t i = 0; i < choices.size(); ++i) msg += std::string(i ? ", " : " ") + choices[i];
            fail(join(objPath, key), msg + ")");
        }
        out = s;
        return true;
    }

    /// [x, y, z] of finite numbers in `range`.
    void vec3(const json& v, const std::string& path, double out[3], const Range& range) const {
        if (!v.is_array() || v.size() != 3)
            fail(path, "expected an array of 3 numbers [x, y, z] (got " + show(v) + ")");
        for (int i = 0; i < 3; ++i)
            out[i] = numberValue(v[std::size_t(i)], path + "[" + std::to_string(i) + "]", range);
    }

    /// min and max (required, local metres within +-kMaxCoordinate) with min < max on every axis.
    void minMax(const json& obj, const std::string& path, double mn[3], double mx[3]) const {
        for (const char* k : {"min", "max"})
            if (!obj.contains(k)) fail(path, std::string("missing required key '") + k + "'");
        vec3(obj.at("min"), path + ".min", mn, within(-kMaxCoordinate, false, kMaxCoordinate, false));
        vec3(obj.at("max"), path + ".max", mx, within(-kMaxCoordinate, false, kMaxCoordinate, false));
        static const char* axis[3] = {"x", "y", "z"};
        for (int i = 0; i < 3; ++i)
            if (!(mn[i] < mx[i]))
                fail(path, std::string("min must be < max on every axis (got ") + axis[i] + ": min " +
                               fmtNumber(mn[i]) + ", max " + fmtNumber(mx[i]) + ")");
    }

private:
    std::string m_file;
};

// ---- the document -> Scene ---------------------------------------------------------------------

void readTerrain(const Validator& V, const json& t, TerrainSpec& out, bool& hasDem) {
    const std::string P = "terrain";
    V.requireObject(t, P);
    V.checkKeys(t, P, "terrain");
    if (V.string(t, P, "dem", out.dem)) {
        if (trim(out.dem).empty()) V.fail("terrain.dem", "must not be empty");
        hasDem = true;
    }
    if (t.contains("synthetic")) {
        const std::string S = "terrain.synthetic";
        const json& s = t.at("synthetic");
        V.requireObject(s, S);
        V.checkKeys(s, S, S);
        SyntheticTerrain& st = out.syntheticSpec;
        V.choice(s, S, "type", st.type, {"flat", "slope", "bowl"}, "type");
        V.number(s, S, "size_x", st.sizeX, within(0, true, 1e6, false));
        V.number(s, S, "size_z", st.sizeZ, within(0, true, 1e6, false));
        V.number(s, S, "spacing", st.spacing, within(0, true, 1e4, false));
        V.number(s, S, "elevation", st.elevation, within(-1e5, false, 1e5, false));
        V.number(s, S, "slope_deg", st.slopeDeg, within(0, false, 89, false));
        V.number(s, S, "depth", st.depth, within(0, false, 1e5, false));
        const std::pair<const char*, double> sizes[2] = {{"size_x", st.sizeX}, {"size_z", st.sizeZ}};
        for (const auto& [key, size] : sizes) {
            const double nodes = std::round(size / st.spacing) + 1.0;
            if (!(nodes <= double(kMaxSyntheticNodesPerAxis)))
                V.fail(S + "." + key, fmtNumber(size) + " m at spacing " + fmtNumber(st.spacing) +
                                          " m gives " + fmtBound(nodes) + " nodes, more than " +
                                          std::to_string(kMaxSyntheticNodesPerAxis) + " per axis");
        }
        out.synthetic = true;
    }
    V.integer(t, P, "band", out.band, 1, INT_MAX);
    V.number(t, P, "nodata", out.nodata, anyValue());
    V.number(t, P, "cell_size_if_no_georef", out.cellSizeIfNoGeoref, within(0, true, 1e6, false));
    V.number(t, P, "vertical_scale", out.verticalScale, within(0, true, 100, false));
    V.number(t, P, "k_stiff", out.kStiff, within(0, true, 1e12, false));
    V.number(t, P, "k_damp", out.kDamp, within(0, false, 1e9, false));
    V.choice(t, P, "contact", out.contact, {"paper", "penalty"}, "contact model");
    V.choice(t, P, "bed_friction", out.bedFriction, {"log_law", "manning", "none"}, "bed friction");
    V.choice(t, P, "sheet_pressure", out.sheetPressure, {"depth_averaged", "none"}, "sheet pressure");
    // Strickler's k_s = (21.1 n)^6 is a sand roughness: at n = 0.05 it is 1.4 m already
    V.number(t, P, "manning_n", out.manningN, within(0, false, kMaxManningN, false));
    // Display only (the sea is drawn, not simulated), in the DEM's height units: any finite value.
    V.number(t, P, "sea_level", out.seaLevel, within(-1e5, false, 1e5, false));
    if (V.string(t, P, "manning_raster", out.manningRaster)) {
        if (trim(out.manningRaster).empty()) V.fail("terrain.manning_raster", "must not be empty");
        if (!hasDem)
            V.fail("terrain.manning_raster", "a roughness raster lies on a DEM: it needs terrain.dem");
    }
    if (V.string(t, P, "imagery", out.imagery)) {
        if (trim(out.imagery).empty()) V.fail("terrain.imagery", "must not be empty");
        if (!hasDem) V.fail("terrain.imagery", "an imagery raster lies on a DEM: it needs terrain.dem");
    }
    if (hasDem && out.synthetic)
        V.fail(P, "give either terrain.dem or terrain.synthetic, not both");
}

Scene buildScene(const json& doc, const std::string& label, const std::string& scenePath,
                 bool resolveDem) {
    const Validator V(label);
    if (!doc.is_object()) V.fail("", "expected a JSON object at the top level (got " + show(doc) + ")");
    V.checkKeys(doc, "", "");

    Scene sc;
    sc.path = scenePath;
    std::string ignored;
    V.string(doc, "", "$schema", ignored);
    V.string(doc, "", "comment", ignored);
    V.string(doc, "", "description", sc.description);

    bool hasDem = false;
    if (doc.contains("terrain")) readTerrain(V, doc.at("terrain"), sc.terrain, hasDem);

    if (doc.contains("fluid")) {
        const std::string P = "fluid";
        const json& f = doc.at(P);
        V.requireObject(f, P);
        V.checkKeys(f, P, P);
        FluidSpec& o = sc.fluid;
        V.choice(f, P, "method", o.method, solverMethods(), "method");
        V.choice(f, P, "device", o.device, {"cpu", "gpu"}, "device");
        V.number(f, P, "particle_radius", o.particleRadius, within(1e-4, false, 1000, false));
        V.number(f, P, "rest_density", o.restDensity, within(1, false, 1e5, false));
        V.number(f, P, "stiffness", o.stiffness, within(0, true, 1e12, false));
        V.number(f, P, "sound_speed", o.soundSpeed, within(0, true, 1e4, false));
        V.number(f, P, "viscosity", o.viscosity, within(0, false, 1e6, false));
        V.number(f, P, "molecular_viscosity", o.molecularViscosity, within(0, true, 1e6, false));
        V.number(f, P, "gravity", o.gravity, within(0, false, 1000, false));
        V.number(f, P, "max_density_error", o.maxDensityErrorPercent, within(0, false, 100, false));
        V.number(f, P, "max_divergence_error", o.maxDivergenceErrorPercent, within(0, false, 100, false));
        V.integer(f, P, "max_iterations", o.maxIterations, 1, 100000);
    }

    if (doc.contains("neighbors")) {
        const std::string P = "neighbors";
        const json& n = doc.at(P);
        V.requireObject(n, P);
        V.checkKeys(n, P, P);
        V.choice(n, P, "method", sc.neighbors.method, {"grid", "paper"}, "method");
        V.integer(n, P, "reorder_every", sc.neighbors.reorderEvery, 0, INT_MAX);
    }

    if (doc.contains("emission")) {
        const std::string P = "emission";
        const json& e = doc.at(P);
        V.requireObject(e, P);
        V.checkKeys(e, P, P);
        V.number(e, P, "default_discharge", sc.emission.defaultDischarge, within(0, true, 1e7, false));
        V.number(e, P, "speed", sc.emission.speed, within(0, true, 1e4, false));
    }

    V.forEachElement(doc, "sources", {"x", "y"}, [&](const json& s, const std::string& P) {
        SourceSpec src;
        V.number(s, P, "x", src.x, anyValue());
        V.number(s, P, "y", src.y, anyValue());
        V.number(s, P, "elevation", src.elevation, anyValue());
        V.number(s, P, "discharge", src.discharge, within(0, true, kMaxDischarge, false));
        V.number(s, P, "radius", src.radius, within(0, false, 1e5, false));
        if (V.string(s, P, "hydrograph", src.hydrograph)) {
            if (s.contains("discharge"))
                V.fail(P, "give either discharge or hydrograph, not both");
            fs::path hp(src.hydrograph);
            if (hp.is_relative() && !scenePath.empty()) hp = fs::path(scenePath).parent_path() / hp;
            src.hydrograph = hp.lexically_normal().string();
            try {
                readHydrograph(src.hydrograph, src.hydroTime, src.hydroDischarge);
            } catch (const InputError& e) {
                V.fail(P + ".hydrograph", e.what());
            }
        }
        V.number(s, P, "start", src.start, within(0, false, kMaxScheduleSeconds, false));
        if (V.number(s, P, "end", src.end, anyValue()) && !(src.end > src.start))
            V.fail(P + ".end", "must be > start (got end " + show(s.at("end")) + ", start " +
                                   fmtNumber(src.start) + ")");
        src.label = P;
        sc.sources.push_back(src);
    });

    V.forEachElement(doc, "gauges", {"x", "y"}, [&](const json& g, const std::string& P) {
        GaugeSpec gs;
        V.number(g, P, "x", gs.x, anyValue());
        V.number(g, P, "y", gs.y, anyValue());
        V.string(g, P, "name", gs.name);
        sc.gauges.push_back(gs);
    });

    if (doc.contains("blocks")) {
        const json& arr = doc.at("blocks");
        V.requireArray(arr, "blocks");
        for (std::size_t i = 0; i < arr.size(); ++i) {
            const std::string P = "blocks[" + std::to_string(i) + "]";
            const json& b = arr[i];
            V.requireObject(b, P);
            V.checkKeys(b, P, "blocks[]");
            BlockSpec blk;
            V.minMax(b, P, blk.min, blk.max);
            if (b.contains("velocity"))
                V.vec3(b.at("velocity"), P + ".velocity", blk.velocity, within(-kMaxBlockSpeed, false, kMaxBlockSpeed, false));
            V.number(b, P, "spacing", blk.spacing, within(0, true, 1000, false));
            sc.blocks.push_back(blk);
        }
    }

    if (doc.contains("box")) {
        const json& b = doc.at("box");
        V.requireObject(b, "box");
        V.checkKeys(b, "box", "box");
        V.minMax(b, "box", sc.box.min, sc.box.max);
        sc.box.enabled = true;
    }

    if (doc.contains("time")) {
        const std::string P = "time";
        const json& t = doc.at(P);
        V.requireObject(t, P);
        V.checkKeys(t, P, P);
        V.number(t, P, "max_dt", sc.time.maxDt, within(0, true, 3600, false));
        V.number(t, P, "cfl", sc.time.cfl, within(0, true, 1, false));
        V.number(t, P, "frame_dt", sc.time.frameDt, within(0, true, 60, false));
        V.integer(t, P, "frames", sc.time.frames, 0, 10000000);
        V.number(t, P, "seconds", sc.time.seconds, within(0, true, 1e12, false));
    }

    if (doc.contains("render")) {
        const std::string P = "render";
        const json& r = doc.at(P);
        V.requireObject(r, P);
        V.checkKeys(r, P, P);
        V.choice(r, P, "surface", sc.render.surface, {"mesh", "particles", "none"}, "surface");
        V.number(r, P, "iso", sc.render.iso, within(0, true, 10, true));
        V.number(r, P, "cell_size", sc.render.cellSize, within(0, true, 1000, false));
        V.choice(r, P, "terrain_colour", sc.render.terrainColour, {"elevation", "roughness", "imagery"}, "terrain colour");
        V.choice(r, P, "water_colour", sc.render.waterColour, {"depth", "speed"}, "water colour");
        V.choice(r, P, "surface_kernel", sc.render.surfaceKernel, {"anisotropic", "isotropic"}, "surface kernel");
        V.choice(r, P, "footprint", sc.render.footprint, {"none", "max_depth"}, "footprint");
        V.number(r, P, "depth_max", sc.render.depthMax, within(0, true, 1e5, false));
    }

    if (!hasDem && !sc.terrain.synthetic && !sc.box.enabled)
        V.fail("terrain", "a scene needs terrain.dem (a raster file) or terrain.synthetic, "
                          "or a box (a box-only validation tank)");

    if (hasDem && resolveDem) {
        const fs::path dem(sc.terrain.dem);
        const fs::path base = fs::path(scenePath).parent_path();
        if (dem.is_relative() && !base.empty())
            sc.terrain.dem = (base / dem).lexically_normal().string();
        const fs::path manning(sc.terrain.manningRaster);
        if (!sc.terrain.manningRaster.empty() && manning.is_relative() && !base.empty())
            sc.terrain.manningRaster = (base / manning).lexically_normal().string();
        const fs::path imagery(sc.terrain.imagery);
        if (!sc.terrain.imagery.empty() && imagery.is_relative() && !base.empty())
            sc.terrain.imagery = (base / imagery).lexically_normal().string();
    }
    return sc;
}

// ---- overrides --------------------------------------------------------------------------------

bool isIndex(const std::string& s) {
    return !s.empty() && s.size() <= 9 &&
           std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

const char* kindOf(const json& v) {
    switch (v.type()) {
        case json::value_t::string: return "a string";
        case json::value_t::boolean: return "a boolean";
        case json::value_t::number_integer:
        case json::value_t::number_unsigned:
        case json::value_t::number_float: return "a number";
        case json::value_t::null: return "null";
        default: return "a value";
    }
}

json parseOverrideValue(const std::string& text) {
    const std::string t = trim(text);
    if (t.empty()) return json(std::string());
    json v = json::parse(t, nullptr, /*allow_exceptions=*/false);
    if (!v.is_discarded()) return v;
    // Numbers JSON cannot hold (nan, inf, 1e999) stay numbers, so that validation names them.
    char* end = nullptr;
    const double d = std::strtod(t.c_str(), &end);
    if (end == t.c_str() + t.size()) return json(d);
    return json(t);
}

// ---- reading a file ---------------------------------------------------------------------------

/// Refuses, in one linear pass before parsing, a scene nested deeper than kMaxSceneNesting:
/// parsing and naming the keys of a pathologically nested file costs time and memory that grow
/// with the square of its depth (a 200 KB file of nested arrays took minutes and gigabytes).
void checkSceneNesting(const std::string& text, const std::string& label) {
    int depth = 0;
    std::size_t line = 1;
    bool inString = false;
    for (std::size_t i = 0; i < text.size(); ++i) {
        const char c = text[i];
        if (c == '\n') ++line;
        if (inString) {
            if (c == '\\') ++i;
            else if (c == '"') inString = false;
            continue;
        }
        if (c == '"') {
            inString = true;
        } else if (c == '/' && i + 1 < text.size() && text[i + 1] == '/') {
            while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
        } else if (c == '/' && i + 1 < text.size() && text[i + 1] == '*') {
            for (i += 2; i + 1 < text.size() && !(text[i] == '*' && text[i + 1] == '/'); ++i)
                if (text[i] == '\n') ++line;
            ++i;
        } else if (c == '[' || c == '{') {
            if (++depth > kMaxSceneNesting)
                throw InputError(label + ": nested deeper than " + std::to_string(kMaxSceneNesting) +
                                 " levels at line " + std::to_string(line) + " (a scene needs 4)");
        } else if (c == ']' || c == '}') {
            --depth;
        }
    }
}

json parseSceneText(const std::string& text, const std::string& label) {
    // Duplicate keys would silently keep the last value: reject them, naming the key path.
    struct Frame {
        bool array = false;
        std::string path;
        std::set<std::string> keys;
        std::string lastKey;
        std::size_t count = 0;
    };
    std::vector<Frame> stack;
    auto childPath = [&]() -> std::string {
        if (stack.empty()) return "";
        const Frame& f = stack.back();
        if (f.array) return f.path + "[" + std::to_string(f.count) + "]";
        return join(f.path, f.lastKey);
    };
    json::parser_callback_t cb = [&](int, json::parse_event_t ev, json& parsed) -> bool {
        switch (ev) {
            case json::parse_event_t::object_start:
            case json::parse_event_t::array_start: {
                Frame f;
                f.array = ev == json::parse_event_t::array_start;
                f.path = childPath();
                stack.push_back(std::move(f));
                break;
            }
            case json::parse_event_t::key: {
                if (stack.empty()) break;
                Frame& f = stack.back();
                const std::string k = parsed.is_string() ? parsed.get<std::string>() : parsed.dump();
                if (!f.keys.insert(k).second)
                    throw InputError(label + ": duplicate key '" + join(f.path, k) + "'");
                f.lastKey = k;
                break;
            }
            case json::parse_event_t::object_end:
            case json::parse_event_t::array_end:
                if (!stack.empty()) stack.pop_back();
                if (!stack.empty() && stack.back().array) ++stack.back().count;
                break;
            case json::parse_event_t::value:
                if (!stack.empty() && stack.back().array) ++stack.back().count;
                break;
        }
        return true;
    };
    try {
        return json::parse(text, cb, /*allow_exceptions=*/true, /*ignore_comments=*/true);
    } catch (const json::parse_error& e) {
        const std::string what = e.what();
        std::size_t line = 0, column = 0;
        std::smatch m;
        static const std::regex lc("line ([0-9]+), column ([0-9]+)");
        if (std::regex_search(what, m, lc)) {
            line = std::stoul(m[1].str());
            column = std::stoul(m[2].str());
        } else {  // count from the byte offset
            line = 1;
            column = 0;
            const std::size_t end = std::min<std::size_t>(e.byte, text.size());
            for (std::size_t i = 0; i < end; ++i) {
                if (text[i] == '\n') ++line, column = 0;
                else ++column;
            }
        }
        std::string reason = what;
        const std::size_t pe = what.find("parse error");
        if (pe != std::string::npos) {
            const std::size_t colon = what.find(": ", pe);
            if (colon != std::string::npos) reason = what.substr(colon + 2);
        }
        for (char& c : reason)
            if (c == '\n' || c == '\r') c = ' ';
        throw InputError(label + ": not valid JSON at line " + std::to_string(line) + ", column " +
                         std::to_string(column) + ": " + reason);
    } catch (const json::exception& e) {  // e.g. out_of_range 406: a number too large for a double
        std::string reason = e.what();
        const std::size_t close = reason.find("] ");
        if (reason.rfind("[json.exception", 0) == 0 && close != std::string::npos)
            reason = reason.substr(close + 2);
        for (char& c : reason)
            if (c == '\n' || c == '\r') c = ' ';
        throw InputError(label + ": not valid JSON: " + reason);
    }
}

}  // namespace

// ---- public API -------------------------------------------------------------------------------

void applyOverride(json& doc, const std::string& assignment) {
    const std::string where = "--set '" + assignment + "'";
    const std::size_t eq = assignment.find('=');
    if (eq == std::string::npos)
        throw InputError(where + ": expected key=value, e.g. fluid.stiffness=1e6");
    const std::string key = trim(assignment.substr(0, eq));
    if (key.empty()) throw InputError(where + ": empty key before '='");

    std::vector<std::string> segs;
    for (std::size_t a = 0;;) {
        const std::size_t dot = key.find('.', a);
        segs.push_back(key.substr(a, dot == std::string::npos ? std::string::npos : dot - a));
        if (dot == std::string::npos) break;
        a = dot + 1;
    }
    for (const std::string& s : segs)
        if (s.empty()) throw InputError(where + ": empty key segment in '" + key + "'");

    if (doc.is_null()) doc = json::object();
    json* node = &doc;
    std::string prefix;
    for (std::size_t i = 0; i < segs.size(); ++i) {
        const std::string& seg = segs[i];
        if (node->is_array()) {
            if (!isIndex(seg))
                throw InputError(where + ": '" + prefix + "' is an array; use an index, e.g. '" +
                                 prefix + ".0'");
            const std::size_t idx = std::stoul(seg);
            if (idx > node->size())
                throw InputError(where + ": index " + seg + " is out of range ('" + prefix + "' has " +
                                 std::to_string(node->size()) + " elements)");
            if (idx == node->size()) node->push_back(nullptr);
            node = &(*node)[idx];
        } else if (node->is_object()) {
            node = &(*node)[seg];
        } else {
            throw InputError(where + ": '" + prefix + "' is " + kindOf(*node) +
                             ", not an object or array");
        }
        prefix = join(prefix, seg);
        if (i + 1 < segs.size() && node->is_null())
            *node = isIndex(segs[i + 1]) ? json::array() : json::object();
    }
    *node = parseOverrideValue(assignment.substr(eq + 1));
}

Scene sceneFromJson(const json& doc, const std::string& path) {
    return buildScene(doc, path, path, /*resolveDem=*/true);
}

namespace {

/// --source entries become scene sources, after the file's own, before the overrides (so that
/// --set sources.N.* reaches them); returns how many sources the document held before.
std::size_t appendSources(json& doc, const std::vector<ExtraSource>& extra) {
    std::size_t own = 0;
    if (doc.contains("sources") && doc.at("sources").is_array()) own = doc.at("sources").size();
    if (extra.empty() || (doc.contains("sources") && !doc.at("sources").is_array())) return own;  // validation names it
    json& arr = doc["sources"];
    if (arr.is_null()) arr = json::array();
    for (const ExtraSource& e : extra) {
        json s = {{"x", e.x}, {"y", e.y}};
        if (e.discharge > 0.0) s["discharge"] = e.discharge;
        arr.push_back(s);
    }
    return own;
}

void labelSources(Scene& sc, std::size_t own, const std::vector<ExtraSource>& extra) {
    for (std::size_t i = 0; i < extra.size() && own + i < sc.sources.size(); ++i)
        sc.sources[own + i].label = extra[i].label;
}

}  // namespace

Scene loadScene(const std::string& path, const std::vector<std::string>& overrides,
                const std::vector<ExtraSource>& extraSources) {
    return sceneFromText(readTextInput("scene", path, kMaxSceneBytes), path, overrides, extraSources);
}

Scene sceneFromText(const std::string& text, const std::string& path, const std::vector<std::string>& overrides,
                    const std::vector<ExtraSource>& extraSources) {
    if (text.size() > kMaxSceneBytes)
        throw InputError(path + ": the scene is " + std::to_string(text.size()) + " bytes, over the " +
                         std::to_string(kMaxSceneBytes) + " a scene may have");
    checkSceneNesting(text, path);

    std::string body = text;
    if (body.size() >= 3 && body.compare(0, 3, "\xEF\xBB\xBF") == 0) body = body.substr(3);
    if (trim(body).empty()) throw InputError(path + ": the scene file is empty");

    json doc = parseSceneText(text, path);
    if (!doc.is_object())
        throw InputError(path + ": expected a JSON object at the top level (got " + show(doc) + ")");
    const std::size_t own = appendSources(doc, extraSources);
    for (const std::string& o : overrides) applyOverride(doc, o);
    Scene sc = sceneFromJson(doc, path);
    labelSources(sc, own, extraSources);
    return sc;
}

Scene sceneForDem(const std::string& demPath, const std::vector<std::string>& overrides,
                  const std::vector<ExtraSource>& extraSources) {
    json doc = {{"terrain", {{"dem", demPath}}}};
    appendSources(doc, extraSources);
    for (const std::string& o : overrides) applyOverride(doc, o);
    Scene sc = buildScene(doc, demPath + " (--set)", "", /*resolveDem=*/false);
    labelSources(sc, 0, extraSources);
    return sc;
}

}  // namespace gisfluid::io
