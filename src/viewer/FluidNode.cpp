#include "gisfluid/viewer/FluidNode.h"

#include <osg/Point>
#include <osg/PointSprite>
#include <osg/StateSet>
#include <cstring>

#include "gisfluid/core/Timer.h"
#include "gisfluid/viewer/SceneFrame.h"
#include "gisfluid/viewer/Shaders.h"

namespace gisfluid::viewer {

SurfaceMode surfaceModeFromName(const std::string& name) {
    if (name == "none") return SurfaceMode::None;
    if (name == "particles") return SurfaceMode::Particles;
    return SurfaceMode::Mesh;
}

const char* surfaceModeName(SurfaceMode mode) {
    switch (mode) {
        case SurfaceMode::None: return "none";
        case SurfaceMode::Particles: return "particles";
        case SurfaceMode::Mesh: return "mesh";
    }
    return "mesh";
}

MarchingCubesSettings surfaceSettings(const Simulation& sim, double isoFraction, double cellSize) {
    MarchingCubesSettings s;
    s.cellSize = cellSize > 0.0 ? float(cellSize) : sim.particleRadius();
    s.supportRadius = sim.supportRadius();
    s.particleMass = sim.particleMass();
    s.isoDensity = float(isoFraction * double(sim.restDensity()));
    return s;
}

FluidNode::FluidNode(Simulation& sim, SurfaceMode mode, const MarchingCubesSettings& mc)
    : m_sim(sim), m_shown(mode == SurfaceMode::None ? SurfaceMode::Mesh : mode), m_mcSettings(mc) {
    setName("fluid");
    setNodeMask(kFluidMask);
    setDataVariance(osg::Object::DYNAMIC);
    if (m_shown == SurfaceMode::Mesh)
        buildMeshGeometry();
    else
        buildPointGeometry();
}

void FluidNode::buildMeshGeometry() {
    m_mc = std::make_unique<MarchingCubes>(m_mcSettings);
    m_meshGeom = new osg::Geometry;
    ++m_geometriesCreated;
    m_meshGeom->setName("water surface");
    m_meshGeom->setDataVariance(osg::Object::DYNAMIC);
    m_meshGeom->setUseDisplayList(false);
    m_meshGeom->setUseVertexBufferObjects(true);
    m_meshVerts = new osg::Vec3Array;
    m_meshNormals = new osg::Vec3Array;
    m_meshIndices = new osg::DrawElementsUInt(GL_TRIANGLES);
    m_meshGeom->setVertexArray(m_meshVerts.get());
    m_meshGeom->setNormalArray(m_meshNormals.get(), osg::Array::BIND_PER_VERTEX);
    m_meshGeom->addPrimitiveSet(m_meshIndices.get());
    osg::StateSet* ss = m_meshGeom->getOrCreateStateSet();
    ss->setAttributeAndModes(loadProgram("water").get(), osg::StateAttribute::ON);
    ss->setMode(GL_CULL_FACE, osg::StateAttribute::OFF);
    addDrawable(m_meshGeom.get());
    m_lastSteps = ~0ull;
}

void FluidNode::buildPointGeometry() {
    m_pointGeom = new osg::Geometry;
    ++m_geometriesCreated;
    m_pointGeom->setName("water particles");
    m_pointGeom->setDataVariance(osg::Object::DYNAMIC);
    m_pointGeom->setUseDisplayList(false);
    m_pointGeom->setUseVertexBufferObjects(true);
    m_pointVerts = new osg::Vec3Array;
    m_pointPrims = new osg::DrawArrays(GL_POINTS, 0, 0);
    m_pointGeom->setVertexArray(m_pointVerts.get());
    m_pointGeom->addPrimitiveSet(m_pointPrims.get());
    osg::StateSet* ss = m_pointGeom->getOrCreateStateSet();
    ss->setAttributeAndModes(loadProgram("particles").get(), osg::StateAttribute::ON);
    ss->setTextureAttributeAndModes(0, new osg::PointSprite, osg::StateAttribute::ON);
    ss->setMode(GL_VERTEX_PROGRAM_POINT_SIZE, osg::StateAttribute::ON);
    ss->addUniform(new osg::Uniform("u_radius", m_sim.particleRadius()));
    m_viewportHeight = new osg::Uniform("u_viewportHeight", m_viewportPx);
    ss->addUniform(m_viewportHeight.get());
    addDrawable(m_pointGeom.get());
    m_lastSteps = ~0ull;
}

SurfaceMode FluidNode::toggle() {
    m_shown = m_shown == SurfaceMode::Mesh ? SurfaceMode::Particles : SurfaceMode::Mesh;
    if (m_shown == SurfaceMode::Mesh && !m_meshGeom) buildMeshGeometry();
    if (m_shown == SurfaceMode::Particles && !m_pointGeom) buildPointGeometry();
    if (m_meshGeom) m_meshGeom->setNodeMask(m_shown == SurfaceMode::Mesh ? ~0u : 0u);
    if (m_pointGeom) m_pointGeom->setNodeMask(m_shown == SurfaceMode::Particles ? ~0u : 0u);
    update(true);
    return m_shown;
}

void FluidNode::update(bool force) {
    const std::uint64_t steps = m_sim.counters().steps;
    const std::size_t n = m_sim.particles().size();
    if (!force && steps == m_lastSteps && n == m_lastCount) return;
    m_lastSteps = steps;
    m_lastCount = n;
    if (m_shown == SurfaceMode::Mesh)
        updateMesh();
    else
        updatePoints();
}

void FluidNode::updateMesh() {
    const Particles& p = m_sim.particles();
    if (p.size() == 0) {
        m_mesh.clear();
    } else {
        ScopedTimer timer(m_sim.stageMs().surface);
        m_mc->extract(p.x.data(), p.y.data(), p.z.data(), p.size(), m_mesh);
    }
    const std::size_t nv = m_mesh.vertexCount();
    m_meshVerts->resize(nv);
    m_meshNormals->resize(nv);
    if (nv) {
        std::memcpy((*m_meshVerts)[0].ptr(), m_mesh.positions.data(), nv * 3 * sizeof(float));
        std::memcpy((*m_meshNormals)[0].ptr(), m_mesh.normals.data(), nv * 3 * sizeof(float));
    }
    m_meshIndices->resize(m_mesh.indices.size());
    if (!m_mesh.indices.empty())
        std::memcpy(&(*m_meshIndices)[0], m_mesh.indices.data(), m_mesh.indices.size() * sizeof(std::uint32_t));
    m_meshVerts->dirty();
    m_meshNormals->dirty();
    m_meshIndices->dirty();
    m_meshGeom->dirtyBound();
}

void FluidNode::updatePoints() {
    const Particles& p = m_sim.particles();
    const std::size_t n = p.size();
    m_pointVerts->resize(n);
    for (std::size_t i = 0; i < n; ++i) (*m_pointVerts)[i].set(p.x[i], p.y[i], p.z[i]);
    m_pointPrims->setCount(GLsizei(n));
    m_pointVerts->dirty();
    m_pointPrims->dirty();
    m_pointGeom->dirtyBound();
}

}  // namespace gisfluid::viewer
