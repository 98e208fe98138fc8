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
#include <string>

#include "gisfluid/gpu/GlApi.h"

namespace gisfluid::gpu {

class ComputeContext {
public:
    enum class Kind { Auto, Egl, OsMesa };
    /// Throws GpuError when no 4.5 context can be made (with what the platform said).
    explicit ComputeContext(Kind kind = Kind::Auto);
    /// An OSMesa context (an OSMesaContext, opaque here) to share objects with.
    struct ShareOsMesa {
        void* context;
    };
    /// An OSMesa core 4.5 context sharing buffers and programs with share.context. Throws
    /// GpuError when OSMesa cannot make one.
    explicit ComputeContext(ShareOsMesa share);
    ~ComputeContext();
    ComputeContext(const ComputeContext&) = delete;
    ComputeContext& operator=(const ComputeContext&) = delete;

    void makeCurrent();
    const GlApi& gl() const { return m_gl; }
    /// GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)": the stats' gpu.renderer.
    const std::string& renderer() const { return m_renderer; }
    /// GL_VERSION, e.g. "4.5 (Core Profile) Mesa 22.3.6".
    const std::string& version() const { return m_version; }
    /// How the context was made: "egl" or "osmesa" (the stats' gpu.context).
    const char* kind() const { return m_kind == Kind::Egl ? "egl" : "osmesa"; }
    /// glFinish: every pass issued has completed, so a context that shares the buffers sees
    /// what they wrote when it next binds them (GL 4.5 core, 5.3.1: changes to a shared object
    /// are seen by another context only once they are complete and it binds the object again).
    void finish() const { m_gl.Finish(); }
    /// Throws GpuError with the GL error code and `what` when the context has a GL error.
    void check(const char* what) const;

private:
    void createOsMesa(void* share = nullptr);
    /// An EGL context on a device; false (nothing kept) when there is none, or when
    /// `hardwareOnly` and the device's renderer is a software one.
    bool createEgl(bool hardwareOnly, std::string& why);
    void finishSetup();
    Kind m_kind = Kind::OsMesa;
    void* m_ctx = nullptr;  ///< OSMesaContext or EGLContext (opaque: no platform header in the API)
    void* m_display = nullptr;  ///< EGLDisplay
    unsigned char m_pixel[4] = {0, 0, 0, 0};
    GlApi m_gl;
    std::string m_renderer, m_version;
};

}  // namespace gisfluid::gpu
