#include "gisfluid/viewer/TerrainNode.h"

#include <osg/KdTree>
#include <osg/StateSet>
#include <algorithm>
#include <cmath>

#include "gisfluid/core/TerrainContact.h"
#include "gisfluid/viewer/SceneFrame.h"
#include "gisfluid/viewer/Shaders.h"

namespace gisfluid::viewer {

TerrainNode::TerrainNode(const Heightfield& t, float fallbackManningN) {
    setName("terrain");
    setNodeMask(kTerrainMask);
    const int cols = t.cols(), rows = t.rows();
    const float dx = t.dx(), dz = t.dz();

    osg::ref_ptr<osg::Vec3Array> verts = new osg::Vec3Array(std::size_t(cols) * rows);
    osg::ref_ptr<osg::Vec3Array> normals = new osg::Vec3Array(std::size_t(cols) * rows);
    // the bed's Manning's n at each node (texture unit 0's s: GLSL 1.20 has no named attributes
    // without a program binding, and the fixed texcoord array is per vertex already)
    osg::ref_ptr<osg::FloatArray> manning = new osg::FloatArray(std::size_t(cols) * rows);
    auto h = [&](int c, int r) { return t.node(c, r); };
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) {
            const std::size_t i = std::size_t(r) * cols + c;
            const float y = t.nodeValid(c, r) ? h(c, r) : t.minHeight();
            (*verts)[i].set(float(c) * dx, y, float(r) * dz);
            const float ks = t.bedRoughnessAt(float(c) * dx, float(r) * dz, -1.f);
            (*manning)[i] = ks >= 0.f ? float(stricklerManningN(ks)) : fallbackManningN;
            // Central differences over valid neighbours (one-sided at edges and holes).
            int c0 = c, c1 = c, r0 = r, r1 = r;
            if (c > 0 && t.nodeValid(c - 1, r)) c0 = c - 1;
            if (c + 1 < cols && t.nodeValid(c + 1, r)) c1 = c + 1;
            if (r > 0 && t.nodeValid(c, r - 1)) r0 = r - 1;
            if (r + 1 < rows && t.nodeValid(c, r + 1)) r1 = r + 1;
            float dhdx = 0.f, dhdz = 0.f;
            if (t.nodeValid(c, r)) {
                if (c1 != c0) dhdx = (h(c1, r) - h(c0, r)) / (float(c1 - c0) * dx);
                if (r1 != r0) dhdz = (h(c, r1) - h(c, r0)) / (float(r1 - r0) * dz);
            }
            osg::Vec3 n(-dhdx, 1.f, -dhdz);
            n.normalize();
            (*normals)[i] = n;
        }

    // Triangles by eq. (4.1)'s split; counter-clockwise seen from above (+y), normals up.
    osg::ref_ptr<osg::DrawElementsUInt> tris = new osg::DrawElementsUInt(GL_TRIANGLES);
    tris->reserve(std::size_t(cols - 1) * (rows - 1) * 6);
    for (int n = 0; n + 1 < rows; ++n)
        for (int m = 0; m + 1 < cols; ++m) {
            const unsigned i00 = unsigned(n * cols + m), i10 = i00 + 1, i01 = i00 + unsigned(cols),
                           i11 = i01 + 1;
            const bool v00 = t.nodeValid(m, n), v10 = t.nodeValid(m + 1, n), v01 = t.nodeValid(m, n + 1),
                       v11 = t.nodeValid(m + 1, n + 1);
            if (v00 && v01 && v11) {  // triangle 1: (m,n), (m,n+1), (m+1,n+1)
                tris->push_back(i00);
                tris->push_back(i01);
                tris->push_back(i11);
            }
            if (v00 && v10 && v11) {  // triangle 2: (m,n), (m+1,n), (m+1,n+1)
                tris->push_back(i00);
                tris->push_back(i11);
                tris->push_back(i10);
            }
        }
    m_triangles = tris->size() / 3;

    m_geometry = new osg::Geometry;
    m_geometry->setName("terrain mesh");
    m_geometry->setUseDisplayList(false);
    m_geometry->setUseVertexBufferObjects(true);
    m_geometry->setVertexArray(verts.get());
    m_geometry->setNormalArray(normals.get(), osg::Array::BIND_PER_VERTEX);
    m_geometry->setTexCoordArray(0, manning.get(), osg::Array::BIND_PER_VERTEX);
    m_geometry->addPrimitiveSet(tris.get());
    addDrawable(m_geometry.get());

    // Picking and the cursor read-out intersect this mesh: a k-d tree keeps that fast.
    osg::ref_ptr<osg::KdTreeBuilder> kd = new osg::KdTreeBuilder;
    accept(*kd);

    osg::StateSet* ss = getOrCreateStateSet();
    ss->setAttributeAndModes(loadProgram("terrain").get(), osg::StateAttribute::ON);
    ss->addUniform(new osg::Uniform("u_minHeight", t.minHeight()));
    ss->addUniform(new osg::Uniform("u_maxHeight", std::max(t.maxHeight(), t.minHeight() + 1e-3f)));
    m_verticalScale = new osg::Uniform("u_verticalScale", 1.0f);
    ss->addUniform(m_verticalScale.get());
    m_showRoughness = new osg::Uniform("u_showRoughness", 0.0f);
    ss->addUniform(m_showRoughness.get());
    m_seaLevel = new osg::Uniform("u_seaLevel", -3.0e38f);  // no sea
    ss->addUniform(m_seaLevel.get());
    ss->setMode(GL_CULL_FACE, osg::StateAttribute::OFF);
}

void TerrainNode::setVerticalScale(float s) { m_verticalScale->set(s); }

void TerrainNode::setSeaLevel(double level) {
    m_seaLevel->set(std::isnan(level) ? -3.0e38f : float(level));
}

void TerrainNode::setRoughnessShown(bool shown) {
    m_roughnessShown = shown;
    m_showRoughness->set(shown ? 1.0f : 0.0f);
}

}  // namespace gisfluid::viewer
