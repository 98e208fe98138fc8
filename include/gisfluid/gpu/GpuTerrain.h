#pragma once
/// @file GpuTerrain.h
/// A heightfield in a shader storage buffer (row-major heights, nodata as NaN) for the passes
/// that include terrain.glsl, and the uniforms that describe it.
#include "gisfluid/core/Heightfield.h"
#include "gisfluid/gpu/ComputeProgram.h"
#include "gisfluid/gpu/GpuBuffer.h"

namespace gisfluid::gpu {

class GpuTerrain {
public:
    /// terrain may be null (no terrain: the passes skip it); its heights are copied.
    GpuTerrain(const GlApi& gl, const Heightfield* terrain);
    bool present() const { return m_present; }
    /// Binds the heights (binding 20) and sets terrainCols/Rows/Dx/Dz on p.
    void use(const ComputeProgram& p) const;

private:
    bool m_present = false;
    int m_cols = 2, m_rows = 2;
    float m_dx = 1.f, m_dz = 1.f;
    GpuBuffer m_heights;
};

}  // namespace gisfluid::gpu
