#include "gisfluid/core/Simulation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <type_traits>

#include "gisfluid/core/Dfsph.h"
#include "gisfluid/core/Error.h"
#include "gisfluid/core/Kernels.h"
#include "gisfluid/core/Timer.h"

namespace gisfluid {
namespace {

using Index = std::ptrdiff_t;

std::string fmt(double v) {
    std::ostringstream s;
    s.precision(10);
    s << v;
    return s.str();
}

/// A float as typed: its 7 significant digits (0.06, not 0.05999999866).
std::string fmtFloat(float v) {
    std::ostringstream s;
    s.precision(7);
    s << v;
    return s.str();
}

/// Three significant digits, for measured values in notes (not for positions a user typed).
std::string fmt3(double v) {
    std::ostringstream s;
    s.precision(3);
    s << v;
    return s.str();
}

/// The speed cap over the free fall from the water's highest point. A dam-break front may
/// outrun a falling particle: Ritter's (1892) shallow-water front runs at 2 sqrt(g H), sqrt(2)
/// times sqrt(2 g H), so the cap sits above that.
constexpr double kSpeedCapOverFreeFall = 1.5;

enum NoteKey : int {
    kNoteFloor = 0,
    kNoteClamp = 1,
    kNoteCapParticles = 2,
    kNoteFrameCut = 3,
    kNoteNan = 4,
    kNoteNozzle = 5,
    kNoteSupersonic = 6,
    kNoteIterations = 7,
    kNoteRateLimit = 8,
    kNoteSpeedClamp = 9,
};

}  // namespace

WcsphStepChoice chooseWcsphStep(const SimulationConfig& c, double dtLimit, double vmax, double amax,
                                double contactStableDt) {
    const double s = 2.0 * c.particleRadius, h = c.solver.supportRadius;
    WcsphStepChoice out;
    out.dt = std::min(dtLimit, c.maxDt);
    out.limit = dtLimit < c.maxDt ? StepLimit::Frame : StepLimit::MaxDt;
    out.accelerationCap = std::numeric_limits<float>::infinity();
    auto tighten = [&](double candidate, StepLimit why) {
        if (candidate < out.dt) {
            out.dt = candidate;
            out.limit = why;
        }
    };
    // The step limits (Monaghan 1992; Becker & Teschner 2007 §5): sound crossing a spacing,
    // a particle accelerating across a quarter spacing, viscous diffusion over h, and the
    // contact spring of eq. (4.2).
    tighten(c.cfl * s / (c.soundSpeed + vmax), StepLimit::Cfl);
    if (amax > 0.0) tighten(0.25 * std::sqrt(s / amax), StepLimit::Force);
    if (c.solver.viscosity > 0.f)
        // in the smoothing length h/2 (Monaghan 1992): with the support radius the limit
        // is 4x too long and the explicit viscous pass goes unstable (dfsph showed it)
        tighten(0.125 * 0.25 * h * h / c.solver.viscosity, StepLimit::Viscosity);
    tighten(contactStableDt, StepLimit::Contact);
    // A frame's last piece is split in two halves rather than leaving a sliver step.
    if (out.dt < dtLimit && out.dt > 0.5 * dtLimit) out.dt = 0.5 * dtLimit;
    if (out.dt < c.dtFloor) {
        // Stiffer than the floor step allows: keep the floor and cut accelerations to the
        // force limit at that step, so the run stays finite and says so.
        out.dt = c.dtFloor;
        out.limit = StepLimit::Floor;
        out.accelerationCap = float(s / (16.0 * out.dt * out.dt));
    }
    return out;
}

void dfsphStepContact(const SimulationConfig& c, float dt, float& kStiff, float& kDamp) {
    if (!c.contactFollowsStep) return;
    const float omega = 0.5f / dt;
    kStiff = omega * omega;
    kDamp = omega;
}

double dfsphGravityStep(const SimulationConfig& c) {
    // From rest the CFL condition on velocity gives no bound: gravity does. A step moves a
    // resting particle by g dt² at most (cfl / 4)² of a spacing (1 % at cfl 0.4), so the
    // constant-density solve starts from a small compression. Measured on a 20-layer column
    // at rest: at 4x this step it churns at 1-3 m/s, at this step it stays within 0.06 m/s.
    const float s = 2.f * c.particleRadius;  // float, as the step always computed it (bit for bit)
    const double g = std::max(0.f, c.solver.gravity);
    return g > 0.0 ? 0.25 * c.cfl * std::sqrt(s / g) : c.maxDt;
}

DfsphStepChoice chooseDfsphStep(const SimulationConfig& c, double dtLimit, double vmax, double viscousStableDt,
                                double contactStableDt) {
    const float s = 2.f * c.particleRadius;
    DfsphStepChoice out;
    out.dt = std::min(dtLimit, c.maxDt);
    out.limit = dtLimit < c.maxDt ? StepLimit::Frame : StepLimit::MaxDt;
    auto tighten = [&](double candidate, StepLimit why) {
        if (candidate < out.dt) {
            out.dt = candidate;
            out.limit = why;
        }
    };
    // The time step: CFL on velocity only (Bender & Koschier 2017 §5; the viscosity is
    // sub-cycled inside the step), and the contact spring only when the scene set its stiffness.
    if (vmax > 0.0) tighten(c.cfl * s / vmax, StepLimit::Cfl);
    tighten(dfsphGravityStep(c), StepLimit::Force);
    // at most 64 viscosity sub-cycles a step (a very viscous setting shortens the step instead)
    tighten(64.0 * viscousStableDt, StepLimit::Viscosity);
    tighten(contactStableDt, StepLimit::Contact);
    if (out.dt < dtLimit && out.dt > 0.5 * dtLimit) out.dt = 0.5 * dtLimit;
    if (out.dt < c.dtFloor) {
        out.dt = c.dtFloor;
        out.limit = StepLimit::Floor;
    }
    return out;
}

const char* stepLimitName(StepLimit limit) {
    switch (limit) {
        case StepLimit::MaxDt: return "max_dt";
        case StepLimit::Frame: return "frame";
        case StepLimit::Cfl: return "cfl";
        case StepLimit::Force: return "force";
        case StepLimit::Viscosity: return "viscosity";
        case StepLimit::Contact: return "contact";
        case StepLimit::Floor: return "floor";
        default: return "?";
    }
}

double restLatticeKernelSum(const std::string& method, float h, float spacing) {
    const int n = int(std::ceil(h / spacing));
    const Poly6Kernel poly6(h);
    const CubicSplineKernel spline(h);
    double sum = 0.0;
    for (int i = -n; i <= n; ++i)
        for (int j = -n; j <= n; ++j)
            for (int k = -n; k <= n; ++k) {
                const float r2 = float(i * i + j * j + k * k) * spacing * spacing;
                sum += method == "paper" ? poly6.W(r2) : spline.W(std::sqrt(r2));
            }
    return sum;
}

double visibleParticleRate(double frameDt) {
    return std::max(kVisibleParticlesPerSecond, frameDt > 0.0 ? 1.0 / frameDt : 0.0);
}

double visibleRadius(double discharge, double frameDt) {
    // 0.1 % under the exact root, so that a whole particle is due by the end of every frame
    // (at the exact one float rounding left the first frame a hair short of it).
    return 0.999 * std::cbrt(discharge / (8.0 * visibleParticleRate(frameDt)));
}

RadiusChoice defaultParticleRadius(const Scene& scene, const Heightfield* terrain) {
    RadiusChoice out;
    // r = cell / 20: a DEM cell holds 10 particle spacings, so a valley a few cells wide is
    // resolved by tens of particles across while a 300-frame run stays interactive.
    const double cellR = terrain ? double(std::min(terrain->dx(), terrain->dz())) / 20.0 : 0.05;
    out.rule = terrain ? "cell/20" : "no terrain";
    const double runSeconds = scene.time.seconds > 0.0 ? scene.time.seconds
                                                       : double(scene.time.frames) * scene.time.frameDt;
    const double rate = visibleParticleRate(scene.time.frameDt);
    // Each source's discharge that must show (the peak of a hydrograph) and its volume over the
    // run. A source without a discharge gets emission.default_discharge, or 50 particle volumes
    // a second, which shows at any r: it counts 50 a second towards the budget.
    double qMin = std::numeric_limits<double>::infinity(), volume = 0.0, fixedCount = 0.0;
    for (const SourceSpec& src : scene.sources) {
        Emitter e;
        e.start = src.start;
        e.end = src.end;
        e.hydroTime = src.hydroTime;
        e.hydroDischarge = src.hydroDischarge;
        double q = src.discharge > 0.0 ? src.discharge : scene.emission.defaultDischarge;
        if (!src.hydroDischarge.empty()) q = *std::max_element(src.hydroDischarge.begin(), src.hydroDischarge.end());
        if (!(q > 0.0)) {  // 50 particle volumes a second, whatever r is
            fixedCount += 50.0 * std::max(0.0, std::min(src.end, runSeconds) - src.start);
            continue;
        }
        e.discharge = q;
        qMin = std::min(qMin, q);
        volume += e.scheduledVolume(0.0, runSeconds);
    }
    double r = cellR;
    auto expected = [&](double radius) { return volume / (8.0 * radius * radius * radius) + fixedCount; };
    if (std::isfinite(qMin)) {
        const double rQ = visibleRadius(qMin, scene.time.frameDt);
        if (rQ < r) {
            r = rQ;
            out.rule = "smallest source";
            if (expected(r) > kDefaultParticleBudget) {
                // The budget binds: the smallest source would cost more particles than run
                // interactively; a larger r keeps the run live and the note says what it costs.
                const double room = kDefaultParticleBudget - fixedCount;
                const double rB = room > 0.0 ? std::cbrt(volume / (8.0 * room)) : cellR;
                const double shown = qMin / std::pow(2.0 * std::min(cellR, rB), 3.0);
                std::ostringstream n;
                n.precision(3);
                n << "fluid.particle_radius: the smallest source (" << qMin << " m^3/s) would need r = " << rQ
                  << " m to show as a stream (" << rate << " particles a second), " << expected(rQ)
                  << " particles over the run's " << runSeconds << " s, more than the "
                  << std::size_t(kDefaultParticleBudget) << " that run interactively; r = " << std::min(cellR, rB)
                  << " m instead, and that source emits " << shown
                  << " particles a second (set fluid.particle_radius to choose)";
                r = std::min(cellR, rB);
                out.rule = "particle budget";
                out.note = n.str();
            }
        }
    }
    // The scene key's own range (SceneJson: fluid.particle_radius in [1e-4, 1000]).
    r = std::clamp(r, 1.0e-4, 1000.0);
    out.radius = float(r);
    out.expectedParticles = expected(double(out.radius));
    return out;
}

SimulationConfig resolveConfig(const Scene& scene, const Heightfield* terrain) {
    SimulationConfig c;
    const FluidSpec& f = scene.fluid;
    float r;
    if (f.particleRadius > 0.0) {
        r = float(f.particleRadius);
        c.particleRadiusRule = "scene";
    } else {
        const RadiusChoice choice = defaultParticleRadius(scene, terrain);
        r = choice.radius;
        c.particleRadiusRule = choice.rule;
        if (!choice.note.empty()) c.notes.push_back(choice.note);
    }
    c.frameDt = scene.time.frameDt;
    c.particleRadius = r;
    const float spacing = 2.f * r;

    SolverParams& s = c.solver;
    s.method = f.method;
    s.supportRadius = 4.f * r;  // h = 2 spacings: about 33 neighbours on the rest lattice
    s.restDensity = float(f.restDensity);
    // m = rho_0 / sum_lattice W: the rest lattice at spacing 2r then has exactly rho_0 under the
    // method's own density kernel. With m = rho_0 (2r)^3 poly6 reads 1.0098 rho_0 there, and the
    // paper's p = k (rho - rho_0) turns that 1% into a rest pressure several times the
    // hydrostatic one (the column bursts; docs/validation.md). The cubic spline sums to 0.99997.
    s.particleMass = float(f.restDensity / restLatticeKernelSum(f.method, s.supportRadius, spacing));
    s.viscosity = float(f.viscosity);
    s.gravity = float(f.gravity);
    s.maxDensityError = float(f.maxDensityErrorPercent / 100.0);
    s.maxDivergenceError = float(f.maxDivergenceErrorPercent / 100.0);
    s.maxIterations = f.maxIterations;
    // Monaghan's rule c >= 10 v_max keeps density errors near 1%. Without a user value we take
    // v_max as the speed of water that fell 20 spacings, sqrt(2 g 20 (2r)): flows over real
    // terrain are fast, and a bigger particle means a coarser, larger scene.
    const double c0 = f.soundSpeed > 0.0 ? f.soundSpeed
                                         : std::max(30.0, 10.0 * std::sqrt(std::max(0.0, f.gravity) * 40.0 * r));
    if (f.stiffness > 0.0)
        s.stiffness = float(f.stiffness);
    else if (f.method == "paper")
        s.stiffness = float(c0 * c0);  // p = k (rho - rho_0): dp/drho = k = c^2
    else
        s.stiffness = float(f.restDensity * c0 * c0 / 7.0);  // Tait: dp/drho at rho_0 = 7 B / rho_0 = c^2
    // The sound speed the solver really has (a user stiffness changes it).
    c.soundSpeed = makeSolver(s)->soundSpeed();

    ContactParams& k = c.contact;
    k.model = scene.terrain.contact == "paper" ? ContactParams::Model::Paper
                                               : ContactParams::Model::Penalty;
    k.radius = r;
    // Default contact stiffness: natural frequency omega = 2 c / (2r), so the contact's stable
    // step 1/omega = (2r) / (2c) is a little longer than the CFL step 0.4 (2r)/c and the wall is
    // as stiff as the fluid allows without shortening the step; damping K_d = omega (half critical).
    const float omega = 2.f * c.soundSpeed / spacing;
    k.kStiff = scene.terrain.kStiff > 0.0 ? float(scene.terrain.kStiff) : omega * omega;
    k.kDamp = scene.terrain.kDamp >= 0.0 ? float(scene.terrain.kDamp) : omega;
    // The bed's friction (TerrainContact.h): the law of the wall unless the scene says none;
    // the paper's bed is free-slip, and its method keeps it.
    const std::string& bedLaw = scene.terrain.bedFriction;
    k.bed.enabled = bedLaw.empty() ? f.method != "paper" : (bedLaw == "log_law" || bedLaw == "manning");
    k.bed.roughness = float(stricklerRoughness(effectiveManningN(scene.terrain)));
    k.bed.viscosity = float(f.molecularViscosity);
    k.bed.layer = spacing;
    // A DEM scene's bed is a natural channel's: Manning's law over the whole water column
    // (TerrainContact.h), so a sheet one particle thick feels the stress of the water it stands for
    k.bed.manning = bedLaw == "manning" || (bedLaw.empty() && f.method != "paper" && !scene.terrain.dem.empty());
    k.bed.gravity = float(f.gravity);
    k.bed.columnPressure = k.bed.manning && scene.terrain.sheetPressure != "none";
    if (f.method == "dfsph") {
        // DFSPH has no sound speed: the terrain is held off by its density map in the pressure
        // solve (Dfsph.h). The rebound is the last line of defence: it acts only within half a
        // radius of the ground, and unless set in the scene its stiffness follows the step
        // (omega = 1 / (2 dt)), so it never shortens the step DFSPH takes. The boundary pushes
        // with κ_i once, so a uniform pressure pulls water towards a wall until the map's
        // steeper share there balances it, at this band's edge: the water rests r/2 off walls
        // and ground (measured in a column at rest, the band itself carries 1-4 % of the weight). A band of r was measured: the water then
        // rests a radius off, but the spring fights the solve there and the average compression
        // rose from 0.04 % to 0.30 % in a column at rest (issue 7's bound is 0.1 %).
        k.radius = 0.5f * r;
        c.contactFollowsStep = !(scene.terrain.kStiff > 0.0) && !(scene.terrain.kDamp >= 0.0);
    }

    c.box.enabled = scene.box.enabled;
    for (int a = 0; a < 3; ++a) {
        c.box.min[a] = float(scene.box.min[a]);
        c.box.max[a] = float(scene.box.max[a]);
    }
    c.cfl = float(scene.time.cfl);
    c.maxDt = scene.time.maxDt > 0.0 ? scene.time.maxDt : scene.time.frameDt;
    c.neighbors = scene.neighbors.method == "paper" ? NeighborSearch::Kind::PaperLists
                                                    : NeighborSearch::Kind::CountingSort;
    c.reorderEvery = scene.neighbors.reorderEvery;
    c.emissionSpeed = float(scene.emission.speed);
    // A DEM scene's source enters over a disc of one DEM cell's radius, as a flood model's inlet
    // spreads a discharge over its cells (sources[].radius); elsewhere the square nozzle.
    c.sourceRadius = (terrain && !scene.terrain.dem.empty()) ? double(std::max(terrain->dx(), terrain->dz())) : 0.0;
    const double particleVolume = double(spacing) * spacing * spacing;
    c.defaultDischarge = scene.emission.defaultDischarge > 0.0 ? scene.emission.defaultDischarge
                                                               : 50.0 * particleVolume;
    return c;
}

Simulation::Simulation(const SimulationConfig& config, std::shared_ptr<const Heightfield> terrain)
    : m_config(config),
      m_terrain(std::move(terrain)),
      m_solver(makeSolver(config.solver)),
      m_contact(config.contact),
      m_neighbors(config.neighbors) {
    if (m_solver->asDfsph() && config.neighbors != NeighborSearch::Kind::CountingSort)
        throw InputError("fluid.method 'dfsph' (the default) needs neighbors.method 'grid': its passes run in "
                         "the counting-sort grid's cell order (the paper's per-cell lists have none); with the "
                         "paper's lists set fluid.method 'wcsph' or 'paper'");
    m_walls = m_config.box;
    if (m_config.periodicAxis >= 0) {
        const int ax = m_config.periodicAxis;
        const double L = double(m_config.periodicMax) - double(m_config.periodicMin);
        if (ax > 2)
            throw InputError("periodic axis " + std::to_string(ax) + ": expected 0 (x), 1 (y) or 2 (z)");
        if (!(L >= double(m_config.solver.supportRadius)))
            throw InputError("periodic axis " + std::to_string(ax) + ": the period " + fmt(L) +
                             " m must be at least the kernel support h = " + fmt(m_config.solver.supportRadius) + " m");
        if (config.neighbors != NeighborSearch::Kind::CountingSort)
            throw InputError("a periodic axis needs neighbors.method 'grid' (its ghosts are read in the grid's slot order)");
        // open walls: planes this far away are never within h (DensityMap, the rebound, the guard)
        m_walls.min[ax] = -1.0e30f;
        m_walls.max[ax] = 1.0e30f;
    }
    m_solver->setBoundary(m_terrain.get(), m_walls);
    // Whatever falls this far below the lowest ground (or the tank's floor) has left the domain.
    const float h = m_config.solver.supportRadius;
    if (m_terrain)
        m_killY = m_terrain->minHeight() - 100.f * h;
    else if (m_config.box.enabled)
        m_killY = m_config.box.min[1] - 100.f * h;
}

float Simulation::particleVolume() const {
    const float s = 2.f * m_config.particleRadius;
    return s * s * s;
}

void Simulation::noteOnce(int key, const std::string& text) {
    const std::uint32_t bit = 1u << key;
    if (m_notedKeys & bit) return;
    m_notedKeys |= bit;
    m_notes.push_back(text);
}

std::vector<std::string> Simulation::takeNotes() {
    std::vector<std::string> out;
    out.swap(m_notes);
    return out;
}

std::size_t Simulation::addSource(const SourceSpec& spec, float elevation) {
    if (std::isnan(elevation) && !std::isnan(spec.elevation)) elevation = float(spec.elevation);
    const std::string where = "source (" + fmt(spec.x) + ", " + fmt(spec.y) + ")";
    double lx = spec.x, lz = spec.y;
    if (m_terrain) {
        const MapFrame& fr = m_terrain->frame;
        lx = fr.localX(spec.x);
        lz = fr.localZ(spec.y);
        m_terrain->snapIntoPixels(lx, lz);  // a source in the outer half cell: onto the edge
        const double hx = 0.5 * m_terrain->dx(), hz = 0.5 * m_terrain->dz();
        if (!m_terrain->inside(float(lx), float(lz))) {
            const double x0 = fr.mapX(-hx), x1 = fr.mapX(m_terrain->extentX() + hx);
            const double y0 = fr.mapY(-hz), y1 = fr.mapY(m_terrain->extentZ() + hz);
            throw InputError(where + " lies outside the DEM " + m_terrain->sourceName + ", which spans x " +
                             fmt(std::min(x0, x1)) + " .. " + fmt(std::max(x0, x1)) + ", y " +
                             fmt(std::min(y0, y1)) + " .. " + fmt(std::max(y0, y1)) +
                             " (in the DEM's CRS)");
        }
    }
    double q = spec.discharge > 0.0 ? spec.discharge : m_config.defaultDischarge;
    if (!spec.hydroTime.empty()) {
        // The nozzle is sized for the hydrograph's peak; the schedule follows its rows.
        q = *std::max_element(spec.hydroDischarge.begin(), spec.hydroDischarge.end());
        if (!(q > 0.0)) throw InputError(where + ": hydrograph " + spec.hydrograph + " never has a discharge > 0");
    }
    std::size_t index;
    try {
        index = addSourceLocal(float(lx), float(lz), q, spec.start, spec.end, elevation, spec.label, spec.radius);
    } catch (const InputError& e) {
        throw InputError(where + ": " + e.what());
    }
    m_sources[index].hydroTime = spec.hydroTime;
    m_sources[index].hydroDischarge = spec.hydroDischarge;
    return index;
}

std::size_t Simulation::addSourceLocal(float x, float z, double discharge, double start, double end,
                                       float elevation, const std::string& label, double radius) {
    if (!(discharge > 0.0) || !std::isfinite(discharge))
        throw InputError("discharge must be > 0 m^3/s (got " + fmt(discharge) + ")");
    if (m_terrain) {
        float ground;
        if (!m_terrain->inside(x, z)) throw InputError("lies outside the DEM");
        if (!m_terrain->sample(x, z, ground))
            throw InputError("lies over nodata in " + m_terrain->sourceName + " (no ground there)");
        if (!std::isnan(elevation) && elevation < ground)
            throw InputError("elevation " + fmt(elevation) + " m is inside the terrain (ground at " +
                             fmt(ground) + " m)");
    } else if (m_config.box.enabled) {
        const WallBox& b = m_config.box;
        if (x < b.min[0] || x > b.max[0] || z < b.min[2] || z > b.max[2])
            throw InputError("lies outside the box");
    }
    Emitter e;
    e.x = x;
    e.z = z;
    if (m_terrain) {
        e.mapX = m_terrain->frame.mapX(x);
        e.mapY = m_terrain->frame.mapY(z);
    } else {
        e.mapX = x;
        e.mapY = z;
    }
    e.discharge = discharge;
    e.start = start;
    e.end = end;
    e.elevation = elevation;
    // Nozzle area A = Q / speed = (n 2r)^2; n is capped so one layer stays a small part of the
    // particle budget (a larger Q then leaves faster instead of wider).
    const double s = 2.0 * m_config.particleRadius;
    const bool asked = radius >= 0.0;  // the source's own radius (a default disc is capped without a note)
    if (radius < 0.0) radius = m_config.sourceRadius;
    if (!(radius >= 0.0) || !std::isfinite(radius)) throw InputError("radius must be >= 0 m (got " + fmt(radius) + ")");
    if (radius > 0.0) {
        // A disc (an inlet's area, as a shallow-water model spreads a discharge over its cells):
        // the columns of the rest lattice through the centre within the radius, at most 4096
        // (64², as the square nozzle): a larger disc is thinned to that many, with a note.
        double rr = radius / s;
        if (M_PI * rr * rr > 4096.0) {
            rr = std::sqrt(4096.0 / M_PI);
            if (asked)
                m_notes.push_back((label.empty() ? "source " + std::to_string(m_sources.size()) : label) +
                              ": radius " + fmt3(radius) + " m holds more than 4096 particle columns; it enters over " +
                              fmt3(rr * s) + " m at r = " + fmt3(m_config.particleRadius) + " m");
        }
        const int m = int(std::floor(rr + 1e-9));
        e.nozzle = 2 * m + 1;
        e.radius = float(std::max(rr * s, 0.0));
        e.mask.assign(std::size_t(e.nozzle) * std::size_t(e.nozzle), 0);
        for (int a = 0; a < e.nozzle; ++a)
            for (int b = 0; b < e.nozzle; ++b)
                e.mask[std::size_t(a) * std::size_t(e.nozzle) + std::size_t(b)] =
                    double((a - m) * (a - m) + (b - m) * (b - m)) <= rr * rr + 1e-9 ? 1 : 0;
    } else {
        const double side = std::sqrt(discharge / std::max(1e-6, double(m_config.emissionSpeed)));
        e.nozzle = int(std::clamp(std::lround(side / s), 1l, 64l));
    }
    e.exitSpeed = float(discharge / (double(e.columns()) * s * s));
    e.columnOrder = centreMostColumns(e);
    m_sources.push_back(e);
    const std::size_t index = m_sources.size() - 1;
    // Under one particle a frame the water does not show for many frames (a 5 m^3/s source at
    // r = 4.5 m emits one 729 m^3 particle every 146 s): say so, and what radius would show it.
    const double perFrame = discharge * m_config.frameDt / (s * s * s);
    if (perFrame < 1.0 - 1e-6) {
        const double rShow = visibleRadius(discharge, m_config.frameDt);
        m_notes.push_back((label.empty() ? "source " + std::to_string(index) : label) + " at (" + fmt(e.mapX) +
                          ", " + fmt(e.mapY) + "): " + fmt3(discharge) + " m^3/s emits " + fmt3(perFrame) +
                          " particles a frame (" + fmt3(m_config.frameDt) + " s) at r = " +
                          fmt3(m_config.particleRadius) + " m, one every " + fmt3(s * s * s / discharge) +
                          " s; fluid.particle_radius " + fmt3(rShow) + " shows it as a stream");
    }
    return index;
}

bool Simulation::removeNearestSource(float x, float z) {
    if (m_sources.empty()) return false;
    std::size_t best = 0;
    float bestD = std::numeric_limits<float>::infinity();
    for (std::size_t i = 0; i < m_sources.size(); ++i) {
        const float d = (m_sources[i].x - x) * (m_sources[i].x - x) + (m_sources[i].z - z) * (m_sources[i].z - z);
        if (d < bestD) {
            bestD = d;
            best = i;
        }
    }
    m_sources.erase(m_sources.begin() + Index(best));
    return true;
}

std::size_t Simulation::addBlock(const BlockSpec& block, const std::string& name) {
    // The rest spacing 2r unless the block asks for another (a compressed or rarefied start).
    const float s = block.spacing > 0.0 ? float(block.spacing) : 2.f * m_config.particleRadius;
    std::size_t added = 0;
    const float lo[3] = {float(block.min[0]), float(block.min[1]), float(block.min[2])};
    const float hi[3] = {float(block.max[0]), float(block.max[1]), float(block.max[2])};
    // Particle centres sit half a spacing inside the box, so the block's volume is n (2r)^3.
    // the counts as doubles first: a block wider than a long counts (a corner past float's range,
    // from a caller that did not go through the scene's bounds) is refused, not converted
    double count[3];
    for (int a = 0; a < 3; ++a)  // (a NaN counts 0; past the limit, the limit and one)
        count[a] = std::min(std::max(0.0, std::floor(double((hi[a] - lo[a]) / s + 1e-4f))),
                            double(m_config.maxParticles) + 1.0);
    const double total = count[0] * count[1] * count[2];
    if (!(total + double(m_particles.size()) <= double(m_config.maxParticles)))
        throw InputError(name + ": holds " + fmt(total) + " particles at spacing " + fmtFloat(s) +
                         " m, more than the limit of " + fmt(double(m_config.maxParticles)) +
                         "; use a larger fluid.particle_radius or a smaller block");
    const long nx = long(count[0]), ny = long(count[1]), nz = long(count[2]);
    const WallBox& box = m_config.box;
    std::size_t outsideBox = 0;
    m_particles.reserve(m_particles.size() + std::size_t(total));
    for (long j = 0; j < ny; ++j)
        for (long k = 0; k < nz; ++k)
            for (long i = 0; i < nx; ++i) {
                const float px = lo[0] + (float(i) + 0.5f) * s;
                const float py = lo[1] + (float(j) + 0.5f) * s;
                const float pz = lo[2] + (float(k) + 0.5f) * s;
                if (m_terrain) {
                    float ground;
                    if (!m_terrain->sample(px, pz, ground) || py < ground + m_config.particleRadius) continue;
                }
                if (box.enabled && (px < box.min[0] || px > box.max[0] || py < box.min[1] || py > box.max[1] ||
                                    pz < box.min[2] || pz > box.max[2])) {
                    // behind a wall: the guard would stack every such particle on the wall's
                    // plane (a block half outside a tank went to 105 rho0, then to NaN)
                    ++outsideBox;
                    continue;
                }
                m_particles.push(px, py, pz, float(block.velocity[0]), float(block.velocity[1]),
                                 float(block.velocity[2]), float(m_counters.simTime), m_nextId++);
                // a block's own speed counts as height: v^2 / 2g above it
                const double v2 = block.velocity[0] * block.velocity[0] + block.velocity[1] * block.velocity[1] +
                                  block.velocity[2] * block.velocity[2];
                m_highestTop = std::max(m_highestTop, double(py) + (m_config.solver.gravity > 0.f
                                                                        ? v2 / (2.0 * m_config.solver.gravity) : 0.0));
                ++added;
            }
    if (added == 0)
        throw InputError(name + ": no particle fits (the block is thinner than one spacing " + fmtFloat(s) +
                         (box.enabled ? " m, lies outside the box" : " m") + ", or lies inside the terrain or over nodata)");
    if (outsideBox > 0)
        m_notes.push_back(name + ": " + std::to_string(outsideBox) + " of its particles lie outside the box (" +
                          fmtFloat(box.min[0]) + " .. " + fmtFloat(box.max[0]) + ", " + fmtFloat(box.min[1]) + " .. " +
                          fmtFloat(box.max[1]) + ", " + fmtFloat(box.min[2]) + " .. " + fmtFloat(box.max[2]) +
                          " m) and are left out; " + std::to_string(added) + " are placed");
    m_counters.emitted += added;
    m_counters.emittedVolume += double(added) * particleVolume();
    return added;
}

void Simulation::reset() {
    m_particles.clear();
    const std::uint32_t keepNotes = m_notedKeys;
    m_counters = SimulationCounters{};
    m_notedKeys = keepNotes;
    m_highestTop = -1.0e30;
    m_lastDt = 0.0;
    m_nextId = 0;
    for (Emitter& e : m_sources) {
        e.owedVolume = 0.0;
        e.emittedVolume = 0.0;
        e.emittedParticles = 0;
    }
}

void Simulation::advance(double frameDt) {
    double remaining = frameDt;
    int substeps = 0;
    // A frame ends within a millionth of its length: float round-off never adds a sliver step.
    while (remaining > 1e-9 * frameDt) {
        if (stopRequested()) break;  // Ctrl-C: the state after the last whole step is kept
        remaining -= step(remaining);
        if (++substeps >= m_config.maxSubstepsPerFrame && remaining > 1e-9 * frameDt) {
            ++m_counters.framesCut;
            noteOnce(kNoteFrameCut, "a frame needed more than " + std::to_string(m_config.maxSubstepsPerFrame) +
                                        " sub-steps (dt " + fmt(m_counters.dtMin) +
                                        " s); frames are cut there, so simulated time runs slower than frames");
            break;
        }
    }
}

double Simulation::step(double dtLimit) {
    Particles& p = m_particles;
    const double t0 = m_counters.simTime;
    double dt = std::min(dtLimit, m_config.maxDt);
    StepLimit limit = dtLimit < m_config.maxDt ? StepLimit::Frame : StepLimit::MaxDt;

    if (!p.empty()) {
        buildNeighbors();
        if (m_solver->asDfsph()) {
            stepDfsph(dtLimit, dt, limit);
        } else {
        m_solver->computeAccelerations(p, m_neighbors, m_ms);
        dropGhosts();
        if (m_terrain || m_config.box.enabled) {
            ScopedTimer timer(m_ms.terrain);
            // the step is not chosen yet: the friction's stop bound takes the longest it can be
            ContactParams cp = m_contact.params();
            cp.step = float(std::min(m_config.maxDt, double(m_contact.stableDt())));
            setColumnDepths(p, cp);
            m_contact.applyRebound(m_terrain.get(), m_walls, p, cp);
        }

        ScopedTimer timer(m_ms.integrate);
        const Index n = Index(p.size());
        float v2max = 0.f, a2max = 0.f, rhoMax = 0.f;
#pragma omp parallel for schedule(static) reduction(max : v2max, a2max, rhoMax) if (n >= 4096)
        for (Index i = 0; i < n; ++i) {
            const float v2 = p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i];
            const float a2 = p.ax[i] * p.ax[i] + p.ay[i] * p.ay[i] + p.az[i] * p.az[i];
            if (std::isfinite(v2)) v2max = std::max(v2max, v2);
            if (std::isfinite(a2)) a2max = std::max(a2max, a2);
            if (std::isfinite(p.density[i])) rhoMax = std::max(rhoMax, p.density[i]);
        }
        const double vmax = std::sqrt(double(v2max)), amax = std::sqrt(double(a2max));
        m_counters.maxSpeed = std::max(m_counters.maxSpeed, vmax);
        if (vmax > 2.0 * m_config.soundSpeed)
            // Weak compressibility assumes |v| << c; a flow this fast is an explosion of stored
            // pressure (a compressed start, an absurd EOS), not water: say so once.
            noteOnce(kNoteSupersonic, "particles reached " + fmt(vmax) + " m/s, more than twice the sound speed " +
                                          fmt(m_config.soundSpeed) + " m/s: the fluid is far from equilibrium "
                                          "(a compressed start?); the flow is not physical");
        m_counters.maxDensityRatio =
            std::max(m_counters.maxDensityRatio, double(rhoMax) / m_config.solver.restDensity);

        const WcsphStepChoice choice = chooseWcsphStep(
            m_config, dtLimit, vmax, amax,
            m_terrain || m_config.box.enabled ? double(m_contact.stableDt()) : std::numeric_limits<double>::infinity());
        dt = choice.dt;
        limit = choice.limit;
        const float aCap = choice.accelerationCap;
        if (limit == StepLimit::Floor)
            noteOnce(kNoteFloor, "the stable step fell below time floor " + fmt(m_config.dtFloor) +
                                     " s (sound speed " + fmt(m_config.soundSpeed) +
                                     " m/s); accelerations are clamped there");
        // Symplectic Euler: v(t+dt) = v + a dt, x(t+dt) = x + v(t+dt) dt.
        const float fdt = float(dt);
        std::uint64_t clamps = 0, speedClamps = 0;
        const float vCap = float(kSpeedCapOverFreeFall * freeFallSpeed()), vCap2 = vCap * vCap;
#pragma omp parallel for schedule(static) reduction(+ : clamps, speedClamps) if (n >= 4096)
        for (Index i = 0; i < n; ++i) {
            float ax = p.ax[i], ay = p.ay[i], az = p.az[i];
            const float a2 = ax * ax + ay * ay + az * az;
            if (a2 > aCap * aCap) {
                const float f = aCap / std::sqrt(a2);
                ax *= f;
                ay *= f;
                az *= f;
                ++clamps;
            }
            p.vx[i] += ax * fdt;
            p.vy[i] += ay * fdt;
            p.vz[i] += az * fdt;
            const float v2 = p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i];
            if (v2 > vCap2) {  // faster than free fall over the scene: stored compression, not water
                const float f = vCap / std::sqrt(v2);
                p.vx[i] *= f;
                p.vy[i] *= f;
                p.vz[i] *= f;
                ++speedClamps;
            }
            p.x[i] += p.vx[i] * fdt;
            p.y[i] += p.vy[i] * fdt;
            p.z[i] += p.vz[i] * fdt;
        }
        m_counters.accelerationClamps += clamps;
        noteSpeedClamps(speedClamps, vCap);
        }
    }
    if (p.empty()) {
        // Nothing moves: the step is only bounded by the frame and max_dt (sources still run).
        if (dt > m_config.maxDt) dt = m_config.maxDt;
    }

    wrapPeriodic();
    if (!p.empty() && (m_terrain || m_config.box.enabled)) {
        ScopedTimer timer(m_ms.terrain);
        m_counters.guardCorrections += m_contact.guard(m_terrain.get(), m_walls, p);
        m_counters.belowTerrain += m_contact.countBelow(m_terrain.get(), m_walls, p);
    }
    removeLost();
    {
        ScopedTimer timer(m_ms.emit);
        emit(t0, t0 + dt);
    }
    m_counters.countStep(t0, dt, limit);
    m_lastDt = dt;
    return dt;
}

