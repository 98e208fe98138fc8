// The GL 4.5 compute context without a window, and the embedded shaders.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "gisfluid/gpu/ComputeContext.h"
#include "gisfluid/gpu/ComputeProgram.h"
#include "gisfluid/gpu/GpuScan.h"
#include "gisfluid/gpu/ShaderSources.h"

using namespace gisfluid::gpu;

TEST(GpuContext, IsOpenGl45WithARenderer) {
    ComputeContext ctx;
    EXPECT_FALSE(ctx.renderer().empty());
    GLint major = 0, minor = 0;
    ctx.gl().GetIntegerv(GL_MAJOR_VERSION, &major);
    ctx.gl().GetIntegerv(GL_MINOR_VERSION, &minor);
    EXPECT_GE(major * 10 + minor, 45) << ctx.version();
    // Auto: OSMesa unless an EGL device has a hardware renderer.
    const std::string r = ctx.renderer();
    if (r.find("llvmpipe") != std::string::npos) {
        EXPECT_STREQ(ctx.kind(), "osmesa");
    }
    // The passes bind SSBOs 0..19 (common.glsl), wcsph_forces.comp declares 12 of them.
    GLint bindings = 0, blocks = 0;
    ctx.gl().GetIntegerv(GL_MAX_SHADER_STORAGE_BUFFER_BINDINGS, &bindings);
    ctx.gl().GetIntegerv(GL_MAX_COMPUTE_SHADER_STORAGE_BLOCKS, &blocks);
    EXPECT_GE(bindings, 20);
    EXPECT_GE(blocks, 12);
}

TEST(GpuContext, EglAndOsMesaBothGiveA45Context) {
    for (ComputeContext::Kind kind : {ComputeContext::Kind::OsMesa, ComputeContext::Kind::Egl}) {
        ComputeContext ctx(kind);
        EXPECT_STREQ(ctx.kind(), kind == ComputeContext::Kind::Egl ? "egl" : "osmesa");
        EXPECT_NE(ctx.version().find("4.5"), std::string::npos) << ctx.version();
        // a pass runs on it: the scan of 300 ones is 0..299
        GpuBuffer b(ctx.gl());
        std::vector<unsigned> ones(300, 1u), got;
        b.upload(ones.data(), ones.size());
        GpuScan(ctx.gl()).run(b, 300);
        b.download(got, 300);
        for (unsigned i = 0; i < 300; ++i) ASSERT_EQ(got[i], i) << ctx.kind();
    }
}

TEST(GpuContext, ABadContextVariableIsRefusedByName) {
    setenv("GISFLUID_GPU_CONTEXT", "vulkan", 1);
    try {
        ComputeContext ctx;
        FAIL() << "GISFLUID_GPU_CONTEXT=vulkan was accepted";
    } catch (const GpuError& e) {
        EXPECT_NE(std::string(e.what()).find("GISFLUID_GPU_CONTEXT: 'vulkan'"), std::string::npos) << e.what();
    }
    unsetenv("GISFLUID_GPU_CONTEXT");
}

TEST(GpuContext, EveryEmbeddedPassCompiles) {
    ComputeContext ctx;
    int passes = 0;
    for (const ShaderSource& s : embeddedShaders()) {
        const std::string name = s.name;
        if (name.size() < 5 || name.substr(name.size() - 5) != ".comp") continue;
        EXPECT_NO_THROW(ComputeProgram(ctx.gl(), name)) << name;
        ++passes;
    }
    EXPECT_GE(passes, 5);
    EXPECT_THROW(shaderSource("no_such_pass.comp"), GpuError);
}

TEST(GpuContext, ACompileErrorNamesTheFileAndLine) {
    ComputeContext ctx;
    const std::string broken = "layout(local_size_x = 64) in;\nvoid main() {\n  undeclared = 1;\n}\n";
    try {
        ComputeProgram p(ctx.gl(), "broken.comp", broken);
        FAIL() << "a broken shader compiled";
    } catch (const GpuError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("broken.comp does not compile"), std::string::npos) << what;
        // Mesa writes "0:3(3): error: `undeclared' undeclared": line 3 of the pass.
        EXPECT_NE(what.find(":3("), std::string::npos) << what;
        EXPECT_NE(what.find("undeclared"), std::string::npos) << what;
    }
}

TEST(GpuContext, AMissingUniformIsAnError) {
    ComputeContext ctx;
    ComputeProgram p(ctx.gl(), "scan_add.comp");
    EXPECT_NO_THROW(p.uniform("count"));
    EXPECT_THROW(p.uniform("no_such_uniform"), GpuError);
}
