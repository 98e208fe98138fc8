/// @file test_surface_lod.cpp
/// The water surface's far levels (vertex clustering, SurfaceLod.h): on a Marching Cubes
/// sphere they keep a fraction of the triangles, stay on the sphere within a cube, keep the
/// winding and leave no hole (every ray from the centre still meets them); clustering a level
/// again gives the clusters of clustering the original; collapsed and doubled triangles go.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

#include "gisfluid/core/MarchingCubes.h"
#include "gisfluid/core/SurfaceLod.h"

namespace gisfluid {
namespace {

using V3 = std::array<double, 3>;
V3 at(const SurfaceMesh& m, std::uint32_t i) { return {m.positions[3 * i], m.positions[3 * i + 1], m.positions[3 * i + 2]}; }
V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
V3 cross(const V3& a, const V3& b) { return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}; }
double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double norm(const V3& a) { return std::sqrt(dot(a, a)); }

constexpr double kR = 0.05;            // particle radius (m): the Marching Cubes cell
constexpr double kSpacing = 2 * kR;
constexpr double kBall = 10 * kSpacing;  // radius of the ball of particle centres
const V3 kCentre = {3.21, -1.7, 0.45};   // off the clustering grid's origin

SurfaceMesh sphereMesh() {
    std::vector<float> x, y, z;
    const int n = int(std::ceil(kBall / kSpacing));
    for (int k = -n; k <= n; ++k)
        for (int j = -n; j <= n; ++j)
            for (int i = -n; i <= n; ++i) {
                const double dx = i * kSpacing, dy = j * kSpacing, dz = k * kSpacing;
                if (dx * dx + dy * dy + dz * dz > kBall * kBall + 1e-12) continue;
                x.push_back(float(kCentre[0] + dx));
                y.push_back(float(kCentre[1] + dy));
                z.push_back(float(kCentre[2] + dz));
            }
    MarchingCubesSettings s;
    s.cellSize = float(kR);
    s.supportRadius = float(4 * kR);
    s.particleMass = float(1000.0 * kSpacing * kSpacing * kSpacing);
    s.isoDensity = 500.f;
    MarchingCubes mc(s);
    SurfaceMesh m;
    mc.extract(x.data(), y.data(), z.data(), x.size(), m);
    return m;
}

/// Does the ray centre + t d (t > 0) meet triangle f of m (Moller-Trumbore)?
bool hits(const SurfaceMesh& m, std::size_t f, const V3& d) {
    const V3 a = at(m, m.indices[3 * f]), b = at(m, m.indices[3 * f + 1]), c = at(m, m.indices[3 * f + 2]);
    const V3 e1 = sub(b, a), e2 = sub(c, a), p = cross(d, e2);
    const double det = dot(e1, p);
    if (std::fabs(det) < 1e-14) return false;
    const V3 s = sub(kCentre, a);
    const double u = dot(s, p) / det;
    if (u < -1e-9 || u > 1 + 1e-9) return false;
    const V3 q = cross(s, e1);
    const double v = dot(d, q) / det;
    if (v < -1e-9 || u + v > 1 + 1e-9) return false;
    return dot(e2, q) / det > 0;
}

struct LevelCheck {
    double minRadius = 1e300, maxRadius = 0;  // of the vertices, from the centre
    double outward = 0;                       // fraction of the triangles wound outward
    int missedRays = 0;
};

LevelCheck check(const SurfaceMesh& m, int rays) {
    LevelCheck c;
    for (std::uint32_t i = 0; i < m.vertexCount(); ++i) {
        const double r = norm(sub(at(m, i), kCentre));
        c.minRadius = std::min(c.minRadius, r);
        c.maxRadius = std::max(c.maxRadius, r);
    }
    std::size_t out = 0;
    for (std::size_t f = 0; f < m.triangleCount(); ++f) {
        const V3 a = at(m, m.indices[3 * f]), b = at(m, m.indices[3 * f + 1]), cc = at(m, m.indices[3 * f + 2]);
        const V3 centroid = {(a[0] + b[0] + cc[0]) / 3 - kCentre[0], (a[1] + b[1] + cc[1]) / 3 - kCentre[1],
                             (a[2] + b[2] + cc[2]) / 3 - kCentre[2]};
        if (dot(cross(sub(b, a), sub(cc, a)), centroid) > 0) ++out;
    }
    c.outward = double(out) / double(std::max<std::size_t>(1, m.triangleCount()));
    std::mt19937 rng(7);
    std::normal_distribution<double> g;
    for (int k = 0; k < rays; ++k) {
        V3 d = {g(rng), g(rng), g(rng)};
        const double l = norm(d);
        for (auto& v : d) v /= l;
        bool met = false;
        for (std::size_t f = 0; f < m.triangleCount() && !met; ++f) met = hits(m, f, d);
        if (!met) ++c.missedRays;
    }
    return c;
}

}  // namespace

