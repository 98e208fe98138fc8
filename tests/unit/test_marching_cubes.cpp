/// @file test_marching_cubes.cpp
/// Surface extraction (Wang et al. 2012 §5): topology (closed, oriented 2-manifold), geometry
/// against an analytic sphere, shared vertices, normals, sparsity, and the density field of
/// eq. (2.1) checked against a brute-force evaluation.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "gisfluid/core/Kernels.h"
#include "gisfluid/core/MarchingCubes.h"

namespace gisfluid {
namespace {

struct Cloud {
    std::vector<float> x, y, z;
    void add(double px, double py, double pz) {
        x.push_back(float(px));
        y.push_back(float(py));
        z.push_back(float(pz));
    }
    std::size_t size() const { return x.size(); }
};

SurfaceMesh extract(MarchingCubes& mc, const Cloud& c) {
    SurfaceMesh m;
    mc.extract(c.x.data(), c.y.data(), c.z.data(), c.size(), m);
    return m;
}

using V3 = std::array<double, 3>;
V3 pos(const SurfaceMesh& m, std::uint32_t i) {
    return {m.positions[3 * i], m.positions[3 * i + 1], m.positions[3 * i + 2]};
}
V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
V3 cross(const V3& a, const V3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double norm(const V3& a) { return std::sqrt(dot(a, a)); }

/// Topology of an indexed triangle mesh.
struct Topology {
    bool closedOriented = true;   ///< every directed edge once, and its reverse once
    bool vertexManifold = true;   ///< the triangles around each vertex form one fan (a disk)
    bool noDegenerate = true;     ///< no triangle repeats a vertex index
    bool allReferenced = true;    ///< every vertex is used by some triangle
    long euler = 0;               ///< V - E + F
    int components = 0;           ///< connected components (through shared edges)
};

Topology topology(const SurfaceMesh& m) {
    Topology t;
    const std::size_t nv = m.vertexCount(), nf = m.triangleCount();
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
    std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> link(nv);  // per vertex: (next, prev)
    for (std::size_t f = 0; f < nf; ++f) {
        const std::uint32_t v[3] = {m.indices[3 * f], m.indices[3 * f + 1], m.indices[3 * f + 2]};
        if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) t.noDegenerate = false;
        for (int k = 0; k < 3; ++k) {
            ++directed[{v[k], v[(k + 1) % 3]}];
            link[v[k]].push_back({v[(k + 1) % 3], v[(k + 2) % 3]});
        }
    }
    std::set<std::pair<std::uint32_t, std::uint32_t>> undirected;
    for (const auto& [e, count] : directed) {
        if (count != 1 || directed.count({e.second, e.first}) == 0 ||
            directed.at({e.second, e.first}) != 1)
            t.closedOriented = false;
        undirected.insert({std::min(e.first, e.second), std::max(e.first, e.second)});
    }
    // Each vertex's fan: following next -> the triangle whose prev is it must visit all.
    for (std::size_t v = 0; v < nv; ++v) {
        const auto& L = link[v];
        if (L.empty()) {
            t.allReferenced = false;
            continue;
        }
        std::map<std::uint32_t, std::uint32_t> nextOf;  // prev -> next around v
        for (const auto& [nx, pv] : L) nextOf[pv] = nx;
        std::uint32_t start = L[0].first, cur = start;
        std::size_t steps = 0;
        do {
            auto it = nextOf.find(cur);
            if (it == nextOf.end()) break;
            cur = it->second;
            ++steps;
        } while (cur != start && steps <= L.size());
        if (cur != start || steps != L.size()) t.vertexManifold = false;
    }
    t.euler = long(nv) - long(undirected.size()) + long(nf);
    // components by union-find over vertices
    std::vector<std::uint32_t> parent(nv);
    for (std::size_t i = 0; i < nv; ++i) parent[i] = std::uint32_t(i);
    auto find = [&](std::uint32_t a) {
        while (parent[a] != a) a = parent[a] = parent[parent[a]];
        return a;
    };
    for (const auto& e : undirected) parent[find(e.first)] = find(e.second);
    std::set<std::uint32_t> roots;
    for (std::size_t i = 0; i < nv; ++i) roots.insert(find(std::uint32_t(i)));
    t.components = int(roots.size());
    return t;
}

void expectClosedManifold(const SurfaceMesh& m, long euler, int components) {
    const Topology t = topology(m);
    EXPECT_TRUE(t.noDegenerate);
    EXPECT_TRUE(t.closedOriented) << "an edge is not shared by exactly two consistently oriented triangles";
    EXPECT_TRUE(t.vertexManifold);
    EXPECT_TRUE(t.allReferenced);
    EXPECT_EQ(t.euler, euler);
    EXPECT_EQ(t.components, components);
}

double area(const SurfaceMesh& m) {
    double a = 0;
    for (std::size_t f = 0; f < m.triangleCount(); ++f) {
        const V3 p = pos(m, m.indices[3 * f]), q = pos(m, m.indices[3 * f + 1]), r = pos(m, m.indices[3 * f + 2]);
        a += 0.5 * norm(cross(sub(q, p), sub(r, p)));
    }
    return a;
}

/// Enclosed volume by the divergence theorem: sum over triangles of p . (q x r) / 6.
double volume(const SurfaceMesh& m, const V3& origin) {
    double v = 0;
    for (std::size_t f = 0; f < m.triangleCount(); ++f) {
        const V3 p = sub(pos(m, m.indices[3 * f]), origin), q = sub(pos(m, m.indices[3 * f + 1]), origin),
                 r = sub(pos(m, m.indices[3 * f + 2]), origin);
        v += dot(p, cross(q, r)) / 6.0;
    }
    return v;
}

// ---- a sphere of fluid: particles on a cubic lattice of spacing 2r inside radius R ----
constexpr double kRho0 = 1000.0;
constexpr double kR = 0.05;           // particle radius r (m)
constexpr double kSpacing = 2 * kR;   // lattice spacing 2r
constexpr double kSphereR = 10 * kSpacing;  // radius of the sphere of particle centres
const V3 kCentre = {3.21, -1.7, 0.45};      // off the grid origin on purpose

MarchingCubesSettings fluidSettings() {
    MarchingCubesSettings s;
    s.cellSize = float(kR);
    s.supportRadius = float(4 * kR);
    s.particleMass = float(kRho0 * kSpacing * kSpacing * kSpacing);
    s.isoDensity = float(0.5 * kRho0);
    return s;
}

Cloud sphereCloud(const V3& centre, double R) {
    Cloud c;
    const int n = int(std::ceil(R / kSpacing));
    for (int k = -n; k <= n; ++k)
        for (int j = -n; j <= n; ++j)
            for (int i = -n; i <= n; ++i) {
                const double dx = i * kSpacing, dy = j * kSpacing, dz = k * kSpacing;
                if (dx * dx + dy * dy + dz * dz <= R * R + 1e-12)
                    c.add(centre[0] + dx, centre[1] + dy, centre[2] + dz);
            }
    return c;
}

/// One particle: the iso level is half the particle's own peak density, so the surface is the
/// sphere |x - x_p| = h sqrt(1 - 2^(-1/3)) ~ 0.454 h.
MarchingCubesSettings singleSettings() {
    MarchingCubesSettings s;
    s.cellSize = 0.1f;
    s.supportRadius = 1.0f;
    s.particleMass = 1.0f;
    s.isoDensity = 0.5f * Poly6Kernel(1.0f).W(0.f);
    return s;
}

TEST(MarchingCubes, EmptyInputGivesEmptyMesh) {
    MarchingCubes mc(fluidSettings());
    SurfaceMesh m;
    m.positions = {1, 2, 3};  // stale content must be cleared
    m.normals = {0, 0, 1};
    m.indices = {0, 0, 0};
    mc.extract(nullptr, nullptr, nullptr, 0, m);
    EXPECT_EQ(m.vertexCount(), 0u);
    EXPECT_EQ(m.triangleCount(), 0u);
    EXPECT_TRUE(m.normals.empty());
    EXPECT_EQ(mc.lastStats().verticesSampled, 0u);
    EXPECT_EQ(mc.lastStats().triangles, 0u);

    // A particle too light to reach the iso density gives no surface either.
    MarchingCubesSettings s = fluidSettings();
    s.particleMass = 1e-6f;
    MarchingCubes light(s);
    Cloud c;
    c.add(0, 0, 0);
    EXPECT_EQ(extract(light, c).triangleCount(), 0u);

    // Particles at non-finite positions are skipped; invalid settings give an empty mesh.
    Cloud bad;
    bad.add(std::nan(""), 0, 0);
    bad.add(0, INFINITY, 0);
    MarchingCubes ok(fluidSettings());
    EXPECT_EQ(extract(ok, bad).vertexCount(), 0u);
    for (int k = 0; k < 4; ++k) {
        MarchingCubesSettings w = fluidSettings();
        if (k == 0) w.isoDensity = 0.f;
        if (k == 1) w.cellSize = 0.f;
        if (k == 2) w.supportRadius = 1000.f * w.cellSize;
        if (k == 3) w.particleMass = std::nanf("");
        MarchingCubes invalid(w);
        EXPECT_EQ(extract(invalid, c).vertexCount(), 0u) << "settings case " << k;
    }
}

TEST(MarchingCubes, OneParticleGivesClosedSphere) {
    MarchingCubes mc(singleSettings());
    const double expectR = 1.0 * std::sqrt(1.0 - std::pow(0.5, 1.0 / 3.0));
    // on a lattice vertex, on a block corner, off the lattice, at negative coordinates
    const V3 places[] = {{0, 0, 0}, {0.8, 0.8, 0.8}, {0.0137, 0.4521, -0.2893}, {-12.345, -6.78, -0.001}};
    for (const V3& p : places) {
        SCOPED_TRACE(::testing::Message() << "particle at " << p[0] << " " << p[1] << " " << p[2]);
        Cloud c;
        c.add(p[0], p[1], p[2]);
        const SurfaceMesh m = extract(mc, c);
        ASSERT_GT(m.triangleCount(), 20u);
        EXPECT_EQ(m.normals.size(), m.positions.size());
        EXPECT_EQ(mc.lastStats().triangles, m.triangleCount());
        expectClosedManifold(m, 2, 1);
        // the vertices lie near the analytic iso sphere (linear interpolation error only)
        for (std::uint32_t i = 0; i < m.vertexCount(); ++i)
            EXPECT_NEAR(norm(sub(pos(m, i), p)), expectR, 0.02);
        EXPECT_GT(volume(m, p), 0.0);  // counter-clockwise from outside
    }
}

TEST(MarchingCubes, SphereAreaAndVolumeMatchAnalytic) {
    // Particles on a lattice of spacing 2r fill the ball |x - centre| <= R; each stands for a
    // cube of side 2r (its mass is rho0 (2r)^3), so the fluid's volume is N (2r)^3 and the
    // analytic sphere is the one of that volume, Rs = (3 N (2r)^3 / (4 pi))^(1/3). (For a ball
    // of lattice points N (2r)^3 ~ 4/3 pi R^3, i.e. Rs ~ R: the "+ r" of a flat lattice face
    // does not apply, since the lattice points near the poles of the ball lie well inside R.)
    // Across a flat boundary the kernel-smoothed density falls to half of rho0 at the boundary
    // (the kernel is symmetric), so the iso surface rho = rho0 / 2 approximates that sphere,
    // give or take (i) the staircase of lattice points along the boundary (amplitude up to ~r,
    // averaging out over the sphere), (ii) a curvature shift of order h^2 / R inward and (iii)
    // the poly6 lattice sum differing from rho0 by a few percent in the bulk. Together these
    // stay well below the tolerance of 10% of the area and 10% of the volume for R = 20 r
    // (measured: area +0.4%, volume -1.3%); a wrong iso level, kernel, mass or a missing part of the surface
    // moves them by far more (a shift of the radius by one cell r alone is ~10% in area and
    // ~15% in volume).
    MarchingCubes mc(fluidSettings());
    const Cloud c = sphereCloud(kCentre, kSphereR);
    const SurfaceMesh m = extract(mc, c);
    ASSERT_GT(m.triangleCount(), 1000u);
    const double Rs = std::cbrt(3.0 * double(c.size()) * kSpacing * kSpacing * kSpacing / (4.0 * M_PI));
    ASSERT_NEAR(Rs, kSphereR, kR);
    const double A = 4.0 * M_PI * Rs * Rs, V = 4.0 / 3.0 * M_PI * Rs * Rs * Rs;
    EXPECT_NEAR(area(m) / A, 1.0, 0.10) << "area " << area(m) << " analytic " << A;
    EXPECT_NEAR(volume(m, kCentre) / V, 1.0, 0.10) << "volume " << volume(m, kCentre) << " analytic " << V;
    // the volume does not depend on the origin of the divergence theorem (closed surface)
    EXPECT_NEAR(volume(m, {0, 0, 0}), volume(m, kCentre), 1e-3 * V);
    // every vertex is within a cell or so of the analytic radius
    for (std::uint32_t i = 0; i < m.vertexCount(); ++i)
        EXPECT_NEAR(norm(sub(pos(m, i), kCentre)), Rs, 2 * kR);
}

TEST(MarchingCubes, SphereIsWatertight) {
    MarchingCubes mc(fluidSettings());
    const SurfaceMesh m = extract(mc, sphereCloud(kCentre, kSphereR));
    expectClosedManifold(m, 2, 1);
    EXPECT_EQ(mc.lastStats().triangles, m.triangleCount());
    EXPECT_GT(mc.lastStats().cellsVisited, 0u);
    EXPECT_GT(mc.lastStats().verticesSampled, 0u);
}

TEST(MarchingCubes, NoDuplicatedVertices) {
    MarchingCubes mc(fluidSettings());
    // the sphere, and a random blob whose surface has many small features
    Cloud blob;
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-0.4, 0.4);
    for (int i = 0; i < 400; ++i) blob.add(u(rng), u(rng), u(rng));
    for (const Cloud* c : {&blob}) {
        const SurfaceMesh m = extract(mc, *c);
        ASSERT_GT(m.vertexCount(), 0u);
        std::set<std::array<float, 3>> seen;
        for (std::uint32_t i = 0; i < m.vertexCount(); ++i)
            EXPECT_TRUE(seen.insert({m.positions[3 * i], m.positions[3 * i + 1], m.positions[3 * i + 2]}).second)
                << "vertex " << i << " duplicated";
        const Topology t = topology(m);
        EXPECT_TRUE(t.closedOriented);
        EXPECT_TRUE(t.allReferenced);
    }
    const SurfaceMesh m = extract(mc, sphereCloud(kCentre, kSphereR));
    std::set<std::array<float, 3>> seen;
    for (std::uint32_t i = 0; i < m.vertexCount(); ++i)
        EXPECT_TRUE(seen.insert({m.positions[3 * i], m.positions[3 * i + 1], m.positions[3 * i + 2]}).second);
}

TEST(MarchingCubes, NormalsAreUnitAndPointOutward) {
    MarchingCubes mc(fluidSettings());
    const SurfaceMesh m = extract(mc, sphereCloud(kCentre, kSphereR));
    ASSERT_EQ(m.normals.size(), m.positions.size());
    std::size_t closeToRadial = 0;
    for (std::uint32_t i = 0; i < m.vertexCount(); ++i) {
        const V3 n = {m.normals[3 * i], m.normals[3 * i + 1], m.normals[3 * i + 2]};
        EXPECT_NEAR(norm(n), 1.0, 1e-5);
        const V3 radial = sub(pos(m, i), kCentre);
        const double cosine = dot(n, radial) / norm(radial);
        EXPECT_GT(cosine, 0.0) << "normal of vertex " << i << " points inward";
        if (cosine > 0.95) ++closeToRadial;
    }
    EXPECT_GT(closeToRadial, m.vertexCount() * 9 / 10);
    // the triangles wind counter-clockwise seen from outside: face normals agree with the
    // vertex normals
    for (std::size_t f = 0; f < m.triangleCount(); ++f) {
        const std::uint32_t a = m.indices[3 * f], b = m.indices[3 * f + 1], c = m.indices[3 * f + 2];
        const V3 fn = cross(sub(pos(m, b), pos(m, a)), sub(pos(m, c), pos(m, a)));
        V3 vn = {0, 0, 0};
        for (std::uint32_t v : {a, b, c})
            for (int k = 0; k < 3; ++k) vn[k] += m.normals[3 * v + k];
        EXPECT_GT(dot(fn, vn), 0.0) << "triangle " << f;
    }
}

TEST(MarchingCubes, SamplesOnlyNearParticles) {
    MarchingCubes mc(fluidSettings());
    Cloud c;
    const V3 far = {200.0, -150.0, 250.0};
    for (const V3& o : {V3{0, 0, 0}, far})
        for (int i = 0; i < 2; ++i)
            for (int j = 0; j < 2; ++j)
                for (int k = 0; k < 2; ++k) c.add(o[0] + i * kSpacing, o[1] + j * kSpacing, o[2] + k * kSpacing);
    const SurfaceMesh m = extract(mc, c);
    const MarchingCubes::Stats& st = mc.lastStats();
    // bounding box of the particles grown by h, in lattice vertices
    const double cell = kR, h = 4 * kR;
    double box = 1;
    for (int a = 0; a < 3; ++a) box *= (std::abs(far[a]) + kSpacing + 2 * h) / cell + 1;
    EXPECT_GT(box, 1e10);
    EXPECT_GT(st.verticesSampled, 0u);
    // each cluster reaches at most (extent + 2h) / cell + 1 vertices along each axis
    const double perCluster = std::pow((kSpacing + 2 * h) / cell + 1, 3);
    EXPECT_LE(double(st.verticesSampled), 2 * perCluster);
    EXPECT_LT(double(st.cellsVisited), 1e-5 * box);
    expectClosedManifold(m, 4, 2);  // two separate spheres
}

TEST(MarchingCubes, MatchesBruteForceDensityField) {
    // eq. (2.1) with A = rho: rho(x) = sum_j m W_poly6(x - x_j, h), evaluated directly on every
    // lattice vertex of the bounding box; the mesh must have exactly one vertex on each lattice
    // edge whose ends straddle the iso density, at the linearly interpolated crossing.
    MarchingCubesSettings s;
    s.cellSize = 0.1f;
    s.supportRadius = 0.35f;
    s.particleMass = 2.0f;
    s.isoDensity = 20.0f;
    MarchingCubes mc(s);
    Cloud c;
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-0.5, 0.5);
    for (int i = 0; i < 60; ++i) c.add(u(rng), u(rng), u(rng));
    const SurfaceMesh m = extract(mc, c);
    ASSERT_GT(m.vertexCount(), 0u);

