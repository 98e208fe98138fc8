#pragma once
/// @file GpuBedFriction.h
/// The bed friction a DEM scene runs by default (terrain.bed_friction manning) as compute passes,
/// as TerrainContact's Manning branch (TerrainContact.h): the water column's depth at each
/// particle from the particles counted into square columns of side s over the DEM (an
/// open-addressing table of the occupied columns, keys claimed with atomicCompSwap, counts by
/// atomicAdd: column_count.comp), smoothed over the 5 x 5 columns around by the binomial weights
/// (columnDepths), and the depth-averaged Manning deceleration a = g n^2 |u_t| u_t / h^(4/3) on
/// each particle within h + s of the ground (bed_manning.comp). What the GPU does not have is
/// refused (GpuError from the constructor): the law of the wall (terrain.bed_friction log_law,
/// a smooth bed, a box's floor) and a roughness raster.
#include <cstddef>
#include <string>
#include <vector>

#include "gisfluid/core/Heightfield.h"
#include "gisfluid/core/TerrainContact.h"
#include "gisfluid/gpu/ComputeContext.h"
#include "gisfluid/gpu/ComputeProgram.h"
#include "gisfluid/gpu/GpuBuffer.h"
#include "gisfluid/gpu/GpuTerrain.h"

namespace gisfluid::gpu {

class GpuBedFriction {
public:
    /// The bed of `params` over `terrain` (null: refused, the law of the wall), whose heights
    /// `heights` holds on the GPU; particles of volume (2 r)^3 = layer^3.
    GpuBedFriction(ComputeContext& ctx, const ContactParams& params, const Heightfield* terrain, const WallBox& box,
                   const GpuTerrain& heights);
    /// True when the scene's bed is one the GPU runs (else the constructor throws `why`).
    static bool supported(const ContactParams& params, const Heightfield* terrain, const WallBox& box,
                          std::string& why);
    /// Subtracts the friction from the accelerations of n particles whose positions,
    /// velocities and accelerations are bound (GpuWcsph::bindState()). @param stepBound the
    /// longest the step can be (s): the friction never reverses a particle within it
    void apply(std::size_t n, float stepBound);
    /// The column depth of each of the n particles (tests; m), as columnDepths() gives it.
    std::vector<float> columnDepths(std::size_t n);

private:
    void countColumns(std::size_t n);
    void setColumns(const ComputeProgram& p) const;
    ComputeContext& m_ctx;
    BedFriction m_bed;
    ComputeProgram m_count, m_manning;
    const GpuTerrain& m_terrain;
    GpuBuffer m_keys, m_counts;
    unsigned m_width = 0, m_height = 0, m_mask = 0, m_shift = 0;
};

}  // namespace gisfluid::gpu
