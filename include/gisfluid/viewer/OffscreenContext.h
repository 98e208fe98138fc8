#pragma once
/// @file OffscreenContext.h
/// The context headless images are drawn in: an osgViewer set up with
/// setUpViewerAsEmbeddedInWindow draws into it, viewer.frame() then finish() leave the image in
/// pixels() (RGBA8, bottom row first, as OSMesa keeps it). Two backends, one interface:
///  - OsMesa: an OSMesa context (OSMesaCreateContextAttribs, compatibility profile, RGBA + 24-bit
///    depth + 8-bit stencil) made current on a client-memory buffer; llvmpipe on the CPU;
///  - Egl: a desktop-GL compatibility-profile context (OSG 3.6 draws with the fixed-function
///    calls and client state a core profile lacks) on an EGL device display
///    (EGL_EXT_platform_device), made current with no surface (EGL_KHR_surfaceless_context),
///    drawing into a framebuffer object of its own (RGBA8 colour and depth24/stencil8
///    renderbuffers, width x height). OSG draws where it finds framebuffer bound, and binds
///    defaultFbo() where it would bind framebuffer 0 (after a render-to-texture camera;
///    osg::GraphicsContext::setDefaultFboId); finish() reads the colour back with glReadPixels
///    into the same buffer. An FBO rather than a pbuffer: the device platform has no window
///    system, and NVIDIA's and Mesa's EGL both offer surfaceless contexts, while a pbuffer needs
///    an EGLConfig with EGL_PBUFFER_BIT that the device platform of Mesa does not promise.
/// Egl is what lets a headless GPU run with images keep its compute passes on the GPU's own
/// driver (gpu::ComputeContext's ShareEgl shares this context's objects); OsMesa is the
/// cpu device's, and the gpu device's where there is no hardware EGL renderer.
#include <string>
#include <vector>

#include "gisfluid/viewer/GlDispatch.h"

typedef struct osmesa_context* OSMesaContext;

namespace gisfluid::viewer {

class OffscreenContext {
public:
    enum class Kind { OsMesa, Egl };
    /// OsMesa, or Egl on the first EGL device with a hardware renderer (hardwareOnly) or the
    /// first EGL device at all (Mesa's software device: llvmpipe). Throws std::runtime_error
    /// (with what the platform said) when the context cannot be created or bound.
    OffscreenContext(int width, int height, Kind kind = Kind::OsMesa, bool hardwareOnly = false);
    ~OffscreenContext();
    OffscreenContext(const OffscreenContext&) = delete;
    OffscreenContext& operator=(const OffscreenContext&) = delete;

    /// Current on this thread; Egl: its framebuffer object bound for drawing and reading.
    void makeCurrent();
    /// glFinish(): the buffer holds the whole frame after it (Egl: read back into it).
    void finish();
    int width() const { return m_width; }
    int height() const { return m_height; }
    const unsigned char* pixels() const { return m_buffer.data(); }
    /// GL_RENDERER of the context (e.g. "llvmpipe (LLVM 15.0.6, 256 bits)").
    std::string renderer() const { return m_renderer; }
    /// "osmesa" or "egl" (the stats' gpu.draw_context).
    const char* kind() const { return m_kind == Kind::Egl ? "egl" : "osmesa"; }
    /// OsMesa: the OSMesaContext, for a context that shares its objects (gpu::ComputeContext's
    /// ShareOsMesa: the GPU solver's buffers drawn by OSG without a copy). Egl: null.
    OSMesaContext handle() const { return m_kind == Kind::OsMesa ? static_cast<OSMesaContext>(m_ctx) : nullptr; }
    /// Egl: the EGLDisplay and EGLContext (opaque here), for gpu::ComputeContext's ShareEgl.
    /// OsMesa: null.
    void* eglDisplay() const { return m_kind == Kind::Egl ? m_display : nullptr; }
    void* eglContext() const { return m_kind == Kind::Egl ? m_ctx : nullptr; }
    /// Egl: the EGLConfig the context was made with, null where it is config-less (gpu/EglDevice.h).
    void* eglConfig() const { return m_kind == Kind::Egl ? m_config : nullptr; }
    /// Egl: the framebuffer object OSG draws into (for GraphicsContext::setDefaultFboId). OsMesa: 0.
    unsigned defaultFbo() const { return m_fbo; }
    /// Egl: whether OSG's GL calls are forwarded to this context (GlDispatch.h). OsMesa: never.
    const GlForwarding& forwarding() const { return m_forward; }

private:
    void createOsMesa();
    void createEgl(bool hardwareOnly);
    void release();  ///< the context and its FBO destroyed (the destructor; a failed constructor)
    struct EglGl;  ///< the GL calls this class makes in its EGL context, from eglGetProcAddress
    int m_width, m_height;
    Kind m_kind;
    std::vector<unsigned char> m_buffer;
    void* m_ctx = nullptr;      ///< OSMesaContext or EGLContext
    void* m_display = nullptr;  ///< EGLDisplay
    void* m_config = nullptr;   ///< EGLConfig (null: config-less)
    void* m_surface = nullptr;  ///< EGLSurface: the 1 x 1 pbuffer where the driver cannot go surfaceless
    unsigned m_fbo = 0, m_colour = 0, m_depth = 0;
    EglGl* m_gl = nullptr;
    /// Egl: the linked GL entry points (libOSMesa's, which OSG's calls bind to) forwarded to this
    /// context (GlDispatch.h); no table where they reach it already (Mesa's EGL: one libglapi).
    GlForwarding m_forward;
    std::string m_renderer;
};

}  // namespace gisfluid::viewer
