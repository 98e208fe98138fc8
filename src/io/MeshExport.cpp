/// @file MeshExport.cpp
/// VTK legacy / PLY particles, OBJ / PLY meshes (see MeshExport.h).
#include "gisfluid/io/MeshExport.h"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <cstring>

#include "gisfluid/core/Error.h"
#include "gisfluid/io/OutputFile.h"

namespace gisfluid::io {

namespace {

std::string oneLine(std::string s) {
    for (char& c : s)
        if (c == '\n' || c == '\r') c = ' ';
    return s;
}

bool hostIsLittleEndian() {
    const std::uint32_t one = 1;
    unsigned char b;
    std::memcpy(&b, &one, 1);
    return b == 1;
}

/// Appends the 4 bytes of v in big- (VTK) or little-endian (PLY) order.
template <class T>
void put(std::string& out, T v, bool bigEndian) {
    static_assert(sizeof(T) == 4, "4-byte values only");
    unsigned char b[4];
    std::memcpy(b, &v, 4);
    if (bigEndian == hostIsLittleEndian()) std::swap(b[0], b[3]), std::swap(b[1], b[2]);
    out.append(reinterpret_cast<const char*>(b), 4);
}

std::string particlesVtk(const Particles& p, const std::string& comment) {
    const std::size_t n = p.size();
    std::string out;
    out.reserve(200 + n * 48);
    out += "# vtk DataFile Version 3.0\n";
    // The title line is at most 256 characters.
    std::string title = oneLine("gisfluid particles " + comment);
    if (title.size() > 255) title.resize(255);
    out += title + "\nBINARY\nDATASET POLYDATA\n";
    out += "POINTS " + std::to_string(n) + " float\n";
    for (std::size_t i = 0; i < n; ++i) {
        put(out, p.x[i], true);
        put(out, p.y[i], true);
        put(out, p.z[i], true);
    }
    out += "\nVERTICES " + std::to_string(n) + " " + std::to_string(2 * n) + "\n";
    for (std::size_t i = 0; i < n; ++i) {
        put(out, std::int32_t(1), true);
        put(out, std::int32_t(i), true);
    }
    out += "\nPOINT_DATA " + std::to_string(n) + "\n";
    out += "VECTORS velocity float\n";
    for (std::size_t i = 0; i < n; ++i) {
        put(out, p.vx[i], true);
        put(out, p.vy[i], true);
        put(out, p.vz[i], true);
    }
    auto scalars = [&](const char* name, const std::vector<float>& v) {
        out += std::string("\nSCALARS ") + name + " float 1\nLOOKUP_TABLE default\n";
        for (std::size_t i = 0; i < n; ++i) put(out, i < v.size() ? v[i] : 0.f, true);
    };
    scalars("density", p.density);
    scalars("pressure", p.pressure);
    out += "\nSCALARS id int 1\nLOOKUP_TABLE default\n";
    for (std::size_t i = 0; i < n; ++i) put(out, std::int32_t(i < p.id.size() ? p.id[i] : 0), true);
    out += "\n";
    return out;
}

std::string particlesPly(const Particles& p, const std::string& comment) {
    const std::size_t n = p.size();
    std::string out;
    out.reserve(400 + n * 36);
    out += "ply\nformat binary_little_endian 1.0\ncomment gisfluid particles\n";
    if (!comment.empty()) out += "comment " + oneLine(comment) + "\n";
    out += "element vertex " + std::to_string(n) + "\n";
    for (const char* name : {"x", "y", "z", "vx", "vy", "vz", "density", "pressure"})
        out += std::string("property float ") + name + "\n";
    out += "property uint id\nend_header\n";
    for (std::size_t i = 0; i < n; ++i) {
        for (const std::vector<float>* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.density, &p.pressure})
            put(out, i < v->size() ? (*v)[i] : 0.f, false);
        put(out, std::uint32_t(i < p.id.size() ? p.id[i] : 0), false);
    }
    return out;
}

std::string meshPly(const SurfaceMesh& m, const std::string& comment) {
    const std::size_t nv = m.vertexCount(), nt = m.triangleCount();
    const bool normals = m.normals.size() == m.positions.size();
    std::string out;
    out.reserve(400 + nv * 24 + nt * 13);
    out += "ply\nformat binary_little_endian 1.0\ncomment gisfluid water surface\n";
    if (!comment.empty()) out += "comment " + oneLine(comment) + "\n";
    out += "element vertex " + std::to_string(nv) + "\n";
    out += "property float x\nproperty float y\nproperty float z\n";
    if (normals) out += "property float nx\nproperty float ny\nproperty float nz\n";
    out += "element face " + std::to_string(nt) + "\n";
    out += "property list uchar int vertex_indices\nend_header\n";
    for (std::size_t i = 0; i < nv; ++i) {
        for (int a = 0; a < 3; ++a) put(out, m.positions[3 * i + a], false);
        if (normals)
            for (int a = 0; a < 3; ++a) put(out, m.normals[3 * i + a], false);
    }
    for (std::size_t t = 0; t < nt; ++t) {
        out.push_back(char(3));
        for (int a = 0; a < 3; ++a) put(out, std::int32_t(m.indices[3 * t + a]), false);
    }
    return out;
}

std::string meshObj(const SurfaceMesh& m, const std::string& comment) {
    const std::size_t nv = m.vertexCount(), nt = m.triangleCount();
    const bool normals = m.normals.size() == m.positions.size();
    std::string out;
    out.reserve(100 + nv * 70 + nt * 40);
    out += "# gisfluid water surface\n";
    if (!comment.empty()) out += "# " + oneLine(comment) + "\n";
    out += "# " + std::to_string(nv) + " vertices, " + std::to_string(nt) + " triangles\n";
    char buf[128];
    for (std::size_t i = 0; i < nv; ++i) {
        std::snprintf(buf, sizeof buf, "v %.9g %.9g %.9g\n", double(m.positions[3 * i]),
                      double(m.positions[3 * i + 1]), double(m.positions[3 * i + 2]));
        out += buf;
    }
    if (normals)
        for (std::size_t i = 0; i < nv; ++i) {
            std::snprintf(buf, sizeof buf, "vn %.6g %.6g %.6g\n", double(m.normals[3 * i]),
                          double(m.normals[3 * i + 1]), double(m.normals[3 * i + 2]));
            out += buf;
        }
    for (std::size_t t = 0; t < nt; ++t) {
        const unsigned long a = m.indices[3 * t] + 1ul, b = m.indices[3 * t + 1] + 1ul,
                            c = m.indices[3 * t + 2] + 1ul;
        if (normals)
            std::snprintf(buf, sizeof buf, "f %lu//%lu %lu//%lu %lu//%lu\n", a, a, b, b, c, c);
        else
            std::snprintf(buf, sizeof buf, "f %lu %lu %lu\n", a, b, c);
        out += buf;
    }
    return out;
}

}  // namespace

