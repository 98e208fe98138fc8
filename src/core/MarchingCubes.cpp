/// @file MarchingCubes.cpp
/// Sparse, block-based marching cubes over the poly6 density of a particle set
/// (Wang et al. 2012 §5, steps 2-6; tables of Lorensen & Cline 1987 / Bourke 1994).
///
/// The lattice is global: vertex (i, j, k) sits at (i, j, k) * cellSize, so the result does not
/// depend on where the particles start. Vertices live in dense blocks of 8^3 floats, found
/// through an open-addressing hash map from block coordinates; only the blocks within reach of
/// some particle are stored, and a vertex outside every block reads as density 0 (it is
/// outside every support h).
///
/// 1. Bin: each particle goes to the block holding its lattice cell (a counting sort, stable,
///    so the order inside a bin is the input order). Each bin adds the blocks its particles'
///    supports reach, with one vertex of margin below (a cell whose upper corners were reached
///    has its lower corner in a stored block, so cells are enumerated from stored blocks).
/// 2. Density, eq. (2.1) with A = rho: rho(x_v) = sum_j m W_poly6(|x_v - x_j|^2, h). Gathered
///    block by block (in parallel, each block written by one thread) from the particles of the
///    bins around it, in a fixed order, so the field is the same whatever the thread count.
/// 3. Vertices: for each block whose corners straddle the iso density, the block and its
///    neighbours are copied into a padded 11^3 scratch array (one vertex of margin below, two
///    above) so that corners and central differences are plain array reads. Each crossed
///    lattice edge is OWNED by the block holding its lower vertex and gets exactly one mesh
///    vertex there: linear interpolation of the density along the edge; normal = -grad rho by
///    central differences at both ends, interpolated along the edge and normalised, so it
///    points out of the fluid.
/// 4. Triangles: the block's 8^3 cells are classified with the 256-case table (corner >= iso
///    is inside) and their triangles refer to edges by (owning block, slot); once every
///    block's vertex count is known (prefix sum in sorted block order) the references become
///    global indices, so every triangle around an edge shares its one vertex.
///
/// Blocks are numbered in sorted key order and every per-block result is concatenated in that
/// order, so the mesh (numbering included) depends only on the input, not on the threads.
/// Every buffer lives in Impl and is cleared, not freed, between calls.
#include "gisfluid/core/MarchingCubes.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "MarchingCubesTables.h"
#include "gisfluid/core/Kernels.h"

