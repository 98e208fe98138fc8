// The off-screen drawing context's two backends (OffscreenContext.h): the same scene drawn by
// the viewer through OSMesa (client memory) and through EGL (a device display, surfaceless, the
// context's own framebuffer object, read back with glReadPixels) gives the same image. Here the
// EGL device is Mesa's software one, so both run llvmpipe: what differs is only the path the
// pixels take (the FBO, setDefaultFboId, the read-back), which is what is tested.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <vector>

#include "gisfluid/core/Scene.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/SyntheticTerrain.h"
#include "BowlWithBlock.h"
#include "gisfluid/viewer/GlDispatch.h"
#include "gisfluid/viewer/OffscreenContext.h"

#include <GL/osmesa.h>
#include <dlfcn.h>
#include "gisfluid/viewer/SimulationCallback.h"
#include "gisfluid/viewer/ViewerApp.h"

using namespace gisfluid;
using namespace gisfluid::viewer;
using gisfluid::test::BowlWithBlock;

namespace {


struct Drawn {
    std::vector<unsigned char> pixels;
    std::string kind, renderer;
    bool forwarded = false;
    std::string forwardedHow;
    bool withConfig = false;  ///< Egl: made with an EGLConfig (not config-less)
};

/// The bowl and its water (the CPU's Marching Cubes surface) drawn off-screen, 320 x 200, the
/// water in view (focusOnWater), one frame.
Drawn draw(bool egl) {
    BowlWithBlock w;
    ViewerSettings vs;
    vs.offscreen = true;
    vs.offscreenEgl = egl;
    vs.width = 320;
    vs.height = 200;
    vs.quiet = true;
    ViewerApp app(w.sim, vs);
    app.simulation().setAutoAdvance(false);
    app.focusOnWater();
    app.renderFrame();
    const OffscreenContext& ctx = *app.offscreen();
    Drawn d;
    d.pixels.assign(ctx.pixels(), ctx.pixels() + std::size_t(vs.width) * vs.height * 4);
    d.kind = ctx.kind();
    d.renderer = ctx.renderer();
    d.forwarded = ctx.forwarding().active();
    d.forwardedHow = ctx.forwarding().how();
    d.withConfig = ctx.eglConfig() != nullptr;
    return d;
}

}  // namespace

TEST(OffscreenContext, EglDrawsTheImageOsMesaDraws) {
    const Drawn os = draw(false);
    const Drawn egl = draw(true);
    EXPECT_EQ(os.kind, "osmesa");
    EXPECT_EQ(egl.kind, "egl");
    std::printf("osmesa: %s; egl: %s\n", os.renderer.c_str(), egl.renderer.c_str());
    ASSERT_EQ(os.pixels.size(), egl.pixels.size());
    const std::size_t n = os.pixels.size() / 4;
    // the image is a scene, not the clear colour: terrain and water cover much of it
    const unsigned char* c = os.pixels.data();
    std::size_t notClear = 0, differ = 0, alphaDiffer = 0;
    double sumDiff = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        int maxDiff = 0;
        bool clear = true;
        for (int k = 0; k < 3; ++k) {
            maxDiff = std::max(maxDiff, std::abs(int(os.pixels[4 * i + k]) - int(egl.pixels[4 * i + k])));
            sumDiff += std::abs(int(os.pixels[4 * i + k]) - int(egl.pixels[4 * i + k]));
            if (std::abs(int(c[4 * i + k]) - int(c[k])) > 2) clear = false;  // pixel 0: a corner, the clear colour
        }
        if (!clear) ++notClear;
        if (maxDiff > 8) ++differ;
        if (std::abs(int(os.pixels[4 * i + 3]) - int(egl.pixels[4 * i + 3])) > 8) ++alphaDiffer;
    }
    const double meanDiff = sumDiff / double(3 * n);
    std::printf("%zu pixels: %zu not the clear colour; osmesa vs egl: %zu differ by more than 8 in a channel, mean "
                "channel difference %.4f; alpha differs by more than 8 at %zu\n",
                n, notClear, differ, meanDiff, alphaDiffer);
    EXPECT_GT(notClear, n / 5) << "the scene is not in the image";
    if (egl.renderer == os.renderer) {
        // one rasteriser (llvmpipe both ways): only the pixels' path differs
        EXPECT_LE(differ, n / 200) << "more than 0.5 % of the pixels differ";
        EXPECT_LT(meanDiff, 0.5);
    } else {
        // EGL's first device is a GPU: another rasteriser, the same scene (edges may differ)
        EXPECT_LE(differ, n / 10) << "more than 10 % of the pixels differ from llvmpipe's";
    }
    EXPECT_LE(alphaDiffer, egl.renderer == os.renderer ? n / 200 : n / 10);  // RGBA8 read back whole
}