TEST(SurfaceLod, FarLevelsOfASphereKeepAFractionOfItsTrianglesAndLeaveNoHole) {
    const SurfaceMesh fine = sphereMesh();
    ASSERT_GT(fine.triangleCount(), 10000u);
    const LevelCheck f = check(fine, 300);
    ASSERT_EQ(f.missedRays, 0);
    const auto levels = surfaceLevels(fine, {float(4 * kR), float(16 * kR)});
    ASSERT_EQ(levels.size(), 2u);
    std::size_t before = fine.triangleCount();
    for (const SurfaceLevel& level : levels) {
        const SurfaceMesh& m = level.mesh;
        SCOPED_TRACE("cube " + std::to_string(level.cell) + " m, " + std::to_string(m.triangleCount()) + " triangles");
        // a cube of edge k cells holds about k^2 of the surface's cells: well under a quarter
        EXPECT_LT(m.triangleCount() * 8, before);
        ASSERT_GT(m.triangleCount(), 20u);
        const LevelCheck c = check(m, 300);
        std::printf("cube %.2f m: %zu triangles (of %zu), %zu lines, %zu points; radii %.3f..%.3f (fine %.3f..%.3f), %.3f wound outward\n",
                    double(level.cell), m.triangleCount(), fine.triangleCount(), level.lineCount(), level.points.size(),
                    c.minRadius, c.maxRadius, f.minRadius, f.maxRadius, c.outward);
        // each vertex is a mean of the original's vertices within one cube: within the cube's
        // diagonal of the original's radii (a mean of points on a sphere lies a little inside)
        const double diag = std::sqrt(3.0) * level.cell;
        EXPECT_GT(c.minRadius, f.minRadius - diag);
        EXPECT_LT(c.maxRadius, f.maxRadius + 1e-6);
        EXPECT_GT(c.outward, 0.95);  // measured 0.994 at 4 cells, 1.000 at 16
        EXPECT_EQ(c.missedRays, 0) << "a hole";
        for (std::uint32_t i = 0; i < m.vertexCount(); ++i) {
            const double n = std::sqrt(m.normals[3 * i] * m.normals[3 * i] + m.normals[3 * i + 1] * m.normals[3 * i + 1] +
                                       m.normals[3 * i + 2] * m.normals[3 * i + 2]);
            ASSERT_NEAR(n, 1.0, 1e-5);
        }
        for (std::size_t t = 0; t < m.triangleCount(); ++t) {
            const std::uint32_t a = m.indices[3 * t], b = m.indices[3 * t + 1], cc = m.indices[3 * t + 2];
            ASSERT_TRUE(a != b && b != cc && a != cc);
            ASSERT_LT(std::max({a, b, cc}), m.vertexCount());
        }
        before = m.triangleCount();
    }
}

TEST(SurfaceLod, ClusteringALevelAgainGivesTheClustersOfTheOriginal) {
    const SurfaceMesh fine = sphereMesh();
    const float coarse = float(16 * kR);
    const auto levels = surfaceLevels(fine, {float(4 * kR), coarse});
    ASSERT_EQ(levels.size(), 2u);
    const SurfaceLevel direct = clusterVertices(fine, coarse);
    EXPECT_EQ(levels[1].mesh.triangleCount(), direct.mesh.triangleCount());
    EXPECT_EQ(levels[1].mesh.vertexCount(), direct.mesh.vertexCount());
    EXPECT_EQ(levels[1].lineCount(), direct.lineCount());
    EXPECT_EQ(levels[1].points.size(), direct.points.size());
}

TEST(SurfaceLod, CollapsedAndDoubledTrianglesGo) {
    SurfaceMesh m;
    // a sheet's top and bottom: one triangle both ways round, 1 m across
    m.positions = {0.1f, 0.1f, 0.1f, 1.1f, 0.1f, 0.1f, 0.1f, 0.1f, 1.1f,
                   0.1f, 0.2f, 0.1f, 1.1f, 0.2f, 0.1f, 0.1f, 0.2f, 1.1f};
    m.normals = {0, 1, 0, 0, 1, 0, 0, 1, 0, 0, -1, 0, 0, -1, 0, 0, -1, 0};
    m.indices = {0, 2, 1, 3, 4, 5};
    const SurfaceMesh sheet = clusterVertices(m, 0.5f).mesh;
    ASSERT_EQ(sheet.triangleCount(), 1u);  // the two sides met: one copy
    EXPECT_EQ(sheet.vertexCount(), 3u);
    // the first copy's winding: corner 0, then 2, then 1 of the original (clusters numbered
    // in the vertices' order)
    EXPECT_EQ(sheet.indices, (std::vector<std::uint32_t>{0, 2, 1}));
    EXPECT_FLOAT_EQ(sheet.positions[3 * 2 + 2], 1.1f);
    // the up and down normals of each merged pair cancel: the vertex gets the up normal
    EXPECT_FLOAT_EQ(sheet.normals[1], 1.f);
    // a cube that holds the whole triangle: a point, its one vertex
    const SurfaceLevel dot = clusterVertices(m, 4.f);
    EXPECT_EQ(dot.mesh.triangleCount(), 0u);
    EXPECT_EQ(dot.lineCount(), 0u);
    ASSERT_EQ(dot.points, (std::vector<std::uint32_t>{0}));
    EXPECT_EQ(dot.mesh.vertexCount(), 1u);
    EXPECT_NEAR(dot.mesh.positions[0], (0.1 * 4 + 1.1 * 2) / 6, 1e-6);  // the six corners' mean
    // a long thin triangle (a rivulet 0.2 m wide) in cubes of 0.5 m: a line, drawn once for
    // both copies
    m.positions[8] = m.positions[17] = 0.3f;
    const SurfaceLevel rivulet = clusterVertices(m, 0.5f);
    EXPECT_EQ(rivulet.mesh.triangleCount(), 0u);
    EXPECT_EQ(rivulet.lineCount(), 1u);
    EXPECT_TRUE(rivulet.points.empty());
    // and the line clustered again into one cube: a point
    const SurfaceLevel again = clusterVertices(rivulet, 4.f);
    EXPECT_EQ(again.lineCount(), 0u);
    EXPECT_EQ(again.points.size(), 1u);
    EXPECT_THROW(clusterVertices(m, 0.f), std::invalid_argument);
    EXPECT_THROW(clusterVertices(m, std::nanf("")), std::invalid_argument);
}

}  // namespace gisfluid