namespace gisfluid {
namespace {
constexpr int kBlockShift = 3;
constexpr int kBlock = 1 << kBlockShift;  // vertices per block edge
constexpr int kBlockVerts = kBlock * kBlock * kBlock;
constexpr int kPad = kBlock + 3;  // scratch covers local coordinates -1 .. kBlock + 1
constexpr std::uint32_t kEmpty = std::numeric_limits<std::uint32_t>::max();
/// Lattice indices are kept in int32; a particle further than this many cells from the origin
/// cannot be indexed and is skipped.
constexpr double kMaxIndex = 1 << 29;
/// A support wider than this many cells (h / cellSize) is a misconfiguration that would sample
/// (2 h / cellSize)^3 vertices a particle; it gives an empty mesh instead of exhausting memory.
constexpr double kMaxSupportCells = 64;

inline int floorDiv(int a, int b) {
    const int q = a / b;
    return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
}

inline std::uint64_t mix64(std::uint64_t x) {  // splitmix64 finaliser
    x ^= x >> 30;
    x *= 0xbf58476d1ce4e5b9ULL;
    x ^= x >> 27;
    x *= 0x94d049bb133111ebULL;
    x ^= x >> 31;
    return x;
}

struct Key4 {
    std::int32_t x, y, z, w;  // w: edge axis (0 for block keys)
    bool operator==(const Key4& o) const { return x == o.x && y == o.y && z == o.z && w == o.w; }
    std::uint64_t hash() const {
        const std::uint64_t a = (std::uint64_t(std::uint32_t(x)) << 32) | std::uint32_t(y);
        const std::uint64_t b = (std::uint64_t(std::uint32_t(z)) << 32) | std::uint32_t(w);
        return mix64(a ^ mix64(b + 0x9e3779b97f4a7c15ULL));
    }
    bool operator<(const Key4& o) const {
        if (z != o.z) return z < o.z;
        if (y != o.y) return y < o.y;
        return x < o.x;
    }
};

/// Open-addressing (linear probing) map Key4 -> uint32. clear() keeps the capacity, so a map
/// that has grown once does not allocate again for inputs of the same size.
class KeyMap {
public:
    void clear() {
        std::fill(m_values.begin(), m_values.end(), kEmpty);
        m_size = 0;
    }
    std::uint32_t find(const Key4& k) const {
        if (m_values.empty()) return kEmpty;
        for (std::size_t i = k.hash() & m_mask;; i = (i + 1) & m_mask) {
            if (m_values[i] == kEmpty) return kEmpty;
            if (m_keys[i] == k) return m_values[i];
        }
    }
    /// Returns the slot's value; if the key was absent, stores `value` first and sets inserted.
    std::uint32_t findOrInsert(const Key4& k, std::uint32_t value, bool& inserted) {
        if ((m_size + 1) * 2 > m_values.size()) grow();
        for (std::size_t i = k.hash() & m_mask;; i = (i + 1) & m_mask) {
            if (m_values[i] == kEmpty) {
                m_keys[i] = k;
                m_values[i] = value;
                ++m_size;
                inserted = true;
                return value;
            }
            if (m_keys[i] == k) {
                inserted = false;
                return m_values[i];
            }
        }
    }

private:
    void grow() {
        const std::size_t cap = m_values.empty() ? 1024 : m_values.size() * 2;
        std::vector<Key4> oldKeys(cap);
        std::vector<std::uint32_t> oldValues(cap, kEmpty);
        oldKeys.swap(m_keys);
        oldValues.swap(m_values);
        m_mask = cap - 1;
        for (std::size_t j = 0; j < oldValues.size(); ++j) {
            if (oldValues[j] == kEmpty) continue;
            std::size_t i = oldKeys[j].hash() & m_mask;
            while (m_values[i] != kEmpty) i = (i + 1) & m_mask;
            m_keys[i] = oldKeys[j];
            m_values[i] = oldValues[j];
        }
    }
    std::vector<Key4> m_keys;
    std::vector<std::uint32_t> m_values;
    std::size_t m_mask = 0;
    std::size_t m_size = 0;
};

}  // namespace

struct MarchingCubes::Impl {
    /// A particle as the gather reads it: position and the lattice vertex range of its support.
    struct Sorted {
        float x, y, z;
        std::int32_t lo[3], hi[3];
    };
    /// Per-block results of steps 3-4.
    struct BlockOut {
        bool crossed = false;
        std::uint32_t base = 0;              ///< global index of the block's first vertex
        std::vector<float> positions, normals;
        std::vector<std::uint32_t> edgeSlot;  ///< (local vertex * 3 + axis) -> local vertex id
        std::vector<std::uint32_t> refs;      ///< triangle corners: (neighbour code << 16) | slot
    };

    // step 1
    std::vector<std::int32_t> plo, phi;   ///< 3 ints a particle (kept for the binning)
    std::vector<std::uint32_t> binOf;     ///< particle -> bin (kEmpty: skipped)
    KeyMap binMap;                        ///< home block coordinates -> bin
    std::vector<Key4> binKeys;
    std::vector<std::int32_t> binBox;     ///< 6 ints a bin: vertex range of its supports
    std::vector<std::uint32_t> binStart;  ///< bin -> first sorted particle (size bins + 1)
    std::vector<std::uint32_t> cursor;    ///< write positions of the counting sort
    std::vector<Sorted> sorted;
    KeyMap blockMap;                      ///< block coordinates -> block number (sorted order)
    std::vector<Key4> blockKeys;          ///< block number -> block coordinates
    // step 2
    std::vector<float> density;           ///< kBlockVerts floats a block
    std::vector<std::uint32_t> sampledCount;
    // steps 3-4
    std::vector<BlockOut> blocks;
    std::vector<std::size_t> refBase;     ///< block -> first index of its triangles in the mesh

