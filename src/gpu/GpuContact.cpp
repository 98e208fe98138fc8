#include "gisfluid/gpu/GpuContact.h"

#include <vector>

namespace gisfluid::gpu {

void GpuParticleState::upload(const Particles& p) {
    n = p.size();
    x.upload(p.x.data(), n); y.upload(p.y.data(), n); z.upload(p.z.data(), n);
    vx.upload(p.vx.data(), n); vy.upload(p.vy.data(), n); vz.upload(p.vz.data(), n);
    ax.upload(p.ax.data(), n); ay.upload(p.ay.data(), n); az.upload(p.az.data(), n);
}

void GpuParticleState::download(Particles& p) const {
    p.resize(n);
    x.download(p.x, n); y.download(p.y, n); z.download(p.z, n);
    vx.download(p.vx, n); vy.download(p.vy, n); vz.download(p.vz, n);
    ax.download(p.ax, n); ay.download(p.ay, n); az.download(p.az, n);
}

void GpuParticleState::bind() const {
    x.bind(0); y.bind(1); z.bind(2);
    vx.bind(13); vy.bind(14); vz.bind(15);
    ax.bind(17); ay.bind(18); az.bind(19);
}

namespace {

/// What the passes cannot do yet is refused before anything is compiled.
const ContactParams& supported(const ContactParams& params) {
    if (params.bed.enabled)
        throw GpuError("GpuContact has no bed friction (terrain.bed_friction): GpuBedFriction is the GPU's Manning bed");
    return params;
}

}  // namespace

GpuContact::GpuContact(ComputeContext& ctx, const ContactParams& params, const Heightfield* terrain,
                       const WallBox& box)
    : m_ctx(ctx), m_params(supported(params)), m_box(box),
      m_rebound(ctx.gl(), "contact_rebound.comp"), m_guard(ctx.gl(), "contact_guard.comp"),
      m_terrain(ctx.gl(), terrain), m_counter(ctx.gl()) {
    m_counter.zero(8);
    ctx.check("uploading the terrain");
}

void GpuContact::setCommon(const ComputeProgram& p) const {
    p.set("hasTerrain", m_terrain.present() ? 1 : 0);
    m_terrain.use(p);
    p.set("hasBox", m_box.enabled ? 1 : 0);
    p.set("boxMin", m_box.min[0], m_box.min[1], m_box.min[2]);
    p.set("boxMax", m_box.max[0], m_box.max[1], m_box.max[2]);
    p.set("radius", m_params.radius);
}

void GpuContact::applyRebound(GpuParticleState& s) {
    s.bind();
    applyRebound(s.n);
}

GuardCounts GpuContact::guard(GpuParticleState& s) {
    s.bind();
    return guard(s.n);
}

void GpuContact::applyRebound(std::size_t n) { applyRebound(n, m_params.kStiff, m_params.kDamp); }

void GpuContact::applyRebound(std::size_t n, float kStiff, float kDamp) {
    setCommon(m_rebound);
    m_rebound.set("n", unsigned(n));
    m_rebound.set("kStiff", kStiff);
    m_rebound.set("kDamp", kDamp);
    m_rebound.set("paperModel", m_params.model == ContactParams::Model::Paper ? 1 : 0);
    m_rebound.run(unsigned(n));
    m_ctx.check("the rebound pass");
}

GuardCounts GpuContact::guard(std::size_t n) {
    m_counter.zero(8);
    m_counter.bind(21);
    setCommon(m_guard);
    m_guard.set("n", unsigned(n));
    m_guard.set("restitution", m_params.restitution);
    m_guard.run(unsigned(n));
    m_counts.reserve(2);  // kept: no allocation a step
    m_counter.download(m_counts, 2);
    m_ctx.check("the guard pass");
    return GuardCounts{m_counts[0], m_counts[1]};
}

}  // namespace gisfluid::gpu