    const Poly6Kernel W(s.supportRadius);
    auto rho = [&](int i, int j, int k) {
        double sum = 0;
        for (std::size_t p = 0; p < c.size(); ++p) {
            const double dx = i * double(s.cellSize) - c.x[p], dy = j * double(s.cellSize) - c.y[p],
                         dz = k * double(s.cellSize) - c.z[p];
            sum += s.particleMass * W.W(float(dx * dx + dy * dy + dz * dz));
        }
        return sum;
    };
    const int lo = -10, hi = 10;  // covers [-0.5 - h, 0.5 + h] with margin
    const int n = hi - lo + 1;
    std::vector<double> grid(std::size_t(n) * n * n);
    auto at = [&](int i, int j, int k) -> double& { return grid[(std::size_t(k - lo) * n + (j - lo)) * n + (i - lo)]; };
    for (int k = lo; k <= hi; ++k)
        for (int j = lo; j <= hi; ++j)
            for (int i = lo; i <= hi; ++i) at(i, j, k) = rho(i, j, k);
    std::map<std::array<int, 4>, double> crossings;  // (lower vertex, axis) -> crossing coordinate
    for (int k = lo; k <= hi; ++k)
        for (int j = lo; j <= hi; ++j)
            for (int i = lo; i <= hi; ++i)
                for (int a = 0; a < 3; ++a) {
                    const int i1 = i + (a == 0), j1 = j + (a == 1), k1 = k + (a == 2);
                    if (i1 > hi || j1 > hi || k1 > hi) continue;
                    const double v0 = at(i, j, k), v1 = at(i1, j1, k1);
                    if ((v0 >= s.isoDensity) == (v1 >= s.isoDensity)) continue;
                    const int base[3] = {i, j, k};
                    crossings[{i, j, k, a}] = (base[a] + (s.isoDensity - v0) / (v1 - v0)) * s.cellSize;
                }
    EXPECT_EQ(m.vertexCount(), crossings.size());
    std::size_t matched = 0;
    for (std::uint32_t v = 0; v < m.vertexCount(); ++v) {
        const V3 p = pos(m, v);
        // which lattice edge the vertex is on: the coordinate furthest from the lattice
        int axis = 0, base[3];
        double worst = -1;
        for (int a = 0; a < 3; ++a) {
            const double g = p[a] / s.cellSize, off = std::abs(g - std::round(g));
            base[a] = int(std::lround(g));
            if (off > worst) worst = off, axis = a;
        }
        base[axis] = int(std::floor(p[axis] / s.cellSize));
        auto it = crossings.find({base[0], base[1], base[2], axis});
        if (it == crossings.end()) continue;
        ++matched;
        EXPECT_NEAR(p[axis], it->second, 1e-3 * s.cellSize);
    }
    EXPECT_EQ(matched, crossings.size());
    expectClosedManifold(m, topology(m).euler, topology(m).components);  // closed, whatever its genus
}