void Simulation::buildNeighbors() {
    Particles& p = m_particles;
    ScopedTimer timer(m_ms.neighbors);
    const float h = m_config.solver.supportRadius;
    m_neighbors.build(p, h);
    if (m_neighbors.canReorder() && m_config.reorderEvery > 0 &&
        m_counters.steps % std::uint64_t(m_config.reorderEvery) == 0) {
        // Permute every particle array into cell order (CompactNSearch's z-sort idea with
        // the grid's own order): neighbours become neighbours in memory.
        p.permute(m_neighbors.sortedOrder());
        m_neighbors.markReordered(p);
    }
    m_realCount = p.size();
    if (m_config.periodicAxis < 0) return;
    // The ghosts go after the real particles (the reorder above sorted those alone) and the
    // grid is built again over both: the slot passes then find a ghost like any neighbour and
    // read its values from its source (Solver::setGhosts), so they need no minimum image.
    appendPeriodicGhosts(p, m_config.periodicAxis, m_config.periodicMin, m_config.periodicMax, h, m_ghostSource);
    m_solver->setGhosts(m_realCount, &m_ghostSource);
    m_neighbors.build(p, h);
}

void Simulation::dropGhosts() {
    if (m_config.periodicAxis < 0 || m_particles.size() == m_realCount) return;
    m_particles.resize(m_realCount);
}

