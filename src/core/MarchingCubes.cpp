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
///    keyed by block and by the cell's (z, y) row inside it; in parallel over chunks of the
///    input, merged so that the order does not depend on the threads). Each bin adds the
///    blocks its particles' supports reach, with one vertex of margin below (a cell whose
///    upper corners were reached has its lower corner in a stored block, so cells are
///    enumerated from stored blocks); a compact fluid marks them in a dense grid over their
///    bounding box, a sparse one goes through the hash map. The 27 neighbours of every block
///    are looked up once into a table that the later steps read.
/// 2. Density, eq. (2.1) with A = rho: rho(x_v) = sum_j m W_poly6(|x_v - x_j|^2, h), scattered
///    particle by particle into the 8-vertex rows of the blocks its support meets (with
///    AVX-512, two x-adjacent blocks at once in one 16-lane row, each lane computed exactly
///    as in the 8-lane loop). Rows of
///    bins (along the axis the fluid spans least) run in 9 colours by their other two
///    coordinates (when a support fits in a block; rows of one colour never share a block),
///    so each vertex adds its terms in one fixed order and the field does not depend on the
///    thread count.
///    Narrow band (MarchingCubesSettings::narrowBand, the default): only the vertices near the
///    iso-surface get the full sum. (a) A lower bound P(v) <= rho(v), the same terms restricted
///    to the particles within a = 0.65 h (all terms are >= 0), is scattered first: about a
///    third of the work, and in the bulk it reaches ~80% of rho, so it proves P >= iso (with a
///    1e-4 margin for rounding) on the deep interior. (b) A vertex's exact value matters only
///    if it is a corner of a cell with an unproved corner (a cube dilation by one of the
///    unproved set) or an axis neighbour of one (the central-difference normals); every
///    other vertex is proved inside, keeps P, and its cells are all inside, as in the full
///    extraction. (c) The full sum runs on the rows holding such a vertex, with the very loop
///    of the full extraction, so the mesh is bit-identical to it (narrowBand = false).
///    Unlike splashsurf's sparse density map (every vertex within h of a particle), only a
///    band a few cells thick is summed; the interior costs only the bound.
/// 3. Vertices: for each block whose corners straddle the iso density, the block and its
///    neighbours are copied into a padded 11^3 scratch array (one vertex of margin below, two
///    above) so that corners and central differences are plain array reads; the inside bits
///    of its rows pick out the crossed edges and the cells to classify. Each crossed lattice
///    edge is OWNED by the block holding its lower vertex and gets exactly one mesh vertex
///    there: linear interpolation of the density along the edge; normal = -grad rho by
///    central differences at both ends, interpolated along the edge and normalised, so it
///    points out of the fluid.
/// 4. Triangles: the block's 8^3 cells are classified with the 256-case table (corner >= iso
///    is inside; Lorensen & Cline 1987) and their triangles refer to edges by (owning block,
///    slot); once every block's vertex count is known (prefix sum in sorted block order) the
///    references become global indices, so every triangle around an edge shares its vertex.
///
/// Blocks are numbered in sorted key order and every per-block result is concatenated in that
/// order, so the mesh (numbering included) depends only on the input, not on the threads.
/// Every buffer lives in Impl and is cleared, not freed, between calls.
#include "gisfluid/core/MarchingCubes.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdint>
#include <cstring>

#include <omp.h>
#if defined(__AVX__)
#include <immintrin.h>
#endif

#include "gisfluid/core/MarchingCubesTables.h"
#include "gisfluid/core/Kernels.h"

