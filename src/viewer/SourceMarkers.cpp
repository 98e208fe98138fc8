#include "gisfluid/viewer/SourceMarkers.h"

#include <osg/LineWidth>
#include <osg/StateSet>
#include <algorithm>
#include <cmath>

#include "gisfluid/viewer/SceneFrame.h"

namespace gisfluid::viewer {

SourceMarkers::SourceMarkers(const Simulation& sim) : m_sim(sim) {
    setName("source markers");
    setNodeMask(kMarkerMask);
    setDataVariance(osg::Object::DYNAMIC);
    if (const Heightfield* t = sim.terrain())
        m_height = std::max(0.25f * (t->maxHeight() - t->minHeight()),
                            0.01f * std::max(t->extentX(), t->extentZ()));
    m_height = std::max(m_height, 20.f * sim.particleRadius());
    m_geom = new osg::Geometry;
    m_geom->setDataVariance(osg::Object::DYNAMIC);
    m_geom->setUseDisplayList(false);
    m_geom->setUseVertexBufferObjects(true);
    m_verts = new osg::Vec3Array;
    osg::ref_ptr<osg::Vec4Array> colour = new osg::Vec4Array(1);
    (*colour)[0].set(0.95f, 0.15f, 0.10f, 1.f);
    m_prims = new osg::DrawArrays(GL_LINES, 0, 0);
    m_geom->setVertexArray(m_verts.get());
    m_geom->setColorArray(colour.get(), osg::Array::BIND_OVERALL);
    m_geom->addPrimitiveSet(m_prims.get());
    addDrawable(m_geom.get());
    osg::StateSet* ss = getOrCreateStateSet();
    ss->setMode(GL_LIGHTING, osg::StateAttribute::OFF | osg::StateAttribute::PROTECTED);
    ss->setAttributeAndModes(new osg::LineWidth(3.f), osg::StateAttribute::ON);
    update(sim.sources());
}

void SourceMarkers::update(const std::vector<Emitter>& sources) {
    std::vector<float> xz;
    xz.reserve(2 * sources.size());
    for (const Emitter& e : sources) {
        xz.push_back(e.x);
        xz.push_back(e.z);
    }
    if (m_built && xz == m_shownXz) return;
    m_built = true;
    m_shownXz = std::move(xz);
    m_verts->resize(2 * sources.size());
    const Heightfield* t = m_sim.terrain();
    for (std::size_t i = 0; i < sources.size(); ++i) {
        const Emitter& e = sources[i];
        float g = 0.f;
        if (!t || !t->sample(e.x, e.z, g)) g = 0.f;
        const float top = std::isfinite(e.elevation) ? std::max(e.elevation, g) : g;
        (*m_verts)[2 * i].set(e.x, g, e.z);
        (*m_verts)[2 * i + 1].set(e.x, top + m_height, e.z);
    }
    m_prims->setCount(GLsizei(m_verts->size()));
    m_verts->dirty();
    m_prims->dirty();
    m_geom->dirtyBound();
}

}  // namespace gisfluid::viewer
