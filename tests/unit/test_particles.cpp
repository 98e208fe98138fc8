// Tests of the structure-of-arrays particle set (Particles.h): every array stays consistent
// through resize, push, permute and removeMarked.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <random>
#include <vector>

#include "gisfluid/core/Particles.h"

using gisfluid::Particles;

namespace {

/// All float arrays, in forEachArray order, as pointers for uniform checks.
std::vector<std::vector<float>*> floatArrays(Particles& p) {
    return {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.ax, &p.ay, &p.az,
            &p.density, &p.pressure, &p.wetTime, &p.kappaV, &p.kappa};
}

/// A distinct, recognisable value for array k of the particle with identity `id`.
float tag(std::uint32_t id, std::size_t k) { return float(id) * 16.f + float(k); }

/// n particles with id = 7 i + 3 and every float array k holding tag(id, k).
Particles tagged(std::size_t n) {
    Particles p;
    p.resize(n);
    for (std::size_t i = 0; i < n; ++i) p.id[i] = std::uint32_t(7 * i + 3);
    auto arrays = floatArrays(p);
    for (std::size_t k = 0; k < arrays.size(); ++k)
        for (std::size_t i = 0; i < n; ++i) (*arrays[k])[i] = tag(p.id[i], k);
    return p;
}

/// Every array has size n and holds, at every index, the values of the id stored there.
void expectConsistent(Particles& p, std::size_t n) {
    ASSERT_EQ(p.size(), n);
    ASSERT_EQ(p.id.size(), n);
    auto arrays = floatArrays(p);
    for (std::size_t k = 0; k < arrays.size(); ++k) {
        ASSERT_EQ(arrays[k]->size(), n) << "array " << k;
        for (std::size_t i = 0; i < n; ++i)
            ASSERT_EQ((*arrays[k])[i], tag(p.id[i], k)) << "array " << k << " index " << i;
    }
}

}  // namespace

TEST(Particles, ResizeGrowsEveryArrayWithZerosAndShrinks) {
    Particles p;
    EXPECT_TRUE(p.empty());
    p.resize(37);
    EXPECT_EQ(p.size(), 37u);
    EXPECT_FALSE(p.empty());
    EXPECT_EQ(p.id.size(), 37u);
    for (auto* a : floatArrays(p)) {
        ASSERT_EQ(a->size(), 37u);
        for (float v : *a) EXPECT_EQ(v, 0.f);
    }
    for (std::uint32_t v : p.id) EXPECT_EQ(v, 0u);
    p.x[5] = 2.f;
    p.id[5] = 9;
    p.resize(10);  // shrinking keeps the prefix
    EXPECT_EQ(p.x[5], 2.f);
    EXPECT_EQ(p.id[5], 9u);
    for (auto* a : floatArrays(p)) EXPECT_EQ(a->size(), 10u);
    p.clear();
    EXPECT_TRUE(p.empty());
    for (auto* a : floatArrays(p)) EXPECT_TRUE(a->empty());
    EXPECT_TRUE(p.id.empty());
}

TEST(Particles, PushAppendsOneParticleAtRest) {
    Particles p;
    p.reserve(4);
    EXPECT_EQ(p.push(1, 2, 3, 4, 5, 6, 0.5f, 42), 0u);
    EXPECT_EQ(p.push(-1, -2, -3, -4, -5, -6, 1.5f, 7), 1u);
    ASSERT_EQ(p.size(), 2u);
    for (auto* a : floatArrays(p)) EXPECT_EQ(a->size(), 2u);
    EXPECT_EQ(p.x[1], -1.f); EXPECT_EQ(p.y[1], -2.f); EXPECT_EQ(p.z[1], -3.f);
    EXPECT_EQ(p.vx[0], 4.f); EXPECT_EQ(p.vy[0], 5.f); EXPECT_EQ(p.vz[0], 6.f);
    EXPECT_EQ(p.wetTime[0], 0.5f);
    EXPECT_EQ(p.wetTime[1], 1.5f);
    EXPECT_EQ(p.id[0], 42u);
    EXPECT_EQ(p.id[1], 7u);
    for (std::size_t i = 0; i < 2; ++i) {
        EXPECT_EQ(p.ax[i], 0.f); EXPECT_EQ(p.ay[i], 0.f); EXPECT_EQ(p.az[i], 0.f);
        EXPECT_EQ(p.density[i], 0.f);
        EXPECT_EQ(p.pressure[i], 0.f);
    }
}

