// gisfluid-validate: every fluid method against reference data, at several resolutions, with the
// wall time each run cost (the work-precision diagram). Cases:
//   hydrostatic   fluid at rest in a tank: SPH pressure at probes against rho_0 g (H - y)
//   dam_break     a column of width a and height 2a collapses: front Z/a against T = t sqrt(2g/a),
//                 Martin & Moyce (1952) n^2 = 2 and Koshizuka & Oka (1996)
//   volume        emitted volume against the integral of Q dt, and what is left in the domain
//   slope_slide   a block on a smooth 30 degree DEM plane: acceleration against g sin(theta)
//   flood         the bundled Jacksboro release (20 000 m^3/s for 75 s, 300 s) against ANUGA's
//                 shallow-water run of it (validation/reference/anuga-jacksboro): the footprint's
//                 IoU, wet area, reach, arrival along the main path, depths
// Cases 1-2 run in --repeats interleaved rounds; their wall time is the fastest round.
// Writes DIR/validation.json (one row per case, method and resolution), DIR/*.csv (the curves),
// and the plots through validation/plot_validation.py when python3-matplotlib is there.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include "gisfluid/core/DensityMap.h"
#include "gisfluid/core/Error.h"
#include "gisfluid/core/Kernels.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/SyntheticTerrain.h"
#include "gisfluid/io/DemReader.h"
#include "gisfluid/io/GisRecorder.h"
#include "gisfluid/io/SceneJson.h"
#include "gisfluid/io/OutputFile.h"
#include "gisfluid/io/PassiveOpenMp.h"
#ifdef GISFLUID_VALIDATE_HAVE_GPU
#include "gisfluid/gpu/GpuSimulation.h"
#endif

namespace {

using namespace gisfluid;
using json = nlohmann::json;

constexpr double kG = 9.81;

double now() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

struct Row {
    std::string caseName, method, metric;
    double radius = 0, error = 0, wall = 0;
    std::size_t particles = 0;
    std::uint64_t steps = 0;
    json extra = json::object();
    int across = 0;                                   ///< dam break: a/2r
    std::vector<std::pair<double, double>> front;     ///< dam break: (T, Z/a), every 0.05 in T
};

json toJson(const Row& r) {
    json j = {{"case", r.caseName},   {"method", r.method}, {"particle_radius", r.radius},
              {"particles", r.particles}, {"error", r.error}, {"error_metric", r.metric},
              {"wall_s", r.wall},     {"steps", r.steps}};
    for (auto it = r.extra.begin(); it != r.extra.end(); ++it) j[it.key()] = it.value();
    return j;
}

void writeCsv(const std::string& path, const std::string& header, const std::vector<std::vector<double>>& rows) {
    std::string s = header + "\n";
    char buf[64];
    for (const auto& row : rows) {
        for (std::size_t i = 0; i < row.size(); ++i) {
            std::snprintf(buf, sizeof buf, "%s%.6g", i ? "," : "", row[i]);
            s += buf;
        }
        s += "\n";
    }
    io::writeFileAtomically(path, s);
}

Scene tankScene(const std::string& method, double r, double lx, double ly, double lz) {
    Scene sc;
    sc.fluid.method = method;
    sc.fluid.particleRadius = r;
    sc.box.enabled = true;
    sc.box.max[0] = lx;
    sc.box.max[1] = ly;
    sc.box.max[2] = lz;
    return sc;
}

/// The average compression max(rho_i / rho_0 - 1, 0) over the particles: the density error
/// the incompressible solvers bound (DFSPH's "average density error"), comparable across
/// methods (the kernel deficiency at free surfaces and walls is not an error here).
double averageCompression(const Particles& p, double rho0) {
    if (p.empty()) return 0.0;
    double sum = 0;
    for (std::size_t i = 0; i < p.size(); ++i) sum += std::max(0.0, double(p.density[i]) / rho0 - 1.0);
    return sum / double(p.size());
}

// ---- the device a case runs on (--device) ----
/// "cpu" or "gpu" (--device): where hydrostatic, dam_break and volume run their steps.
std::string g_device = "cpu";

#ifdef GISFLUID_VALIDATE_HAVE_GPU
using GpuRun = gpu::GpuSimulation;
#else
/// Built without the gpu library: never made (DeviceRun refuses --device gpu), only the calls
/// DeviceRun forwards.
struct GpuRun {
    std::size_t addBlock(const BlockSpec&) { return 0; }
    double step(double) { return 0.0; }
    void advance(double) {}
    double time() const { return 0.0; }
    const Particles& particles() { return none; }
    std::vector<float> pressures() { return {}; }
    const SimulationCounters& counters() const { return zero; }
    Particles none;
    SimulationCounters zero;
};
#endif

/// One case's simulation on the device --device names, with Simulation's API as the cases use
/// it: on the cpu device the CPU's Simulation; on the gpu device GpuSimulation (fluid.device
/// gpu, the OpenGL compute passes) beside it, its blocks filled and its sources kept by the CPU
/// Simulation (host(): add sources there) and moved to / emitting into the GPU's buffers, the
/// particles (with their pressures) read back when the case reads them. The same bounds then
/// hold both devices (issue 22: "the gpu device passes the same validation bounds as the cpu").
class DeviceRun {
public:
    DeviceRun(const SimulationConfig& cfg, std::shared_ptr<const Heightfield> terrain)
        : m_host(cfg, terrain), m_terrain(std::move(terrain)) {
        if (g_device != "gpu") return;
#ifdef GISFLUID_VALIDATE_HAVE_GPU
        try {
            static gpu::ComputeContext ctx;  // one context for the process's runs
            ctx.makeCurrent();
            // The passes are timed where that costs no wait (a hardware driver's timestamps:
            // GpuProfiler::waitsForEachPass); on a software renderer a glFinish per pass would
            // slow the very run whose wall time the row reports, so its stage_ms stay untimed.
            gpu::GpuProfiler& prof = ctx.profiler();
            prof.reset();
            m_timed = prof.available() && !prof.waitsForEachPass() && prof.enable(true);
            if (!m_timed) prof.enable(false);
            m_ctx = &ctx;
            m_gpu = std::make_unique<gpu::GpuSimulation>(ctx, cfg, m_terrain, m_host);
        } catch (const gpu::GpuError& e) {
            throw InputError(std::string("--device gpu: ") + e.what());
        }
#else
        throw InputError("--device gpu: gisfluid-validate was built without the gpu library");
#endif
    }
    /// The CPU Simulation: its sources emit into the GPU run on the gpu device.
    Simulation& host() { return m_host; }
    std::size_t addBlock(const BlockSpec& b) { return m_gpu ? m_gpu->addBlock(b) : m_host.addBlock(b); }
    double step(double limit) {
        m_fresh = false;
        return m_gpu ? m_gpu->step(limit) : m_host.step(limit);
    }
    void advance(double frameDt) {
        m_fresh = false;
        if (m_gpu) m_gpu->advance(frameDt);
        else m_host.advance(frameDt);
    }
    double time() const { return m_gpu ? m_gpu->time() : m_host.time(); }
    /// The particles as they are now (on the gpu device read back once after each step, with
    /// the pressures of the last step's densities).
    const Particles& particles() {
        if (!m_gpu) return m_host.particles();
        if (!m_fresh) {
            m_read = m_gpu->particles();
            const std::vector<float> pr = m_gpu->pressures();
            std::copy(pr.begin(), pr.begin() + std::ptrdiff_t(std::min(pr.size(), m_read.pressure.size())),
                      m_read.pressure.begin());
            m_fresh = true;
        }
        return m_read;
    }
    const SimulationCounters& counters() const { return m_gpu ? m_gpu->counters() : m_host.counters(); }
    /// The row's stage_ms: the CPU's stage times; on the gpu device its passes' GPU times
    /// (GpuSimulation::stageTimes) where they were timed, else null with the reason.
    nlohmann::json stageMsJson() {
        StageTimes t = m_host.stageMs();
#ifdef GISFLUID_VALIDATE_HAVE_GPU
        if (m_gpu) {
            if (!m_timed) return nullptr;
            m_ctx->makeCurrent();
            m_ctx->profiler().collect();
            t = gpu::GpuSimulation::stageTimes(m_ctx->profiler().passes());
        }
#endif
        return {{"neighbors", t.neighbors}, {"density", t.density}, {"pressure", t.pressure},
                {"forces", t.forces},       {"terrain", t.terrain}, {"integrate", t.integrate}};
    }
    /// Why stageMsJson() is null ("" when it is not).
    std::string stageMsUntimed() const {
        return m_gpu && !m_timed ? "a software renderer: its passes are timed only by gisfluid --gpu --stats" : "";
    }

private:
    Simulation m_host;
    std::shared_ptr<const Heightfield> m_terrain;
    std::unique_ptr<GpuRun> m_gpu;  ///< the gpu device's run (null on the cpu device)
#ifdef GISFLUID_VALIDATE_HAVE_GPU
    gpu::ComputeContext* m_ctx = nullptr;
#endif
    bool m_timed = false;  ///< the gpu device's passes are timed (GpuProfiler on)
    Particles m_read;
    bool m_fresh = false;
};

// ---- 1. hydrostatic column ----
Row hydrostatic(const std::string& method, int layers, const std::string& dir) {
    // A column as wide as it is deep. Beside each wall SPH packs its first layers closer than
    // the rest lattice the particle mass was set on. They carry more mass per area than the
    // axis, so the weight over the section over-states the weight above the probes: in a 0.1 m
    // tank (12 particles across at the finest) they hold 56 % of the water and dfsph's axis
    // pressure read 3-8 % low at every resolution. At 0.2 m (31 %) its error falls with
    // resolution (4.3, 2.6, 1.5 %); at 0.3 m it is the same (4.3, 2.9, 1.7 %) for twice the
    // particles. docs/validation.md has the measurement.
    const double H = 0.2, L = 0.2;
    const double s = H / layers, r = 0.5 * s;
    Scene sc = tankScene(method, r, L, 2 * H, L);
    sc.fluid.viscosity = 0.01;  // settling: damps the start-up waves within the second
    BlockSpec b;
    b.max[0] = L;
    b.max[1] = H;
    b.max[2] = L;
    const SimulationConfig cfg = resolveConfig(sc, nullptr);
    DeviceRun sim(cfg, nullptr);
    const std::size_t n = sim.addBlock(b);
    // wall time: the simulation's own steps (the probes below are measurement, not its cost)
    double wall = 0;
    auto timedStep = [&](double limit) {
        const double t0 = now();
        const double dt = sim.step(limit);
        wall += now() - t0;
        return dt;
    };
    const double settle = 1.0;
    while (sim.time() < settle - 1e-9) timedStep(settle - sim.time());
    // Shepard-interpolated pressure at probes on the tank's vertical axis, away from the walls
    // by one kernel support (the kernel is truncated there: no boundary particles), averaged
    // over the steps of 0.25 s, each weighted by its dt: the impulse that held the column over
    // the window. (An incompressible solver's pressure in one step depends on where its
    // iteration stopped, so a few instants would sample that, not the pressure.)
    const Particles* pp = &sim.particles();
    const float h = cfg.solver.supportRadius;
    const CubicSplineKernel W(h);
    // the settled free surface: the mean height of the top layer (the highest n / layers
    // particles) plus r; the single highest particle is one bumped up by the last sloshing
    const Particles& settled = *pp;
    std::vector<float> heights(settled.y.begin(), settled.y.begin() + std::ptrdiff_t(settled.size()));
    const std::size_t layer = std::max<std::size_t>(1, settled.size() / std::size_t(layers));
    std::nth_element(heights.begin(), heights.end() - std::ptrdiff_t(layer), heights.end());
    double top = 0;
    for (std::size_t k = heights.size() - layer; k < heights.size(); ++k) top += heights[k];
    const double surface = top / double(layer) + r;
    std::vector<double> probes;
    for (double y = std::max(double(h), 0.1 * H); y <= surface - 1.5 * h + 1e-9; y += 0.05 * H) probes.push_back(y);
    std::vector<double> pSum(probes.size(), 0.0), rhoSum(probes.size(), 0.0), refSum(probes.size(), 0.0);
    const double window = 0.25, tEnd = sim.time() + window;
    double vmax = 0;
    double compression = 0, weight = 0;
    while (sim.time() < tEnd - 1e-9) {
        const double dt = timedStep(tEnd - sim.time());
        const Particles& p = sim.particles();
        weight += dt;
        compression += averageCompression(p, cfg.solver.restDensity) * dt;
        for (std::size_t k = 0; k < probes.size(); ++k) {
            double sw = 0, sp = 0, srho = 0;
            for (std::size_t i = 0; i < p.size(); ++i) {
                const double dx = p.x[i] - 0.5 * L, dy = p.y[i] - probes[k], dz = p.z[i] - 0.5 * L;
                const double w = W.W(float(std::sqrt(dx * dx + dy * dy + dz * dz)));
                if (w <= 0) continue;
                const double v = cfg.solver.particleMass / p.density[i];
                sw += v * w;
                sp += v * w * p.pressure[i];
                srho += v * w * p.density[i];
            }
            if (sw > 0) {
                pSum[k] += sp / sw * dt;
                rhoSum[k] += srho / sw * dt;
            }
            // The reference: the weight of the water above the probe over the tank's section,
            // g M(y) / A, which is rho0 g (H - y) for water at rest density under a free
            // surface H, without having to say where a settled surface of particles is. Each
            // particle is a slab of thickness 2r: the part of it above y counts.
            double above = 0;
            for (std::size_t i = 0; i < p.size(); ++i)
                above += std::clamp((double(p.y[i]) + r - probes[k]) / (2 * r), 0.0, 1.0);
            refSum[k] += kG * cfg.solver.particleMass * above / (L * L) * dt;
        }
    }
    compression /= weight;
    const Particles& p = sim.particles();
    for (std::size_t k = 0; k < probes.size(); ++k) {
        pSum[k] /= weight;
        rhoSum[k] /= weight;
        refSum[k] /= weight;
    }
    for (std::size_t i = 0; i < p.size(); ++i)
        vmax = std::max(vmax, double(std::sqrt(p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i])));
    std::vector<std::vector<double>> curve;
    double num = 0, den = 0, rhoErr = 0, numS = 0, denS = 0;
    for (std::size_t k = 0; k < probes.size(); ++k) {
        const double pr = pSum[k], ref = refSum[k];
        num += (pr - ref) * (pr - ref);
        den += ref * ref;
        // the formula with H read from the particles: rho0 g (H - y), H = surface_m
        const double refS = cfg.solver.restDensity * kG * (surface - probes[k]);
        numS += (pr - refS) * (pr - refS);
        denS += refS * refS;
        rhoErr = std::max(rhoErr, std::abs(rhoSum[k] / cfg.solver.restDensity - 1.0));
        curve.push_back({probes[k], pr, ref});
    }
    Row row;
    row.caseName = "hydrostatic";
    row.method = method;
    row.radius = r;
    row.particles = n;
    row.error = den > 0 ? std::sqrt(num / den) : 1.0;
    row.metric = "relative L2 of pressure on the axis vs the weight of the water above, rho0 g (H - y)";
    row.wall = wall;
    row.steps = sim.counters().steps;
    const SimulationCounters& c = sim.counters();
    row.extra = {{"max_speed_after_settling", vmax}, {"max_density_error", rhoErr},
                 {"density_error_avg", compression},
                 {"solver_density_error_avg", c.steps ? c.densityErrorSum / double(c.steps) : 0.0},
                 {"density_iterations_avg", c.steps ? double(c.densityIterations) / double(c.steps) : 0.0},
                 {"surface_m", surface}, {"lost", n - p.size()},
                 {"divergence_iterations_avg", c.steps ? double(c.divergenceIterations) / double(c.steps) : 0.0},
                 {"stage_ms", sim.stageMsJson()},
                 {"error_vs_settled_surface", denS > 0 ? std::sqrt(numS / denS) : 1.0}};
    if (const std::string why = sim.stageMsUntimed(); !why.empty()) row.extra["stage_ms_untimed"] = why;
    if (!dir.empty())  // the timed rounds after the first write none (their curves are the same)
        writeCsv(dir + "/hydrostatic_" + method + "_" + std::to_string(layers) + ".csv", "y_m,p_sph_pa,p_ref_pa",
                 curve);
    return row;
}