std::string extensionOf(const std::string& path) {
    const std::size_t slash = path.find_last_of('/');
    const std::size_t dot = path.find_last_of('.');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
    std::string ext = path.substr(dot);
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return ext;
}

std::string numberedPath(const std::string& path, long frame) {
    const std::string ext = extensionOf(path);
    const std::string stem = path.substr(0, path.size() - ext.size());
    char num[32];
    std::snprintf(num, sizeof num, "_%06ld", frame);
    return stem + num + path.substr(path.size() - ext.size());
}

void writeParticles(const std::string& path, const Particles& particles, const std::string& comment) {
    const std::string ext = extensionOf(path);
    if (ext == ".vtk")
        writeFileAtomically(path, particlesVtk(particles, comment));
    else if (ext == ".ply")
        writeFileAtomically(path, particlesPly(particles, comment));
    else
        throw InputError(path + ": particle export must end in .vtk or .ply");
}

void writeMesh(const std::string& path, const SurfaceMesh& mesh, const std::string& comment) {
    const std::string ext = extensionOf(path);
    if (ext == ".obj")
        writeFileAtomically(path, meshObj(mesh, comment));
    else if (ext == ".ply")
        writeFileAtomically(path, meshPly(mesh, comment));
    else
        throw InputError(path + ": mesh export must end in .obj or .ply");
}

}  // namespace gisfluid::io
