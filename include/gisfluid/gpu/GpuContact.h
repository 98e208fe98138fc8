#pragma once
/// @file GpuContact.h
/// The terrain contact as compute passes, as TerrainContact (TerrainContact.h): the rebound of
/// eq. (4.2) from the terrain under each particle (eq. 4.1; the heightfield in a buffer, nodata
/// as NaN) and from the tank's walls (contact_rebound.comp), and the non-penetration guard after
/// integration (contact_guard.comp). The bed friction is GpuBedFriction's (a ContactParams with
/// the bed enabled is refused here).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/Particles.h"
#include "gisfluid/core/TerrainContact.h"
#include "gisfluid/gpu/ComputeContext.h"
#include "gisfluid/gpu/ComputeProgram.h"
#include "gisfluid/gpu/GpuBuffer.h"
#include "gisfluid/gpu/GpuTerrain.h"

namespace gisfluid::gpu {

/// Positions, velocities and accelerations in SSBOs (structure of arrays), bound at the
/// bindings of common.glsl (0-2, 13-15, 17-19).
struct GpuParticleState {
    explicit GpuParticleState(const GlApi& gl)
        : x(gl), y(gl), z(gl), vx(gl), vy(gl), vz(gl), ax(gl), ay(gl), az(gl) {}
    GpuBuffer x, y, z, vx, vy, vz, ax, ay, az;
    std::size_t n = 0;
    void upload(const Particles& p);
    /// Positions, velocities and accelerations back into p (resized to n).
    void download(Particles& p) const;
    void bind() const;
};

/// What one guard pass did: the particles it put back, and those still outside the tank or under
/// the terrain after it (TerrainContact::countBelow's rule, 0 unless something is wrong).
struct GuardCounts {
    std::uint32_t corrected = 0;
    std::uint32_t stillOutside = 0;
};

class GpuContact {
public:
    /// terrain may be null; the terrain must outlive nothing (its heights are copied).
    GpuContact(ComputeContext& ctx, const ContactParams& params, const Heightfield* terrain, const WallBox& box);
    /// Adds the rebound accelerations to s.ax..az.
    void applyRebound(GpuParticleState& s);
    /// Puts particles below the terrain or outside the tank back, and counts those still out.
    GuardCounts guard(GpuParticleState& s);
    /// The same on n particles whose buffers the caller has bound at GpuParticleState's
    /// bindings (GpuWcsph::bindState()).
    void applyRebound(std::size_t n);
    /// The same with the spring's stiffness and damping given (a dfsph step's follow the step:
    /// SimulationConfig::contactFollowsStep).
    void applyRebound(std::size_t n, float kStiff, float kDamp);
    GuardCounts guard(std::size_t n);

private:
    void setCommon(const ComputeProgram& p) const;
    ComputeContext& m_ctx;
    ContactParams m_params;
    WallBox m_box;
    ComputeProgram m_rebound, m_guard;
    GpuTerrain m_terrain;
    GpuBuffer m_counter;
    std::vector<std::uint32_t> m_counts;
};

}  // namespace gisfluid::gpu
