// gisfluid-bench: how fast gisfluid is (issue 5).
//
//   gisfluid-bench                      all Google Benchmark cases (~3-5 min on 2 cores)
//   gisfluid-bench --benchmark_filter=neighbors/grid_ranges   one family
//   gisfluid-bench --summary FILE.json  a short run of everything, headline figures as JSON
//   gisfluid-bench --gpu-summary FILE.json [--gpu-sizes 128000,1000000,4000000,16000000]
//                  [--gpu-budget-s S] [--gpu-sections frames,flood,accelerations,dfsph,reorder,list]
//                                       the GPU path's passes (GpuWcsph) beside the CPU solver's,
//                                       a whole GPU frame with its surface (GpuSurface), and the
//                                       Jacksboro flood with its surface (sizes up to 1M)
//
// Setup shared by every case: particle radius r = 0.05 m, rest spacing s = 2r, support h = 4r
// = 2s (about 33 neighbours on the lattice, self included), rest density 1000 kg/m^3, mass
// rho_0 s^3. Neighbour search and surface use a cube-ish lattice block of exactly N points,
// jittered by +-5% of s; steps and frames use a Simulation holding the same block (addBlock, at
// rest) in a tank whose walls are the box pass. Times are wall-clock (OpenMP threads).
#include <benchmark/benchmark.h>
#if defined(__GNUC__) && !defined(__clang__)
// operator new and delete are both replaced below (malloc/free): not a mismatch
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
#include <malloc.h>
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <new>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gisfluid/core/DepthGrid.h"
#include "gisfluid/core/MarchingCubes.h"
#include "gisfluid/io/PassiveOpenMp.h"
#include "gisfluid/core/NeighborGrid.h"
#include "gisfluid/core/Particles.h"
#include "gisfluid/core/Scene.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/Solver.h"
#include "gisfluid/core/TerrainContact.h"
#ifdef GISFLUID_BENCH_HAVE_GPU
#include "gisfluid/gpu/ComputeContext.h"
#include "gisfluid/gpu/GpuProfiler.h"
#include "gisfluid/gpu/GpuSimulation.h"
#include "gisfluid/gpu/GpuSurface.h"
#include "gisfluid/gpu/GpuWcsph.h"
#endif
#ifdef GISFLUID_BENCH_HAVE_IO
#include "gisfluid/core/Heightfield.h"
#include "gisfluid/io/OutputFile.h"
#include "gisfluid/io/SceneJson.h"
#ifndef GISFLUID_BENCH_TERRAIN_FILE_ONLY
#include "gisfluid/io/DemReader.h"
#endif
#endif

using namespace gisfluid;

