#pragma once
/// @file SoftwareRenderer.h
/// Which GL_RENDERER strings are Mesa's CPU rasterisers, not a GPU: the one rule that
/// ComputeContext (a hardware EGL device first), the viewer's EGL drawing context (the same
/// choice) and GpuProfiler (a wait after each timestamp there) share. Header only: the viewer
/// links no gpu code.
#include <string>

namespace gisfluid::gpu {

inline bool isSoftwareRenderer(const std::string& renderer) {
    return renderer.find("llvmpipe") != std::string::npos || renderer.find("softpipe") != std::string::npos ||
           renderer.find("swrast") != std::string::npos;
}

}  // namespace gisfluid::gpu
