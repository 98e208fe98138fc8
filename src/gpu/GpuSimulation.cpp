#include "gisfluid/gpu/GpuSimulation.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string_view>
#include <vector>

namespace gisfluid::gpu {
namespace {

// Simulation.cpp's kSpeedCapOverFreeFall: no water faster than 1.5 x the free fall over the scene.
constexpr double kSpeedCapOverFreeFall = 1.5;

/// What the GPU path cannot run yet is refused before anything is compiled.
const SimulationConfig& supported(const SimulationConfig& c) {
    if (!GpuSimulation::runsMethod(c.solver.method))
        throw GpuError("the gpu device runs fluid.method wcsph and dfsph only, not '" + c.solver.method +
                       "': run it on the cpu device");
    return c;
}

/// The contact's rebound and guard (GpuContact); its bed is GpuBedFriction's.
ContactParams withoutBed(ContactParams p) {
    p.bed.enabled = false;
    return p;
}

// the compaction's bindings (compact.glsl) and the inlets' boxes (box_flag.comp)
constexpr GLuint kKeep = 26, kOffsets = 27, kSrc = 28, kDst = 29, kFlagCounts = 30, kBoxes = 31;

float bitsToFloat(std::uint32_t b) {
    float f;
    static_assert(sizeof f == sizeof b);
    std::memcpy(&f, &b, sizeof f);
    return f;
}

}  // namespace

GpuSimulation::GpuSimulation(ComputeContext& ctx, const SimulationConfig& config,
                             std::shared_ptr<const Heightfield> terrain)
    : GpuSimulation(ctx, config, std::move(terrain), static_cast<Simulation*>(nullptr)) {}

GpuSimulation::GpuSimulation(ComputeContext& ctx, const SimulationConfig& config,
                             std::shared_ptr<const Heightfield> terrain, Simulation& host)
    : GpuSimulation(ctx, config, std::move(terrain), &host) {}

GpuSimulation::GpuSimulation(ComputeContext& ctx, const SimulationConfig& config,
                             std::shared_ptr<const Heightfield> terrain, Simulation* host)
    : m_ctx(ctx), m_config(supported(config)), m_terrain(std::move(terrain)), m_cpuContact(m_config.contact),
      m_wcsph(ctx, m_config.solver, m_terrain.get(), m_config.box),
      m_contact(ctx, withoutBed(m_config.contact), m_terrain.get(), m_config.box),
      m_max(ctx.gl(), "step_max.comp"), m_integrate(ctx.gl(), "integrate.comp"), m_stepMax(ctx.gl()),
      m_hostSim(host), m_heights(ctx.gl(), m_terrain.get()),
      m_removeFlag(ctx.gl(), "remove_flag.comp"), m_boxFlag(ctx.gl(), "box_flag.comp"),
      m_compact(ctx.gl(), "compact.comp"), m_permute(ctx.gl(), "permute.comp"), m_scan(ctx.gl(), "compaction"), m_wet(ctx.gl()), m_id(ctx.gl()), m_flags(ctx.gl()),
      m_offsets(ctx.gl()), m_flagCounts(ctx.gl()), m_boxes(ctx.gl()), m_scratch(ctx.gl()),
      m_sample(ctx.gl(), "sample_positions.comp"), m_samples(ctx.gl()) {
    if (m_config.contact.bed.enabled)
        m_bed = std::make_unique<GpuBedFriction>(ctx, m_config.contact, m_terrain.get(), m_config.box, m_heights);
    if (m_config.solver.method == "dfsph")
        m_dfsph = std::make_unique<GpuDfsph>(ctx, m_config.solver, m_wcsph);
    m_stepMax.zero(8 * 4);
    m_flagCounts.zero(4 * 4);
    // Simulation's kill height: what falls this far below the lowest ground (or the tank's
    // floor) has left the domain
    const float h = m_config.solver.supportRadius;
    if (m_terrain) m_killY = m_terrain->minHeight() - 100.f * h;
    else if (m_config.box.enabled) m_killY = m_config.box.min[1] - 100.f * h;
    if (!m_hostSim) {
        m_ownHost = std::make_unique<Simulation>(m_config, m_terrain);
        m_hostSim = m_ownHost.get();
    } else {
        // the host's blocks (and their counts) are this run's start
        const SimulationCounters& c = m_hostSim->counters();
        m_counters.emitted = c.emitted;
        m_counters.emittedVolume = c.emittedVolume;
        m_counters.scheduledVolume = c.scheduledVolume;
        m_counters.emissionCapped = c.emissionCapped;
        takeHostParticles();
    }
    ctx.check("setting up the gpu simulation");
}

GpuSimulation::~GpuSimulation() = default;

std::size_t GpuSimulation::addBlock(const BlockSpec& block, const std::string& name) {
    // The CPU's own fill (lattice, terrain skipping, refusals), so both devices start alike.
    const SimulationCounters before = m_hostSim->counters();
    const std::size_t added = m_hostSim->addBlock(block, name);
    addEmissionCounts(before);
    takeHostParticles();
    return added;
}

void GpuSimulation::takeHostParticles() {
    append(m_hostSim->particles());
    m_hostSim->loadState(Particles{}, m_hostSim->counters());
}

void GpuSimulation::addEmissionCounts(const SimulationCounters& before) {
    const SimulationCounters& after = m_hostSim->counters();
    m_counters.emitted += after.emitted - before.emitted;
    m_counters.emittedVolume += after.emittedVolume - before.emittedVolume;
    m_counters.scheduledVolume += after.scheduledVolume - before.scheduledVolume;
    m_counters.emissionCapped += after.emissionCapped - before.emissionCapped;
}

void GpuSimulation::addParticles(const Particles& p) {
    if (p.empty()) return;
    Particles staged;
    staged.reserve(p.size());
    const float t = float(m_counters.simTime), g = m_config.solver.gravity;
    for (std::size_t i = 0; i < p.size(); ++i) {
        staged.push(p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i], t, m_nextId++);
        const double v2 = double(p.vx[i]) * p.vx[i] + double(p.vy[i]) * p.vy[i] + double(p.vz[i]) * p.vz[i];
        m_highestTop = std::max(m_highestTop, double(p.y[i]) + (g > 0.f ? v2 / (2.0 * g) : 0.0));
    }
    append(staged);
    m_counters.emitted += p.size();
    m_counters.emittedVolume += double(p.size()) * std::pow(2.0 * m_config.particleRadius, 3.0);
}

