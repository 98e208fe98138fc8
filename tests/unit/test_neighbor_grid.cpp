// Tests of the neighbour search (NeighborGrid.h): CountingSortGrid and LinkedCellGrid against the
// O(n^2) BruteForceNeighbors on awkward point sets, eq. (3.2) keys, the 27-cell stencil, the
// hashed mode and the grid's fit to the fluid's bounding box.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "gisfluid/core/NeighborGrid.h"
#include "gisfluid/core/Particles.h"

using namespace gisfluid;

namespace {

struct Points {
    std::vector<float> x, y, z;
    void add(float px, float py, float pz) { x.push_back(px); y.push_back(py); z.push_back(pz); }
    std::size_t size() const { return x.size(); }
};

using NeighborSet = std::vector<std::pair<std::uint32_t, float>>;  // (j, r2), sorted by j

template <class Grid>
std::vector<NeighborSet> allNeighbors(const Grid& g, std::size_t n) {
    std::vector<NeighborSet> out(n);
    for (std::size_t i = 0; i < n; ++i) {
        g.forEachNeighbor(std::uint32_t(i), [&](std::uint32_t j, float, float, float, float r2) {
            out[i].emplace_back(j, r2);
        });
        std::sort(out[i].begin(), out[i].end());
    }
    return out;
}

/// Builds the three searches on `pts` and requires identical (j, r2) sets for every particle.
/// Returns the total neighbour count (so callers can check the case is not trivial).
std::size_t expectSameAsBruteForce(const Points& pts, float h, bool* hashed = nullptr) {
    const std::size_t n = pts.size();
    BruteForceNeighbors bf;
    CountingSortGrid cs;
    LinkedCellGrid lc;
    bf.build(pts.x.data(), pts.y.data(), pts.z.data(), n, h);
    cs.build(pts.x.data(), pts.y.data(), pts.z.data(), n, h);
    lc.build(pts.x.data(), pts.y.data(), pts.z.data(), n, h);
    EXPECT_EQ(cs.geometry().hashed, lc.geometry().hashed);
    if (hashed) *hashed = cs.geometry().hashed;
    const auto ref = allNeighbors(bf, n), a = allNeighbors(cs, n), b = allNeighbors(lc, n);
    std::size_t total = 0, badCs = 0, badLc = 0;
    for (std::size_t i = 0; i < n; ++i) {
        total += ref[i].size();
        // j == i is always its own neighbour (r2 = 0)
        EXPECT_TRUE(std::binary_search(ref[i].begin(), ref[i].end(), std::make_pair(std::uint32_t(i), 0.f)));
        if (a[i] != ref[i] && badCs++ < 5) ADD_FAILURE() << "CountingSortGrid differs at particle " << i
                                                       << ": " << a[i].size() << " vs " << ref[i].size();
        if (b[i] != ref[i] && badLc++ < 5) ADD_FAILURE() << "LinkedCellGrid differs at particle " << i
                                                       << ": " << b[i].size() << " vs " << ref[i].size();
    }
    EXPECT_EQ(badCs, 0u);
    EXPECT_EQ(badLc, 0u);
    return total;
}

}  // namespace

TEST(NeighborGrid, RandomPointsWithNegativeCoordinatesMatchBruteForce) {
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> u(-7.3f, 2.1f);
    Points pts;
    for (int i = 0; i < 3000; ++i) pts.add(u(rng), u(rng) * 0.5f - 3.f, u(rng));
    bool hashed = true;
    const std::size_t total = expectSameAsBruteForce(pts, 0.45f, &hashed);
    EXPECT_FALSE(hashed);
    EXPECT_GT(total, 3000u * 3);  // plenty of non-self pairs
}

