#pragma once
/// @file ComputeContext.h
/// An OpenGL 4.5 core context with no window, for the compute passes: OSMesa (Mesa's llvmpipe
/// on the CPU when there is no GPU driver behind it), 1 x 1 colour buffer, no depth. Compute
/// shaders and shader storage buffers are core in 4.5, so nothing else is asked for. The
/// context is current on the thread that created it (makeCurrent() moves it).
#include <string>

#include "gisfluid/gpu/GlApi.h"

namespace gisfluid::gpu {

class ComputeContext {
public:
    /// Throws GpuError when no 4.5 context can be made (with what the platform said).
    ComputeContext();
    ~ComputeContext();
    ComputeContext(const ComputeContext&) = delete;
    ComputeContext& operator=(const ComputeContext&) = delete;

    void makeCurrent();
    const GlApi& gl() const { return m_gl; }
    /// GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)": the stats' gpu.renderer.
    const std::string& renderer() const { return m_renderer; }
    /// GL_VERSION, e.g. "4.5 (Core Profile) Mesa 22.3.6".
    const std::string& version() const { return m_version; }
    /// How the context was made: "osmesa" (the stats' gpu.context).
    const char* kind() const { return "osmesa"; }
    /// Throws GpuError with the GL error code and `what` when the context has a GL error.
    void check(const char* what) const;

private:
    void* m_ctx = nullptr;  ///< OSMesaContext (kept opaque: no OSMesa header in the API)
    unsigned char m_pixel[4] = {0, 0, 0, 0};
    GlApi m_gl;
    std::string m_renderer, m_version;
};

}  // namespace gisfluid::gpu