void GpuSimulation::append(const Particles& p) {
    if (p.empty()) return;
    const std::size_t n = m_n + p.size();
    m_wcsph.append(p);
    if (m_dfsph) m_dfsph->append(m_n, n);
    m_wet.grow(n * 4);
    m_id.grow(n * 4);
    m_wet.uploadAt(m_n, p.wetTime.data(), p.size());
    m_id.uploadAt(m_n, p.id.data(), p.size());
    for (std::size_t i = 0; i < p.size(); ++i) m_lowestAdded = std::min(m_lowestAdded, double(p.y[i]));
    m_n = n;
    m_ctx.check("appending particles");
}

void GpuSimulation::mirrorToHost() { m_hostSim->loadState(particles(), m_counters); }

std::vector<GpuBuffer*> GpuSimulation::particleBuffers() {
    std::vector<GpuBuffer*> b = m_wcsph.particleBuffers();
    b.push_back(&m_wet);
    b.push_back(&m_id);
    if (m_dfsph)
        for (GpuBuffer* w : m_dfsph->particleBuffers()) b.push_back(w);
    return b;
}

void GpuSimulation::scanFlags(std::size_t n) {
    m_offsets.reserve(n * 4);
    const GlApi& gl = m_ctx.gl();
    {
        const GpuProfiler::Scope timed(gl.profiler, "copy flags (compaction)");
        gl.MemoryBarrier(GL_ALL_BARRIER_BITS);
        gl.CopyNamedBufferSubData(m_flags.id(), m_offsets.id(), 0, 0, GLsizeiptr(n * 4));
        gl.MemoryBarrier(GL_ALL_BARRIER_BITS);
    }
    m_scan.run(m_offsets, unsigned(n));
}

