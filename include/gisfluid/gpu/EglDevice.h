#pragma once
/// @file EglDevice.h
/// A GL context on an EGL device, with no window and no display server
/// (EGL_EXT_device_enumeration, EGL_EXT_platform_device): the one way ComputeContext (the
/// passes' 4.5 core context) and the viewer's OffscreenContext (the images' compatibility
/// context) open one. Each device in turn: its display, then a context with no config and no
/// surface (EGL_KHR_no_config_context, EGL_KHR_surfaceless_context); where a driver has no
/// config-less contexts, a config of its own, surfaceless or, if it cannot go surfaceless
/// either, on a 1 x 1 pbuffer. GISFLUID_EGL_CONFIG=1 takes the config way (its tests).
/// Header only: the viewer links no gpu code (SoftwareRenderer.h).
#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "gisfluid/gpu/SoftwareRenderer.h"

namespace gisfluid::gpu {

/// eglGetError() as "0x3003".
inline std::string eglErrorCode() {
    char code[16];
    std::snprintf(code, sizeof(code), "0x%04x", unsigned(eglGetError()));
    return code;
}

/// What openEglDeviceContext made: the display it initialised, the context (current on return),
/// the config it took (null: config-less) and the pbuffer it needed (EGL_NO_SURFACE: none).
struct EglDeviceContext {
    EGLDisplay display = EGL_NO_DISPLAY;
    EGLContext context = EGL_NO_CONTEXT;
    EGLConfig config = nullptr;
    EGLSurface surface = EGL_NO_SURFACE;
    std::string renderer;  ///< the context's GL_RENDERER
};

/// Whether GISFLUID_EGL_CONFIG=1 asks for a config of its own even where config-less contexts work.
inline bool eglConfigForced() {
    const char* v = std::getenv("GISFLUID_EGL_CONFIG");
    return v && std::string(v) == "1";
}

/// Makes `ctx` (made with `config`, null for none) current on `display`: surfaceless, else on a
/// new 1 x 1 pbuffer of `config`, which `surface` then holds. @return whether it is current
inline bool makeEglContextCurrent(EGLDisplay display, EGLConfig config, EGLContext ctx, EGLSurface& surface) {
    surface = EGL_NO_SURFACE;
    if (ctx == EGL_NO_CONTEXT) return false;
    if (eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx)) return true;
    if (!config) return false;
    const EGLint size[] = {EGL_WIDTH, 1, EGL_HEIGHT, 1, EGL_NONE};
    surface = eglCreatePbufferSurface(display, config, size);
    if (surface != EGL_NO_SURFACE && eglMakeCurrent(display, surface, surface, ctx)) return true;
    if (surface != EGL_NO_SURFACE) eglDestroySurface(display, surface);
    surface = EGL_NO_SURFACE;
    return false;
}

/// Releases and destroys what openEglDeviceContext made (the display terminated when ownsDisplay).
inline void closeEglDeviceContext(EglDeviceContext& c, bool ownsDisplay = true) {
    if (c.display == EGL_NO_DISPLAY) return;
    if (eglGetCurrentContext() == c.context) eglMakeCurrent(c.display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (c.context != EGL_NO_CONTEXT) eglDestroyContext(c.display, c.context);
    if (c.surface != EGL_NO_SURFACE) eglDestroySurface(c.display, c.surface);
    if (ownsDisplay) eglTerminate(c.display);
    c = EglDeviceContext{};
}

/// The first EGL device that gives a context of `contextAttribs` (eglCreateContext's list),
/// current on return, in `out`; a software renderer's is passed over when hardwareOnly.
/// @return false with each device's reason in `why` ("" before the first), `what` naming the
///         context asked for ("4.5 core context")
inline bool openEglDeviceContext(const EGLint* contextAttribs, const char* what, bool hardwareOnly,
                                 EglDeviceContext& out, std::string& why) {
    auto queryDevices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    auto platformDisplay =
        reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
    EGLDeviceEXT devices[16];
    EGLint count = 0;
    why.clear();
    if (!queryDevices || !platformDisplay || !queryDevices(16, devices, &count) || count == 0) {
        why = "no EGL device (EGL_EXT_device_enumeration)";
        return false;
    }
    const bool withConfig = eglConfigForced();
    for (EGLint d = 0; d < count; ++d) {
        const std::string device = "device " + std::to_string(d) + ": ";
        EglDeviceContext c;
        c.display = platformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[d], nullptr);
        EGLint major = 0, minor = 0;
        if (c.display == EGL_NO_DISPLAY || !eglInitialize(c.display, &major, &minor)) {
            why += device + "no display " + eglErrorCode() + "; ";
            continue;
        }
        bool current = false;
        if (eglBindAPI(EGL_OPENGL_API)) {
            if (!withConfig) {
                c.context = eglCreateContext(c.display, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, contextAttribs);
                current = makeEglContextCurrent(c.display, nullptr, c.context, c.surface);
                if (!current && c.context != EGL_NO_CONTEXT) eglDestroyContext(c.display, c.context);
                if (!current) c.context = EGL_NO_CONTEXT;
            }
            if (!current) {
                const EGLint pick[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_NONE};
                EGLint found = 0;
                if (eglChooseConfig(c.display, pick, &c.config, 1, &found) && found > 0) {
                    c.context = eglCreateContext(c.display, c.config, EGL_NO_CONTEXT, contextAttribs);
                    current = makeEglContextCurrent(c.display, c.config, c.context, c.surface);
                } else {
                    c.config = nullptr;
                }
            }
        }
        if (!current) {
            why += device + "no " + what + " " + eglErrorCode() + "; ";
            closeEglDeviceContext(c);
            continue;
        }
        // glGetString(GL_RENDERER), with no GL header here (the includer's may be glcorearb.h or gl.h)
        using GetStringFn = const unsigned char*(EGLAPIENTRYP)(unsigned);
        constexpr unsigned kGlRenderer = 0x1F01;
        auto getString = reinterpret_cast<GetStringFn>(eglGetProcAddress("glGetString"));
        const unsigned char* r = getString ? getString(kGlRenderer) : nullptr;
        c.renderer = r ? reinterpret_cast<const char*>(r) : "";
        if (hardwareOnly && isSoftwareRenderer(c.renderer)) {
            why += device + c.renderer + " (software); ";
            closeEglDeviceContext(c);
            continue;
        }
        out = c;
        return true;
    }
    return false;
}

}  // namespace gisfluid::gpu