TEST(OffscreenContext, EglHardwareOnlyRefusesASoftwareDeviceOrDrawsOnHardware) {
    // hardwareOnly is the app's Auto rule: here (llvmpipe only) no device qualifies
    try {
        OffscreenContext ctx(64, 48, OffscreenContext::Kind::Egl, true);
        EXPECT_EQ(ctx.renderer().find("llvmpipe"), std::string::npos) << ctx.renderer();
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("software"), std::string::npos) << e.what();
    }
}

// GISFLUID_GL_FORWARD=1 (GlDispatch.h): OSG's calls go through a forwarding table set in
// libglapi for the EGL context; the image is the one drawn without it, pixel for pixel (one
// context, one rasteriser: only the path of the calls differs).
TEST(OffscreenContext, EglForcedForwardingDrawsTheSameImage) {
    const Drawn plain = draw(true);
    setenv("GISFLUID_GL_FORWARD", "1", 1);
    const Drawn forced = draw(true);
    unsetenv("GISFLUID_GL_FORWARD");
    if (plain.renderer.find("llvmpipe") != std::string::npos) {  // Mesa's EGL sets libglapi's table itself
        EXPECT_FALSE(plain.forwarded) << "a table without GISFLUID_GL_FORWARD on Mesa's EGL: " << plain.forwardedHow;
    }
    ASSERT_TRUE(forced.forwarded) << "GISFLUID_GL_FORWARD=1 installed no table";
    std::printf("forced: %s\n", forced.forwardedHow.c_str());
    ASSERT_EQ(plain.pixels.size(), forced.pixels.size());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < plain.pixels.size(); ++i) differ += plain.pixels[i] != forced.pixels[i];
    std::printf("%zu of %zu channel values differ with the forwarding table\n", differ, plain.pixels.size());
    EXPECT_EQ(differ, 0u);
}

// GISFLUID_EGL_CONFIG=1 (gpu/EglDevice.h): the context made with a config of its own, as on a
// driver without config-less contexts; it still draws into its own FBO, so the image is the
// config-less one's, pixel for pixel.
TEST(OffscreenContext, EglWithAConfigOfItsOwnDrawsTheSameImage) {
    const Drawn plain = draw(true);
    setenv("GISFLUID_EGL_CONFIG", "1", 1);
    const Drawn configured = draw(true);
    unsetenv("GISFLUID_EGL_CONFIG");
    EXPECT_FALSE(plain.withConfig) << "config-less contexts exist on Mesa's EGL";
    ASSERT_TRUE(configured.withConfig) << "GISFLUID_EGL_CONFIG=1 made a config-less context";
    ASSERT_EQ(plain.pixels.size(), configured.pixels.size());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < plain.pixels.size(); ++i) differ += plain.pixels[i] != configured.pixels[i];
    std::printf("%zu of %zu channel values differ with a config\n", differ, plain.pixels.size());
    EXPECT_EQ(differ, 0u);
}

namespace {
void* osmesaProc(const char* name) { return reinterpret_cast<void*>(OSMesaGetProcAddress(name)); }
}  // namespace

