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

void SourceMarkers::setGauges(const std::vector<std::array<float, 2>>& xz) {
    if (!m_gaugeGeom) {
        m_gaugeGeom = new osg::Geometry;
        m_gaugeGeom->setName("gauge flags");
        m_gaugeGeom->setUseDisplayList(false);
        m_gaugeGeom->setUseVertexBufferObjects(true);
        osg::ref_ptr<osg::Vec4Array> colour = new osg::Vec4Array(1);
        (*colour)[0].set(1.f, 0.82f, 0.08f, 1.f);
        m_gaugeGeom->setColorArray(colour.get(), osg::Array::BIND_OVERALL);
        m_gaugeGeom->setVertexArray(new osg::Vec3Array);
        m_gaugeGeom->addPrimitiveSet(new osg::DrawArrays(GL_LINES, 0, 0));
        addDrawable(m_gaugeGeom.get());
    }
    auto* v = static_cast<osg::Vec3Array*>(m_gaugeGeom->getVertexArray());
    v->clear();
    const Heightfield* t = m_sim.terrain();
    const float h = 0.5f * m_height, w = 0.3f * h;
    for (const auto& p : xz) {
        float g = 0.f;
        if (!t || !t->sample(p[0], p[1], g)) continue;
        // the pole, and a pennant of two strokes from its top to a point east of it
        v->push_back(osg::Vec3(p[0], g, p[1]));
        v->push_back(osg::Vec3(p[0], g + h, p[1]));
        v->push_back(osg::Vec3(p[0], g + h, p[1]));
        v->push_back(osg::Vec3(p[0] + w, g + h - 0.2f * h, p[1]));
        v->push_back(osg::Vec3(p[0] + w, g + h - 0.2f * h, p[1]));
        v->push_back(osg::Vec3(p[0], g + h - 0.4f * h, p[1]));
    }
    static_cast<osg::DrawArrays*>(m_gaugeGeom->getPrimitiveSet(0))->setCount(GLsizei(v->size()));
    v->dirty();
    m_gaugeGeom->dirtyBound();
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
