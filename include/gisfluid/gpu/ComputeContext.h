#pragma once
/// @file ComputeContext.h
/// An OpenGL 4.5 core context with no window, for the compute passes. Two ways to make one:
///  - EGL on a device (EGL_EXT_platform_device), surfaceless (EGL_KHR_surfaceless_context, no
///    config): the GPU's own driver where there is one (NVIDIA's, Mesa's radeonsi/iris);
///  - OSMesa: Mesa's llvmpipe on the CPU, 1 x 1 colour buffer, no depth.
/// Auto takes the first EGL device with a hardware renderer, else OSMesa (so a machine with
/// no GPU runs the passes on llvmpipe through the same OSMesa the viewer's off-screen images
/// use); GISFLUID_GPU_CONTEXT=egl | osmesa forces one. Compute shaders and shader storage
/// buffers are core in 4.5, so nothing else is asked for. The context is current on the
/// thread that created it (makeCurrent() moves it).
///
/// Shared with a drawing context (ShareOsMesa): an OSMesa core 4.5 context on the share list
/// of the viewer's off-screen context (OffscreenContext, OSMesa's compatibility profile), so
/// the buffers the passes write are the buffers OSG draws from, with no copy; each context
/// keeps its own GL state (bindings, program), so the passes never disturb OSG's state cache.
/// Always OSMesa (llvmpipe): a context shares objects only with one of the same driver.
///
/// Shared with an EGL drawing context (ShareEgl): an EGL core 4.5 context on the same EGLDisplay
/// (a device's, EGL_EXT_platform_device), on the share list of the viewer's EGL off-screen
/// context (OffscreenContext's Egl backend, compatibility profile, drawing into its own FBO), so
/// a headless GPU run with images keeps its passes on the device's driver (the GPU's, where
/// there is one) and OSG draws the buffers they wrote. The display is the drawing context's:
/// this one does not terminate it. Available in the EGL-only build too.
///
/// Shared with a window (ShareGlx): a GLX core 4.5 context (glXCreateContextAttribsARB) on the
/// share list of the viewer window's GLX context, of the window's own GLXFBConfig, so the
/// window's driver (Mesa's, NVIDIA's) runs the passes and OSG draws the buffers they wrote.
/// It is made current with no drawable (GLX_ARB_create_context allows that for 3.0 and later)
/// or, where the GLX refuses that, on a 1 x 1 pbuffer. makeCurrent() remembers the GLX context
/// that was current (OSG's window's, or none) and releaseCurrent() makes it current again, so
/// the passes can run in the window's update traversal without OSG's idea of what is current
/// going wrong.
#include <string>

#include "gisfluid/gpu/GlApi.h"
#include "gisfluid/gpu/GpuProfiler.h"

namespace gisfluid::gpu {

class ComputeContext {
public:
    enum class Kind { Auto, Egl, OsMesa, Glx };
    /// Throws GpuError when no 4.5 context can be made (with what the platform said).
    explicit ComputeContext(Kind kind = Kind::Auto);
    /// An OSMesa context (an OSMesaContext, opaque here) to share objects with.
    struct ShareOsMesa {
        void* context;
    };
    /// An OSMesa core 4.5 context sharing buffers and programs with share.context. Throws
    /// GpuError when OSMesa cannot make one.
    explicit ComputeContext(ShareOsMesa share);
    /// An EGL context (an EGLDisplay and an EGLContext, opaque here) to share objects with.
    struct ShareEgl {
        void* display;
        void* context;
        void* config = nullptr;  ///< the drawing context's EGLConfig; null: it is config-less
    };
    /// An EGL core 4.5 context on share.display sharing buffers and programs with share.context.
    /// Throws GpuError (with EGL's error code) when the display's driver cannot make one.
    explicit ComputeContext(ShareEgl share);
    /// GISFLUID_GPU_CONTEXT as a Kind: Egl for "egl", OsMesa for "osmesa", Auto when unset or
    /// "auto"; throws GpuError naming the value otherwise.
    static Kind requestedKind();
    /// A window's GLX context (an X11 Display* and a GLXContext, opaque here) to share with.
    struct ShareGlx {
        void* display;
        void* context;
    };
    /// A GLX core 4.5 context sharing buffers and programs with share.context. Throws GpuError
    /// (with what GLX said) when the window's GLX cannot make one.
    explicit ComputeContext(ShareGlx share);
    ~ComputeContext();
    ComputeContext(const ComputeContext&) = delete;
    ComputeContext& operator=(const ComputeContext&) = delete;