// Every operator new is counted, so that the benchmarks can show that a steady step allocates
// nothing (malloc calls of the OpenMP runtime itself are not counted).
namespace {
std::atomic<std::uint64_t> g_allocations{0};
}
void* operator new(std::size_t size) {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
    if (void* p = std::malloc(size ? size : 1)) return p;
    throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace {

constexpr float kRadius = 0.05f;
constexpr float kSpacing = 2.f * kRadius;
constexpr float kH = 4.f * kRadius;
constexpr float kRho0 = 1000.f;
const float kMass = kRho0 * kSpacing * kSpacing * kSpacing;

const std::vector<long> kSizes = {2000, 4000, 8000, 16000, 32000, 64000, 128000, 256000, 512000, 1000000};
const std::vector<long> kTable1 = {2000, 4000, 8000, 16000, 32000, 64000, 128000};
const double kPaperFps[] = {153.4, 94.3, 45.2, 26.4, 14.5, 8.2, 3.8};
const std::vector<long> kBruteSizes = {2000, 4000, 8000};
constexpr long kThreadN = 128000;

double nowS() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// ---------------------------------------------------------------- scenes

struct Dims {
    long nx, ny, nz;
};
/// nx = nz = round(cbrt n), ny layers (the last one may be partial for an exact count).
Dims blockDims(long n) {
    const long a = std::max(1L, std::lround(std::cbrt(double(n))));
    return {a, (n + a * a - 1) / (a * a), a};
}

/// Exactly n points on the s-lattice, x fastest then z then y, jittered by +-5% of s.
void lattice(long n, std::vector<float>& x, std::vector<float>& y, std::vector<float>& z) {
    const Dims d = blockDims(n);
    x.resize(std::size_t(n));
    y.resize(std::size_t(n));
    z.resize(std::size_t(n));
    auto jit = [](std::uint32_t i, std::uint32_t axis) {
        std::uint32_t hsh = i * 2654435761u ^ (axis + 1) * 0x9e3779b9u;
        hsh ^= hsh >> 15;
        hsh *= 0x2c1b3c6du;
        hsh ^= hsh >> 12;
        return (float(hsh >> 8) / 16777216.f - 0.5f) * 0.1f * kSpacing;
    };
    for (long i = 0; i < n; ++i) {
        const long ix = i % d.nx, iz = (i / d.nx) % d.nz, iy = i / (d.nx * d.nz);
        x[i] = (float(ix) + 0.5f) * kSpacing + jit(std::uint32_t(i), 0);
        y[i] = (float(iy) + 0.5f) * kSpacing + jit(std::uint32_t(i), 1);
        z[i] = (float(iz) + 0.5f) * kSpacing + jit(std::uint32_t(i), 2);
    }
}

/// A tank holding a block of about n particles at rest spacing (the block is sc.blocks[0]).
Scene tankScene(long n, const std::string& method) {
    const long a = std::max(1L, std::lround(std::cbrt(double(n))));
    const long ny = std::max(1L, std::lround(double(n) / double(a * a)));
    Scene sc;
    sc.fluid.particleRadius = kRadius;
    sc.fluid.method = method;
    sc.box.enabled = true;
    for (int k = 0; k < 3; ++k) sc.box.min[k] = 0.0;
    sc.box.max[0] = sc.box.max[2] = double(a) * kSpacing;
    sc.box.max[1] = double(ny) * kSpacing * 2.0;
    BlockSpec b;
    b.max[0] = b.max[2] = double(a) * kSpacing;
    b.max[1] = double(ny) * kSpacing;
    sc.blocks.push_back(b);
    return sc;
}

/// tankScene's block in its tank (addBlock), method `method`.
std::unique_ptr<Simulation> makeTank(long n, const std::string& method) {
    const Scene sc = tankScene(n, method);
    SimulationConfig cfg = resolveConfig(sc, nullptr);
    auto sim = std::make_unique<Simulation>(cfg, nullptr);
    sim->addBlock(sc.blocks[0]);
    return sim;
}

MarchingCubesSettings surfaceSettings() {
    MarchingCubesSettings s;
    s.cellSize = kRadius;  // about one particle radius, as the issue asks
    s.supportRadius = kH;
    s.particleMass = kMass;
    s.isoDensity = 0.5f * kRho0;
    return s;
}

struct ThreadScope {  // sets the OpenMP thread count for a case, restores it after
    int saved;
    explicit ThreadScope(int t) : saved(omp_get_max_threads()) { omp_set_num_threads(t); }
    ~ThreadScope() { omp_set_num_threads(saved); }
};

// ---------------------------------------------------------------- neighbour search

enum class Impl { PaperLists, Grid, GridRanges, Brute };
const char* implName(Impl i) {
    switch (i) {
        case Impl::PaperLists: return "paper_lists";
        case Impl::Grid: return "grid";
        case Impl::GridRanges: return "grid_ranges";
        default: return "brute_force";
    }
}

/// Visits every neighbour pair through forEachNeighbor (any grid): sum of r^2 and pair count.
template <class G>
double visitAll(const G& g, long n, std::uint64_t& pairs) {
    double sum = 0.0;
    std::uint64_t cnt = 0;
#pragma omp parallel for schedule(dynamic, 256) reduction(+ : sum, cnt) if (n >= 4096)
    for (long i = 0; i < n; ++i) {
        float s = 0.f;
        std::uint32_t c = 0;
        g.forEachNeighbor(std::uint32_t(i), [&](std::uint32_t, float, float, float, float r2) {
            s += r2;
            ++c;
        });
        sum += s;
        cnt += c;
    }
    pairs = cnt;
    return sum;
}

#ifndef GISFLUID_BENCH_BASELINE
/// The same through the slot-order API the solver passes use (ranges once per cell, rows as
/// contiguous 16-lane vectors), in the solver's shape: per-slot results, summed afterwards.
struct RangeVisitor {
    std::vector<float> sumR2, count;
    double run(const CountingSortGrid& g, long n, std::uint64_t& pairs) {
        sumR2.resize(std::size_t(n));
        count.resize(std::size_t(n));
        const float *X = g.sortedX(), *Y = g.sortedY(), *Z = g.sortedZ();
        const float h2 = g.supportRadius() * g.supportRadius();
        float *S = sumR2.data(), *C = count.data();
        const long blocks = (n + 255) / 256;
        // the lambda is built outside the parallel region (inside it, GCC does not vectorise)
        auto visit = [&](std::uint32_t k, const std::uint32_t (*rng)[2], int nr) {
                    const float xi = X[k], yi = Y[k], zi = Z[k];
                    const float h2l = h2, one = h2 / h2;  // a runtime 1: keeps the select a float blend
                    alignas(64) float ls[16] = {}, lc[16] = {};
                    for (int r = 0; r < nr; ++r) {
                        const std::uint32_t jb = rng[r][0], je = rng[r][1];
                        for (std::uint32_t j0 = jb; j0 < je; j0 += 16) {
                            const int cnt = int(je - j0);
                            const float* xr = X + j0;
                            const float* yr = Y + j0;
                            const float* zr = Z + j0;
#pragma omp simd
                            for (int l = 0; l < 16; ++l) {
                                const bool valid = l < cnt;
                                const float dx = xi - xr[l], dy = yi - yr[l], dz = zi - zr[l];
                                const float r2 = dx * dx + dy * dy + dz * dz;
                                const float keep = (valid && r2 < h2l) ? one : 0.f;
                                ls[l] += keep * r2;
                                lc[l] += keep;
                            }
                        }
                    }
                    float s = 0.f, c = 0.f;
                    for (int l = 0; l < 16; ++l) {
                        s += ls[l];
                        c += lc[l];
                    }
                    S[k] = s;
                    C[k] = c;
                };
#pragma omp parallel for schedule(dynamic, 4) if (n >= 4096)
        for (long b = 0; b < blocks; ++b)
            g.forEachSlotWithStencil(std::size_t(b) * 256,
                                     std::min<std::size_t>(std::size_t(n), std::size_t(b + 1) * 256), visit);
        double sum = 0.0, cnt = 0.0;
        for (long k = 0; k < n; ++k) {
            sum += S[k];
            cnt += C[k];
        }
        pairs = std::uint64_t(cnt);
        return sum;
    }
};
#endif

/// Holds the points and grids of one neighbour case; run() = build + visit all pairs.
struct NeighborCase {
    Impl impl;
    long n;
    std::vector<float> x, y, z;
    LinkedCellGrid lists;
    CountingSortGrid grid;
    BruteForceNeighbors brute;
#ifndef GISFLUID_BENCH_BASELINE
    RangeVisitor ranges;
#endif
    std::uint64_t pairs = 0;
    NeighborCase(Impl i, long count) : impl(i), n(count) { lattice(n, x, y, z); }
    double run() {
        switch (impl) {
            case Impl::PaperLists:
                lists.build(x.data(), y.data(), z.data(), std::size_t(n), kH);
                return visitAll(lists, n, pairs);
            case Impl::Grid:
                grid.build(x.data(), y.data(), z.data(), std::size_t(n), kH);
                return visitAll(grid, n, pairs);
            case Impl::GridRanges:
#ifndef GISFLUID_BENCH_BASELINE
                grid.build(x.data(), y.data(), z.data(), std::size_t(n), kH);
                return ranges.run(grid, n, pairs);
#else
                return 0.0;
#endif
            default:
                brute.build(x.data(), y.data(), z.data(), std::size_t(n), kH);
                return visitAll(brute, n, pairs);
        }
    }
    std::size_t bytes() const {
        return impl == Impl::PaperLists ? lists.memoryBytes() : impl == Impl::Brute ? 0 : grid.memoryBytes();
    }
};

// ---------------------------------------------------------------- step / frame

double sumStages(const StageTimes& t) {
    return t.neighbors + t.density + t.pressure + t.forces + t.terrain + t.integrate + t.emit;
}

/// The stage split of a case's timed calls as counters, `per` turning ms into ns per particle-step.
void setStageCounters(benchmark::State& st, const StageTimes& before, const StageTimes& a, double per) {
    st.counters["neighbors_ns"] = (a.neighbors - before.neighbors) * per;
    st.counters["density_ns"] = (a.density - before.density) * per;
    st.counters["pressure_ns"] = (a.pressure - before.pressure) * per;
    st.counters["forces_ns"] = (a.forces - before.forces) * per;
    st.counters["walls_ns"] = (a.terrain - before.terrain) * per;
    st.counters["integrate_ns"] = (a.integrate - before.integrate) * per;
}

/// dfsph's Jacobi iterations per step over a case's timed calls (0 for the other methods).
void setIterationCounters(benchmark::State& st, const SimulationCounters& c0, const SimulationCounters& c1) {
    const double steps = double(c1.steps - c0.steps);
    auto perStep = [&](std::uint64_t a, std::uint64_t b) { return steps > 0 ? double(b - a) / steps : 0.0; };
    st.counters["density_iterations"] = perStep(c0.densityIterations, c1.densityIterations);
    st.counters["divergence_iterations"] = perStep(c0.divergenceIterations, c1.divergenceIterations);
}

struct StepCase {
    std::unique_ptr<Simulation> sim;
    long n = 0;
    double t0 = 0.0;  ///< simulated time after the warm-up
    StepCase(long count, const std::string& method, int warm = 3) {
        sim = makeTank(count, method);
        n = long(sim->particles().size());
        for (int i = 0; i < warm; ++i) sim->step(1.0 / 30.0);
        t0 = sim->time();
    }
    void run() { sim->step(1.0 / 30.0); }
};

struct FrameCase {
    StepCase step;
    MarchingCubes mc{surfaceSettings()};
    SurfaceMesh mesh;
    explicit FrameCase(long count) : step(count, "wcsph") {}
    void surface() {
        const Particles& p = step.sim->particles();
        mc.extract(p.x.data(), p.y.data(), p.z.data(), p.size(), mesh);
    }
    void run() {
        step.run();
        surface();
    }
};

MarchingCubesSettings surfaceSettings(bool narrowBand, SurfaceKernel kernel = SurfaceKernel::Isotropic) {
    MarchingCubesSettings s = surfaceSettings();
    s.narrowBand = narrowBand;
    s.kernel = kernel;
    return s;
}

struct SurfaceCase {
    std::vector<float> x, y, z;
    MarchingCubes mc;
    SurfaceMesh mesh;
    /// narrowBand = false: the full extraction (every vertex near a particle summed), the
    /// reference the narrow band is measured against (surface_full/...); kernel Anisotropic:
    /// Yu & Turk's kernels (surface_aniso/..., the viewer's default; no narrow band)
    explicit SurfaceCase(long n, bool narrowBand = true, SurfaceKernel kernel = SurfaceKernel::Isotropic)
        : mc(surfaceSettings(narrowBand, kernel)) {
        lattice(n, x, y, z);
    }
    void run() { mc.extract(x.data(), y.data(), z.data(), x.size(), mesh); }
};

#ifdef GISFLUID_BENCH_HAVE_IO
/// --flood-terrain FILE: the flood's DEM as --write-flood-terrain wrote it (a build without GDAL
/// reads only this; a full build reads it instead of the DEM when given).
std::string g_floodTerrainFile;

constexpr const char* kFloodTerrainFormat = "gisfluid flood terrain 1";

#ifndef GISFLUID_BENCH_TERRAIN_FILE_ONLY
/// The grid as readDem gave it, with its map frame, as CBOR (nlohmann::json::to_cbor): the
/// heights and the nodata mask as raw bytes (little-endian float32, uint8), so that every value,
/// NaN included, comes back bit for bit.
std::vector<std::uint8_t> floodTerrainBytes(const Heightfield& t) {
    using nlohmann::json;
    const auto& h = t.heights();
    const auto* hb = reinterpret_cast<const std::uint8_t*>(h.data());
    json j = {{"format", kFloodTerrainFormat},
              {"cols", t.cols()}, {"rows", t.rows()}, {"dx", t.dx()}, {"dz", t.dz()},
              {"heights", json::binary(std::vector<std::uint8_t>(hb, hb + h.size() * sizeof(float)))},
              {"valid", json::binary(std::vector<std::uint8_t>(t.validMask().begin(), t.validMask().end()))},
              {"origin_x", t.frame.originX}, {"origin_y", t.frame.originY},
              {"units_per_metre_x", t.frame.unitsPerMetreX}, {"units_per_metre_y", t.frame.unitsPerMetreY},
              {"geographic", t.frame.geographic}, {"crs_wkt", t.frame.crsWkt},
              {"geotransform", std::vector<double>(t.frame.geoTransform, t.frame.geoTransform + 6)},
              {"source", t.sourceName}};
    return json::to_cbor(j);
}
#endif

/// Reads what floodTerrainBytes wrote; throws naming the file and what is wrong.
Heightfield readFloodTerrain(const std::string& path) {
    using nlohmann::json;
    std::ifstream f(path, std::ios::binary);
    if (!f) throw std::runtime_error(path + ": cannot open the flood terrain file");
    const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    json j;
    try {
        j = json::from_cbor(bytes);
    } catch (const std::exception& e) {
        throw std::runtime_error(path + ": not a flood terrain file (" + e.what() + ")");
    }
    if (!j.is_object() || j.value("format", "") != kFloodTerrainFormat)
        throw std::runtime_error(path + ": not a flood terrain file (format is not '" + kFloodTerrainFormat + "')");
    try {
        const int cols = j.at("cols").get<int>(), rows = j.at("rows").get<int>();
        const auto& hb = j.at("heights").get_binary();
        const auto& vb = j.at("valid").get_binary();
        const std::size_t nodes = std::size_t(std::max(cols, 0)) * std::size_t(std::max(rows, 0));
        if (cols < 2 || rows < 2 || hb.size() != nodes * sizeof(float) || vb.size() != nodes)
            throw std::runtime_error("sizes do not match cols x rows");
        std::vector<float> h(nodes);
        std::memcpy(h.data(), hb.data(), hb.size());
        Heightfield t(cols, rows, j.at("dx").get<float>(), j.at("dz").get<float>(), std::move(h),
                      std::vector<std::uint8_t>(vb.begin(), vb.end()));
        t.frame.originX = j.at("origin_x").get<double>();
        t.frame.originY = j.at("origin_y").get<double>();
        t.frame.unitsPerMetreX = j.at("units_per_metre_x").get<double>();
        t.frame.unitsPerMetreY = j.at("units_per_metre_y").get<double>();
        t.frame.geographic = j.at("geographic").get<bool>();
        t.frame.crsWkt = j.at("crs_wkt").get<std::string>();
        const auto gt = j.at("geotransform").get<std::vector<double>>();
        if (gt.size() != 6) throw std::runtime_error("geotransform has not 6 numbers");
        std::copy(gt.begin(), gt.end(), t.frame.geoTransform);
        t.sourceName = j.at("source").get<std::string>();
        return t;
    } catch (const std::exception& e) {
        throw std::runtime_error(path + ": a broken flood terrain file (" + e.what() + ")");
    }
}

/// The scene's DEM: from `file` (--flood-terrain) when given, else (a build with GDAL) readDem.
Heightfield floodTerrain(const Scene& sc, const std::string& file) {
    if (!sc.terrain.manningRaster.empty())
        throw std::runtime_error("the flood case reads no roughness raster (terrain.manning_raster)");
    if (!file.empty()) return readFloodTerrain(file);
#ifdef GISFLUID_BENCH_TERRAIN_FILE_ONLY
    throw std::runtime_error("this build of gisfluid-bench has no DEM reader: give --flood-terrain FILE "
                             "(written by a full build's --write-flood-terrain FILE)");
#else
    io::DemReadOptions opt;
    opt.band = sc.terrain.band;
    opt.cellSizeIfNoGeoref = sc.terrain.cellSizeIfNoGeoref;
    opt.extraNodata = sc.terrain.nodata;
    return io::readDem(sc.terrain.dem, opt);
#endif
}

Scene floodScene() { return io::loadScene(std::string(GISFLUID_SOURCE_DIR) + "/data/scenes/jacksboro_utm.json"); }

#ifndef GISFLUID_BENCH_TERRAIN_FILE_ONLY
/// --write-flood-terrain FILE: the bundled flood's DEM as read here (GDAL), for a build without it.
int writeFloodTerrain(const std::string& path) {
    try {
        const Scene sc = floodScene();
        const std::vector<std::uint8_t> b = floodTerrainBytes(floodTerrain(sc, ""));
        io::writeFileAtomically(path, std::string(b.begin(), b.end()));
        std::fprintf(stderr, "gisfluid-bench: wrote %s (%zu bytes, the DEM of %s)\n", path.c_str(), b.size(),
                     sc.terrain.dem.c_str());
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "gisfluid-bench: --write-flood-terrain: %s\n", e.what());
        return 2;
    }
}

/// --check-flood-terrain FILE: 0 when FILE holds the flood's DEM exactly as GDAL reads it here
/// (every height bit for bit, the mask, the frame); else 1, saying what differs.
int checkFloodTerrain(const std::string& path) {
    try {
        const Scene sc = floodScene();
        const Heightfield a = floodTerrain(sc, ""), b = readFloodTerrain(path);
        std::string diff;
        if (a.cols() != b.cols() || a.rows() != b.rows() || a.dx() != b.dx() || a.dz() != b.dz()) diff += " size/spacing";
        if (a.heights().size() != b.heights().size() ||
            std::memcmp(a.heights().data(), b.heights().data(), a.heights().size() * sizeof(float)) != 0)
            diff += " heights";
        if (a.validMask() != b.validMask()) diff += " mask";
        if (a.frame.originX != b.frame.originX || a.frame.originY != b.frame.originY ||
            a.frame.unitsPerMetreX != b.frame.unitsPerMetreX || a.frame.unitsPerMetreY != b.frame.unitsPerMetreY ||
            a.frame.geographic != b.frame.geographic || a.frame.crsWkt != b.frame.crsWkt ||
            !std::equal(a.frame.geoTransform, a.frame.geoTransform + 6, b.frame.geoTransform))
            diff += " frame";
        if (a.minHeight() != b.minHeight() || a.maxHeight() != b.maxHeight() || a.validNodes() != b.validNodes())
            diff += " range";
        if (!diff.empty()) {
            std::fprintf(stderr, "gisfluid-bench: %s differs from the DEM in:%s\n", path.c_str(), diff.c_str());
            return 1;
        }
        std::fprintf(stderr, "gisfluid-bench: %s holds the DEM (%d x %d nodes, %zu valid) exactly\n", path.c_str(),
                     a.cols(), a.rows(), a.validNodes());
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "gisfluid-bench: --check-flood-terrain: %s\n", e.what());
        return 2;
    }
}
#endif

