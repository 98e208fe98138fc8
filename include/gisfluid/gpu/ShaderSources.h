#pragma once
/// @file ShaderSources.h
/// The GLSL of shaders/gpu, compiled into the library at build time (cmake/EmbedShaders.cmake).
#include <string>
#include <vector>

namespace gisfluid::gpu {

struct ShaderSource {
    const char* name;  ///< file name in shaders/gpu, e.g. "density.comp"
    const char* text;
};

/// Every embedded file, sorted by name.
const std::vector<ShaderSource>& embeddedShaders();

/// The text of shaders/gpu/<name>; throws GpuError naming the file when there is none.
const char* shaderSource(const std::string& name);

}  // namespace gisfluid::gpu
