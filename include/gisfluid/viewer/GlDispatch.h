#pragma once
/// @file GlDispatch.h
/// OSG's direct GL 1.x calls (glDrawArrays, glClear, glGetString, ...) bind to libOSMesa's
/// exports (-lOSMesa goes ahead of the OSG libraries, so that an OSMesa context gets them). Those
/// exports dispatch through Mesa's libglapi per-thread table. Mesa's own GLX, EGL and OSMesa set
/// that table when their context is made current; another vendor's (NVIDIA's GLX or EGL, through
/// glvnd's libGLdispatch) never does, and OSG's calls would then reach no context.
/// GlForwarding makes them reach the current context: with the context current, it compares
/// GL_RENDERER as the linked glGetString sees it with the context's own glGetString (its
/// GetProcAddress); when they differ it sets a libglapi table of the context's own entry points.
///
/// A table of GetProcAddress entries is only safe when those entries do not dispatch through
/// libglapi themselves: behind glvnd, Mesa's vendor libraries hand glvnd libglapi's own stubs, so
/// such a table would call itself for ever. This is probed first: with libglapi's table set to
/// no-ops, the context's own glGetString must still answer. Where it does not (Mesa: libglapi
/// already is that context's), forwarding is only ever forced (GISFLUID_GL_FORWARD=1, a test
/// switch) and the table is a copy of the one the context set in libglapi, so that OSG's calls
/// still go through a table of ours (installed, re-applied each frame) to the same functions.
#include <string>

namespace gisfluid::viewer {

/// A GL context's GetProcAddress (eglGetProcAddress, glXGetProcAddressARB) as a plain function.
using GlProcAddress = void* (*)(const char* name);

/// GISFLUID_GL_FORWARD=1: install the forwarding table even where the renderers match (tests).
bool glForwardingForced();
/// GL_RENDERER as the linked glGetString (OSG's) sees it in the current context ("" for none).
std::string linkedGlRenderer();

class GlForwarding {
public:
    enum class Outcome {
        NotNeeded,   ///< the linked entry points reach the context already; no table
        Forwarded,   ///< a table is set in libglapi for this thread (how() says which)
        Impossible,  ///< they do not reach it and cannot be made to (reason())
    };
    GlForwarding() = default;
    ~GlForwarding() { release(); }
    GlForwarding(const GlForwarding&) = delete;
    GlForwarding& operator=(const GlForwarding&) = delete;

    /// With the context current on this thread: its GetProcAddress @p proc (its glGetString's
    /// GL_RENDERER is compared with the linked one's) and a name for it in messages (@p procName,
    /// e.g. "eglGetProcAddress"). @p force installs a table when the renderers match.
    Outcome install(GlProcAddress proc, const char* procName, bool force);
    Outcome outcome() const { return m_outcome; }
    /// Forwarded: what the table holds, e.g. "1668 of 1924 entries from glXGetProcAddressARB".
    const std::string& how() const { return m_how; }
    /// Impossible: why (libglapi absent; the linked calls still reach another renderer).
    const std::string& reason() const { return m_reason; }
    /// GL_RENDERER of the context (its own glGetString).
    const std::string& renderer() const { return m_renderer; }
    bool active() const { return m_table != nullptr; }
    /// Forwarded: the table set again for this thread (libglapi's table is per thread, and a
    /// Mesa context made current on it sets its own). @return true when another had replaced it
    bool apply();
    /// Forwarded: the table is libglapi's current one on this thread.
    bool current() const;
    /// The table removed (libglapi's no-op table where it was current) and freed.
    void release();

private:
    Outcome m_outcome = Outcome::NotNeeded;
    std::string m_how, m_reason, m_renderer;
    void** m_table = nullptr;
};

}  // namespace gisfluid::viewer