TEST(MarchingCubes, ReusedExtractorGivesIdenticalOutput) {
    MarchingCubes mc(fluidSettings());
    const Cloud big = sphereCloud(kCentre, kSphereR);
    const SurfaceMesh a = extract(mc, big);
    Cloud small;
    small.add(0, 0, 0);
    (void)extract(mc, small);
    const SurfaceMesh b = extract(mc, big);
    EXPECT_EQ(a.positions, b.positions);
    EXPECT_EQ(a.normals, b.normals);
    EXPECT_EQ(a.indices, b.indices);
}

/// The meshes of `c` extracted with t1 and with t2 OpenMP threads (fresh extractors each).
std::pair<SurfaceMesh, SurfaceMesh> extractWithThreads(const MarchingCubesSettings& s, const Cloud& c, int t1, int t2) {
    const int saved = omp_get_max_threads();
    omp_set_num_threads(t1);
    MarchingCubes first(s);
    SurfaceMesh a = extract(first, c);
    omp_set_num_threads(t2);
    MarchingCubes second(s);
    SurfaceMesh b = extract(second, c);
    omp_set_num_threads(saved);
    return {std::move(a), std::move(b)};
}

TEST(MarchingCubes, ResultDoesNotDependOnThreadCount) {
    // The density is gathered block by block in a fixed order and the per-block results are
    // concatenated in sorted block order, so the mesh is bit-identical for any thread count.
    Cloud c = sphereCloud(kCentre, kSphereR);
    std::mt19937 rng(11);
    std::normal_distribution<double> jitter(0.0, 0.3 * kR);
    for (std::size_t i = 0; i < c.size(); ++i) {
        c.x[i] += float(jitter(rng));
        c.y[i] += float(jitter(rng));
        c.z[i] += float(jitter(rng));
    }
    const auto [a, b] = extractWithThreads(fluidSettings(), c, 1, 4);
    ASSERT_GT(a.triangleCount(), 0u);
    EXPECT_EQ(a.positions, b.positions);
    EXPECT_EQ(a.normals, b.normals);
    EXPECT_EQ(a.indices, b.indices);
    expectClosedManifold(a, topology(a).euler, topology(a).components);
}


