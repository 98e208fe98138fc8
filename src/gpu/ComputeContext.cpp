#include "gisfluid/gpu/ComputeContext.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/osmesa.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace gisfluid::gpu {
namespace {

std::string glString(const GlApi& gl, GLenum e) {
    const GLubyte* s = gl.GetString(e);
    return s ? reinterpret_cast<const char*>(s) : "";
}

bool softwareRenderer(const std::string& r) {
    return r.find("llvmpipe") != std::string::npos || r.find("softpipe") != std::string::npos ||
           r.find("swrast") != std::string::npos;
}

std::string eglCode() {
    char code[16];
    std::snprintf(code, sizeof(code), "0x%04x", unsigned(eglGetError()));
    return code;
}

}  // namespace

ComputeContext::ComputeContext(Kind kind) {
    if (kind == Kind::Auto) {
        const char* env = std::getenv("GISFLUID_GPU_CONTEXT");
        const std::string v = env ? env : "";
        if (v == "egl") kind = Kind::Egl;
        else if (v == "osmesa") kind = Kind::OsMesa;
        else if (!v.empty() && v != "auto")
            throw GpuError("GISFLUID_GPU_CONTEXT: '" + v + "' is not one of auto, egl, osmesa");
    }
    std::string why;
    if (kind == Kind::Egl) {
        if (!createEgl(false, why))
            throw GpuError("the gpu device needs an OpenGL 4.5 core context with compute shaders; EGL gave none (" +
                           why + ")");
    } else if (kind == Kind::Auto && createEgl(true, why)) {
        // a hardware renderer through EGL
    } else {
        createOsMesa();
    }
    finishSetup();
}

ComputeContext::ComputeContext(ShareOsMesa share) {
    if (!share.context) throw GpuError("ComputeContext: no OSMesa context to share objects with");
    createOsMesa(share.context);
    finishSetup();
}

void ComputeContext::createOsMesa(void* share) {
    // A core 4.5 context: compute shaders and SSBOs are core there; nothing to draw into but a
    // pixel (OSMesa needs a buffer to make a context current).
    const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0, OSMESA_STENCIL_BITS, 0,
                           OSMESA_ACCUM_BITS, 0, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION, 4, OSMESA_CONTEXT_MINOR_VERSION, 5, 0};
    m_ctx = OSMesaCreateContextAttribs(attribs, static_cast<OSMesaContext>(share));
    if (!m_ctx)
        throw GpuError(std::string("the gpu device needs an OpenGL 4.5 core context with compute shaders; OSMesa "
                                   "could not create one") +
                       (share ? " sharing objects with the viewer's context" : "") +
                       " (Mesa older than 20, or a GL without 4.5)");
    m_kind = Kind::OsMesa;
    makeCurrent();
    m_gl.load(reinterpret_cast<GlApi::GetProc>(&OSMesaGetProcAddress));
}

bool ComputeContext::createEgl(bool hardwareOnly, std::string& why) {
    auto queryDevices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    auto platformDisplay =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    EGLDeviceEXT devices[16];
    EGLint count = 0;
    if (!queryDevices || !platformDisplay || !queryDevices(16, devices, &count) || count == 0) {
        why = "no EGL device (EGL_EXT_device_enumeration)";
        return false;
    }
    const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5,
                              EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    why.clear();
    for (EGLint d = 0; d < count; ++d) {
        EGLDisplay dpy = platformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[d], nullptr);
        EGLint major = 0, minor = 0;
        if (dpy == EGL_NO_DISPLAY || !eglInitialize(dpy, &major, &minor)) {
            why += "device " + std::to_string(d) + ": no display " + eglCode() + "; ";
            continue;
        }
        EGLContext ctx = EGL_NO_CONTEXT;
        if (eglBindAPI(EGL_OPENGL_API))  // no config: surfaceless (EGL_KHR_no_config_context)
            ctx = eglCreateContext(dpy, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attribs);
        if (ctx == EGL_NO_CONTEXT || !eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) {
            why += "device " + std::to_string(d) + ": no 4.5 core context " + eglCode() + "; ";
            if (ctx != EGL_NO_CONTEXT) eglDestroyContext(dpy, ctx);
            eglTerminate(dpy);
            continue;
        }
        auto getString = reinterpret_cast<PFNGLGETSTRINGPROC>(eglGetProcAddress("glGetString"));
        const GLubyte* r = getString ? getString(GL_RENDERER) : nullptr;
        const std::string renderer = r ? reinterpret_cast<const char*>(r) : "";
        if (hardwareOnly && softwareRenderer(renderer)) {
            why += "device " + std::to_string(d) + ": " + renderer + " (software); ";
            eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
            eglDestroyContext(dpy, ctx);
            eglTerminate(dpy);
            continue;
        }
        m_kind = Kind::Egl;
        m_display = dpy;
        m_ctx = ctx;
        m_gl.load(reinterpret_cast<GlApi::GetProc>(&eglGetProcAddress));
        return true;
    }
    return false;
}

void ComputeContext::finishSetup() {
    m_renderer = glString(m_gl, GL_RENDERER);
    m_version = glString(m_gl, GL_VERSION);
    GLint major = 0, minor = 0;
    m_gl.GetIntegerv(GL_MAJOR_VERSION, &major);
    m_gl.GetIntegerv(GL_MINOR_VERSION, &minor);
    if (major * 10 + minor < 45)
        throw GpuError("the gpu device needs OpenGL 4.5; the context is " + m_version + " on " + m_renderer);
}

ComputeContext::~ComputeContext() {
    if (!m_ctx) return;
    if (m_kind == Kind::Egl) {
        eglMakeCurrent(m_display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        eglDestroyContext(m_display, m_ctx);
        eglTerminate(m_display);
    } else {
        OSMesaDestroyContext(static_cast<OSMesaContext>(m_ctx));
    }
}

void ComputeContext::makeCurrent() {
    if (m_kind == Kind::Egl) {
        if (!eglMakeCurrent(m_display, EGL_NO_SURFACE, EGL_NO_SURFACE, m_ctx))
            throw GpuError("EGL: cannot make the compute context current (" + eglCode() + ")");
        return;
    }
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