/// The bundled Jacksboro flood (data/scenes/jacksboro_utm.json: its DEM, source and defaults)
/// holding about n particles: a lake at rest within 1 km of the source (addBlock skips the
/// points inside the terrain), its level bisected until it holds about n particles; the source
/// keeps emitting. run() is one step; the real-time factor is simulated seconds per wall
/// second.
struct FloodCase {
    std::shared_ptr<const Heightfield> terrain;
    SimulationConfig cfg;
    std::unique_ptr<Simulation> sim;
    long n = 0;
    /// radius > 0 sets fluid.particle_radius (m); warmUp: three CPU steps before run(); the lake
    /// lies within +-halfWidth (m) of the source.
    explicit FloodCase(long target, const std::string& method = "wcsph", double radius = -1.0, bool warmUp = true,
                       double halfWidth = 1000.0) {
        Scene sc = floodScene();
        sc.fluid.method = method;
        if (radius > 0.0) sc.fluid.particleRadius = radius;
        terrain = std::make_shared<const Heightfield>(floodTerrain(sc, g_floodTerrainFile));
        cfg = resolveConfig(sc, terrain.get());
        sim = std::make_unique<Simulation>(cfg, terrain);
        const float lx = float(terrain->frame.localX(sc.sources.at(0).x));
        const float lz = float(terrain->frame.localZ(sc.sources.at(0).y));
        float ground = 0.f;
        terrain->sample(lx, lz, ground);
        // bisect the lake level (the count grows with it) within +-halfWidth of the source: the
        // points of one lattice (spacing 2r, from 100 m below the source's ground) above the
        // terrain and below the level, added in tiles of about 100 m that start at their own
        // lowest ground, so the box's empty points under the terrain never count against
        // fluid.max_particles (a lake of 1 m particles would otherwise need 10^8 of them)
        const double sp = 2.0 * cfg.particleRadius, base = ground - 100.0;
        const long cells = long(std::floor(2.0 * halfWidth / sp + 1e-4)), tileCells = long(std::ceil(100.0 / sp));
        struct Tile { double x0, x1, z0, z1, bottom; };
        std::vector<Tile> tiles;
        for (long tz = 0; tz < cells; tz += tileCells)
            for (long tx = 0; tx < cells; tx += tileCells) {
                Tile t{lx - halfWidth + double(tx) * sp, lx - halfWidth + double(std::min(cells, tx + tileCells)) * sp,
                       lz - halfWidth + double(tz) * sp, lz - halfWidth + double(std::min(cells, tz + tileCells)) * sp,
                       1e30};
                for (double z = t.z0 + 0.5 * sp; z < t.z1; z += sp)
                    for (double x = t.x0 + 0.5 * sp; x < t.x1; x += sp) {
                        float g;
                        if (terrain->sample(float(x), float(z), g)) t.bottom = std::min(t.bottom, double(g));
                    }
                if (t.bottom > 1e29) continue;  // all nodata or off the DEM
                t.bottom = base + std::floor(std::max(0.0, t.bottom - base) / sp) * sp;  // on the lattice
                tiles.push_back(t);
            }
        // the lake at a level: its particle count, or 1e30 past fluid.max_particles
        const auto fill = [&](double level) {
            sim->reset();
            for (const Tile& t : tiles) {
                if (t.bottom + sp > level) continue;
                BlockSpec b;
                b.min[0] = t.x0; b.max[0] = t.x1;
                b.min[2] = t.z0; b.max[2] = t.z1;
                b.min[1] = t.bottom;
                b.max[1] = base + std::floor((level - base) / sp + 1e-4) * sp;
                const double boxPoints = std::floor((b.max[0] - b.min[0]) / sp + 1e-4) *
                                         std::floor((b.max[1] - b.min[1]) / sp + 1e-4) *
                                         std::floor((b.max[2] - b.min[2]) / sp + 1e-4);
                if (double(sim->particles().size()) + boxPoints > double(cfg.maxParticles)) return 1e30;
                try {
                    sim->addBlock(b);
                } catch (const std::exception&) {  // no point of this tile above its ground
                }
            }
            return double(sim->particles().size());
        };
        // the level is on the lattice, so the count moves a layer at a time: keep the closest
        double lo = base, hi = ground + 250.0, best = lo, bestMiss = 1e30;
        for (int it = 0; it < 12; ++it) {
            const double level = 0.5 * (lo + hi);
            const double got = fill(level);
            const double miss = got > 0.0 ? std::abs(std::log(got / double(target))) : 1e30;
            if (miss < bestMiss) { bestMiss = miss; best = level; }
            if (miss < 0.03) break;
            (got < double(target) ? lo : hi) = level;
        }
        fill(best);
        for (const SourceSpec& s : sc.sources) sim->addSource(s);
        n = long(sim->particles().size());
        if (warmUp)
            for (int i = 0; i < 3; ++i) sim->step(1.0 / 4.0);
    }
    double run() { return sim->step(1.0 / 4.0); }
};
#endif

// ---------------------------------------------------------------- memory

std::size_t heapInUse() {
    const struct mallinfo2 mi = mallinfo2();
    return mi.uordblks + mi.hblkhd;
}

struct MemoryReport {
    long n = 0;
    double simulationBytes = 0, surfaceBytes = 0, particleArrays = 0, gridBytes = 0;
};

/// Heap bytes held by a steady simulation of about n particles (after warm-up steps, including
/// the permute scratch, grid and solver buffers), and by the surface extractor and its mesh.
MemoryReport measureMemory(long n) {
    MemoryReport r;
    const std::size_t h0 = heapInUse();
    {
        StepCase sc(n, "wcsph", 17);  // past one reorder (every 16 steps)
        const std::size_t h1 = heapInUse();
        r.n = sc.n;
        r.simulationBytes = double(h1 - h0) / double(sc.n);
        const Particles& p = sc.sim->particles();
        std::size_t floatArrays = 0;  // counted, so a new particle array is not missed
        p.forEachArray([&](const std::vector<float>&) { ++floatArrays; },
                       [](const std::vector<std::uint32_t>&) {});
        r.particleArrays = double(floatArrays * 4 * p.x.capacity()) / double(sc.n);
        r.gridBytes = double(sc.sim->neighborSearch().memoryBytes()) / double(sc.n);
        MarchingCubes mc(surfaceSettings());
        SurfaceMesh mesh;
        mc.extract(p.x.data(), p.y.data(), p.z.data(), p.size(), mesh);
        const std::size_t h2 = heapInUse();
        r.surfaceBytes = double(h2 - h1) / double(sc.n);
    }
    return r;
}

// ---------------------------------------------------------------- Google Benchmark cases

void setThreadsLabel(benchmark::State& st, int threads) {
    st.counters["threads"] = threads;
}