// ---- narrow band: the same mesh as the full extraction ----

/// Extracts `c` twice, narrow band (default) and full (every stored vertex summed exactly),
/// and expects bit-identical meshes; returns the narrow-band stats.
MarchingCubes::Stats expectSameAsFull(const Cloud& c, MarchingCubesSettings s) {
    s.narrowBand = true;
    s.narrowBandMinInterior = 0.f;  // even where it would not pay
    MarchingCubes narrow(s);
    const SurfaceMesh a = extract(narrow, c);
    s.narrowBand = false;
    MarchingCubes full(s);
    const SurfaceMesh b = extract(full, c);
    EXPECT_GT(b.triangleCount(), 0u);
    EXPECT_EQ(a.triangleCount(), b.triangleCount());
    EXPECT_EQ(a.vertexCount(), b.vertexCount());
    EXPECT_TRUE(a.positions == b.positions) << "vertex positions differ";
    EXPECT_TRUE(a.normals == b.normals) << "normals differ";
    EXPECT_TRUE(a.indices == b.indices) << "indices differ";
    EXPECT_EQ(narrow.lastStats().triangles, full.lastStats().triangles);
    EXPECT_EQ(full.lastStats().verticesBounded, 0u);
    {  // and the same on one thread as on three (the scatter's fixed order)
        const int saved = omp_get_max_threads();
        s.narrowBand = true;
        omp_set_num_threads(1);
        MarchingCubes one(s);
        const SurfaceMesh d = extract(one, c);
        omp_set_num_threads(3);
        MarchingCubes three(s);
        const SurfaceMesh e = extract(three, c);
        omp_set_num_threads(saved);
        EXPECT_TRUE(d.positions == a.positions && d.indices == a.indices) << "1 thread differs";
        EXPECT_TRUE(e.positions == a.positions && e.normals == a.normals && e.indices == a.indices)
            << "3 threads differ";
    }
    EXPECT_LE(narrow.lastStats().verticesSampled, full.lastStats().verticesSampled);
    return narrow.lastStats();
}