TEST(NeighborGrid, ClusteredPointsWithManyEmptyCellsMatchBruteForce) {
    std::mt19937 rng(2);
    std::normal_distribution<float> nd(0.f, 0.2f);
    Points pts;
    const float centres[4][3] = {{-5, 0, -5}, {5, 2, 5}, {-5, 2, 5}, {0.f, -1.f, 0.f}};
    for (const auto& c : centres)
        for (int i = 0; i < 600; ++i) pts.add(c[0] + nd(rng), c[1] + nd(rng), c[2] + nd(rng));
    bool hashed = true;
    const float h = 0.5f;
    expectSameAsBruteForce(pts, h, &hashed);
    // ~24 x 9 x 24 cells for 2400 points: dense, but most cells empty
    EXPECT_FALSE(hashed);
}

TEST(NeighborGrid, PointsExactlyOnCellBordersMatchBruteForce) {
    // h = 0.25 is exact in binary: lattice points at multiples of h sit exactly on cell faces,
    // and lattice neighbours at exactly r = h must be excluded (r2 < h^2 is strict).
    for (float h : {0.25f, 0.1f, 0.3f}) {
        Points pts;
        for (int i = -4; i <= 4; ++i)
            for (int j = -3; j <= 3; ++j)
                for (int k = -4; k <= 4; ++k) pts.add(i * h, j * h, k * h);
        // half-spaced points, also on faces/edges of cells, and a row offset by tiny amounts
        for (int i = -8; i <= 8; ++i) pts.add(i * 0.5f * h, 0.5f * h, -h);
        for (int i = 0; i < 20; ++i) pts.add(h + std::ldexp(1.f, -20) * i, 2.f * h, 0.f);
        expectSameAsBruteForce(pts, h);
    }
    // the exact-h case: a neighbour at exactly distance h is not reported
    Points two;
    two.add(0.f, 0.f, 0.f);
    two.add(0.25f, 0.f, 0.f);
    CountingSortGrid cs;
    cs.build(two.x.data(), two.y.data(), two.z.data(), 2, 0.25f);
    int count = 0;
    cs.forEachNeighbor(0, [&](std::uint32_t, float, float, float, float) { ++count; });
    EXPECT_EQ(count, 1);
}

TEST(NeighborGrid, EmptyAndSingletonSets) {
    Points none;
    CountingSortGrid cs;
    LinkedCellGrid lc;
    cs.build(none.x.data(), none.y.data(), none.z.data(), 0, 1.f);
    lc.build(none.x.data(), none.y.data(), none.z.data(), 0, 1.f);
    EXPECT_EQ(cs.size(), 0u);
    EXPECT_TRUE(cs.sortedOrder().empty());
    EXPECT_EQ(cs.geometry().dimX * cs.geometry().dimY * cs.geometry().dimZ, 1);
    EXPECT_FALSE(cs.geometry().hashed);

    Points one;
    one.add(-123.5f, 42.f, 7.f);
    cs.build(one.x.data(), one.y.data(), one.z.data(), 1, 2.f);
    lc.build(one.x.data(), one.y.data(), one.z.data(), 1, 2.f);
    for (int which = 0; which < 2; ++which) {
        std::vector<std::pair<std::uint32_t, float>> got;
        auto f = [&](std::uint32_t j, float dx, float dy, float dz, float r2) {
            EXPECT_EQ(dx, 0.f); EXPECT_EQ(dy, 0.f); EXPECT_EQ(dz, 0.f);
            got.emplace_back(j, r2);
        };
        if (which == 0) cs.forEachNeighbor(0, f); else lc.forEachNeighbor(0, f);
        ASSERT_EQ(got.size(), 1u);
        EXPECT_EQ(got[0].first, 0u);
        EXPECT_EQ(got[0].second, 0.f);
    }
    EXPECT_EQ(cs.geometry().minX, -123.5f);
    EXPECT_EQ(cs.geometry().dimX, 1);
}