void GpuSimulation::scatter(const GpuBuffer& src, GpuBuffer& dst, std::size_t n) {
    m_flags.bind(kKeep);
    m_offsets.bind(kOffsets);
    src.bind(kSrc);
    dst.bind(kDst);
    m_compact.set("n", unsigned(n));
    m_compact.run(unsigned(n));
}

void GpuSimulation::compact(std::size_t kept) {
    const std::size_t n = m_n;
    scanFlags(n);
    m_scratch.reserve(n * 4);
    const GlApi& gl = m_ctx.gl();
    for (GpuBuffer* b : particleBuffers()) {
        scatter(*b, m_scratch, n);
        const GpuProfiler::Scope timed(gl.profiler, "copy kept values (compaction)");
        gl.MemoryBarrier(GL_ALL_BARRIER_BITS);
        if (kept) gl.CopyNamedBufferSubData(m_scratch.id(), b->id(), 0, 0, GLsizeiptr(kept * 4));
        gl.MemoryBarrier(GL_ALL_BARRIER_BITS);
    }
    m_n = kept;
    m_wcsph.setSize(kept);
    m_ctx.check("the compaction");
}

void GpuSimulation::reorder() {
    if (m_n < 2) return;
    // Simulation::step's reorder (step() says when): the grid on the positions as they are,
    // then every array that carries a particle from step to step gathered into its slot order. The step's own build then finds
    // each cell's particles side by side (its atomics may still swap two within a cell).
    const std::size_t n = m_n;
    m_wcsph.rebuildGrid();
    m_wcsph.neighbors().bindGrid();
    m_scratch.reserve(n * 4);
    const GlApi& gl = m_ctx.gl();
    m_scratch.bind(kDst);
    m_permute.set("n", unsigned(n));
    for (GpuBuffer* b : particleBuffers()) {
        b->bind(kSrc);
        m_permute.run(unsigned(n));
        const GpuProfiler::Scope timed(gl.profiler, "copy permuted values (reorder)");
        gl.MemoryBarrier(GL_ALL_BARRIER_BITS);
        gl.CopyNamedBufferSubData(m_scratch.id(), b->id(), 0, 0, GLsizeiptr(n * 4));
        gl.MemoryBarrier(GL_ALL_BARRIER_BITS);
    }
    ++m_reorders;
    m_ctx.check("the reorder");
}

std::vector<std::vector<std::uint32_t>> GpuSimulation::particleArrays() {
    std::vector<std::vector<std::uint32_t>> out;
    m_ctx.gl().MemoryBarrier(GL_ALL_BARRIER_BITS);
    for (const GpuBuffer* b : particleBuffers()) b->download(out.emplace_back(), m_n);
    ++m_readbacks;
    m_ctx.check("reading the particle arrays");
    return out;
}

void GpuSimulation::startFlagPass() {
    m_wcsph.bindState();
    m_flags.reserve(m_n * 4);
    m_flags.bind(kKeep);
    const std::uint32_t zeros[4] = {0, 0, 0, 0};
    m_flagCounts.upload(zeros, 4);
    m_flagCounts.bind(kFlagCounts);
}

void GpuSimulation::removeLost() {
    if (m_n == 0) return;
    const unsigned n = unsigned(m_n);
    startFlagPass();
    m_heights.use(m_removeFlag);
    m_removeFlag.set("n", n);
    m_removeFlag.set("hasTerrain", m_terrain ? 1 : 0);
    m_removeFlag.set("killY", m_killY);
    m_removeFlag.set("extentX", m_terrain ? m_terrain->extentX() : 0.f);
    m_removeFlag.set("extentZ", m_terrain ? m_terrain->extentZ() : 0.f);
    m_removeFlag.run(n);
    std::vector<std::uint32_t> c;
    m_flagCounts.download(c, 3);  // the removal's one read-back a step: nan, outside, nodata
    const std::uint64_t removed = std::uint64_t(c[0]) + c[1] + c[2];
    if (removed == 0) return;
    compact(m_n - std::size_t(removed));
    m_counters.nanParticles += c[0];
    m_counters.removedOutside += c[1];
    m_counters.removedNodata += c[2];
}

