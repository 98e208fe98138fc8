#pragma once
/// @file OffscreenContext.h
/// An OSMesa context (OSMesaCreateContextAttribs, compatibility profile, RGBA + 24-bit depth)
/// made current on a client-memory buffer, for headless rendering: an osgViewer set up with
/// setUpViewerAsEmbeddedInWindow draws into it, viewer.frame() then glFinish() leave the image in
/// pixels() (RGBA8, bottom row first, as OSMesa keeps it).
#include <string>
#include <vector>

typedef struct osmesa_context* OSMesaContext;

namespace gisfluid::viewer {

class OffscreenContext {
public:
    /// Throws std::runtime_error when OSMesa cannot create or bind the context.
    OffscreenContext(int width, int height);
    ~OffscreenContext();
    OffscreenContext(const OffscreenContext&) = delete;
    OffscreenContext& operator=(const OffscreenContext&) = delete;

    void makeCurrent();
    /// glFinish(): the buffer holds the whole frame after it.
    void finish();
    int width() const { return m_width; }
    int height() const { return m_height; }
    const unsigned char* pixels() const { return m_buffer.data(); }
    /// GL_RENDERER of the context (e.g. "llvmpipe (LLVM 15.0.6, 256 bits)").
    std::string renderer() const;
    /// The OSMesaContext, for a context that shares its objects (gpu::ComputeContext's
    /// ShareOsMesa: the GPU solver's buffers drawn by OSG without a copy).
    OSMesaContext handle() const { return m_ctx; }

private:
    int m_width, m_height;
    std::vector<unsigned char> m_buffer;
    OSMesaContext m_ctx = nullptr;
};

}  // namespace gisfluid::viewer
