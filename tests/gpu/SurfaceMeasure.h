#pragma once
/// @file SurfaceMeasure.h
/// The area and enclosed volume of a surface's triangles (the CPU's SurfaceMesh, or a GPU
/// surface's vertex floats), for the tests that hold the GPU surface to the CPU's.
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "gisfluid/core/MarchingCubes.h"
#include "gisfluid/core/Scene.h"
#include "gisfluid/gpu/GpuSurface.h"

namespace gisfluid::test {

using Vec = std::array<double, 3>;
inline Vec sub(const Vec& a, const Vec& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec cross(const Vec& a, const Vec& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double dot(const Vec& a, const Vec& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/// Area and enclosed volume (divergence theorem: sum of a . (b x c) / 6 over the triangles,
/// each counter-clockwise seen from outside) of a triangle list.
struct Measure {
    double area = 0.0, volume = 0.0;
    void add(const Vec& a, const Vec& b, const Vec& c) {
        const Vec n = cross(sub(b, a), sub(c, a));
        area += 0.5 * std::sqrt(dot(n, n));
        volume += dot(a, cross(b, c)) / 6.0;
    }
};

inline Measure measureCpu(const SurfaceMesh& mesh) {
    Measure m;
    auto vtx = [&](std::uint32_t i) {
        return Vec{mesh.positions[3 * i], mesh.positions[3 * i + 1], mesh.positions[3 * i + 2]};
    };
    for (std::size_t t = 0; t < mesh.triangleCount(); ++t)
        m.add(vtx(mesh.indices[3 * t]), vtx(mesh.indices[3 * t + 1]), vtx(mesh.indices[3 * t + 2]));
    return m;
}

/// The corner k (0..2) of GPU triangle t: its position from the vertex floats.
inline Vec gpuCorner(const std::vector<float>& v, std::uint32_t t, int k) {
    const float* q = &v[(3 * std::size_t(t) + std::size_t(k)) * gpu::GpuSurface::kFloatsPerVertex];
    return {q[0], q[1], q[2]};
}

inline Measure measureGpu(const std::vector<float>& v, std::uint32_t tris) {
    Measure m;
    for (std::uint32_t t = 0; t < tris; ++t) m.add(gpuCorner(v, t, 0), gpuCorner(v, t, 1), gpuCorner(v, t, 2));
    return m;
}

/// A dam break's scene: a 0.2 m cube of water in the corner of a 0.6 x 0.6 x 0.2 m tank,
/// particles of radius r, wcsph, no bed friction.
inline Scene damBreak(double r) {
    Scene sc;
    sc.fluid.particleRadius = r;
    sc.fluid.method = "wcsph";
    sc.terrain.bedFriction = "none";
    sc.box.enabled = true;
    sc.box.max[0] = 0.6;
    sc.box.max[1] = 0.6;
    sc.box.max[2] = 0.2;
    BlockSpec b;
    b.max[0] = 0.2;
    b.max[1] = 0.2;
    b.max[2] = 0.2;
    sc.blocks.push_back(b);
    return sc;
}

/// One layer of particles at `spacing` on a slope over side x side metres (y = slope x): a
/// flood's thin sheet.
struct Sheet {
    std::vector<float> x, y, z;
};
inline Sheet slopedSheet(float side, float slope, float spacing) {
    Sheet s;
    for (float px = 0.f; px <= side; px += spacing)
        for (float pz = 0.f; pz <= side; pz += spacing) {
            s.x.push_back(px);
            s.y.push_back(slope * px);
            s.z.push_back(pz);
        }
    return s;
}

/// The surface settings of particles of radius r (spacing 2r, support 4r, water's mass) on a
/// lattice of cell r at iso isoFraction rho_0.
inline MarchingCubesSettings sheetSurfaceSettings(SurfaceKernel kernel, float r, float isoFraction) {
    MarchingCubesSettings ms;
    ms.kernel = kernel;
    ms.cellSize = r;
    ms.supportRadius = 4.f * r;
    ms.particleMass = 1000.f * 8.f * r * r * r;
    ms.isoDensity = isoFraction * 1000.f;
    return ms;
}

}  // namespace gisfluid::test
