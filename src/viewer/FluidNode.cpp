#include "gisfluid/viewer/FluidNode.h"

#include <osg/CullStack>
#include <osg/Viewport>
#include <osg/Point>
#include <osg/PointSprite>
#include <osg/StateSet>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <unordered_map>

#include "gisfluid/viewer/SceneFrame.h"
#include "gisfluid/viewer/Shaders.h"

namespace gisfluid::viewer {

SurfaceMode surfaceModeFromName(const std::string& name) {
    if (name == "none") return SurfaceMode::None;
    if (name == "particles") return SurfaceMode::Particles;
    return SurfaceMode::Mesh;
}

const char* surfaceModeName(SurfaceMode mode) {
    switch (mode) {
        case SurfaceMode::None: return "none";
        case SurfaceMode::Particles: return "particles";
        case SurfaceMode::Mesh: return "mesh";
    }
    return "mesh";
}

MarchingCubesSettings surfaceSettings(const Simulation& sim, double isoFraction, double cellSize, SurfaceKernel kernel) {
    MarchingCubesSettings s;
    s.kernel = kernel;
    s.cellSize = cellSize > 0.0 ? float(cellSize) : sim.particleRadius();
    s.supportRadius = sim.supportRadius();
    s.particleMass = sim.particleMass();
    s.isoDensity = float(isoFraction * double(sim.restDensity()));
    return s;
}

namespace {
float niceAbove(double v) {
    v = std::max(1e-6, v);
    const double p = std::pow(10.0, std::floor(std::log10(v)));
    for (double m : {1.0, 2.0, 5.0, 10.0})
        if (m * p >= v * (1.0 - 1e-9)) return float(m * p);
    return float(10.0 * p);
}
}  // namespace

float depthRampMax(float particleRadius) { return niceAbove(10.0 * double(particleRadius)); }

DepthRamp::DepthRamp(float particleRadius, double fixedTop)
    : m_least(niceAbove(2.0 * double(particleRadius))), m_top(m_least), m_fixed(fixedTop > 0.0) {
    if (m_fixed) m_top = float(fixedTop);
}

bool DepthRamp::see(float depth) {
    if (m_fixed || !(depth > m_top) || !std::isfinite(depth)) return false;
    m_top = niceAbove(double(depth));
    return true;
}

void DepthRamp::reset() {
    if (!m_fixed) m_top = m_least;
}

float speedRampMax(float particleRadius) { return niceAbove(std::sqrt(2.0 * 9.81 * 10.0 * double(particleRadius))); }

float waterRampTop(WaterColour colour, float particleRadius, float depthTop) {
    return colour == WaterColour::Speed ? speedRampMax(particleRadius) : depthTop;
}

/// A far level's geometry: its own arrays, the fine mesh's state (program, ramp), drawn as
/// triangles, lines (triangles collapsed to an edge) and points (to a point).
struct FluidNode::LevelDrawable {
    osg::ref_ptr<osg::Geometry> geom;
    osg::ref_ptr<osg::Vec3Array> verts, normals;
    osg::ref_ptr<osg::FloatArray> value;
    osg::ref_ptr<osg::DrawElementsUInt> tris, lines, points;
};

/// Before the node's drawables are culled, once a traversal: the level the view wants, from
/// the metres a pixel covers at the fine mesh's nearest point to the eye (FluidNode::levelFor).
class FluidNode::WantedLevel : public osg::NodeCallback {
public:
    void operator()(osg::Node* node, osg::NodeVisitor* nv) override {
        auto* fluid = static_cast<FluidNode*>(node);
        auto* cv = nv ? nv->asCullStack() : nullptr;
        double mpp = 0.0;  // inside the box, or behind the eye: the fine surface
        if (cv && fluid->m_meshGeom && cv->getModelViewMatrix() && cv->getProjectionMatrix() && cv->getViewport()) {
            const osg::BoundingBox& box = fluid->m_meshGeom->getBoundingBox();
            if (box.valid()) {
                const osg::Vec3 eye = cv->getEyeLocal();
                const osg::Vec3 nearest(std::clamp(eye.x(), box.xMin(), box.xMax()), std::clamp(eye.y(), box.yMin(), box.yMax()),
                                        std::clamp(eye.z(), box.zMin(), box.zMax()));
                // a metre across the view there, projected to the window
                const osg::Vec3d at = osg::Vec3d(nearest) * *cv->getModelViewMatrix();
                if (at.z() < 0.0) {
                    const osg::Matrixd pw = *cv->getProjectionMatrix() * cv->getViewport()->computeWindowMatrix();
                    const osg::Vec3d a = at * pw, b = (at + osg::Vec3d(1, 0, 0)) * pw;
                    const double px = std::hypot(b.x() - a.x(), b.y() - a.y());
                    if (px > 0.0 && std::isfinite(px)) mpp = 1.0 / px;
                }
            }
        }
        fluid->m_levelWanted = fluid->levelFor(mpp);
        traverse(node, nv);
    }
};

/// Draws a surface level only where it is the level the view wants (WantedLevel, just before).
class FluidNode::LevelCull : public osg::DrawableCullCallback {
public:
    LevelCull(const FluidNode* node, int level) : m_node(node), m_level(level) {}
    bool cull(osg::NodeVisitor*, osg::Drawable*, osg::RenderInfo*) const override {
        if (m_node->m_levelWanted != m_level) return true;
        m_node->m_levelDrawn = m_level;
        return false;
    }

private:
    const FluidNode* m_node;
    int m_level;
};

FluidNode::~FluidNode() = default;

FluidNode::FluidNode(const Simulation& sim, SurfaceMode mode)
    : m_radius(sim.particleRadius()), m_terrain(sim.terrain()), m_depthTop(depthRampMax(m_radius)), m_shown(mode == SurfaceMode::None ? SurfaceMode::Mesh : mode) {
    setName("fluid");
    setNodeMask(kFluidMask);
    setDataVariance(osg::Object::DYNAMIC);
    setCullCallback(new WantedLevel);
    if (m_shown == SurfaceMode::Mesh)
        buildMeshGeometry();
    else
        buildPointGeometry();
}

void FluidNode::buildMeshGeometry() {
    m_meshGeom = new osg::Geometry;
    ++m_geometriesCreated;
    m_meshGeom->setName("water surface");
    m_meshGeom->setDataVariance(osg::Object::DYNAMIC);
    m_meshGeom->setUseDisplayList(false);
    m_meshGeom->setUseVertexBufferObjects(true);
    m_meshVerts = new osg::Vec3Array;
    m_meshNormals = new osg::Vec3Array;
    m_meshIndices = new osg::DrawElementsUInt(GL_TRIANGLES);
    m_meshGeom->setVertexArray(m_meshVerts.get());
    m_meshGeom->setNormalArray(m_meshNormals.get(), osg::Array::BIND_PER_VERTEX);
    m_meshGeom->addPrimitiveSet(m_meshIndices.get());
    m_meshDepth = new osg::FloatArray;
    m_meshGeom->setVertexAttribArray(kDepthAttrib, m_meshDepth.get(), osg::Array::BIND_PER_VERTEX);
    osg::StateSet* ss = m_meshGeom->getOrCreateStateSet();
    osg::ref_ptr<osg::Program> program = loadProgram("water");
    program->addBindAttribLocation("a_value", kDepthAttrib);
    ss->setAttributeAndModes(program.get(), osg::StateAttribute::ON);
    m_valueMax = new osg::Uniform("u_valueMax", waterRampTop(m_colour, m_radius, m_depthTop));
    ss->addUniform(m_valueMax.get());
    ss->setMode(GL_CULL_FACE, osg::StateAttribute::OFF);
    m_meshGeom->setCullCallback(new LevelCull(this, 0));
    addDrawable(m_meshGeom.get());
    m_lastSerial = 0;
}

void FluidNode::buildPointGeometry() {
    m_pointGeom = new osg::Geometry;
    ++m_geometriesCreated;
    m_pointGeom->setName("water particles");
    m_pointGeom->setDataVariance(osg::Object::DYNAMIC);
    m_pointGeom->setUseDisplayList(false);
    m_pointGeom->setUseVertexBufferObjects(true);
    m_pointVerts = new osg::Vec3Array;
    m_pointPrims = new osg::DrawArrays(GL_POINTS, 0, 0);
    m_pointGeom->setVertexArray(m_pointVerts.get());
    m_pointGeom->addPrimitiveSet(m_pointPrims.get());
    osg::StateSet* ss = m_pointGeom->getOrCreateStateSet();
    ss->setAttributeAndModes(loadProgram("particles").get(), osg::StateAttribute::ON);
    ss->setTextureAttributeAndModes(0, new osg::PointSprite, osg::StateAttribute::ON);
    ss->setMode(GL_VERTEX_PROGRAM_POINT_SIZE, osg::StateAttribute::ON);
    ss->addUniform(new osg::Uniform("u_radius", m_radius));
    m_viewportHeight = new osg::Uniform("u_viewportHeight", m_viewportPx);
    ss->addUniform(m_viewportHeight.get());
    addDrawable(m_pointGeom.get());
    m_lastSerial = 0;
}

SurfaceMode FluidNode::toggle() {
    m_shown = m_shown == SurfaceMode::Mesh ? SurfaceMode::Particles : SurfaceMode::Mesh;
    if (m_shown == SurfaceMode::Mesh && !m_meshGeom) buildMeshGeometry();
    if (m_shown == SurfaceMode::Particles && !m_pointGeom) buildPointGeometry();
    if (m_meshGeom) m_meshGeom->setNodeMask(m_shown == SurfaceMode::Mesh ? ~0u : 0u);
    for (auto& level : m_levels) level->geom->setNodeMask(m_shown == SurfaceMode::Mesh ? ~0u : 0u);
    if (m_pointGeom) m_pointGeom->setNodeMask(m_shown == SurfaceMode::Particles ? ~0u : 0u);
    if (m_snapshot) update(m_snapshot, true);
    return m_shown;
}

void FluidNode::update(const std::shared_ptr<const SimulationSnapshot>& snapshot, bool force) {
    if (!snapshot) return;
    if (!force && snapshot->serial == m_lastSerial) return;
    m_snapshot = snapshot;
    if (m_shown == SurfaceMode::Mesh) {
        // a snapshot without its surface (the view was just switched) keeps the last one drawn
        if (!snapshot->hasMesh) return;
        updateMesh(*snapshot);
    } else {
        updatePoints(*snapshot);
    }
    m_lastSerial = snapshot->serial;
}

WaterColour FluidNode::toggleWaterColour() {
    m_colour = m_colour == WaterColour::Depth ? WaterColour::Speed : WaterColour::Depth;
    if (m_valueMax) m_valueMax->set(waterRampTop(m_colour, m_radius, m_depthTop));
    if (m_snapshot && m_shown == SurfaceMode::Mesh && m_snapshot->hasMesh) updateMesh(*m_snapshot);
    return m_colour;
}

void FluidNode::setDepthRampMax(float top) {
    m_depthTop = top;
    if (m_valueMax && m_colour == WaterColour::Depth) m_valueMax->set(m_depthTop);
}

int FluidNode::levelFor(double metresPerPixel) const {
    int level = 0;
    for (std::size_t k = 0; k < m_levelCells.size(); ++k)
        if (double(m_levelCells[k]) <= metresPerPixel) level = int(k) + 1;
    return level;
}

FluidNode::LevelDrawable& FluidNode::levelDrawable(std::size_t k) {
    while (m_levels.size() <= k) {
        auto d = std::make_unique<LevelDrawable>();
        d->geom = new osg::Geometry;
        ++m_geometriesCreated;
        d->geom->setName("water surface, far level " + std::to_string(m_levels.size() + 1));
        d->geom->setDataVariance(osg::Object::DYNAMIC);
        d->geom->setUseDisplayList(false);
        d->geom->setUseVertexBufferObjects(true);
        d->verts = new osg::Vec3Array;
        d->normals = new osg::Vec3Array;
        d->value = new osg::FloatArray;
        d->tris = new osg::DrawElementsUInt(GL_TRIANGLES);
        d->lines = new osg::DrawElementsUInt(GL_LINES);
        d->points = new osg::DrawElementsUInt(GL_POINTS);
        d->geom->setVertexArray(d->verts.get());
        d->geom->setNormalArray(d->normals.get(), osg::Array::BIND_PER_VERTEX);
        d->geom->setVertexAttribArray(kDepthAttrib, d->value.get(), osg::Array::BIND_PER_VERTEX);
        d->geom->addPrimitiveSet(d->tris.get());
        d->geom->addPrimitiveSet(d->lines.get());
        d->geom->addPrimitiveSet(d->points.get());
        d->geom->setStateSet(m_meshGeom->getOrCreateStateSet());  // the same program and ramp
        d->geom->setCullCallback(new LevelCull(this, int(m_levels.size()) + 1));
        d->geom->setNodeMask(m_meshGeom->getNodeMask());
        addDrawable(d->geom.get());
        m_levels.push_back(std::move(d));
    }
    return *m_levels[k];
}

void FluidNode::updateMesh(const SimulationSnapshot& snap) {
    const SurfaceMesh& mesh = snap.mesh;
    m_triangles = mesh.triangleCount();
    // the particles by column (x, z cells of 4 r): their count and summed speed
    const float cell = 4.f * m_radius, inv = 1.f / cell;
    auto key = [](std::int64_t cx, std::int64_t cz) { return (cx << 32) ^ (cz & 0xffffffff); };
    std::unordered_map<std::int64_t, std::pair<float, int>> cols;
    cols.reserve(snap.size());
    for (std::size_t i = 0; i < snap.size(); ++i) {
        auto& c = cols[key(std::int64_t(std::floor(snap.x[i] * inv)), std::int64_t(std::floor(snap.z[i] * inv)))];
        if (i < snap.speed.size()) c.first += snap.speed[i];
        ++c.second;
    }
    // the summed speed and count of the columns around a vertex: its own, or (ring 1, or
    // always with `wide`) the 3 x 3 around it
    auto around = [&](const float* p, bool wide, float& sum, int& count) {
        const std::int64_t cx = std::int64_t(std::floor(p[0] * inv)), cz = std::int64_t(std::floor(p[2] * inv));
        sum = 0.f;
        count = 0;
        for (int ring = wide ? 1 : 0; ring <= 1 && count == 0; ++ring)
            for (std::int64_t dz = -ring; dz <= ring; ++dz)
                for (std::int64_t dx = -ring; dx <= ring; ++dx) {
                    const auto it = cols.find(key(cx + dx, cz + dz));
                    if (it == cols.end()) continue;
                    sum += it->second.first;
                    count += it->second.second;
                }
    };
    // one mesh's vertices, normals and values (depth or speed) into its arrays
    float deepest = 0.f;  // of the fine surface's vertices (taken after its fill, before the far levels')
    auto fill = [&](const SurfaceMesh& m, osg::Vec3Array& verts, osg::Vec3Array& normals, osg::FloatArray& value) {
        const std::size_t nv = m.vertexCount();
        verts.resize(nv);
        normals.resize(nv);
        value.resize(nv);
        if (nv) {
            std::memcpy(verts[0].ptr(), m.positions.data(), nv * 3 * sizeof(float));
            std::memcpy(normals[0].ptr(), m.normals.data(), nv * 3 * sizeof(float));
        }
        if (m_colour == WaterColour::Depth) {
            // depth per vertex: its height above the terrain under it, capped by the water its
            // column holds (the 3 x 3 columns' particles, (2r)^3 each, over their area): a spray
            // drop high above the ground is one particle's water deep, not the height it flies at
            const float spacing = 2.f * m_radius, perParticle = spacing * spacing * spacing / (9.f * cell * cell);
            for (std::size_t i = 0; i < nv; ++i) {
                float ground = 0.f, sum = 0.f;
                int count = 0;
                const float* p = &m.positions[3 * i];
                if (!m_terrain || !m_terrain->sample(p[0], p[2], ground)) {
                    value[i] = -1.f;
                    continue;
                }
                around(p, true, sum, count);
                value[i] = std::min(std::max(0.f, p[1] - ground), float(count) * perParticle);
                deepest = std::max(deepest, value[i]);
            }
        } else {
            // speed per vertex: the mean speed of the particles in its column, or of the 3 x 3
            // columns around it where its own holds none
            for (std::size_t i = 0; i < nv; ++i) {
                float sum = 0.f;
                int count = 0;
                around(&m.positions[3 * i], false, sum, count);
                value[i] = count ? sum / float(count) : -1.f;
            }
        }
        verts.dirty();
        normals.dirty();
        value.dirty();
    };
    auto setIndices = [](osg::DrawElementsUInt& prims, const std::vector<std::uint32_t>& indices) {
        prims.resize(indices.size());
        if (!indices.empty()) std::memcpy(&prims[0], indices.data(), indices.size() * sizeof(std::uint32_t));
        prims.dirty();
    };
    fill(mesh, *m_meshVerts, *m_meshNormals, *m_meshDepth);
    m_deepest = deepest;
    setIndices(*m_meshIndices, mesh.indices);
    m_meshGeom->dirtyBound();
    // the far levels: those of this snapshot, the ones beyond them emptied
    m_levelCells.clear();
    for (std::size_t k = 0; k < snap.levels.size(); ++k) {
        const SurfaceLevel& level = snap.levels[k];
        LevelDrawable& d = levelDrawable(k);
        fill(level.mesh, *d.verts, *d.normals, *d.value);
        setIndices(*d.tris, level.mesh.indices);
        setIndices(*d.lines, level.lines);
        setIndices(*d.points, level.points);
        d.geom->dirtyBound();
        m_levelCells.push_back(level.cell);
    }
    for (std::size_t k = snap.levels.size(); k < m_levels.size(); ++k) {
        LevelDrawable& d = *m_levels[k];
        d.tris->resize(0), d.lines->resize(0), d.points->resize(0);
        d.tris->dirty(), d.lines->dirty(), d.points->dirty();
    }
}

void FluidNode::updatePoints(const SimulationSnapshot& s) {
    const std::size_t n = s.size();
    m_pointVerts->resize(n);
    for (std::size_t i = 0; i < n; ++i) (*m_pointVerts)[i].set(s.x[i], s.y[i], s.z[i]);
    m_pointPrims->setCount(GLsizei(n));
    m_pointVerts->dirty();
    m_pointPrims->dirty();
    m_pointGeom->dirtyBound();
}

}  // namespace gisfluid::viewer
