#include "gisfluid/gpu/ComputeProgram.h"

#include <algorithm>
#include <vector>

#include "gisfluid/gpu/GpuProfiler.h"
#include "gisfluid/gpu/ShaderSources.h"

namespace gisfluid::gpu {
namespace {

/// common.glsl's line L reads as this + L - 1 in the driver's log, an included file's as
/// kIncludeFirstLine + L - 1.
constexpr int kCommonFirstLine = 10001;
constexpr int kIncludeFirstLine = 20001;

/// The pass with each line `#include "file.glsl"` replaced by that embedded file (GLSL has no
/// include), numbered from kIncludeFirstLine, the pass's own numbering restored after it.
std::string expandIncludes(const std::string& text) {
    std::string out;
    std::size_t at = 0;
    int line = 1;
    while (at < text.size()) {
        std::size_t end = text.find('\n', at);
        if (end == std::string::npos) end = text.size();
        const std::string l = text.substr(at, end - at);
        const std::string tag = "#include \"";
        if (l.rfind(tag, 0) == 0 && l.find('"', tag.size()) != std::string::npos) {
            const std::string file = l.substr(tag.size(), l.find('"', tag.size()) - tag.size());
            out += "#line " + std::to_string(kIncludeFirstLine) + "\n" + shaderSource(file) + "\n#line " +
                   std::to_string(line + 1) + "\n";
        } else {
            out += l + "\n";
        }
        at = end + 1;
        ++line;
    }
    return out;
}

/// The info log of a shader (GetShaderiv, GetShaderInfoLog) or a program (the Program pair).
template <class GetIv, class GetLog>
std::string infoLog(GLuint id, GetIv getIv, GetLog getLog) {
    GLint n = 0;
    getIv(id, GL_INFO_LOG_LENGTH, &n);
    std::vector<char> log(std::size_t(std::max(n, 1)), '\0');
    getLog(id, GLsizei(log.size()), nullptr, log.data());
    return log.data();
}

}  // namespace

ComputeProgram::ComputeProgram(const GlApi& gl, const std::string& name)
    : ComputeProgram(gl, name, shaderSource(name)) {}

std::string ComputeProgram::assemble(const std::string& passText) {
    // The version line first, then common.glsl numbered from kCommonFirstLine and the pass from
    // 1, so the driver's line references point into the files as they are on disk (Mesa does
    // not keep #line's source-string number apart consistently, so the lines alone tell them
    // apart).
    return "#version 450 core\n#line " + std::to_string(kCommonFirstLine) + "\n" + shaderSource("common.glsl") +
           "\n#line 1\n" + expandIncludes(passText);
}

std::string ComputeProgram::assembledSource(const std::string& name) { return assemble(shaderSource(name)); }

ComputeProgram::ComputeProgram(const GlApi& gl, const std::string& name, const std::string& text)
    : m_gl(&gl), m_name(name) {
    const std::string source = assemble(text);
    const char* part = source.c_str();
    const GLuint shader = gl.CreateShader(GL_COMPUTE_SHADER);
    gl.ShaderSource(shader, 1, &part, nullptr);
    gl.CompileShader(shader);
    GLint ok = 0;
    gl.GetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        const std::string log = infoLog(shader, gl.GetShaderiv, gl.GetShaderInfoLog);
        gl.DeleteShader(shader);
        throw GpuError("GPU shader " + name + " does not compile (in the log, line L is line L of " + name +
                       ", line " + std::to_string(kCommonFirstLine - 1) + " + L line L of common.glsl, line " +
                       std::to_string(kIncludeFirstLine - 1) + " + L line L of its #include):\n" + log);
    }
    m_id = gl.CreateProgram();
    gl.AttachShader(m_id, shader);
    gl.LinkProgram(m_id);
    gl.DeleteShader(shader);  // flagged; freed with the program
    gl.GetProgramiv(m_id, GL_LINK_STATUS, &ok);
    if (!ok) {
        const std::string log = infoLog(m_id, gl.GetProgramiv, gl.GetProgramInfoLog);
        gl.DeleteProgram(m_id);
        m_id = 0;
        throw GpuError("GPU shader " + name + " does not link:\n" + log);
    }
    readResources();
}