Cloud jittered(Cloud c, double sigma, unsigned seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> jitter(0.0, sigma);
    for (std::size_t i = 0; i < c.size(); ++i) {
        c.x[i] += float(jitter(rng));
        c.y[i] += float(jitter(rng));
        c.z[i] += float(jitter(rng));
    }
    return c;
}

Cloud boxCloud(const V3& o, int nx, int ny, int nz, double spacing) {
    Cloud c;
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) c.add(o[0] + i * spacing, o[1] + j * spacing, o[2] + k * spacing);
    return c;
}

TEST(MarchingCubes, NarrowBandMatchesFullOnPackedBlock) {
    // a packed block 24 particles on a side: most of its volume is proved inside by the bound
    const MarchingCubes::Stats st = expectSameAsFull(boxCloud({-1.234, 0.51, 7.9}, 24, 24, 24, kSpacing), fluidSettings());
    EXPECT_GT(st.verticesBounded, st.verticesSampled / 4) << "the interior was not skipped";
}

TEST(MarchingCubes, NarrowBandMatchesFullOnSphere) {
    expectSameAsFull(sphereCloud(kCentre, kSphereR), fluidSettings());
    // and under jitter, with an iso level near the bulk density (little can be proved)
    MarchingCubesSettings s = fluidSettings();
    s.isoDensity = float(0.9 * kRho0);
    expectSameAsFull(jittered(sphereCloud(kCentre, kSphereR), 0.2 * kR, 5), s);
}

TEST(MarchingCubes, NarrowBandMatchesFullOnThinSheet) {
    // one and two layers of particles: nothing is proved inside, the iso surface is a slab
    expectSameAsFull(boxCloud({0.03, -0.4, 0.2}, 40, 1, 30, kSpacing), fluidSettings());
    expectSameAsFull(boxCloud({0.03, -0.4, 0.2}, 40, 30, 2, kSpacing), fluidSettings());
}

TEST(MarchingCubes, NarrowBandRunsOnlyWhereItPays) {
    // a thin sheet has no interior: the default settings skip the bound (same mesh anyway)
    MarchingCubes mc(fluidSettings());
    const Cloud sheet = boxCloud({0.03, -0.4, 0.2}, 40, 30, 2, kSpacing);
    const SurfaceMesh a = extract(mc, sheet);
    EXPECT_EQ(mc.lastStats().verticesBounded, 0u);
    MarchingCubesSettings s = fluidSettings();
    s.narrowBand = false;
    MarchingCubes full(s);
    EXPECT_TRUE(a.indices == extract(full, sheet).indices);
    // a block 40 particles on a side is mostly interior: the bound runs
    (void)extract(mc, boxCloud({0.5, 0.5, 0.5}, 40, 40, 40, kSpacing));
    EXPECT_GT(mc.lastStats().verticesBounded, mc.lastStats().verticesSampled);
}

TEST(MarchingCubes, NarrowBandMatchesFullOnTwoBlobs) {
    Cloud c = sphereCloud({0, 0, 0}, 6 * kSpacing);
    const Cloud d = sphereCloud({2.0, 0.3, -0.1}, 8 * kSpacing);
    for (std::size_t i = 0; i < d.size(); ++i) c.add(d.x[i], d.y[i], d.z[i]);
    expectSameAsFull(c, fluidSettings());
}

TEST(MarchingCubes, NarrowBandMatchesFullOnJitteredLatticeAndBubbles) {
    // a jittered block with holes: one missing particle (a dip of the field, no bubble), a
    // cavity of a few particles (a small bubble), and a random cloud
    Cloud block = jittered(boxCloud({0.5, 0.5, 0.5}, 20, 20, 20, kSpacing), 0.1 * kR, 9);
    Cloud holed;
    const V3 small = {0.5 + 6 * kSpacing, 0.5 + 6 * kSpacing, 0.5 + 6 * kSpacing};
    const V3 cavity = {0.5 + 13 * kSpacing, 0.5 + 12 * kSpacing, 0.5 + 11 * kSpacing};
    for (std::size_t i = 0; i < block.size(); ++i) {
        const V3 p = {block.x[i], block.y[i], block.z[i]};
        if (norm(sub(p, small)) < 0.5 * kSpacing || norm(sub(p, cavity)) < 1.6 * kSpacing) continue;
        holed.add(p[0], p[1], p[2]);
    }
    ASSERT_LT(holed.size(), block.size());
    const MarchingCubes::Stats st = expectSameAsFull(holed, fluidSettings());
    EXPECT_GT(st.verticesBounded, 0u);
    MarchingCubes full([] { MarchingCubesSettings s = fluidSettings(); s.narrowBand = false; return s; }());
    const Topology t = topology(extract(full, holed));
    EXPECT_EQ(t.components, 2) << "the cavity should be a bubble inside the block";
    // random particles, and the settings of the brute-force test (support over 3.5 cells)
    Cloud blob;
    std::mt19937 rng(21);
    std::uniform_real_distribution<double> u(-0.6, 0.6);
    for (int i = 0; i < 3000; ++i) blob.add(u(rng), u(rng), u(rng));
    expectSameAsFull(blob, fluidSettings());
    MarchingCubesSettings s;
    s.cellSize = 0.1f;
    s.supportRadius = 0.35f;
    s.particleMass = 2.0f;
    s.isoDensity = 20.0f;
    expectSameAsFull(blob, s);
}