namespace gisfluid {
namespace {
constexpr int kBlockShift = 3;
constexpr int kBlock = 1 << kBlockShift;  // vertices per block edge
constexpr int kBlockVerts = kBlock * kBlock * kBlock;
constexpr int kBlockRows = kBlock * kBlock;  // x-rows of a block, row (lz * kBlock + ly)
constexpr int kPad = kBlock + 3;  // scratch covers local coordinates -1 .. kBlock + 1
constexpr std::uint32_t kEmpty = std::numeric_limits<std::uint32_t>::max();
/// Lattice indices are kept in int32; a particle further than this many cells from the origin
/// cannot be indexed and is skipped.
constexpr double kMaxIndex = 1 << 29;
/// A support wider than this many cells (h / cellSize) is a misconfiguration that would sample
/// (2 h / cellSize)^3 vertices a particle; it gives an empty mesh instead of exhausting memory.
constexpr double kMaxSupportCells = 64;

/// floor(a / kBlock): an arithmetic shift (kBlock is a power of two; GCC and Clang shift
/// negative ints arithmetically, and C++20 requires it)
inline int blockOf(int a) { return a >> kBlockShift; }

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

/// A particle whose support meets a block: block-local position, clipped local vertex ranges
/// (x0, x1, y0, y1, z0, z1).
struct Cand {
    float qx, qy, qz;
    std::int8_t r[6];
};

typedef float V8f __attribute__((vector_size(32)));          // one block row (GCC/Clang)
typedef std::int32_t V8i __attribute__((vector_size(32)));

/// Bit i set when lane i of a comparison is true.
inline std::uint32_t moveMask8(V8i m) {
#if defined(__AVX__)
    __m256 v;
    std::memcpy(&v, &m, sizeof v);
    return std::uint32_t(_mm256_movemask_ps(v));
#else
    std::uint32_t r = 0;
    for (int i = 0; i < 8; ++i) r |= std::uint32_t(m[i] != 0) << i;
    return r;
#endif
}

/// Adds m W_poly6 of one particle to a block's rows, the 8 vertices of a row at once (masked
/// to the particle's x range and to the support). kBound keeps only the terms with
/// h^2 - r^2 > cut (r < a: the lower bound); otherwise cut is 0 and only the rows marked in
/// rowMask (a bit per row j of each layer k) are summed. Both compute each term the same way.
template <bool kBound>
inline void accumulateOne(const Cand& s, float* dens, const std::uint8_t* rowMask, float cf, float h2, float cut,
                          float mc) {
    const V8i lane = {0, 1, 2, 3, 4, 5, 6, 7};
    const V8f fl = {0.f, 1.f, 2.f, 3.f, 4.f, 5.f, 6.f, 7.f};
    const V8f dx = fl * cf - s.qx;
    const V8f dx2 = dx * dx;
    const V8i inX = (lane >= int(s.r[0])) & (lane <= int(s.r[1]));
    // rows j0..j1 of a layer; without kBound only those that rowMask[layer] marks
    const unsigned jRange = ((2u << s.r[3]) - 1u) & ~((1u << s.r[2]) - 1u);
    for (int k = s.r[4]; k <= s.r[5]; ++k) {
        unsigned rows = kBound ? jRange : (jRange & rowMask[k]);
        if (rows == 0) continue;
        const float dz = float(k) * cf - s.qz;
        const float remZ = h2 - dz * dz;
        if (remZ <= cut) continue;
        for (unsigned bits = rows; bits != 0; bits &= bits - 1) {
            const int j = __builtin_ctz(bits);
            const float dy = float(j) * cf - s.qy;
            const float rem = remZ - dy * dy;  // h^2 - dy^2 - dz^2
            if (rem <= cut) continue;
            float* dr = dens + (k * kBlock + j) * kBlock;
            const V8f d = rem - dx2;  // h^2 - r^2
            const V8i in = (d > cut) & inX;
            const V8f t = mc * (d * d * d);
            V8f row;
            std::memcpy(&row, dr, sizeof row);
            row += (V8f)((V8i)t & in);
            std::memcpy(dr, &row, sizeof row);
        }
    }
}

/// Adds one anisotropic kernel (Yu & Turk 2013, eq. 5) to a block's rows: mcp (h^2 - |G d|^2)^3
/// with d the vertex relative to the kernel's centre, mcp = m * 315 / (64 pi h^9) * det G, on
/// the rows of rowMask, 8 vertices of a row at once. G's radii are at most h, so the box of
/// radius h (s.r) holds the whole support.
inline void accumulateAniso(const Cand& s, float* dens, const std::uint8_t* rowMask, float cf, float h2,
                            const float* g, float mcp) {
    const V8i lane = {0, 1, 2, 3, 4, 5, 6, 7};
    const V8f fl = {0.f, 1.f, 2.f, 3.f, 4.f, 5.f, 6.f, 7.f};
    const V8f dx = fl * cf - s.qx;
    const V8f gx0 = g[0] * dx, gx1 = g[1] * dx, gx2 = g[2] * dx;  // G's first column times dx
    const V8i inX = (lane >= int(s.r[0])) & (lane <= int(s.r[1]));
    const unsigned jRange = ((2u << s.r[3]) - 1u) & ~((1u << s.r[2]) - 1u);
    for (int k = s.r[4]; k <= s.r[5]; ++k) {
        const unsigned rows = jRange & rowMask[k];
        if (rows == 0) continue;
        const float dz = float(k) * cf - s.qz;
        for (unsigned bits = rows; bits != 0; bits &= bits - 1) {
            const int j = __builtin_ctz(bits);
            const float dy = float(j) * cf - s.qy;
            const V8f q0 = gx0 + (g[1] * dy + g[2] * dz);
            const V8f q1 = gx1 + (g[3] * dy + g[4] * dz);
            const V8f q2 = gx2 + (g[4] * dy + g[5] * dz);
            const V8f d = h2 - (q0 * q0 + q1 * q1 + q2 * q2);
            const V8i in = (d > 0.f) & inX;
            if (moveMask8(in) == 0) continue;
            float* dr = dens + (k * kBlock + j) * kBlock;
            const V8f t = mcp * (d * d * d);
            V8f row;
            std::memcpy(&row, dr, sizeof row);
            row += (V8f)((V8i)t & in);
            std::memcpy(dr, &row, sizeof row);
        }
    }
}

#if defined(__AVX512F__) && defined(__AVX512VL__) && defined(__AVX512DQ__)
#define GISFLUID_MC_PAIR 1
typedef float V16f __attribute__((vector_size(64)));
/// accumulateOne on two x-adjacent blocks A and B at once (the same particle, the same y and
/// z ranges, so the same rem per row): one 16-lane row, lanes 0-7 in A and 8-15 in B. Every
/// lane computes its term exactly as accumulateOne does, so the sums are bit-identical; the
/// scalar part of a row (dy, rem, the loop) is shared by the two blocks. A block that is
/// absent (or, without kBound, has no row to sum) is a per-thread dummy row with no lane.
template <bool kBound>
inline void accumulatePair(const Cand& sa, float qxB, int bx0, int bx1, float* densA, float* densB,
                           const std::uint8_t* rowMaskA, const std::uint8_t* rowMaskB, float* dummy, float cf,
                           float h2, float cut, float mc) {
    const V16f fl = {0.f, 1.f, 2.f, 3.f, 4.f, 5.f, 6.f, 7.f, 0.f, 1.f, 2.f, 3.f, 4.f, 5.f, 6.f, 7.f};
    const V16f q = {sa.qx, sa.qx, sa.qx, sa.qx, sa.qx, sa.qx, sa.qx, sa.qx,
                    qxB,   qxB,   qxB,   qxB,   qxB,   qxB,   qxB,   qxB};
    const V16f dx = fl * cf - q;
    const V16f dx2 = dx * dx;
    // lanes of the particle's x range: A's from sa.r[0] to 7, B's from 0 to bx1 (local to B)
    const unsigned laneA = densA ? (0xffu & ~((1u << bx0) - 1u)) : 0u;
    const unsigned laneB = densB ? (((2u << bx1) - 1u) << kBlock) : 0u;
    float* const pa = densA ? densA : dummy;
    float* const pb = densB ? densB : dummy;
    const unsigned jRange = ((2u << sa.r[3]) - 1u) & ~((1u << sa.r[2]) - 1u);
    const __m512 cutv = _mm512_set1_ps(cut);
    for (int k = sa.r[4]; k <= sa.r[5]; ++k) {
        const unsigned rowsA = kBound ? jRange : (densA ? (jRange & rowMaskA[k]) : 0u);
        const unsigned rowsB = kBound ? jRange : (densB ? (jRange & rowMaskB[k]) : 0u);
        const unsigned rows = rowsA | rowsB;
        if (rows == 0) continue;
        const float dz = float(k) * cf - sa.qz;
        const float remZ = h2 - dz * dz;
        if (remZ <= cut) continue;
        for (unsigned bits = rows; bits != 0; bits &= bits - 1) {
            const int j = __builtin_ctz(bits);
            const float dy = float(j) * cf - sa.qy;
            const float rem = remZ - dy * dy;  // h^2 - dy^2 - dz^2, as in accumulateOne
            if (rem <= cut) continue;
            const V16f d = rem - dx2;  // h^2 - r^2
            const V16f t = mc * (d * d * d);
            __m512 dv;
            __m256 tLo, tHi;  // the terms of A's and of B's row
            std::memcpy(&dv, &d, sizeof dv);
            std::memcpy(&tLo, &t, sizeof tLo);
            std::memcpy(&tHi, reinterpret_cast<const char*>(&t) + sizeof tLo, sizeof tHi);
            const unsigned lanes = (kBound ? (laneA | laneB)
                                           : (((rowsA >> j) & 1u) ? laneA : 0u) | (((rowsB >> j) & 1u) ? laneB : 0u));
            const __mmask16 m = _mm512_mask_cmp_ps_mask(__mmask16(lanes), dv, cutv, _CMP_GT_OQ);
            const int off = (k * kBlock + j) * kBlock;
            float* ra = densA ? pa + off : pa;
            float* rb = densB ? pb + off : pb;
            __m256 a = _mm256_load_ps(ra);
            a = _mm256_mask_add_ps(a, __mmask8(m & 0xffu), a, tLo);
            _mm256_store_ps(ra, a);
            __m256 b = _mm256_load_ps(rb);
            b = _mm256_mask_add_ps(b, __mmask8(m >> 8), b, tHi);
            _mm256_store_ps(rb, b);
        }
    }
}
#endif

}  // namespace

struct MarchingCubes::Impl {
    using Cand = gisfluid::Cand;
    /// vertex ranges of a particle's support (radius h: lo, hi) and of the lower bound's
    /// radius a (loA, hiA), relative to the first vertex of its bin (|.| <= 8 + 65)
    struct Range8 {
        std::int8_t lo[3], hi[3], loA[3], hiA[3];
    };
    /// A particle as the scatter reads it: position and vertex ranges (32 bytes)
    struct Sorted {
        float x, y, z;
        Range8 r;
        std::int32_t pad[2];
    };
    static_assert(sizeof(Sorted) == 32, "two sorted particles a cache line");
    /// Per-block results of steps 3-4.
    struct BlockOut {
        bool crossed = false;
        std::uint32_t base = 0;              ///< global index of the block's first vertex
        std::vector<float> positions, normals;
        std::vector<std::uint16_t> edgeSlot;  ///< (local vertex * 3 + axis) -> local vertex id
        std::vector<std::uint32_t> refs;      ///< triangle corners: (neighbour code << 16) | slot
    };

