#pragma once
/// @file GlApi.h
/// The OpenGL 4.5 entry points the compute passes call, loaded at run time from the context's
/// GetProcAddress (OSMesa here, EGL where a GPU is present): libOSMesa exports only the GL 1.x
/// symbols, and a table keeps the library free of a loader dependency. Calls read gl.DispatchCompute(...).
#include <GL/glcorearb.h>

#include <stdexcept>
#include <string>

namespace gisfluid::gpu {

/// A GPU-path failure: no 4.5 context, a shader that does not compile, a missing entry point.
class GpuError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

#define GISFLUID_GL_FUNCTIONS(X)                                    \
    X(PFNGLGETSTRINGPROC, GetString)                                \
    X(PFNGLGETINTEGERVPROC, GetIntegerv)                            \
    X(PFNGLGETINTEGERI_VPROC, GetIntegeri_v)                        \
    X(PFNGLGETERRORPROC, GetError)                                  \
    X(PFNGLFINISHPROC, Finish)                                      \
    X(PFNGLCREATESHADERPROC, CreateShader)                          \
    X(PFNGLSHADERSOURCEPROC, ShaderSource)                          \
    X(PFNGLCOMPILESHADERPROC, CompileShader)                        \
    X(PFNGLGETSHADERIVPROC, GetShaderiv)                            \
    X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog)                  \
    X(PFNGLDELETESHADERPROC, DeleteShader)                          \
    X(PFNGLGETATTACHEDSHADERSPROC, GetAttachedShaders)              \
    X(PFNGLGETSHADERSOURCEPROC, GetShaderSource)                    \
    X(PFNGLCREATEPROGRAMPROC, CreateProgram)                        \
    X(PFNGLATTACHSHADERPROC, AttachShader)                          \
    X(PFNGLLINKPROGRAMPROC, LinkProgram)                            \
    X(PFNGLGETPROGRAMIVPROC, GetProgramiv)                          \
    X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog)                \
    X(PFNGLDELETEPROGRAMPROC, DeleteProgram)                        \
    X(PFNGLUSEPROGRAMPROC, UseProgram)                              \
    X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)              \
    X(PFNGLPROGRAMUNIFORM1IPROC, ProgramUniform1i)                  \
    X(PFNGLPROGRAMUNIFORM1UIPROC, ProgramUniform1ui)                \
    X(PFNGLPROGRAMUNIFORM1FPROC, ProgramUniform1f)                  \
    X(PFNGLPROGRAMUNIFORM3FPROC, ProgramUniform3f)                  \
    X(PFNGLCREATEBUFFERSPROC, CreateBuffers)                        \
    X(PFNGLDELETEBUFFERSPROC, DeleteBuffers)                        \
    X(PFNGLNAMEDBUFFERDATAPROC, NamedBufferData)                    \
    X(PFNGLNAMEDBUFFERSUBDATAPROC, NamedBufferSubData)              \
    X(PFNGLGETNAMEDBUFFERSUBDATAPROC, GetNamedBufferSubData)        \
    X(PFNGLCLEARNAMEDBUFFERDATAPROC, ClearNamedBufferData)          \
    X(PFNGLCOPYNAMEDBUFFERSUBDATAPROC, CopyNamedBufferSubData)      \
    X(PFNGLBINDBUFFERBASEPROC, BindBufferBase)                      \
    X(PFNGLDISPATCHCOMPUTEPROC, DispatchCompute)                    \
    X(PFNGLMEMORYBARRIERPROC, MemoryBarrier)                        \
    X(PFNGLGETPROGRAMINTERFACEIVPROC, GetProgramInterfaceiv)        \
    X(PFNGLGETPROGRAMRESOURCEIVPROC, GetProgramResourceiv)          \
    X(PFNGLGENQUERIESPROC, GenQueries)                              \
    X(PFNGLDELETEQUERIESPROC, DeleteQueries)                        \
    X(PFNGLQUERYCOUNTERPROC, QueryCounter)                          \
    X(PFNGLGETQUERYIVPROC, GetQueryiv)                              \
    X(PFNGLGETQUERYOBJECTUI64VPROC, GetQueryObjectui64v)

class GpuProfiler;

struct GlApi {
#define GISFLUID_GL_DECLARE(type, name) type name = nullptr;
    GISFLUID_GL_FUNCTIONS(GISFLUID_GL_DECLARE)
#undef GISFLUID_GL_DECLARE
    /// The context's pass profiler (ComputeContext::profiler()), which ComputeProgram::run and
    /// the timed copies report to when it is enabled; null for a table with no context's
    /// profiler. Kept here because the passes hold the table, not the context.
    GpuProfiler* profiler = nullptr;

    using GetProc = void (*(*)(const char*))();
    /// Loads every entry point through getProc ("gl" + name); throws GpuError naming the first
    /// that the context does not have.
    void load(GetProc getProc);
};

}  // namespace gisfluid::gpu
