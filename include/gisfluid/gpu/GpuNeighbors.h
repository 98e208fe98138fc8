#pragma once
/// @file GpuNeighbors.h
/// The neighbour search and the density as compute passes on shader storage buffers: positions
/// in three float buffers (structure of arrays, as Particles), a counting sort into a hashed
/// uniform grid of cell edge h (grid_count.comp: bucket and rank by atomicAdd; GpuScan: the
/// buckets' starts; grid_scatter.comp: particle index and position in slot order), then the
/// density of eq. (2.1) with the cubic spline over the 27 cells around each particle
/// (density.comp). CountingSortGrid's hashed mode with the same primes, but on absolute cell
/// coordinates (32-bit, wrapping): no bounding box is needed, so no reduction pass before the
/// sort.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "gisfluid/gpu/ComputeContext.h"
#include "gisfluid/gpu/ComputeProgram.h"
#include "gisfluid/gpu/GpuBuffer.h"
#include "gisfluid/gpu/GpuScan.h"

namespace gisfluid::gpu {

class GpuNeighbors {
public:
    explicit GpuNeighbors(ComputeContext& ctx);

    /// Copies n positions to the GPU.
    void upload(const float* x, const float* y, const float* z, std::size_t n);
    /// Appends count positions to those on the GPU: the buffers grow keeping what they hold
    /// (the densities' too, so a read-back before the next step has a value for each particle).
    void append(const float* x, const float* y, const float* z, std::size_t count);
    /// The per-particle buffers that carry state from step to step (positions, densities), for
    /// a pass that compacts them; setSize() then says how many particles are left.
    std::vector<GpuBuffer*> particleBuffers() { return {&m_x, &m_y, &m_z, &m_rho}; }
    void setSize(std::size_t n) { m_n = n; }
    /// The counting sort for support h. tableSize 0: the next power of two >= 2 n (few
    /// collisions); a given size is rounded up to a power of two.
    void build(float h, std::uint32_t tableSize = 0);
    /// rho_i = mass sum_j W(r_ij) into the density buffer (and the neighbour counts), for the
    /// kernel's support `support` (0: the grid's cell edge; never more than it), over the 27
    /// cells or, with usePairs, over the neighbour list (buildPairs(), bound by bindPairs()).
    void computeDensity(float mass, float support = 0.f, bool usePairs = false);

    /// A neighbour list on the grid as build() left it (list_pairs.comp): each slot's slots
    /// within radius (at most the cell edge), in walk order (CSR: their count scanned into the
    /// starts, the total read back as one word), and the slots' positions now (listPositions).
    /// Not built (false) when it would take more than capBytes (4 a pair).
    bool buildPairs(float radius, std::size_t capBytes = kDefaultPairCapBytes);
    /// 1 GiB: 268M pairs, about 8M particles at 33 neighbours (a buffer's 2 GiB, the block size a
    /// desktop driver allows, would be all of a smaller GPU's memory at 16M).
    static constexpr std::size_t kDefaultPairCapBytes = std::size_t(1) << 30;
    /// Binds the list (49, 50) and the listing's positions (51).
    void bindPairs() const;
    /// The slots' positions (SPos) from where their particles are now, without sorting again
    /// (grid_refresh.comp): the list's slots stay valid while no particle moved too far.
    void refreshPositions();
    /// The list's starts (size() + 1) and slots (tests).
    void downloadPairs(std::vector<std::uint32_t>& start, std::vector<std::uint32_t>& slots) const;
    std::size_t pairCount() const { return m_pairCount; }

    /// Binds the positions, the grid and the densities (bindings 0-2, 5-10) for a pass that
    /// walks neighbours after build() and computeDensity().
    void bindGrid() const;
    float supportRadius() const { return m_h; }
    std::uint32_t tableMask() const { return m_tableMask; }
    std::size_t size() const { return m_n; }
    std::uint32_t tableSize() const { return m_tableMask + 1; }
    /// Read-backs (tests, stats): per particle, in upload order.
    std::vector<float> densities() const;
    std::vector<std::uint32_t> neighbourCounts() const;
    /// The particle of each slot, and each bucket's start and count.
    std::vector<std::uint32_t> sortedOrder() const;
    std::vector<std::uint32_t> cellStarts() const;
    std::vector<std::uint32_t> cellCounts() const;
    /// The buffer of the x (axis 0), y (1) or z (2) positions, in upload order: what the
    /// drawing binds as vertex attributes (GpuSimulation::positionBuffer).
    const GpuBuffer& positions(int axis) const { return axis == 0 ? m_x : axis == 1 ? m_y : m_z; }
    /// The positions as the buffers hold them (a pass may have moved them since upload()).
    void downloadPositions(std::vector<float>& x, std::vector<float>& y, std::vector<float>& z) const;

private:
    ComputeContext& m_ctx;
    const GlApi& m_gl;
    ComputeProgram m_count, m_scatter, m_density, m_listPairs, m_refresh;
    GpuScan m_scan, m_pairScan;
    GpuBuffer m_x, m_y, m_z, m_keys, m_rank, m_cellCount, m_cellStart, m_sorted, m_spos, m_rho, m_nbrs;
    GpuBuffer m_pairStart, m_pairs, m_listPos;
    std::size_t m_pairCount = 0;
    std::size_t m_n = 0;
    float m_h = 1.f;
    std::uint32_t m_tableMask = 0;
};

}  // namespace gisfluid::gpu
