#include "gisfluid/gpu/GpuTerrain.h"

#include <limits>
#include <vector>

namespace gisfluid::gpu {

GpuTerrain::GpuTerrain(const GlApi& gl, const Heightfield* terrain) : m_heights(gl) {
    std::vector<float> h(4, 0.f);
    if (terrain) {
        m_present = true;
        m_cols = terrain->cols();
        m_rows = terrain->rows();
        m_dx = terrain->dx();
        m_dz = terrain->dz();
        h.resize(std::size_t(m_cols) * std::size_t(m_rows));
        for (int r = 0; r < m_rows; ++r)
            for (int c = 0; c < m_cols; ++c)
                h[std::size_t(r) * std::size_t(m_cols) + std::size_t(c)] =
                    terrain->nodeValid(c, r) ? terrain->node(c, r) : std::numeric_limits<float>::quiet_NaN();
    }
    m_heights.upload(h.data(), h.size());
}

void GpuTerrain::use(const ComputeProgram& p) const {
    m_heights.bind(20);
    p.set("terrainCols", m_cols);
    p.set("terrainRows", m_rows);
    p.set("terrainDx", m_dx);
    p.set("terrainDz", m_dz);
}

}  // namespace gisfluid::gpu