void registerAll() {
    const int maxT = std::max(1, omp_get_max_threads());
    auto neighbors = [](Impl impl, long n, int threads) {
        const std::string name = std::string("neighbors/") + implName(impl) + "/n:" + std::to_string(n) +
                                 "/threads:" + std::to_string(threads);
        benchmark::RegisterBenchmark(name.c_str(), [impl, n, threads](benchmark::State& st) {
            ThreadScope ts(threads);
            NeighborCase c(impl, n);
            c.run();
            double t = 0.0;
            for (auto _ : st) {
                const double t0 = nowS();
                benchmark::DoNotOptimize(c.run());
                t += nowS() - t0;
            }
            st.counters["ns_per_particle"] = t * 1e9 / double(st.iterations()) / double(n);
            st.counters["neighbors_per_particle"] = double(c.pairs) / double(n);
            st.counters["bytes_per_particle"] = double(c.bytes()) / double(n);
            setThreadsLabel(st, threads);
        })->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(0.2);
    };
    for (long n : kSizes) {
        neighbors(Impl::PaperLists, n, maxT);
        neighbors(Impl::Grid, n, maxT);
#ifndef GISFLUID_BENCH_BASELINE
        neighbors(Impl::GridRanges, n, maxT);
#endif
    }
    for (long n : kBruteSizes) neighbors(Impl::Brute, n, maxT);
    neighbors(Impl::Grid, 2000, 1);  // the smoke test's case
    for (int t : {1, 2}) {
        if (t == maxT) continue;
        neighbors(Impl::PaperLists, kThreadN, t);
        neighbors(Impl::Grid, kThreadN, t);
#ifndef GISFLUID_BENCH_BASELINE
        neighbors(Impl::GridRanges, kThreadN, t);
#endif
    }

    auto step = [](const std::string& method, long n, int threads) {
        const std::string name = "step/" + method + "/n:" + std::to_string(n) + "/threads:" + std::to_string(threads);
        benchmark::RegisterBenchmark(name.c_str(), [method, n, threads](benchmark::State& st) {
            ThreadScope ts(threads);
            StepCase c(n, method);
            const StageTimes before = c.sim->stageMs();
            const SimulationCounters count0 = c.sim->counters();
            const std::uint64_t alloc0 = g_allocations.load();
            double t = 0.0;
            for (auto _ : st) {
                const double t0 = nowS();
                c.run();
                t += nowS() - t0;
            }
            st.counters["allocations_per_step"] =
                double(g_allocations.load() - alloc0) / double(st.iterations());
            const StageTimes& a = c.sim->stageMs();
            const double per = 1e6 / double(st.iterations()) / double(c.n);  // ms -> ns per particle-step
            st.counters["particles"] = double(c.n);
            st.counters["ns_per_particle_step"] = t * 1e9 / double(st.iterations()) / double(c.n);
            // methods take steps of different lengths: the cost of a simulated millisecond
            const double simMs = (c.sim->time() - c.t0) * 1e3 / double(st.iterations());
            st.counters["dt_ms"] = simMs;
            st.counters["ns_per_particle_per_sim_ms"] = t * 1e9 / double(st.iterations()) / double(c.n) / simMs;
            setStageCounters(st, before, a, per);
            // dfsph: its two Jacobi solves' iterations per step (0 for the equations of state),
            // which grow with the water's depth in particles, not with memory
            setIterationCounters(st, count0, c.sim->counters());
            setThreadsLabel(st, threads);
        })->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(0.3);
    };
    for (const char* m : {"paper", "wcsph", "dfsph"})
        for (long n : kSizes) step(m, n, maxT);
    for (int t : {1, 2})
        if (t != maxT) step("wcsph", kThreadN, t);

    for (const int variant : {0, 1, 2})
    for (long n : kSizes) {
        // 0: isotropic narrow band, 1: isotropic full, 2: anisotropic (Yu & Turk)
        const bool narrowBand = variant == 0;
        const SurfaceKernel kernel = variant == 2 ? SurfaceKernel::Anisotropic : SurfaceKernel::Isotropic;
        const std::string name =
            std::string(variant == 0 ? "surface/n:" : variant == 1 ? "surface_full/n:" : "surface_aniso/n:") +
            std::to_string(n);
        benchmark::RegisterBenchmark(name.c_str(), [n, narrowBand, kernel](benchmark::State& st) {
            SurfaceCase c(n, narrowBand, kernel);
            c.run();
            double t = 0.0;
            for (auto _ : st) {
                const double t0 = nowS();
                c.run();
                t += nowS() - t0;
            }
            st.counters["surface_ms"] = t * 1e3 / double(st.iterations());
            st.counters["triangles"] = double(c.mc.lastStats().triangles);
            st.counters["cells_visited"] = double(c.mc.lastStats().cellsVisited);
            st.counters["vertices_sampled"] = double(c.mc.lastStats().verticesSampled);
            st.counters["vertices_bounded"] = double(c.mc.lastStats().verticesBounded);
        })->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(0.2);
    }

    for (std::size_t k = 0; k < kTable1.size(); ++k) {
        const long n = kTable1[k];
        const double paper = kPaperFps[k];
        const std::string name = "frame/n:" + std::to_string(n);
        benchmark::RegisterBenchmark(name.c_str(), [n, paper](benchmark::State& st) {
            FrameCase c(n);
            c.surface();
            double t = 0.0;
            for (auto _ : st) {
                const double t0 = nowS();
                c.run();
                t += nowS() - t0;
            }
            const double fps = double(st.iterations()) / t;
            st.counters["particles"] = double(c.step.n);
            st.counters["fps"] = fps;
            st.counters["paper_fps"] = paper;
            st.counters["x_paper"] = fps / paper;
        })->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(0.3);
    }

#ifdef GISFLUID_BENCH_HAVE_IO
    for (const char* m : {"wcsph", "dfsph"})
    for (long n : {30000L, 100000L, 300000L}) {
        const std::string method = m;
        const std::string name = "flood_jacksboro/" + method + "/n:" + std::to_string(n);
        benchmark::RegisterBenchmark(name.c_str(), [n, method](benchmark::State& st) {
            FloodCase c(n, method);
            const StageTimes before = c.sim->stageMs();
            const SimulationCounters count0 = c.sim->counters();
            double t = 0.0, simulated = 0.0;
            for (auto _ : st) {
                const double t0 = nowS();
                simulated += c.run();
                t += nowS() - t0;
            }
            st.counters["particles"] = double(c.n);
            st.counters["realtime_factor"] = simulated / t;
            st.counters["dt_ms"] = simulated * 1e3 / double(st.iterations());
            // where a step on a DEM goes (ns per particle-step), and dfsph's iterations
            const double steps = double(c.sim->counters().steps - count0.steps);
            setStageCounters(st, before, c.sim->stageMs(), steps > 0 ? 1e6 / steps / double(c.n) : 0.0);
            setIterationCounters(st, count0, c.sim->counters());
        })->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(0.3);
    }
#endif

#ifdef GISFLUID_BENCH_HAVE_IO
    // The result rasters' depth pass (DepthGrid::computeSurface, run every frame that records
    // --max-depth, --arrival, --extent or gauges) on the bundled Jacksboro flood: "stream" is the
    // scene as it runs, its release after 300 frames (75 s); "lake" is FloodCase's lake at rest.
    for (long n : {0L, 30000L, 100000L}) {
        const std::string name = n == 0 ? std::string("depth_surface/stream/t:75s") : "depth_surface/lake/n:" + std::to_string(n);
        benchmark::RegisterBenchmark(name.c_str(), [n](benchmark::State& st) {
            FloodCase c(n == 0 ? 1 : n, "dfsph", -1.0, n != 0);
            if (n == 0) {  // the release alone: no lake (reset keeps the source)
                c.sim->reset();
                for (int f = 0; f < 300; ++f) c.sim->advance(0.25);
            }
            DepthGrid grid(*c.terrain);
            const Simulation& sim = *c.sim;
            double t = 0.0;
            for (auto _ : st) {
                const double t0 = nowS();
                grid.computeSurface(sim.particles(), sim.particleRadius(), double(sim.particleVolume()), sim.supportRadius());
                t += nowS() - t0;
            }
            st.counters["particles"] = double(sim.particles().size());
            st.counters["wet_cells"] = double(grid.wetIndices().size());
            st.counters["ns_per_particle"] = t * 1e9 / double(st.iterations()) / double(sim.particles().size());
        })->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(0.3);
    }
#endif

    // The Manning bed's column depths and their gradient (columnDepths) on a stream a particle
    // or two deep, 40 columns wide, as the Jacksboro flood's, running diagonally across the DEM
    // (its box 27x wider than the stream): over the tiles, and over the table of occupied
    // columns (ColumnDepthTable::useTiles false), side by side.
    for (const bool tiled : {true, false})
    for (long n : {32000L, 128000L, 1000000L}) {
        const std::string name = std::string(tiled ? "column_depths/tiles/n:" : "column_depths/table/n:") + std::to_string(n);
        benchmark::RegisterBenchmark(name.c_str(), [n, tiled](benchmark::State& st) {
            const float s = 2.f * kRadius;
            Particles p;
            std::uint64_t seed = 12345;
            auto u = [&seed] { seed = seed * 6364136223846793005ull + 1442695040888963407ull; return float(seed >> 40) / float(1 << 24); };
            const long columns = n * 2 / 3, width = 40;  // 1.5 particles a column
            for (long i = 0; i < n; ++i) {
                const long c = long(u() * float(columns));
                const float along = float(c / width) + u(), across = float(c % width) + u();
                p.push((along + across) * 0.7071f * s, 0.f, (along - across) * 0.7071f * s, 0, 0, 0, 0, std::uint32_t(i));
            }
            std::vector<float> depth, gx, gz;
            ColumnDepthTable table;
            table.useTiles = tiled;
            columnDepths(p, s, double(s) * s * s, depth, table, &gx, &gz);
            if (table.tiled != tiled) {
                st.SkipWithError("the path taken is not the one asked for");
                return;
            }
            double t = 0.0;
            for (auto _ : st) {
                const double t0 = nowS();
                columnDepths(p, s, double(s) * s * s, depth, table, &gx, &gz);
                t += nowS() - t0;
                benchmark::DoNotOptimize(depth.data());
            }
            st.counters["ns_per_particle"] = t * 1e9 / double(st.iterations()) / double(n);
        })->UseRealTime()->Unit(benchmark::kMillisecond)->MinTime(0.3);
    }

    benchmark::RegisterBenchmark("memory/n:1000000", [](benchmark::State& st) {
        MemoryReport r;
        for (auto _ : st) r = measureMemory(1000000);
        st.counters["simulation_bytes_per_particle"] = r.simulationBytes;
        st.counters["surface_bytes_per_particle"] = r.surfaceBytes;
        st.counters["particle_arrays_bytes"] = r.particleArrays;
        st.counters["grid_bytes"] = r.gridBytes;
    })->Iterations(1)->UseRealTime()->Unit(benchmark::kMillisecond);
}

// ---------------------------------------------------------------- --summary

/// Best (minimum) seconds of f over reps, after one warm-up call: at least minReps and until
/// minTime. On a shared machine the minimum is the run that no other process interrupted; the
/// median is kept in `median` for the record.
double bestTime(const std::function<void()>& f, int minReps = 5, double minTime = 0.2, int maxReps = 60,
                double* median = nullptr) {
    f();
    std::vector<double> ts;
    const double start = nowS();
    while (int(ts.size()) < minReps || (nowS() - start < minTime && int(ts.size()) < maxReps)) {
        const double t0 = nowS();
        f();
        ts.push_back(nowS() - t0);
    }
    std::sort(ts.begin(), ts.end());
    if (median) *median = ts[ts.size() / 2];
    return ts.front();
}

/// Least-squares slope of log t over log n.
double logLogSlope(const std::vector<double>& n, const std::vector<double>& t) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    const double k = double(n.size());
    for (std::size_t i = 0; i < n.size(); ++i) {
        const double a = std::log(n[i]), b = std::log(t[i]);
        sx += a; sy += b; sxx += a * a; sxy += a * b;
    }
    return (k * sxy - sx * sy) / (k * sxx - sx * sx);
}

std::string cpuModel() {
    std::ifstream f("/proc/cpuinfo");
    std::string line;
    while (std::getline(f, line))
        if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
    return "unknown";
}

/// How much parallelism the machine gives right now: a busy loop with no memory traffic and no
/// synchronisation, the same work per thread, timed on 1 and on 2 threads; returns 2 t1 / t2
/// (2.0 on two free cores, 1.0 when only one core's worth of time is available).
double parallelControl() {
    auto burn = [](int threads) {
        ThreadScope ts(threads);
        const double t0 = nowS();
        double sum = 0.0;
#pragma omp parallel num_threads(threads) reduction(+ : sum)
        {
            double x = 1.0;
            for (long i = 0; i < 60000000L; ++i) x = x * 1.0000001 + 1e-9;
            sum += x;
        }
        benchmark::DoNotOptimize(sum);
        return nowS() - t0;
    };
    double t1 = 1e30, t2 = 1e30;
    for (int rep = 0; rep < 3; ++rep) {
        t1 = std::min(t1, burn(1));
        t2 = std::min(t2, burn(2));
    }
    return 2.0 * t1 / t2;
}

