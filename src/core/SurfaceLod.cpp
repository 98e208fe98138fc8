/// @file SurfaceLod.cpp
/// Vertex clustering for the water surface's far levels (see SurfaceLod.h).
#include "gisfluid/core/SurfaceLod.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

namespace gisfluid {
namespace {

struct TriangleHash {
    std::size_t operator()(const std::array<std::uint32_t, 3>& t) const {
        std::uint64_t h = 1469598103934665603ull;
        for (std::uint32_t v : t) h = (h ^ v) * 1099511628211ull;
        return std::size_t(h);
    }
};

std::int64_t cubeKey(const float* p, double inv) {
    // 21 bits an axis: +-1M cubes, far more than any DEM's extent in cubes of a particle radius
    auto axis = [&](float v) { return (std::int64_t(std::floor(double(v) * inv)) + (1 << 20)) & 0x1fffff; };
    return (axis(p[0]) << 42) | (axis(p[1]) << 21) | axis(p[2]);
}

std::uint64_t edgeKey(std::uint32_t a, std::uint32_t b) {
    return (std::uint64_t(std::min(a, b)) << 32) | std::max(a, b);
}

SurfaceLevel cluster(const SurfaceMesh& mesh, const std::vector<std::uint32_t>& inLines,
                     const std::vector<std::uint32_t>& inPoints, float cell) {
    if (!(cell > 0.f) || !std::isfinite(cell)) throw std::invalid_argument("clusterVertices: the cube's edge must be > 0");
    const double inv = 1.0 / double(cell);
    const std::size_t nv = mesh.vertexCount();
    SurfaceLevel level;
    level.cell = cell;
    std::vector<float> pos, nrm;  // per cluster: summed positions and normals
    std::vector<std::uint32_t> clusterOf(nv), members;
    std::unordered_map<std::int64_t, std::uint32_t> cubes;
    cubes.reserve(nv / 4 + 16);
    for (std::size_t i = 0; i < nv; ++i) {
        const auto [it, fresh] = cubes.emplace(cubeKey(&mesh.positions[3 * i], inv), std::uint32_t(members.size()));
        if (fresh) {
            members.push_back(0);
            pos.insert(pos.end(), 3, 0.f);
            nrm.insert(nrm.end(), 3, 0.f);
        }
        const std::uint32_t c = it->second;
        clusterOf[i] = c;
        ++members[c];
        for (int k = 0; k < 3; ++k) {
            pos[3 * c + k] += mesh.positions[3 * i + k];
            nrm[3 * c + k] += mesh.normals[3 * i + k];
        }
    }
    // triangles that stay triangles, each once; their edges
    std::vector<std::uint32_t> tris, lines, points;
    std::unordered_set<std::array<std::uint32_t, 3>, TriangleHash> seenTris;
    seenTris.reserve(mesh.triangleCount() / 4 + 16);
    std::unordered_set<std::uint64_t> triEdges, seenLines;
    std::vector<std::uint64_t> collapsedEdges;
    std::vector<std::uint32_t> collapsedPoints;
    for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
        const std::uint32_t a = clusterOf[mesh.indices[t]], b = clusterOf[mesh.indices[t + 1]],
                            c = clusterOf[mesh.indices[t + 2]];
        if (a == b && b == c) {
            collapsedPoints.push_back(a);
        } else if (a == b || b == c || a == c) {
            collapsedEdges.push_back(edgeKey(a, a == b ? c : b));
        } else {
            std::array<std::uint32_t, 3> key{a, b, c};
            std::sort(key.begin(), key.end());
            if (!seenTris.insert(key).second) continue;  // either winding of a triangle already kept
            tris.insert(tris.end(), {a, b, c});
            triEdges.insert(edgeKey(a, b));
            triEdges.insert(edgeKey(b, c));
            triEdges.insert(edgeKey(c, a));
        }
    }
    // the level's own lines and points carried on, then the collapsed triangles'
    for (std::size_t l = 0; l + 1 < inLines.size(); l += 2) {
        const std::uint32_t a = clusterOf[inLines[l]], b = clusterOf[inLines[l + 1]];
        if (a == b)
            collapsedPoints.push_back(a);
        else
            collapsedEdges.push_back(edgeKey(a, b));
    }
    for (std::uint32_t p : inPoints) collapsedPoints.push_back(clusterOf[p]);
    std::vector<std::uint8_t> used(members.size(), 0);
    for (std::uint32_t v : tris) used[v] = 1;
    for (std::uint64_t e : collapsedEdges) {
        if (triEdges.count(e) || !seenLines.insert(e).second) continue;  // drawn by a triangle, or already
        const std::uint32_t a = std::uint32_t(e >> 32), b = std::uint32_t(e & 0xffffffffu);
        lines.insert(lines.end(), {a, b});
        used[a] = used[b] = 1;
    }
    for (std::uint32_t p : collapsedPoints) {
        if (used[p]) continue;  // on a triangle or a line, or already a point
        points.push_back(p);
        used[p] = 1;
    }
    // the clusters in use, renumbered; positions the members' means
    std::vector<std::uint32_t> renumber(members.size(), 0);
    std::uint32_t kept = 0;
    for (std::size_t c = 0; c < members.size(); ++c) {
        if (!used[c]) continue;
        renumber[c] = kept++;
        float n[3] = {nrm[3 * c], nrm[3 * c + 1], nrm[3 * c + 2]};
        const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (len > 0.f) {
            for (float& v : n) v /= len;
        } else {  // opposite normals cancelled (a sheet's two sides): up; the shader is two-sided
            n[0] = 0.f, n[1] = 1.f, n[2] = 0.f;
        }
        for (int k = 0; k < 3; ++k) {
            level.mesh.positions.push_back(pos[3 * c + k] / float(members[c]));
            level.mesh.normals.push_back(n[k]);
        }
    }
    level.mesh.indices.reserve(tris.size());
    for (std::uint32_t v : tris) level.mesh.indices.push_back(renumber[v]);
    for (std::uint32_t v : lines) level.lines.push_back(renumber[v]);
    for (std::uint32_t v : points) level.points.push_back(renumber[v]);
    return level;
}

}  // namespace

SurfaceLevel clusterVertices(const SurfaceLevel& level, float cell) {
    return cluster(level.mesh, level.lines, level.points, cell);
}

SurfaceLevel clusterVertices(const SurfaceMesh& mesh, float cell) { return cluster(mesh, {}, {}, cell); }

std::vector<SurfaceLevel> surfaceLevels(const SurfaceMesh& mesh, const std::vector<float>& cells) {
    std::vector<SurfaceLevel> levels;
    for (float cell : cells) {
        SurfaceLevel next = levels.empty() ? clusterVertices(mesh, cell) : clusterVertices(levels.back(), cell);
        levels.push_back(std::move(next));
    }
    return levels;
}

}  // namespace gisfluid