bool GpuSimulation::emissionDue(double t0, double t1) const {
    // Simulation::emit's thresholds, one per source, met or passed: a particle leaves only when
    // one of them is (a whole particle's volume owed; at a release's end half of one, the
    // nearest whole number); a threshold a millionth lower never misses one.
    const double s = 2.0 * m_config.particleRadius, particle = s * s * s;
    for (const Emitter& e : m_hostSim->sources()) {
        const double due = e.scheduledVolume(t0, t1);
        if (due <= 0.0) continue;
        const double owed = e.owedVolume + due;
        const double threshold = t1 >= e.scheduleEnd() ? 0.5 * particle : particle;
        if (owed >= threshold * (1.0 - 1e-6)) return true;
    }
    return false;
}

Particles GpuSimulation::inletParticles() {
    // each source's columns and one spacing around (what the emission looks at), a hair wider
    std::vector<float> boxes;
    const float s = 2.f * m_config.particleRadius;
    for (const Emitter& e : m_hostSim->sources()) {
        const float half = 0.5f * float(e.nozzle - 1) * s, reach = half + s * 1.001f;
        boxes.insert(boxes.end(), {e.x - reach, e.x + reach, e.z - reach, e.z + reach});
    }
    const unsigned n = unsigned(m_n);
    startFlagPass();
    m_boxes.upload(boxes.data(), boxes.size());
    m_boxes.bind(kBoxes);
    m_boxFlag.set("n", n);
    m_boxFlag.set("boxCount", unsigned(boxes.size() / 4));
    m_boxFlag.run(n);
    std::vector<std::uint32_t> c;
    m_flagCounts.download(c, 1);
    Particles near;
    near.resize(c[0]);
    if (c[0] == 0) return near;
    scanFlags(m_n);
    m_scratch.reserve(m_n * 4);
    const std::vector<GpuBuffer*> pos = m_wcsph.particleBuffers();  // x, y, z first
    std::vector<float>* out[3] = {&near.x, &near.y, &near.z};
    for (int a = 0; a < 3; ++a) {
        scatter(*pos[std::size_t(a)], m_scratch, m_n);
        m_ctx.gl().MemoryBarrier(GL_ALL_BARRIER_BITS);
        m_scratch.download(*out[a], c[0]);
    }
    m_ctx.check("reading the inlets' particles");
    return near;
}

void GpuSimulation::emit(double t0, double t1) {
    if (m_hostSim->sources().empty()) return;
    const SimulationCounters before = m_hostSim->counters();
    const bool due = emissionDue(t0, t1);
    Particles near;
    if (due && m_n > 0) {
        near = inletParticles();
        ++m_nearbyReads;
    }
    const Particles out = m_hostSim->emitBeside(near, m_n - near.size(), t0, t1);
    addEmissionCounts(before);
    if (!due && !out.empty())
        throw std::logic_error("GpuSimulation: " + std::to_string(out.size()) +
                               " particles left a source in a step emissionDue() said none would");
    append(out);
}

void GpuSimulation::advance(double frameDt) {
    double remaining = frameDt;
    int substeps = 0;
    while (remaining > 1e-9 * frameDt) {
        remaining -= step(remaining);
        if (++substeps >= m_config.maxSubstepsPerFrame && remaining > 1e-9 * frameDt) {
            ++m_counters.framesCut;
            break;
        }
    }
}

double GpuSimulation::freeFallSpeed() const {
    // As Simulation::freeFallSpeed, with the lowest particle added standing in for the grid's
    // floor when there is neither terrain nor tank.
    const double s = 2.0 * m_config.particleRadius, g = std::max(0.f, m_config.solver.gravity);
    const double floorY = m_terrain ? double(m_terrain->minHeight())
                          : m_config.box.enabled ? double(m_config.box.min[1]) : m_lowestAdded;
    const double top = std::max(m_highestTop, m_hostSim->highestTop());  // blocks and nozzles: the host's
    double v = std::max(std::sqrt(2.0 * g * std::max(s, top - floorY)), std::sqrt(9.81 * s));
    for (const Emitter& e : m_hostSim->sources()) v = std::max(v, double(e.exitSpeed));
    return v;
}