// ---- 2. dam break ----
const double kMartinT[] = {0.41, 0.84, 1.19, 1.43, 1.63, 1.83, 1.98, 2.20, 2.32, 2.51, 2.65, 2.83, 2.98, 3.11, 3.33};
const double kMartinZ[] = {1.11, 1.22, 1.44, 1.67, 1.89, 2.11, 2.33, 2.56, 2.78, 3.00, 3.22, 3.44, 3.67, 3.89, 4.11};
const double kKoshT[] = {0.0, 0.381, 0.769, 1.153, 1.537, 1.935, 2.323, 2.719, 3.096};
const double kKoshZ[] = {1.000, 1.111, 1.252, 1.505, 1.892, 2.241, 2.615, 3.003, 3.624};

/// dfsph's Courant number in the dam break. At the scene default 0.4 the collapse's first
/// steps are the gravity bound 0.25 cfl sqrt(s/g), and at a/2r = 96 (a column 192 particles
/// deep) the bottom layers do not hold: they reach 1.42 rho_0, sink to the floor plane (d -> 0)
/// and squirt up the left wall at 0.7 m/s by T = 0.38, and the front leads from the start
/// (11.2 % against 10.3 % at 48). At 0.2 the same run stays under 1.03 rho_0 (docs/validation.md).
/// wcsph's step is its sound speed's: 0.4 stays (its fine runs would cost twice as much).
constexpr double kDamCflDfsph = 0.2;

/// What a dam-break run varies besides method and resolution (the diagnosis's knobs).
struct DamSetup {
    double cfl = -1.0;       ///< time.cfl; <0: kDamCflDfsph for dfsph, the scene's default (0.4) otherwise
    std::string bed;         ///< terrain.bed_friction of the tank floor ("" = the method's default)
    int layers = 4;          ///< particles across the slab's thickness
    double viscosity = 1e-5; ///< fluid.viscosity (m^2/s)
    double densityErrorPercent = 0.05;  ///< fluid.max_density_error (dfsph)
    double until = 10.0;     ///< stop after this T (the early collapse alone)
    /// The slab's two faces across its thickness: "walls" (free-slip walls, the density map's
    /// share) or "periodic" (no walls: the flow repeats across the thickness, read through
    /// ghost particles, SimulationConfig::periodicAxis), truly 2-D in effect.
    std::string slab = "walls";
    /// The particle mass over the one that gives the rest lattice rho_0 (1). SPlisHSPlasH gives
    /// its particles 0.8 rho_0 (2r)^d ("slightly reduced to prevent pressure at the beginning",
    /// FluidModel::initMasses): 0.8 runs our column as the reference solver runs its own.
    double massFactor = 1.0;
};

