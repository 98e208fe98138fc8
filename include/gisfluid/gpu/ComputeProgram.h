#pragma once
/// @file ComputeProgram.h
/// One compute pass: a GLSL compute shader from shaders/gpu, compiled with the shared
/// common.glsl in front of it. A compile or link failure throws GpuError naming the file, with
/// the driver's log, whose line numbers are the pass's own (from 1) or, from 10001 on,
/// common.glsl's (10001 is its line 1) or, from 20001 on, a file the pass includes with a line
/// `#include "file.glsl"` (GLSL has none; ComputeProgram expands it from the embedded files).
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
    ~ComputeProgram();
    ComputeProgram(ComputeProgram&& o) noexcept { *this = std::move(o); }
    ComputeProgram& operator=(ComputeProgram&& o) noexcept;
    ComputeProgram(const ComputeProgram&) = delete;
    ComputeProgram& operator=(const ComputeProgram&) = delete;

    GLuint id() const { return m_id; }
    const std::string& name() const { return m_name; }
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

private:
    const GlApi* m_gl = nullptr;
    GLuint m_id = 0;
    std::string m_name;
};

}  // namespace gisfluid::gpu
