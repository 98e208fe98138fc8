// The GL 4.5 compute context without a window, and the embedded shaders.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <map>
#include <regex>
#include <sstream>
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

TEST(GpuContext, EglWithAConfigOfItsOwnRunsThePasses) {
    // the way for a driver without config-less contexts (GISFLUID_EGL_CONFIG=1 forces it here):
    // a chosen config, surfaceless or on a 1 x 1 pbuffer; made current again after another context
    setenv("GISFLUID_EGL_CONFIG", "1", 1);
    {
        ComputeContext ctx(ComputeContext::Kind::Egl);
        ComputeContext other(ComputeContext::Kind::OsMesa);  // current now
        ctx.makeCurrent();
        EXPECT_STREQ(ctx.kind(), "egl");
        GpuBuffer b(ctx.gl());
        std::vector<unsigned> ones(300, 1u), got;
        b.upload(ones.data(), ones.size());
        GpuScan(ctx.gl()).run(b, 300);
        b.download(got, 300);
        for (unsigned i = 0; i < 300; ++i) ASSERT_EQ(got[i], i);
    }
    unsetenv("GISFLUID_EGL_CONFIG");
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

TEST(GpuContext, TheDriverCompilesTheAssembledTextTheReferenceCompilerChecks) {
    // gpu.shaders_glslang checks ComputeProgram::assembledSource through gisfluid-shader-source;
    // the text the driver holds for each linked pass must be that text, or the check would
    // cover something other than what runs.
    ComputeContext ctx;
    const GlApi& gl = ctx.gl();
    int passes = 0;
    for (const ShaderSource& s : embeddedShaders()) {
        const std::string name = s.name;
        if (name.size() < 5 || name.substr(name.size() - 5) != ".comp") continue;
        const ComputeProgram p(gl, name);
        GLsizei attached = 0;
        GLuint shader = 0;
        gl.GetAttachedShaders(p.id(), 1, &attached, &shader);
        ASSERT_EQ(attached, 1) << name;
        GLint length = 0;  // with its terminating NUL
        gl.GetShaderiv(shader, GL_SHADER_SOURCE_LENGTH, &length);
        ASSERT_GT(length, 1) << name;
        std::string text(std::size_t(length), '\0');
        GLsizei written = 0;
        gl.GetShaderSource(shader, length, &written, text.data());
        text.resize(std::size_t(written));
        EXPECT_EQ(text, ComputeProgram::assembledSource(name)) << name;
        ++passes;
    }
    EXPECT_GE(passes, 30);
    EXPECT_THROW(ComputeProgram::assembledSource("no_such_pass.comp"), GpuError);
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

namespace {

/// Bytes of the `shared` variables a pass declares (its own lines, its #include files and
/// common.glsl), each vec3 counted as 16 (the layout of shared memory is the driver's; 16 is
/// the most a vec3 takes). A `shared` line this does not understand fails the test.
std::size_t sharedBytes(const std::string& pass) {
    std::vector<std::string> files = {pass, "common.glsl"};
    std::size_t total = 0;
    for (std::size_t f = 0; f < files.size(); ++f) {
        std::istringstream text(shaderSource(files[f]));
        std::string line;
        while (std::getline(text, line)) {
            const std::size_t first = line.find_first_not_of(" \t");
            if (first == std::string::npos) continue;
            line = line.substr(first);
            const std::string inc = "#include \"";
            if (line.rfind(inc, 0) == 0) {
                files.push_back(line.substr(inc.size(), line.find('"', inc.size()) - inc.size()));
                continue;
            }
            if (line.rfind("shared ", 0) != 0) continue;
            static const std::regex decl(R"(shared\s+(\w+)\s+\w+\s*(\[\s*(\d+)\s*\])?\s*;.*)");
            std::smatch m;
            if (!std::regex_match(line, m, decl)) {
                ADD_FAILURE() << files[f] << ": a shared declaration the test cannot size: " << line;
                continue;
            }
            static const std::map<std::string, std::size_t> size = {
                {"float", 4}, {"int", 4}, {"uint", 4}, {"vec2", 8}, {"ivec2", 8}, {"uvec2", 8},
                {"vec3", 16}, {"ivec3", 16}, {"uvec3", 16}, {"vec4", 16}, {"ivec4", 16}, {"uvec4", 16}};
            const auto s = size.find(m[1].str());
            if (s == size.end()) {
                ADD_FAILURE() << files[f] << ": shared of type " << m[1].str() << " (not sized by the test)";
                continue;
            }
            total += s->second * (m[3].matched ? std::stoul(m[3].str()) : 1ul);
        }
    }
    return total;
}

}  // namespace

TEST(GpuContext, EveryPassFitsTheStorageBlockAndWorkGroupLimitsOfEveryDriver) {
    // llvmpipe allows more than the GL's minimums; a pass over NVIDIA's or Mesa's hardware
    // limits would fail only there. Per compute stage: at most 16 active storage blocks
    // (NVIDIA's and Mesa's limit; the GL's minimum is 8), the GL 4.5 minimums of 1024
    // invocations a work group and 32768 bytes of shared memory.
    ComputeContext ctx;
    GLint maxBlocks = 0, maxBindings = 0, maxInvocations = 0, maxShared = 0;
    ctx.gl().GetIntegerv(GL_MAX_COMPUTE_SHADER_STORAGE_BLOCKS, &maxBlocks);
    ctx.gl().GetIntegerv(GL_MAX_SHADER_STORAGE_BUFFER_BINDINGS, &maxBindings);
    ctx.gl().GetIntegerv(GL_MAX_COMPUTE_WORK_GROUP_INVOCATIONS, &maxInvocations);
    ctx.gl().GetIntegerv(GL_MAX_COMPUTE_SHARED_MEMORY_SIZE, &maxShared);
    std::printf("%s: %d storage blocks a compute pass, %d bindings, %d invocations a group, %d bytes shared\n",
                ctx.renderer().c_str(), maxBlocks, maxBindings, maxInvocations, maxShared);
    EXPECT_GE(maxInvocations, 1024);
    EXPECT_GE(maxShared, 32768);
    std::string mostBlocks, highestBinding, mostShared;
    int blocks = -1, binding = -1, passes = 0;
    unsigned invocations = 0;
    std::size_t shared = 0;
    for (const ShaderSource& s : embeddedShaders()) {
        const std::string name = s.name;
        if (name.size() < 5 || name.substr(name.size() - 5) != ".comp") continue;
        ++passes;
        const ComputeProgram p(ctx.gl(), name);
        EXPECT_LE(p.storageBlocks(), 16) << name;
        EXPECT_LT(p.largestBinding(), maxBindings) << name;
        EXPECT_GE(p.storageBlocks(), 1) << name << ": a pass that writes no buffer";
        EXPECT_GT(p.localSize(), 0u) << name;
        EXPECT_LE(p.localSize(), 1024u) << name;
        const std::size_t bytes = sharedBytes(name);
        EXPECT_LE(bytes, 32768u) << name;
        if (p.storageBlocks() > blocks) blocks = p.storageBlocks(), mostBlocks = name;
        if (p.largestBinding() > binding) binding = p.largestBinding(), highestBinding = name;
        if (bytes > shared) shared = bytes, mostShared = name;
        invocations = std::max(invocations, p.localSize());
    }
    EXPECT_GE(passes, 30);
    std::printf("%d passes: most storage blocks %d (%s), highest binding %d (%s), most shared memory %zu bytes (%s), "
                "largest work group %u invocations\n",
                passes, blocks, mostBlocks.c_str(), binding, highestBinding.c_str(), shared, mostShared.c_str(),
                invocations);
    // the shared-memory count sees the passes that use it
    EXPECT_EQ(sharedBytes("scan_blocks.comp"), 256u * 4u);
    EXPECT_EQ(sharedBytes("step_max.comp"), 128u * 16u);
}

TEST(GpuContext, APassOverTheContextsStorageBlockLimitIsRefusedByName) {
    // one more block than the context allows a compute pass, each written: refused with the
    // pass's name (by the driver's linker or, where it lets it through, by ComputeProgram)
    ComputeContext ctx;
    GLint maxBlocks = 0;
    ctx.gl().GetIntegerv(GL_MAX_COMPUTE_SHADER_STORAGE_BLOCKS, &maxBlocks);
    std::string text = "layout(local_size_x = 64) in;\n";
    for (int b = 0; b <= maxBlocks; ++b)
        text += "layout(std430, binding = " + std::to_string(b) + ") buffer B" + std::to_string(b) + " { uint v" +
                std::to_string(b) + "[]; };\n";
    text += "void main() {\n";
    for (int b = 0; b <= maxBlocks; ++b) text += "  v" + std::to_string(b) + "[gl_GlobalInvocationID.x] = 1u;\n";
    text += "}\n";
    try {
        ComputeProgram p(ctx.gl(), "too_many_blocks.comp", text);
        FAIL() << "a pass of " << maxBlocks + 1 << " storage blocks was accepted";
    } catch (const GpuError& e) {
        const std::string what = e.what();
        std::printf("%s\n", what.c_str());
        EXPECT_NE(what.find("too_many_blocks.comp"), std::string::npos) << what;
    }
    // at the limit: accepted, and counted
    std::string fits = "layout(local_size_x = 64) in;\n";
    for (int b = 0; b < maxBlocks; ++b)
        fits += "layout(std430, binding = " + std::to_string(b) + ") buffer B" + std::to_string(b) + " { uint v" +
                std::to_string(b) + "[]; };\n";
    fits += "void main() {\n";
    for (int b = 0; b < maxBlocks; ++b) fits += "  v" + std::to_string(b) + "[gl_GlobalInvocationID.x] = 1u;\n";
    fits += "}\n";
    const ComputeProgram p(ctx.gl(), "at_the_limit.comp", fits);
    EXPECT_EQ(p.storageBlocks(), maxBlocks);
    EXPECT_EQ(p.largestBinding(), maxBlocks - 1);
    EXPECT_EQ(p.localSize(), 64u);
}
