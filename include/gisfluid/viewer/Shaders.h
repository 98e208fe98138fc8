#pragma once
/// @file Shaders.h
/// Loads the GLSL programs in shaders/ (terrain.{vert,frag}, water.{vert,frag}, particles.*).
/// The folder is $GISFLUID_SHADER_DIR when set, else the source tree's shaders/ (compiled in),
/// else <executable>/../share/gisfluid/shaders.
#include <osg/Program>
#include <string>

namespace gisfluid::viewer {

/// The folder the shaders are read from (first of the candidates that holds terrain.vert).
std::string shaderDirectory();

/// A program from <dir>/<name>.vert and <dir>/<name>.frag. Throws std::runtime_error naming the
/// file when one is missing.
osg::ref_ptr<osg::Program> loadProgram(const std::string& name);
/// A program from <dir>/<vert>.vert and <dir>/<frag>.frag (one fragment shader for two
/// vertex shaders: the GPU water's, GpuWater.h).
osg::ref_ptr<osg::Program> loadProgram(const std::string& vert, const std::string& frag);

}  // namespace gisfluid::viewer