    void clear() {
        binOf.clear();
        binMap.clear();
        binKeys.clear();
        binBox.clear();
        binStart.clear();
        sorted.clear();
        blockMap.clear();
        blockKeys.clear();
    }
};

MarchingCubes::MarchingCubes(const MarchingCubesSettings& settings)
    : m_settings(settings), m_impl(std::make_shared<Impl>()) {}

void MarchingCubes::extract(const float* x, const float* y, const float* z, std::size_t n,
                            SurfaceMesh& out) {
    using namespace mc_tables;
    out.clear();
    m_stats = Stats{};
    Impl& im = *m_impl;
    im.clear();

    const double c = m_settings.cellSize;
    const float h = m_settings.supportRadius;
    const float mass = m_settings.particleMass;
    const float iso = m_settings.isoDensity;
    if (n == 0 || x == nullptr || y == nullptr || z == nullptr) return;
    // A non-positive iso level would put the whole (unbounded) space inside the fluid.
    if (!(c > 0.0) || !std::isfinite(c) || !(h > 0.f) || !std::isfinite(h) || !(mass > 0.f) ||
        !std::isfinite(mass) || !(iso > 0.f) || !std::isfinite(iso) || h / c > kMaxSupportCells ||
        n >= std::size_t(kEmpty))
        return;
    const Poly6Kernel kernel(h);
    if (!(kernel.coef > 0.f) || !std::isfinite(kernel.coef * mass)) return;  // h^9 out of float range
    const float h2 = kernel.h2;
    const double invC = 1.0 / c;
    const std::int64_t np = std::int64_t(n);

    // ---- 1. bin the particles by the block of their cell; collect the blocks they reach ----
    im.plo.resize(3 * n);
    im.phi.resize(3 * n);
    im.binOf.assign(n, kEmpty);
#pragma omp parallel for schedule(static)
    for (std::int64_t p = 0; p < np; ++p) {
        const double pos[3] = {x[p], y[p], z[p]};
        bool ok = true;
        for (int a = 0; a < 3; ++a)
            if (!std::isfinite(pos[a]) || std::abs(pos[a]) * invC > kMaxIndex) ok = false;
        if (!ok) {
            im.plo[3 * p] = 1;  // lo > hi marks a skipped particle
            im.phi[3 * p] = 0;
            continue;
        }
        for (int a = 0; a < 3; ++a) {
            im.plo[3 * p + a] = std::int32_t(std::ceil((pos[a] - h) * invC));
            im.phi[3 * p + a] = std::int32_t(std::floor((pos[a] + h) * invC));
        }
    }
    for (std::size_t p = 0; p < n; ++p) {
        const std::int32_t* lo = &im.plo[3 * p];
        const std::int32_t* hi = &im.phi[3 * p];
        if (lo[0] > hi[0]) continue;
        const Key4 home{floorDiv(int(std::floor(x[p] * invC)), kBlock), floorDiv(int(std::floor(y[p] * invC)), kBlock),
                        floorDiv(int(std::floor(z[p] * invC)), kBlock), 0};
        bool inserted = false;
        const std::uint32_t bin = im.binMap.findOrInsert(home, std::uint32_t(im.binKeys.size()), inserted);
        if (inserted) {
            im.binKeys.push_back(home);
            im.binStart.push_back(0);
            for (int a = 0; a < 3; ++a) im.binBox.push_back(lo[a] - 1);
            for (int a = 0; a < 3; ++a) im.binBox.push_back(hi[a]);
        }
        std::int32_t* box = &im.binBox[6 * std::size_t(bin)];
        for (int a = 0; a < 3; ++a) {
            box[a] = std::min(box[a], lo[a] - 1);
            box[3 + a] = std::max(box[3 + a], hi[a]);
        }
        im.binOf[p] = bin;
        ++im.binStart[bin];
    }
    const std::size_t nBins = im.binKeys.size();
    if (nBins == 0) return;
    {  // counting sort: binStart becomes the first sorted index of each bin
        std::uint32_t sum = 0;
        for (std::size_t b = 0; b < nBins; ++b) {
            const std::uint32_t cnt = im.binStart[b];
            im.binStart[b] = sum;
            sum += cnt;
        }
        im.binStart.push_back(sum);
        im.sorted.resize(sum);
        std::vector<std::uint32_t>& fill = im.cursor;
        fill.assign(im.binStart.begin(), im.binStart.end() - 1);
        for (std::size_t p = 0; p < n; ++p) {
            const std::uint32_t bin = im.binOf[p];
            if (bin == kEmpty) continue;
            Impl::Sorted& s = im.sorted[fill[bin]++];
            s.x = x[p];
            s.y = y[p];
            s.z = z[p];
            for (int a = 0; a < 3; ++a) {
                s.lo[a] = im.plo[3 * p + a];
                s.hi[a] = im.phi[3 * p + a];
            }
        }
    }
    // blocks: every block a bin's supports (plus the margin below) reach; deduplicated through
    // the block map, then renumbered in sorted key order
    for (std::size_t b = 0; b < nBins; ++b) {
        const std::int32_t* box = &im.binBox[6 * b];
        int blo[3], bhi[3];
        for (int a = 0; a < 3; ++a) {
            blo[a] = floorDiv(box[a], kBlock);
            bhi[a] = floorDiv(box[3 + a], kBlock);
        }
        for (int bz = blo[2]; bz <= bhi[2]; ++bz)
            for (int by = blo[1]; by <= bhi[1]; ++by)
                for (int bx = blo[0]; bx <= bhi[0]; ++bx) {
                    bool inserted = false;
                    const Key4 k{bx, by, bz, 0};
                    im.blockMap.findOrInsert(k, 0, inserted);
                    if (inserted) im.blockKeys.push_back(k);
                }
    }
    std::sort(im.blockKeys.begin(), im.blockKeys.end());
    im.blockMap.clear();
    for (std::size_t b = 0; b < im.blockKeys.size(); ++b) {
        bool inserted = false;
        im.blockMap.findOrInsert(im.blockKeys[b], std::uint32_t(b), inserted);
    }
    const std::size_t nBlocks = im.blockKeys.size();
    const std::int64_t nb64 = std::int64_t(nBlocks);

    // ---- 2. density on the stored vertices, eq. (2.1), gathered block by block ----
    // A particle's support spans at most ceil(h / c) vertices either side of its cell, so the
    // bins that reach a block lie within `reach` blocks of it.
    const int reach = std::max(1, (int(std::ceil(double(h) * invC)) + 1 + kBlock - 1) / kBlock);
    const float cf = float(c);
    const float mc = mass * kernel.coef;  // m * 315 / (64 pi h^9)
    im.density.resize(nBlocks * kBlockVerts);
    im.sampledCount.assign(nBlocks, 0);
#pragma omp parallel for schedule(dynamic, 4)
    for (std::int64_t b = 0; b < nb64; ++b) {
        const Key4 key = im.blockKeys[std::size_t(b)];
        float* dens = im.density.data() + std::size_t(b) * kBlockVerts;
        std::fill(dens, dens + kBlockVerts, 0.f);
        const int g0[3] = {key.x * kBlock, key.y * kBlock, key.z * kBlock};
        for (int oz = -reach; oz <= reach; ++oz)
            for (int oy = -reach; oy <= reach; ++oy)
                for (int ox = -reach; ox <= reach; ++ox) {
                    const std::uint32_t bin = im.binMap.find(Key4{key.x + ox, key.y + oy, key.z + oz, 0});
                    if (bin == kEmpty) continue;
                    for (std::uint32_t q = im.binStart[bin]; q < im.binStart[bin + 1]; ++q) {
                        const Impl::Sorted& s = im.sorted[q];
                        const int i0 = std::max(s.lo[0], g0[0]), i1 = std::min(s.hi[0], g0[0] + kBlock - 1);
                        const int j0 = std::max(s.lo[1], g0[1]), j1 = std::min(s.hi[1], g0[1] + kBlock - 1);
                        const int k0 = std::max(s.lo[2], g0[2]), k1 = std::min(s.hi[2], g0[2] + kBlock - 1);
                        if (i0 > i1 || j0 > j1 || k0 > k1) continue;
                        // the particle relative to the block's first vertex (small numbers,
                        // so float keeps its precision far from the origin too)
                        const float qx = float(double(s.x) - g0[0] * c);
                        const float qy = float(double(s.y) - g0[1] * c);
                        const float qz = float(double(s.z) - g0[2] * c);
                        const int ia = i0 - g0[0], ib = i1 - g0[0];
                        for (int k = k0; k <= k1; ++k) {
                            const float dz = float(k - g0[2]) * cf - qz;
                            const float remZ = h2 - dz * dz;
                            if (remZ <= 0.f) continue;
                            for (int j = j0; j <= j1; ++j) {
                                const float dy = float(j - g0[1]) * cf - qy;
                                const float rem = remZ - dy * dy;  // h^2 - dy^2 - dz^2
                                if (rem <= 0.f) continue;
                                // all 8 vertices of the row at once (vectorised), masked
                                // to the support: the vertices with dx^2 < rem
                                float* dr = dens + ((k - g0[2]) * kBlock + (j - g0[1])) * kBlock;
                                for (int i = 0; i < kBlock; ++i) {
                                    const float dx = float(i) * cf - qx;
                                    const float d = rem - dx * dx;  // h^2 - r^2
                                    const bool in = d > 0.f && i >= ia && i <= ib;
                                    dr[i] += in ? mc * (d * d * d) : 0.f;
                                }
                            }
                        }
                    }
                }
        std::uint32_t cnt = 0;  // vertices within h of some particle
        for (int v = 0; v < kBlockVerts; ++v) cnt += dens[v] > 0.f;
        im.sampledCount[std::size_t(b)] = cnt;
    }
    for (std::uint32_t cnt : im.sampledCount) m_stats.verticesSampled += cnt;

    // ---- 3./4. vertices on the owned crossed edges, triangles as edge references ----
    if (im.blocks.size() < nBlocks) im.blocks.resize(nBlocks);
    constexpr int sStride[3] = {1, kPad, kPad * kPad};
    int cornerOff[8];
    for (int v = 0; v < 8; ++v)
        cornerOff[v] = kCorner[v][0] * sStride[0] + kCorner[v][1] * sStride[1] + kCorner[v][2] * sStride[2];
    auto sIdx = [](int lx, int ly, int lz) { return ((lz + 1) * kPad + (ly + 1)) * kPad + (lx + 1); };
    std::size_t cellsVisited = 0;
#pragma omp parallel reduction(+ : cellsVisited)
    {
        std::vector<float> scratch(kPad * kPad * kPad);
        float* S = scratch.data();
#pragma omp for schedule(dynamic, 4)
        for (std::int64_t b = 0; b < nb64; ++b) {
            Impl::BlockOut& bo = im.blocks[std::size_t(b)];
            bo.crossed = false;
            bo.positions.clear();
            bo.normals.clear();
            bo.refs.clear();
            const Key4 key = im.blockKeys[std::size_t(b)];
            // Fill the padded scratch from this block and its 26 neighbours (absent ones read 0).
            std::fill(scratch.begin(), scratch.end(), 0.f);
            for (int oz = -1; oz <= 1; ++oz)
                for (int oy = -1; oy <= 1; ++oy)
                    for (int ox = -1; ox <= 1; ++ox) {
                        const std::uint32_t nb = im.blockMap.find(Key4{key.x + ox, key.y + oy, key.z + oz, 0});
                        if (nb == kEmpty) continue;
                        const float* src = im.density.data() + std::size_t(nb) * kBlockVerts;
                        const int off[3] = {ox, oy, oz};
                        int l0[3], l1[3];  // local range of the scratch this neighbour covers
                        for (int a = 0; a < 3; ++a) {
                            l0[a] = off[a] < 0 ? -1 : (off[a] == 0 ? 0 : kBlock);
                            l1[a] = off[a] < 0 ? -1 : (off[a] == 0 ? kBlock - 1 : kBlock + 1);
                        }
                        for (int lz = l0[2]; lz <= l1[2]; ++lz)
                            for (int ly = l0[1]; ly <= l1[1]; ++ly)
                                for (int lx = l0[0]; lx <= l1[0]; ++lx) {
                                    const int sx = lx - ox * kBlock, sy = ly - oy * kBlock, sz = lz - oz * kBlock;
                                    S[sIdx(lx, ly, lz)] = src[(sz * kBlock + sy) * kBlock + sx];
                                }
                    }
            // Only the corners 0..kBlock (those of the block's cells, and the ends of its
            // owned edges) decide whether anything is crossed here.
            bool anyIn = false, anyOut = false;
            for (int lz = 0; lz <= kBlock; ++lz)
                for (int ly = 0; ly <= kBlock; ++ly)
                    for (int lx = 0; lx <= kBlock; ++lx) {
                        if (S[sIdx(lx, ly, lz)] >= iso)
                            anyIn = true;
                        else
                            anyOut = true;
                    }
            if (!anyIn || !anyOut) continue;
            bo.crossed = true;
            cellsVisited += kBlockVerts;

            // owned edges: lower vertex in this block, along +x, +y or +z
            bo.edgeSlot.assign(3 * kBlockVerts, kEmpty);
            const int gx0 = key.x * kBlock, gy0 = key.y * kBlock, gz0 = key.z * kBlock;
            for (int lz = 0; lz < kBlock; ++lz)
                for (int ly = 0; ly < kBlock; ++ly)
                    for (int lx = 0; lx < kBlock; ++lx) {
                        const int s0 = sIdx(lx, ly, lz);
                        const float v0 = S[s0];
                        for (int axis = 0; axis < 3; ++axis) {
                            const int s1 = s0 + sStride[axis];
                            const float v1 = S[s1];
                            if ((v0 >= iso) == (v1 >= iso)) continue;
                            // v0 != v1 since exactly one of them is >= iso; keep the vertex off
                            // the corners so that no two vertices (and no triangle) collapse.
                            float t = (iso - v0) / (v1 - v0);
                            t = std::min(std::max(t, 1e-4f), 1.f - 1e-4f);
                            double p[3] = {double(gx0 + lx), double(gy0 + ly), double(gz0 + lz)};
                            p[axis] += t;
                            float nrm[3];
                            for (int a = 0; a < 3; ++a) {
                                const float g0 = S[s0 + sStride[a]] - S[s0 - sStride[a]];
                                const float g1 = S[s1 + sStride[a]] - S[s1 - sStride[a]];
                                nrm[a] = -((1.f - t) * g0 + t * g1);
                            }
                            float len = std::sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]);
                            if (!(len > 0.f) || !std::isfinite(len)) {
                                // flat difference stencil: fall back to the edge's own direction
                                nrm[0] = nrm[1] = nrm[2] = 0.f;
                                nrm[axis] = v0 > v1 ? 1.f : -1.f;
                                len = 1.f;
                            }
                            bo.edgeSlot[((lz * kBlock + ly) * kBlock + lx) * 3 + axis] =
                                std::uint32_t(bo.positions.size() / 3);
                            for (int a = 0; a < 3; ++a) {
                                bo.positions.push_back(float(p[a] * c));
                                bo.normals.push_back(nrm[a] / len);
                            }
                        }
                    }

            // cells: lower corner in this block
            for (int lz = 0; lz < kBlock; ++lz)
                for (int ly = 0; ly < kBlock; ++ly)
                    for (int lx = 0; lx < kBlock; ++lx) {
                        const int base = sIdx(lx, ly, lz);
                        int cube = 0;
                        for (int v = 0; v < 8; ++v)
                            if (S[base + cornerOff[v]] >= iso) cube |= 1 << v;
                        if (kEdgeTable[cube] == 0) continue;
                        const std::int8_t* tri = kTriTable[cube];
                        for (int t = 0; t < 16 && tri[t] >= 0; ++t) {
                            const int e = tri[t];
                            const int cl = kEdgeLower[e];
                            const int ex = lx + kCorner[cl][0], ey = ly + kCorner[cl][1], ez = lz + kCorner[cl][2];
                            const std::uint32_t code = std::uint32_t((ex >> kBlockShift) | ((ey >> kBlockShift) << 1) |
                                                                     ((ez >> kBlockShift) << 2));
                            const std::uint32_t slot =
                                std::uint32_t((((ez & (kBlock - 1)) * kBlock + (ey & (kBlock - 1))) * kBlock +
                                               (ex & (kBlock - 1))) * 3 + kEdgeAxis[e]);
                            bo.refs.push_back((code << 16) | slot);
                        }
                    }
        }
    }
    m_stats.cellsVisited = cellsVisited;

    // ---- prefix sum of the vertex counts; resolve the references into global indices ----
    std::size_t nVerts = 0, nRefs = 0;
    std::vector<std::size_t>& refBase = im.refBase;
    refBase.assign(nBlocks + 1, 0);
    for (std::size_t b = 0; b < nBlocks; ++b) {
        Impl::BlockOut& bo = im.blocks[b];
        bo.base = std::uint32_t(nVerts);
        refBase[b] = nRefs;
        if (!bo.crossed) continue;
        nVerts += bo.positions.size() / 3;
        nRefs += bo.refs.size();
    }
    if (nVerts >= std::size_t(kEmpty)) return;  // cannot be indexed in 32 bits
    out.positions.resize(3 * nVerts);
    out.normals.resize(3 * nVerts);
    out.indices.resize(nRefs);