void Simulation::wrapPeriodic() {
    if (m_config.periodicAxis < 0) return;
    std::vector<float>& c = m_config.periodicAxis == 0 ? m_particles.x
                            : m_config.periodicAxis == 1 ? m_particles.y : m_particles.z;
    const float lo = m_config.periodicMin, hi = m_config.periodicMax, L = hi - lo;
    for (float& v : c) {
        if (v >= hi) v -= L;
        else if (v < lo) v += L;
        if (!(v < hi)) v = lo;  // float rounding of lo - tiny + L
    }
}

double Simulation::freeFallSpeed() {
    // The free fall from the highest point where water entered the scene (a block's top, a
    // nozzle's top layer: water flung up later must not raise its own bound) to the lowest
    // ground or tank floor, at least a one-spacing fall under Earth's
    // gravity, or a nozzle's exit speed. A scale taken from the present speed would feed on
    // itself (a compressed dfsph start reached 5.6 km/s with one).
    const GridGeometry& geo = m_neighbors.geometry();
    const double s = 2.0 * m_config.particleRadius, g = std::max(0.f, m_config.solver.gravity);
    if (m_highestTop < -1.0e29) m_highestTop = double(geo.minY) + double(geo.dimY) * geo.cellSize;
    const double floorY = m_terrain ? double(m_terrain->minHeight())
                          : m_config.box.enabled ? double(m_config.box.min[1]) : double(geo.minY);
    double v = std::max(std::sqrt(2.0 * g * std::max(s, m_highestTop - floorY)), std::sqrt(9.81 * s));
    for (const Emitter& e : m_sources) v = std::max(v, double(e.exitSpeed));
    return v;
}