double GpuSimulation::step(double dtLimit) {
    const double t0 = m_counters.simTime;
    double dt = std::min(dtLimit, m_config.maxDt);
    StepLimit limit = dtLimit < m_config.maxDt ? StepLimit::Frame : StepLimit::MaxDt;
    const bool walls = m_terrain || m_config.box.enabled;
    const unsigned n = unsigned(m_n);
    // Simulation's reorder: neighbors.reorder_every steps apart at least. While wcsph's neighbour
    // list holds its slots, it waits for the list's next build (a reorder sorts the particles
    // again, so the list would be made again on them: the settling column's builds fell from
    // 5 to 1 in 80 steps).
    const bool reorderDue = n > 1 && m_config.reorderEvery > 0 &&
                            (m_reorders == 0 || m_counters.steps >= m_lastReorder + std::uint64_t(m_config.reorderEvery));
    if (reorderDue && (m_dfsph || !m_wcsph.listHolds())) {
        reorder();
        m_lastReorder = m_counters.steps;
    }
    if (n > 0 && m_dfsph) {
        stepDfsph(dtLimit, dt, limit);
    } else if (n > 0) {
        m_wcsph.computeAccelerations();
        m_wcsph.bindState();
        if (walls) m_contact.applyRebound(m_n);
        // the bed's stop bound: the longest the step can be (it is not chosen yet), as on the CPU
        if (m_bed) m_bed->apply(m_n, float(std::min(m_config.maxDt, double(m_cpuContact.stableDt()))));

        // the one read-back of the step: the maxima dt needs
        const std::vector<std::uint32_t>& bits = readStepMax(n);  // the clamps: the integrations before this step
        const double vmax = std::sqrt(double(bitsToFloat(bits[0]))), amax = std::sqrt(double(bitsToFloat(bits[1])));
        m_counters.maxSpeed = std::max(m_counters.maxSpeed, vmax);
        m_counters.maxDensityRatio =
            std::max(m_counters.maxDensityRatio, double(bitsToFloat(bits[2])) / m_config.solver.restDensity);

        const WcsphStepChoice choice = chooseWcsphStep(
            m_config, dtLimit, vmax, amax,
            walls ? double(m_cpuContact.stableDt()) : std::numeric_limits<double>::infinity());
        dt = choice.dt;
        limit = choice.limit;
        const float aCap = choice.accelerationCap;
        const double vCap = kSpeedCapOverFreeFall * freeFallSpeed();
        m_integrate.set("n", n);
        m_integrate.set("dt", float(dt));
        m_integrate.set("aCap", aCap);
        m_integrate.set("vCap", float(vCap));
        m_integrate.run(n);
        if (walls) {
            const GuardCounts g = m_contact.guard(m_n);
            countGuard(g);
            if (g.corrected > 0) m_wcsph.invalidateList();  // the guard moves by more than v dt
        }
        // the neighbour list's bound for the next step: where a particle was at this step's
        // start (the largest displacement since the list, measured), plus this step's move:
        // symplectic Euler moves it by |v + a dt| dt, under the larger of the speeds and the cap
        if (m_wcsph.listInUse()) {
            const double moved = std::sqrt(double(bitsToFloat(bits[5])));
            const double v = std::min(vCap, vmax + std::min(amax, double(aCap)) * dt);
            m_wcsph.listMoved(moved + v * dt * (1.0 + 1e-4) + 1e-6 * double(m_config.solver.supportRadius));
        }
        m_ctx.check("the gpu step");
    } else if (dt > m_config.maxDt) {
        dt = m_config.maxDt;
    }
    removeLost();
    emit(t0, t0 + dt);
    m_counters.countStep(t0, dt, limit);
    m_lastDt = dt;
    return dt;
}

