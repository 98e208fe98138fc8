// One GL object space for the solver and the drawing (GpuWater.h, ComputeContext's
// ShareOsMesa): a compute pass in the solver's core 4.5 context writes a buffer, and the
// viewer's kind of context (OSMesa, compatibility profile, RGBA + depth + stencil, as
// OffscreenContext makes it) reads the same buffer by its name, with no copy. Also what that
// drawing context is on llvmpipe: a 4.5 compatibility context (so the passes could run in it
// too; GpuWater.h says why they run in a context of their own). The same for EGL (ShareEgl).
#include <gtest/gtest.h>

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/osmesa.h>

#include <string>
#include <vector>

#include "gisfluid/gpu/ComputeContext.h"
#include "gisfluid/gpu/EglDevice.h"
#include "gisfluid/gpu/ComputeProgram.h"
#include "gisfluid/gpu/GpuBuffer.h"

using namespace gisfluid::gpu;

namespace {

/// 1000 floats V[i] = `formula` (GLSL, of i) written by a pass in ctx, finished: what the drawing
/// context then reads by the buffer's name.
void fillInContext(ComputeContext& ctx, GpuBuffer& buffer, const std::string& formula) {
    buffer.zero(1000 * sizeof(float));
    const ComputeProgram fill(ctx.gl(), "fill (test)",
                              "layout(local_size_x = 128) in;\n"
                              "layout(std430, binding = 0) buffer Values { float V[]; };\n"
                              "uniform uint n;\n"
                              "void main() { uint i = globalIndex(); if (i < n) V[i] = " + formula + "; }\n");
    buffer.bind(0);
    fill.set("n", 1000u);
    fill.run(1000);
    ctx.finish();
    ctx.check("the fill pass");
}

}  // namespace

TEST(GpuSharedContext, APassWritesWhatTheDrawingContextReads) {
    std::vector<unsigned char> pixels(64 * 64 * 4);
    const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_STENCIL_BITS, 8,
                           OSMESA_ACCUM_BITS, 0, OSMESA_PROFILE, OSMESA_COMPAT_PROFILE, 0};
    OSMesaContext draw = OSMesaCreateContextAttribs(attribs, nullptr);
    ASSERT_NE(draw, nullptr);
    ASSERT_TRUE(OSMesaMakeCurrent(draw, pixels.data(), GL_UNSIGNED_BYTE, 64, 64));
    auto getString = reinterpret_cast<PFNGLGETSTRINGPROC>(OSMesaGetProcAddress("glGetString"));
    const std::string version = reinterpret_cast<const char*>(getString(GL_VERSION));
    std::printf("drawing context: %s\n", version.c_str());
    EXPECT_NE(version.find("Compatibility"), std::string::npos) << version;
    {
        ComputeContext ctx(ComputeContext::ShareOsMesa{draw});
        EXPECT_NE(ctx.version().find("Core"), std::string::npos) << ctx.version();
        GpuBuffer buffer(ctx.gl());
        fillInContext(ctx, buffer, "0.5 * float(i) + 1.0");

        ASSERT_TRUE(OSMesaMakeCurrent(draw, pixels.data(), GL_UNSIGNED_BYTE, 64, 64));
        auto isBuffer = reinterpret_cast<PFNGLISBUFFERPROC>(OSMesaGetProcAddress("glIsBuffer"));
        auto read = reinterpret_cast<PFNGLGETNAMEDBUFFERSUBDATAPROC>(OSMesaGetProcAddress("glGetNamedBufferSubData"));
        ASSERT_TRUE(isBuffer && read);
        EXPECT_TRUE(isBuffer(buffer.id()));
        std::vector<float> seen(1000, -1.f);
        read(buffer.id(), 0, GLsizeiptr(seen.size() * sizeof(float)), seen.data());
        for (std::size_t i = 0; i < seen.size(); ++i) ASSERT_EQ(seen[i], 0.5f * float(i) + 1.f) << i;
        ctx.makeCurrent();  // the buffer and the program go with the context that made them
    }
    OSMesaDestroyContext(draw);
}

TEST(GpuSharedContext, RefusesNoContextToShareWith) {
    EXPECT_THROW(ComputeContext(ComputeContext::ShareOsMesa{nullptr}), GpuError);
}