void Simulation::stepDfsph(double dtLimit, double& dt, StepLimit& limit) {
    Particles& p = m_particles;
    DfsphSolver& df = *m_solver->asDfsph();
    const CountingSortGrid* grid = nullptr;
    m_neighbors.dispatch([&](const auto& gr) {
        if constexpr (std::is_same_v<std::decay_t<decltype(gr)>, CountingSortGrid>) grid = &gr;
    });
    const Heightfield* terrain = m_terrain.get();
    df.prepare(p, *grid, terrain, m_walls, m_ms);
    m_counters.maxDensityRatio = std::max(m_counters.maxDensityRatio, double(df.maxDensityRatio()));

    const double dtGravity = dfsphGravityStep(m_config);
    const double dtGuess = m_lastDt > 0.0 ? m_lastDt : std::min(dt, dtGravity);
    // corrections never move water faster than it could move at all (freeFallSpeed())
    const double speedScale = freeFallSpeed();
    const DfsphSolveStats div = df.solveDivergence(dtGuess, speedScale, m_ms);

    const double vmax = df.maxSpeed();
    const bool walls = terrain || m_config.box.enabled;
    const DfsphStepChoice choice =
        chooseDfsphStep(m_config, dtLimit, vmax, df.viscousStableDt(),
                        walls && !m_config.contactFollowsStep ? double(m_contact.stableDt())
                                                              : std::numeric_limits<double>::infinity());
    dt = choice.dt;
    limit = choice.limit;
    if (limit == StepLimit::Floor)
        noteOnce(kNoteFloor, "the stable step fell below time floor " + fmt(m_config.dtFloor) + " s (speed " +
                                 fmt(vmax) + " m/s)");

    df.addNonPressure(dt, m_ms);
    const DfsphSolveStats dens = df.solveDensity(dt, speedScale, m_ms);
    if (dens.rateLimited)
        noteOnce(kNoteRateLimit, "density errors larger than one step may remove (a compressed start, or steps "
                                 "cut short) are corrected over several steps, so no correction moves water "
                                 "faster than the free fall over the scene, " + fmt3(speedScale) + " m/s");
    m_counters.densityIterations += std::uint64_t(dens.iterations);
    m_counters.divergenceIterations += std::uint64_t(div.iterations);
    m_counters.densityErrorSum += dens.error;
    m_counters.densityErrorMax = std::max(m_counters.densityErrorMax, double(dens.error));
    if (dens.capped || div.capped) {
        ++m_counters.iterationCaps;
        noteOnce(kNoteIterations, std::string("the DFSPH ") + (dens.capped ? "density" : "divergence") +
                                      " solve stopped at fluid.max_iterations = " +
                                      std::to_string(m_config.solver.maxIterations) + " with its average error " +
                                      fmt3(100.0 * (dens.capped ? dens.error : div.error)) + " % above the bound " +
                                      fmt3(100.0 * (dens.capped ? m_config.solver.maxDensityError
                                                               : m_config.solver.maxDivergenceError)) +
                                      " %; the step went on (raise fluid.max_iterations or lower time.cfl)");
    }
    df.finish(p);
    dropGhosts();

    // the rebound of eq. (4.2), as a last line of defence, then positions (symplectic Euler)
    const Index n = Index(p.size());
    const float fdt = float(dt);
    if (walls) {
        ScopedTimer timer(m_ms.terrain);
        std::fill(p.ax.begin(), p.ax.end(), 0.f);
        std::fill(p.ay.begin(), p.ay.end(), 0.f);
        std::fill(p.az.begin(), p.az.end(), 0.f);
        ContactParams cp = m_contact.params();
        dfsphStepContact(m_config, fdt, cp.kStiff, cp.kDamp);
        cp.step = fdt;
        setColumnDepths(p, cp);
        m_contact.applyRebound(terrain, m_walls, p, cp);
    }
    ScopedTimer timer(m_ms.integrate);
    // No water is let go faster than kSpeedCapOverFreeFall x the free fall over the scene: the
    // Jacobi solves are not exact projections, and an impact (a block dropped 100 m, 44 m/s)
    // threw splashes at twice its speed. Such a particle is slowed to the cap, counted, noted.
    const float vCap = float(kSpeedCapOverFreeFall * speedScale), vCap2 = vCap * vCap;
    std::uint64_t clamps = 0;
    float v2max = 0.f;  // the speeds the step leaves (what max_speed_m_s reports)
#pragma omp parallel for schedule(static) reduction(+ : clamps) reduction(max : v2max) if (n >= 4096)
    for (Index i = 0; i < n; ++i) {
        if (walls) {
            p.vx[i] += p.ax[i] * fdt;
            p.vy[i] += p.ay[i] * fdt;
            p.vz[i] += p.az[i] * fdt;
        }
        const float v2 = p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i];
        if (v2 > vCap2) {
            const float f = vCap / std::sqrt(v2);
            p.vx[i] *= f;
            p.vy[i] *= f;
            p.vz[i] *= f;
            ++clamps;
        }
        v2max = std::max(v2max, std::min(v2, vCap2));
        p.x[i] += p.vx[i] * fdt;
        p.y[i] += p.vy[i] * fdt;
        p.z[i] += p.vz[i] * fdt;
    }
    if (std::isfinite(v2max)) m_counters.maxSpeed = std::max(m_counters.maxSpeed, std::sqrt(double(v2max)));
    noteSpeedClamps(clamps, vCap);
}

