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
/// Bed friction (not in Wang et al., whose bed is free-slip): a smooth or rough bed is no-slip,
/// and its boundary layer is far thinner than a particle (y+ ~ 100 at the first layer of the
/// 5 cm dam break, 1e4-1e6 on a DEM). So the bed's shear stress comes from the law of the wall at
/// the first layer's distance y and tangential speed u_t, as a CFD wall function does it:
///   u_t / u* = (1/κ) ln(y / y0),  y0 = ν / (9 u*) + k_s / 30   (κ = 0.41; Christoffersen &
///   Jonsson 1985's blend of the smooth (E = 9) and fully rough (Nikuradse) laws),
/// and u* = sqrt(ν u_t / y) in the viscous sublayer (y u*/ν < 11). The stress τ = ρ u*² acts on
/// the layer of particles within one spacing s of the bed, each of which covers s² of it: on each
/// a = u*² / s against its tangential velocity, never more than stops it within the step. It acts
/// on the terrain and on a box's floor, not on the box's side walls (a validation slab's side
/// walls stand for symmetry planes; docs/validation.md).
///
/// Guard: the rebound is a force and cannot promise non-penetration within a step. After the
/// step, a particle still below the surface is put back on it, its velocity's normal component
/// reflected and damped; each such correction is counted (`guard_corrections`).
#include <cstddef>
#include <cstdint>
#include <array>
#include <vector>

#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/Particles.h"

namespace gisfluid {

/// The law of the wall (see above), for the bed friction.
struct BedFriction {
    bool enabled = false;
    float roughness = 0.f;        ///< k_s, Nikuradse's equivalent sand roughness (m); 0 = smooth.
                                  ///< Over the terrain a roughness map (Heightfield::bedRoughnessAt)
                                  ///< replaces it where it has a value.
    float viscosity = 1.0e-6f;    ///< ν, the fluid's molecular kinematic viscosity (m^2/s)
    float layer = 1.f;            ///< s, the particle spacing: the first layer's thickness (m)
    /// Over the terrain (not a box's floor), where k_s > 0: the depth-averaged Manning law on
    /// the whole water column instead of the law of the wall on its first layer (terrain
    /// bed_friction "manning", the default of a DEM scene). The bed's stress
    /// τ = ρ g n² |u| u / h^(1/3) (n = k_s^(1/6) / 21.1, Strickler) is shared among the column's
    /// particles by their mass, so each of them decelerates by a = g n² |u_t| u_t / h^(4/3), h
    /// the column's depth at the particle (columnDepths()), u_t its own velocity along the bed:
    /// a sheet of any thickness, one particle or many, feels the stress of the water it stands
    /// for, and steady uniform flow on a slope S runs at Manning's u = h^(2/3) S^(1/2) / n.
    bool manning = false;
    float gravity = 9.81f;        ///< g (m/s^2), Manning's law
    /// With the Manning bed, over the terrain: the shallow-water equations' pressure term
    /// a = -g ∇h (h the column depth, columnDepths()) on the bed's particles of a column thinner
    /// than two layers. Such a sheet's particles all lie at its free surface: their kernel sums
    /// stay below ρ0, the pressure solve leaves them at zero pressure (measured on the Jacksboro
    /// flood at r = 4.5 m: 82 % of the particles), and nothing else pushes water from where it is
    /// deep to where it is shallow. The bed's contact already gives -g ∇z_b, so the two make
    /// -g ∇(z_b + h) (water at rest over a slope stays at rest). Weight 1 below one layer,
    /// falling linearly to 0 at two, where the column's own SPH pressure carries its weight.
    bool columnPressure = false;
};

/// The water column's depth at each particle (m) for the Manning bed: the particles' rest
/// volume V counted into square columns of side `spacing` (V / spacing² each), smoothed over the 5 x 5
/// columns around (the kernel's support) by binomial weights (1 4 6 4 1)² / 256, read at the particle's
/// column. A sheet at rest spacing reads its thickness (k layers: 2 r k); a lone particle 36/256 of 2r,
/// 0.28 r, the thin film it would be were it spread (3 x 3 columns read 0.5 r; docs/validation.md).
/// Cost O(particles): over the tiles of kColumnTile x kColumnTile columns that hold water, each
/// a dense grid with a margin copied from its neighbours and smoothed axis by axis (the binomial
/// weights are separable: 5 + 5 taps a cell, 7 + 5 twice with the gradient), where those tiles
/// hold at most kTiledCellsPerParticle cells a particle (a lake, a stream, a sheet); else (water
/// scattered as spray, a tile or more a particle) an open-addressing table of the occupied
/// columns, 25 (45) probes a column. The two agree to float rounding (test_terrain_contact).
constexpr std::int64_t kColumnTile = 8;
constexpr std::size_t kTiledCellsPerParticle = 32;
/// The tables columnDepths() fills, kept by the caller so that a step allocates nothing.
struct ColumnDepthTable {
    std::vector<std::int64_t> keys, own;
    std::vector<float> vals;
    std::vector<float> smoothed;  ///< per slot: the smoothed depth and its gradient (x, z), once a column
    std::vector<float> raw, alongX, alongXGrad;   ///< the tiles' volumes, and smoothed along x
    std::vector<std::int64_t> tileOfSlot;         ///< the tile of each slot of `keys` (the tiled path)
    std::vector<std::array<std::int64_t, 2>> tiles;  ///< each tile's (x, z) in tiles
    bool tiled = false;     ///< the last call took the tiles
    bool useTiles = true;   ///< false: the table always (the bench's side by side)
};
/// With gradX and gradZ, also the horizontal gradient of the smoothed depth at the particle's
/// column (the central difference over the two neighbouring columns), for the depth-averaged
/// pressure of a sheet thinner than a layer (BedFriction::columnPressure).
void columnDepths(const Particles& p, float spacing, double particleVolume, std::vector<float>& depth,
                  ColumnDepthTable& table, std::vector<float>* gradX = nullptr, std::vector<float>* gradZ = nullptr);
/// The same with a table of its own (tests, one-off calls).
void columnDepths(const Particles& p, float spacing, double particleVolume, std::vector<float>& depth);

/// Friction velocity u* (m/s) of the law of the wall for tangential speed ut (m/s) at distance
/// y (m) from the bed.
float frictionVelocity(float ut, float y, const BedFriction& bed);

/// Manning's n (s/m^(1/3)) as Nikuradse's sand roughness through Strickler's relation
/// n = k_s^(1/6) / 21.1 (SI; Chow 1959 §5): k_s = (21.1 n)^6 (m).
double stricklerRoughness(double manningN);
/// The inverse: Manning's n of a sand roughness k_s (m), n = k_s^(1/6) / 21.1.
double stricklerManningN(double roughness);

struct ContactParams {
    enum class Model { Paper, Penalty };
    Model model = Model::Penalty;
    float radius = 0.5f;      ///< R (m)
    float kStiff = 1.0e4f;    ///< 1/s^2
    float kDamp = 100.f;      ///< 1/s
    float restitution = 0.3f; ///< guard: fraction of the normal speed kept after reflection
    BedFriction bed;
    float step = 0.f;         ///< the step (an upper bound of it) the friction acts over (s); 0: unbounded
    const float* columnDepth = nullptr;  ///< per particle: columnDepths() for the Manning bed (null: the law of the wall)
    const float* columnGradX = nullptr;  ///< per particle: the column depth's gradient (x, z), for columnPressure
    const float* columnGradZ = nullptr;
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