#pragma omp parallel for schedule(dynamic, 8)
    for (std::int64_t b = 0; b < nb64; ++b) {
        const Impl::BlockOut& bo = im.blocks[std::size_t(b)];
        if (!bo.crossed) continue;
        std::copy(bo.positions.begin(), bo.positions.end(), out.positions.begin() + 3 * std::size_t(bo.base));
        std::copy(bo.normals.begin(), bo.normals.end(), out.normals.begin() + 3 * std::size_t(bo.base));
        const Key4 key = im.blockKeys[std::size_t(b)];
        const Impl::BlockOut* nbOut[8];
        for (int code = 0; code < 8; ++code) {
            const std::uint32_t nb = code == 0 ? std::uint32_t(b)
                                               : im.blockMap.find(Key4{key.x + (code & 1), key.y + ((code >> 1) & 1),
                                                                       key.z + ((code >> 2) & 1), 0});
            nbOut[code] = nb == kEmpty ? nullptr : &im.blocks[nb];
        }
        std::uint32_t* dst = out.indices.data() + refBase[std::size_t(b)];
        for (std::uint32_t ref : bo.refs) {
            // The owner is stored (the edge's inside end is reached by a particle whose bin
            // stored every block down to one vertex below its support) and crossed (the
            // edge's ends lie in its corner range 0..kBlock), so it made the vertex.
            const Impl::BlockOut* owner = nbOut[ref >> 16];
            *dst++ = owner->base + owner->edgeSlot[ref & 0xffffu];
        }
    }
    m_stats.triangles = out.triangleCount();
}

}  // namespace gisfluid