double load1() {
    double l[3] = {0, 0, 0};
    return getloadavg(l, 3) > 0 ? l[0] : -1.0;
}

/// The machine's closing figures into out, then out as JSON to path. @return main's exit code
int writeSummary(nlohmann::json& out, const std::string& path, double tStart, const char* what) {
    out["machine"]["load1_end"] = load1();
    out["machine"]["summary_seconds"] = nowS() - tStart;
    std::ofstream f(path);
    if (!f) {
        std::fprintf(stderr, "gisfluid-bench: cannot write %s\n", path.c_str());
        return 1;
    }
    f << out.dump(2) << "\n";
    std::fprintf(stderr, "%s: wrote %s (%.0f s)\n", what, path.c_str(), nowS() - tStart);
    return 0;
}

int runSummary(const std::string& path) {
    using nlohmann::json;
    const int maxT = std::max(1, omp_get_max_threads());
    const double tStart = nowS();
    json out;
    const char* policy = std::getenv("OMP_WAIT_POLICY");
    out["machine"] = {{"cpu", cpuModel()}, {"threads", maxT}, {"load1_start", load1()},
                      {"omp_wait_policy", policy ? policy : "default"}};
    out["setup"] = {{"particle_radius_m", kRadius}, {"support_radius_m", kH},
                    {"surface_cell_m", kRadius}, {"timing", "best (minimum) of >= 5 runs after one warm-up (3 for steps at >= 512k); medians in *_median"}};
    auto key = [](long n) { return std::to_string(n); };

    // neighbour search
    json nb;
    for (Impl impl : {Impl::PaperLists, Impl::Grid, Impl::GridRanges, Impl::Brute}) {
#ifdef GISFLUID_BENCH_BASELINE
        if (impl == Impl::GridRanges) continue;
#endif
        const auto& sizes = impl == Impl::Brute ? kBruteSizes : kSizes;
        for (long n : sizes) {
            NeighborCase c(impl, n);
            const double t = bestTime([&] { benchmark::DoNotOptimize(c.run()); }, 5, 0.1);
            nb[implName(impl)][key(n)] = t * 1e9 / double(n);
            if (n == 128000) out["neighbors_per_particle"] = double(c.pairs) / double(n);
        }
        std::fprintf(stderr, "summary: neighbours %s done (%.0f s)\n", implName(impl), nowS() - tStart);
    }
    out["neighbors_ns_per_particle"] = nb;

    // steps, per method, with the stage split at 128k
    json st, stMed, stages, stDt, stSim, dfIt;
    std::vector<double> gN, gT;
    for (const char* m : {"paper", "wcsph", "dfsph"}) {
        for (long n : kSizes) {
            StepCase c(n, m);
            const StageTimes before = c.sim->stageMs();
            const SimulationCounters count0 = c.sim->counters();
            int calls = 0;
            double med = 0.0;
            double total = 0.0;  // every call, warm-up included, as the stage timers see them
            const double t = bestTime(
                [&] {
                    const double t0 = nowS();
                    c.run();
                    total += nowS() - t0;
                    ++calls;
                },
                n >= 512000 ? 3 : 5, 0.15, 60, &med);
            st[m][key(n)] = t * 1e9 / double(c.n);
            stMed[m][key(n)] = med * 1e9 / double(c.n);
            const double dtMs = (c.sim->time() - c.t0) * 1e3 / double(calls);
            stDt[m][key(n)] = dtMs;
            stSim[m][key(n)] = t * 1e9 / double(c.n) / dtMs;
            if (std::string(m) == "dfsph") {
                // the Jacobi solves: iterations per step (mean over the calls) and the pressure
                // stage's cost per particle and iteration, which is the implementation's own
                const SimulationCounters& count1 = c.sim->counters();
                const double steps = double(count1.steps - count0.steps);
                const double its = double(count1.densityIterations - count0.densityIterations +
                                          count1.divergenceIterations - count0.divergenceIterations);
                const double pressureMs = c.sim->stageMs().pressure - before.pressure;
                dfIt["iterations_per_step"][key(n)] = steps > 0 ? its / steps : 0.0;
                dfIt["ns_per_particle_iteration"][key(n)] =
                    its > 0 ? pressureMs * 1e6 / its / double(c.n) : 0.0;
            }
            if (std::string(m) == "wcsph" && n >= 16000) {
                gN.push_back(double(c.n));
                gT.push_back(t);
            }
            if (n == 128000) {
                const StageTimes& a = c.sim->stageMs();
                const double per = 1e6 / double(calls) / double(c.n);
                stages[m] = {{"neighbors", (a.neighbors - before.neighbors) * per},
                             {"density", (a.density - before.density) * per},
                             {"pressure", (a.pressure - before.pressure) * per},
                             {"forces", (a.forces - before.forces) * per},
                             {"walls", (a.terrain - before.terrain) * per},
                             {"integrate", (a.integrate - before.integrate) * per},
                             {"other", (total * 1e3 - (sumStages(a) - sumStages(before))) * per},
                             {"step_mean", total * 1e3 * per}};
            }
        }
        std::fprintf(stderr, "summary: step %s done (%.0f s)\n", m, nowS() - tStart);
    }
    out["step_ns_per_particle"] = st;
    out["step_ns_per_particle_median"] = stMed;
    out["dfsph_solve"] = dfIt;
    out["step_dt_ms"] = stDt;
    out["step_ns_per_particle_per_sim_ms"] = stSim;
    {  // allocations in steady steps (past a reorder), wcsph at 128k
        StepCase c(128000, "wcsph", 17);
        const std::uint64_t a0 = g_allocations.load();
        for (int i = 0; i < 16; ++i) c.run();
        out["allocations_per_step"] = double(g_allocations.load() - a0) / 16.0;
    }
    out["step_stages_ns_per_particle_128000"] = stages;
    {
        const double slope = logLogSlope(gN, gT);
        double worst = 0.0;
        for (std::size_t i = 1; i < gN.size(); ++i)
            worst = std::max(worst, std::pow(gT[i] / gT[i - 1], std::log(2.0) / std::log(gN[i] / gN[i - 1])));
        out["growth_slope"] = slope;
        out["growth"] = {{"what", "wcsph step time vs particle count, 16k..1M, log-log least squares"},
                         {"cost_of_doubling_from_slope", std::pow(2.0, slope)},
                         {"worst_doubling", worst}};
    }

    // surface
    json surf, tris;
    for (long n : kSizes) {
        SurfaceCase c(n);
        const double t = bestTime([&] { c.run(); }, n >= 512000 ? 3 : 5, 0.1);
        surf[key(n)] = t * 1e3;
        tris[key(n)] = {{"triangles", c.mc.lastStats().triangles}, {"cells_visited", c.mc.lastStats().cellsVisited}};
    }
    out["surface_ms"] = surf;
    out["surface_stats"] = tris;
    json surfAniso;
    for (long n : kSizes) {
        SurfaceCase c(n, true, SurfaceKernel::Anisotropic);
        surfAniso[key(n)] = bestTime([&] { c.run(); }, n >= 512000 ? 3 : 5, 0.1) * 1e3;
    }
    out["surface_aniso_ms"] = surfAniso;
    std::fprintf(stderr, "summary: surface done (%.0f s)\n", nowS() - tStart);

    // frames next to Table 1
    json fps, paper;
    for (std::size_t k = 0; k < kTable1.size(); ++k) {
        FrameCase c(kTable1[k]);
        const double t = bestTime([&] { c.run(); }, 5, 0.15);
        fps[key(kTable1[k])] = 1.0 / t;
        paper[key(kTable1[k])] = kPaperFps[k];
    }
    out["frame_fps"] = fps;
    out["paper_table1_fps"] = paper;
    std::fprintf(stderr, "summary: frames done (%.0f s)\n", nowS() - tStart);

#ifdef GISFLUID_BENCH_HAVE_IO
    {  // real-time factor of the bundled Jacksboro flood (a lake at rest around its source)
        json rtf, detail, byMethod;
        try {
            for (const char* m : {"wcsph", "dfsph"})
            for (long n : {30000L, 100000L, 300000L}) {
                FloodCase c(n, m);
                double simulated = 0.0, wall = 0.0;
                for (int i = 0; i < 5; ++i) {
                    const double t0 = nowS();
                    simulated += c.run();
                    wall += nowS() - t0;
                }
                if (std::string(m) == "wcsph") rtf[key(n)] = simulated / wall;  // the default method
                byMethod[m][key(n)] = simulated / wall;
                detail[m][key(n)] = {{"particles", c.n}, {"dt_ms", simulated * 1e3 / 5.0},
                                     {"step_ms", wall * 1e3 / 5.0}};
            }
            out["realtime_factor"] = rtf;
            out["realtime_factor_by_method"] = byMethod;
            out["realtime_detail"] = detail;
        } catch (const std::exception& e) {
            out["realtime_factor"] = std::string("not measured: ") + e.what();
        }
        std::fprintf(stderr, "summary: flood done (%.0f s)\n", nowS() - tStart);
    }
#endif

    // threads: 2 over 1 at 128k, next to what the machine allows at the moment
    out["thread_control"] = {{"what", "busy loop, same work per thread: 2 t1 / t2 (2.0 = two free cores)"},
                             {"before", parallelControl()}};
    {
        double t1, t2, n1, n2;
        {
            ThreadScope ts(1);
            StepCase c(kThreadN, "wcsph");
            t1 = bestTime([&] { c.run(); }, 5, 0.3);
            NeighborCase g(Impl::Grid, kThreadN);
            n1 = bestTime([&] { benchmark::DoNotOptimize(g.run()); }, 5, 0.1);
        }
        {
            ThreadScope ts(2);
            StepCase c(kThreadN, "wcsph");
            t2 = bestTime([&] { c.run(); }, 5, 0.3);
            NeighborCase g(Impl::Grid, kThreadN);
            n2 = bestTime([&] { benchmark::DoNotOptimize(g.run()); }, 5, 0.1);
        }
        out["thread_control"]["after"] = parallelControl();
        out["thread_speedup"] = t1 / t2;
        out["thread_detail"] = {{"what", "wcsph step at 128k, 2 threads over 1"},
                                {"step_ms_1_thread", t1 * 1e3}, {"step_ms_2_threads", t2 * 1e3},
                                {"neighbors_grid_speedup", n1 / n2}};
    }

    // memory
    {
        const MemoryReport r = measureMemory(1000000);
        out["bytes_per_particle"] = r.simulationBytes;
        out["memory"] = {{"particles", r.n},
                         {"simulation_heap_bytes_per_particle", r.simulationBytes},
                         {"particle_arrays_bytes_per_particle", r.particleArrays},
                         {"grid_bytes_per_particle", r.gridBytes},
                         {"surface_extractor_bytes_per_particle", r.surfaceBytes}};
    }
    return writeSummary(out, path, tStart, "summary");
}

