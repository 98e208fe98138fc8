#include "gisfluid/gpu/GpuSurface.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "gisfluid/core/MarchingCubesTables.h"
#include "gisfluid/gpu/GpuSimulation.h"

namespace gisfluid::gpu {
namespace {

constexpr double kPi = 3.14159265358979323846;

const MarchingCubesSettings& supported(const MarchingCubesSettings& s) {
    if (s.kernel == SurfaceKernel::Anisotropic && !validAnisotropySettings(s.anisotropy))
        throw GpuError("the GPU surface: the anisotropic kernel's settings are out of range (AnisotropySettings)");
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
struct LatticeUniforms {
    int lo[3];
    std::uint32_t dims[3];
    float cell;
    int sparse;
    std::uint32_t brickDims[3];
    std::uint32_t brickMask;
};

void setLattice(const GlApi& gl, const ComputeProgram& p, const LatticeUniforms& u) {
    auto has = [&](const char* name) { return gl.GetUniformLocation(p.id(), name) >= 0; };
    const char* loNames[3] = {"loX", "loY", "loZ"};
    const char* dimNames[3] = {"dimX", "dimY", "dimZ"};
    for (int a = 0; a < 3; ++a) {
        if (has(loNames[a])) p.set(loNames[a], u.lo[a]);
        if (has(dimNames[a])) p.set(dimNames[a], unsigned(u.dims[a]));
    }
    if (has("cell")) p.set("cell", u.cell);
    if (has("sparse")) p.set("sparse", u.sparse);
    if (has("brickDimX")) p.set("brickDimX", unsigned(u.brickDims[0]));
    if (has("brickDimY")) p.set("brickDimY", unsigned(u.brickDims[1]));
    if (has("brickMask")) p.set("brickMask", unsigned(u.brickMask));
}

}  // namespace

MarchingCubesSettings GpuSurface::settingsFor(const SimulationConfig& config, float isoFraction, SurfaceKernel kernel) {
    MarchingCubesSettings ms;
    ms.kernel = kernel;
    ms.cellSize = config.particleRadius;
    ms.supportRadius = config.solver.supportRadius;
    ms.particleMass = config.solver.particleMass;
    ms.isoDensity = isoFraction * config.solver.restDensity;
    return ms;
}

GpuSurface::GpuSurface(ComputeContext& ctx, const MarchingCubesSettings& settings, const Heightfield* terrain,
                       float particleRadius, Lattice lattice)
    : m_ctx(ctx), m_settings(supported(settings)), m_radius(particleRadius > 0.f ? particleRadius : settings.cellSize),
      m_lattice(lattice), m_box(ctx.gl(), "surface_box.comp"), m_bricks(ctx.gl(), "surface_bricks.comp"),
      m_field(ctx.gl(), "surface_field.comp"),
      m_cases(ctx.gl(), "surface_cases.comp"), m_columns(ctx.gl(), "surface_columns.comp"),
      m_emit(ctx.gl(), "surface_emit.comp"), m_scan(ctx.gl(), "surface"), m_terrain(ctx.gl(), terrain), m_bounds(ctx.gl()),
      m_brickTable(ctx.gl()), m_tables(ctx.gl()), m_density(ctx.gl()), m_counts(ctx.gl()), m_columnCounts(ctx.gl()), m_vertices(ctx.gl()),
      m_kernels(ctx.gl()), m_slotKernels(ctx.gl()) {
    if (m_settings.kernel == SurfaceKernel::Anisotropic) {
        m_anisotropic = true;
        m_anisoPass = ComputeProgram(ctx.gl(), "surface_aniso.comp");
        m_fieldAniso = ComputeProgram(ctx.gl(), "surface_field_aniso.comp");
        m_kernelSlots = ComputeProgram(ctx.gl(), "surface_kernel_slots.comp");
        m_kernelGrid = std::make_unique<GpuNeighbors>(ctx);
        m_centreGrid = std::make_unique<GpuNeighbors>(ctx);
    }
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
        m_skipReason.clear();
        return 0;
    }
    const GpuVelocityBuffers v{sim.velocityBuffer(0), sim.velocityBuffer(1), sim.velocityBuffer(2)};
    // the anisotropic kernels build grids of their own on the positions: the particles' grid
    // would be rebuilt for nothing
    return extract(m_anisotropic ? sim.currentPositions() : sim.currentGrid(), v);
}

std::uint32_t GpuSurface::skip(std::string reason) {
    m_skipped = true;
    m_skipReason = std::move(reason);
    return 0;
}

float GpuSurface::centreCellEdge() const {
    // >= every reach (1.0001 / min inv <= 1.0001 maxStretch), so the 27 cells hold each kernel
    // reaching a vertex
    return m_settings.anisotropy.maxStretch * m_settings.supportRadius * 1.001f;
}

void GpuSurface::computeKernels(const GpuNeighbors& grid) {
    if (!m_anisotropic) throw GpuError("the GPU surface: computeKernels needs the anisotropic kernel");
    const GlApi& gl = m_ctx.gl();
    const std::size_t n = grid.size();
    const AnisotropySettings& as = m_settings.anisotropy;
    const float h = m_settings.supportRadius, ri = as.neighbourRadius * h;
    // 0a. the positions copied into the kernel grid (the given grid's stay as they are)
    std::vector<GpuBuffer*> kb = m_kernelGrid->particleBuffers(), cb = m_centreGrid->particleBuffers();
    for (int a = 0; a < 3; ++a) {
        kb[std::size_t(a)]->reserve(std::max<std::size_t>(n, 1) * 4);
        cb[std::size_t(a)]->reserve(std::max<std::size_t>(n, 1) * 4);
        if (n) gl.CopyNamedBufferSubData(grid.positions(a).id(), kb[std::size_t(a)]->id(), 0, 0, GLsizeiptr(n * 4));
    }
    m_kernels.reserve(std::max<std::size_t>(n, 1) * 8 * 4);
    m_kernelGrid->setSize(n);
    m_centreGrid->setSize(n);
    if (n == 0) return;
    gl.MemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
    m_kernelGrid->build(ri);
    // 0b. the kernels, the centres into the centre grid's positions
    m_kernelGrid->bindGrid();
    for (int a = 0; a < 3; ++a) cb[std::size_t(a)]->bind(16 + a);
    m_kernels.bind(19);
    m_anisoPass.set("n", unsigned(n));
    m_anisoPass.set("neighbourRadius", ri);
    m_anisoPass.set("invCellEdge", 1.f / m_kernelGrid->supportRadius());
    m_anisoPass.set("tableMask", m_kernelGrid->tableMask());
    m_anisoPass.set("smoothing", as.smoothing);
    m_anisoPass.set("maxRatio", as.maxRatio);
    m_anisoPass.set("minNeighbours", as.minNeighbours);
    m_anisoPass.set("sparseScale", as.sparseScale);
    m_anisoPass.set("maxStretch", as.maxStretch);
    m_anisoPass.run(unsigned(n));
    m_centreGrid->build(centreCellEdge());
    // 0c. the kernels in the centre grid's slot order, the reach in its SPos.w
    m_slotKernels.reserve(n * 8 * 4);
    m_centreGrid->bindGrid();
    m_kernels.bind(19);
    m_slotKernels.bind(21);
    m_kernelSlots.set("n", unsigned(n));
    m_kernelSlots.set("h", h);
    m_kernelSlots.run(unsigned(n));
    m_ctx.check("the gpu surface's anisotropic kernels");
}

AnisotropicKernels GpuSurface::downloadKernels() const {
    AnisotropicKernels k;
    if (!m_anisotropic || m_centreGrid->size() == 0) return k;
    const std::size_t n = m_centreGrid->size();
    m_centreGrid->downloadPositions(k.cx, k.cy, k.cz);
    std::vector<float> all;
    m_kernels.download(all, n * 8);
    k.g.resize(6 * n);
    k.det.resize(n);
    k.reach.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        for (int e = 0; e < 6; ++e) k.g[6 * i + std::size_t(e)] = all[8 * i + std::size_t(e)];
        k.det[i] = all[8 * i + 6];
        k.reach[i] = all[8 * i + 7];
    }
    return k;
}