void ComputeProgram::readResources() {
    const GlApi& gl = *m_gl;
    GLint size[3] = {0, 0, 0};
    gl.GetProgramiv(m_id, GL_COMPUTE_WORK_GROUP_SIZE, size);
    m_localSize = unsigned(size[0]) * unsigned(size[1]) * unsigned(size[2]);
    // The storage blocks the linked pass uses, and their bindings, against this context's
    // limits: llvmpipe allows more than some drivers, and a pass over a limit would otherwise
    // fail (or bind nothing) only on the machine that has the smaller one.
    GLint blocks = 0, maxBlocks = 0, maxBindings = 0;
    gl.GetProgramInterfaceiv(m_id, GL_SHADER_STORAGE_BLOCK, GL_ACTIVE_RESOURCES, &blocks);
    gl.GetIntegerv(GL_MAX_COMPUTE_SHADER_STORAGE_BLOCKS, &maxBlocks);
    gl.GetIntegerv(GL_MAX_SHADER_STORAGE_BUFFER_BINDINGS, &maxBindings);
    m_storageBlocks = blocks;
    m_largestBinding = -1;
    std::string over;
    for (GLint i = 0; i < blocks; ++i) {
        const GLenum prop = GL_BUFFER_BINDING;
        GLint binding = -1;
        gl.GetProgramResourceiv(m_id, GL_SHADER_STORAGE_BLOCK, GLuint(i), 1, &prop, 1, nullptr, &binding);
        m_largestBinding = std::max(m_largestBinding, int(binding));
        if (binding >= maxBindings) over += (over.empty() ? "" : ", ") + std::to_string(binding);
    }
    if (blocks > maxBlocks || !over.empty()) {
        gl.DeleteProgram(m_id);
        m_id = 0;
        throw GpuError("GPU shader " + m_name + ": " +
                       (blocks > maxBlocks ? std::to_string(blocks) + " shader storage blocks, over the context's " +
                                                 std::to_string(maxBlocks) + " (GL_MAX_COMPUTE_SHADER_STORAGE_BLOCKS)"
                                           : std::string()) +
                       (blocks > maxBlocks && !over.empty() ? "; " : "") +
                       (!over.empty() ? "binding " + over + " at or over the context's " + std::to_string(maxBindings) +
                                            " (GL_MAX_SHADER_STORAGE_BUFFER_BINDINGS)"
                                      : std::string()));
    }
}

ComputeProgram::~ComputeProgram() {
    if (m_id) m_gl->DeleteProgram(m_id);
}

ComputeProgram& ComputeProgram::operator=(ComputeProgram&& o) noexcept {
    if (this != &o) {
        if (m_id) m_gl->DeleteProgram(m_id);
        m_gl = o.m_gl;
        m_id = o.m_id;
        m_name = std::move(o.m_name);
        m_timedName = std::move(o.m_timedName);
        m_storageBlocks = o.m_storageBlocks;
        m_largestBinding = o.m_largestBinding;
        m_localSize = o.m_localSize;
        o.m_id = 0;
    }
    return *this;
}

GLint ComputeProgram::uniform(const char* name) const {
    const GLint loc = m_gl->GetUniformLocation(m_id, name);
    if (loc < 0) throw GpuError("GPU shader " + m_name + " has no uniform " + name);
    return loc;
}

void ComputeProgram::set(const char* name, int v) const { m_gl->ProgramUniform1i(m_id, uniform(name), v); }
void ComputeProgram::set(const char* name, unsigned v) const { m_gl->ProgramUniform1ui(m_id, uniform(name), v); }
void ComputeProgram::set(const char* name, float v) const { m_gl->ProgramUniform1f(m_id, uniform(name), v); }
void ComputeProgram::set(const char* name, float x, float y, float z) const {
    m_gl->ProgramUniform3f(m_id, uniform(name), x, y, z);
}

void ComputeProgram::run(unsigned invocations, unsigned localSize) const {
    if (invocations == 0) return;
    // GL promises 65535 groups per dimension: beyond that the groups fold into y, and the
    // shaders' globalIndex() (common.glsl) unfolds them.
    const unsigned groups = (invocations + localSize - 1) / localSize;
    const unsigned gx = std::min(groups, 65535u), gy = (groups + gx - 1) / gx;
    const GpuProfiler::Scope timed(m_gl->profiler, timedName().c_str());  // nothing when the profiler is off
    m_gl->UseProgram(m_id);
    m_gl->DispatchCompute(gx, gy, 1);
    m_gl->MemoryBarrier(GL_SHADER_STORAGE_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
}

}  // namespace gisfluid::gpu