void GpuSimulation::stepDfsph(double dtLimit, double& dt, StepLimit& limit) {
    // Simulation::stepDfsph's order: prepare, the divergence solve at the last step's length,
    // the step from the corrected speeds, the non-pressure forces, the density solve, finish;
    // then the rebound as the last line of defence and the positions (symplectic Euler).
    GpuDfsph& df = *m_dfsph;
    const unsigned n = unsigned(m_n);
    const bool walls = m_terrain || m_config.box.enabled;
    df.prepare();
    const double dtGravity = dfsphGravityStep(m_config);
    const double dtGuess = m_lastDt > 0.0 ? m_lastDt : std::min(dt, dtGravity);
    // corrections never move water faster than it could move at all
    const double speedScale = freeFallSpeed();
    const DfsphSolveStats div = df.solveDivergence(dtGuess, speedScale);
    m_counters.maxDensityRatio = std::max(m_counters.maxDensityRatio, df.maxDensityRatio());
    const DfsphStepChoice choice = chooseDfsphStep(
        m_config, dtLimit, df.maxSpeed(), df.viscousStableDt(),
        walls && !m_config.contactFollowsStep ? double(m_cpuContact.stableDt())
                                              : std::numeric_limits<double>::infinity());
    dt = choice.dt;
    limit = choice.limit;
    df.addNonPressure(dt);
    const DfsphSolveStats dens = df.solveDensity(dt, speedScale);
    m_counters.densityIterations += std::uint64_t(dens.iterations);
    m_counters.divergenceIterations += std::uint64_t(div.iterations);
    m_counters.densityErrorSum += dens.error;
    m_counters.densityErrorMax = std::max(m_counters.densityErrorMax, double(dens.error));
    if (dens.capped || div.capped) ++m_counters.iterationCaps;
    df.finish();  // velocities back, accelerations zeroed

    const float fdt = float(dt);
    m_wcsph.bindState();
    if (walls) {
        float kStiff = m_config.contact.kStiff, kDamp = m_config.contact.kDamp;
        dfsphStepContact(m_config, fdt, kStiff, kDamp);
        m_contact.applyRebound(m_n, kStiff, kDamp);
        if (m_bed) m_bed->apply(m_n, fdt);
    }
    // no acceleration cap (the solve has none); the speeds cut at 1.5 x the free fall
    m_integrate.set("n", n);
    m_integrate.set("dt", fdt);
    m_integrate.set("aCap", std::numeric_limits<float>::infinity());
    m_integrate.set("vCap", float(kSpeedCapOverFreeFall * speedScale));
    m_integrate.run(n);
    // the speeds the step leaves (what max_speed_m_s reports) and the clamp counts
    const std::vector<std::uint32_t>& bits = readStepMax(n);
    m_counters.maxSpeed = std::max(m_counters.maxSpeed, std::sqrt(double(bitsToFloat(bits[0]))));
    if (walls) countGuard(m_contact.guard(m_n));
    m_ctx.check("the gpu dfsph step");
}

const char* GpuSimulation::stageOfPass(const std::string& pass) {
    const auto starts = [&](const char* prefix) { return pass.rfind(prefix, 0) == 0; };
    const auto ends = [&](std::string_view s) {
        return pass.size() >= s.size() && pass.compare(pass.size() - s.size(), s.size(), s) == 0;
    };
    if (starts("grid_") || ends("(grid)") || pass == "permute.comp" || ends("(reorder)") ||
        pass == "list_pairs.comp" || ends("(list)"))
        return "neighbors";
    if (pass == "density.comp" || pass == "dfsph_prepare.comp") return "density";
    if (pass == "wcsph_pressure.comp" || pass == "dfsph_residual.comp" || pass == "dfsph_reduce.comp" ||
        pass == "dfsph_velocity.comp" || pass == "dfsph_warm.comp" || pass == "dfsph_finish.comp")
        return "pressure";
    if (pass == "wcsph_forces.comp" || pass == "dfsph_viscosity.comp" || pass == "dfsph_kick.comp") return "forces";
    if (starts("contact_") || pass == "bed_friction.comp" || pass == "column_count.comp" ||
        pass == "remove_flag.comp" || pass == "compact.comp" || ends("(compaction)"))
        return "terrain";
    if (pass == "integrate.comp" || pass == "step_max.comp") return "integrate";
    if (pass == "box_flag.comp") return "emit";
    if (starts("surface_") || ends("(surface)")) return "surface";
    return "";
}