    // step 1
    std::vector<Range8> prec;             ///< particle -> its vertex ranges (bin-relative)
    std::vector<std::uint8_t> rowOf;      ///< particle -> (z, y) row of its cell in its bin
    std::vector<std::uint32_t> rowStart;  ///< (bin, row) -> first sorted particle (+1 entry)
    std::vector<std::uint32_t> binOf;     ///< particle -> bin (kEmpty: skipped)
    KeyMap binMap;                        ///< home block coordinates -> bin
    std::vector<Key4> binKeys;
    std::vector<std::int32_t> binBox;     ///< 6 ints a bin: vertex range of its supports
    std::vector<std::uint32_t> cursor;    ///< write positions of the counting sort
    std::vector<Sorted> sorted;
    /// per thread of the binning: its chunk's bins (local numbers), boxes, (bin, row) counts
    /// (then cursors) and the bins' global numbers
    struct ThreadBins {
        KeyMap map;
        std::vector<Key4> keys;
        std::vector<std::int32_t> box;
        std::vector<std::uint32_t> count, global;
        int reachH = 0, reachA = 0;
    };
    std::vector<ThreadBins> threadBins;
    KeyMap blockMap;                      ///< block coordinates -> block number (sorted order)
    std::vector<Key4> blockKeys;          ///< block number -> block coordinates
    // step 2
    std::vector<float> density;           ///< kBlockVerts floats a block
    std::vector<std::uint32_t> sampledCount;
    std::vector<std::uint8_t> uncertain;  ///< per block row: bit i set when P(v) < iso (narrow band)
    std::vector<std::uint8_t> need;       ///< per block row: bit i set when rho(v) must be exact
    std::vector<std::uint32_t> binOrder;  ///< bins sorted by key (z, y, x)
    std::vector<std::uint32_t> rowBegin, binColour, colourStart, rowOrder;  ///< x-rows of bins by colour
    std::vector<std::uint32_t> nbTable;   ///< 27 neighbour blocks a block (kEmpty: absent)
    std::vector<std::uint32_t> binBlock;  ///< bin -> its home block
    std::vector<std::uint8_t> denseMark;  ///< blocks marked in their bounding box (compact fluids)
    std::vector<std::uint8_t> blockAny;              ///< block has a row to be summed exactly
    std::vector<std::uint8_t> needY;                 ///< per block layer k: bit j when row (k, j) is needed
    std::vector<std::vector<std::uint32_t>> threadNb;  ///< per thread: the blocks around a bin
    std::vector<std::vector<float>> threadScratch;  ///< per thread: padded kPad^3 densities
    AnisotropicKernels aniso;             ///< per particle: smoothed centre, G, det G
    // steps 3-4
    std::vector<BlockOut> blocks;
    std::vector<std::size_t> refBase;     ///< block -> first index of its triangles in the mesh