#ifdef GISFLUID_BENCH_HAVE_GPU
/// --gpu-summary's state: the JSON so far, written whole (io::writeFileAtomically) after every
/// size of every section, so that a run stopped at its time limit or by a failure still leaves
/// every figure it measured; a size is skipped (and said so in "skipped") once the budget's
/// seconds have passed, or when it fails (its error in "errors"), and the others go on.
struct GpuSummary {
    nlohmann::json out;
    std::string path;
    double tStart = 0.0, budgetS = 1e30;
    /// false (and noted) when the budget is spent: the caller skips this size
    bool withinBudget(const std::string& what, long n) {
        if (nowS() - tStart <= budgetS) return true;
        char budget[32];
        std::snprintf(budget, sizeof(budget), "%g", budgetS);
        out["skipped"].push_back(what + " n = " + std::to_string(n) + ": past --gpu-budget-s " + budget);
        return false;
    }
    void failed(const std::string& what, long n, const std::exception& e) {
        out["errors"].push_back(what + " n = " + std::to_string(n) + ": " + e.what());
        std::fprintf(stderr, "gpu summary: %s, n = %ld failed: %s\n", what.c_str(), n, e.what());
    }
    void save(const char* done, std::size_t n) {
        out["machine"]["load1_end"] = load1();
        out["machine"]["summary_seconds"] = nowS() - tStart;
        io::writeFileAtomically(path, out.dump(2) + "\n");
        std::fprintf(stderr, "gpu summary: %s, n = %zu done (%.0f s)\n", done, n, nowS() - tStart);
    }
};

/// The best of 3 GPU frames (each advanced by frameDt, then surfaced, each after glFinish) after
/// one warm-up frame: the frame's and its surface's wall times (s) and the step count before the
/// last frame.
struct GpuFrameTimes {
    double frame = 1e30, surface = 1e30;
    std::uint64_t stepsBefore = 0;
};
GpuFrameTimes timeGpuFrames(gpu::ComputeContext& ctx, gpu::GpuSimulation& sim, gpu::GpuSurface& mc, double frameDt) {
    GpuFrameTimes t;
    for (int rep = 0; rep < 4; ++rep) {
        t.stepsBefore = sim.counters().steps;
        const double t0 = nowS();
        sim.advance(frameDt);
        ctx.finish();
        const double t1 = nowS();
        mc.extract(sim);
        ctx.finish();
        const double t2 = nowS();
        if (rep > 0) {
            t.frame = std::min(t.frame, t1 - t0);
            t.surface = std::min(t.surface, t2 - t1);
        }
    }
    return t;
}

/// The run's state after its timed frames, read back once, so that a speed is never reported for
/// a run that blew up: particles with a non-finite position or velocity, the largest speed, the
/// clamps the steps applied, and (with a terrain) the particles below the ground by more than r.
nlohmann::json runState(const Particles& p, const SimulationCounters& c, float r, const Heightfield* terrain) {
    std::size_t nonFinite = 0, below = 0;
    double vmax = 0.0, ySum = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
        const float v2 = p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i];
        if (!std::isfinite(p.x[i]) || !std::isfinite(p.y[i]) || !std::isfinite(p.z[i]) || !std::isfinite(v2)) {
            ++nonFinite;
            continue;
        }
        vmax = std::max(vmax, double(v2));
        ySum += p.y[i];
        float g;
        if (terrain && terrain->sample(p.x[i], p.z[i], g) && p.y[i] < g - r) ++below;
    }
    nlohmann::json j = {{"particles", p.size()}, {"nonfinite", nonFinite}, {"max_speed_m_s", std::sqrt(vmax)},
                        {"mean_height_m", p.size() > nonFinite ? ySum / double(p.size() - nonFinite) : 0.0},
                        {"steps", c.steps}, {"speed_clamps", c.speedClamps},
                        {"acceleration_clamps", c.accelerationClamps}, {"max_density_ratio", c.maxDensityRatio},
                        {"sim_time_s", c.simTime}};
    if (terrain) j["below_terrain"] = below;
    return j;
}
nlohmann::json gpuRunSanity(gpu::GpuSimulation& sim, const Heightfield* terrain) {
    return runState(sim.particles(), sim.counters(), float(sim.config().particleRadius), terrain);
}

/// The same frames on the CPU Simulation (the reference), for a size small enough to cost
/// little: the GPU's state beside it says whether this GPU's driver computes what llvmpipe and
/// the CPU do (mean height, largest speed, steps), on a machine where no test runs.
nlohmann::json cpuReferenceState(const Scene& sc, const SimulationConfig& cfg, int frames, double frameDt) {
    Simulation cpu(cfg, nullptr);
    cpu.addBlock(sc.blocks[0]);
    for (int f = 0; f < frames; ++f) cpu.advance(frameDt);
    return runState(cpu.particles(), cpu.counters(), float(cfg.particleRadius), nullptr);
}

/// One more frame (and its surface, when mc is given) with the passes timed on the GPU
/// (GpuProfiler: GL_TIMESTAMP queries, no wait on a hardware driver), for gpu_pass_profiles:
/// where a frame's time goes, pass by pass. Not part of the timed frames above.
void profileGpuFrame(gpu::ComputeContext& ctx, gpu::GpuSimulation& sim, gpu::GpuSurface* mc, double frameDt,
                     const std::string& what, GpuSummary& S) {
    gpu::GpuProfiler& prof = ctx.profiler();
    if (!prof.enable(true)) {
        S.out["gpu_pass_profiles_unavailable"] = prof.unavailableReason();
        return;
    }
    prof.reset();
    const std::uint64_t s0 = sim.counters().steps;
    const double t0 = nowS();
    sim.advance(frameDt);
    if (mc) mc->extract(sim);
    ctx.finish();
    const double wall = nowS() - t0;
    prof.collect();
    nlohmann::json passes = nlohmann::json::array();
    double sum = 0.0;
    for (const gpu::PassTime& p : prof.totals()) {
        passes.push_back({{"name", p.name}, {"ms", p.ms}, {"calls", p.calls}});
        sum += p.ms;
    }
    S.out["gpu_pass_profiles"].push_back({{"what", what}, {"particles", sim.size()},
                                          {"steps", sim.counters().steps - s0}, {"wall_ms", wall * 1e3},
                                          {"passes_ms", sum}, {"waits_for_each_pass", prof.waitsForEachPass()},
                                          {"passes", passes}});
    prof.enable(false);
}

/// A frame with the surface: tankScene's column of n particles settling (wcsph, whole GPU steps:
/// GpuSimulation::advance of one 1/30 s frame), then the GPU Marching Cubes of it (GpuSurface,
/// cell = r, iso = rho_0 / 2, the app's default anisotropic kernel), each after glFinish; the
/// best of 3 successive frames after one warm-up frame. Beside it the isotropic surface of the
/// last frame's particles (gpu_surface_isotropic_ms: the best of 3 extractions).
void gpuWcsphFrames(gpu::ComputeContext& ctx, const std::vector<long>& sizes, GpuSummary& S) {
    auto& out = S.out;
    for (long n : sizes) {
        if (!S.withinBudget("wcsph frame", n)) continue;
        try {
            Scene sc = tankScene(n, "wcsph");
            sc.terrain.bedFriction = "none";  // no terrain: the tank's walls only
            const SimulationConfig cfg = resolveConfig(sc, nullptr);
            gpu::GpuSimulation sim(ctx, cfg, nullptr);
            sim.addBlock(sc.blocks[0]);
            gpu::GpuSurface mc(ctx, gpu::GpuSurface::settingsFor(cfg, 0.5f, SurfaceKernel::Anisotropic));
            const GpuFrameTimes ft = timeGpuFrames(ctx, sim, mc, 1.0 / 30.0);
            const std::string key = std::to_string(sim.size());
            {
                gpu::GpuSurface iso(ctx, gpu::GpuSurface::settingsFor(cfg, 0.5f, SurfaceKernel::Isotropic));
                double best = 1e30;
                for (int rep = 0; rep < 3; ++rep) {
                    const double t0 = nowS();
                    iso.extract(sim);
                    ctx.finish();
                    best = std::min(best, nowS() - t0);
                }
                out["gpu_surface_isotropic_ms"][key] = iso.skipped() ? nlohmann::json(nullptr) : nlohmann::json(best * 1e3);
                out["gpu_surface_isotropic_triangles"][key] = iso.triangles();
            }
            out["gpu_frame_ms"][key] = ft.frame * 1e3;
            out["gpu_frame_steps"][key] = sim.counters().steps - ft.stepsBefore;
            if (mc.skipped()) {
                out["gpu_surface_ms"][key] = nullptr;  // the sparse lattice over its cap (GpuSurface::kMaxActiveBricks)
                out["gpu_frame_with_surface_ms"][key] = nullptr;
            } else {
                out["gpu_surface_ms"][key] = ft.surface * 1e3;
                out["gpu_frame_with_surface_ms"][key] = (ft.frame + ft.surface) * 1e3;
            }
            out["gpu_surface_triangles"][key] = mc.triangles();
            out["gpu_surface_lattice"][key] = {{"active_bricks", mc.activeBricks()},
                                               {"lattice_vertices", mc.latticeVertices()},
                                               {"box_vertices", mc.boxVertices()}};
            // the state after timeGpuFrames' 4 frames of 1/30 s, beside the CPU's after the same
            // 4 (before the profiled frame, which is a fifth)
            out["gpu_frame_state"][key] = gpuRunSanity(sim, nullptr);
            if (n <= 200000) out["cpu_frame_state"][key] = cpuReferenceState(sc, cfg, 4, 1.0 / 30.0);
            profileGpuFrame(ctx, sim, &mc, 1.0 / 30.0, "wcsph frame with surface", S);
            S.save("frame with surface", sim.size());
        } catch (const std::exception& e) {
            S.failed("wcsph frame", n, e);
        }
    }
}