TEST(MarchingCubes, ReusedMeshIsOverwritten) {
    // the output mesh keeps its storage between calls: a smaller mesh after a bigger one (and
    // a bigger after a smaller) must equal a fresh extraction, and an empty input leaves it empty
    const Cloud big = sphereCloud(kCentre, kSphereR);
    const Cloud small = sphereCloud({0.2, 0.1, -0.3}, 3 * kSpacing);
    MarchingCubes mc(fluidSettings());
    SurfaceMesh m;
    for (const Cloud* c : {&big, &small, &big}) {
        mc.extract(c->x.data(), c->y.data(), c->z.data(), c->size(), m);
        MarchingCubes fresh(fluidSettings());
        const SurfaceMesh f = extract(fresh, *c);
        ASSERT_GT(f.triangleCount(), 0u);
        EXPECT_TRUE(m.positions == f.positions);
        EXPECT_TRUE(m.normals == f.normals);
        EXPECT_TRUE(m.indices == f.indices);
    }
    mc.extract(big.x.data(), big.y.data(), big.z.data(), 0, m);
    EXPECT_EQ(m.positions.size() + m.normals.size() + m.indices.size(), 0u);
    mc.extract(big.x.data(), big.y.data(), big.z.data(), big.size(), m);
    MarchingCubesSettings bad = fluidSettings();
    bad.isoDensity = -1.f;
    MarchingCubes invalid(bad);
    invalid.extract(big.x.data(), big.y.data(), big.z.data(), big.size(), m);
    EXPECT_EQ(m.positions.size() + m.normals.size() + m.indices.size(), 0u);
}