TEST(Particles, PermuteMovesEveryArrayTogether) {
    const std::size_t n = 1000;
    Particles p = tagged(n);
    std::vector<std::uint32_t> order(n);
    std::iota(order.begin(), order.end(), 0u);
    std::mt19937 rng(1);
    std::shuffle(order.begin(), order.end(), rng);
    const std::vector<std::uint32_t> idBefore = p.id;
    p.permute(order);
    expectConsistent(p, n);
    for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(p.id[i], idBefore[order[i]]);  // new[i] = old[order[i]]
    // a second permute (reusing the scratch buffers) composes, and the inverse restores the start
    std::vector<std::uint32_t> inverse(n);
    for (std::size_t i = 0; i < n; ++i) inverse[order[i]] = std::uint32_t(i);
    p.permute(inverse);
    expectConsistent(p, n);
    EXPECT_EQ(p.id, idBefore);
    // identity is a no-op
    std::vector<std::uint32_t> ident(n);
    std::iota(ident.begin(), ident.end(), 0u);
    p.permute(ident);
    expectConsistent(p, n);
    EXPECT_EQ(p.id, idBefore);
}

TEST(Particles, ShuffleIsAPermutationOfEveryArrayTogetherFixedByItsSeed) {
    const std::size_t n = 1000;
    Particles p = tagged(n), q = tagged(n), r = tagged(n);
    p.shuffle(7);
    q.shuffle(7);
    r.shuffle(8);
    expectConsistent(p, n);
    EXPECT_EQ(p.id, q.id);  // the same seed, the same order
    EXPECT_NE(p.id, r.id);
    std::vector<std::uint32_t> sorted = p.id;
    std::sort(sorted.begin(), sorted.end());
    for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(sorted[i], 7 * i + 3);  // each particle once (tagged's ids)
    std::size_t inPlace = 0;
    for (std::size_t i = 0; i < n; ++i) inPlace += p.id[i] == 7 * i + 3 ? 1 : 0;
    EXPECT_LT(inPlace, 20u);  // about 1 of a random permutation's n stays
}

TEST(Particles, RemoveMarkedKeepsTheOrderOfTheRest) {
    const std::size_t n = 500;
    Particles p = tagged(n);
    std::vector<std::uint8_t> remove(n, 0);
    std::mt19937 rng(2);
    std::bernoulli_distribution coin(0.3);
    std::vector<std::uint32_t> keptIds;
    std::size_t marked = 0;
    for (std::size_t i = 0; i < n; ++i) {
        remove[i] = coin(rng) ? 1 : 0;
        if (remove[i]) ++marked; else keptIds.push_back(p.id[i]);
    }
    remove[0] = 1;  // the first and the last go too
    if (!keptIds.empty() && keptIds.front() == p.id[0]) { keptIds.erase(keptIds.begin()); ++marked; }
    if (!remove[n - 1]) { remove[n - 1] = 1; keptIds.pop_back(); ++marked; }
    EXPECT_EQ(p.removeMarked(remove), marked);
    expectConsistent(p, n - marked);
    EXPECT_EQ(p.id, keptIds);  // same relative order
}

TEST(Particles, RemoveMarkedNoneOrAll) {
    Particles p = tagged(20);
    EXPECT_EQ(p.removeMarked(std::vector<std::uint8_t>(20, 0)), 0u);
    expectConsistent(p, 20);
    EXPECT_EQ(p.removeMarked(std::vector<std::uint8_t>(20, 1)), 20u);
    expectConsistent(p, 0);
    EXPECT_TRUE(p.empty());
}