TEST(NeighborGrid, SparseSpreadUsesHashedTableAndStillMatches) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-500.f, 500.f), v(0.f, 3.f), small(-0.4f, 0.4f);
    Points pts;
    // a thin flood over a 1 km valley: small puddles far apart, so cells >> 8 n
    for (int c = 0; c < 120; ++c) {
        const float cx = u(rng), cy = v(rng), cz = u(rng);
        for (int i = 0; i < 8; ++i) pts.add(cx + small(rng), cy + small(rng), cz + small(rng));
    }
    const float h = 0.5f;
    bool hashed = false;
    const std::size_t total = expectSameAsBruteForce(pts, h, &hashed);
    EXPECT_TRUE(hashed);
    EXPECT_GT(total, pts.size() * 2);
    CountingSortGrid cs;
    cs.build(pts.x.data(), pts.y.data(), pts.z.data(), pts.size(), h);
    const GridGeometry& g = cs.geometry();
    ASSERT_TRUE(g.hashed);
    // O(N) memory: a power of two, at least 2N buckets, but nowhere near the dense cell count
    EXPECT_EQ(g.tableSize & (g.tableSize - 1), 0u);
    EXPECT_GE(g.tableSize, 2 * pts.size());
    EXPECT_LE(g.tableSize, std::max<std::size_t>(1024, 4 * pts.size()));
    EXPECT_GT(double(g.dimX) * double(g.dimY) * double(g.dimZ), 8.0 * pts.size() + 4096.0);
}

TEST(NeighborGrid, CountingSortAfterPermuteGivesSameNeighborsThroughIds) {
    for (int mode = 0; mode < 2; ++mode) {  // 0: dense, 1: hashed
        std::mt19937 rng(4 + mode);
        const float span = mode == 0 ? 6.f : 400.f;
        std::uniform_real_distribution<float> u(-span, span), s(-0.6f, 0.6f);
        Particles p;
        std::uint32_t nextId = 1000;
        for (int c = 0; c < 100; ++c) {
            const float cx = u(rng), cy = u(rng) * 0.1f, cz = u(rng);
            for (int i = 0; i < 10; ++i)
                p.push(cx + s(rng), cy + s(rng), cz + s(rng), 0, 0, 0, 0.f, nextId++);
        }
        std::shuffle(p.id.begin(), p.id.end(), rng);  // ids unrelated to index
        const std::size_t n = p.size();
        const float h = 0.7f;
        CountingSortGrid cs;
        cs.build(p.x.data(), p.y.data(), p.z.data(), n, h);
        EXPECT_EQ(cs.geometry().hashed, mode == 1);
        EXPECT_FALSE(cs.reordered());
        // reference neighbour sets keyed by id
        std::vector<std::set<std::pair<std::uint32_t, float>>> before(n);
        const std::vector<std::uint32_t> idBefore = p.id;
        for (std::size_t i = 0; i < n; ++i)
            cs.forEachNeighbor(std::uint32_t(i), [&](std::uint32_t j, float, float, float, float r2) {
                before[i].emplace(idBefore[j], r2);
            });
        // the sort order is a permutation
        std::vector<std::uint32_t> order = cs.sortedOrder();
        std::vector<std::uint32_t> sortedCopy = order;
        std::sort(sortedCopy.begin(), sortedCopy.end());
        for (std::size_t k = 0; k < n; ++k) ASSERT_EQ(sortedCopy[k], k);

        p.permute(order);
        cs.markReordered(p.x.data(), p.y.data(), p.z.data());
        EXPECT_TRUE(cs.reordered());
        // in cell order, keys are non-decreasing along the arrays
        const GridGeometry& g = cs.geometry();
        std::uint32_t prevKey = 0;
        for (std::size_t k = 0; k < n; ++k) {
            int ix, iy, iz;
            g.cellOf(p.x[k], p.y[k], p.z[k], ix, iy, iz);
            const std::uint32_t key = g.key(ix, iy, iz);
            EXPECT_GE(key, prevKey) << k;
            prevKey = key;
        }
        std::size_t mismatches = 0;
        for (std::size_t a = 0; a < n; ++a) {
            // new index a holds old particle order[a]
            std::set<std::pair<std::uint32_t, float>> after;
            cs.forEachNeighbor(std::uint32_t(a), [&](std::uint32_t j, float, float, float, float r2) {
                after.emplace(p.id[j], r2);
            });
            if (after != before[order[a]]) ++mismatches;
        }
        EXPECT_EQ(mismatches, 0u) << "mode " << mode;
        // and against a brute force over the permuted arrays
        BruteForceNeighbors bf;
        bf.build(p.x.data(), p.y.data(), p.z.data(), n, h);
        EXPECT_EQ(allNeighbors(cs, n), allNeighbors(bf, n));
    }
}