Row damBreak(const std::string& method, int across, const std::string& dir, const DamSetup& setup = {}) {
    const double a = 0.05, tank = 6.0 * a;
    const double s = a / across, r = 0.5 * s;
    const double depth = setup.layers * s;  // a slab a few particles deep between walls: quasi-2-D
    Scene sc = tankScene(method, r, tank, 3 * a, depth);
    sc.fluid.viscosity = setup.viscosity;
    sc.fluid.maxDensityErrorPercent = setup.densityErrorPercent;
    sc.time.cfl = setup.cfl > 0 ? setup.cfl : method == "dfsph" ? kDamCflDfsph : sc.time.cfl;
    sc.terrain.bedFriction = setup.bed;
    BlockSpec b;
    b.max[0] = a;
    b.max[1] = 2 * a;
    b.max[2] = depth;
    SimulationConfig cfg = resolveConfig(sc, nullptr);
    if (setup.slab == "periodic") {
        cfg.periodicAxis = 2;
        cfg.periodicMin = 0.f;
        cfg.periodicMax = float(depth);
    }
    cfg.solver.particleMass *= float(setup.massFactor);
    DeviceRun sim(cfg, nullptr);
    const std::size_t n = sim.addBlock(b);
    const double tScale = std::sqrt(a / (2 * kG));  // t = T sqrt(a / 2g)
    // sample times: both references' T, merged
    std::vector<double> T(std::begin(kMartinT), std::end(kMartinT));
    T.insert(T.end(), std::begin(kKoshT) + 1, std::end(kKoshT));
    std::sort(T.begin(), T.end());
    std::vector<std::vector<double>> curve;
    const double t0 = now();
    // The surge front is the leading edge of the water body: the furthest particle that still has
    // water around it (density >= 0.5 rho_0). A lone splash droplet reads only its own kernel,
    // V W(0) = 1/pi = 0.32 rho_0 with h = 2 spacings, so the bound must sit above that (it was
    // 0.3, which let droplets through). Measured at a/2r = 24: the leading particles read over
    // 0.6 rho_0 after T = 1, and the bounds 0, 0.3, 0.4, 0.5 give fronts within 0.015 a.
    auto front = [&]() {
        const Particles& p = sim.particles();
        double xm = 0;
        for (std::size_t i = 0; i < p.size(); ++i)
            if (p.density[i] >= 0.5f * cfg.solver.restDensity || p.density[i] == 0.f) xm = std::max(xm, double(p.x[i]));
        return (xm + r) / a;
    };
    // The column's height at the left wall (the highest particle within one spacing of it,
    // plus r), over a: the early collapse, where the delay would be made, is read in it.
    auto column = [&]() {
        const Particles& p = sim.particles();
        double ym = 0;
        for (std::size_t i = 0; i < p.size(); ++i)
            if (p.x[i] < s) ym = std::max(ym, double(p.y[i]));
        return (ym + r) / a;
    };
    // the furthest particle of all, plus r (the peer's front_any: droplets included)
    auto frontAny = [&]() {
        const Particles& p = sim.particles();
        double xm = 0;
        for (std::size_t i = 0; i < p.size(); ++i) xm = std::max(xm, double(p.x[i]));
        return (xm + r) / a;
    };
    std::vector<std::pair<double, double>> simZ;  // (T, Z/a)
    curve.push_back({0.0, front(), column(), frontAny()});
    simZ.push_back({0.0, front()});
    double compression = 0;
    // The front is read after every piece the run advances by (5 ms, ΔT ≈ 0.1, and the
    // references' T), the curve the self-convergence compares; reading it changes no step.
    for (double Ti : T) {
        if (Ti > setup.until + 1e-9) break;
        const double target = Ti * tScale;
        while (sim.time() < target - 1e-12) {
            sim.advance(std::min(target - sim.time(), 0.005));
            const double z = front(), Tnow = sim.time() / tScale;
            curve.push_back({Tnow, z, column(), frontAny()});
            simZ.push_back({Tnow, z});
        }
        compression += averageCompression(sim.particles(), cfg.solver.restDensity) / double(T.size());
    }
    const double wall = now() - t0;
    auto interp = [&](double Ti) {
        for (std::size_t k = 1; k < simZ.size(); ++k)
            if (simZ[k].first >= Ti - 1e-12) {
                const auto [ta, za] = simZ[k - 1];
                const auto [tb, zb] = simZ[k];
                return tb > ta ? za + (zb - za) * (Ti - ta) / (tb - ta) : zb;
            }
        return simZ.back().second;
    };
    // the RMS relative error against a reference whose clock runs `delay` (in T) ahead of ours
    auto rmsDelayed = [&](const double* rt, const double* rz, std::size_t m, double delay) {
        double sum = 0;
        int k = 0;
        for (std::size_t i = 0; i < m; ++i) {
            if (rz[i] * a >= tank - 2 * s) break;  // before the front reaches the far wall
            const double e = (interp(std::max(0.0, rt[i] - delay)) - rz[i]) / rz[i];
            sum += e * e;
            ++k;
        }
        return k ? std::sqrt(sum / k) : 1.0;
    };
    auto rms = [&](const double* rt, const double* rz, std::size_t m) { return rmsDelayed(rt, rz, m, 0.0); };
    // A diagnosis, never the reported error: the delay of the experiment's clock that would fit
    // best (scanned over 0 <= dT <= 0.6 by 0.005). A small error at some delay says the model's
    // curve has the experiment's shape and speed and the two differ by when the water was free.
    auto bestDelay = [&](const double* rt, const double* rz, std::size_t m, double& err) {
        double best = 0.0;
        err = rmsDelayed(rt, rz, m, 0.0);
        for (int k = 1; k <= 120; ++k) {
            const double e = rmsDelayed(rt, rz, m, 0.005 * k);
            if (e < err) err = e, best = 0.005 * k;
        }
        return best;
    };
    Row row;
    row.caseName = "dam_break";
    row.method = method;
    row.radius = r;
    row.particles = n;
    row.error = rms(kMartinT, kMartinZ, std::size(kMartinT));
    row.metric = "RMS relative front error vs Martin & Moyce 1952";
    row.across = across;
    // the front on the regular samples (T = 0.05 k) while it is short of the far wall, for the
    // self-convergence against the finest run
    for (int k = 1; 0.05 * k <= simZ.back().first + 1e-9; ++k) {
        const double z = interp(0.05 * k);
        if (z * a >= tank - 2 * s) break;
        row.front.push_back({0.05 * k, z});
    }
    row.wall = wall;
    row.steps = sim.counters().steps;
    const SimulationCounters& c = sim.counters();
    double errDelayed = 0.0, errDelayedKo = 0.0;
    const double delay = bestDelay(kMartinT, kMartinZ, std::size(kMartinT), errDelayed);
    const double delayKo = bestDelay(kKoshT, kKoshZ, std::size(kKoshT), errDelayedKo);
    row.extra = {{"error_koshizuka_oka", rms(kKoshT, kKoshZ, std::size(kKoshT))},
                 {"diagnosis_best_delay_T", delay}, {"diagnosis_error_at_best_delay", errDelayed},
                 {"diagnosis_best_delay_T_koshizuka_oka", delayKo},
                 {"diagnosis_error_at_best_delay_koshizuka_oka", errDelayedKo},
                 // Koshizuka & Oka at Martin & Moyce's delay: near its own best where one delay fits both
                 {"diagnosis_error_koshizuka_oka_at_martin_delay", rmsDelayed(kKoshT, kKoshZ, std::size(kKoshT), delay)},
                 {"density_error_avg", compression},
                 {"solver_density_error_avg", c.steps ? c.densityErrorSum / double(c.steps) : 0.0},
                 {"density_iterations_avg", c.steps ? double(c.densityIterations) / double(c.steps) : 0.0},
                 {"max_density_ratio", sim.counters().maxDensityRatio},
                 {"slab_layers", setup.layers}, {"slab", setup.slab}, {"mass_factor", setup.massFactor}, {"cfl", sc.time.cfl},
                 {"speed_clamps", sim.counters().speedClamps},
                 {"nan_particles", sim.counters().nanParticles}};
    if (!dir.empty()) writeCsv(dir + "/dam_break_" + method + "_" + std::to_string(across) + ".csv", "T,Z_over_a,H_over_a,Z_any_over_a", curve);
    return row;
}

// ---- 4. volume balance ----
/// The mass file a flood modeller checks, on real terrain: the bundled Jacksboro DEM (UTM, 90 m
/// cells, its reprojection's 0-filled corners read as nodata), three 20 000 m³/s releases of
/// 20 s: the bundled scene's in its valley, one uphill of a nodata corner and one uphill of the
/// DEM's south edge, so water stays, drains into a hole and leaves the DEM. After 90 s what is
/// in the domain plus what left must be what was emitted, to the particle, and what was
/// emitted must be ∫Q dt to within half a particle (the release's last part leaves whole).
Row volumeBalance(const std::string& method) {
    io::DemReadOptions opt;
    opt.extraNodata = 0.0;
    opt.quiet = true;
    auto terrain = std::make_shared<const Heightfield>(
        io::readDem(std::string(GISFLUID_SOURCE_DIR) + "/data/jacksboro_utm16n_90m.tif", opt));
    Scene sc;
    sc.fluid.method = method;  // the particle radius from the DEM: 90 m / 20
    const SimulationConfig cfg = resolveConfig(sc, terrain.get());
    DeviceRun sim(cfg, terrain);
    const double q = 20000.0, release = 20.0;
    const double where[3][2] = {{745834, 4051181}, {752314, 4037591}, {732244, 4036961}};
    for (const auto& xy : where) {
        SourceSpec src;
        src.x = xy[0];
        src.y = xy[1];
        src.discharge = q;
        src.end = release;
        sim.host().addSource(src);
    }
    const double t0 = now();
    for (int f = 0; f < 180; ++f) sim.advance(0.5);
    const double wall = now() - t0;
    const SimulationCounters& c = sim.counters();
    const double v = sim.host().particleVolume();
    const double inDomain = double(sim.particles().size()) * v;
    const double outside = double(c.removedOutside) * v, nodata = double(c.removedNodata) * v;
    const double left = outside + nodata + double(c.nanParticles) * v;
    double worst = 0;  // each source's ∫Q dt against what it emitted, in particles
    for (const Emitter& e : sim.host().sources()) worst = std::max(worst, std::abs(q * release - e.emittedVolume) / v);
    Row row;
    row.caseName = "volume";
    row.method = method;
    row.radius = cfg.particleRadius;
    row.particles = sim.particles().size();
    // exact to the particle: what is in the domain plus what left equals what was emitted
    row.error = std::abs(inDomain + left - c.emittedVolume) / std::max(1e-12, c.emittedVolume);
    row.metric = "relative (in domain + removed - emitted) volume";
    row.wall = wall;
    row.steps = c.steps;
    row.extra = {{"scheduled_m3", c.scheduledVolume}, {"integral_q_dt_m3", 3 * q * release},
                 {"emitted_m3", c.emittedVolume}, {"in_domain_m3", inDomain},
                 {"left_dem_m3", outside}, {"drained_nodata_m3", nodata}, {"removed_m3", left},
                 {"emitted_particles", c.emitted},
                 {"emission_deficit_particles", (3 * q * release - c.emittedVolume) / v},
                 {"emission_error_particles_max", worst},
                 {"nan_particles", c.nanParticles}};
    return row;
}