void Simulation::noteSpeedClamps(std::uint64_t clamps, double bound) {
    if (!clamps) return;
    m_counters.speedClamps += clamps;
    noteOnce(kNoteSpeedClamp, "particles faster than 1.5 x the free fall over the scene (" + fmt3(bound) +
                                  " m/s) were slowed to it (an impact, or a compressed start releasing its pressure)");
}

void Simulation::removeLost() {
    Particles& p = m_particles;
    const Index n = Index(p.size());
    if (n == 0) return;
    m_removeMask.assign(std::size_t(n), 0);
    std::uint64_t nan = 0, outside = 0, nodata = 0;
    const Heightfield* hf = m_terrain.get();
    const float killY = m_killY;
#pragma omp parallel for schedule(static) reduction(+ : nan, outside, nodata) if (n >= 4096)
    for (Index i = 0; i < n; ++i) {
        const float x = p.x[i], y = p.y[i], z = p.z[i];
        if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) || !std::isfinite(p.vx[i]) ||
            !std::isfinite(p.vy[i]) || !std::isfinite(p.vz[i])) {
            m_removeMask[i] = 1;
            ++nan;
            continue;
        }
        if (y < killY) {
            m_removeMask[i] = 1;
            ++outside;
            continue;
        }
        if (hf) {
            float ground;
            if (!hf->inside(x, z)) {
                m_removeMask[i] = 1;
                ++outside;
            } else if (!hf->sample(x, z, ground)) {
                m_removeMask[i] = 1;  // a nodata hole: no ground, the water drains out
                ++nodata;
            }
        }
    }
    if (nan + outside + nodata == 0) return;
    p.removeMarked(m_removeMask);
    m_counters.nanParticles += nan;
    m_counters.removedOutside += outside;
    m_counters.removedNodata += nodata;
    if (nan)
        noteOnce(kNoteNan, std::to_string(nan) + " particle(s) had a non-finite state and were removed");
}