TEST(NeighborGrid, Eq32KeyHasXFastestThenZThenY) {
    Points pts;
    pts.add(0.f, 0.f, 0.f);
    pts.add(4.5f, 2.5f, 3.5f);  // h = 1: 5 x 3 x 4 cells (x, y, z)
    GridGeometry g;
    g.fit(pts.x.data(), pts.y.data(), pts.z.data(), pts.size(), 1.f);
    ASSERT_FALSE(g.hashed);
    EXPECT_EQ(g.dimX, 5);
    EXPECT_EQ(g.dimY, 3);
    EXPECT_EQ(g.dimZ, 4);
    EXPECT_EQ(g.tableSize, 60u);
    std::vector<int> seen(g.tableSize, 0);
    for (int iy = 0; iy < g.dimY; ++iy)
        for (int iz = 0; iz < g.dimZ; ++iz)
            for (int ix = 0; ix < g.dimX; ++ix) {
                const std::uint32_t k = g.key(ix, iy, iz);
                // Gindex = y_i * W * D + z_i * W + x_i
                EXPECT_EQ(k, std::uint32_t(iy * g.dimX * g.dimZ + iz * g.dimX + ix));
                ASSERT_LT(k, g.tableSize);
                ++seen[k];
            }
    for (int c : seen) EXPECT_EQ(c, 1);  // a bijection onto 0 .. tableSize-1
    EXPECT_EQ(g.key(1, 0, 0) - g.key(0, 0, 0), 1u);
    EXPECT_EQ(g.key(0, 0, 1) - g.key(0, 0, 0), std::uint32_t(g.dimX));
    EXPECT_EQ(g.key(0, 1, 0) - g.key(0, 0, 0), std::uint32_t(g.dimX * g.dimZ));
    // eq. (3.1): cell of a point relative to the box minimum, clamped into the lattice
    int ix, iy, iz;
    g.cellOf(2.7f, 1.2f, 3.99f, ix, iy, iz);
    EXPECT_EQ(ix, 2); EXPECT_EQ(iy, 1); EXPECT_EQ(iz, 3);
    g.cellOf(-10.f, 100.f, 2.f, ix, iy, iz);
    EXPECT_EQ(ix, 0); EXPECT_EQ(iy, 2); EXPECT_EQ(iz, 2);
}

