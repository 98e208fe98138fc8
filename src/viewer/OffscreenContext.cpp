#include "gisfluid/viewer/OffscreenContext.h"
#include "gisfluid/gpu/EglDevice.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/osmesa.h>
#include <GL/glext.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace gisfluid::viewer {
namespace {

// GL 1.x calls, which glext.h has no pointer types for
using GetStringFn = const GLubyte*(APIENTRYP)(GLenum);
using FinishFn = void(APIENTRYP)();
using ReadPixelsFn = void(APIENTRYP)(GLint, GLint, GLsizei, GLsizei, GLenum, GLenum, void*);
using ReadBufferFn = void(APIENTRYP)(GLenum);
using PixelStoreiFn = void(APIENTRYP)(GLenum, GLint);

template <class F>
F eglProc(const char* name) {
    return reinterpret_cast<F>(eglGetProcAddress(name));
}

}  // namespace

struct OffscreenContext::EglGl {
    GetStringFn GetString = eglProc<GetStringFn>("glGetString");
    FinishFn Finish = eglProc<FinishFn>("glFinish");
    PFNGLGENFRAMEBUFFERSPROC GenFramebuffers = eglProc<PFNGLGENFRAMEBUFFERSPROC>("glGenFramebuffers");
    PFNGLDELETEFRAMEBUFFERSPROC DeleteFramebuffers = eglProc<PFNGLDELETEFRAMEBUFFERSPROC>("glDeleteFramebuffers");
    PFNGLBINDFRAMEBUFFERPROC BindFramebuffer = eglProc<PFNGLBINDFRAMEBUFFERPROC>("glBindFramebuffer");
    PFNGLFRAMEBUFFERRENDERBUFFERPROC FramebufferRenderbuffer =
        eglProc<PFNGLFRAMEBUFFERRENDERBUFFERPROC>("glFramebufferRenderbuffer");
    PFNGLCHECKFRAMEBUFFERSTATUSPROC CheckFramebufferStatus =
        eglProc<PFNGLCHECKFRAMEBUFFERSTATUSPROC>("glCheckFramebufferStatus");
    PFNGLGENRENDERBUFFERSPROC GenRenderbuffers = eglProc<PFNGLGENRENDERBUFFERSPROC>("glGenRenderbuffers");
    PFNGLDELETERENDERBUFFERSPROC DeleteRenderbuffers = eglProc<PFNGLDELETERENDERBUFFERSPROC>("glDeleteRenderbuffers");
    PFNGLBINDRENDERBUFFERPROC BindRenderbuffer = eglProc<PFNGLBINDRENDERBUFFERPROC>("glBindRenderbuffer");
    PFNGLRENDERBUFFERSTORAGEPROC RenderbufferStorage = eglProc<PFNGLRENDERBUFFERSTORAGEPROC>("glRenderbufferStorage");
    ReadPixelsFn ReadPixels = eglProc<ReadPixelsFn>("glReadPixels");
    ReadBufferFn ReadBuffer = eglProc<ReadBufferFn>("glReadBuffer");
    PixelStoreiFn PixelStorei = eglProc<PixelStoreiFn>("glPixelStorei");
    PFNGLBINDBUFFERPROC BindBuffer = eglProc<PFNGLBINDBUFFERPROC>("glBindBuffer");
    bool complete() const {
        return GetString && Finish && GenFramebuffers && DeleteFramebuffers && BindFramebuffer &&
               FramebufferRenderbuffer && CheckFramebufferStatus && GenRenderbuffers && DeleteRenderbuffers &&
               BindRenderbuffer && RenderbufferStorage && ReadPixels && ReadBuffer && PixelStorei && BindBuffer;
    }
};

namespace {

/// eglGetProcAddress as a GlProcAddress.
void* eglProcAddress(const char* name) { return reinterpret_cast<void*>(eglGetProcAddress(name)); }

}  // namespace

OffscreenContext::OffscreenContext(int width, int height, Kind kind, bool hardwareOnly)
    : m_width(width), m_height(height), m_kind(kind), m_buffer(std::size_t(width) * std::size_t(height) * 4, 0) {
    try {
        if (kind == Kind::Egl) createEgl(hardwareOnly);
        else createOsMesa();
    } catch (...) {
        release();  // a context made before the failure (the caller may fall back to another)
        throw;
    }
}

void OffscreenContext::createOsMesa() {
    const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_STENCIL_BITS, 8,
                           OSMESA_ACCUM_BITS, 0, OSMESA_PROFILE, OSMESA_COMPAT_PROFILE, 0};
    m_ctx = OSMesaCreateContextAttribs(attribs, nullptr);
    if (!m_ctx) throw std::runtime_error("OSMesa: cannot create an off-screen GL context");
    makeCurrent();
    m_renderer = linkedGlRenderer();
    if (m_renderer.empty()) m_renderer = "unknown";
}

