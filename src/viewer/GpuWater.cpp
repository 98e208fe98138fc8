#include "gisfluid/viewer/GpuWater.h"

#include <osg/GLExtensions>
#include <osg/PointSprite>
#include <osg/State>

#include "gisfluid/viewer/SceneFrame.h"
#include "gisfluid/viewer/Shaders.h"

namespace gisfluid::viewer {
namespace {

/// OSG's vertex arrays off and its array buffer unbound, through its own state, so that its
/// cache of what is bound stays true: the next OSG drawable binds what it needs again.
const osg::GLExtensions* takeVertexArrays(osg::State& state) {
    state.disableAllVertexArrays();
    state.unbindVertexBufferObject();
    return state.get<osg::GLExtensions>();
}

void attribute(const osg::GLExtensions* ext, unsigned index, unsigned buffer, int size, int stride, std::size_t offset) {
    ext->glBindBuffer(GL_ARRAY_BUFFER_ARB, buffer);
    ext->glEnableVertexAttribArray(index);
    ext->glVertexAttribPointer(index, size, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(offset));
}

/// What takeVertexArrays found: no array enabled, no array buffer bound.
void giveBack(const osg::GLExtensions* ext, std::initializer_list<unsigned> indices) {
    for (unsigned i : indices) ext->glDisableVertexAttribArray(i);
    ext->glBindBuffer(GL_ARRAY_BUFFER_ARB, 0);
}

}  // namespace

GpuBufferDrawable::GpuBufferDrawable() {
    setSupportsDisplayList(false);
    setUseDisplayList(false);
    setDataVariance(osg::Object::DYNAMIC);
}

void GpuParticleDrawable::drawImplementation(osg::RenderInfo& ri) const {
    if (m_count == 0 || !m_x || !m_y || !m_z) return;
    const osg::GLExtensions* ext = takeVertexArrays(*ri.getState());
    attribute(ext, kAttribX, m_x, 1, 0, 0);
    attribute(ext, kAttribY, m_y, 1, 0, 0);
    attribute(ext, kAttribZ, m_z, 1, 0, 0);
    glDrawArrays(GL_POINTS, 0, GLsizei(m_count));
    giveBack(ext, {kAttribX, kAttribY, kAttribZ});
}

void GpuSurfaceDrawable::drawImplementation(osg::RenderInfo& ri) const {
    if (m_count == 0 || !m_vbo) return;
    const osg::GLExtensions* ext = takeVertexArrays(*ri.getState());
    attribute(ext, kAttribPosition, m_vbo, 3, kStride, 0);
    attribute(ext, kAttribNormal, m_vbo, 3, kStride, 3 * sizeof(float));
    attribute(ext, kAttribValue, m_vbo, 1, kStride, m_valueFloat * sizeof(float));
    glDrawArrays(GL_TRIANGLES, 0, GLsizei(m_count));
    giveBack(ext, {kAttribPosition, kAttribNormal, kAttribValue});
}

GpuFluidNode::GpuFluidNode(float particleRadius, SurfaceMode mode, WaterColour colour)
    : m_mode(mode == SurfaceMode::Mesh ? mode : SurfaceMode::Particles), m_radius(particleRadius), m_colour(colour),
      m_depthTop(depthRampMax(particleRadius)) {
    setName("fluid (gpu buffers)");
    setNodeMask(kFluidMask);
    setDataVariance(osg::Object::DYNAMIC);
    m_viewportHeight = new osg::Uniform("u_viewportHeight", 720.f);
    if (m_mode == SurfaceMode::Particles) {
        // FluidNode::buildPointGeometry's look: the same sprite shader, the same size rule
        m_points = new GpuParticleDrawable;
        m_points->setName("water particles (gpu)");
        osg::ref_ptr<osg::Program> program = loadProgram("gpu_particles", "particles");
        program->addBindAttribLocation("a_x", GpuParticleDrawable::kAttribX);
        program->addBindAttribLocation("a_y", GpuParticleDrawable::kAttribY);
        program->addBindAttribLocation("a_z", GpuParticleDrawable::kAttribZ);
        osg::StateSet* ss = m_points->getOrCreateStateSet();
        ss->setAttributeAndModes(program.get(), osg::StateAttribute::ON);
        ss->setTextureAttributeAndModes(0, new osg::PointSprite, osg::StateAttribute::ON);
        ss->setMode(GL_VERTEX_PROGRAM_POINT_SIZE, osg::StateAttribute::ON);
        ss->addUniform(new osg::Uniform("u_radius", particleRadius));
        ss->addUniform(m_viewportHeight.get());
        addDrawable(m_points.get());
    } else {
        // FluidNode::buildMeshGeometry's shading (water.frag) and its depth or speed ramp
        m_surface = new GpuSurfaceDrawable;
        m_surface->setValue(m_colour);
        m_surface->setName("water surface (gpu)");
        osg::ref_ptr<osg::Program> program = loadProgram("gpu_water", "water");
        program->addBindAttribLocation("a_position", GpuSurfaceDrawable::kAttribPosition);
        program->addBindAttribLocation("a_normal", GpuSurfaceDrawable::kAttribNormal);
        program->addBindAttribLocation("a_value", GpuSurfaceDrawable::kAttribValue);
        osg::StateSet* ss = m_surface->getOrCreateStateSet();
        ss->setAttributeAndModes(program.get(), osg::StateAttribute::ON);
        m_valueMax = new osg::Uniform("u_valueMax", waterRampTop(m_colour, particleRadius, m_depthTop));
        ss->addUniform(m_valueMax.get());
        ss->setMode(GL_CULL_FACE, osg::StateAttribute::OFF);
        addDrawable(m_surface.get());
    }
}

WaterColour GpuFluidNode::toggleWaterColour() {
    m_colour = m_colour == WaterColour::Depth ? WaterColour::Speed : WaterColour::Depth;
    if (m_surface) {
        m_surface->setValue(m_colour);
        m_valueMax->set(waterRampTop(m_colour, m_radius, m_depthTop));
    }
    return m_colour;
}

void GpuFluidNode::setDepthRampMax(float top) {
    m_depthTop = top;
    if (m_valueMax && m_colour == WaterColour::Depth) m_valueMax->set(m_depthTop);
}

void GpuFluidNode::setBuffers(const GpuWaterBuffers& b, const osg::BoundingBox& box) {
    if (m_points) {
        m_points->set(b.x, b.y, b.z, b.count);
        m_points->setBox(box);
    }
    if (m_surface) {
        m_surface->set(b.surface, b.surfaceVertices);
        m_surface->setBox(box);
        m_triangles = b.surfaceVertices / 3;
        m_deepest = b.surfaceVertices > 0 ? b.surfaceDeepest : 0.f;
    }
    dirtyBound();
}

}  // namespace gisfluid::viewer
