#include "gisfluid/gpu/GpuWcsph.h"

#include <vector>

#include "gisfluid/core/DensityMap.h"

namespace gisfluid::gpu {
namespace {
constexpr int kMapTable = 1024;  // HalfSpaceDensity's intervals over [-h, h]
}

GpuWcsph::GpuWcsph(ComputeContext& ctx, const SolverParams& params, const Heightfield* terrain, const WallBox& box)
    : m_ctx(ctx), m_params(params), m_grid(ctx), m_box(box),
      m_pressure(ctx.gl(), "wcsph_pressure.comp"), m_forces(ctx.gl(), "wcsph_forces.comp"),
      m_terrain(ctx.gl(), terrain),
      m_vx(ctx.gl()), m_vy(ctx.gl()), m_vz(ctx.gl()), m_p(ctx.gl()),
      m_ax(ctx.gl()), m_ay(ctx.gl()), m_az(ctx.gl()), m_table(ctx.gl()), m_bacc(ctx.gl()), m_rhoTotal(ctx.gl()),
      m_slotNeighbours(ctx.gl()), m_slotRho(ctx.gl()) {
    // The CPU's own density-map tables (WcsphSolver's: spacing h / 2), read at their nodes, so
    // both devices interpolate the same values.
    const float h = params.supportRadius;
    const HalfSpaceDensity phi(h, 0.5f * h);
    std::vector<float> table(2 * (kMapTable + 1));
    for (int t = 0; t <= kMapTable; ++t) {
        const float d = -h + float(t) * 2.f * h / float(kMapTable);
        table[std::size_t(t)] = phi.value(d);
        table[std::size_t(kMapTable + 1 + t)] = phi.slope(d);
    }
    m_table.upload(table.data(), table.size());
    ctx.check("uploading the density map");
}

void GpuWcsph::upload(const Particles& p) {
    m_listValid = false;
    m_grid.upload(p.x.data(), p.y.data(), p.z.data(), p.size());
    m_vx.upload(p.vx.data(), p.size());
    m_vy.upload(p.vy.data(), p.size());
    m_vz.upload(p.vz.data(), p.size());
    m_ctx.check("uploading the velocities");
}

void GpuWcsph::append(const Particles& p) {
    const std::size_t first = m_grid.size(), n = first + p.size();
    m_listValid = false;
    m_grid.append(p.x.data(), p.y.data(), p.z.data(), p.size());
    // the accelerations too, though no step carries them: download() reads n of each, and a
    // read past a buffer's end is a GL error that the next check() reports as its own
    for (GpuBuffer* b : {&m_vx, &m_vy, &m_vz, &m_p, &m_ax, &m_ay, &m_az}) b->grow(n * 4);
    m_vx.uploadAt(first, p.vx.data(), p.size());
    m_vy.uploadAt(first, p.vy.data(), p.size());
    m_vz.uploadAt(first, p.vz.data(), p.size());
    // a new particle's pressure, as Particles::push (its density: GpuNeighbors::append)
    const std::vector<float> zeros(p.size(), 0.f);
    m_p.uploadAt(first, zeros.data(), p.size());
    m_ctx.check("appending velocities");
}

std::vector<GpuBuffer*> GpuWcsph::particleBuffers() {
    std::vector<GpuBuffer*> b = m_grid.particleBuffers();
    for (GpuBuffer* v : {&m_vx, &m_vy, &m_vz, &m_p}) b.push_back(v);
    return b;
}

void GpuWcsph::setDensityMap(const ComputeProgram& p) const {
    const float h = m_params.supportRadius;
    m_terrain.use(p);
    p.set("hasTerrain", m_terrain.present() ? 1 : 0);
    p.set("hasBox", m_box.enabled ? 1 : 0);
    p.set("boxMin", m_box.min[0], m_box.min[1], m_box.min[2]);
    p.set("boxMax", m_box.max[0], m_box.max[1], m_box.max[2]);
    p.set("mapH", h);
    p.set("mapScale", float(kMapTable) / (2.f * h));
}

void GpuWcsph::computeAccelerations() {
    const std::size_t n = m_grid.size();
    const float h = m_params.supportRadius;
    m_listInUse = false;
    if (m_skin > 0.f && m_listValid) {
        m_grid.refreshPositions();  // the list's slots, where their particles are now
        m_listInUse = true;
    } else if (m_skin > 0.f) {
        const float reach = h * (1.f + m_skin);
        m_grid.build(reach);
        // past the list's cap the grid of edge h (1 + skin) is walked
        m_listInUse = m_listValid = m_grid.buildPairs(reach);
        m_listBuilds += m_listInUse ? 1 : 0;
    } else {
        m_grid.build(h);
    }
    m_listSteps += m_listInUse ? 1 : 0;
    m_grid.computeDensity(m_params.particleMass, h, m_listInUse);
    m_p.reserve(n * 4);
    m_ax.reserve(n * 4);
    m_ay.reserve(n * 4);
    m_az.reserve(n * 4);
    m_bacc.reserve(n * 16);
    m_rhoTotal.reserve(n * 4);
    m_slotNeighbours.reserve(n * 16);
    m_slotRho.reserve(n * 4);
    m_grid.bindGrid();
    m_p.bind(16);
    m_table.bind(22);
    m_bacc.bind(23);
    m_rhoTotal.bind(24);
    m_vx.bind(13); m_vy.bind(14); m_vz.bind(15);
    m_slotNeighbours.bind(47);
    m_slotRho.bind(48);
    setDensityMap(m_pressure);
    m_pressure.set("n", unsigned(n));
    m_pressure.set("restDensity", m_params.restDensity);
    m_pressure.set("stiffness", m_params.stiffness);
    m_pressure.run(unsigned(n));
    m_ax.bind(17); m_ay.bind(18); m_az.bind(19);
    m_forces.set("n", unsigned(n));
    m_forces.set("h", m_params.supportRadius);
    m_forces.set("invH", 1.f / m_grid.supportRadius());  // the grid's cell edge
    m_forces.set("usePairs", m_listInUse ? 1 : 0);
    m_grid.bindPairs();
    m_forces.set("tableMask", m_grid.tableMask());
    m_forces.set("mass", m_params.particleMass);
    m_forces.set("viscosity", m_params.viscosity);
    m_forces.set("gravity", m_params.gravity);
    m_forces.run(unsigned(n));
    m_ctx.check("the wcsph passes");
}

void GpuWcsph::reserveStepBuffers() {
    const std::size_t n = m_grid.size();
    for (GpuBuffer* b : {&m_p, &m_ax, &m_ay, &m_az}) b->reserve(n * 4);
}

void GpuWcsph::bindState() const {
    m_grid.bindGrid();  // positions at 0-2
    m_vx.bind(13); m_vy.bind(14); m_vz.bind(15);
    m_ax.bind(17); m_ay.bind(18); m_az.bind(19);
}

void GpuWcsph::downloadState(Particles& p) const {
    const std::size_t n = m_grid.size();
    p.resize(n);
    m_grid.downloadPositions(p.x, p.y, p.z);
    m_vx.download(p.vx, n);
    m_vy.download(p.vy, n);
    m_vz.download(p.vz, n);
    p.density = m_grid.densities();
}

void GpuWcsph::download(Particles& p) const {
    const std::size_t n = m_grid.size();
    p.density = m_grid.densities();
    m_p.download(p.pressure, n);
    m_ax.download(p.ax, n);
    m_ay.download(p.ay, n);
    m_az.download(p.az, n);
}

}  // namespace gisfluid::gpu