#ifdef GISFLUID_BENCH_HAVE_IO
/// The Jacksboro flood on the GPU with its surface, for the sizes up to 1M: FloodCase's lake at
/// rest within 1 km of the source (the bundled scene, wcsph, its Manning bed and source) with
/// particles of r = 1 m (the flood fidelity: a metre on the 90 m DEM), so that about n
/// particles are a flood a few metres deep over kilometres of valley, moved to the GPU
/// (GpuSimulation beside the CPU Simulation: the source emits into it). Frames of 1/30 s (the
/// viewer's rate) and the sparse-lattice surface of each (cell r, iso rho_0 / 2, the app's default
/// anisotropic kernel), each after
/// glFinish, the best of 3 after a warm-up frame; the real-time factor with the surface is
/// 1/30 s over their sum. `method` wcsph (gpu_jacksboro_flood) or dfsph
/// (gpu_jacksboro_flood_dfsph: its larger steps, about 11 x wcsph's on the CPU's flood, for
/// more passes a step).
void gpuFloodFrames(gpu::ComputeContext& ctx, const std::vector<long>& sizes, GpuSummary& S,
                    const std::string& method) {
    const std::string what = "Jacksboro flood (" + method + ")";
    const std::string key = method == "wcsph" ? "gpu_jacksboro_flood" : "gpu_jacksboro_flood_" + method;
    for (long n : sizes) {
        if (n > 1000000 || !S.withinBudget(what, n)) continue;
        try {
            // +-1 km at 1M (one layer of 2 m spacings over it holds 1M), narrower for fewer
            FloodCase fc(n, method, 1.0, false, std::min(1000.0, std::sqrt(double(n))));
            const SimulationConfig& cfg = fc.sim->config();
            gpu::GpuSimulation sim(ctx, cfg, fc.terrain, *fc.sim);
            gpu::GpuSurface mc(ctx, gpu::GpuSurface::settingsFor(cfg, 0.5f, SurfaceKernel::Anisotropic), fc.terrain.get(),
                               cfg.particleRadius);
            const double frameDt = 1.0 / 30.0;
            const GpuFrameTimes ft = timeGpuFrames(ctx, sim, mc, frameDt);
            nlohmann::json f = {{"particles", sim.size()}, {"particle_radius_m", cfg.particleRadius},
                                {"frame_ms", ft.frame * 1e3}, {"frame_steps", sim.counters().steps - ft.stepsBefore},
                                {"realtime_factor", frameDt / ft.frame}, {"surface_triangles", mc.triangles()},
                                {"active_bricks", mc.activeBricks()}, {"lattice_vertices", mc.latticeVertices()},
                                {"box_vertices", mc.boxVertices()}};
            if (mc.skipped()) {
                f["surface_ms"] = nullptr;
                f["surface_skipped"] = mc.skipReason();
                f["realtime_factor_with_surface"] = nullptr;
            } else {
                f["surface_ms"] = ft.surface * 1e3;
                f["realtime_factor_with_surface"] = frameDt / (ft.frame + ft.surface);
            }
            f["method"] = method;
            profileGpuFrame(ctx, sim, &mc, frameDt, (what + " frame with surface").c_str(), S);
            f["state"] = gpuRunSanity(sim, fc.terrain.get());
            S.out[key][std::to_string(n)] = f;
            S.save((what + " with surface").c_str(), sim.size());
        } catch (const std::exception& e) {
            S.failed(what, n, e);
        }
    }
}
#endif

/// wcsph's densities, pressures and accelerations (grid build, density, EOS, forces: GpuWcsph,
/// no boundary) on the GPU for a lattice block of each size, and the CPU solver's
/// computeAccelerations (with its grid build, the same block, no boundary) beside it up to 1M.
/// Times are wall-clock after glFinish.
void gpuWcsphAccelerations(gpu::ComputeContext& ctx, const std::vector<long>& sizes, GpuSummary& S) {
    SolverParams sp;
    sp.method = "wcsph";
    sp.supportRadius = kH;
    sp.particleMass = 1000.f * kSpacing * kSpacing * kSpacing;
    sp.stiffness = 1000.f * 30.f * 30.f / 7.f;
    sp.viscosity = 1e-6f;
    for (long n : sizes) {
        if (!S.withinBudget("wcsph accelerations", n)) continue;
        try {
            Particles p;
            std::vector<float> x, y, z;
            lattice(n, x, y, z);
            p.resize(std::size_t(n));
            p.x = x; p.y = y; p.z = z;
            gpu::GpuWcsph w(ctx, sp);
            w.setListSkin(0.f);  // the sort and the 27-cell walks every call, as the CPU's beside it
            w.upload(p);
            const double tg = bestTime([&] {
                w.computeAccelerations();
                ctx.gl().Finish();
            }, 3, 0.2, 20);
            const std::string key = std::to_string(n);
            S.out["gpu_wcsph_accelerations_ns_per_particle"][key] = tg * 1e9 / double(n);
            if (n <= 1000000) {
                auto solver = makeSolver(sp);
                solver->setBoundary(nullptr, WallBox{});
                NeighborSearch ns;
                StageTimes ms;
                const double tc = bestTime([&] {
                    ns.build(p, sp.supportRadius);
                    solver->computeAccelerations(p, ns, ms);
                }, 3, 0.2, 20);
                S.out["cpu_wcsph_accelerations_ns_per_particle"][key] = tc * 1e9 / double(n);
                S.out["cpu_over_gpu"][key] = tc / tg;
            }
            S.save("wcsph accelerations", std::size_t(n));
        } catch (const std::exception& e) {
            S.failed("wcsph accelerations", n, e);
        }
    }
}

/// dfsph frames: tankScene's column of n particles settling with dfsph (whole GPU steps,
/// GpuDfsph's passes: GpuSimulation::advance of one 1/30 s frame), timed after glFinish, the
/// best of 3 successive frames after one warm-up frame; with the frame's steps and the density
/// solve's iterations a step (each iteration reads back its residual's 4 words); beside it the
/// same column with the solves walking the grid instead of reading the step's neighbour list
/// (gpu_dfsph_walk_frame_ms).
void gpuDfsphFrames(gpu::ComputeContext& ctx, const std::vector<long>& sizes, GpuSummary& S) {
    for (long n : sizes) {
        if (!S.withinBudget("dfsph frame", n)) continue;
        try {
            Scene sc = tankScene(n, "dfsph");
            sc.terrain.bedFriction = "none";  // no terrain: the tank's walls only, as the wcsph frames
            const SimulationConfig cfg = resolveConfig(sc, nullptr);
            gpu::GpuSimulation sim(ctx, cfg, nullptr);
            sim.addBlock(sc.blocks[0]);
            // beside it the same column whose solves walk the grid's 27 cells (no neighbour
            // list), frame for frame in turn
            gpu::GpuSimulation walks(ctx, cfg, nullptr);
            walks.addBlock(sc.blocks[0]);
            walks.setDfsphPairCapBytes(0);
            double tf = 1e30, tw = 1e30;
            std::uint64_t s0 = 0, i0 = 0;
            for (int rep = 0; rep < 4; ++rep) {
                s0 = sim.counters().steps;
                i0 = sim.counters().densityIterations;
                const double t0 = nowS();
                sim.advance(1.0 / 30.0);
                ctx.finish();
                const double t1 = nowS();
                walks.advance(1.0 / 30.0);
                ctx.finish();
                if (rep > 0) {
                    tf = std::min(tf, t1 - t0);
                    tw = std::min(tw, nowS() - t1);
                }
            }
            const std::string key = std::to_string(sim.size());
            S.out["gpu_dfsph_walk_frame_ms"][key] = tw * 1e3;
            S.out["gpu_dfsph_frame_used_pairs"][key] = sim.dfsphUsedPairs();
            S.out["gpu_dfsph_walk_frame_state"][key] = gpuRunSanity(walks, nullptr);
            const std::uint64_t st = sim.counters().steps - s0;
            S.out["gpu_dfsph_frame_ms"][key] = tf * 1e3;
            S.out["gpu_dfsph_frame_steps"][key] = st;
            S.out["gpu_dfsph_density_iterations_per_step"][key] =
                double(sim.counters().densityIterations - i0) / double(std::max<std::uint64_t>(1, st));
            // after the 4 frames, beside the CPU's after the same 4 (the profiled frame is a fifth)
            S.out["gpu_dfsph_frame_state"][key] = gpuRunSanity(sim, nullptr);
            if (n <= 200000) S.out["cpu_dfsph_frame_state"][key] = cpuReferenceState(sc, cfg, 4, 1.0 / 30.0);
            profileGpuFrame(ctx, sim, nullptr, 1.0 / 30.0, "dfsph frame", S);
            S.save("dfsph frame", sim.size());
        } catch (const std::exception& e) {
            S.failed("dfsph frame", n, e);
        }
    }
}

/// Two GPU runs of the same particles side by side, 16-step rounds in turn: the best round of 3
/// after one warm-up round each, in ms a step (glFinish after each round), into
/// gpu_<section>_step_ms[key] (names[0], names[1], their ratio second over first, the steps), each
/// run's state after them (gpu_<section>_state), and 16 more steps of each with the passes timed
/// (gpu_<section>_pass_ms_per_step): where the difference goes.
void timeSideBySide(gpu::ComputeContext& ctx, GpuSummary& S, const std::string& section, const std::string& key,
                    gpu::GpuSimulation* runs[2], const char* const names[2]) {
    double best[2] = {1e30, 1e30};
    for (int round = 0; round < 4; ++round)
        for (int r = 0; r < 2; ++r) {
            const double t0 = nowS();
            for (int k = 0; k < 16; ++k) runs[r]->step(1.0 / 30.0);
            ctx.finish();
            if (round > 0) best[r] = std::min(best[r], (nowS() - t0) / 16.0);
        }
    S.out["gpu_" + section + "_step_ms"][key] = {{names[0], best[0] * 1e3}, {names[1], best[1] * 1e3},
                                                 {std::string(names[1]) + "_over_" + names[0], best[1] / best[0]},
                                                 {"steps", runs[0]->counters().steps}};
    S.out["gpu_" + section + "_state"][key] = {{names[0], gpuRunSanity(*runs[0], nullptr)},
                                               {names[1], gpuRunSanity(*runs[1], nullptr)}};
    gpu::GpuProfiler& prof = ctx.profiler();
    if (!prof.enable(true)) return;
    for (int r = 0; r < 2; ++r) {
        prof.reset();
        for (int k = 0; k < 16; ++k) runs[r]->step(1.0 / 30.0);
        ctx.finish();
        prof.collect();
        nlohmann::json passes = nlohmann::json::object();
        for (const gpu::PassTime& pt : prof.totals()) passes[pt.name] = pt.ms / 16.0;
        S.out["gpu_" + section + "_pass_ms_per_step"][key][names[r]] = passes;
    }
    prof.enable(false);
}

/// tankScene's wcsph column of n particles, its block filled on the CPU.
Particles tankParticles(long n, SimulationConfig& cfg) {
    Scene sc = tankScene(n, "wcsph");
    sc.terrain.bedFriction = "none";
    cfg = resolveConfig(sc, nullptr);
    Simulation lattice(cfg, nullptr);
    lattice.addBlock(sc.blocks[0]);
    return lattice.particles();
}