void Simulation::setColumnDepths(const Particles& p, ContactParams& cp) {
    if (!m_terrain || !m_config.contact.bed.enabled || !m_config.contact.bed.manning) return;
    const bool grad = m_config.contact.bed.columnPressure;
    columnDepths(p, 2.f * m_config.particleRadius, double(particleVolume()), m_columnDepth, m_columnTable,
                 grad ? &m_columnGradX : nullptr, grad ? &m_columnGradZ : nullptr);
    cp.columnDepth = m_columnDepth.data();
    if (grad) {
        cp.columnGradX = m_columnGradX.data();
        cp.columnGradZ = m_columnGradZ.data();
    }
}

const Simulation::EmitIndex* Simulation::emitIndex(float s) {
    // a few sources: a scan of every particle per layer costs less than sorting them all each step
    if (m_sources.size() < kEmitIndexSources) return nullptr;
    EmitIndex& x = m_emitIndex;
    if (!x.built) {
        // cells as wide as the widest nozzle and its margin: a nozzle's columns reach at most two
        // cells along each axis
        float widest = 0.f;
        for (const Emitter& o : m_sources) widest = std::max(widest, float(o.nozzle) * s);
        x.cell = std::max(widest + 2.f * s, s);
        const Particles& p = m_particles;
        x.sorted.resize(p.size());  // (a particle count fits 32 bits: maxParticles)
        for (std::size_t i = 0; i < p.size(); ++i)
            x.sorted[i] = {x.keyAt(p.x[i], p.z[i]), std::uint32_t(i)};
        std::sort(x.sorted.begin(), x.sorted.end());
        x.fresh.clear();
        x.built = true;
    }
    return &x;
}

