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

// The same for the EGL drawing context (OffscreenContext's Egl backend, ComputeContext's
// ShareEgl): a compatibility-profile context on an EGL device's display, current with no
// surface; the compute context is made on its display and share list. Here the device is Mesa's
// software one (llvmpipe); on a GPU machine the GPU's driver.
TEST(GpuSharedContext, APassWritesWhatTheEglDrawingContextReads) {
    auto queryDevices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    auto platformDisplay =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    ASSERT_TRUE(queryDevices && platformDisplay);
    EGLDeviceEXT devices[16];
    EGLint count = 0;
    ASSERT_TRUE(queryDevices(16, devices, &count));
    ASSERT_GT(count, 0);
    EGLDisplay dpy = EGL_NO_DISPLAY;
    EGLContext draw = EGL_NO_CONTEXT;
    const EGLint compat[] = {EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_COMPATIBILITY_PROFILE_BIT, EGL_NONE};
    for (EGLint d = 0; d < count && draw == EGL_NO_CONTEXT; ++d) {
        dpy = platformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[d], nullptr);
        if (dpy == EGL_NO_DISPLAY || !eglInitialize(dpy, nullptr, nullptr)) continue;
        ASSERT_TRUE(eglBindAPI(EGL_OPENGL_API));
        draw = eglCreateContext(dpy, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, compat);
        if (draw == EGL_NO_CONTEXT) eglTerminate(dpy);
    }
    ASSERT_NE(draw, EGL_NO_CONTEXT);
    ASSERT_TRUE(eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, draw));
    auto getString = reinterpret_cast<PFNGLGETSTRINGPROC>(eglGetProcAddress("glGetString"));
    const std::string version = reinterpret_cast<const char*>(getString(GL_VERSION));
    const std::string renderer = reinterpret_cast<const char*>(getString(GL_RENDERER));
    std::printf("EGL drawing context: %s on %s\n", version.c_str(), renderer.c_str());
    EXPECT_NE(version.find("Compatibility"), std::string::npos) << version;
    {
        ComputeContext ctx(ComputeContext::ShareEgl{dpy, draw});
        EXPECT_STREQ(ctx.kind(), "egl");
        EXPECT_EQ(ctx.renderer(), renderer);  // one display, one driver
        EXPECT_NE(ctx.version().find("Core"), std::string::npos) << ctx.version();
        GpuBuffer buffer(ctx.gl());
        fillInContext(ctx, buffer, "0.25 * float(i) - 3.0");

        ASSERT_TRUE(eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, draw));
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
    ASSERT_TRUE(eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, draw));
    EXPECT_EQ(std::string(reinterpret_cast<const char*>(getString(GL_RENDERER))), renderer);
    eglMakeCurrent(dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(dpy, draw);
    eglTerminate(dpy);
}

TEST(GpuSharedContext, RefusesNoEglContextToShareWith) {
    EXPECT_THROW(ComputeContext(ComputeContext::ShareEgl{nullptr, nullptr}), GpuError);
}