TEST(MarchingCubes, ChunkedBinningDoesNotDependOnThreadCount) {
    // enough particles for the binning to split the input into chunks (one a thread), in a
    // shuffled order so that every chunk holds particles of most bins: the stable sort and
    // the merged bins must give the same mesh for 1, 2 and 3 threads, narrow band and full
    Cloud block = jittered(boxCloud({-0.37, 0.81, 1.3}, 30, 28, 26, kSpacing), 0.1 * kR, 31);
    std::vector<std::size_t> order(block.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::shuffle(order.begin(), order.end(), std::mt19937(7));
    Cloud c;
    for (std::size_t i : order) c.add(block.x[i], block.y[i], block.z[i]);
    ASSERT_GT(c.size(), 3u * 4096u);
    const int saved = omp_get_max_threads();
    for (bool narrow : {true, false}) {
        MarchingCubesSettings s = fluidSettings();
        s.narrowBand = narrow;
        s.narrowBandMinInterior = 0.f;
        omp_set_num_threads(1);
        MarchingCubes one(s);
        const SurfaceMesh a = extract(one, c);
        ASSERT_GT(a.triangleCount(), 0u);
        for (int threads : {2, 3}) {
            omp_set_num_threads(threads);
            MarchingCubes mc(s);
            const SurfaceMesh b = extract(mc, c);
            EXPECT_TRUE(a.positions == b.positions) << threads << " threads, narrow " << narrow;
            EXPECT_TRUE(a.normals == b.normals) << threads << " threads, narrow " << narrow;
            EXPECT_TRUE(a.indices == b.indices) << threads << " threads, narrow " << narrow;
        }
    }
    omp_set_num_threads(saved);
}

TEST(MarchingCubes, SparseBlocksMatchDenseBlocks) {
    // A blob alone (its blocks are found through a dense grid over their bounding box) and the
    // same blob with a far one above it in z (a sparse bounding box: found through the hash
    // map): the far blob's blocks sort after the first one's, so the first mesh is a prefix
    // of the second, bit for bit.
    const Cloud a = jittered(boxCloud({0.3, -0.2, 0.1}, 12, 10, 9, kSpacing), 0.1 * kR, 3);
    Cloud ab = a;
    const Cloud far = sphereCloud({0.4, 0.1, 900.0}, 5 * kSpacing);
    for (std::size_t i = 0; i < far.size(); ++i) ab.add(far.x[i], far.y[i], far.z[i]);
    MarchingCubesSettings s = fluidSettings();
    s.narrowBandMinInterior = 0.f;
    MarchingCubes mc(s);
    const SurfaceMesh ma = extract(mc, a);
    const SurfaceMesh mab = extract(mc, ab);
    ASSERT_GT(ma.triangleCount(), 0u);
    ASSERT_GT(mab.triangleCount(), ma.triangleCount());
    EXPECT_TRUE(std::equal(ma.positions.begin(), ma.positions.end(), mab.positions.begin()));
    EXPECT_TRUE(std::equal(ma.normals.begin(), ma.normals.end(), mab.normals.begin()));
    EXPECT_TRUE(std::equal(ma.indices.begin(), ma.indices.end(), mab.indices.begin()));
    expectSameAsFull(ab, s);
}

// ---- anisotropic kernels (Yu & Turk 2013) ----

MarchingCubesSettings anisoSettings() {
    MarchingCubesSettings s = fluidSettings();
    s.kernel = SurfaceKernel::Anisotropic;
    return s;
}

/// z range of the mesh's vertices within `margin` of the x/y bounding box of the cloud's interior
std::pair<double, double> innerHeightRange(const SurfaceMesh& m, double x0, double x1, double y0, double y1, bool top) {
    double lo = 1e30, hi = -1e30;
    for (std::uint32_t v = 0; v < m.vertexCount(); ++v) {
        const V3 p = pos(m, v);
        if (p[0] < x0 || p[0] > x1 || p[1] < y0 || p[1] > y1) continue;
        if ((m.normals[3 * v + 2] > 0.f) != top) continue;
        lo = std::min(lo, p[2]);
        hi = std::max(hi, p[2]);
    }
    return {lo, hi};
}

TEST(AnisotropicSurface, OneLayerSheetIsOneSlabHoldingItsWater) {
    // One layer of particles (spacing 2r, the rest lattice) lying on a plane: each holds
    // (2r)^3 of water, so the sheet holds a slab one spacing thick. The isotropic field breaks
    // it into pieces or swells it to the support's reach; the anisotropic kernels flatten
    // across the sheet and give one closed slab whose enclosed volume (divergence theorem)
    // is that of the particles.
    const int nx = 40, ny = 30;
    const Cloud sheet = boxCloud({0.013, -0.4, 0.2}, nx, ny, 1, kSpacing);
    const double water = double(nx) * ny * kSpacing * kSpacing * kSpacing;
    MarchingCubes aniso(anisoSettings());
    const SurfaceMesh a = extract(aniso, sheet);
    ASSERT_GT(a.triangleCount(), 0u);
    const Topology ta = topology(a);
    EXPECT_EQ(ta.components, 1);
    EXPECT_TRUE(ta.closedOriented);
    const double va = volume(a, {0, 0, 0});
    MarchingCubes iso(fluidSettings());
    const SurfaceMesh b = extract(iso, sheet);
    const double vb = volume(b, {0, 0, 0});
    std::printf("sheet %dx%d: water %.5f m3, anisotropic %.5f (%.3f), isotropic %.5f (%.3f), components %d / %d\n", nx,
                ny, water, va, va / water, vb, vb / water, ta.components, topology(b).components);
    EXPECT_NEAR(va / water, 1.0, 0.1);  // measured 0.940 (isotropic: 0.745)
    // flat on top and below, away from the edges (3 h in), to a fraction of a cell
    const double x0 = 0.013 + 12 * kR, x1 = 0.013 + (nx - 1) * kSpacing - 12 * kR;
    const double y0 = -0.4 + 12 * kR, y1 = -0.4 + (ny - 1) * kSpacing - 12 * kR;
    const auto top = innerHeightRange(a, x0, x1, y0, y1, true), bottom = innerHeightRange(a, x0, x1, y0, y1, false);
    std::printf("sheet top %.5f..%.5f bottom %.5f..%.5f (plane 0.2)\n", top.first, top.second, bottom.first, bottom.second);
    EXPECT_LT(top.second - top.first, 0.1 * kR);
    EXPECT_LT(bottom.second - bottom.first, 0.1 * kR);
    // and no thicker than the water it holds: one spacing, within 15%
    EXPECT_NEAR(top.first - bottom.second, kSpacing, 0.15 * kSpacing);
}

TEST(AnisotropicSurface, ThinStreamIsOneSheetNoThickerThanItsWater) {
    // a stream three particles wide and one deep, down a 10% slope
    Cloud c;
    const int nx = 80, ny = 3;
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) c.add(0.31 + i * kSpacing, -0.2 + j * kSpacing, 1.0 - 0.1 * i * kSpacing);
    const double water = double(nx) * ny * kSpacing * kSpacing * kSpacing;
    MarchingCubes aniso(anisoSettings());
    const SurfaceMesh a = extract(aniso, c);
    const Topology t = topology(a);
    const double v = volume(a, {0, 0, 0});
    MarchingCubes iso(fluidSettings());
    const SurfaceMesh b = extract(iso, c);
    std::printf("stream %dx%d: water %.5f, anisotropic %.5f (%.3f), isotropic %.5f (%.3f) components %d / %d\n", nx, ny,
                water, v, v / water, volume(b, {0, 0, 0}), volume(b, {0, 0, 0}) / water, t.components,
                topology(b).components);
    EXPECT_EQ(t.components, 1);
    EXPECT_TRUE(t.closedOriented);
    // measured 0.755 of its water (isotropic: 0.36, the ends of each blob)
    EXPECT_LT(v, 1.1 * water) << "the stream grew thicker than its water";
    EXPECT_GT(v, 0.7 * water);
}

TEST(AnisotropicSurface, SparseChainOfClumpsIsOneSheetHoldingItsWater) {
    // A thin stream as the solver leaves it at r = 4.5 m (h = 18 m; the bundled Jacksboro
    // flood): clumps of 4 and 3 particles (a 2 x 2 square, a triangle, one spacing 2r apart)
    // every 25 m down a 10% slope. Within r_i = h a clump sees only itself, under N_eps: its
    // kernels stay small and round (k_n h) and the chain falls apart. Within the paper's
    // r_i = 2h it sees the clumps next to it along the line, its kernel stretches along it and
    // the chain is one sheet. Its enclosed volume depends on the iso level, as a sparse chain's
    // must (the water between the clumps is spread thin or swollen): at a box's default iso
    // (0.5 rho0) it holds less than its water, at a terrain's default 0.25 rho0 (renderIso) the
    // low level swells it (within r_i = h, in 14 pieces, 0.87).
    const double r = 4.5, sp = 2 * r, pitch = 25.0, slope = 0.1;
    const int clumps = 16;
    Cloud c;
    for (int i = 0; i < clumps; ++i) {
        const double x0 = 100.0 + i * pitch;
        auto add = [&](double dx, double dy) { c.add(x0 + dx, 37.0 + dy, 500.0 - slope * (x0 + dx)); };
        add(0, 0);
        add(sp, 0);
        add(0.5 * sp, sp);
        if (i % 2 == 0) add(1.5 * sp, sp);
    }
    const double water = double(c.size()) * sp * sp * sp;
    MarchingCubesSettings s;
    s.kernel = SurfaceKernel::Anisotropic;
    s.cellSize = float(r);
    s.supportRadius = float(4 * r);
    s.particleMass = float(kRho0 * sp * sp * sp);
    struct Case {
        double iso, lo, hi;  // iso / rho0, and the enclosed volume's bounds / the water
    };
    for (const Case& k : {Case{0.5, 0.35, 1.0}, Case{0.25, 1.0, 1.6}}) {  // measured 0.438, 1.509
        s.isoDensity = float(k.iso * kRho0);
        s.anisotropy.neighbourRadius = 2.f;
        MarchingCubes mc(s);
        const SurfaceMesh a = extract(mc, c);
        const Topology t = topology(a);
        const double v = volume(a, {100, 37, 480});
        MarchingCubesSettings narrow = s;
        narrow.anisotropy.neighbourRadius = 1.f;
        MarchingCubes mcNarrow(narrow);
        const int piecesNarrow = topology(extract(mcNarrow, c)).components;
        std::printf("chain of %d clumps, iso %.2f rho0: water %.0f m3, r_i = 2h: %.0f (%.3f), components %d; r_i = h: "
                    "components %d\n", clumps, k.iso, water, v, v / water, t.components, piecesNarrow);
        EXPECT_EQ(t.components, 1) << "iso " << k.iso;
        EXPECT_TRUE(t.closedOriented);
        EXPECT_GT(piecesNarrow, clumps / 2) << "within h the clumps should not see each other";
        EXPECT_GT(v / water, k.lo) << "iso " << k.iso;
        EXPECT_LT(v / water, k.hi) << "iso " << k.iso << ": the chain grew thicker than its water";
    }
}