// ---- 3. lake at rest in the volcano's crater ----
/// The crater basin of the DEM's own triangulated surface, sampled on a grid an eighth of a DEM
/// cell fine: the cells connected to a seed that lie below a level L, the volume they hold
/// (its volume-elevation curve) and, inverted by bisection, the level that holds a volume.
/// (At a quarter cell the level that holds the lake's volume read 3.6 cm higher, and a
/// sixteenth moved it 1.4 mm more: a quarter was what had put wcsph's lake 1.5 % low.)
struct Basin {
    float step = 0;
    int nx = 0, nz = 0, seed = 0;
    double highest = 0;         ///< the DEM's highest point: no level lies above it
    std::vector<float> ground;  ///< NaN over nodata

    Basin(const Heightfield& t, float seedX, float seedZ)
        : step(0.125f * std::min(t.dx(), t.dz())), highest(t.maxHeight()) {
        nx = int(t.extentX() / step);
        nz = int(t.extentZ() / step);
        ground.assign(std::size_t(nx) * std::size_t(nz), std::numeric_limits<float>::quiet_NaN());
        for (int k = 0; k < nz; ++k)
            for (int i = 0; i < nx; ++i) {
                float h;
                if (t.sample((float(i) + 0.5f) * step, (float(k) + 0.5f) * step, h)) ground[std::size_t(k) * nx + i] = h;
            }
        seed = int(seedZ / step) * nx + int(seedX / step);
    }
    /// The volume below `level` of the cells connected to the seed; their area, and the cells.
    double volumeBelow(double level, double& area, std::vector<int>* cells = nullptr) const {
        std::vector<std::uint8_t> seen(ground.size(), 0);
        std::vector<int> stack = {seed};
        double v = 0;
        area = 0;
        seen[std::size_t(seed)] = 1;
        while (!stack.empty()) {
            const int c = stack.back();
            stack.pop_back();
            const float h = ground[std::size_t(c)];
            if (!(h < level)) continue;
            v += (level - h) * step * step;
            area += step * step;
            if (cells) cells->push_back(c);
            const int i = c % nx, k = c / nx;
            const int nb[4][2] = {{i - 1, k}, {i + 1, k}, {i, k - 1}, {i, k + 1}};
            for (const auto& q : nb) {
                if (q[0] < 0 || q[1] < 0 || q[0] >= nx || q[1] >= nz) continue;
                const int j = q[1] * nx + q[0];
                if (!seen[std::size_t(j)]) {
                    seen[std::size_t(j)] = 1;
                    stack.push_back(j);
                }
            }
        }
        return v;
    }
    /// The level that holds `volume`; the wet area there, and the wet cells.
    double levelHolding(double volume, double& area, std::vector<int>* cells = nullptr) const {
        double lo = ground[std::size_t(seed)], hi = highest;
        for (int it = 0; it < 60; ++it) {
            const double mid = 0.5 * (lo + hi);
            double a;
            (volumeBelow(mid, a) < volume ? lo : hi) = mid;
        }
        volumeBelow(lo, area, cells);
        return lo;
    }
};

Row lakeAtRest(const std::string& method, double r, const std::string& dir) {
    auto terrain = std::make_shared<const Heightfield>(
        io::readDem(std::string(GISFLUID_SOURCE_DIR) + "/data/volcano_maungawhau_10m.asc"));
    const MapFrame& fr = terrain->frame;
    const float cx = float(fr.localX(295.0)), cz = float(fr.localZ(325.0));  // the crater floor
    Scene sc;
    sc.fluid.method = method;
    sc.fluid.particleRadius = r;
    sc.fluid.viscosity = 0.05;
    const SimulationConfig cfg = resolveConfig(sc, terrain.get());
    Simulation sim(cfg, terrain);
    float floor;
    terrain->sample(cx, cz, floor);
    // The lake is filled to the level at which the basin holds 940 m³, on one lattice: over each
    // wet basin cell, columns from below the floor up to that level (points in the ground or
    // within r of it are skipped). Its volume is what the particles hold, n (2r)³, and the
    // reference level is the one that holds that. A lake at rest must stay at rest: the speeds
    // after 15 s are the spurious currents of the method on a real DEM. (A slab dropped into the
    // crater instead still sloshed at 0.4-0.5 m/s median after 15 s, with 2 m²/s of viscosity
    // too: over a free-slip bed nothing damps a long wave.)
    const Basin basin(*terrain, cx, cz);
    double fillArea = 0;
    std::vector<int> cells;
    const double fill = basin.levelHolding(940.0, fillArea, &cells);
    std::vector<std::uint8_t> wet(basin.ground.size(), 0);
    double x0 = 1e30, x1 = -1e30, z0 = 1e30, z1 = -1e30;
    for (int c : cells) {
        wet[std::size_t(c)] = 1;
        x0 = std::min(x0, (c % basin.nx) * double(basin.step));
        x1 = std::max(x1, (c % basin.nx + 1) * double(basin.step));
        z0 = std::min(z0, (c / basin.nx) * double(basin.step));
        z1 = std::max(z1, (c / basin.nx + 1) * double(basin.step));
    }
    // one lattice for the whole lake: a column of particles wherever its centre is over a wet cell
    const double sp = 2.0 * r;
    const double bottom = fill - sp * std::ceil((fill - terrain->minHeight()) / sp);
    std::size_t n = 0;
    for (double x = sp * std::floor(x0 / sp); x < x1; x += sp)
        for (double z = sp * std::floor(z0 / sp); z < z1; z += sp) {
            const int i = int((x + r) / basin.step), k = int((z + r) / basin.step);
            if (i < 0 || k < 0 || i >= basin.nx || k >= basin.nz || !wet[std::size_t(k) * basin.nx + i]) continue;
            BlockSpec b;
            b.min[0] = x;
            b.max[0] = x + sp;
            b.min[2] = z;
            b.max[2] = z + sp;
            b.min[1] = bottom;
            b.max[1] = fill;
            try {
                n += sim.addBlock(b);
            } catch (const InputError&) {
                // a shore column with no point more than r above its ground: it holds no particle
            }
        }
    const double volume = double(n) * sim.particleVolume();
    const double t0 = now();
    for (int f = 0; f < 150; ++f) sim.advance(0.1);  // 15 s
    const double wall = now() - t0;
    double area = 0;
    const double level = basin.levelHolding(volume, area);
    // the free surface: in each DEM cell the highest particle plus one radius
    std::vector<double> top(std::size_t(terrain->cols()) * terrain->rows(), -1e30);
    const Particles& p = sim.particles();
    std::vector<double> speeds;
    for (std::size_t i = 0; i < p.size(); ++i) {
        const int c = int(p.x[i] / terrain->dx()), k = int(p.z[i] / terrain->dz());
        double& t = top[std::size_t(k) * terrain->cols() + c];
        t = std::max(t, double(p.y[i]) + r);
        speeds.push_back(std::sqrt(p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]));
    }
    std::sort(speeds.begin(), speeds.end());
    auto quantile = [](const std::vector<double>& v, double q) {
        return v.empty() ? 0.0 : v[std::min(v.size() - 1, std::size_t(q * double(v.size())))];
    };
    std::vector<double> levels;
    for (double t : top)
        if (t > -1e29) levels.push_back(t);
    std::sort(levels.begin(), levels.end());
    const double median = quantile(levels, 0.5);
    // The same surface as the solver sees it: at each point over the water, the height where
    // the density the solver computes (Σ_j V W + the ground's share, Dfsph.h) falls to ρ0 / 2,
    // which for water on the rest lattice is its nominal surface (the top layer + r). It
    // smooths over a kernel support, so neither a particle bumped up (which the cell's highest
    // particle reads) nor a hole in a disordered top layer moves it.
    std::vector<double> kernelLevels;
    std::vector<std::vector<double>> levelPoints;  // (x, z, level) of each point
    {
        const float h = cfg.solver.supportRadius, V = cfg.solver.particleMass / cfg.solver.restDensity;
        const CubicSplineKernel W(h);
        const HalfSpaceDensity ground(h, 0.5f * h);
        const int bx = int(terrain->extentX() / h) + 1, bz = int(terrain->extentZ() / h) + 1;
        std::vector<std::vector<std::uint32_t>> bins(std::size_t(bx) * std::size_t(bz));
        for (std::size_t i = 0; i < p.size(); ++i)
            bins[std::size_t(std::clamp(int(p.z[i] / h), 0, bz - 1)) * bx + std::clamp(int(p.x[i] / h), 0, bx - 1)]
                .push_back(std::uint32_t(i));
        auto density = [&](float x, float y, float z) {
            float share, gx, gy, gz;
            ground.shareAt(terrain.get(), WallBox{}, x, y, z, share, gx, gy, gz);
            double sum = share;
            const int ix = int(x / h), iz = int(z / h);
            for (int kz = std::max(0, iz - 1); kz <= std::min(bz - 1, iz + 1); ++kz)
                for (int kx = std::max(0, ix - 1); kx <= std::min(bx - 1, ix + 1); ++kx)
                    for (std::uint32_t j : bins[std::size_t(kz) * bx + kx]) {
                        const float dx = x - p.x[j], dy = y - p.y[j], dz = z - p.z[j];
                        sum += V * W.W(std::sqrt(dx * dx + dy * dy + dz * dz));
                    }
            return sum;
        };
        // on a lattice of a quarter cell over the cells that hold water (a 940 m³ lake covers
        // only 6-8 cells of 10 m)
        const float q = 0.25f * float(terrain->dx());
        for (float z = 0.5f * q; z < float(terrain->extentZ()); z += q)
            for (float x = 0.5f * q; x < float(terrain->extentX()); x += q) {
                const int c = int(x / terrain->dx()), k = int(z / terrain->dz());
                if (c >= terrain->cols() || k >= terrain->rows()) continue;
                const double cellTop = top[std::size_t(k) * terrain->cols() + c];
                if (!(cellTop > -1e29)) continue;
                float g;
                if (!terrain->sample(x, z, g)) continue;
                float lo = g + float(r), hi = float(cellTop) + float(h);
                if (!(hi > lo) || density(x, lo, z) < 0.5) continue;  // no water standing over the centre
                for (int it = 0; it < 30; ++it) {
                    const float mid = 0.5f * (lo + hi);
                    (density(x, mid, z) >= 0.5 ? lo : hi) = mid;
                }
                kernelLevels.push_back(0.5 * (lo + hi));
                levelPoints.push_back({x, z, 0.5 * (lo + hi)});
            }
        std::sort(kernelLevels.begin(), kernelLevels.end());
    }
    const double kernelLevel = quantile(kernelLevels, 0.5);
    const double spread = quantile(levels, 0.9) - quantile(levels, 0.1);
    // the surface the level is read from (local metres), and each cell's highest particle + r
    const std::string stem = dir + "/lake_" + method + "_r" + std::to_string(int(std::lround(r * 1000))) + "mm";
    writeCsv(stem + ".csv", "x_m,z_m,level_m", levelPoints);
    std::vector<std::vector<double>> cellMax;
    for (double v : levels) cellMax.push_back({v});
    writeCsv(stem + "_cell_max.csv", "surface_m", cellMax);
    Row row;
    row.caseName = "lake_at_rest";
    row.method = method;
    row.radius = r;
    row.particles = n;
    // depth-relative error of the level: |L_sim - L_dem| / (L_dem - floor), L_sim the solver's
    // own surface (ρ̂ = 1/2). The highest particle of each cell (level_cell_max_m) reads the
    // surface's roughness too: over ~1000 lattice columns a cell's maximum is a particle bumped
    // up, and it put both methods' lakes 1-5 % high where this reading puts them 0-4 % low.
    const double depth = std::max(1e-6, level - floor);
    row.error = std::abs(kernelLevel - level) / depth;
    row.metric = "relative error of the settled level (where the solver's density falls to rho0/2) vs the DEM "
                 "volume-elevation curve (of the depth)";
    row.wall = wall;
    row.steps = sim.counters().steps;
    row.extra = {{"level_sim_m", kernelLevel}, {"level_dem_m", level}, {"level_signed_error", (kernelLevel - level) / depth},
                 {"level_points", kernelLevels.size()}, {"level_cell_max_m", median},
                 {"error_cell_max", std::abs(median - level) / depth}, {"floor_m", floor}, {"fill_level_m", fill},
                 {"surface_spread_p10_p90_m", quantile(kernelLevels, 0.9) - quantile(kernelLevels, 0.1)},
                 {"surface_spread_cell_max_m", spread}, {"max_speed", speeds.empty() ? 0.0 : speeds.back()},
                 {"speed_p50", quantile(speeds, 0.5)}, {"speed_p99", quantile(speeds, 0.99)},
                 {"volume_m3", volume}, {"wet_area_dem_m2", area}, {"lost", n - p.size()},
                 {"nan_particles", sim.counters().nanParticles}};
    return row;
}