std::uint32_t GpuSurface::extract(const GpuNeighbors& particles, const GpuVelocityBuffers& velocities) {
    m_triangles = 0;
    m_skipped = false;
    m_skipReason.clear();
    m_latticeVertices = m_boxVertices = m_activeBricks = 0;
    m_deepest = 0.f;
    m_deepestKnown = true;
    const GlApi& gl = m_ctx.gl();
    const unsigned n = unsigned(particles.size());
    const float h = m_settings.supportRadius, c = m_settings.cellSize;
    const bool sparse = m_lattice == Lattice::Sparse;
    if (n == 0) return 0;
    // the anisotropic field walks the kernels' centres (their own grid); the isotropic one the
    // particles' grid. The columns of the colours count the particles themselves.
    if (m_anisotropic) computeKernels(particles);
    const GpuNeighbors& grid = m_anisotropic ? *m_centreGrid : particles;
    // the farthest a particle's kernel reaches
    const float margin = m_anisotropic ? centreCellEdge() : h;
    if (!m_anisotropic && grid.supportRadius() < h)
        throw GpuError("the GPU surface's support " + std::to_string(h) + " m is over the grid's cell edge " +
                       std::to_string(grid.supportRadius()) + " m");
    // 1. the box: 6 words back (the buffer holds the brick count, the cap flag, the deepest
    // depth and the active brick list after them)
    m_bounds.reserve((kBoundsHeader + std::size_t(sparse ? kMaxActiveBricks : 0)) * 4);
    const std::uint32_t init[kBoundsHeader] = {0xffffffffu, 0xffffffffu, 0xffffffffu, 0u, 0u, 0u, 0u, 0u, 0u};
    m_bounds.uploadAt(0, init, kBoundsHeader);
    grid.bindGrid();
    m_bounds.bind(26);
    m_box.set("n", n);
    m_box.run(n);
    std::uint32_t b[6];
    gl.GetNamedBufferSubData(m_bounds.id(), 0, sizeof b, b);
    if (b[0] == 0xffffffffu) return 0;  // no finite particle
    // the lattice: every vertex within h of a particle, and one more on each side for the
    // central differences (the CPU's blocks have the same margin)
    LatticeUniforms lat{};
    lat.cell = c;
    lat.sparse = sparse ? 1 : 0;
    std::uint64_t total = 1, boxBricks = 1;
    for (int a = 0; a < 3; ++a) {
        const double mn = fromOrderedBits(b[a]), mx = fromOrderedBits(b[3 + a]);
        const double l = std::floor((mn - margin) / c) - 1.0, u = std::ceil((mx + margin) / c) + 1.0;
        if (!(u - l < 1e7))
            return skip("the water's box spans " + std::to_string(mx - mn) + " m on axis " + std::to_string(a) +
                        ", over 10^7 lattice cells of " + std::to_string(c) + " m");
        lat.lo[a] = int(l);
        lat.dims[a] = std::uint32_t(u - l) + 1u;
        // bricks over all the dims vertices (so that every vertex's brick has a key of its own)
        lat.brickDims[a] = (lat.dims[a] + kBrickEdge - 1u) / kBrickEdge;
        // (10^7 on each axis can overflow 64 bits: saturated, it still reads as over every cap)
        total = total > ~std::uint64_t(0) / lat.dims[a] ? ~std::uint64_t(0) : total * lat.dims[a];
        boxBricks *= lat.brickDims[a];
    }
    m_boxVertices = total;
    std::uint64_t nv = 0, cubes = 0;
    if (!sparse) {
        if (total > kMaxVertices)
            return skip("the water's box needs " + std::to_string(total) + " lattice vertices, over the dense lattice's " +
                        std::to_string(kMaxVertices));
        nv = total;
        cubes = std::uint64_t(lat.dims[0] - 1u) * (lat.dims[1] - 1u) * (lat.dims[2] - 1u);
        m_brickTable.reserve(8);  // bound, not read
    } else {
        if (boxBricks >= 0xffffffffull)
            return skip("the water's box holds " + std::to_string(boxBricks) + " bricks of " +
                        std::to_string(kBrickEdge) + "^3 cells, over the 2^32 a brick key can name");
        // 1b. the active bricks: a table of >= 2 entries per brick there can be (the cap, or
        // the box's bricks when fewer), so the probes stay short below the cap
        std::uint32_t entries = 2;
        while (entries < 2 * std::min<std::uint64_t>(boxBricks, kMaxActiveBricks)) entries <<= 1;
        lat.brickMask = entries - 1u;
        m_brickTable.reserve(std::size_t(entries) * 8);
        const std::uint32_t empty = 0xffffffffu;
        {
            const GpuProfiler::Scope timed(gl.profiler, "clear brick table (surface)");
            gl.ClearNamedBufferData(m_brickTable.id(), GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, &empty);
        }
        grid.bindGrid();  // the positions at 0-2
        m_bounds.bind(26);
        m_brickTable.bind(31);
        setLattice(gl, m_bricks, lat);
        m_bricks.set("n", n);
        m_bricks.set("h", h);
        m_bricks.set("anisotropic", m_anisotropic ? 1 : 0);
        if (m_anisotropic) m_kernels.bind(19);
        m_bricks.set("maxBricks", unsigned(kMaxActiveBricks));
        m_bricks.run(n);
        std::uint32_t found[2];
        gl.GetNamedBufferSubData(m_bounds.id(), 6 * 4, sizeof found, found);
        m_activeBricks = found[0];
        if (found[1] != 0u || found[0] > kMaxActiveBricks)
            return skip("the water's support reaches over " + std::to_string(kMaxActiveBricks) + " bricks of " +
                        std::to_string(kBrickEdge) + "^3 lattice cells (GpuSurface::kMaxActiveBricks; the dense box " +
                        "would need " + std::to_string(total) + " vertices)");
        nv = std::uint64_t(found[0]) * kBrickEdge * kBrickEdge * kBrickEdge;
        cubes = nv;
    }
    m_latticeVertices = nv;
    if (nv == 0) return 0;
    // 2. the field
    m_density.reserve(std::size_t(nv) * 4);
    m_density.bind(27);
    m_bounds.bind(26);
    m_brickTable.bind(31);
    const ComputeProgram& field = m_anisotropic ? m_fieldAniso : m_field;
    if (m_anisotropic) {
        grid.bindGrid();
        m_slotKernels.bind(21);
    }
    setLattice(gl, field, lat);
    field.set("nVertices", unsigned(nv));
    field.set("h", h);
    field.set("invCellEdge", 1.f / grid.supportRadius());
    field.set("tableMask", grid.tableMask());
    field.set("coef", float(double(m_settings.particleMass) * 315.0 / (64.0 * kPi * std::pow(double(h), 9.0))));
    field.run(unsigned(nv));
    // 3. cases and counts (one word more: the scan's total)
    m_counts.reserve((std::size_t(cubes) + 1) * 4);
    m_counts.bind(11);
    m_tables.bind(28);
    setLattice(gl, m_cases, lat);
    m_cases.set("iso", m_settings.isoDensity);
    m_cases.set("nCubes", unsigned(cubes));
    m_cases.run(unsigned(cubes) + 1);
    // 4. the offsets; the total back
    m_scan.run(m_counts, unsigned(cubes) + 1);
    std::uint32_t tris = 0;
    gl.GetNamedBufferSubData(m_counts.id(), GLintptr(cubes) * 4, 4, &tris);
    // 5. the triangles, with the particles (and their speeds) per column first for the colours
    // (FluidNode's columns of 4 r; a table of >= 2 n buckets, two words each)
    if (tris > 0) {
        const float columnEdge = 4.f * m_radius;
        const bool columns = m_terrain.present() || velocities.present();
        std::uint32_t buckets = 1;
        while (columns && buckets < 2u * n) buckets <<= 1;
        m_columnCounts.zero(std::size_t(buckets) * 8);
        m_columnCounts.bind(30);
        if (columns) {
            particles.bindGrid();  // the positions at 0-2
            if (velocities.present()) {
                gl.BindBufferBase(GL_SHADER_STORAGE_BUFFER, 13, velocities.x);
                gl.BindBufferBase(GL_SHADER_STORAGE_BUFFER, 14, velocities.y);
                gl.BindBufferBase(GL_SHADER_STORAGE_BUFFER, 15, velocities.z);
            }
            m_columns.set("n", n);
            m_columns.set("columnEdge", columnEdge);
            m_columns.set("columnMask", buckets - 1u);
            m_columns.set("hasVelocities", velocities.present() ? 1 : 0);
            m_columns.set("speedUnit", kSpeedUnit);
            m_columns.run(n);
        }
        m_vertices.reserve(std::size_t(tris) * 3 * kFloatsPerVertex * 4);
        m_density.bind(27);
        m_counts.bind(11);
        m_tables.bind(28);
        m_vertices.bind(29);
        m_bounds.bind(26);
        m_brickTable.bind(31);
        setLattice(gl, m_emit, lat);
        m_emit.set("iso", m_settings.isoDensity);
        m_emit.set("nCubes", unsigned(cubes));
        m_terrain.use(m_emit);
        m_emit.set("hasTerrain", m_terrain.present() ? 1 : 0);
        m_emit.set("hasSpeed", velocities.present() ? 1 : 0);
        const float s = 2.f * m_radius;
        m_emit.set("perParticle", s * s * s / (9.f * columnEdge * columnEdge));
        m_emit.set("columnEdge", columnEdge);
        m_emit.set("columnMask", buckets - 1u);
        m_emit.set("speedUnit", kSpeedUnit);
        m_emit.run(unsigned(cubes));
        m_deepestKnown = false;  // read back when asked (deepestDepth)
    }
    m_ctx.check("the gpu surface");
    m_triangles = tris;
    return tris;
}

float GpuSurface::deepestDepth() {
    if (!m_deepestKnown) {
        std::uint32_t bits = 0;
        m_ctx.gl().GetNamedBufferSubData(m_bounds.id(), kDeepestWord * 4, 4, &bits);
        float d = 0.f;
        std::memcpy(&d, &bits, sizeof d);
        m_deepest = std::isfinite(d) && d > 0.f ? d : 0.f;
        m_deepestKnown = true;
    }
    return m_deepest;
}

std::vector<float> GpuSurface::downloadVertices() const {
    std::vector<float> v;
    m_vertices.download(v, std::size_t(m_triangles) * 3 * kFloatsPerVertex);
    return v;
}

}  // namespace gisfluid::gpu