StageTimes GpuSimulation::stageTimes(const std::vector<PassTime>& passes) {
    StageTimes t;
    for (const PassTime& p : passes) {
        const std::string_view stage = stageOfPass(p.name);
        double* into = stage == "neighbors" ? &t.neighbors
                       : stage == "density"  ? &t.density
                       : stage == "pressure" ? &t.pressure
                       : stage == "forces"   ? &t.forces
                       : stage == "terrain"  ? &t.terrain
                       : stage == "integrate" ? &t.integrate
                       : stage == "emit"     ? &t.emit
                       : stage == "surface"  ? &t.surface
                                             : nullptr;
        if (into) *into += p.ms;
    }
    return t;
}

const Particles& GpuSimulation::particles() {
    if (m_n > 0) {
        std::vector<std::uint32_t> c;  // the clamp counts, this step's included
        m_stepMax.download(c, 5);
        m_counters.accelerationClamps = c[3];
        m_counters.speedClamps = c[4];
        m_wcsph.downloadState(m_host);
        m_wet.download(m_host.wetTime, m_n);
        m_id.download(m_host.id, m_n);
        ++m_readbacks;
    } else {
        m_host.resize(0);
    }
    return m_host;
}

void GpuSimulation::countGuard(const GuardCounts& g) {
    m_counters.guardCorrections += g.corrected;
    m_counters.belowTerrain += g.stillOutside;  // as Simulation's, after the guard, summed per step
}

const std::vector<std::uint32_t>& GpuSimulation::readStepMax(unsigned n) {
    // the maxima restart each call; the clamp counts after them run on (cumulative)
    const std::uint32_t zeros[3] = {0, 0, 0};
    m_stepMax.uploadAt(0, zeros, 3);
    m_stepMax.uploadAt(5, zeros, 1);
    m_stepMax.bind(25);
    // with wcsph's neighbour list: how far a slot is from where the list saw it
    const bool listed = !m_dfsph && m_wcsph.listInUse();
    if (listed) {
        m_wcsph.neighbors().bindGrid();
        m_wcsph.neighbors().bindPairs();
    }
    m_max.set("n", n);
    m_max.set("withDisplacement", listed ? 1 : 0);
    m_max.run(n);
    m_stepBits.reserve(6);  // kept: no allocation a step
    m_stepMax.download(m_stepBits, 6);
    m_counters.accelerationClamps = m_stepBits[3];
    m_counters.speedClamps = m_stepBits[4];
    return m_stepBits;
}

void GpuSimulation::positionSample(std::size_t maxCount, std::vector<float>& x, std::vector<float>& y,
                                   std::vector<float>& z) {
    const std::size_t m = std::min(maxCount, m_n);
    x.assign(m, 0.f);
    y.assign(m, 0.f);
    z.assign(m, 0.f);
    if (m == 0) return;
    m_wcsph.bindState();
    m_samples.reserve(m * 16);
    m_samples.bind(28);
    m_sample.set("n", unsigned(m_n));
    m_sample.set("m", unsigned(m));
    m_sample.run(unsigned(m));
    std::vector<float> xyzw;
    m_samples.download(xyzw, 4 * m);
    for (std::size_t k = 0; k < m; ++k) {
        x[k] = xyzw[4 * k];
        y[k] = xyzw[4 * k + 1];
        z[k] = xyzw[4 * k + 2];
    }
    m_sampled += m;
    m_ctx.check("the position sample");
}

std::vector<float> GpuSimulation::pressures() {
    Particles p;
    p.resize(m_n);
    m_wcsph.download(p);
    ++m_readbacks;
    return p.pressure;
}

}  // namespace gisfluid::gpu
