#pragma once
/// @file SlotPasses.h (private to gisfluid_core)
/// The slot-order machinery the solvers' vectorised passes share (CountingSortGrid): particles
/// are visited in the grid's sort order, the stencil rows come once per cell, pruned per
/// particle (CountingSortGrid::forEachSlotWithStencil), and every row is a contiguous range of
/// the grid's sorted positions and of per-slot scratch arrays, so inner loops are branch-free
/// and vectorise (omp simd; AVX-512 with -march=native).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "gisfluid/core/NeighborGrid.h"

namespace gisfluid {
namespace slots {

using Index = std::ptrdiff_t;

/// Per-slot values of the force pass, gathered in the density pass (kept between steps, so a
/// steady particle count allocates nothing).
struct SlotScratch {
    std::vector<float> vx, vy, vz, a, b;
    void resize(std::size_t n) {  // padded like the grid's sorted positions
        const std::size_t m = n + CountingSortGrid::kSlotPad;
        vx.resize(m, 0.f); vy.resize(m, 0.f); vz.resize(m, 0.f); a.resize(m, 0.f); b.resize(m, 0.f);
    }
};

constexpr std::size_t kSlotBlock = 256;
/// Both passes prune the stencil rows per particle. Pruning pays most in the force pass; in the
/// cheap density pass, full cell rows (the same trip counts for every slot of a cell, so
/// better branch prediction) measured the same within noise: false is the alternative.
constexpr bool kPruneDensity = true;

/// sqrt of r^2 >= 0 in the slot loops. GCC vectorises it only when built with -fno-math-errno
/// (errno is never read here); otherwise the loops stay scalar but correct.
inline float slotSqrt(float x) { return std::sqrt(x); }
/// Lanes of the inner loops: one AVX-512 vector of floats (two AVX2 ones). A range is walked
/// in whole vectors from its start; lanes at or past its end are masked (the arrays are padded).
constexpr int kLanes = int(CountingSortGrid::kSlotPad);
static_assert(kLanes == 16, "hsum16 sums 16 lanes");

/// Sum of 16 lane accumulators as a tree (depth 4, not a chain of 15 dependent adds).
inline float hsum16(const float* L) {
    float a[8], b[4];
    for (int l = 0; l < 8; ++l) a[l] = L[l] + L[l + 8];
    for (int l = 0; l < 4; ++l) b[l] = a[l] + a[l + 4];
    return (b[0] + b[2]) + (b[1] + b[3]);
}

/// f(j0, cnt) for every block of kLanes slots of every stencil range: rows are walked in whole
/// vectors from their start; lanes at or past the row's end (cnt) are masked by f.
template <class F>
inline void forEachLaneBlock(const std::uint32_t (*rng)[2], int nr, F&& f) {
    for (int r = 0; r < nr; ++r) {
        const std::uint32_t jb = rng[r][0], je = rng[r][1];
        for (std::uint32_t j0 = jb; j0 < je; j0 += kLanes) f(j0, int(je - j0));
    }
}

/// f(k, ranges, nRanges) for every slot, blocks of kSlotBlock slots shared out dynamically (a
/// descheduled thread on a busy machine does not hold the other one back). Below 4096
/// particles a pass takes well under a millisecond and runs on one thread: a fork/join there
/// costs more than it saves, and on a shared machine it can cost a whole time slice.
template <class F>
void forEachSlotParallel(const CountingSortGrid& g, std::size_t n, F&& f, bool prune) {
    const Index blocks = Index((n + kSlotBlock - 1) / kSlotBlock);
#pragma omp parallel for schedule(dynamic, 2) if (n >= 4096)
    for (Index b = 0; b < blocks; ++b)
        g.forEachSlotWithStencil(std::size_t(b) * kSlotBlock, std::min(n, std::size_t(b + 1) * kSlotBlock), f, prune);
}

/// Ghost slots (Solver::setGhosts): which slots hold periodic ghosts and the slot of each one's
/// source, so a pass can copy the values its neighbours read into the ghost slots, or read them
/// from the source slot by index. Empty (any() false) without ghosts.
struct GhostSlots {
    std::vector<std::uint32_t> ghost, source;  ///< ghost slots and their sources' slots
    std::vector<std::uint8_t> isGhost;         ///< per slot (empty without ghosts)
    std::vector<std::uint32_t> slotOf;         ///< scratch: particle -> slot
    bool any() const { return !ghost.empty(); }
    void build(const CountingSortGrid& g, std::size_t n, std::size_t realCount,
               const std::vector<std::uint32_t>* ghostSource) {
        ghost.clear();
        source.clear();
        isGhost.clear();
        if (!ghostSource || realCount >= n) return;
        slotOf.resize(n);
        for (std::size_t k = 0; k < n; ++k) slotOf[g.particleOf(std::uint32_t(k))] = std::uint32_t(k);
        isGhost.assign(n + CountingSortGrid::kSlotPad, 0);
        for (std::size_t k = 0; k < n; ++k) {
            const std::uint32_t i = g.particleOf(std::uint32_t(k));
            if (i < realCount) continue;
            ghost.push_back(std::uint32_t(k));
            source.push_back(slotOf[(*ghostSource)[i - realCount]]);
            isGhost[k] = 1;
        }
    }
    bool ghostSlot(std::uint32_t s) const { return !isGhost.empty() && isGhost[s]; }
    /// a[ghost] = a[source] for every ghost slot.
    void copy(float* a) const {
        for (std::size_t q = 0; q < ghost.size(); ++q) a[ghost[q]] = a[source[q]];
    }
};

/// A per-slot float array padded like the grid's sorted positions (masked lanes may read past n).
inline void resizePadded(std::vector<float>& a, std::size_t n) { a.resize(n + CountingSortGrid::kSlotPad, 0.f); }

}  // namespace slots
}  // namespace gisfluid
