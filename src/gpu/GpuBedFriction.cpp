#include "gisfluid/gpu/GpuBedFriction.h"

#include <cmath>
#include <string>
#include <vector>

namespace gisfluid::gpu {

bool GpuBedFriction::supported(const ContactParams& params, const Heightfield* terrain, const WallBox& box,
                               std::string& why) {
    const BedFriction& bed = params.bed;
    why.clear();
    if (!bed.enabled) return true;
    if (!bed.manning || !terrain)
        why = "the law of the wall (terrain.bed_friction log_law, or a bed without a DEM)";
    else if (box.enabled)
        why = "the law of the wall on a box's floor (a box with terrain.bed_friction manning)";
    else if (!(bed.roughness > 0.f))
        why = "the law of the wall on a smooth bed (terrain.manning_n 0)";
    else if (terrain->hasBedRoughness())
        why = "a roughness raster (terrain.manning_raster)";
    return why.empty();
}

namespace {

const ContactParams& checked(const ContactParams& params, const Heightfield* terrain, const WallBox& box) {
    std::string why;
    if (!GpuBedFriction::supported(params, terrain, box, why))
        throw GpuError("the gpu device's bed friction is depth-averaged Manning over a DEM only, not " + why +
                       ": set terrain.bed_friction none or run it on the cpu device");
    return params;
}

}  // namespace

GpuBedFriction::GpuBedFriction(ComputeContext& ctx, const ContactParams& params, const Heightfield* terrain,
                               const WallBox& box, const GpuTerrain& heights)
    : m_ctx(ctx), m_bed(checked(params, terrain, box).bed), m_count(ctx.gl(), "column_count.comp"),
      m_manning(ctx.gl(), "bed_manning.comp"), m_terrain(heights), m_keys(ctx.gl()),
      m_counts(ctx.gl()) {
    // the columns' range: the DEM's extent in spacings, 2 more each side for the 5 x 5 window
    const double s = double(m_bed.layer);
    const double w = std::floor(double(terrain->extentX()) / s) + 5.0, h = std::floor(double(terrain->extentZ()) / s) + 5.0;
    if (!(w * h < 4294967295.0))
        throw GpuError("the gpu device's Manning bed: the DEM spans " + std::to_string(long(w)) + " x " +
                       std::to_string(long(h)) + " columns of the spacing " + std::to_string(s) +
                       " m, more than its 32-bit column keys hold; use a larger fluid.particle_radius");
    m_width = unsigned(w);
    m_height = unsigned(h);
    ctx.check("setting up the bed friction");
}

void GpuBedFriction::setColumns(const ComputeProgram& p) const {
    p.set("colMask", m_mask);
    p.set("colShift", m_shift);
    p.set("colWidth", m_width);
    p.set("colHeight", m_height);
    p.set("invSpacing", 1.f / m_bed.layer);
}

void GpuBedFriction::countColumns(std::size_t n) {
    // columnDepths' table size: the power of two >= 2 n (at least 16)
    unsigned bits = 4;
    while ((std::size_t(1) << bits) < 2 * n) ++bits;
    if (bits > 31) throw GpuError("the gpu device's Manning bed: " + std::to_string(n) + " particles is too many");
    m_mask = (1u << bits) - 1u;
    m_shift = 32u - bits;
    m_keys.zero(std::size_t(m_mask + 1u) * 4);
    m_counts.zero(std::size_t(m_mask + 1u) * 4);
    m_keys.bind(32);
    m_counts.bind(33);
    setColumns(m_count);
    m_count.set("n", unsigned(n));
    m_count.run(unsigned(n));
}

void GpuBedFriction::apply(std::size_t n, float stepBound) {
    if (n == 0) return;
    countColumns(n);
    m_counts.bind(34);  // the depth output, unused without depthOnly
    m_counts.bind(33);
    m_terrain.use(m_manning);
    setColumns(m_manning);
    m_manning.set("n", unsigned(n));
    m_manning.set("depthOnly", 0);
    m_manning.set("columnPressure", m_bed.columnPressure ? 1 : 0);
    m_manning.set("share", m_bed.layer);  // V / s^2 = s^3 / s^2
    m_manning.set("layer", m_bed.layer);
    m_manning.set("roughness", m_bed.roughness);
    m_manning.set("gravity", m_bed.gravity);
    m_manning.set("stepBound", stepBound);
    m_manning.run(unsigned(n));
    m_ctx.check("the bed friction passes");
}

std::vector<float> GpuBedFriction::columnDepths(std::size_t n) {
    std::vector<float> out;
    if (n == 0) return out;
    countColumns(n);
    GpuBuffer depth(m_ctx.gl());
    depth.reserve(n * 4);
    depth.bind(34);
    m_terrain.use(m_manning);
    setColumns(m_manning);
    m_manning.set("n", unsigned(n));
    m_manning.set("depthOnly", 1);
    m_manning.set("columnPressure", 0);
    m_manning.set("share", m_bed.layer);
    m_manning.set("layer", m_bed.layer);
    m_manning.set("roughness", m_bed.roughness);
    m_manning.set("gravity", m_bed.gravity);
    m_manning.set("stepBound", 0.f);
    m_manning.run(unsigned(n));
    depth.download(out, n);
    m_ctx.check("the column depths");
    return out;
}

}  // namespace gisfluid::gpu
