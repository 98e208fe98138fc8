#include "gisfluid/gpu/GpuSimulation.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

namespace gisfluid::gpu {
namespace {

// Simulation.cpp's kSpeedCapOverFreeFall: no water faster than 1.5 x the free fall over the scene.
constexpr double kSpeedCapOverFreeFall = 1.5;

/// What the GPU path cannot run yet is refused before anything is compiled.
const SimulationConfig& supported(const SimulationConfig& c) {
    if (c.solver.method != "wcsph")
        throw GpuError("the gpu device runs fluid.method wcsph only, not '" + c.solver.method +
                       "': run it on the cpu device");
    return c;
}

float bitsToFloat(std::uint32_t b) {
    float f;
    static_assert(sizeof f == sizeof b);
    std::memcpy(&f, &b, sizeof f);
    return f;
}

}  // namespace

GpuSimulation::GpuSimulation(ComputeContext& ctx, const SimulationConfig& config,
                             std::shared_ptr<const Heightfield> terrain)
    : m_ctx(ctx), m_config(supported(config)), m_terrain(std::move(terrain)), m_cpuContact(m_config.contact),
      m_wcsph(ctx, m_config.solver, m_terrain.get(), m_config.box),
      m_contact(ctx, m_config.contact, m_terrain.get(), m_config.box),
      m_max(ctx.gl(), "step_max.comp"), m_integrate(ctx.gl(), "integrate.comp"), m_stepMax(ctx.gl()) {
    m_stepMax.zero(8 * 4);
    ctx.check("setting up the gpu simulation");
}

std::size_t GpuSimulation::addBlock(const BlockSpec& block, const std::string& name) {
    // The CPU's own fill (lattice, terrain skipping, refusals), so both devices start alike.
    Simulation filler(m_config, m_terrain);
    const std::size_t added = filler.addBlock(block, name);
    addParticles(filler.particles());
    return added;
}

void GpuSimulation::addParticles(const Particles& p) {
    if (p.empty()) return;
    if (m_n > 0) m_wcsph.downloadState(m_host);
    else m_host.resize(0);
    if (m_n > 0) ++m_readbacks;  // the particles already on the GPU came back to be appended to
    const float t = float(m_counters.simTime), g = m_config.solver.gravity;
    for (std::size_t i = 0; i < p.size(); ++i) {
        m_host.push(p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i], t, m_nextId++);
        const double v2 = double(p.vx[i]) * p.vx[i] + double(p.vy[i]) * p.vy[i] + double(p.vz[i]) * p.vz[i];
        m_highestTop = std::max(m_highestTop, double(p.y[i]) + (g > 0.f ? v2 / (2.0 * g) : 0.0));
        m_lowestAdded = std::min(m_lowestAdded, double(p.y[i]));
    }
    m_n = m_host.size();
    m_wcsph.upload(m_host);
    m_counters.emitted += p.size();
    m_counters.emittedVolume += double(p.size()) * std::pow(2.0 * m_config.particleRadius, 3.0);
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
    return std::max(std::sqrt(2.0 * g * std::max(s, m_highestTop - floorY)), std::sqrt(9.81 * s));
}

double GpuSimulation::step(double dtLimit) {
    const float r = m_config.particleRadius, s = 2.f * r, h = m_config.solver.supportRadius;
    const double t0 = m_counters.simTime;
    double dt = std::min(dtLimit, m_config.maxDt);
    StepLimit limit = dtLimit < m_config.maxDt ? StepLimit::Frame : StepLimit::MaxDt;
    auto tighten = [&](double candidate, StepLimit why) {
        if (candidate < dt) {
            dt = candidate;
            limit = why;
        }
    };
    const bool walls = m_terrain || m_config.box.enabled;
    const unsigned n = unsigned(m_n);
    if (n > 0) {
        m_wcsph.computeAccelerations();
        m_wcsph.bindState();
        if (walls) m_contact.applyRebound(m_n);

        // the one read-back of the step: the maxima dt needs
        // the maxima restart each step; the clamp counts after them run on (cumulative)
        const std::uint32_t zeros[3] = {0, 0, 0};
        m_stepMax.upload(zeros, 3);
        m_stepMax.bind(25);
        m_max.set("n", n);
        m_max.run(n);
        std::vector<std::uint32_t> bits;
        m_stepMax.download(bits, 5);
        m_counters.accelerationClamps = bits[3];  // the integrations before this step
        m_counters.speedClamps = bits[4];
        const double vmax = std::sqrt(double(bitsToFloat(bits[0]))), amax = std::sqrt(double(bitsToFloat(bits[1])));
        m_counters.maxSpeed = std::max(m_counters.maxSpeed, vmax);
        m_counters.maxDensityRatio =
            std::max(m_counters.maxDensityRatio, double(bitsToFloat(bits[2])) / m_config.solver.restDensity);

        // Simulation::step's limits (Monaghan 1992; Becker & Teschner 2007 §5)
        tighten(m_config.cfl * s / (m_config.soundSpeed + vmax), StepLimit::Cfl);
        if (amax > 0.0) tighten(0.25 * std::sqrt(s / amax), StepLimit::Force);
        if (m_config.solver.viscosity > 0.f)
            tighten(0.125 * 0.25 * double(h) * h / m_config.solver.viscosity, StepLimit::Viscosity);
        if (walls) tighten(m_cpuContact.stableDt(), StepLimit::Contact);
        if (dt < dtLimit && dt > 0.5 * dtLimit) dt = 0.5 * dtLimit;
        float aCap = std::numeric_limits<float>::infinity();
        if (dt < m_config.dtFloor) {
            dt = m_config.dtFloor;
            limit = StepLimit::Floor;
            aCap = float(s / (16.0 * dt * dt));
        }
        m_integrate.set("n", n);
        m_integrate.set("dt", float(dt));
        m_integrate.set("aCap", aCap);
        m_integrate.set("vCap", float(kSpeedCapOverFreeFall * freeFallSpeed()));
        m_integrate.run(n);
        if (walls) m_counters.guardCorrections += m_contact.guard(m_n);
        m_ctx.check("the gpu step");
    } else if (dt > m_config.maxDt) {
        dt = m_config.maxDt;
    }
    m_counters.simTime = t0 + dt;
    ++m_counters.steps;
    ++m_counters.stepLimits[int(limit)];
    m_counters.dtMin = std::min(m_counters.dtMin, dt);
    m_counters.dtMax = std::max(m_counters.dtMax, dt);
    return dt;
}

const Particles& GpuSimulation::particles() {
    if (m_n > 0) {
        std::vector<std::uint32_t> c;  // the clamp counts, this step's included
        m_stepMax.download(c, 5);
        m_counters.accelerationClamps = c[3];
        m_counters.speedClamps = c[4];
        m_wcsph.downloadState(m_host);
        ++m_readbacks;
    } else {
        m_host.resize(0);
    }
    return m_host;
}

std::vector<float> GpuSimulation::pressures() {
    Particles p;
    p.resize(m_n);
    m_wcsph.download(p);
    ++m_readbacks;
    return p.pressure;
}

}  // namespace gisfluid::gpu