/// The reorder (GpuSimulation::reorder, every neighbors.reorder_every steps) against none:
/// tankScene's block of n particles added in a random order (the most a long flow's mixing can
/// leave of the order of emission) to two GPU runs, every 16 steps (the default) and never
/// (timeSideBySide: gpu_reorder_*).
void gpuReorderSteps(gpu::ComputeContext& ctx, const std::vector<long>& sizes, GpuSummary& S) {
    for (long n : sizes) {
        if (!S.withinBudget("reorder", n)) continue;
        try {
            SimulationConfig cfg;
            Particles p = tankParticles(n, cfg);
            p.shuffle(7);
            cfg.reorderEvery = 16;
            gpu::GpuSimulation sorted(ctx, cfg, nullptr);
            cfg.reorderEvery = 0;
            gpu::GpuSimulation mixed(ctx, cfg, nullptr);
            sorted.addParticles(p);
            mixed.addParticles(p);
            gpu::GpuSimulation* runs[2] = {&sorted, &mixed};
            const char* const names[2] = {"reorder_every_16", "never"};
            const std::string key = std::to_string(p.size());
            timeSideBySide(ctx, S, "reorder", key, runs, names);
            S.out["gpu_reorder_step_ms"][key]["reorders"] = sorted.reorders();
            S.save("reorder", p.size());
        } catch (const std::exception& e) {
            S.failed("reorder", n, e);
        }
    }
}

/// wcsph's neighbour list (GpuWcsph: the slots within h (1 + skin), kept while it holds)
/// against the sort and the 27-cell walks every step: tankScene's column of n particles
/// settling, the two runs side by side (timeSideBySide: gpu_list_*), with the list's builds.
void gpuListSteps(gpu::ComputeContext& ctx, const std::vector<long>& sizes, GpuSummary& S) {
    for (long n : sizes) {
        if (!S.withinBudget("list", n)) continue;
        try {
            SimulationConfig cfg;
            const Particles p = tankParticles(n, cfg);
            gpu::GpuSimulation listed(ctx, cfg, nullptr), walked(ctx, cfg, nullptr);
            walked.setWcsphListSkin(0.f);
            listed.addParticles(p);
            walked.addParticles(p);
            gpu::GpuSimulation* runs[2] = {&listed, &walked};
            const char* const names[2] = {"list", "walks"};
            const std::string key = std::to_string(p.size());
            timeSideBySide(ctx, S, "list", key, runs, names);
            S.out["gpu_list_step_ms"][key]["list_builds"] = listed.wcsphListBuilds();
            S.out["gpu_list_step_ms"][key]["list_steps"] = listed.wcsphListSteps();
            S.save("list", p.size());
        } catch (const std::exception& e) {
            S.failed("list", n, e);
        }
    }
}

/// --gpu-summary: in the order of what issue 22 must show, so that a run cut short keeps the
/// headline figures: the wcsph frame with its surface for the sizes up to 1M (in the order
/// given), the Jacksboro flood's real-time factor for them (wcsph, then dfsph), the reorder's
/// steps against none and wcsph's neighbour list against the walks for them, then the frames of the larger sizes, then wcsph's accelerations
/// beside the CPU's, then the dfsph frames.
/// sections: the parts to run, by name (frames, flood, accelerations, dfsph, reorder, list); empty: all.
int runGpuSummary(const std::string& path, const std::vector<long>& sizes, double budgetS,
                  const std::vector<std::string>& sections) {
    const auto want = [&](const char* name) {
        return sections.empty() || std::find(sections.begin(), sections.end(), name) != sections.end();
    };
    GpuSummary S;
    S.path = path;
    S.tStart = nowS();
    S.budgetS = budgetS;
    gpu::ComputeContext ctx;
    S.out["machine"] = {{"cpu", cpuModel()}, {"threads", std::max(1, omp_get_max_threads())},
                        {"load1_start", load1()}, {"gpu_renderer", ctx.renderer()},
                        {"gpu_version", ctx.version()}, {"gpu_context", ctx.kind()}};
    S.out["setup"] = {{"particle_radius_m", kRadius}, {"support_radius_m", kH},
                      {"what", "wcsph accelerations: grid build + density + EOS + forces, no boundary"},
                      {"timing", "best (minimum) of >= 3 runs after one warm-up"},
                      {"sizes", sizes}, {"budget_s", budgetS}, {"sections", sections}};
    S.out["gpu_pass_profiles"] = nlohmann::json::array();
    S.out["skipped"] = nlohmann::json::array();
    S.out["errors"] = nlohmann::json::array();
    std::fprintf(stderr, "gpu summary: %s (%s), %s\n", ctx.renderer().c_str(), ctx.kind(), ctx.version().c_str());
    S.save("context", 0);
    std::vector<long> upTo1M, above1M;
    for (long n : sizes) (n <= 1000000 ? upTo1M : above1M).push_back(n);
    if (want("frames")) gpuWcsphFrames(ctx, upTo1M, S);
#ifdef GISFLUID_BENCH_HAVE_IO
    if (want("flood")) {
        gpuFloodFrames(ctx, upTo1M, S, "wcsph");
        gpuFloodFrames(ctx, upTo1M, S, "dfsph");
    }
#endif
    if (want("reorder")) gpuReorderSteps(ctx, upTo1M, S);
    if (want("list")) gpuListSteps(ctx, upTo1M, S);
    if (want("frames")) gpuWcsphFrames(ctx, above1M, S);
    if (want("accelerations")) gpuWcsphAccelerations(ctx, sizes, S);
    if (want("dfsph")) gpuDfsphFrames(ctx, sizes, S);
    S.save("all", 0);
    return S.out["errors"].empty() ? 0 : 1;
}
#endif

}  // namespace

/// A number of seconds for --gpu-budget-s (finite, > 0); false when it is not one.
static bool parseSeconds(const std::string& v, double& out) {
    char* end = nullptr;
    out = std::strtod(v.c_str(), &end);
    return !v.empty() && *end == '\0' && std::isfinite(out) && out > 0.0;
}

int main(int argc, char** argv) {
    io::reexecWithPassiveOpenMp(argv);  // OpenMP threads wait passively (PassiveOpenMp.h)
    // --flood-terrain FILE applies to every mode (the flood cases' DEM); taken out of argv here
    std::vector<char*> rest;
    for (int i = 0; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--flood-terrain") {
#ifdef GISFLUID_BENCH_HAVE_IO
            if (i + 1 >= argc) {
                std::fprintf(stderr, "gisfluid-bench: --flood-terrain needs a file name\n");
                return 2;
            }
            g_floodTerrainFile = argv[++i];
            continue;
#else
            std::fprintf(stderr, "gisfluid-bench: built without the scene loader (no flood cases)\n");
            return 2;
#endif
        }
        rest.push_back(argv[i]);
    }
    argc = int(rest.size());
    rest.push_back(nullptr);
    argv = rest.data();
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--summary") {
            if (i + 1 >= argc) {
                std::fprintf(stderr, "gisfluid-bench: --summary needs a file name\n");
                return 2;
            }
            return runSummary(argv[i + 1]);
        }
        if (a.rfind("--summary=", 0) == 0) return runSummary(a.substr(10));
        if (a == "--write-flood-terrain" || a == "--check-flood-terrain") {
#if defined(GISFLUID_BENCH_HAVE_IO) && !defined(GISFLUID_BENCH_TERRAIN_FILE_ONLY)
            if (i + 1 >= argc) {
                std::fprintf(stderr, "gisfluid-bench: %s needs a file name\n", a.c_str());
                return 2;
            }
            return a == "--write-flood-terrain" ? writeFloodTerrain(argv[i + 1]) : checkFloodTerrain(argv[i + 1]);
#else
            std::fprintf(stderr, "gisfluid-bench: %s: this build has no DEM reader (GDAL)\n", a.c_str());
            return 2;
#endif
        }
        if (a == "--gpu-summary") {
#ifdef GISFLUID_BENCH_HAVE_GPU
            if (i + 1 >= argc) {
                std::fprintf(stderr, "gisfluid-bench: --gpu-summary needs a file name\n");
                return 2;
            }
            std::vector<long> sizes = {128000, 1000000, 4000000, 16000000};
            double budget = 1e30;
            std::vector<std::string> sections;
            for (int j = i + 2; j < argc; j += 2) {
                const std::string flag = argv[j];
                if (flag != "--gpu-sizes" && flag != "--gpu-budget-s" && flag != "--gpu-sections") {
                    std::fprintf(stderr, "gisfluid-bench: --gpu-summary: unknown option '%s'\n", flag.c_str());
                    return 2;
                }
                if (j + 1 >= argc) {
                    std::fprintf(stderr, "gisfluid-bench: %s needs a value (--gpu-sizes 128000,1000000; --gpu-budget-s 300)\n",
                                 flag.c_str());
                    return 2;
                }
                if (flag == "--gpu-budget-s") {
                    if (!parseSeconds(argv[j + 1], budget)) {
                        std::fprintf(stderr, "gisfluid-bench: --gpu-budget-s: '%s' is not a number of seconds > 0\n",
                                     argv[j + 1]);
                        return 2;
                    }
                    continue;
                }
                if (flag == "--gpu-sections") {
                    const std::string list = argv[j + 1];
                    for (std::size_t at = 0; at <= list.size();) {
                        const std::size_t comma = std::min(list.find(',', at), list.size());
                        const std::string name = list.substr(at, comma - at);
                        static const char* const known[] = {"frames", "flood", "accelerations", "dfsph", "reorder",
                                                            "list"};
                        if (std::find_if(std::begin(known), std::end(known),
                                         [&](const char* k) { return name == k; }) == std::end(known)) {
                            std::fprintf(stderr, "gisfluid-bench: --gpu-sections: '%s' is none of frames, flood, "
                                         "accelerations, dfsph, reorder, list\n", name.c_str());
                            return 2;
                        }
                        sections.push_back(name);
                        at = comma + 1;
                    }
                    continue;
                }
                sizes.clear();
                const std::string list = argv[j + 1];
                std::size_t at = 0;
                while (at <= list.size()) {
                    const std::size_t comma = std::min(list.find(',', at), list.size());
                    const std::string item = list.substr(at, comma - at);
                    char* end = nullptr;
                    const long v = std::strtol(item.c_str(), &end, 10);
                    if (item.empty() || *end != '\0' || v < 1 || v > 100000000L) {
                        std::fprintf(stderr, "gisfluid-bench: --gpu-sizes: '%s' is not a particle count in 1..1e8\n",
                                     item.c_str());
                        return 2;
                    }
                    sizes.push_back(v);
                    at = comma + 1;
                }
            }
            try {
                return runGpuSummary(argv[i + 1], sizes, budget, sections);
            } catch (const std::exception& e) {
                std::fprintf(stderr, "gisfluid-bench: %s\n", e.what());
                return 2;
            }
#else
            std::fprintf(stderr, "gisfluid-bench: built without the gpu library\n");
            return 2;
#endif
        }
    }
    registerAll();
    benchmark::Initialize(&argc, argv);
    if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    return 0;
}