TEST(AnisotropicSurface, PoolSurfaceIsFlat) {
    // a pool 30 x 30 particles wide and 8 deep, jittered by 0.1 r: its top, away from the
    // walls, is flat to a stated fraction of the particle radius
    const int nx = 30, ny = 30, nz = 8;
    const Cloud pool = jittered(boxCloud({0.05, 0.07, 0.0}, nx, ny, nz, kSpacing), 0.1 * kR, 7);
    MarchingCubes aniso(anisoSettings());
    const SurfaceMesh a = extract(aniso, pool);
    EXPECT_EQ(topology(a).components, 1);
    const double x0 = 0.05 + 12 * kR, x1 = 0.05 + (nx - 1) * kSpacing - 12 * kR;
    const double y0 = 0.07 + 12 * kR, y1 = 0.07 + (ny - 1) * kSpacing - 12 * kR;
    const auto top = innerHeightRange(a, x0, x1, y0, y1, true);
    MarchingCubes iso(fluidSettings());
    const auto topIso = innerHeightRange(extract(iso, pool), x0, x1, y0, y1, true);
    std::printf("pool top anisotropic %.5f..%.5f (%.3f r), isotropic %.5f..%.5f (%.3f r), top layer %.5f\n", top.first,
                top.second, (top.second - top.first) / kR, topIso.first, topIso.second,
                (topIso.second - topIso.first) / kR, (nz - 1) * kSpacing);
    // measured 0.17 r (isotropic: 0.50 r); the particles' own heights spread +-0.3 r
    EXPECT_LT(top.second - top.first, 0.25 * kR);
    EXPECT_LT(top.second - top.first, topIso.second - topIso.first);
}

TEST(AnisotropicSurface, MatchesBruteForceField) {
    // the mesh vertices lie on the iso level of the anisotropic field summed directly from the
    // kernels (centres, G, det G) at the vertex, to the error of linear interpolation along a
    // cell edge: largest on the flattened slab's underside (its kernels 0.79 h thick across),
    // and it falls with the cell as interpolation's error does (second order), which a wrong
    // field would not. Measured 0.355 at cell r, 0.122 at r / 2.
    Cloud c = jittered(boxCloud({0.1, 0.2, 0.3}, 12, 9, 2, kSpacing), 0.3 * kR, 3);
    for (int i = 0; i < 5; ++i) c.add(2.0 + i * 0.3, 2.0, 2.0);  // lone drops: the k_n kernel
    const MarchingCubesSettings s = anisoSettings();
    AnisotropicKernels k;
    computeAnisotropicKernels(c.x.data(), c.y.data(), c.z.data(), c.size(), s.supportRadius, s.anisotropy, k);
    const Poly6Kernel W(s.supportRadius);
    auto rho = [&](const V3& p) {
        double sum = 0;
        for (std::size_t j = 0; j < c.size(); ++j) {
            const double d[3] = {p[0] - k.cx[j], p[1] - k.cy[j], p[2] - k.cz[j]};
            const float* g = &k.g[6 * j];
            const double q[3] = {g[0] * d[0] + g[1] * d[1] + g[2] * d[2], g[1] * d[0] + g[3] * d[1] + g[4] * d[2],
                                 g[2] * d[0] + g[4] * d[1] + g[5] * d[2]};
            sum += s.particleMass * k.det[j] * W.W(float(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]));
        }
        return sum;
    };
    double worst[2] = {0, 0};
    for (int level = 0; level < 2; ++level) {
        MarchingCubesSettings sl = s;
        sl.cellSize = s.cellSize / float(1 << level);
        MarchingCubes mc(sl);
        const SurfaceMesh m = extract(mc, c);
        ASSERT_GT(m.vertexCount(), 0u);
        EXPECT_EQ(topology(m).components, 6) << "the sheet and five drops, cell " << sl.cellSize;
        for (std::uint32_t v = 0; v < m.vertexCount(); ++v)
            worst[level] = std::max(worst[level], std::abs(rho(pos(m, v)) / s.isoDensity - 1));
    }
    std::printf("worst |rho / iso - 1| on the vertices: %.4f at cell r, %.4f at r / 2\n", worst[0], worst[1]);
    EXPECT_LT(worst[0], 0.4);
    EXPECT_LT(worst[1], 0.15);
    EXPECT_LT(worst[1], 0.45 * worst[0]) << "the error does not fall like interpolation's";
}

TEST(AnisotropicSurface, ResultDoesNotDependOnThreadCount) {
    const Cloud c = jittered(sphereCloud(kCentre, 6 * kSpacing), 0.3 * kR, 9);
    const auto [a, b] = extractWithThreads(anisoSettings(), c, 1, 3);
    ASSERT_GT(a.triangleCount(), 0u);
    EXPECT_EQ(a.positions, b.positions);
    EXPECT_EQ(a.indices, b.indices);
    expectClosedManifold(a, topology(a).euler, topology(a).components);
}

}  // namespace
}  // namespace gisfluid