namespace {

/// A pass in a compute context on the share list of an EGL drawing context (OffscreenContext's
/// Egl backend, through gpu/EglDevice.h as it opens it) writes a buffer the drawing context
/// reads; the display stays the drawing context's. GISFLUID_EGL_CONFIG=1: both made with a
/// config (the way of a driver without config-less contexts).
void passSharedWithAnEglDrawingContext(bool withConfig) {
    if (withConfig) setenv("GISFLUID_EGL_CONFIG", "1", 1);
    const EGLint compat[] = {EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_COMPATIBILITY_PROFILE_BIT, EGL_NONE};
    EglDeviceContext draw;
    std::string why;
    const bool opened = openEglDeviceContext(compat, "compatibility-profile context", false, draw, why);
    unsetenv("GISFLUID_EGL_CONFIG");
    ASSERT_TRUE(opened) << why;
    EXPECT_EQ(draw.config != nullptr, withConfig);
    EGLDisplay dpy = draw.display;
    auto getString = reinterpret_cast<PFNGLGETSTRINGPROC>(eglGetProcAddress("glGetString"));
    const std::string version = reinterpret_cast<const char*>(getString(GL_VERSION));
    const std::string renderer = reinterpret_cast<const char*>(getString(GL_RENDERER));
    std::printf("EGL drawing context: %s on %s (%s)\n", version.c_str(), renderer.c_str(),
                draw.config ? "a config" : "config-less");
    EXPECT_NE(version.find("Compatibility"), std::string::npos) << version;
    {
        ComputeContext ctx(ComputeContext::ShareEgl{dpy, draw.context, draw.config});
        EXPECT_STREQ(ctx.kind(), "egl");
        EXPECT_EQ(ctx.renderer(), renderer);  // one display, one driver
        EXPECT_NE(ctx.version().find("Core"), std::string::npos) << ctx.version();
        GpuBuffer buffer(ctx.gl());
        fillInContext(ctx, buffer, "0.25 * float(i) - 3.0");

        ASSERT_TRUE(eglMakeCurrent(dpy, draw.surface, draw.surface, draw.context));
        auto isBuffer = reinterpret_cast<PFNGLISBUFFERPROC>(eglGetProcAddress("glIsBuffer"));
        auto read = reinterpret_cast<PFNGLGETNAMEDBUFFERSUBDATAPROC>(eglGetProcAddress("glGetNamedBufferSubData"));
        ASSERT_TRUE(isBuffer && read);
        EXPECT_TRUE(isBuffer(buffer.id()));
        std::vector<float> seen(1000, -1.f);
        read(buffer.id(), 0, GLsizeiptr(seen.size() * sizeof(float)), seen.data());
        for (std::size_t i = 0; i < seen.size(); ++i) ASSERT_EQ(seen[i], 0.25f * float(i) - 3.f) << i;
        ctx.makeCurrent();  // the buffer and the program go with the context that made them
    }
    // the compute context left the display to its owner: the drawing context still works
    ASSERT_TRUE(eglMakeCurrent(dpy, draw.surface, draw.surface, draw.context));
    EXPECT_EQ(std::string(reinterpret_cast<const char*>(getString(GL_RENDERER))), renderer);
    closeEglDeviceContext(draw);
}

}  // namespace

// The same for the EGL drawing context: a compatibility-profile context on an EGL device's
// display, current with no surface, and the compute context on its display and share list.
// Here the device is Mesa's software one (llvmpipe); on a GPU machine the GPU's driver.
TEST(GpuSharedContext, APassWritesWhatTheEglDrawingContextReads) { passSharedWithAnEglDrawingContext(false); }

// Both contexts made with a config (GISFLUID_EGL_CONFIG=1), as on a driver without config-less
// contexts: the compute context takes the drawing context's config.
TEST(GpuSharedContext, APassWritesWhatAnEglDrawingContextWithAConfigReads) { passSharedWithAnEglDrawingContext(true); }

TEST(GpuSharedContext, RefusesNoEglContextToShareWith) {
    EXPECT_THROW(ComputeContext(ComputeContext::ShareEgl{nullptr, nullptr}), GpuError);
}
