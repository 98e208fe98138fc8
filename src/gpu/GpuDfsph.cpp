#include "gisfluid/gpu/GpuDfsph.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace gisfluid::gpu {
namespace {
// dfsph.glsl's bindings
constexpr GLuint kGrad = 35, kRho = 36, kVel = 37, kKappa = 38, kError = 39, kSums = 40, kWarmK = 41, kWarmKv = 42,
                 kAcc = 43, kPartials = 44, kResult = 45, kWarmFlag = 46;
constexpr unsigned kReduceGroup = 256;  // dfsph_reduce.comp's local size
}  // namespace

GpuDfsph::GpuDfsph(ComputeContext& ctx, const SolverParams& params, GpuWcsph& particles)
    : m_ctx(ctx), m_params(params), m_reference(params), m_particles(particles),
      m_prepare(ctx.gl(), "dfsph_prepare.comp"), m_residual(ctx.gl(), "dfsph_residual.comp"),
      m_reduce(ctx.gl(), "dfsph_reduce.comp"), m_velocity(ctx.gl(), "dfsph_velocity.comp"),
      m_warmPass(ctx.gl(), "dfsph_warm.comp"), m_viscosity(ctx.gl(), "dfsph_viscosity.comp"),
      m_kick(ctx.gl(), "dfsph_kick.comp"), m_finish(ctx.gl(), "dfsph_finish.comp"), m_grad(ctx.gl()), m_rho(ctx.gl()), m_vel(ctx.gl()), m_kappa(ctx.gl()), m_error(ctx.gl()), m_sums(ctx.gl()),
      m_warmK(ctx.gl()), m_warmKv(ctx.gl()), m_acc(ctx.gl()), m_partials(ctx.gl()), m_result(ctx.gl()), m_warmFlag(ctx.gl()) {
    m_result.zero(4 * 4);
    m_warmFlag.zero(4);
    append(0, particles.size());
    ctx.check("setting up the dfsph passes");
}

void GpuDfsph::append(std::size_t first, std::size_t n) {
    if (n <= first) return;
    m_warmK.grow(n * 4);
    m_warmKv.grow(n * 4);
    const std::vector<float> zeros(n - first, 0.f);
    m_warmK.uploadAt(first, zeros.data(), zeros.size());
    m_warmKv.uploadAt(first, zeros.data(), zeros.size());
}

void GpuDfsph::setWalk(const ComputeProgram& p) const {
    p.set("n", unsigned(m_n));
    p.set("h", m_params.supportRadius);
    p.set("invH", 1.f / m_params.supportRadius);
    p.set("tableMask", m_particles.neighbors().tableMask());
}

void GpuDfsph::setNeighbours(const ComputeProgram& p) const {
    setWalk(p);
    p.set("usePairs", m_usePairs ? 1 : 0);
}

void GpuDfsph::bindAll() const {
    m_particles.neighbors().bindGrid();  // positions, grid, densities (0-2, 5-10)
    m_particles.bindState();             // velocities 13-15, accelerations 17-19
    m_particles.pressures().bind(16);
    // the density map's tables: GpuWcsph's are HalfSpaceDensity(h, h / 2), DfsphSolver's map too
    m_particles.boundaryTable().bind(22);
    m_grad.bind(kGrad);
    m_rho.bind(kRho);
    m_vel.bind(kVel);
    m_kappa.bind(kKappa);
    m_error.bind(kError);
    m_sums.bind(kSums);
    m_warmK.bind(kWarmK);
    m_warmKv.bind(kWarmKv);
    m_acc.bind(kAcc);
    m_partials.bind(kPartials);
    m_result.bind(kResult);
    m_warmFlag.bind(kWarmFlag);
    m_particles.neighbors().bindPairs();  // the step's pairs (49, 50)
}

