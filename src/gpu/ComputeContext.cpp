#include "gisfluid/gpu/ComputeContext.h"

#include <GL/osmesa.h>

#include <cstdio>
#include <cstdlib>

namespace gisfluid::gpu {
namespace {

std::string glString(const GlApi& gl, GLenum e) {
    const GLubyte* s = gl.GetString(e);
    return s ? reinterpret_cast<const char*>(s) : "";
}

}  // namespace

ComputeContext::ComputeContext() {
    // A core 4.5 context: compute shaders and SSBOs are core there; nothing to draw into but a
    // pixel (OSMesa needs a buffer to make a context current).
    const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0, OSMESA_STENCIL_BITS, 0,
                           OSMESA_ACCUM_BITS, 0, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION, 4, OSMESA_CONTEXT_MINOR_VERSION, 5, 0};
    m_ctx = OSMesaCreateContextAttribs(attribs, nullptr);
    if (!m_ctx)
        throw GpuError("the gpu device needs an OpenGL 4.5 core context with compute shaders; OSMesa "
                       "could not create one (Mesa older than 20, or a GL without 4.5)");
    makeCurrent();
    m_gl.load(reinterpret_cast<GlApi::GetProc>(&OSMesaGetProcAddress));
    m_renderer = glString(m_gl, GL_RENDERER);
    m_version = glString(m_gl, GL_VERSION);
    GLint major = 0, minor = 0;
    m_gl.GetIntegerv(GL_MAJOR_VERSION, &major);
    m_gl.GetIntegerv(GL_MINOR_VERSION, &minor);
    if (major * 10 + minor < 45)
        throw GpuError("the gpu device needs OpenGL 4.5; the context is " + m_version + " on " + m_renderer);
}

ComputeContext::~ComputeContext() {
    if (m_ctx) OSMesaDestroyContext(static_cast<OSMesaContext>(m_ctx));
}

void ComputeContext::makeCurrent() {
    if (!OSMesaMakeCurrent(static_cast<OSMesaContext>(m_ctx), m_pixel, GL_UNSIGNED_BYTE, 1, 1))
        throw GpuError("OSMesa: cannot make the compute context current");
}

void ComputeContext::check(const char* what) const {
    const GLenum e = m_gl.GetError();
    if (e != GL_NO_ERROR) {
        char code[16];
        std::snprintf(code, sizeof(code), "0x%04x", unsigned(e));
        throw GpuError(std::string("OpenGL error ") + code + " after " + what + " on " + m_renderer);
    }
}

}  // namespace gisfluid::gpu