// ---- 5. block sliding on a smooth 30 degree plane ----
Row slopeSlide(const std::string& method, double r) {
    const double theta = 30.0;
    SyntheticTerrain st;
    st.type = "slope";
    st.sizeX = 30.0;
    st.sizeZ = 6.0;
    st.spacing = 0.5;
    st.elevation = 30.0;
    st.slopeDeg = theta;
    auto terrain = std::make_shared<const Heightfield>(makeSyntheticTerrain(st));
    Scene sc;
    sc.fluid.method = method;
    sc.fluid.particleRadius = r;
    sc.fluid.viscosity = 1e-4;
    sc.terrain.bedFriction = "none";  // the case's plane is frictionless: g sin(theta) is its reference
    const SimulationConfig cfg = resolveConfig(sc, terrain.get());
    Simulation sim(cfg, terrain);
    // a sheet four particles thick laid on the slope, column by column, its lowest particle one
    // radius above the ground: nothing falls, so what is measured is the slide alone
    const double x0 = 3.0, len = 1.0, sp = 2.0 * r;
    for (double x = x0; x < x0 + len; x += sp)
        for (double z = 2.0; z < 4.0; z += sp) {
            float g;
            terrain->sample(float(x + r), float(z + r), g);
            BlockSpec b;
            b.min[0] = x;
            b.max[0] = x + sp;
            b.min[2] = z;
            b.max[2] = z + sp;
            b.min[1] = g + r - r;  // centres at g + r + k 2r
            b.max[1] = g + 4 * sp;
            sim.addBlock(b);
        }
    // let it touch down, then time the centre of mass along the slope
    for (int f = 0; f < 5; ++f) sim.advance(0.02);
    auto along = [&](double& penetration) {
        const Particles& p = sim.particles();
        double sv = 0;
        penetration = 0;
        for (std::size_t i = 0; i < p.size(); ++i) {
            // velocity along the slope's downhill tangent t = (cos theta, -sin theta, 0)
            sv += p.vx[i] * std::cos(theta * M_PI / 180.0) - p.vy[i] * std::sin(theta * M_PI / 180.0);
            float g;
            if (terrain->sample(p.x[i], p.z[i], g))
                penetration = std::max(penetration, double(g + cfg.particleRadius - p.y[i]));
        }
        return sv / double(std::max<std::size_t>(1, p.size()));
    };
    double pen0, pen1;
    const double v0 = along(pen0), t0 = sim.time(), w0 = now();
    for (int f = 0; f < 20; ++f) sim.advance(0.02);
    const double v1 = along(pen1), t1 = sim.time(), wall = now() - w0;
    const double accel = (v1 - v0) / (t1 - t0), ref = kG * std::sin(theta * M_PI / 180.0);
    Row row;
    row.caseName = "slope_slide";
    row.method = method;
    row.radius = r;
    row.particles = sim.particles().size();
    row.error = std::abs(accel - ref) / ref;
    row.metric = "relative error of the along-slope acceleration vs g sin(theta)";
    row.wall = wall;
    row.steps = sim.counters().steps;
    row.extra = {{"acceleration", accel}, {"g_sin_theta", ref},
                 {"max_penetration_over_radius", std::max(pen0, pen1) / r}};
    return row;
}


// ---- 6. flood against a shallow-water reference (ANUGA) ----
/// A raster on the DEM's grid, read through the DEM reader (GDAL): its values and valid mask.
struct Grid {
    int cols = 0, rows = 0;
    float dx = 0, dz = 0;
    std::vector<float> v;
    std::vector<std::uint8_t> valid;
    float at(std::size_t i) const { return valid[i] ? v[i] : std::numeric_limits<float>::quiet_NaN(); }
};

// The bounds validation.quick holds the default flood row to (measured values in
// docs/validation.md; set a margin below what was measured so that a regression fails).
// The default row, r = 4.5 m, Manning's n = 0.03 over the water column (a DEM's default bed) and
// the sheet pressure -g grad(h), depth from the SPH surface, the source over a disc of one DEM
// cell: IoU 0.705, wet area 1.21 x ANUGA's, furthest wet 3797 m. The reach's upper bound is the
// issue's: within 20 % of the 45 m reference's 3874 m.
constexpr double kFloodIouMin = 0.68;
constexpr double kFloodAreaRatio[2] = {0.9, 1.3};
constexpr double kFloodReach[2] = {3500.0, 4649.0};
// The dam break's coarsest front against the next resolution's (self-convergence, --quick).
constexpr double kSelfConvergenceMax = 0.05;

Grid readGrid(const std::string& path, double extraNodata = std::numeric_limits<double>::quiet_NaN()) {
    io::DemReadOptions o;
    o.quiet = true;
    o.extraNodata = extraNodata;
    const Heightfield h = io::readDem(path, o);
    return {h.cols(), h.rows(), h.dx(), h.dz(), h.heights(), h.validMask()};
}

std::string refDir() { return std::string(GISFLUID_SOURCE_DIR) + "/validation/reference/anuga-jacksboro"; }

/// One raster as CSV rows (one line per raster row; nan where invalid) for the map plot.
void writeGridCsv(const std::string& path, const Grid& g) {
    std::string s;
    char buf[32];
    for (int k = 0; k < g.rows; ++k) {
        for (int c = 0; c < g.cols; ++c) {
            const float x = g.at(std::size_t(k) * g.cols + c);
            std::snprintf(buf, sizeof buf, "%s%.4g", c ? "," : "", std::isfinite(x) ? double(x) : std::nan(""));
            s += buf;
        }
        s += "\n";
    }
    io::writeFileAtomically(path, s);
}

