#include "gisfluid/gpu/GlApi.h"

#include <string>

#include "gisfluid/gpu/ShaderSources.h"

namespace gisfluid::gpu {

void GlApi::load(GetProc getProc) {
#define GISFLUID_GL_LOAD(type, fn)                                                                 \
    fn = reinterpret_cast<type>(getProc("gl" #fn));                                                \
    if (!fn) throw GpuError("the OpenGL context has no gl" #fn " (an OpenGL 4.5 entry point)");
    GISFLUID_GL_FUNCTIONS(GISFLUID_GL_LOAD)
#undef GISFLUID_GL_LOAD
}

const char* shaderSource(const std::string& name) {
    for (const ShaderSource& s : embeddedShaders())
        if (name == s.name) return s.text;
    throw GpuError("GPU shader " + name + ": not among the embedded shaders (shaders/gpu)");
}

}  // namespace gisfluid::gpu