TEST(NeighborGrid, StencilKeysAreDistinctAndExactlyTheInBoundsCells) {
    Points dense, sparse;
    dense.add(0.f, 0.f, 0.f);
    dense.add(5.5f, 4.5f, 6.5f);
    sparse.add(0.f, 0.f, 0.f);
    sparse.add(5000.f, 30.f, 5000.f);
    for (int which = 0; which < 2; ++which) {
        const Points& pts = which == 0 ? dense : sparse;
        GridGeometry g;
        g.fit(pts.x.data(), pts.y.data(), pts.z.data(), pts.size(), 1.f);
        EXPECT_EQ(g.hashed, which == 1);
        const int probes[][3] = {{0, 0, 0}, {3, 2, 4}, {int(g.dimX - 1), int(g.dimY - 1), int(g.dimZ - 1)},
                                 {0, 2, int(g.dimZ - 1)}, {int(g.dimX - 1), 0, 3}};
        for (const auto& c : probes) {
            std::uint32_t keys[27];
            const int nk = g.stencilKeys(c[0], c[1], c[2], keys);
            std::set<std::uint32_t> got(keys, keys + nk);
            EXPECT_EQ(got.size(), std::size_t(nk)) << "duplicate keys";
            std::set<std::uint32_t> expect;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dz = -1; dz <= 1; ++dz)
                    for (int dx = -1; dx <= 1; ++dx) {
                        const std::int64_t x = c[0] + dx, y = c[1] + dy, z = c[2] + dz;
                        if (x < 0 || y < 0 || z < 0 || x >= g.dimX || y >= g.dimY || z >= g.dimZ) continue;
                        expect.insert(g.key(x, y, z));
                    }
            EXPECT_EQ(got, expect);
            for (std::uint32_t k : got) EXPECT_LT(k, g.tableSize);
        }
        std::uint32_t keys[27];
        if (which == 0) {
            EXPECT_EQ(g.stencilKeys(3, 2, 4, keys), 27);  // interior
            EXPECT_EQ(g.stencilKeys(0, 0, 0, keys), 8);   // corner
            EXPECT_EQ(g.stencilKeys(0, 2, 3, keys), 18);  // face
        }
    }
}

TEST(NeighborGrid, GeometryCoversTheFluidBoxNotTheDem) {
    // a puddle at (1000..1010, 50..52, 2000..2004) of a 5 km DEM: the lattice starts at the
    // puddle's minimum corner and has extent / h + 1 cells per axis at most
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> ux(1000.f, 1010.f), uy(50.f, 52.f), uz(2000.f, 2004.f);
    Points pts;
    for (int i = 0; i < 500; ++i) pts.add(ux(rng), uy(rng), uz(rng));
    const float h = 0.8f;
    CountingSortGrid cs;
    cs.build(pts.x.data(), pts.y.data(), pts.z.data(), pts.size(), h);
    const GridGeometry& g = cs.geometry();
    const float lo[3] = {*std::min_element(pts.x.begin(), pts.x.end()),
                         *std::min_element(pts.y.begin(), pts.y.end()),
                         *std::min_element(pts.z.begin(), pts.z.end())};
    const float hi[3] = {*std::max_element(pts.x.begin(), pts.x.end()),
                         *std::max_element(pts.y.begin(), pts.y.end()),
                         *std::max_element(pts.z.begin(), pts.z.end())};
    EXPECT_EQ(g.minX, lo[0]);
    EXPECT_EQ(g.minY, lo[1]);
    EXPECT_EQ(g.minZ, lo[2]);
    const std::int64_t dims[3] = {g.dimX, g.dimY, g.dimZ};
    for (int a = 0; a < 3; ++a) {
        const double extent = double(hi[a]) - double(lo[a]);
        EXPECT_LE(dims[a], std::int64_t(std::floor(extent / h)) + 1) << a;
        // and it covers the box: the far corner lies inside the last cell
        const float mins[3] = {g.minX, g.minY, g.minZ};
        EXPECT_GT(double(mins[a]) + double(dims[a]) * h, double(hi[a])) << a;
    }
    EXPECT_FALSE(g.hashed);
    EXPECT_EQ(std::int64_t(g.tableSize), g.dimX * g.dimY * g.dimZ);
    // every point maps into the lattice without clamping (its unclamped coordinate is in range)
    for (std::size_t i = 0; i < pts.size(); ++i) {
        const int cx = int((pts.x[i] - g.minX) * g.invCell);
        const int cy = int((pts.y[i] - g.minY) * g.invCell);
        const int cz = int((pts.z[i] - g.minZ) * g.invCell);
        EXPECT_LT(cx, g.dimX); EXPECT_LT(cy, g.dimY); EXPECT_LT(cz, g.dimZ);
    }
    EXPECT_LT(cs.memoryBytes(), 64u * 1024u);  // a few hundred cells, not a DEM-sized grid
}