/// The comparison of a max-depth / arrival pair against the reference's (both on the DEM grid).
/// Distances are from the source, in metres on the DEM's grid.
json compareFlood(const Grid& d, const Grid& a, const Grid& rd, const Grid& ra, double sx, double sz) {
    const std::size_t n = d.v.size();
    auto wet = [](const Grid& g, std::size_t i, double th) { const float x = g.at(i); return std::isfinite(x) && x > th; };
    auto dist = [&](std::size_t i) {
        const double x = double(i % std::size_t(d.cols)) * d.dx - sx, z = double(i / std::size_t(d.cols)) * d.dz - sz;
        return std::sqrt(x * x + z * z);
    };
    const double cellArea = double(d.dx) * d.dz;
    json j;
    for (double th : {0.1, 1.0}) {
        std::size_t both = 0, either = 0, ours = 0, ref = 0;
        for (std::size_t i = 0; i < n; ++i) {
            const bool w = wet(d, i, th), r = wet(rd, i, th);
            both += w && r;
            either += w || r;
            ours += w;
            ref += r;
        }
        const std::string t = th < 0.5 ? "01" : "1";
        j["iou_" + t] = either ? double(both) / double(either) : 0.0;
        j["wet_area_km2_" + t] = double(ours) * cellArea * 1e-6;
        j["ref_wet_area_km2_" + t] = double(ref) * cellArea * 1e-6;
        j["wet_area_ratio_" + t] = ref ? double(ours) / double(ref) : 0.0;
    }
    double far = 0, farRef = 0;
    std::vector<double> ratios;
    for (std::size_t i = 0; i < n; ++i) {
        if (wet(d, i, 0.1)) far = std::max(far, dist(i));
        if (wet(rd, i, 0.1)) farRef = std::max(farRef, dist(i));
        if (wet(d, i, 0.1) && wet(rd, i, 0.1)) ratios.push_back(double(d.v[i]) / double(rd.v[i]));
    }
    std::sort(ratios.begin(), ratios.end());
    j["furthest_wet_m"] = far;
    j["ref_furthest_wet_m"] = farRef;
    j["max_depth_ratio_median"] = ratios.empty() ? 0.0 : ratios[ratios.size() / 2];
    j["max_depth_ratio_p25_p75"] =
        ratios.empty() ? json::array() : json::array({ratios[ratios.size() / 4], ratios[3 * ratios.size() / 4]});
    // Arrival along the main path: the cells the reference floods over 1 m (the channel, not its
    // fringe) within half a cell of 1, 2 and 3 km from the source; the range of their first-wet
    // times (> 0.1 m) in each model. Cells the model leaves dry there are counted, not timed.
    json arr = json::array();
    for (double km : {1.0, 2.0, 3.0}) {
        double lo = 1e30, hi = -1e30, rlo = 1e30, rhi = -1e30;
        int cells = 0, dry = 0;
        for (std::size_t i = 0; i < n; ++i) {
            if (!wet(rd, i, 1.0) || std::abs(dist(i) - 1000.0 * km) > 0.5 * d.dx) continue;
            const float rt = ra.at(i), t = a.at(i);
            if (!std::isfinite(rt)) continue;
            ++cells;
            rlo = std::min(rlo, double(rt));
            rhi = std::max(rhi, double(rt));
            if (!std::isfinite(t)) {
                ++dry;
                continue;
            }
            lo = std::min(lo, double(t));
            hi = std::max(hi, double(t));
        }
        json e = {{"km", km}, {"cells", cells}, {"dry_cells", dry}};
        if (cells) e["ref_s"] = json::array({rlo, rhi});
        if (cells > dry) e["sim_s"] = json::array({lo, hi});
        arr.push_back(e);
    }
    j["arrival_main_path"] = arr;
    return j;
}

/// The bundled Jacksboro scene as a user runs it, with the reference's release: 20 000 m^3/s
/// from 0 to 75 s, 300 s simulated, frames of the scene's 0.25 s, wet from 0.1 m (the reference's
/// arrival depth). r and Manning's n from the scene's defaults unless given (r > 0, n >= 0).
Row flood(double r, double manningN, const std::string& dir) {
    std::vector<std::string> sets = {"sources.0.end=75"};
    char buf[96];
    if (r > 0) {
        std::snprintf(buf, sizeof buf, "fluid.particle_radius=%.6g", r);
        sets.push_back(buf);
    }
    if (manningN >= 0) {
        std::snprintf(buf, sizeof buf, "terrain.manning_n=%.6g", manningN);
        sets.push_back(buf);
    }
    const Scene sc = io::loadScene(std::string(GISFLUID_SOURCE_DIR) + "/data/scenes/jacksboro_utm.json", sets);
    io::DemReadOptions opt;
    opt.extraNodata = sc.terrain.nodata;
    opt.quiet = true;
    auto terrain = std::make_shared<const Heightfield>(io::readDem(sc.terrain.dem, opt));
    const SimulationConfig cfg = resolveConfig(sc, terrain.get());
    Simulation sim(cfg, terrain);
    for (const SourceSpec& s : sc.sources) sim.addSource(s);
    const std::string stem = dir + "/flood_r" + std::to_string(int(std::lround(cfg.particleRadius * 1000))) + "mm" +
                             (manningN >= 0 ? "_n" + std::to_string(int(std::lround(manningN * 1000))) : std::string());
    io::GisOutputOptions g;
    g.maxDepth = stem + "_depth.tif";
    g.arrival = stem + "_arrival.tif";
    g.wetDepth = 0.1;
    io::GisRecorder rec(g, sim, terrain.get(), nullptr);
    const double frameDt = sc.time.frameDt, seconds = 300.0;
    const long frames = std::lround(seconds / frameDt);
    // the wall time a user pays: the steps and the result rasters' per-frame depth
    const double t0 = now();
    double depthWall = 0.0;  // of which the per-frame depth from the SPH surface (DepthGrid::computeSurface)
    rec.onFrame(0, sim);
    for (long f = 1; f <= frames; ++f) {
        sim.advance(frameDt);
        const double d0 = now();
        rec.onFrame(f, sim);
        depthWall += now() - d0;
    }
    const double wall = now() - t0;
    rec.finish(sim);
    const Grid d = readGrid(g.maxDepth), a = readGrid(g.arrival);
    const Grid rd = readGrid(refDir() + "/anuga_J_n003_depth.tif"), ra = readGrid(refDir() + "/anuga_J_n003_arr.tif");
    const Grid rd45 = readGrid(refDir() + "/anuga_J_w_k2_n003_depth.tif"),
               ra45 = readGrid(refDir() + "/anuga_J_w_k2_n003_arr.tif");
    const Emitter& src = sim.sources().at(0);
    json cmp = compareFlood(d, a, rd, ra, src.x, src.z);
    const json cmp45 = compareFlood(d, a, rd45, ra45, src.x, src.z);
    writeGridCsv(stem + "_depth.csv", d);
    const SimulationCounters& c = sim.counters();
    const double v = sim.particleVolume();
    const double inDomain = double(sim.particles().size()) * v;
    const double removed = double(c.removedOutside + c.removedNodata + c.nanParticles) * v;
    Row row;
    row.caseName = "flood";
    row.method = cfg.solver.method;
    row.radius = cfg.particleRadius;
    row.particles = sim.particles().size();
    row.error = 1.0 - cmp.value("iou_01", 0.0);
    row.metric = "1 - IoU of the wet footprint (max depth > 0.1 m) vs ANUGA n = 0.03 (90 m mesh)";
    row.wall = wall;
    row.steps = c.steps;
    row.extra = cmp;
    row.extra["manning_n"] = stricklerManningN(cfg.contact.bed.roughness);
    row.extra["vs_45m_mesh"] = {{"iou_01", cmp45["iou_01"]}, {"iou_1", cmp45["iou_1"]},
                                {"wet_area_ratio_01", cmp45["wet_area_ratio_01"]},
                                {"ref_furthest_wet_m", cmp45["ref_furthest_wet_m"]},
                                {"arrival_main_path", cmp45["arrival_main_path"]}};
    row.extra["depth_ms_per_frame"] = 1e3 * depthWall / double(frames);
    row.extra["depth_share_of_wall"] = depthWall / std::max(1e-9, wall);
    row.extra["volume_error"] = std::abs(inDomain + removed - c.emittedVolume) / std::max(1e-12, c.emittedVolume);
    row.extra["emitted_m3"] = c.emittedVolume;
    row.extra["integral_q_dt_m3"] = 20000.0 * 75.0;
    row.extra["emission_error_particles"] = std::abs(20000.0 * 75.0 - c.emittedVolume) / v;
    row.extra["in_domain_m3"] = inDomain;
    row.extra["removed_m3"] = removed;
    row.extra["lost"] = 0;
    row.extra["nan_particles"] = c.nanParticles;
    row.extra["below_terrain"] = c.belowTerrain;
    row.extra["maps"] = stem.substr(dir.size() + 1) + "_depth.csv";
    return row;
}

