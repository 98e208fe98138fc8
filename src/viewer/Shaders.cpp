#include "gisfluid/viewer/Shaders.h"

#include <osg/Shader>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <unistd.h>

#ifndef GISFLUID_SHADER_DIR
#define GISFLUID_SHADER_DIR "shaders"
#endif

namespace gisfluid::viewer {
namespace {

bool hasFile(const std::string& path) {
    std::ifstream f(path);
    return bool(f);
}

std::string exeDir() {
    char buf[4096];
    const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
    if (n <= 0) return ".";
    std::string p(buf, std::size_t(n));
    const std::size_t slash = p.rfind('/');
    return slash == std::string::npos ? "." : p.substr(0, slash);
}

std::string readText(const std::string& path) {
    std::ifstream f(path);
    if (!f) throw std::runtime_error("shader " + path + ": cannot read");
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

}  // namespace

std::string shaderDirectory() {
    std::vector<std::string> candidates;
    if (const char* env = std::getenv("GISFLUID_SHADER_DIR")) candidates.push_back(env);
    candidates.push_back(GISFLUID_SHADER_DIR);
    candidates.push_back(exeDir() + "/../share/gisfluid/shaders");
    candidates.push_back(exeDir() + "/../../shaders");
    for (const std::string& c : candidates)
        if (hasFile(c + "/terrain.vert")) return c;
    return candidates.front();
}

osg::ref_ptr<osg::Program> loadProgram(const std::string& name) { return loadProgram(name, name); }

osg::ref_ptr<osg::Program> loadProgram(const std::string& vert, const std::string& frag) {
    static const std::string dir = shaderDirectory();
    osg::ref_ptr<osg::Program> program = new osg::Program;
    program->setName(vert == frag ? vert : vert + "+" + frag);
    program->addShader(new osg::Shader(osg::Shader::VERTEX, readText(dir + "/" + vert + ".vert")));
    program->addShader(new osg::Shader(osg::Shader::FRAGMENT, readText(dir + "/" + frag + ".frag")));
    return program;
}

}  // namespace gisfluid::viewer
