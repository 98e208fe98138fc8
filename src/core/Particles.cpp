#include "gisfluid/core/Particles.h"

#include <algorithm>
#include <numeric>
#include <random>

namespace gisfluid {

void Particles::resize(std::size_t n) {
    forEachArray([n](auto& a) { a.resize(n, 0.f); }, [n](auto& a) { a.resize(n, 0u); });
}

void Particles::reserve(std::size_t n) {
    forEachArray([n](auto& a) { a.reserve(n); }, [n](auto& a) { a.reserve(n); });
}

std::size_t Particles::push(float px, float py, float pz, float pvx, float pvy, float pvz,
                            float time, std::uint32_t pid) {
    const std::size_t i = size();
    x.push_back(px); y.push_back(py); z.push_back(pz);
    vx.push_back(pvx); vy.push_back(pvy); vz.push_back(pvz);
    ax.push_back(0.f); ay.push_back(0.f); az.push_back(0.f);
    density.push_back(0.f); pressure.push_back(0.f); wetTime.push_back(time);
    kappaV.push_back(0.f);
    kappa.push_back(0.f);
    id.push_back(pid);
    return i;
}

void Particles::permute(const std::vector<std::uint32_t>& order) {
    const std::size_t n = order.size();
    m_scratchF.resize(n);
    m_scratchU.resize(n);
    forEachArray(
        [&](std::vector<float>& a) {
#pragma omp parallel for schedule(static) if (n >= 4096)
            for (std::ptrdiff_t i = 0; i < std::ptrdiff_t(n); ++i) m_scratchF[i] = a[order[i]];
            a.swap(m_scratchF);
        },
        [&](std::vector<std::uint32_t>& a) {
            for (std::size_t i = 0; i < n; ++i) m_scratchU[i] = a[order[i]];
            a.swap(m_scratchU);
        });
}

void Particles::shuffle(std::uint32_t seed) {
    std::vector<std::uint32_t> order(size());
    std::iota(order.begin(), order.end(), 0u);
    std::mt19937 rng(seed);
    std::shuffle(order.begin(), order.end(), rng);
    permute(order);
}

std::size_t Particles::removeMarked(const std::vector<std::uint8_t>& remove) {
    const std::size_t n = size();
    std::size_t kept = 0;
    for (std::size_t i = 0; i < n; ++i) kept += remove[i] ? 0 : 1;
    if (kept == n) return 0;
    auto compact = [&](auto& a) {
        std::size_t w = 0;
        for (std::size_t i = 0; i < n; ++i)
            if (!remove[i]) a[w++] = a[i];
        a.resize(w);
    };
    forEachArray(compact, compact);
    return n - kept;
}

}  // namespace gisfluid
