#pragma once
/// @file PngWriter.h
/// A small PNG encoder (zlib) for screenshots, written atomically through
/// io::writeFileAtomically (temp name, then rename), so a bad path fails with an InputError
/// naming it and never leaves half a file.
#include <string>

namespace gisfluid::viewer {

/// Encodes an RGBA8 image as an RGB PNG (alpha dropped). `bottomUp`: row 0 of `rgba` is the
/// bottom of the image (OpenGL / OSMesa order); rows are flipped into PNG's top-first order.
std::string encodePng(const unsigned char* rgba, int width, int height, bool bottomUp);

/// encodePng + io::writeFileAtomically. Throws InputError naming the path.
void writePng(const std::string& path, const unsigned char* rgba, int width, int height, bool bottomUp);

}  // namespace gisfluid::viewer
