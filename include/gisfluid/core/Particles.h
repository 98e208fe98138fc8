#pragma once
/// @file Particles.h
/// Structure-of-arrays particle set (as SPlisHSPlasH's FluidModel / PBD's ParticleData): one
/// contiguous float array per attribute, so the hot passes stream through memory and vectorise.
/// Every per-particle array is listed once in forEachArray(), so resize(), permute() and
/// compaction can never forget one (CompactNSearch's warning after a z-sort).
#include <cstddef>
#include <cstdint>
#include <vector>

namespace gisfluid {

struct Particles {
    // positions (m), local frame: x east, y up, z along DEM rows
    std::vector<float> x, y, z;
    // velocities (m/s)
    std::vector<float> vx, vy, vz;
    // accelerations of the current step (m/s^2)
    std::vector<float> ax, ay, az;
    std::vector<float> density;   ///< rho_i (kg/m^3), eq. (2.1)
    std::vector<float> pressure;  ///< p_i (Pa), from the method's equation of state
    std::vector<float> wetTime;   ///< simulated time at which the particle was emitted (s)
    /// DFSPH's divergence-solver pressure sum of the last step (m^2/s), its warm start
    /// (Bender & Koschier 2017 §4.3); 0 for the other methods.
    std::vector<float> kappaV;
    /// DFSPH's constant-density pressure sum of the last step (m^2/s^2), that solve's own warm
    /// start (§4.2); 0 for the other methods.
    std::vector<float> kappa;
    std::vector<std::uint32_t> id;  ///< stable identity (emission order), survives reordering

    std::size_t size() const { return x.size(); }
    bool empty() const { return x.empty(); }

    /// Calls f(vector) for every float array, then g(vector) for every integer array.
    template <class F, class G>
    void forEachArray(F&& f, G&& g) {
        visitArrays(*this, f, g);
    }
    /// The same, read-only (what a count of the arrays needs).
    template <class F, class G>
    void forEachArray(F&& f, G&& g) const {
        visitArrays(*this, f, g);
    }

    void resize(std::size_t n);
    void reserve(std::size_t n);
    void clear() { resize(0); }

    /// Appends one particle at rest density 0 and zero acceleration; returns its index.
    std::size_t push(float px, float py, float pz, float pvx, float pvy, float pvz,
                     float time, std::uint32_t pid);

    /// Reorders every array: new[i] = old[order[i]]. `order` must be a permutation of 0..n-1.
    /// Uses an internal scratch buffer that is kept, so a steady-state reorder allocates nothing.
    void permute(const std::vector<std::uint32_t>& order);
    /// Reorders every array into a random order (a permutation drawn from `seed`, the same for
    /// the same seed and size): what a long flow's mixing can leave of the order the particles
    /// were added in (the reorder's tests and benchmarks start from it).
    void shuffle(std::uint32_t seed);

    /// Removes the particles with remove[i] != 0, keeping the order of the rest.
    /// @return the number removed
    std::size_t removeMarked(const std::vector<std::uint8_t>& remove);

private:
    std::vector<float> m_scratchF;
    std::vector<std::uint32_t> m_scratchU;

    /// The one list of the arrays, for both overloads.
    template <class Self, class F, class G>
    static void visitArrays(Self& s, F& f, G& g) {
        f(s.x); f(s.y); f(s.z); f(s.vx); f(s.vy); f(s.vz); f(s.ax); f(s.ay); f(s.az);
        f(s.density); f(s.pressure); f(s.wetTime); f(s.kappaV); f(s.kappa);
        g(s.id);
    }
};

}  // namespace gisfluid
