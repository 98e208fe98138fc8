/// @file MarchingCubes.cpp
/// Sparse, block-based marching cubes over the poly6 density of a particle set.
///
/// 1. Splat: every particle adds m W_poly6(|x_v - x_j|^2) to the lattice vertices x_v within
///    its support h. The lattice is global (vertex (i, j, k) sits at (i, j, k) * cellSize), so
///    the result does not depend on where the particles start. Vertices live in dense blocks of
///    8^3 floats, found through an open-addressing hash map from block coordinates; a vertex
///    no particle reaches is never stored and reads as density 0 (it is outside every support).
/// 2. Classify: for each stored block, the 8^3 cells whose lower corner lies in it are
///    classified with the 256-case table (corners >= iso are inside). The block and its
///    neighbours are first copied into a padded 11^3 scratch array (one vertex of margin below,
///    two above) so that corners and central differences are plain array reads.
/// 3. Triangulate: each crossed lattice edge, keyed by its lower vertex and axis, gets exactly
///    one mesh vertex (linear interpolation of the density; normal = -grad rho by central
///    differences at both ends, interpolated along the edge, so it points out of the fluid),
///    shared by every triangle around that edge.
///
/// Every buffer (block pool, maps, scratch) lives in Impl and is cleared, not freed, between
/// calls. The work is serial and the blocks are visited in sorted key order, so the vertex
/// numbering depends only on the input (and, through float summation, on its order).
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
/// (or a support this many cells wide) cannot be indexed and is skipped.
constexpr double kMaxIndex = 1 << 29;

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
    KeyMap blockMap;                 ///< block coordinates -> block number
    std::vector<Key4> blockKeys;     ///< block number -> block coordinates
    std::vector<float> density;      ///< kBlockVerts floats a block
    std::vector<std::uint8_t> sampled;  ///< 1 where a particle reached the vertex
    std::vector<std::uint32_t> order;   ///< block numbers in key order
    KeyMap edgeMap;                  ///< (lower vertex, axis) -> mesh vertex
    std::vector<float> scratch = std::vector<float>(kPad * kPad * kPad);

    std::uint32_t block(const Key4& k) {
        bool inserted = false;
        const auto id = blockMap.findOrInsert(k, std::uint32_t(blockKeys.size()), inserted);
        if (inserted) {
            blockKeys.push_back(k);
            density.resize(density.size() + kBlockVerts, 0.f);
            sampled.resize(sampled.size() + kBlockVerts, 0);
        }
        return id;
    }
    void clear() {
        blockMap.clear();
        blockKeys.clear();
        density.clear();
        sampled.clear();
        order.clear();
        edgeMap.clear();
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
    if (!(c > 0.0) || !std::isfinite(c) || !(h > 0.f) || !std::isfinite(h) ||
        !std::isfinite(mass) || !std::isfinite(iso) || h / c > kMaxIndex)
        return;

    // ---- 1. splat m W_poly6 onto the lattice vertices within h of each particle ----
    const Poly6Kernel kernel(h);
    const float h2 = kernel.h2;
    const double invC = 1.0 / c;
    for (std::size_t p = 0; p < n; ++p) {
        const double px = x[p], py = y[p], pz = z[p];
        if (!std::isfinite(px) || !std::isfinite(py) || !std::isfinite(pz)) continue;
        if (std::abs(px) * invC > kMaxIndex || std::abs(py) * invC > kMaxIndex ||
            std::abs(pz) * invC > kMaxIndex)
            continue;
        const double pos[3] = {px, py, pz};
        int lo[3], hi[3], blo[3], bhi[3];
        for (int a = 0; a < 3; ++a) {
            lo[a] = int(std::ceil((pos[a] - h) * invC));
            hi[a] = int(std::floor((pos[a] + h) * invC));
            // One vertex of margin below: a cell whose upper corners were reached has its
            // lower corner in a stored block, so cells are enumerated from stored blocks only.
            blo[a] = floorDiv(lo[a] - 1, kBlock);
            bhi[a] = floorDiv(hi[a], kBlock);
        }
        for (int bz = blo[2]; bz <= bhi[2]; ++bz)
            for (int by = blo[1]; by <= bhi[1]; ++by)
                for (int bx = blo[0]; bx <= bhi[0]; ++bx) {
                    const std::uint32_t b = im.block(Key4{bx, by, bz, 0});
                    float* dens = im.density.data() + std::size_t(b) * kBlockVerts;
                    std::uint8_t* smp = im.sampled.data() + std::size_t(b) * kBlockVerts;
                    const int i0 = std::max(lo[0], bx * kBlock), i1 = std::min(hi[0], bx * kBlock + kBlock - 1);
                    const int j0 = std::max(lo[1], by * kBlock), j1 = std::min(hi[1], by * kBlock + kBlock - 1);
                    const int k0 = std::max(lo[2], bz * kBlock), k1 = std::min(hi[2], bz * kBlock + kBlock - 1);
                    for (int k = k0; k <= k1; ++k) {
                        const float dz = float(k * c - pz);
                        const float dz2 = dz * dz;
                        if (dz2 >= h2) continue;
                        for (int j = j0; j <= j1; ++j) {
                            const float dy = float(j * c - py);
                            const float dyz2 = dy * dy + dz2;
                            if (dyz2 >= h2) continue;
                            const int row = ((k - bz * kBlock) * kBlock + (j - by * kBlock)) * kBlock - bx * kBlock;
                            for (int i = i0; i <= i1; ++i) {
                                const float dx = float(i * c - px);
                                const float r2 = dx * dx + dyz2;
                                if (r2 >= h2) continue;
                                dens[row + i] += mass * kernel.W(r2);
                                smp[row + i] = 1;
                            }
                        }
                    }
                }
    }
    const std::size_t nBlocks = im.blockKeys.size();
    for (std::uint8_t s : im.sampled) m_stats.verticesSampled += s;

    // ---- 2./3. classify the cells of each stored block and triangulate ----
    im.order.resize(nBlocks);
    for (std::size_t b = 0; b < nBlocks; ++b) im.order[b] = std::uint32_t(b);
    std::sort(im.order.begin(), im.order.end(),
              [&](std::uint32_t a, std::uint32_t b) { return im.blockKeys[a] < im.blockKeys[b]; });

    float* S = im.scratch.data();
    auto sIdx = [](int lx, int ly, int lz) { return ((lz + 1) * kPad + (ly + 1)) * kPad + (lx + 1); };
    constexpr int sStride[3] = {1, kPad, kPad * kPad};
    // scratch offsets of the 8 corners of a cell, relative to its lower corner
    int cornerOff[8];
    for (int v = 0; v < 8; ++v)
        cornerOff[v] = kCorner[v][0] * sStride[0] + kCorner[v][1] * sStride[1] + kCorner[v][2] * sStride[2];

    for (std::uint32_t b : im.order) {
        const Key4 key = im.blockKeys[b];
        // Fill the padded scratch from this block and its 26 neighbours (absent ones read 0).
        std::fill(im.scratch.begin(), im.scratch.end(), 0.f);
        float vmax = -std::numeric_limits<float>::infinity();
        float vmin = std::numeric_limits<float>::infinity();
        for (int oz = -1; oz <= 1; ++oz)
            for (int oy = -1; oy <= 1; ++oy)
                for (int ox = -1; ox <= 1; ++ox) {
                    const std::uint32_t nb = im.blockMap.find(Key4{key.x + ox, key.y + oy, key.z + oz, 0});
                    if (nb == kEmpty) continue;
                    const float* src = im.density.data() + std::size_t(nb) * kBlockVerts;
                    // local range of the scratch this neighbour covers
                    const int off[3] = {ox, oy, oz};
                    int l0[3], l1[3];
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
        // Only the corners 0..kBlock (the cells' corners) decide whether any cell is crossed.
        for (int lz = 0; lz <= kBlock; ++lz)
            for (int ly = 0; ly <= kBlock; ++ly)
                for (int lx = 0; lx <= kBlock; ++lx) {
                    const float v = S[sIdx(lx, ly, lz)];
                    vmax = std::max(vmax, v);
                    vmin = std::min(vmin, v);
                }
        if (vmax < iso || vmin >= iso) continue;  // no cell of this block is crossed

        const int gx0 = key.x * kBlock, gy0 = key.y * kBlock, gz0 = key.z * kBlock;
        for (int lz = 0; lz < kBlock; ++lz)
            for (int ly = 0; ly < kBlock; ++ly)
                for (int lx = 0; lx < kBlock; ++lx) {
                    const int base = sIdx(lx, ly, lz);
                    int cube = 0;
                    for (int v = 0; v < 8; ++v)
                        if (S[base + cornerOff[v]] >= iso) cube |= 1 << v;
                    ++m_stats.cellsVisited;
                    const unsigned edges = kEdgeTable[cube];
                    if (edges == 0) continue;
                    std::uint32_t vid[12];
                    for (int e = 0; e < 12; ++e) {
                        if (!(edges & (1u << e))) continue;
                        const int cl = kEdgeLower[e], axis = kEdgeAxis[e];
                        const int ex = lx + kCorner[cl][0], ey = ly + kCorner[cl][1], ez = lz + kCorner[cl][2];
                        const Key4 ek{gx0 + ex, gy0 + ey, gz0 + ez, axis};
                        bool inserted = false;
                        const std::uint32_t next = std::uint32_t(out.vertexCount());
                        vid[e] = im.edgeMap.findOrInsert(ek, next, inserted);
                        if (!inserted) continue;
                        const int s0 = sIdx(ex, ey, ez), s1 = s0 + sStride[axis];
                        const float v0 = S[s0], v1 = S[s1];
                        // v0 != v1 since exactly one of them is >= iso; keep the vertex off
                        // the corners so that no two vertices (and no triangle) collapse.
                        float t = (iso - v0) / (v1 - v0);
                        t = std::min(std::max(t, 1e-4f), 1.f - 1e-4f);
                        double pos[3] = {double(ek.x), double(ek.y), double(ek.z)};
                        pos[axis] += t;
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
                        for (int a = 0; a < 3; ++a) {
                            out.positions.push_back(float(pos[a] * c));
                            out.normals.push_back(nrm[a] / len);
                        }
                    }
                    const std::int8_t* tri = kTriTable[cube];
                    for (int t = 0; t < 16 && tri[t] >= 0; ++t) out.indices.push_back(vid[tri[t]]);
                }
    }
    m_stats.triangles = out.triangleCount();
}

}  // namespace gisfluid