void GpuDfsph::prepare() {
    m_n = m_particles.size();
    if (m_n == 0) return;
    m_particles.rebuildGrid();
    m_particles.reserveStepBuffers();
    for (GpuBuffer* b : {&m_grad, &m_rho, &m_vel, &m_acc}) b->reserve(m_n * 16);
    for (GpuBuffer* b : {&m_kappa, &m_error}) b->reserve(m_n * 4);
    m_sums.reserve(m_n * 8);
    m_partials.reserve(std::size_t(groups()) * 16);
    bindAll();
    setWalk(m_prepare);
    m_particles.setDensityMap(m_prepare);  // the same terrain and tank as this solver's
    m_prepare.set("volume", m_params.particleMass / m_params.restDensity);
    m_prepare.set("boundaryPressure", DfsphSolver::kBoundaryPressure);
    m_prepare.set("latticeNeighbours", m_reference.latticeNeighbours());
    m_prepare.run(unsigned(m_n));
    m_maxRatio = 0.0;
    m_maxSpeed = 0.0;
    m_ctx.check("the dfsph prepare pass");
    // the step's pairs within h, listed once on the grid prepare walked (the positions do not
    // move until finish); past the cap the solves walk it
    m_usePairs = m_pairCap > 0 && m_particles.listPairsWithin(m_params.supportRadius, m_pairCap);
    m_ctx.check("the dfsph pairs");
}

void GpuDfsph::downloadPairs(std::vector<std::uint32_t>& start, std::vector<std::uint32_t>& slots) const {
    start.clear();
    slots.clear();
    if (m_usePairs) m_particles.neighbors().downloadPairs(start, slots);
}

GpuDfsph::Residual GpuDfsph::residual(bool densityMode, float dt, float cap, float invDt2, bool afterWarm) {
    setNeighbours(m_residual);
    m_residual.set("coldKeepsNoKappa", afterWarm ? 1 : 0);
    m_residual.set("volume", m_params.particleMass / m_params.restDensity);
    m_residual.set("densityMode", densityMode ? 1 : 0);
    m_residual.set("dt", dt);
    m_residual.set("cap", cap);
    m_residual.set("invDt2", invDt2);
    m_residual.set("minNeighbours", DfsphSolver::kMinNeighbours);
    m_residual.run(unsigned(m_n));
    m_reduce.set("groups", groups());
    m_reduce.run(kReduceGroup, kReduceGroup);
    std::vector<float>& r = m_resultRead;  // kept: no allocation an iteration
    m_result.download(r, 4);  // the iteration's read-back
    ++m_residuals;
    Residual out;
    out.errorSum = r[0];
    out.maxV2 = r[1];
    out.maxRatio = r[2];
    m_maxRatio = std::max(m_maxRatio, double(out.maxRatio));
    return out;
}

void GpuDfsph::velocity(float kScale, int accumulate) {
    setNeighbours(m_velocity);
    m_velocity.set("volume", m_params.particleMass / m_params.restDensity);
    m_velocity.set("kScale", kScale);
    m_velocity.set("boundaryPressure", DfsphSolver::kBoundaryPressure);
    m_velocity.set("accumulate", accumulate);
    m_velocity.run(unsigned(m_n));
}

void GpuDfsph::warm(int component, float fraction) {
    m_warmFlag.zero(4);
    m_warmPass.set("n", unsigned(m_n));
    m_warmPass.set("component", component);
    m_warmPass.set("fraction", fraction);
    m_warmPass.run(unsigned(m_n));
}

DfsphSolveStats GpuDfsph::solveDivergence(double dt, double speedScale) {
    DfsphSolveStats st;
    if (m_n == 0) return st;
    bindAll();
    // the CPU's rate limit: a compression rate is removed by at most speedScale / (h/2) a step
    const float dCap = float(speedScale / (0.5 * double(m_params.supportRadius)));
    const float fdt = float(dt), eta = m_params.maxDivergenceError;
    const int maxIterations = std::max(1, m_params.maxIterations);
    auto residuals = [&]() {
        const Residual r = residual(false, fdt, dCap, 0.f, false);
        m_maxSpeed = std::sqrt(double(r.maxV2));
        return float(double(r.errorSum) / double(m_n)) * fdt;
    };
    st.error = residuals();
    // warm start: half the last step's sum where the field is compressing now (SPlisHSPlasH).
    // Applied even when every sum is zero (the CPU skips it then): it adds nothing, and saves
    // a read-back to find out.
    warm(1, 0.5f);
    velocity(1.f, 0);
    st.error = residuals();
    while (st.error > eta && st.iterations < maxIterations) {
        velocity(1.f, 2);  // kappa^v_sum += kappa^v, v -= ... kappa^v
        ++st.iterations;
        st.error = residuals();
    }
    st.capped = st.error > eta;
    m_ctx.check("the dfsph divergence solve");
    return st;
}