/// Self-convergence, an error measure that needs no experiment: each dam-break run's front
/// against the finest run's of the same method (RMS of the relative difference over the
/// samples T = 0.05 k that both have, the front short of the far wall), and the observed
/// order between successive resolutions, log(e_k / e_k+1) / log(n_k+1 / n_k) with n = a/2r.
/// (Against the finest run the next-to-finest's difference reads low when the order is low:
/// the least-squares order over all but the finest, `self_convergence_order`, is the one
/// reported.)
void selfConvergence(std::vector<Row>& rows) {
    std::vector<std::string> methods;
    for (const Row& r : rows)
        if (r.caseName == "dam_break" && std::find(methods.begin(), methods.end(), r.method) == methods.end())
            methods.push_back(r.method);
    for (const std::string& m : methods) {
        std::vector<Row*> runs;
        for (Row& r : rows)
            if (r.caseName == "dam_break" && r.method == m) runs.push_back(&r);
        if (runs.size() < 2) continue;
        std::sort(runs.begin(), runs.end(), [](const Row* x, const Row* y) { return x->across < y->across; });
        const Row& fine = *runs.back();
        std::vector<double> logN, logE;
        for (std::size_t k = 0; k + 1 < runs.size(); ++k) {
            Row& r = *runs[k];
            double sum = 0;
            int cnt = 0;
            for (const auto& [Ti, z] : r.front)
                for (const auto& [Tf, zf] : fine.front)
                    if (std::abs(Ti - Tf) < 1e-9) {
                        sum += (z - zf) * (z - zf) / (zf * zf);
                        ++cnt;
                    }
            const double e = cnt ? std::sqrt(sum / cnt) : 1.0;
            r.extra["self_convergence_error"] = e;
            r.extra["self_convergence_reference_across"] = fine.across;
            logN.push_back(std::log(double(r.across)));
            logE.push_back(std::log(std::max(e, 1e-12)));
        }
        for (std::size_t k = 0; k + 1 < logN.size(); ++k)
            runs[k]->extra["self_convergence_order_to_next"] = (logE[k] - logE[k + 1]) / (logN[k + 1] - logN[k]);
        if (logN.size() >= 2) {  // least squares of log e against log n: e ~ n^-p
            double mn = 0, me = 0;
            for (std::size_t k = 0; k < logN.size(); ++k) mn += logN[k] / logN.size(), me += logE[k] / logN.size();
            double sxy = 0, sxx = 0;
            for (std::size_t k = 0; k < logN.size(); ++k)
                sxy += (logN[k] - mn) * (logE[k] - me), sxx += (logN[k] - mn) * (logN[k] - mn);
            const double order = sxx > 0 ? -sxy / sxx : 0.0;
            for (Row* r : runs) r->extra["self_convergence_order"] = order;
        }
    }
}

}  // namespace

