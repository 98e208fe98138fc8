#pragma once
/// @file TerrainContact.h
/// Particle-terrain interaction (Wang et al. 2012 §4), O(N): each particle looks up the terrain
/// triangle under it (eq. 4.1) instead of testing the M triangles of the DEM.
///
/// Rebound, eq. (4.2): with d the vertical distance from particle X_i to the surface point T_i
/// under it, R the contact radius, u_i the velocity and n the triangle's unit normal,
///   f_i = [K_stiff (2R - d) - K_damp (u_i . n)] n   for d < R,   0 otherwise.
/// Model "paper" applies that formula as printed. Its spring term jumps from 0 to K_stiff R when
/// a particle crosses d = R, so particles chatter; model "penalty" (the default) uses the
/// penetration R - d instead of 2R - d, a spring that starts at zero force. Both treat K as per
/// unit mass (f is an acceleration, 1/s^2 and 1/s), so one setting serves any particle size, and
/// neither pulls a particle towards the ground (a negative f is cut to 0).
/// We take R as the particle radius (the paper's "radius of the smoothed particle"), so resting
/// water sits one radius above the ground, like a sphere on the surface.
///
/// Guard: the rebound is a force and cannot promise non-penetration within a step. After the
/// step, a particle still below the surface is put back on it, its velocity's normal component
/// reflected and damped; each such correction is counted (`guard_corrections`).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/Particles.h"

namespace gisfluid {

struct ContactParams {
    enum class Model { Paper, Penalty };
    Model model = Model::Penalty;
    float radius = 0.5f;      ///< R (m)
    float kStiff = 1.0e4f;    ///< 1/s^2
    float kDamp = 100.f;      ///< 1/s
    float restitution = 0.3f; ///< guard: fraction of the normal speed kept after reflection
};

/// Axis-aligned walls of a validation tank (the box's inside is the fluid's domain).
struct WallBox {
    bool enabled = false;
    float min[3] = {0, 0, 0};
    float max[3] = {1, 1, 1};
};

class TerrainContact {
public:
    explicit TerrainContact(const ContactParams& params) : m_params(params) {}
    const ContactParams& params() const { return m_params; }

    /// Adds the rebound acceleration of eq. (4.2) to p.ax..az for every particle within R of the
    /// terrain (when given) and of the box walls (when enabled).
    void applyRebound(const Heightfield* terrain, const WallBox& box, Particles& p) const {
        applyRebound(terrain, box, p, m_params);
    }
    /// The same with other parameters (DFSPH ties the stiffness to its step).
    void applyRebound(const Heightfield* terrain, const WallBox& box, Particles& p,
                      const ContactParams& params) const;

    /// After integration: puts particles that ended below the terrain or outside the box back on
    /// the surface. @return how many it corrected.
    std::size_t guard(const Heightfield* terrain, const WallBox& box, Particles& p) const;

    /// Particles strictly below the terrain surface (or outside the box): must be 0 after guard().
    std::size_t countBelow(const Heightfield* terrain, const WallBox& box, const Particles& p) const;

    /// The largest stable step for the contact spring and damper (s): symplectic Euler is stable
    /// for dt < 2 / omega with omega = sqrt(K_stiff); we keep a factor 2 margin.
    float stableDt() const;

private:
    ContactParams m_params;
};

}  // namespace gisfluid