void OffscreenContext::createEgl(bool hardwareOnly) {
    // no version asked: the highest compatibility profile the driver has (4.5 on llvmpipe)
    const EGLint attribs[] = {EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_COMPATIBILITY_PROFILE_BIT, EGL_NONE};
    gpu::EglDeviceContext c;
    std::string why;
    if (!gpu::openEglDeviceContext(attribs, "compatibility-profile context", hardwareOnly, c, why))
        throw std::runtime_error(std::string("EGL: no ") + (hardwareOnly ? "hardware " : "") +
                                 "device gave an off-screen compatibility-profile GL context (" + why + ")");
    m_display = c.display;
    m_ctx = c.context;
    m_config = c.config;
    m_surface = c.surface;
    m_renderer = c.renderer;
    m_gl = new EglGl;
    if (!m_gl->complete()) throw std::runtime_error("EGL: " + m_renderer + " lacks the framebuffer object calls (GL 3.0)");
    // OSG's calls go through the linked entry points: they must reach this context (Mesa's EGL
    // sets libglapi's table itself; another vendor's does not, GlDispatch.h)
    if (m_forward.install(eglProcAddress, "eglGetProcAddress", glForwardingForced()) ==
        GlForwarding::Outcome::Impossible)
        throw std::runtime_error("EGL: OSG's GL calls do not reach the context on " + m_renderer + ": " +
                                 m_forward.reason());
    m_gl->GenFramebuffers(1, &m_fbo);
    m_gl->BindFramebuffer(GL_FRAMEBUFFER, m_fbo);
    m_gl->GenRenderbuffers(1, &m_colour);
    m_gl->BindRenderbuffer(GL_RENDERBUFFER, m_colour);
    m_gl->RenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, m_width, m_height);
    m_gl->FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, m_colour);
    m_gl->GenRenderbuffers(1, &m_depth);
    m_gl->BindRenderbuffer(GL_RENDERBUFFER, m_depth);
    m_gl->RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH24_STENCIL8, m_width, m_height);
    m_gl->FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, m_depth);
    m_gl->BindRenderbuffer(GL_RENDERBUFFER, 0);
    const GLenum status = m_gl->CheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE) {
        char code[16];
        std::snprintf(code, sizeof(code), "0x%04x", unsigned(status));
        throw std::runtime_error("EGL: the off-screen framebuffer (" + std::to_string(m_width) + " x " +
                                 std::to_string(m_height) + ") is incomplete on " + m_renderer + " (" + code + ")");
    }
}

OffscreenContext::~OffscreenContext() { release(); }

void OffscreenContext::release() {
    if (!m_ctx) {
        delete m_gl;
        m_gl = nullptr;
        return;
    }
    if (m_kind == Kind::OsMesa) {
        OSMesaDestroyContext(static_cast<OSMesaContext>(m_ctx));
        m_ctx = nullptr;
        return;
    }
    if (eglMakeCurrent(m_display, m_surface, m_surface, m_ctx) && m_gl) {
        if (m_fbo) m_gl->DeleteFramebuffers(1, &m_fbo);
        if (m_colour) m_gl->DeleteRenderbuffers(1, &m_colour);
        if (m_depth) m_gl->DeleteRenderbuffers(1, &m_depth);
    }
    eglMakeCurrent(m_display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    m_forward.release();
    eglDestroyContext(m_display, m_ctx);
    if (m_surface) eglDestroySurface(m_display, m_surface);
    eglTerminate(m_display);
    m_ctx = m_display = m_config = m_surface = nullptr;
    m_fbo = m_colour = m_depth = 0;
    delete m_gl;
    m_gl = nullptr;
}

void OffscreenContext::makeCurrent() {
    if (m_kind == Kind::OsMesa) {
        if (!OSMesaMakeCurrent(static_cast<OSMesaContext>(m_ctx), m_buffer.data(), GL_UNSIGNED_BYTE, m_width, m_height))
            throw std::runtime_error("OSMesa: cannot bind the off-screen buffer (" + std::to_string(m_width) + " x " +
                                     std::to_string(m_height) + ")");
        return;
    }
    if (!eglMakeCurrent(m_display, m_surface, m_surface, m_ctx))
        throw std::runtime_error("EGL: cannot make the off-screen context current (" + gpu::eglErrorCode() + ")");
    m_forward.apply();  // per thread; a Mesa context made current here may have set its own
    if (m_fbo) m_gl->BindFramebuffer(GL_FRAMEBUFFER, m_fbo);
}

void OffscreenContext::finish() {
    if (m_kind == Kind::OsMesa) {
        glFinish();
        return;
    }
    // the frame's colour, bottom row first as OSMesa keeps it; no pack buffer, tight rows
    m_gl->BindFramebuffer(GL_FRAMEBUFFER, m_fbo);
    m_gl->BindBuffer(GL_PIXEL_PACK_BUFFER, 0);
    m_gl->ReadBuffer(GL_COLOR_ATTACHMENT0);
    m_gl->PixelStorei(GL_PACK_ALIGNMENT, 1);
    m_gl->PixelStorei(GL_PACK_ROW_LENGTH, 0);
    m_gl->PixelStorei(GL_PACK_SKIP_ROWS, 0);
    m_gl->PixelStorei(GL_PACK_SKIP_PIXELS, 0);
    m_gl->ReadPixels(0, 0, m_width, m_height, GL_RGBA, GL_UNSIGNED_BYTE, m_buffer.data());
    m_gl->Finish();
}

}  // namespace gisfluid::viewer