void Simulation::emit(double t0, double t1) {
    m_emitIndex.built = false;  // the particles moved since the last emission
    for (Emitter& e : m_sources) {
        const double due = e.scheduledVolume(t0, t1);
        if (due <= 0.0) continue;
        e.owedVolume += due;
        m_counters.scheduledVolume += due;
        const double s = 2.0 * m_config.particleRadius, particle = s * s * s;
        // Every layer leaves particle by particle as its volume comes due, its columns centre-most
        // first, each particle on top of what stands in its own column: the inflow is as steady
        // as the particles allow, as a flood model's inlet adds Q dt each step. Whole layers at
        // once would leave a disc of a DEM cell (317 columns) as one sheet every 6.3 s at the
        // default discharge, and a sheet one particle thick runs down a slope as scattered
        // drops. A step that owes more than the layer under way finishes it and stacks the next
        // on top. When the release is over within this step the rest of what is owed leaves as
        // the nearest whole number of particles, not never: the volume balance stays within half
        // a particle.
        const bool last = t1 >= e.scheduleEnd();
        const double owed = e.owedVolume / particle;
        const std::size_t free =
            m_config.maxParticles > m_particles.size() ? m_config.maxParticles - m_particles.size() : 0;
        const double wanted = std::max(0.0, last ? std::round(owed) : std::floor(owed + 1e-9));
        std::size_t k = std::size_t(std::min(wanted, double(free)));
        const std::size_t perLayer = e.columns();  // >= 1: a disc holds its centre's column
        if (perLayer == 0) continue;
        if (wanted > double(k)) {
            // the rest of this step's particles are not owed any more; counted in layers
            const double dropped = wanted - double(k);
            const double layers = std::ceil(dropped / double(perLayer));  // (a count, never past 2^64)
            m_counters.emissionCapped += layers < 1.8e19 ? std::uint64_t(layers) : std::numeric_limits<std::uint64_t>::max();
            noteOnce(kNoteCapParticles, "the particle limit (" + std::to_string(m_config.maxParticles) +
                                            ") is reached: sources stop emitting");
            e.owedVolume -= dropped * particle;
        }
        e.owedVolume -= double(k) * particle;
        if (last) e.owedVolume = 0.0;  // under half a particle: nothing is owed any more
        // the rest of the layer under way, then the next ones, each on top of the last
        std::size_t under = std::size_t(e.emittedParticles % perLayer);
        while (k > 0) {
            const std::size_t m = std::min(k, perLayer - under);
            emitLayerPart(e, under, m);
            k -= m;
            under = 0;
        }
    }
}

