#include "gisfluid/gpu/GpuSurface.h"

#include <cmath>
#include <cstring>
#include <string>

#include "gisfluid/core/MarchingCubesTables.h"
#include "gisfluid/gpu/GpuSimulation.h"

namespace gisfluid::gpu {
namespace {

constexpr double kPi = 3.14159265358979323846;

const MarchingCubesSettings& supported(const MarchingCubesSettings& s) {
    if (s.kernel != SurfaceKernel::Isotropic)
        throw GpuError("the GPU surface uses the isotropic kernel only (render.surface_kernel isotropic)");
    auto positive = [](float v) { return std::isfinite(v) && v > 0.f; };
    if (!positive(s.cellSize) || !positive(s.supportRadius) || !positive(s.particleMass) || !positive(s.isoDensity))
        throw GpuError("the GPU surface: cell size, support, mass and iso density must be positive and finite");
    return s;
}

/// surface.glsl's orderedBits, undone.
float fromOrderedBits(std::uint32_t o) {
    const std::uint32_t b = (o & 0x80000000u) ? (o & 0x7fffffffu) : ~o;
    float f;
    std::memcpy(&f, &b, sizeof f);
    return f;
}

/// surface.glsl's lattice uniforms, those the pass uses (the compiler drops the others).
void setLattice(const GlApi& gl, const ComputeProgram& p, const int lo[3], const std::uint32_t dims[3], float cell) {
    auto has = [&](const char* name) { return gl.GetUniformLocation(p.id(), name) >= 0; };
    const char* loNames[3] = {"loX", "loY", "loZ"};
    const char* dimNames[3] = {"dimX", "dimY", "dimZ"};
    for (int a = 0; a < 3; ++a) {
        if (has(loNames[a])) p.set(loNames[a], lo[a]);
        if (has(dimNames[a])) p.set(dimNames[a], unsigned(dims[a]));
    }
    if (has("cell")) p.set("cell", cell);
}

}  // namespace

MarchingCubesSettings GpuSurface::settingsFor(const SimulationConfig& config, float isoFraction) {
    MarchingCubesSettings ms;
    ms.kernel = SurfaceKernel::Isotropic;
    ms.cellSize = config.particleRadius;
    ms.supportRadius = config.solver.supportRadius;
    ms.particleMass = config.solver.particleMass;
    ms.isoDensity = isoFraction * config.solver.restDensity;
    return ms;
}

GpuSurface::GpuSurface(ComputeContext& ctx, const MarchingCubesSettings& settings, const Heightfield* terrain,
                       float particleRadius)
    : m_ctx(ctx), m_settings(supported(settings)), m_radius(particleRadius > 0.f ? particleRadius : settings.cellSize),
      m_box(ctx.gl(), "surface_box.comp"), m_field(ctx.gl(), "surface_field.comp"),
      m_cases(ctx.gl(), "surface_cases.comp"), m_columns(ctx.gl(), "surface_columns.comp"),
      m_emit(ctx.gl(), "surface_emit.comp"), m_scan(ctx.gl()), m_terrain(ctx.gl(), terrain), m_bounds(ctx.gl()),
      m_tables(ctx.gl()), m_density(ctx.gl()), m_counts(ctx.gl()), m_columnCounts(ctx.gl()), m_vertices(ctx.gl()) {
    // the CPU's tables, as surface.glsl's SurfaceTables lays them out
    std::vector<std::int32_t> t;
    t.reserve(4096 + 24 + 24);
    for (const auto& row : mc_tables::kTriTable)
        for (std::int8_t e : row) t.push_back(e);
    for (const auto& c : mc_tables::kCorner)
        for (int a : c) t.push_back(a);
    for (int e : mc_tables::kEdgeLower) t.push_back(e);
    for (int e : mc_tables::kEdgeAxis) t.push_back(e);
    m_tables.upload(t.data(), t.size());
    ctx.check("uploading the marching cubes tables");
}

std::uint32_t GpuSurface::extract(GpuSimulation& sim) {
    if (sim.size() == 0) {
        m_triangles = 0;
        m_skipped = false;
        return 0;
    }
    return extract(sim.currentGrid());
}

std::uint32_t GpuSurface::extract(const GpuNeighbors& grid) {
    m_triangles = 0;
    m_skipped = false;
    m_latticeVertices = 0;
    const unsigned n = unsigned(grid.size());
    const float h = m_settings.supportRadius, c = m_settings.cellSize;
    if (n == 0) return 0;
    if (grid.supportRadius() < h)
        throw GpuError("the GPU surface's support " + std::to_string(h) + " m is over the grid's cell edge " +
                       std::to_string(grid.supportRadius()) + " m");
    // 1. the box: 6 words back
    const std::uint32_t init[6] = {0xffffffffu, 0xffffffffu, 0xffffffffu, 0u, 0u, 0u};
    m_bounds.upload(init, 6);
    grid.bindGrid();
    m_bounds.bind(26);
    m_box.set("n", n);
    m_box.run(n);
    std::vector<std::uint32_t> b;
    m_bounds.download(b, 6);
    if (b[0] == 0xffffffffu) return 0;  // no finite particle
    // the lattice: every vertex within h of a particle, and one more on each side for the
    // central differences (the CPU's blocks have the same margin)
    int lo[3];
    std::uint32_t dims[3];
    std::uint64_t total = 1;
    for (int a = 0; a < 3; ++a) {
        const double mn = fromOrderedBits(b[a]), mx = fromOrderedBits(b[3 + a]);
        const double l = std::floor((mn - h) / c) - 1.0, u = std::ceil((mx + h) / c) + 1.0;
        if (!(u - l < 1e7)) {
            m_skipped = true;
            return 0;
        }
        lo[a] = int(l);
        dims[a] = std::uint32_t(u - l) + 1u;
        total *= dims[a];
    }
    m_latticeVertices = total;
    if (total > kMaxVertices) {
        m_skipped = true;
        return 0;
    }
    const unsigned nv = unsigned(total);
    const unsigned cubes = (dims[0] - 1u) * (dims[1] - 1u) * (dims[2] - 1u);
    // 2. the field
    m_density.reserve(std::size_t(nv) * 4);
    m_density.bind(27);
    setLattice(m_ctx.gl(), m_field, lo, dims, c);
    m_field.set("nVertices", nv);
    m_field.set("h", h);
    m_field.set("invCellEdge", 1.f / grid.supportRadius());
    m_field.set("tableMask", grid.tableMask());
    m_field.set("coef", float(double(m_settings.particleMass) * 315.0 / (64.0 * kPi * std::pow(double(h), 9.0))));
    m_field.run(nv);
    // 3. cases and counts (one word more: the scan's total)
    m_counts.reserve((std::size_t(cubes) + 1) * 4);
    m_counts.bind(11);
    m_tables.bind(28);
    setLattice(m_ctx.gl(), m_cases, lo, dims, c);
    m_cases.set("iso", m_settings.isoDensity);
    m_cases.set("nCubes", cubes);
    m_cases.run(cubes + 1);
    // 4. the offsets; the total back
    m_scan.run(m_counts, cubes + 1);
    std::uint32_t tris = 0;
    m_ctx.gl().GetNamedBufferSubData(m_counts.id(), GLintptr(cubes) * 4, 4, &tris);
    // 5. the triangles, with the particles per column first for their depth (FluidNode's
    // columns of 4 r; a table of >= 2 n buckets)
    if (tris > 0) {
        const float columnEdge = 4.f * m_radius;
        std::uint32_t buckets = 1;
        while (buckets < 2u * n) buckets <<= 1;
        if (!m_terrain.present()) buckets = 1;
        m_columnCounts.zero(std::size_t(buckets) * 4);
        m_columnCounts.bind(30);
        if (m_terrain.present()) {
            grid.bindGrid();  // the positions at 0-2
            m_columns.set("n", n);
            m_columns.set("columnEdge", columnEdge);
            m_columns.set("columnMask", buckets - 1u);
            m_columns.run(n);
        }
        m_vertices.reserve(std::size_t(tris) * 3 * kFloatsPerVertex * 4);
        m_density.bind(27);
        m_counts.bind(11);
        m_tables.bind(28);
        m_vertices.bind(29);
        setLattice(m_ctx.gl(), m_emit, lo, dims, c);
        m_emit.set("iso", m_settings.isoDensity);
        m_emit.set("nCubes", cubes);
        m_terrain.use(m_emit);
        m_emit.set("hasTerrain", m_terrain.present() ? 1 : 0);
        const float s = 2.f * m_radius;
        m_emit.set("perParticle", s * s * s / (9.f * columnEdge * columnEdge));
        m_emit.set("columnEdge", columnEdge);
        m_emit.set("columnMask", buckets - 1u);
        m_emit.run(cubes);
    }
    m_ctx.check("the gpu surface");
    m_triangles = tris;
    return tris;
}

std::vector<float> GpuSurface::downloadVertices() const {
    std::vector<float> v;
    m_vertices.download(v, std::size_t(m_triangles) * 3 * kFloatsPerVertex);
    return v;
}

}  // namespace gisfluid::gpu