void GpuDfsph::addNonPressure(double dt) {
    if (m_n == 0) return;
    bindAll();
    const float g = m_params.gravity, nu = m_params.viscosity, fdt = float(dt);
    m_kick.set("n", unsigned(m_n));
    if (nu > 0.f) {
        // sub-cycled at the viscosity's own stable step, as the CPU (Simulation caps the count)
        const double dtVisc = viscousStableDt();
        const int sub = int(std::min(1000.0, std::ceil(dt / dtVisc)));
        const float h = m_params.supportRadius;
        setNeighbours(m_viscosity);
        m_viscosity.set("coef", 10.f * nu * m_params.particleMass / m_params.restDensity);
        m_viscosity.set("eps", 0.01f * h * h);
        const float subDt = sub >= 2 ? float(dt / sub) : fdt;
        for (int k = 0; k < sub; ++k) {
            m_viscosity.run(unsigned(m_n));
            m_kick.set("withAcc", 1);
            m_kick.set("accDt", subDt);
            m_kick.set("gravityDt", 0.f);
            m_kick.run(unsigned(m_n));
        }
    }
    m_kick.set("withAcc", 0);
    m_kick.set("accDt", 0.f);
    m_kick.set("gravityDt", fdt * g);
    m_kick.run(unsigned(m_n));
    m_ctx.check("the dfsph non-pressure passes");
}

DfsphSolveStats GpuDfsph::solveDensity(double dt, double speedScale) {
    DfsphSolveStats st;
    if (m_n == 0 || !(dt > 0.0)) return st;
    bindAll();
    m_dt = float(dt);
    const float fdt = float(dt), invDt2 = float(1.0 / (dt * dt)), eta = m_params.maxDensityError;
    // the CPU's rate limit: a step removes at most rCap of a particle's density error
    const float rCap = float(speedScale * dt / (0.5 * double(m_params.supportRadius)));
    const int maxIterations = std::max(1, m_params.maxIterations);
    auto residuals = [&](bool afterWarm) {
        const Residual r = residual(true, fdt, rCap, invDt2, afterWarm);
        return float(double(r.errorSum) / double(m_n));
    };
    st.error = residuals(false);
    st.rateLimited = float(m_maxRatio) - 1.f > rCap;
    // warm start: kWarmDensity of this solve's last sum where the fluid is compressed now,
    // applied as dt kappa (without one, kappa enters the iterations as 0, as on the CPU)
    warm(0, DfsphSolver::kWarmDensity);
    velocity(fdt, 0);
    st.error = residuals(true);
    while (!(st.error <= eta && st.iterations >= DfsphSolver::kMinDensityIterations) &&
           st.iterations < maxIterations) {
        velocity(fdt, 1);  // kappa_sum += kappa, v -= ... dt kappa
        ++st.iterations;
        st.error = residuals(false);
    }
    st.capped = st.error > eta;
    m_ctx.check("the dfsph density solve");
    return st;
}

void GpuDfsph::finish() {
    if (m_n == 0) return;
    bindAll();
    m_finish.set("n", unsigned(m_n));
    m_finish.set("restDensity", m_params.restDensity);
    m_finish.set("dt", m_dt);
    m_finish.run(unsigned(m_n));
    m_ctx.check("the dfsph finish pass");
}

}  // namespace gisfluid::gpu