    void clear() {
        binOf.clear();
        binMap.clear();
        binKeys.clear();
        binBox.clear();
        rowStart.clear();
        blockMap.clear();
        blockKeys.clear();
    }
};

MarchingCubes::MarchingCubes(const MarchingCubesSettings& settings)
    : m_settings(settings), m_impl(std::make_shared<Impl>()) {}

void MarchingCubes::extract(const float* x, const float* y, const float* z, std::size_t n,
                            SurfaceMesh& out) {
    using namespace mc_tables;
    // `out` keeps its old size until the new mesh is written over it (a resize to the same
    // or a smaller size fills nothing, so a per-frame rebuild does not zero the mesh first);
    // every early return leaves it empty
    struct ClearUnlessDone {
        SurfaceMesh& mesh;
        bool done = false;
        ~ClearUnlessDone() {
            if (!done) mesh.clear();
        }
    } result{out};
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
    // Anisotropic kernels: the field is summed about the smoothed centres, each term with its
    // own G (Yu & Turk 2013); the binning below runs on the centres unchanged (radii <= h).
    const bool useAniso = m_settings.kernel == SurfaceKernel::Anisotropic;
    // the reach of a particle's support (its box of vertices): h, or its anisotropic kernel's
    // largest radius (at most maxStretch h; a bulk particle's is about h)
    const double reach = useAniso ? double(h) * m_settings.anisotropy.maxStretch : double(h);
    const float* reachOf = nullptr;
    if (useAniso) {
        if (!validAnisotropySettings(m_settings.anisotropy) || reach / c > kMaxSupportCells) return;
        computeAnisotropicKernels(x, y, z, n, h, m_settings.anisotropy, im.aniso);
        x = im.aniso.cx.data();
        y = im.aniso.cy.data();
        z = im.aniso.cz.data();
        reachOf = im.aniso.reach.data();
    }
    // Lower-bound radius a: the field summed over the particles within a of a vertex is a
    // lower bound of rho there (every term is >= 0). In the bulk it reaches ~80% of the full
    // sum for a = 0.65 h (poly6), so the deep interior is proved inside for a fraction of the
    // work; only the vertices it cannot prove get the full sum.
    const double boundRadius = 0.65 * double(h);

    // ---- 1. bin the particles by the block of their cell; collect the blocks they reach ----
    // Inside a bin the particles are sorted by their cell's (z, y) row in the block, so that
    // consecutive particles update the same density rows (cache locality of the scatter).
    im.prec.resize(n);
    im.binOf.resize(n);
    int reachH = 0, reachA = 0;  // the most cells a support box (h, a) reaches from its own cell
    im.rowOf.resize(n);
    im.rowStart.clear();
    // Bins and the counting sort, in parallel over contiguous chunks of the input: each thread
    // numbers the bins of its chunk in a map of its own and counts its (bin, row) cells; the
    // chunks are then merged (bins get global numbers, whose order does not matter) and each
    // thread writes its particles after those of the chunks before it, so the sort is stable
    // (input order inside each (bin, row)) whatever the thread count.
    std::size_t nBins = 0;
    {
        const int nT = std::max(1, std::min(omp_get_max_threads(), int(n / 4096) + 1));
        if (int(im.threadBins.size()) < nT) im.threadBins.resize(std::size_t(nT));
#pragma omp parallel num_threads(nT)
        {
            const int nt = omp_get_num_threads(), t = omp_get_thread_num();
            Impl::ThreadBins& tb = im.threadBins[std::size_t(t)];
            tb.map.clear();
            tb.keys.clear();
            tb.box.clear();
            tb.count.clear();
            const std::size_t p0 = n * std::size_t(t) / std::size_t(nt), p1 = n * std::size_t(t + 1) / std::size_t(nt);
            Impl::Range8* const prec = im.prec.data();
            std::uint32_t* const binOf = im.binOf.data();
            std::uint8_t* const rowOf = im.rowOf.data();
            std::int32_t* boxes = tb.box.data();
            std::uint32_t* counts = tb.count.data();
            Key4 lastKey{0, 0, 0, -1};
            std::uint32_t lastBin = kEmpty;
            int rH = 0, rA = 0;
            for (std::size_t p = p0; p < p1; ++p) {
                const double pos[3] = {x[p], y[p], z[p]};
                bool ok = true;
                for (int a = 0; a < 3; ++a)
                    if (!std::isfinite(pos[a]) || std::abs(pos[a]) * invC > kMaxIndex) ok = false;
                binOf[p] = kEmpty;
                if (!ok) continue;  // skipped
                int cell[3], lo[3], hi[3], loA[3], hiA[3];
                const double rp = reachOf ? std::min(reach, double(h) * double(reachOf[p])) : reach;
                for (int a = 0; a < 3; ++a) {
                    cell[a] = int(std::floor(pos[a] * invC));
                    lo[a] = int(std::ceil((pos[a] - rp) * invC));
                    hi[a] = int(std::floor((pos[a] + rp) * invC));
                    loA[a] = int(std::ceil((pos[a] - boundRadius) * invC));
                    hiA[a] = int(std::floor((pos[a] + boundRadius) * invC));
                    rH = std::max(rH, std::max(hi[a] - cell[a], cell[a] - lo[a]));
                    rA = std::max(rA, std::max(hiA[a] - cell[a], cell[a] - loA[a]));
                }
                const Key4 home{blockOf(cell[0]), blockOf(cell[1]), blockOf(cell[2]), 0};
                std::uint32_t bin = lastBin;
                if (!(home == lastKey)) {  // neighbours in the input often share a bin
                    bool inserted = false;
                    bin = tb.map.findOrInsert(home, std::uint32_t(tb.keys.size()), inserted);
                    if (inserted) {
                        tb.keys.push_back(home);
                        tb.count.resize(tb.count.size() + kBlockRows, 0);
                        for (int a = 0; a < 3; ++a) tb.box.push_back(lo[a] - 1);
                        for (int a = 0; a < 3; ++a) tb.box.push_back(hi[a]);
                        boxes = tb.box.data();
                        counts = tb.count.data();
                    }
                    lastKey = home;
                    lastBin = bin;
                }
                std::int32_t* box = boxes + 6 * std::size_t(bin);
                const int g0[3] = {home.x * kBlock, home.y * kBlock, home.z * kBlock};
                Impl::Range8& pr = prec[p];
                for (int a = 0; a < 3; ++a) {
                    box[a] = std::min(box[a], lo[a] - 1);
                    box[3 + a] = std::max(box[3 + a], hi[a]);
                    pr.lo[a] = std::int8_t(lo[a] - g0[a]);
                    pr.hi[a] = std::int8_t(hi[a] - g0[a]);
                    pr.loA[a] = std::int8_t(loA[a] - g0[a]);
                    pr.hiA[a] = std::int8_t(hiA[a] - g0[a]);
                }
                const int row = (cell[2] - g0[2]) * kBlock + (cell[1] - g0[1]);
                binOf[p] = bin;  // thread-local number until the merge
                rowOf[p] = std::uint8_t(row);
                ++counts[std::size_t(bin) * kBlockRows + std::size_t(row)];
            }
            tb.reachH = rH;
            tb.reachA = rA;
#pragma omp barrier
#pragma omp single
            {
                // merge: global bin numbers, boxes and (bin, row) counts
                for (int u = 0; u < nt; ++u) {
                    Impl::ThreadBins& tu = im.threadBins[std::size_t(u)];
                    tu.global.resize(tu.keys.size());
                    for (std::size_t lb = 0; lb < tu.keys.size(); ++lb) {
                        bool inserted = false;
                        const std::uint32_t g =
                            im.binMap.findOrInsert(tu.keys[lb], std::uint32_t(im.binKeys.size()), inserted);
                        const std::int32_t* lbox = &tu.box[6 * lb];
                        if (inserted) {
                            im.binKeys.push_back(tu.keys[lb]);
                            im.rowStart.resize(im.rowStart.size() + kBlockRows, 0);
                            im.binBox.insert(im.binBox.end(), lbox, lbox + 6);
                        } else {
                            std::int32_t* box = &im.binBox[6 * std::size_t(g)];
                            for (int a = 0; a < 3; ++a) {
                                box[a] = std::min(box[a], lbox[a]);
                                box[3 + a] = std::max(box[3 + a], lbox[3 + a]);
                            }
                        }
                        tu.global[lb] = g;
                        std::uint32_t* cnt = &im.rowStart[std::size_t(g) * kBlockRows];
                        const std::uint32_t* lc = &tu.count[lb * kBlockRows];
                        for (int r = 0; r < kBlockRows; ++r) cnt[r] += lc[r];
                    }
                }
                nBins = im.binKeys.size();
                for (int u = 0; u < nt; ++u) {
                    reachH = std::max(reachH, im.threadBins[std::size_t(u)].reachH);
                    reachA = std::max(reachA, im.threadBins[std::size_t(u)].reachA);
                }
                // rowStart: the first sorted index of each (bin, row); each chunk's cursors
                // start after the earlier chunks' particles of the same (bin, row)
                std::uint32_t sum = 0;
                for (std::uint32_t& r : im.rowStart) {
                    const std::uint32_t cnt = r;
                    r = sum;
                    sum += cnt;
                }
                im.rowStart.push_back(sum);
                im.sorted.resize(sum);
                std::vector<std::uint32_t>& run = im.cursor;
                run.assign(im.rowStart.begin(), im.rowStart.end() - 1);
                for (int u = 0; u < nt; ++u) {
                    Impl::ThreadBins& tu = im.threadBins[std::size_t(u)];
                    for (std::size_t lb = 0; lb < tu.keys.size(); ++lb) {
                        std::uint32_t* rr = &run[std::size_t(tu.global[lb]) * kBlockRows];
                        std::uint32_t* lc = &tu.count[lb * kBlockRows];
                        for (int r = 0; r < kBlockRows; ++r) {
                            const std::uint32_t cnt = lc[r];
                            lc[r] = rr[r];  // becomes this chunk's cursor
                            rr[r] += cnt;
                        }
                    }
                }
            }  // implied barrier
            {
                std::uint32_t* const cur = tb.count.data();
                Impl::Sorted* const sorted = im.sorted.data();
                const std::uint32_t* const binOf = im.binOf.data();
                const std::uint8_t* const rowOf = im.rowOf.data();
                const Impl::Range8* const prec = im.prec.data();
                for (std::size_t p = p0; p < p1; ++p) {
                    const std::uint32_t lb = binOf[p];
                    if (lb == kEmpty) continue;
                    Impl::Sorted& so = sorted[cur[std::size_t(lb) * kBlockRows + rowOf[p]]++];
                    so.x = x[p];
                    so.y = y[p];
                    so.z = z[p];
                    so.r = prec[p];
                    so.pad[0] = std::int32_t(p);  // the particle's kernel (anisotropic)
                }
            }
        }
    }
    if (nBins == 0) return;
    // blocks: every block a bin's supports (plus the margin below) reach; deduplicated through
    // the block map, then renumbered in sorted key order
    {
        // the blocks' bounding box: when it is small next to the candidates (a compact fluid),
        // mark them in a dense grid and read it back in (z, y, x) order (already sorted);
        // otherwise deduplicate them through the block map and sort
        std::int64_t lo[3] = {INT32_MAX, INT32_MAX, INT32_MAX}, hi[3] = {INT32_MIN, INT32_MIN, INT32_MIN};
        for (std::size_t b = 0; b < nBins; ++b)
            for (int a = 0; a < 3; ++a) {
                lo[a] = std::min<std::int64_t>(lo[a], blockOf(im.binBox[6 * b + a]));
                hi[a] = std::max<std::int64_t>(hi[a], blockOf(im.binBox[6 * b + 3 + a]));
            }
        const std::int64_t ext[3] = {hi[0] - lo[0] + 1, hi[1] - lo[1] + 1, hi[2] - lo[2] + 1};
        const double volume = double(ext[0]) * double(ext[1]) * double(ext[2]);
        if (volume <= 64.0 * double(nBins) + 4096.0) {
            im.denseMark.assign(std::size_t(volume), 0);
            for (std::size_t b = 0; b < nBins; ++b) {
                const std::int32_t* box = &im.binBox[6 * b];
                int blo[3], bhi[3];
                for (int a = 0; a < 3; ++a) {
                    blo[a] = blockOf(box[a]) - int(lo[a]);
                    bhi[a] = blockOf(box[3 + a]) - int(lo[a]);
                }
                for (int bz = blo[2]; bz <= bhi[2]; ++bz)
                    for (int by = blo[1]; by <= bhi[1]; ++by)
                        std::fill_n(im.denseMark.begin() + std::ptrdiff_t((bz * ext[1] + by) * ext[0] + blo[0]),
                                    bhi[0] - blo[0] + 1, std::uint8_t(1));
            }
            std::size_t q = 0;
            for (std::int64_t bz = 0; bz < ext[2]; ++bz)
                for (std::int64_t by = 0; by < ext[1]; ++by)
                    for (std::int64_t bx = 0; bx < ext[0]; ++bx, ++q)
                        if (im.denseMark[q])
                            im.blockKeys.push_back(Key4{int(bx + lo[0]), int(by + lo[1]), int(bz + lo[2]), 0});
        } else {
            for (std::size_t b = 0; b < nBins; ++b) {
                const std::int32_t* box = &im.binBox[6 * b];
                int blo[3], bhi[3];
                for (int a = 0; a < 3; ++a) {
                    blo[a] = blockOf(box[a]);
                    bhi[a] = blockOf(box[3 + a]);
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
        }
    }
    im.blockMap.clear();
    for (std::size_t b = 0; b < im.blockKeys.size(); ++b) {
        bool inserted = false;
        im.blockMap.findOrInsert(im.blockKeys[b], std::uint32_t(b), inserted);
    }
    const std::size_t nBlocks = im.blockKeys.size();
    const std::int64_t nb64 = std::int64_t(nBlocks);
    // the 27 blocks around each block (kEmpty: absent), index (oz + 1) * 9 + (oy + 1) * 3 + ox + 1,
    // looked up once here for the dilation, the triangulation, the assembly and the scatter;
    // and each bin's home block (always stored: it holds a cell within reach of a particle)
    im.nbTable.resize(nBlocks * 27);
    im.binBlock.resize(nBins);
#pragma omp parallel
    {
#pragma omp for schedule(static)
        for (std::int64_t b = 0; b < nb64; ++b) {
            const Key4 key = im.blockKeys[std::size_t(b)];
            std::uint32_t* nt = im.nbTable.data() + std::size_t(b) * 27;
            for (int oz = -1; oz <= 1; ++oz)
                for (int oy = -1; oy <= 1; ++oy) {
                    std::uint32_t* row = nt + (oz + 1) * 9 + (oy + 1) * 3;
                    const Key4 mid{key.x, key.y + oy, key.z + oz, 0};
                    const std::uint32_t m = (oy | oz) == 0 ? std::uint32_t(b) : im.blockMap.find(mid);
                    row[1] = m;
                    // blocks are numbered in (z, y, x) order: the x neighbours of a stored
                    // block, when stored, are the numbers next to it
                    for (int ox = -1; ox <= 1; ox += 2) {
                        const Key4 k{key.x + ox, mid.y, mid.z, 0};
                        std::uint32_t v;
                        if (m != kEmpty) {
                            const std::int64_t c = std::int64_t(m) + ox;
                            v = (c >= 0 && c < nb64 && im.blockKeys[std::size_t(c)] == k) ? std::uint32_t(c) : kEmpty;
                        } else {
                            v = im.blockMap.find(k);
                        }
                        row[ox + 1] = v;
                    }
                }
        }
#pragma omp for schedule(static)
        for (std::int64_t b = 0; b < std::int64_t(nBins); ++b) im.binBlock[std::size_t(b)] = im.blockMap.find(im.binKeys[std::size_t(b)]);
    }

    // ---- 2. density, eq. (2.1), scattered bin by bin ----
    const float cf = float(c);
    const float mc = mass * kernel.coef;  // m * 315 / (64 pi h^9)
    const float a2 = float(boundRadius * boundRadius);
    const float cutBound = h2 - a2;  // term kept when h^2 - r^2 > h^2 - a^2, i.e. r < a
    // block rows are 32-byte vectors: align the blocks to cache lines (a row split over two
    // lines costs a split load and store on every update)
    im.density.resize(nBlocks * kBlockVerts + 16);
    float* const density = reinterpret_cast<float*>(
        (reinterpret_cast<std::uintptr_t>(im.density.data()) + 63) & ~std::uintptr_t(63));
    im.sampledCount.assign(nBlocks, 0);
    im.uncertain.resize(nBlocks * kBlockRows);
    im.need.resize(nBlocks * kBlockRows);
    const int nThreads = omp_get_max_threads();
    if (int(im.threadNb.size()) < nThreads) im.threadNb.resize(std::size_t(nThreads));
    if (int(im.threadScratch.size()) < nThreads) im.threadScratch.resize(std::size_t(nThreads));
    // Scatter, bin by bin: each particle adds its terms to the blocks its box (radius h, or a
    // for the lower bound) meets. Rows of bins (along one axis) are coloured by their other
    // two coordinates with period 2R + 1 (R: the blocks a box reaches from its bin), so rows
    // of one colour never write the same block and run in parallel (9 barriers a pass, not
    // 27); colours run in order, so every vertex adds its terms in one fixed order (colour,
    // row, bin, particle) whatever the thread count.
    const int blockReach = (reachH + kBlock - 1) / kBlock;
    const int period = 2 * blockReach + 1;
    const int nColours = period * period;
    {
        // work items: the rows of bins along the axis the bins span least (many rows, so
        // the colours keep both threads busy: a flood is thin in z, a channel thin across),
        // each sorted along the row, coloured by the other two coordinates mod period
        int lo[3] = {INT32_MAX, INT32_MAX, INT32_MAX}, hi[3] = {INT32_MIN, INT32_MIN, INT32_MIN};
        for (const Key4& k : im.binKeys) {
            const int v[3] = {k.x, k.y, k.z};
            for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], v[a]), hi[a] = std::max(hi[a], v[a]);
        }
        int axis = 0;
        for (int a = 1; a < 3; ++a)
            if (std::int64_t(hi[a]) - lo[a] < std::int64_t(hi[axis]) - lo[axis]) axis = a;
        const int ua = (axis + 1) % 3, va = (axis + 2) % 3;
        auto coord = [](const Key4& k, int a) { return a == 0 ? k.x : (a == 1 ? k.y : k.z); };
        auto mod = [&](int v) { return ((v % period) + period) % period; };
        im.binOrder.resize(nBins);
        for (std::size_t b = 0; b < nBins; ++b) im.binOrder[b] = std::uint32_t(b);
        std::sort(im.binOrder.begin(), im.binOrder.end(), [&](std::uint32_t l, std::uint32_t r) {
            const Key4 &kl = im.binKeys[l], &kr = im.binKeys[r];
            if (coord(kl, va) != coord(kr, va)) return coord(kl, va) < coord(kr, va);
            if (coord(kl, ua) != coord(kr, ua)) return coord(kl, ua) < coord(kr, ua);
            return coord(kl, axis) < coord(kr, axis);
        });
        im.rowBegin.clear();
        for (std::size_t o = 0; o < nBins; ++o) {
            const Key4& k = im.binKeys[im.binOrder[o]];
            if (o == 0 || coord(k, ua) != coord(im.binKeys[im.binOrder[o - 1]], ua) ||
                coord(k, va) != coord(im.binKeys[im.binOrder[o - 1]], va))
                im.rowBegin.push_back(std::uint32_t(o));
        }
        const std::size_t nRows = im.rowBegin.size();
        im.rowBegin.push_back(std::uint32_t(nBins));
        im.colourStart.assign(std::size_t(nColours) + 1, 0);
        im.binColour.resize(nRows);
        for (std::size_t r = 0; r < nRows; ++r) {
            const Key4& k = im.binKeys[im.binOrder[im.rowBegin[r]]];
            im.binColour[r] = std::uint32_t(mod(coord(k, ua)) + period * mod(coord(k, va)));
            ++im.colourStart[im.binColour[r] + 1];
        }
        for (int col = 0; col < nColours; ++col) im.colourStart[std::size_t(col) + 1] += im.colourStart[std::size_t(col)];
        im.cursor.assign(im.colourStart.begin(), im.colourStart.end() - 1);
        im.rowOrder.resize(nRows);
        for (std::size_t r = 0; r < nRows; ++r) im.rowOrder[im.cursor[im.binColour[r]]++] = std::uint32_t(r);
    }
    const int span = 2 * blockReach + 1;
    im.blockAny.resize(nBlocks);
    im.needY.resize(nBlocks * kBlock);
    // one bin's particles into the blocks around it (nbIdx: scratch for their numbers)
    auto scatterBin = [&](std::uint32_t bin, bool bound, std::vector<std::uint32_t>& nbIdx, float* dummy) {
        const Key4 key = im.binKeys[bin];
        const std::uint32_t* nt = blockReach == 1 ? im.nbTable.data() + std::size_t(im.binBlock[bin]) * 27 : nullptr;
        for (int oz = -blockReach; oz <= blockReach; ++oz)
            for (int oy = -blockReach; oy <= blockReach; ++oy)
                for (int ox = -blockReach; ox <= blockReach; ++ox) {
                    std::uint32_t nb = nt ? nt[(oz + 1) * 9 + (oy + 1) * 3 + (ox + 1)]
                                          : im.blockMap.find(Key4{key.x + ox, key.y + oy, key.z + oz, 0});
                    if (nb != kEmpty && !bound && !im.blockAny[nb]) nb = kEmpty;  // nothing to sum there
                    nbIdx[std::size_t(((oz + blockReach) * span + (oy + blockReach)) * span + (ox + blockReach))] = nb;
                }
        const int home0[3] = {key.x * kBlock, key.y * kBlock, key.z * kBlock};
        const std::uint32_t q0 = im.rowStart[std::size_t(bin) * kBlockRows];
        const std::uint32_t q1 = im.rowStart[std::size_t(bin + 1) * kBlockRows];
        for (std::uint32_t q = q0; q < q1; ++q) {
            const Impl::Sorted& s = im.sorted[q];
            const std::int8_t* lo8 = bound ? s.r.loA : s.r.lo;
            const std::int8_t* hi8 = bound ? s.r.hiA : s.r.hi;
            const int lo[3] = {home0[0] + lo8[0], home0[1] + lo8[1], home0[2] + lo8[2]};
            const int hi[3] = {home0[0] + hi8[0], home0[1] + hi8[1], home0[2] + hi8[2]};
            int b0[3], b1[3];
            for (int a = 0; a < 3; ++a) {
                b0[a] = blockOf(lo[a]);
                b1[a] = blockOf(hi[a]);
            }
            for (int bz = b0[2]; bz <= b1[2]; ++bz)
                for (int by = b0[1]; by <= b1[1]; ++by)
                    for (int bx = b0[0]; bx <= b1[0]; ++bx) {
                        const std::uint32_t nb = nbIdx[std::size_t(
                            ((bz - key.z + blockReach) * span + (by - key.y + blockReach)) * span + (bx - key.x + blockReach))];
#ifdef GISFLUID_MC_PAIR
                        if (!useAniso && bx < b1[0]) {  // blocks bx and bx + 1 in one 16-lane pass
                            const std::uint32_t nb1 = nbIdx[std::size_t(((bz - key.z + blockReach) * span +
                                                                         (by - key.y + blockReach)) * span +
                                                                        (bx + 1 - key.x + blockReach))];
                            ++bx;
                            if (nb == kEmpty && nb1 == kEmpty) continue;
                            const int g0[3] = {(bx - 1) * kBlock, by * kBlock, bz * kBlock};
                            Impl::Cand cd;
                            cd.qx = float(double(s.x) - g0[0] * c);
                            cd.qy = float(double(s.y) - g0[1] * c);
                            cd.qz = float(double(s.z) - g0[2] * c);
                            const float qxB = float(double(s.x) - (g0[0] + kBlock) * c);
                            for (int a = 0; a < 3; ++a) {
                                cd.r[2 * a] = std::int8_t(std::max(lo[a] - g0[a], 0));
                                cd.r[2 * a + 1] = std::int8_t(std::min(hi[a] - g0[a], kBlock - 1));
                            }
                            const int bx1 = std::min(hi[0] - g0[0] - kBlock, kBlock - 1);
                            float* densA = nb == kEmpty ? nullptr : density + std::size_t(nb) * kBlockVerts;
                            float* densB = nb1 == kEmpty ? nullptr : density + std::size_t(nb1) * kBlockVerts;
                            if (bound)
                                accumulatePair<true>(cd, qxB, cd.r[0], bx1, densA, densB, nullptr, nullptr, dummy, cf, h2,
                                                     cutBound, mc);
                            else
                                accumulatePair<false>(cd, qxB, cd.r[0], bx1, densA, densB,
                                                      im.needY.data() + std::size_t(nb == kEmpty ? 0 : nb) * kBlock,
                                                      im.needY.data() + std::size_t(nb1 == kEmpty ? 0 : nb1) * kBlock,
                                                      dummy, cf, h2, 0.f, mc);
                            continue;
                        }
#endif
                        if (nb == kEmpty) continue;
                        const int g0[3] = {bx * kBlock, by * kBlock, bz * kBlock};
                        // the particle relative to the block's first vertex (small numbers, so
                        // float keeps its precision far from the origin too)
                        Impl::Cand cd;
                        cd.qx = float(double(s.x) - g0[0] * c);
                        cd.qy = float(double(s.y) - g0[1] * c);
                        cd.qz = float(double(s.z) - g0[2] * c);
                        for (int a = 0; a < 3; ++a) {
                            cd.r[2 * a] = std::int8_t(std::max(lo[a] - g0[a], 0));
                            cd.r[2 * a + 1] = std::int8_t(std::min(hi[a] - g0[a], kBlock - 1));
                        }
                        float* dens = density + std::size_t(nb) * kBlockVerts;
                        if (bound)
                            accumulateOne<true>(cd, dens, nullptr, cf, h2, cutBound, mc);
                        else if (useAniso)
                            accumulateAniso(cd, dens, im.needY.data() + std::size_t(nb) * kBlock, cf, h2,
                                            im.aniso.g.data() + 6 * std::size_t(s.pad[0]),
                                            mc * im.aniso.det[std::size_t(s.pad[0])]);
                        else
                            accumulateOne<false>(cd, dens, im.needY.data() + std::size_t(nb) * kBlock, cf, h2, 0.f, mc);
                    }
        }
    };
    auto scatter = [&](bool bound) {
#pragma omp parallel
        {
            std::vector<std::uint32_t>& nbIdx = im.threadNb[std::size_t(omp_get_thread_num())];
            nbIdx.resize(std::size_t(span) * span * span);
            alignas(64) float dummy[kBlock];  // the row of an absent block in accumulatePair
            for (int col = 0; col < nColours; ++col) {
#pragma omp for schedule(dynamic, 1)
                for (std::int64_t o = std::int64_t(im.colourStart[std::size_t(col)]);
                     o < std::int64_t(im.colourStart[std::size_t(col) + 1]); ++o) {
                    const std::uint32_t row = im.rowOrder[std::size_t(o)];
                    for (std::uint32_t ob = im.rowBegin[row]; ob < im.rowBegin[row + 1]; ++ob)
                        scatterBin(im.binOrder[ob], bound, nbIdx, dummy);
                }
            }
        }
    };
    // The bound costs about a third of the full sum everywhere and saves the full sum in the
    // interior, so it pays only when enough of the blocks are interior. For a compact fluid L
    // blocks across, bins / blocks ~ (L / (L + 2))^3 and the interior fraction
    // ((L - 2) / (L + 2))^3 follows from it (measured break-even ~0.3, a cube of ~50k
    // particles at one cell a particle radius). Either way the mesh is the same.
    const double binRatio = double(nBins) / double(nBlocks);
    const double interior = std::pow(std::max(0.0, 2.0 * std::cbrt(binRatio) - 1.0), 3.0);
    const bool narrow = !useAniso && m_settings.narrowBand && interior >= double(m_settings.narrowBandMinInterior);
    // Margin for the proof: P and rho add the same terms in the same order, but rounding (or a
    // fused multiply-add in one loop and not the other) may differ by a few ulp a term.
    const float isoProof = iso * (1.f + 1e-4f);
    std::size_t verticesBounded = 0;
    if (narrow) {
        // 2a. lower bound P(v) on every stored vertex; uncertain = P < iso (a row bitmask)
#pragma omp parallel for schedule(static)
        for (std::int64_t b = 0; b < nb64; ++b)
            std::fill(density + std::size_t(b) * kBlockVerts, density + std::size_t(b + 1) * kBlockVerts, 0.f);
        scatter(true);
#pragma omp parallel for schedule(static)
        for (std::int64_t b = 0; b < nb64; ++b) {
            const float* dens = density + std::size_t(b) * kBlockVerts;
            std::uint8_t* unc = im.uncertain.data() + std::size_t(b) * kBlockRows;
            for (int r = 0; r < kBlockRows; ++r) {
                unsigned m = 0;
                for (int i = 0; i < kBlock; ++i) m |= unsigned(!(dens[r * kBlock + i] >= isoProof)) << i;
                unc[r] = std::uint8_t(m);
            }
        }
        // 2b. vertices whose exact density matters: the corners of every cell with an
        // uncertain corner (cube dilation by one) and their axis neighbours (the central
        // differences of the normals). Every other vertex is proved inside, and so is every
        // cell all of whose corners are: its P (>= iso) stands in for rho in the
        // classification and is never interpolated. Absent blocks read 0: uncertain.
#pragma omp parallel for schedule(static) reduction(+ : verticesBounded)
        for (std::int64_t b = 0; b < nb64; ++b) {
            constexpr int P = kBlock + 4;  // local -2 .. kBlock + 1
            std::uint16_t U[P][P];        // [z][y], bit x + 2
            const std::uint8_t* nbUnc[27];
            const std::uint32_t* nt = im.nbTable.data() + std::size_t(b) * 27;
            for (int o = 0; o < 27; ++o)
                nbUnc[o] = nt[o] == kEmpty ? nullptr : im.uncertain.data() + std::size_t(nt[o]) * kBlockRows;
            for (int zz = 0; zz < P; ++zz)
                for (int yy = 0; yy < P; ++yy) {
                    const int lz = zz - 2, ly = yy - 2;
                    const int oz = lz < 0 ? -1 : (lz >= kBlock ? 1 : 0), oy = ly < 0 ? -1 : (ly >= kBlock ? 1 : 0);
                    const int row = ((lz - oz * kBlock) * kBlock + (ly - oy * kBlock));
                    unsigned m = 0;
                    for (int ox = -1; ox <= 1; ++ox) {
                        const std::uint8_t* u = nbUnc[(oz + 1) * 9 + (oy + 1) * 3 + (ox + 1)];
                        const unsigned bits = u ? u[row] : 0xffu;
                        if (ox < 0) m |= (bits >> 6) & 3u;           // local -2, -1
                        else if (ox == 0) m |= bits << 2;            // local 0 .. 7
                        else m |= (bits & 3u) << (kBlock + 2);       // local 8, 9
                    }
                    U[zz][yy] = std::uint16_t(m);
                }
            std::uint16_t C[P][P];  // cube dilation by one (valid on local -1 .. kBlock)
            for (int zz = 0; zz < P; ++zz)
                for (int yy = 0; yy < P; ++yy) U[zz][yy] = std::uint16_t(U[zz][yy] | (U[zz][yy] << 1) | (U[zz][yy] >> 1));
            for (int zz = 0; zz < P; ++zz)
                for (int yy = 1; yy < P - 1; ++yy) C[zz][yy] = std::uint16_t(U[zz][yy - 1] | U[zz][yy] | U[zz][yy + 1]);
            for (int zz = 1; zz < P - 1; ++zz)
                for (int yy = 1; yy < P - 1; ++yy) U[zz][yy] = std::uint16_t(C[zz - 1][yy] | C[zz][yy] | C[zz + 1][yy]);
            std::uint8_t* need = im.need.data() + std::size_t(b) * kBlockRows;
            unsigned proved = 0;
            for (int lz = 0; lz < kBlock; ++lz)
                for (int ly = 0; ly < kBlock; ++ly) {
                    const int zz = lz + 2, yy = ly + 2;
                    const unsigned m = unsigned(U[zz][yy]) | (unsigned(U[zz][yy]) << 1) | (unsigned(U[zz][yy]) >> 1) |
                                       U[zz][yy - 1] | U[zz][yy + 1] | U[zz - 1][yy] | U[zz + 1][yy];
                    const unsigned nr = (m >> 2) & 0xffu;
                    need[lz * kBlock + ly] = std::uint8_t(nr);
                    proved += unsigned(kBlock - __builtin_popcount(nr));
                }
            verticesBounded += proved;
        }
    } else {
        std::fill(im.need.begin(), im.need.begin() + std::ptrdiff_t(nBlocks * kBlockRows), std::uint8_t(0xff));
    }
    // 2c. the full sum on the rows holding a vertex whose exact density matters (every row
    // without the narrow band); the same loop either way, so those densities are identical.
#pragma omp parallel for schedule(static)
    for (std::int64_t b = 0; b < nb64; ++b) {
        const std::uint8_t* need = im.need.data() + std::size_t(b) * kBlockRows;
        float* dens = density + std::size_t(b) * kBlockVerts;
        bool any = false;
        std::uint8_t* ny = im.needY.data() + std::size_t(b) * kBlock;
        for (int k = 0; k < kBlock; ++k) {
            unsigned m = 0;
            for (int j = 0; j < kBlock; ++j) {
                const int r = k * kBlock + j;
                if (!need[r]) continue;
                m |= 1u << j;
                std::fill(dens + r * kBlock, dens + (r + 1) * kBlock, 0.f);
            }
            ny[k] = std::uint8_t(m);
            any |= m != 0;
        }
        im.blockAny[std::size_t(b)] = any;
    }
    scatter(false);
#pragma omp parallel for schedule(static)
    for (std::int64_t b = 0; b < nb64; ++b) {
        const std::uint8_t* need = im.need.data() + std::size_t(b) * kBlockRows;
        const float* dens = density + std::size_t(b) * kBlockVerts;
        std::uint32_t cnt = 0;  // fully summed vertices within h of some particle
        for (int r = 0; r < kBlockRows; ++r)
            if (need[r])
                for (int i = 0; i < kBlock; ++i) cnt += dens[r * kBlock + i] > 0.f;
        im.sampledCount[std::size_t(b)] = cnt;
    }
    for (std::uint32_t cnt : im.sampledCount) m_stats.verticesSampled += cnt;
    m_stats.verticesBounded = verticesBounded;

    // ---- 3./4. vertices on the owned crossed edges, triangles as edge references ----
    if (im.blocks.size() < nBlocks) im.blocks.resize(nBlocks);
    constexpr int sStride[3] = {1, kPad, kPad * kPad};
    // edge e of a cell -> its slot relative to the cell's lower corner's slot (no wrap)
    int edgeSlotDelta[12];
    for (int e = 0; e < 12; ++e) {
        const int* cl = kCorner[kEdgeLower[e]];
        edgeSlotDelta[e] = ((cl[2] * kBlock + cl[1]) * kBlock + cl[0]) * 3 + kEdgeAxis[e];
    }
    auto sIdx = [](int lx, int ly, int lz) { return ((lz + 1) * kPad + (ly + 1)) * kPad + (lx + 1); };
    std::size_t cellsVisited = 0;
#pragma omp parallel reduction(+ : cellsVisited)
    {
        std::vector<float>& scratch = im.threadScratch[std::size_t(omp_get_thread_num())];
        scratch.resize(kPad * kPad * kPad);
        float* S = scratch.data();
#pragma omp for schedule(dynamic, 4)
        for (std::int64_t b = 0; b < nb64; ++b) {
            Impl::BlockOut& bo = im.blocks[std::size_t(b)];
            bo.crossed = false;
            bo.positions.clear();
            bo.normals.clear();
            bo.refs.clear();
            {  // no vertex to be summed exactly: every corner 0..kBlock was proved inside
                const std::uint8_t* need = im.need.data() + std::size_t(b) * kBlockRows;
                bool any = false;
                for (int r = 0; r < kBlockRows; ++r) any |= need[r] != 0;
                if (!any) continue;
            }
            const Key4 key = im.blockKeys[std::size_t(b)];
            // Fill the padded scratch from this block and its 26 neighbours (absent ones read
            // 0), a row (local x -1 .. kBlock + 1) at a time.
            const float* nbDens[27];
            const std::uint32_t* nt = im.nbTable.data() + std::size_t(b) * 27;
            for (int o = 0; o < 27; ++o) nbDens[o] = nt[o] == kEmpty ? nullptr : density + std::size_t(nt[o]) * kBlockVerts;
            // inside[lz + 1][ly + 1]: bit lx + 1 set when S(lx, ly, lz) >= iso (lx -1 .. kBlock + 1)
            std::uint32_t inside[kPad][kPad];
            for (int zz = 0; zz < kPad; ++zz)
                for (int yy = 0; yy < kPad; ++yy) {
                    const int lz = zz - 1, ly = yy - 1;
                    const int oz = lz < 0 ? -1 : (lz >= kBlock ? 1 : 0), oy = ly < 0 ? -1 : (ly >= kBlock ? 1 : 0);
                    const int row = ((lz - oz * kBlock) * kBlock + (ly - oy * kBlock)) * kBlock;
                    const float* const* nbRow = nbDens + (oz + 1) * 9 + (oy + 1) * 3;
                    float* dst = S + (zz * kPad + yy) * kPad;
                    dst[0] = nbRow[0] ? nbRow[0][row + kBlock - 1] : 0.f;
                    std::uint32_t m = 0;
                    if (nbRow[1]) {
                        V8f v;
                        std::memcpy(&v, nbRow[1] + row, sizeof v);
                        std::memcpy(dst + 1, &v, sizeof v);
                        m = moveMask8(v >= iso) << 1;
                    } else {
                        std::fill(dst + 1, dst + 1 + kBlock, 0.f);
                    }
                    dst[kBlock + 1] = nbRow[2] ? nbRow[2][row] : 0.f;
                    dst[kBlock + 2] = nbRow[2] ? nbRow[2][row + 1] : 0.f;
                    m |= std::uint32_t(dst[0] >= iso) | (std::uint32_t(dst[kBlock + 1] >= iso) << (kBlock + 1)) |
                         (std::uint32_t(dst[kBlock + 2] >= iso) << (kBlock + 2));
                    inside[zz][yy] = m;
                }
            // Only the corners 0..kBlock (those of the block's cells, and the ends of its
            // owned edges) decide whether anything is crossed here.
            constexpr std::uint32_t kCornerBits = ((1u << (kBlock + 1)) - 1) << 1;  // lx 0 .. kBlock
            bool anyIn = false, anyOut = false;
            for (int zz = 1; zz <= kBlock + 1; ++zz)
                for (int yy = 1; yy <= kBlock + 1; ++yy) {
                    anyIn |= (inside[zz][yy] & kCornerBits) != 0;
                    anyOut |= (~inside[zz][yy] & kCornerBits) != 0;
                }
            if (!anyIn || !anyOut) continue;
            bo.crossed = true;
            cellsVisited += kBlockVerts;

            // owned edges: lower vertex in this block, along +x, +y or +z; only the crossed
            // ones (their ends differ in the inside bits) are visited
            // No fill: a slot is read only for an edge that is crossed, and this block writes
            // the slot of each of its crossed owned edges below (from the same densities).
            if (bo.edgeSlot.size() < std::size_t(3 * kBlockVerts)) bo.edgeSlot.resize(3 * kBlockVerts);
            const int gx0 = key.x * kBlock, gy0 = key.y * kBlock, gz0 = key.z * kBlock;
            for (int lz = 0; lz < kBlock; ++lz)
                for (int ly = 0; ly < kBlock; ++ly) {
                    const std::uint32_t m0 = inside[lz + 1][ly + 1] >> 1;  // bit lx
                    const std::uint32_t cross[3] = {(m0 ^ (m0 >> 1)) & 0xffu,
                                                    (m0 ^ (inside[lz + 1][ly + 2] >> 1)) & 0xffu,
                                                    (m0 ^ (inside[lz + 2][ly + 1] >> 1)) & 0xffu};
                    for (std::uint32_t bits = cross[0] | cross[1] | cross[2]; bits != 0; bits &= bits - 1) {
                        const int lx = __builtin_ctz(bits);
                        const int s0 = sIdx(lx, ly, lz);
                        const float v0 = S[s0];
                        for (int axis = 0; axis < 3; ++axis) {
                            if (!((cross[axis] >> lx) & 1u)) continue;
                            const int s1 = s0 + sStride[axis];
                            const float v1 = S[s1];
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
                                std::uint16_t(bo.positions.size() / 3);  // < 3 kBlockVerts
                            for (int a = 0; a < 3; ++a) {
                                bo.positions.push_back(float(p[a] * c));
                                bo.normals.push_back(nrm[a] / len);
                            }
                        }
                    }
                }

            // cells: lower corner in this block; the case index comes from the inside bits of
            // the four rows holding its corners, and rows of all-inside/outside cells are skipped
            for (int lz = 0; lz < kBlock; ++lz)
                for (int ly = 0; ly < kBlock; ++ly) {
                    const std::uint32_t r00 = inside[lz + 1][ly + 1] >> 1, r10 = inside[lz + 1][ly + 2] >> 1,
                                        r01 = inside[lz + 2][ly + 1] >> 1, r11 = inside[lz + 2][ly + 2] >> 1;
                    // bit lx: cell lx has both inside and outside corners (the others have
                    // no triangles)
                    const std::uint32_t all = r00 & r10 & r01 & r11, any = r00 | r10 | r01 | r11;
                    const std::uint32_t mixed = ((any | (any >> 1)) & ~(all & (all >> 1))) & ((1u << kBlock) - 1);
                    for (std::uint32_t cbits = mixed; cbits != 0; cbits &= cbits - 1) {
                        const int lx = __builtin_ctz(cbits);
                        const int cube = int(((r00 >> lx) & 1u) | (((r00 >> (lx + 1)) & 1u) << 1) |
                                             (((r10 >> (lx + 1)) & 1u) << 2) | (((r10 >> lx) & 1u) << 3) |
                                             (((r01 >> lx) & 1u) << 4) | (((r01 >> (lx + 1)) & 1u) << 5) |
                                             (((r11 >> (lx + 1)) & 1u) << 6) | (((r11 >> lx) & 1u) << 7));
                        if (kEdgeTable[cube] == 0) continue;
                        const std::int8_t* tri = kTriTable[cube];
                        if (lx < kBlock - 1 && ly < kBlock - 1 && lz < kBlock - 1) {
                            // every edge of the cell is this block's own
                            const int base = ((lz * kBlock + ly) * kBlock + lx) * 3;
                            for (int t = 0; t < 16 && tri[t] >= 0; ++t)
                                bo.refs.push_back(0x80000000u | bo.edgeSlot[std::size_t(base + edgeSlotDelta[tri[t]])]);
                            continue;
                        }
                        for (int t = 0; t < 16 && tri[t] >= 0; ++t) {
                            const int e = tri[t];
                            const int cl = kEdgeLower[e];
                            const int ex = lx + kCorner[cl][0], ey = ly + kCorner[cl][1], ez = lz + kCorner[cl][2];
                            const std::uint32_t code = std::uint32_t((ex >> kBlockShift) | ((ey >> kBlockShift) << 1) |
                                                                     ((ez >> kBlockShift) << 2));
                            const std::uint32_t slot =
                                std::uint32_t((((ez & (kBlock - 1)) * kBlock + (ey & (kBlock - 1))) * kBlock +
                                               (ex & (kBlock - 1))) * 3 + kEdgeAxis[e]);
                            // an edge of this block's own is resolved now (its vertex was made
                            // above): (1 << 31) | local vertex id
                            bo.refs.push_back(code == 0 ? (0x80000000u | bo.edgeSlot[slot]) : ((code << 16) | slot));
                        }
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
        const std::uint32_t* nt = im.nbTable.data() + std::size_t(b) * 27;
        const Impl::BlockOut* nbOut[8];
        for (int code = 0; code < 8; ++code) {
            const std::uint32_t nb = nt[(((code >> 2) & 1) + 1) * 9 + (((code >> 1) & 1) + 1) * 3 + (code & 1) + 1];
            nbOut[code] = nb == kEmpty ? nullptr : &im.blocks[nb];
        }
        std::uint32_t* dst = out.indices.data() + refBase[std::size_t(b)];
        for (std::uint32_t ref : bo.refs) {
            // The owner is stored (the edge's inside end is reached by a particle whose bin
            // stored every block down to one vertex below its support) and crossed (the
            // edge's ends lie in its corner range 0..kBlock), so it made the vertex.
            if (ref & 0x80000000u) {
                *dst++ = bo.base + (ref & 0x7fffffffu);
                continue;
            }
            const Impl::BlockOut* owner = nbOut[ref >> 16];
            *dst++ = owner->base + owner->edgeSlot[ref & 0xffffu];
        }
    }
    result.done = true;
    m_stats.triangles = out.triangleCount();
}

}  // namespace gisfluid