std::vector<int> Simulation::centreMostColumns(const Emitter& e) {
    const int n = e.nozzle;
    std::vector<std::pair<float, int>> order;
    for (int k = 0; k < n * n; ++k) {
        if (!e.hasColumn(k / n, k % n)) continue;
        const float da = float(k / n) - 0.5f * float(n - 1), db = float(k % n) - 0.5f * float(n - 1);
        order.push_back({da * da + db * db, k});
    }
    std::stable_sort(order.begin(), order.end(), [](const auto& u, const auto& v) { return u.first < v.first; });
    std::vector<int> k;
    for (const auto& o : order) k.push_back(o.second);
    return k;
}

void Simulation::columnStarts(const Emitter& e) {
    // A disc follows the ground: each column starts one spacing above its own ground (or at the
    // source's elevation), on top of the water already standing in it. Over a disc of a DEM
    // cell's radius the ground varies by metres; the square nozzle's single level (its highest
    // ground) would drop the valley's columns from the ridge's height. The square nozzle keeps
    // that single level: it stands for a pipe's mouth, not for an inlet over the ground.
    const Particles& p = m_particles;
    const int n = e.nozzle;
    const float s = 2.f * m_config.particleRadius, half = 0.5f * float(n - 1) * s;
    if (e.columnGround.size() != std::size_t(n) * std::size_t(n)) {
        const float floor0 = m_config.box.enabled ? m_config.box.min[1] : 0.f;
        e.columnGround.assign(std::size_t(n) * std::size_t(n), floor0 + s);
        for (int a = 0; a < n; ++a)
            for (int b = 0; b < n; ++b) {
                float g;
                float& base = e.columnGround[std::size_t(a) * std::size_t(n) + std::size_t(b)];
                if (!std::isnan(e.elevation))
                    base = e.elevation;
                else if (m_terrain && m_terrain->sample(e.x - half + float(a) * s, e.z - half + float(b) * s, g))
                    base = g + s;
            }
        if (e.mask.empty()) {
            const float level = *std::max_element(e.columnGround.begin(), e.columnGround.end());
            std::fill(e.columnGround.begin(), e.columnGround.end(), level);
        }
    }
    const std::vector<float>& base = e.columnGround;
    m_columnY = base;
    // The particles near the nozzle: with many sources, the step's index of the particles by
    // coarse cell (emitIndex), those there when the step's emission began and those emitted
    // since; with a few, every particle is scanned. The blocking
    // below is a maximum over them, so which are visited, in what order, changes nothing but the
    // cost: all particles for every source made a layer of 10 000 sources O(particles x sources).
    const EmitIndex* index = emitIndex(s);
    // A water particle blocks every column whose centre is closer than a spacing s to it, not
    // only the column it rounds to: particles drift off the emission lattice, and a new one
    // started beside a drifted one at less than s would be pushed out by the pressure of a
    // compressed pair (the spray the crater's pool showed, 1.42 rho0 and 31 m/s). So a column
    // starts at sqrt(s^2 - d^2) above each such particle (d: the horizontal distance), at least
    // s from all of them.
    const Index count = Index(p.size());
    const float s2 = s * s;
    auto block = [&](Index i) {
        const float fa = (p.x[i] - (e.x - half)) / s, fb = (p.z[i] - (e.z - half)) / s;
        if (fa < -1.f || fb < -1.f || fa > float(n) || fb > float(n)) return;
        const long a0 = std::lround(fa), b0 = std::lround(fb);
        for (long a = a0 - 1; a <= a0 + 1; ++a)
            for (long b = b0 - 1; b <= b0 + 1; ++b) {
                if (a < 0 || b < 0 || a >= n || b >= n) continue;
                const std::size_t k = std::size_t(a) * std::size_t(n) + std::size_t(b);
                if (p.y[i] < base[k] - s) continue;
                const float dx = (fa - float(a)) * s, dz = (fb - float(b)) * s, d2 = dx * dx + dz * dz;
                if (d2 >= s2) continue;
                m_columnY[k] = std::max(m_columnY[k], p.y[i] + std::sqrt(s2 - d2));
            }
    };
    if (!index) {
        for (Index i = 0; i < count; ++i) block(i);
        return;
    }
    const std::int64_t a0 = index->cellOf(e.x - half - s), a1 = index->cellOf(e.x + half + s);
    const std::int64_t b0 = index->cellOf(e.z - half - s), b1 = index->cellOf(e.z + half + s);
    for (std::int64_t a = a0; a <= a1; ++a)
        for (std::int64_t b = b0; b <= b1; ++b) {
            const std::uint64_t key = EmitIndex::key(a, b);
            const auto& sorted = index->sorted;
            for (auto it = std::lower_bound(sorted.begin(), sorted.end(), std::make_pair(key, std::uint32_t(0)));
                 it != sorted.end() && it->first == key; ++it)
                block(Index(it->second));
            if (auto f = index->fresh.find(key); f != index->fresh.end())  // emitted since the index was made
                for (std::uint32_t i : f->second) block(Index(i));
        }
}

void Simulation::emitLayerPart(Emitter& e, std::size_t first, std::size_t count) {
    Particles& p = m_particles;
    const int n = e.nozzle;
    const float r = m_config.particleRadius, s = 2.f * r;
    const float half = 0.5f * float(n - 1) * s;
    // The nozzle's columns, centre-most first: a layer under way fills from the centre out.
    const std::vector<int>& order = e.columnOrder;
    columnStarts(e);  // m_columnY: each column's start height on its ground or on the water in it
    const float t = float(m_counters.simTime);
    // geometric growth: an exact reserve per call copied every array at every source's every
    // emission (10 000 sources from a layer spent most of a step in the copies)
    if (p.x.capacity() < p.size() + count) p.reserve(std::max(p.size() + count, p.x.capacity() + p.x.capacity() / 2));
    for (std::size_t q = first; q < first + count && q < order.size(); ++q) {
        const int k = order[q], a = k / n, b = k % n;
        const float py = m_columnY[std::size_t(k)];
        m_highestTop = std::max(m_highestTop, double(py) + s);
        const std::size_t i = p.push(e.x - half + float(a) * s, py, e.z - half + float(b) * s, 0.f, -e.exitSpeed, 0.f, t, m_nextId++);
        if (m_emitIndex.built)  // the next sources' columns see it (emitIndex)
            m_emitIndex.fresh[m_emitIndex.keyAt(p.x[i], p.z[i])].push_back(std::uint32_t(i));
    }
    e.emittedParticles += count;
    e.emittedVolume += double(count) * particleVolume();
    m_counters.emitted += count;
    m_counters.emittedVolume += double(count) * particleVolume();
}

Particles Simulation::emitBeside(const Particles& nearby, std::size_t elsewhere, double t0, double t1) {
    // emit() reads the particles only to stack new ones on water in a nozzle's columns, and
    // their count against the limit: the limit lowered by those kept elsewhere leaves it the
    // same room as step() has
    m_particles = nearby;
    const std::size_t limit = m_config.maxParticles;
    m_config.maxParticles = limit > elsewhere ? limit - elsewhere : 0;
    m_counters.simTime = t0;  // the birth time of what leaves
    emit(t0, t1);
    m_config.maxParticles = limit;
    Particles out;
    const std::size_t first = nearby.size(), n = m_particles.size();
    out.reserve(n - first);
    for (std::size_t i = first; i < n; ++i)
        out.push(m_particles.x[i], m_particles.y[i], m_particles.z[i], m_particles.vx[i], m_particles.vy[i],
                 m_particles.vz[i], m_particles.wetTime[i], m_particles.id[i]);
    m_particles.clear();
    return out;
}

void Simulation::loadState(const Particles& p, const SimulationCounters& c) {
    m_particles = p;
    m_counters = c;
}

}  // namespace gisfluid
