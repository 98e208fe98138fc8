#include "gisfluid/viewer/OffscreenContext.h"

#include <GL/osmesa.h>
#include <stdexcept>

namespace gisfluid::viewer {

OffscreenContext::OffscreenContext(int width, int height)
    : m_width(width), m_height(height), m_buffer(std::size_t(width) * std::size_t(height) * 4, 0) {
    const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_STENCIL_BITS, 8,
                           OSMESA_ACCUM_BITS, 0, OSMESA_PROFILE, OSMESA_COMPAT_PROFILE, 0};
    m_ctx = OSMesaCreateContextAttribs(attribs, nullptr);
    if (!m_ctx) throw std::runtime_error("OSMesa: cannot create an off-screen GL context");
    makeCurrent();
}

OffscreenContext::~OffscreenContext() {
    if (m_ctx) OSMesaDestroyContext(m_ctx);
}

void OffscreenContext::makeCurrent() {
    if (!OSMesaMakeCurrent(m_ctx, m_buffer.data(), GL_UNSIGNED_BYTE, m_width, m_height))
        throw std::runtime_error("OSMesa: cannot bind the off-screen buffer (" + std::to_string(m_width) + " x " +
                                 std::to_string(m_height) + ")");
}

void OffscreenContext::finish() { glFinish(); }

std::string OffscreenContext::renderer() const {
    const GLubyte* r = glGetString(GL_RENDERER);
    return r ? reinterpret_cast<const char*>(r) : "unknown";
}

}  // namespace gisfluid::viewer
