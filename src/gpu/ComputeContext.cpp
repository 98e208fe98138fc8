#include "gisfluid/gpu/ComputeContext.h"
#include "gisfluid/gpu/EglDevice.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#ifndef GISFLUID_GPU_EGL_ONLY
#include <GL/osmesa.h>
// after GL/osmesa.h (it includes GL/gl.h, which GL/glx.h needs first)
#include <GL/glx.h>
#include <GL/glxext.h>
#include <X11/Xlib.h>
#endif

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace gisfluid::gpu {
namespace {

std::string glString(const GlApi& gl, GLenum e) {
    const GLubyte* s = gl.GetString(e);
    return s ? reinterpret_cast<const char*>(s) : "";
}

#ifndef GISFLUID_GPU_EGL_ONLY
/// X errors while the GLX context is made (a BadMatch, a GLXBadFBConfig) are caught here
/// instead of Xlib's default handler, which ends the process.
int g_xError = 0;
int recordXError(Display*, XErrorEvent* e) {
    g_xError = e->error_code;
    return 0;
}
#endif

}  // namespace

ComputeContext::Kind ComputeContext::requestedKind() {
    const char* env = std::getenv("GISFLUID_GPU_CONTEXT");
    const std::string v = env ? env : "";
    if (v == "egl") return Kind::Egl;
    if (v == "osmesa") return Kind::OsMesa;
    if (!v.empty() && v != "auto") throw GpuError("GISFLUID_GPU_CONTEXT: '" + v + "' is not one of auto, egl, osmesa");
    return Kind::Auto;
}

ComputeContext::ComputeContext(ShareEgl share) {
    if (!share.display || !share.context) throw GpuError("ComputeContext: no EGL context to share objects with");
    const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5,
                              EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    EGLDisplay dpy = static_cast<EGLDisplay>(share.display);
    // the drawing context's config (none where it is config-less: EGL_KHR_no_config_context)
    EGLConfig config = share.config ? static_cast<EGLConfig>(share.config) : EGL_NO_CONFIG_KHR;
    EGLContext ctx = EGL_NO_CONTEXT;
    if (eglBindAPI(EGL_OPENGL_API))
        ctx = eglCreateContext(dpy, config, static_cast<EGLContext>(share.context), attribs);
    if (ctx == EGL_NO_CONTEXT)
        throw GpuError("the gpu device needs an OpenGL 4.5 core context sharing the off-screen drawing context's "
                       "objects; EGL could not create one (" + eglErrorCode() + ")");
    EGLSurface surface = EGL_NO_SURFACE;
    if (!makeEglContextCurrent(dpy, share.config ? config : nullptr, ctx, surface)) {
        const std::string code = eglErrorCode();
        eglDestroyContext(dpy, ctx);
        throw GpuError("EGL: cannot make the compute context sharing the drawing context's objects current (" + code +
                       ")");
    }
    m_kind = Kind::Egl;
    m_display = dpy;
    m_ctx = ctx;
    m_eglSurface = surface;
    m_ownsDisplay = false;
    m_gl.load(reinterpret_cast<GlApi::GetProc>(&eglGetProcAddress));
    finishSetup();
}

ComputeContext::ComputeContext(Kind kind) {
    if (kind == Kind::Glx)
        throw GpuError("ComputeContext: a glx context shares a window's objects: it is made with ShareGlx");
    if (kind == Kind::Auto) kind = requestedKind();
    std::string why;
#ifdef GISFLUID_GPU_EGL_ONLY
    // The device benchmark's build (GISFLUID_DEVICE_BENCH): no OSMesa, no GLX, so it carries no
    // Mesa and no X11 to a GPU machine; a hardware EGL device first, else any (llvmpipe here).
    if (kind == Kind::OsMesa)
        throw GpuError("GISFLUID_GPU_CONTEXT=osmesa: this build of the gpu device has EGL only (GISFLUID_DEVICE_BENCH)");
    std::string whyAny;
    if (!createEgl(true, why) && !createEgl(false, whyAny))
        throw GpuError("the gpu device needs an OpenGL 4.5 core context with compute shaders; EGL gave none (" +
                       whyAny + ")");
    finishSetup();
}

ComputeContext::ComputeContext(ShareOsMesa) {
    throw GpuError("ComputeContext: this build of the gpu device has EGL only (no OSMesa context to share)");
}

ComputeContext::ComputeContext(ShareGlx) {
    throw GpuError("ComputeContext: this build of the gpu device has EGL only (no GLX context to share)");
}
#else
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

ComputeContext::ComputeContext(ShareGlx share) {
    if (!share.display || !share.context) throw GpuError("ComputeContext: no GLX window context to share objects with");
    createGlx(share);
    finishSetup();
}

void ComputeContext::createGlx(const ShareGlx& share) {
    Display* dpy = static_cast<Display*>(share.display);
    GLXContext shareCtx = static_cast<GLXContext>(share.context);
    // what is current now (the window's context, or none) is current again at releaseCurrent()
    m_prevContext = glXGetCurrentContext();
    m_prevDisplay = m_prevContext ? glXGetCurrentDisplay() : nullptr;
    m_prevDraw = m_prevContext ? glXGetCurrentDrawable() : 0;
    m_prevRead = m_prevContext ? glXGetCurrentReadDrawable() : 0;
    // The window's own GLXFBConfig: contexts on one share list need compatible configs.
    int fbId = 0, screen = 0;
    if (glXQueryContext(dpy, shareCtx, GLX_FBCONFIG_ID, &fbId) != Success ||
        glXQueryContext(dpy, shareCtx, GLX_SCREEN, &screen) != Success)
        throw GpuError("GLX: cannot query the window's context (GLX 1.3 glXQueryContext)");
    const int pick[] = {GLX_FBCONFIG_ID, fbId, None};
    int found = 0;
    GLXFBConfig* configs = glXChooseFBConfig(dpy, screen, pick, &found);
    if (!configs || found < 1) {
        if (configs) XFree(configs);
        throw GpuError("GLX: the window's GLXFBConfig " + std::to_string(fbId) + " is not among the screen's");
    }
    const GLXFBConfig config = configs[0];
    XFree(configs);
    auto createAttribs = reinterpret_cast<PFNGLXCREATECONTEXTATTRIBSARBPROC>(
        glXGetProcAddress(reinterpret_cast<const GLubyte*>("glXCreateContextAttribsARB")));
    if (!createAttribs) throw GpuError("GLX: no glXCreateContextAttribsARB (GLX_ARB_create_context)");
    const int attribs[] = {GLX_CONTEXT_MAJOR_VERSION_ARB, 4, GLX_CONTEXT_MINOR_VERSION_ARB, 5,
                           GLX_CONTEXT_PROFILE_MASK_ARB, GLX_CONTEXT_CORE_PROFILE_BIT_ARB, None};
    XSync(dpy, False);
    g_xError = 0;
    int (*previous)(Display*, XErrorEvent*) = XSetErrorHandler(&recordXError);
    GLXContext ctx = createAttribs(dpy, config, shareCtx, True, attribs);
    XSync(dpy, False);
    const int createError = g_xError;
    bool current = false;
    if (ctx && !createError) {
        // no drawable first (GL 3.0+ contexts, GLX_ARB_create_context); else a 1 x 1 pbuffer
        current = glXMakeContextCurrent(dpy, None, None, ctx);
        XSync(dpy, False);
        if (!current || g_xError) {
            g_xError = 0;
            const int size[] = {GLX_PBUFFER_WIDTH, 1, GLX_PBUFFER_HEIGHT, 1, None};
            const GLXPbuffer pb = glXCreatePbuffer(dpy, config, size);
            XSync(dpy, False);
            if (pb && !g_xError) {
                current = glXMakeContextCurrent(dpy, pb, pb, ctx);
                XSync(dpy, False);
                current = current && !g_xError;
                if (current) m_pbuffer = pb;
                else glXDestroyPbuffer(dpy, pb);
            } else {
                current = false;
            }
        }
    }
    XSetErrorHandler(previous);
    if (!ctx || createError || !current) {
        if (ctx) glXDestroyContext(dpy, ctx);
        if (m_prevContext)
            glXMakeContextCurrent(static_cast<Display*>(m_prevDisplay), m_prevDraw, m_prevRead,
                                  static_cast<GLXContext>(m_prevContext));
        char code[16];
        std::snprintf(code, sizeof(code), "%d", createError);
        throw GpuError(std::string("the gpu device in a window needs an OpenGL 4.5 core context sharing the window's "
                                   "objects; GLX ") +
                       (!ctx || createError ? std::string("could not create one (X error ") + code + ")"
                                            : std::string("could not make one current, with no drawable or on a pbuffer")));
    }
    m_kind = Kind::Glx;
    m_display = dpy;
    m_ctx = ctx;
    m_gl.load(reinterpret_cast<GlApi::GetProc>(&glXGetProcAddress));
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
#endif  // GISFLUID_GPU_EGL_ONLY

bool ComputeContext::createEgl(bool hardwareOnly, std::string& why) {
    const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5,
                              EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
    EglDeviceContext c;
    if (!openEglDeviceContext(attribs, "4.5 core context", hardwareOnly, c, why)) return false;
    m_kind = Kind::Egl;
    m_display = c.display;
    m_ctx = c.context;
    m_eglSurface = c.surface;
    m_gl.load(reinterpret_cast<GlApi::GetProc>(&eglGetProcAddress));
    return true;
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
        if (m_eglSurface) eglDestroySurface(m_display, m_eglSurface);
        if (m_ownsDisplay) eglTerminate(m_display);
    }
#ifndef GISFLUID_GPU_EGL_ONLY
    else if (m_kind == Kind::Glx) {
        Display* dpy = static_cast<Display*>(m_display);
        if (glXGetCurrentContext() == static_cast<GLXContext>(m_ctx)) glXMakeContextCurrent(dpy, None, None, nullptr);
        glXDestroyContext(dpy, static_cast<GLXContext>(m_ctx));
        if (m_pbuffer) glXDestroyPbuffer(dpy, m_pbuffer);
    } else {
        OSMesaDestroyContext(static_cast<OSMesaContext>(m_ctx));
    }
#endif
}

void ComputeContext::makeCurrent() {
#ifndef GISFLUID_GPU_EGL_ONLY
    if (m_kind == Kind::Glx) {
        GLXContext ctx = static_cast<GLXContext>(m_ctx);
        GLXContext was = glXGetCurrentContext();
        if (was != ctx) {
            m_prevContext = was;
            m_prevDisplay = was ? glXGetCurrentDisplay() : nullptr;
            m_prevDraw = was ? glXGetCurrentDrawable() : 0;
            m_prevRead = was ? glXGetCurrentReadDrawable() : 0;
        }
        if (!glXMakeContextCurrent(static_cast<Display*>(m_display), m_pbuffer, m_pbuffer, ctx))
            throw GpuError("GLX: cannot make the compute context current");
        return;
    }
#endif
    if (m_kind == Kind::Egl) {
        if (!eglMakeCurrent(m_display, m_eglSurface, m_eglSurface, m_ctx))
            throw GpuError("EGL: cannot make the compute context current (" + eglErrorCode() + ")");
        return;
    }
#ifndef GISFLUID_GPU_EGL_ONLY
    if (!OSMesaMakeCurrent(static_cast<OSMesaContext>(m_ctx), m_pixel, GL_UNSIGNED_BYTE, 1, 1))
        throw GpuError("OSMesa: cannot make the compute context current");
#endif
}

void ComputeContext::releaseCurrent() {
#ifndef GISFLUID_GPU_EGL_ONLY
    if (m_kind != Kind::Glx || glXGetCurrentContext() != static_cast<GLXContext>(m_ctx)) return;
    if (m_prevContext)
        glXMakeContextCurrent(static_cast<Display*>(m_prevDisplay), m_prevDraw, m_prevRead,
                              static_cast<GLXContext>(m_prevContext));
    else
        glXMakeContextCurrent(static_cast<Display*>(m_display), None, None, nullptr);
    m_prevContext = nullptr;
#endif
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
