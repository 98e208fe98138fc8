// gisfluid-shader-source: the exact GLSL text the GPU path hands the driver for a compute pass
// (ComputeProgram::assembledSource: version line, common.glsl, the pass with its includes
// expanded), without a GL context, so that a reference compiler (glslangValidator, test
// gpu.shaders_glslang) checks what runs rather than the files on disk.
//   gisfluid-shader-source NAME      the pass NAME (e.g. density.comp) on stdout
//   gisfluid-shader-source --list    every embedded pass's name, one a line
//   gisfluid-shader-source --all DIR every pass written to DIR/NAME (DIR must exist)
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "gisfluid/gpu/ComputeProgram.h"
#include "gisfluid/gpu/GlApi.h"
#include "gisfluid/gpu/ShaderSources.h"

using gisfluid::gpu::ComputeProgram;

namespace {

/// The embedded files that are passes (*.comp); the *.glsl are only ever included.
std::vector<std::string> passNames() {
    std::vector<std::string> names;
    for (const auto& s : gisfluid::gpu::embeddedShaders()) {
        const std::string n = s.name;
        if (n.size() > 5 && n.compare(n.size() - 5, 5, ".comp") == 0) names.push_back(n);
    }
    return names;
}

int usage() {
    std::cerr << "usage: gisfluid-shader-source NAME | --list | --all DIR\n";
    return 2;
}

}  // namespace

int main(int argc, char** argv) {
    const std::vector<std::string> args(argv + 1, argv + argc);
    try {
        if (args.size() == 1 && args[0] == "--list") {
            for (const std::string& n : passNames()) std::cout << n << '\n';
            return 0;
        }
        if (args.size() == 2 && args[0] == "--all") {
            for (const std::string& n : passNames()) {
                const std::string path = args[1] + "/" + n;
                std::ofstream out(path, std::ios::binary);
                out << ComputeProgram::assembledSource(n);
                if (!out) {
                    std::cerr << "gisfluid-shader-source: cannot write " << path << "\n";
                    return 2;
                }
            }
            return 0;
        }
        if (args.size() == 1 && !args[0].empty() && args[0][0] != '-') {
            std::cout << ComputeProgram::assembledSource(args[0]);
            return 0;
        }
        return usage();
    } catch (const gisfluid::gpu::GpuError& e) {  // an unknown pass: shaderSource names it
        std::cerr << "gisfluid-shader-source: " << e.what() << "\n";
        return 2;
    }
}