int main(int argc, char** argv) {
    io::reexecWithPassiveOpenMp(argv);  // OpenMP threads wait passively (PassiveOpenMp.h)
    CLI::App app{"gisfluid-validate: accuracy of every method against reference data, and its cost"};
    bool quick = false;
    std::string out = "out/validation";
    std::vector<std::string> methods;
    bool check = false;
    app.add_flag("--quick", quick, "the small subset that CTest runs");
    app.add_flag("--check", check, "exit 1 when a case misses its bound (the CTest bounds)");
    app.add_option("--out", out, "output folder");
    app.add_option("--methods", methods, "methods (default: all)");
    std::vector<std::string> cases;
    app.add_option("--cases", cases, "cases (default: all): hydrostatic dam_break volume slope_slide lake_at_rest flood");
    std::vector<double> floodRadii;
    app.add_option("--flood-radii", floodRadii,
                   "flood particle radii (m; default 4.5 3.2 2.25, the first the scene's default; --quick: the default)");
    std::vector<double> floodManning;
    app.add_option("--flood-manning", floodManning, "flood Manning's n (default: the scene's default)");
    std::vector<int> damAcrossOption;
    app.add_option("--dam-across", damAcrossOption, "dam break resolutions a/2r (default 10 16 24 48 96, paper to 24; --quick: 10 16)")
        ->check(CLI::Range(4, 200));
    DamSetup damSetup;
    app.add_option("--dam-cfl", damSetup.cfl, "dam break time.cfl (default: 0.2 for dfsph, 0.4 otherwise)")->check(CLI::Range(0.01, 0.99));
    app.add_option("--dam-bed-friction", damSetup.bed, "dam break tank floor: log_law | none (default: the method's)")
        ->check(CLI::IsMember({"log_law", "none"}));
    app.add_option("--dam-layers", damSetup.layers, "dam break slab thickness in particles (default 4)")
        ->check(CLI::Range(1, 64));
    app.add_option("--dam-viscosity", damSetup.viscosity, "dam break fluid.viscosity (m^2/s, default 1e-5)")
        ->check(CLI::Range(0.0, 1.0));
    app.add_option("--dam-density-error", damSetup.densityErrorPercent,
                   "dam break fluid.max_density_error (%, default 0.05)")->check(CLI::Range(0.001, 10.0));
    app.add_option("--dam-until", damSetup.until, "dam break: stop after this T (default: T = 3.33)")
        ->check(CLI::Range(0.1, 10.0));
    app.add_option("--dam-slab", damSetup.slab,
                   "dam break slab faces: walls (free-slip) | periodic (no walls, periodic across the thickness)")
        ->check(CLI::IsMember({"walls", "periodic"}));
    app.add_option("--dam-mass-factor", damSetup.massFactor,
                   "dam break particle mass over the rest lattice's (default 1; SPlisHSPlasH's is 0.8)")
        ->check(CLI::Range(0.5, 1.5));
    int repeats = 0;
    app.add_option("--device", g_device,
                   "where hydrostatic, dam_break and volume run: cpu | gpu (the GPU path's compute passes; "
                   "default cpu)")
        ->check(CLI::IsMember({"cpu", "gpu"}));
    app.add_option("--repeats", repeats,
                   "rounds of the timed cases (hydrostatic, dam_break), wall time the fastest (default 5; --quick: 1)")
        ->check(CLI::Range(1, 20));
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::fprintf(stderr, "gisfluid-validate: %s\n", e.what());
        return 2;
    }
    if (g_device == "gpu") {
        // the cases whose steps run through DeviceRun; the others are the cpu device's
        const std::vector<std::string> onGpu = {"hydrostatic", "dam_break", "volume"};
        if (cases.empty()) cases = onGpu;
        for (const std::string& c : cases)
            if (std::find(onGpu.begin(), onGpu.end(), c) == onGpu.end()) {
                std::fprintf(stderr, "gisfluid-validate: --device gpu runs hydrostatic, dam_break and volume, not "
                                     "'%s'\n", c.c_str());
                return 2;
            }
        if (methods.empty()) methods = {"wcsph", "dfsph"};  // paper is not on the GPU
    }
    if (methods.empty()) methods = solverMethods();
    if (repeats == 0) repeats = quick ? 1 : 5;
    try {
        std::error_code ec;
        std::filesystem::create_directories(out, ec);
        if (ec) throw InputError(out + ": cannot create (" + ec.message() + ")");
        std::vector<Row> rows;
        auto report = [](const Row& r) {
            std::printf("%-12s %-6s r=%-8.4g n=%-6zu error=%-9.4g (%s) %.2fs %llu steps\n", r.caseName.c_str(),
                        r.method.c_str(), r.radius, r.particles, r.error, r.metric.c_str(), r.wall,
                        static_cast<unsigned long long>(r.steps));
            std::fflush(stdout);
        };
        auto add = [&](Row r) {
            report(r);
            rows.push_back(std::move(r));
        };
        const std::vector<int> hydroLayers = quick ? std::vector<int>{10} : std::vector<int>{10, 16, 24};
        const std::vector<int> damAcross = !damAcrossOption.empty() ? damAcrossOption
                                           : quick                   ? std::vector<int>{10, 16}
                                                                     : std::vector<int>{10, 16, 24, 48, 96};
        auto want = [&](const char* c) {
            return cases.empty() || std::find(cases.begin(), cases.end(), c) != cases.end();
        };
        // Cases 1-2 are timed against each other (issue 7 compares wall times at one
        // resolution). This machine is shared: the same case took 25 s in one run and 30 s in
        // another. So they run `repeats` times, the methods interleaved in each round, and
        // report the fastest (noise only ever adds time; five rounds, since with three one
        // slow round of dfsph against one fast round of wcsph read 0.52 where five read 0.45); every round's wall time is kept in
        // wall_s_runs. The rounds' results are expected to be identical (the solvers are
        // deterministic at a fixed thread count); repeat_error_spread reports it if not. The
        // rest of the row (stage_ms included) is the first round's.
        // The dam break's fine resolutions (a/2r > 24: 18 432 and 73 728 particles) run in the
        // first round only: one round of them costs more than five of the rest, and their
        // wall time is one run's (wall_s_runs says so by its length). `paper` stops at 24 (at
        // 10 with --quick) unless --dam-across names more: its front runs further ahead with every refinement (below),
        // and its fine runs would cost minutes to show that again.
        const bool damExplicit = !damAcrossOption.empty();
        auto damRuns = [&](const std::string& m, int a, int round) {
            if (round > 0 && a > 24) return false;
            if (damExplicit || m != "paper") return true;
            return quick ? a == damAcross.front() : a <= 24;  // --quick: paper's coarsest (it is not self-converged)
        };
        std::vector<Row> timed;
        for (int round = 0; round < repeats; ++round) {
            auto merge = [&](Row r) {
                if (round == 0) {
                    r.extra["wall_s_runs"] = json::array({r.wall});
                    report(r);
                    timed.push_back(std::move(r));
                } else {
                    // the first round's row of this case, method and resolution
                    auto it = std::find_if(timed.begin(), timed.end(), [&](const Row& t) {
                        return t.caseName == r.caseName && t.method == r.method && t.particles == r.particles;
                    });
                    Row& first = *it;
                    first.extra["wall_s_runs"].push_back(r.wall);
                    first.wall = std::min(first.wall, r.wall);
                    const double spread = std::abs(r.error - first.error);
                    if (spread > first.extra.value("repeat_error_spread", 0.0)) first.extra["repeat_error_spread"] = spread;
                    std::printf("%-12s %-6s n=%-6zu round %d: %.2fs\n", r.caseName.c_str(), r.method.c_str(), r.particles,
                                round + 1, r.wall);
                    std::fflush(stdout);
                }
            };
            const std::string curves = round == 0 ? out : std::string();  // the first round writes the CSVs
            for (const std::string& m : methods) {
                if (want("hydrostatic"))
                    for (int l : hydroLayers) merge(hydrostatic(m, l, curves));
                if (want("dam_break"))
                    for (int a : damAcross)
                        if (damRuns(m, a, round)) merge(damBreak(m, a, curves, damSetup));
            }
        }
        selfConvergence(timed);
        for (const std::string& m : methods) {
            for (const Row& r : timed)
                if (r.method == m) rows.push_back(r);
            if (want("volume")) add(volumeBalance(m));
            if (want("slope_slide")) add(slopeSlide(m, quick ? 0.1 : 0.05));
            if (want("lake_at_rest"))
                for (double r : quick ? std::vector<double>{0.25} : std::vector<double>{0.25, 0.2, 0.15})
                    add(lakeAtRest(m, r, out));
        }
        // the flood against ANUGA, with the default method (the scene's), at its default radius
        // (-1: resolveConfig's, 4.5 m = cell / 20 here) and finer ones
        if (want("flood")) {
            const std::vector<double> radii = !floodRadii.empty() ? floodRadii
                                              : quick             ? std::vector<double>{-1.0}
                                                                  : std::vector<double>{-1.0, 3.2, 2.25};
            const std::vector<double> ns = !floodManning.empty() ? floodManning : std::vector<double>{-1.0};
            for (double n : ns)
                for (double r : radii) add(flood(r, n, out));
            // the reference rasters for the map (the DEM and ANUGA's max depth)
            writeGridCsv(out + "/flood_dem.csv",
                         readGrid(std::string(GISFLUID_SOURCE_DIR) + "/data/jacksboro_utm16n_90m.tif", 0.0));
            writeGridCsv(out + "/flood_anuga_depth.csv", readGrid(refDir() + "/anuga_J_n003_depth.tif"));
        }
        json j = json::array();
        for (Row& r : rows)
            if (r.caseName == "hydrostatic" || r.caseName == "dam_break" || r.caseName == "volume") r.extra["device"] = g_device;
        for (const Row& r : rows) j.push_back(toJson(r));
        io::writeFileAtomically(out + "/validation.json", j.dump(2) + "\n");
        std::printf("wrote %s/validation.json\n", out.c_str());
        if (check) {
            // Bounds at the coarsest resolution (a/2r = 10, r = 0.25 m for the lake): what CTest
            // holds the methods to.
            int failed = 0;
            for (const Row& r : rows) {
                double bound = 0;
                if (r.caseName == "volume") {  // exact to the particle; ∫Q dt to half a particle
                    bound = 1e-9;
                    const double deficit = r.extra.value("emission_error_particles_max", 1e9);
                    if (!(deficit <= 0.5) || r.extra.value("left_dem_m3", 0.0) <= 0.0 ||
                        r.extra.value("drained_nodata_m3", 0.0) <= 0.0) {
                        std::printf("FAIL volume %s: a source's emitted volume is %.3g particles from its integral of "
                                    "Q dt (or no water left the DEM / drained into nodata)\n", r.method.c_str(), deficit);
                        ++failed;
                    }
                }
                else if (r.caseName == "hydrostatic") bound = r.method == "wcsph" ? 0.03 : r.method == "dfsph" ? 0.08 : 1.5;
                else if (r.caseName == "dam_break") bound = r.method == "wcsph" ? 0.15 : r.method == "dfsph" ? 0.15 : 0.6;
                else if (r.caseName == "slope_slide") bound = 0.01;
                // the lake filled to its level (r = 0.25 m) stays there and at rest: measured
                // 3.8 % low and 4.6 cm/s median (dfsph), 0.0 % and 10 cm/s (wcsph); paper
                // boils (4 m/s median, its highest particles 8 m up) but its dense water's
                // surface stands 16 % of the depth high: bounded so that it stays a lake
                else if (r.caseName == "lake_at_rest") bound = r.method == "paper" ? 0.5 : 0.08;
                else if (r.caseName == "flood") {
                    bound = 1.0;  // the footprint's own bounds below (the coarsest, default row)
                    const double ratio = r.extra.value("wet_area_ratio_01", 0.0),
                                 far = r.extra.value("furthest_wet_m", 0.0), vol = r.extra.value("volume_error", 1.0),
                                 emis = r.extra.value("emission_error_particles", 1e9);
                    const double iouMin = kFloodIouMin, ratioLo = kFloodAreaRatio[0], ratioHi = kFloodAreaRatio[1];
                    if (!(r.extra.value("iou_01", 0.0) >= iouMin) || !(ratio >= ratioLo && ratio <= ratioHi) ||
                        !(far >= kFloodReach[0] && far <= kFloodReach[1]) || !(vol <= 1e-9) || !(emis <= 0.5)) {
                        std::printf("FAIL flood r=%.3g: IoU %.3f (bound >= %.2f), wet area ratio %.3f (%.2f-%.2f), "
                                    "furthest %.0f m (%.0f-%.0f), volume error %.3g, emission %.3g particles\n",
                                    r.radius, r.extra.value("iou_01", 0.0), iouMin, ratio, ratioLo, ratioHi, far,
                                    kFloodReach[0], kFloodReach[1], vol, emis);
                        ++failed;
                    }
                }
                const bool calm = r.caseName != "lake_at_rest" || r.method == "paper" ||
                                  r.extra.value("speed_p50", 1e9) <= 0.15;
                const bool ok = r.error <= bound && std::isfinite(r.error) && calm &&
                                r.extra.value("nan_particles", 0) == 0 && r.extra.value("lost", 0) == 0;
                if (!ok) {
                    std::printf("FAIL %s %s: error %.4g (bound %.4g)%s\n", r.caseName.c_str(), r.method.c_str(),
                                r.error, bound, calm ? "" : ", median speed above 0.15 m/s");
                    ++failed;
                }
            }
            // The two pressure solvers, both with the boundary in their density, are two ways to
            // the same incompressible flow: their dam-break fronts agree (0.2 points at a/2r = 16
            // and 24, 1.5 at 10). wcsph's front 3 points from the experiment and 8 from dfsph's
            // was its missing boundary (docs/validation.md).
            std::size_t checks = rows.size();
            for (const Row& a : rows)
                for (const Row& b : rows)
                    if (a.caseName == "dam_break" && b.caseName == "dam_break" && a.method == "wcsph" &&
                        b.method == "dfsph" && a.particles == b.particles) {
                        ++checks;
                        const double gap = std::abs(a.error - b.error);
                        if (!(gap <= 0.03)) {
                            std::printf("FAIL dam_break: wcsph %.4g and dfsph %.4g differ by %.4g > 0.03\n", a.error,
                                        b.error, gap);
                            ++failed;
                        }
                    }
            // The diagnosis's finding is a property of the model, kept: the incompressible front
            // delayed by the best delay has the experiment's shape (measured at a/2r = 10: 2.3-2.5 %
            // against Martin & Moyce), and both experiments ask for the same delay (0.195 and
            // 0.195 for dfsph, 0.170 and 0.170 for wcsph). A change to the early collapse shows here.
            for (const Row& r : rows) {
                if (r.caseName != "dam_break" || r.method == "paper") continue;
                ++checks;
                // The same delay: the two best delays within 0.03, or (where Koshizuka & Oka's few
                // points leave its error flat between two minima, and a run's float order picks
                // either: measured on the gpu device 0.125 against Martin & Moyce's 0.175) Martin &
                // Moyce's delay fits Koshizuka & Oka within 0.005 RMS of its own best.
                const double dMM = r.extra.value("diagnosis_best_delay_T", -1.0),
                             dKO = r.extra.value("diagnosis_best_delay_T_koshizuka_oka", -1.0),
                             eMM = r.extra.value("diagnosis_error_at_best_delay", 1.0),
                             eKO = r.extra.value("diagnosis_error_at_best_delay_koshizuka_oka", 1.0),
                             eKOatMM = r.extra.value("diagnosis_error_koshizuka_oka_at_martin_delay", 2.0);
                const bool sameDelay = std::abs(dMM - dKO) <= 0.03 || eKOatMM - eKO <= 0.005;
                if (!(eMM <= 0.04) || !sameDelay) {
                    std::printf("FAIL dam_break %s diagnosis: delayed error %.4g (bound 0.04), delays %.3g and "
                                "%.3g differ by more than 0.03 and Koshizuka & Oka at the first is %.4g against "
                                "its best %.4g (bound + 0.005)\n",
                                r.method.c_str(), eMM, dMM, dKO, eKOatMM, eKO);
                    ++failed;
                }
            }
            // Self-convergence (no experiment in it): the coarse front within kSelfConvergenceMax
            // RMS of the finer run's. Measured at a/2r = 10 against 16 (--quick): dfsph 1.5 %,
            // wcsph 2.0 % (docs/validation.md); paper's front does not converge and is not held.
            for (const Row& r : rows) {
                if (r.caseName != "dam_break" || r.method == "paper" || !r.extra.contains("self_convergence_error")) continue;
                ++checks;
                const double e = r.extra.value("self_convergence_error", 1.0);
                if (!(e <= kSelfConvergenceMax)) {
                    std::printf("FAIL dam_break %s a/2r = %d: front %.4g RMS from the a/2r = %d run's (bound %.3g)\n",
                                r.method.c_str(), r.across, e, r.extra.value("self_convergence_reference_across", 0),
                                kSelfConvergenceMax);
                    ++failed;
                }
            }
            std::printf("%zu passed, %d failed\n", checks - std::size_t(failed), failed);
            if (failed) return 1;
        }
        if (!quick) {
            const std::string plot = std::string(GISFLUID_SOURCE_DIR) + "/validation/plot_validation.py";
            // Debian's interpreter: python3-matplotlib is a Debian package (another python3 may come first on PATH)
            const std::string py = std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
            const std::string cmd = py + " '" + plot + "' '" + out + "'";
            if (std::system(cmd.c_str()) != 0)
                std::fprintf(stderr, "gisfluid-validate: plots not drawn (python3-matplotlib missing?)\n");
        }
    } catch (const InputError& e) {
        std::fprintf(stderr, "gisfluid-validate: %s\n", e.what());
        return 2;
#ifdef GISFLUID_VALIDATE_HAVE_GPU
    } catch (const gpu::GpuError& e) {  // a GL error during a gpu run: a failure, not bad input
        std::fprintf(stderr, "gisfluid-validate: --device gpu: %s\n", e.what());
        return 1;
#endif
    }
    return 0;
}