// On Mesa the linked calls reach an OSMesa context by themselves: nothing is installed unless
// forced; forced, the context's own entry points are found to dispatch through libglapi (a
// table of them would call itself), so the table is a copy of the context's; a makeCurrent of
// the context replaces it (Mesa sets its own) and apply() sets it again.
TEST(GlForwarding, OnMesaNothingUnlessForcedThenACopyThatApplyRestores) {
    OffscreenContext ctx(64, 48);
    GlForwarding f;
    EXPECT_EQ(f.install(osmesaProc, "OSMesaGetProcAddress", false), GlForwarding::Outcome::NotNeeded);
    EXPECT_FALSE(f.active());
    EXPECT_EQ(f.renderer(), ctx.renderer());
    ASSERT_EQ(f.install(osmesaProc, "OSMesaGetProcAddress", true), GlForwarding::Outcome::Forwarded) << f.reason();
    std::printf("forced: %s\n", f.how().c_str());
    EXPECT_TRUE(f.active());
    EXPECT_TRUE(f.current());
    EXPECT_NE(f.how().find("a copy of the context's own libglapi table"), std::string::npos) << f.how();
    EXPECT_EQ(linkedGlRenderer(), ctx.renderer());  // through the table
    EXPECT_FALSE(f.apply()) << "apply() set a table that was current already";
    ctx.makeCurrent();  // OSMesa sets the context's own table
    EXPECT_FALSE(f.current());
    EXPECT_TRUE(f.apply());
    EXPECT_TRUE(f.current());
    EXPECT_EQ(linkedGlRenderer(), ctx.renderer());
    f.release();
    EXPECT_FALSE(f.active());
    ctx.makeCurrent();
    EXPECT_EQ(linkedGlRenderer(), ctx.renderer());
}

namespace {
/// A GetProcAddress whose functions do not dispatch through libglapi, as another vendor's
/// (NVIDIA's) do not: the functions in the OSMesa context's own libglapi table, taken once.
void** g_ownTable = nullptr;
void* ownTableProc(const char* name) {
    static auto offset = reinterpret_cast<int (*)(const char*)>(dlsym(RTLD_DEFAULT, "_glapi_get_proc_offset"));
    const int i = offset ? offset(name) : -1;
    return i >= 0 && g_ownTable ? g_ownTable[i] : nullptr;
}
}  // namespace

// The other vendor's case: the context's entry points answer with libglapi's table set to
// no-ops, so the table holds them (by name, libglapi's index for each); OSG's calls (the linked
// glClear, glClearColor, glFinish) reach the context through it: the buffer is cleared to red.
TEST(GlForwarding, EntriesThatBypassLibglapiAreForwardedByName) {
    OffscreenContext ctx(64, 48);
    auto getDispatch = reinterpret_cast<void** (*)()>(dlsym(RTLD_DEFAULT, "_glapi_get_dispatch"));
    ASSERT_NE(getDispatch, nullptr);
    g_ownTable = getDispatch();
    GlForwarding f;
    ASSERT_EQ(f.install(ownTableProc, "the context's own functions", true), GlForwarding::Outcome::Forwarded)
        << f.reason();
    std::printf("forwarded: %s\n", f.how().c_str());
    EXPECT_NE(f.how().find(" entries from the context's own functions"), std::string::npos) << f.how();
    EXPECT_TRUE(f.current());
    EXPECT_EQ(linkedGlRenderer(), ctx.renderer());
    glClearColor(1.f, 0.f, 0.f, 1.f);
    glClear(GL_COLOR_BUFFER_BIT);
    ctx.finish();
    const unsigned char* p = ctx.pixels() + 4 * (24 * 64 + 32);
    EXPECT_EQ(int(p[0]), 255);
    EXPECT_EQ(int(p[1]), 0);
    EXPECT_EQ(int(p[2]), 0);
    EXPECT_TRUE(f.current()) << "the table was replaced during the calls";
    f.release();
    g_ownTable = nullptr;
}

// A GetProcAddress that finds nothing: the context's renderer cannot be checked, which is said
// (the window says it on stderr and the Hud), and no table is set.
TEST(GlForwarding, AGetProcAddressWithoutGlGetStringIsImpossibleWithAReason) {
    OffscreenContext ctx(64, 48);
    GlForwarding f;
    EXPECT_EQ(f.install([](const char*) -> void* { return nullptr; }, "nothing", true),
              GlForwarding::Outcome::Impossible);
    EXPECT_FALSE(f.active());
    EXPECT_NE(f.reason().find("nothing gives no glGetString"), std::string::npos) << f.reason();
    EXPECT_EQ(linkedGlRenderer(), ctx.renderer());  // the context's own table untouched
}