    void makeCurrent();
    /// Glx: the GLX context current before makeCurrent() is current again (none: none is).
    /// OsMesa, Egl: nothing (those contexts stay current, as they always have).
    void releaseCurrent();
    const GlApi& gl() const { return m_gl; }
    /// The GPU time of the passes run in this context, pass by pass (GpuProfiler.h); off
    /// unless enabled.
    GpuProfiler& profiler() { return m_profiler; }
    const GpuProfiler& profiler() const { return m_profiler; }
    /// GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)": the stats' gpu.renderer.
    const std::string& renderer() const { return m_renderer; }
    /// GL_VERSION, e.g. "4.5 (Core Profile) Mesa 22.3.6".
    const std::string& version() const { return m_version; }
    /// How the context was made: "egl", "osmesa" or "glx" (the stats' gpu.context).
    const char* kind() const { return m_kind == Kind::Egl ? "egl" : m_kind == Kind::Glx ? "glx" : "osmesa"; }
    /// glFinish: every pass issued has completed, so a context that shares the buffers sees
    /// what they wrote when it next binds them (GL 4.5 core, 5.3.1: changes to a shared object
    /// are seen by another context only once they are complete and it binds the object again).
    /// A barrier of every kind first: a pass's buffer writes are incoherent (7.12.2), and the
    /// passes' own barriers (ComputeProgram::run) order them only for the storage reads and
    /// buffer copies that follow, not for the vertex fetch and the indirect draws of a drawing
    /// (llvmpipe sees them anyway; a GPU's caches need not).
    void finish() const {
        m_gl.MemoryBarrier(GL_ALL_BARRIER_BITS);
        m_gl.Finish();
    }
    /// Throws GpuError with the GL error code and `what` when the context has a GL error.
    void check(const char* what) const;

private:
    void createOsMesa(void* share = nullptr);
    /// An EGL context on a device; false (nothing kept) when there is none, or when
    /// `hardwareOnly` and the device's renderer is a software one.
    bool createEgl(bool hardwareOnly, std::string& why);
    void createGlx(const ShareGlx& share);
    void finishSetup();
    bool m_ownsDisplay = true;  ///< Egl: false for ShareEgl (the drawing context's display)
    Kind m_kind = Kind::OsMesa;
    void* m_ctx = nullptr;  ///< OSMesaContext or EGLContext (opaque: no platform header in the API)
    void* m_display = nullptr;  ///< EGLDisplay, or the X11 Display* (Glx)
    unsigned long m_pbuffer = 0;  ///< Glx: the 1 x 1 GLXPbuffer made current (0: no drawable)
    void* m_eglSurface = nullptr;  ///< Egl: the 1 x 1 pbuffer where the driver cannot go surfaceless
    /// Glx: what was current before makeCurrent() (display, context, draw and read drawables)
    void* m_prevDisplay = nullptr;
    void* m_prevContext = nullptr;
    unsigned long m_prevDraw = 0, m_prevRead = 0;
    unsigned char m_pixel[4] = {0, 0, 0, 0};
    GlApi m_gl;
    GpuProfiler m_profiler{m_gl};  ///< after m_gl: it sets m_gl.profiler
    std::string m_renderer, m_version;
};

}  // namespace gisfluid::gpu
