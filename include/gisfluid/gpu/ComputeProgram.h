#pragma once
/// @file ComputeProgram.h
/// One compute pass: a GLSL compute shader from shaders/gpu, compiled with the shared
/// common.glsl in front of it. A compile or link failure throws GpuError naming the file, with
/// the driver's log, whose line numbers are the pass's own (from 1) or, from 10001 on,
/// common.glsl's (10001 is its line 1) or, from 20001 on, a file the pass includes with a line
/// `#include "file.glsl"` (GLSL has none; ComputeProgram expands it from the embedded files).
/// A linked pass with more active shader storage blocks than GL_MAX_COMPUTE_SHADER_STORAGE_BLOCKS,
/// or a block bound at or over GL_MAX_SHADER_STORAGE_BUFFER_BINDINGS, throws GpuError naming
/// the pass, the count or binding, and the limit. run() reports to the context's GpuProfiler.
#include <string>

#include "gisfluid/gpu/GlApi.h"

namespace gisfluid::gpu {

class ComputeProgram {
public:
    ComputeProgram() = default;
    /// The embedded pass `name` (e.g. "density.comp").
    ComputeProgram(const GlApi& gl, const std::string& name);
    /// A pass from text (tests; `name` only labels the messages).
    ComputeProgram(const GlApi& gl, const std::string& name, const std::string& text);
    /// The whole text the driver compiles for a pass's GLSL: `#version 450 core`, common.glsl
    /// (from line 10001), then the pass (from line 1) with each `#include "file.glsl"` line
    /// replaced by that embedded file (from line 20001). Both constructors compile exactly this,
    /// and gisfluid-shader-source prints it for glslangValidator (test gpu.shaders_glslang).
    static std::string assemble(const std::string& passText);
    /// assemble() of the embedded pass `name`; throws GpuError naming it when there is none.
    static std::string assembledSource(const std::string& name);
    ~ComputeProgram();
    ComputeProgram(ComputeProgram&& o) noexcept { *this = std::move(o); }
    ComputeProgram& operator=(ComputeProgram&& o) noexcept;
    ComputeProgram(const ComputeProgram&) = delete;
    ComputeProgram& operator=(const ComputeProgram&) = delete;

    GLuint id() const { return m_id; }
    const std::string& name() const { return m_name; }
    /// The name the profiler sums this pass's time under: name(), unless timeAs() gave another
    /// (a pass that serves several callers, e.g. the scan: "scan_blocks.comp (grid)").
    const std::string& timedName() const { return m_timedName.empty() ? m_name : m_timedName; }
    void timeAs(std::string label) { m_timedName = std::move(label); }
    /// The uniform's location; throws GpuError naming the pass when the shader has none (a
    /// misspelt or optimised-away uniform would otherwise be set silently nowhere).
    GLint uniform(const char* name) const;
    void set(const char* name, int v) const;
    void set(const char* name, unsigned v) const;
    void set(const char* name, float v) const;
    void set(const char* name, float x, float y, float z) const;
    /// glUseProgram, then ceil(invocations / localSize) groups, then a storage barrier so the
    /// next pass sees what this one wrote.
    void run(unsigned invocations, unsigned localSize = 128) const;

    /// The linked pass's active shader storage blocks (GL_ACTIVE_RESOURCES of
    /// GL_SHADER_STORAGE_BLOCK), the largest GL_BUFFER_BINDING among them (-1: none), and its
    /// work group's invocations (the product of GL_COMPUTE_WORK_GROUP_SIZE).
    int storageBlocks() const { return m_storageBlocks; }
    int largestBinding() const { return m_largestBinding; }
    unsigned localSize() const { return m_localSize; }

private:
    void readResources();
    const GlApi* m_gl = nullptr;
    GLuint m_id = 0;
    std::string m_name, m_timedName;
    int m_storageBlocks = 0, m_largestBinding = -1;
    unsigned m_localSize = 0;
};

}  // namespace gisfluid::gpu
