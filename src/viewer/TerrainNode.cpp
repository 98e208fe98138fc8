#include "gisfluid/viewer/TerrainNode.h"

#include <osg/KdTree>
#include <osg/PagedLOD>
#include <osgDB/FileNameUtils>
#include <osgDB/ReaderWriter>
#include <osgDB/Registry>
#include <cstdio>
#include <map>
#include <mutex>
#include <osg/StateSet>
#include <osg/Texture2D>
#include <algorithm>
#include <cstring>
#include <cmath>

#include "gisfluid/core/TerrainContact.h"
#include "gisfluid/viewer/SceneFrame.h"
#include "gisfluid/viewer/Shaders.h"

namespace gisfluid::viewer {

namespace {

constexpr int kSlopeTextureUnit = 3;  ///< units 1 and 2: the imagery and the footprint
constexpr int kMaxSlopeTexels = 8192;  ///< what every GL 3 driver takes across a texture

/// The geometry of the nodes (c0..c1) x (r0..r1) of @p t taken every @p stride nodes (the last
/// row and column always included), split as eq. (4.1) splits a cell; a triangle that touches a
/// nodata node is not drawn. At stride 1 this is exactly the surface the fluid touches.
osg::ref_ptr<osg::Geode> buildTile(const Heightfield& t, int c0, int r0, int c1, int r1, int stride,
                                   float fallbackManningN, std::size_t& triangles) {
    std::vector<int> cs, rs;
    for (int c = c0; c < c1; c += stride) cs.push_back(c);
    cs.push_back(c1);
    for (int r = r0; r < r1; r += stride) rs.push_back(r);
    rs.push_back(r1);
    const int nc = int(cs.size()), nr = int(rs.size());
    const float dx = t.dx(), dz = t.dz();
    osg::ref_ptr<osg::Vec3Array> verts = new osg::Vec3Array(std::size_t(nc) * std::size_t(nr));
    osg::ref_ptr<osg::Vec3Array> normals = new osg::Vec3Array(verts->size());
    // the bed's Manning's n at each node (texture unit 0's s: GLSL 1.20 has no named attributes
    // without a program binding, and the fixed texcoord array is per vertex already)
    osg::ref_ptr<osg::FloatArray> manning = new osg::FloatArray(verts->size());
    // The slope at each node, as a texture the hillshade samples per pixel (bilinearly over the
    // quad of four nodes) where the DEM's cells fit one; its coordinates per vertex (unit 1).
    // Why: the normals interpolated per vertex are linear over each of eq. (4.1)'s triangles, so
    // a ridge across the cells' diagonals is shaded as a zigzag of their halves (seen at every
    // zoom where a cell is a few pixels wide); bilinear slopes follow the ridge.
    const bool slopeTexture = nc <= kMaxSlopeTexels && nr <= kMaxSlopeTexels;
    osg::ref_ptr<osg::Image> slopes;
    osg::ref_ptr<osg::Vec2Array> slopeUv;
    if (slopeTexture) {
        slopes = new osg::Image;
        slopes->allocateImage(nc, nr, 1, GL_RG, GL_FLOAT);
        slopes->setInternalTextureFormat(GL_RG32F);
        slopeUv = new osg::Vec2Array(verts->size());
    }
    const int cols = t.cols(), rows = t.rows();
    auto h = [&](int c, int r) { return t.node(c, r); };
    for (int j = 0; j < nr; ++j)
        for (int i = 0; i < nc; ++i) {
            const int c = cs[std::size_t(i)], r = rs[std::size_t(j)];
            const std::size_t k = std::size_t(j) * std::size_t(nc) + std::size_t(i);
            const float y = t.nodeValid(c, r) ? h(c, r) : t.minHeight();
            (*verts)[k].set(float(c) * dx, y, float(r) * dz);
            const float ks = t.bedRoughnessAt(float(c) * dx, float(r) * dz, -1.f);
            (*manning)[k] = ks >= 0.f ? float(stricklerManningN(ks)) : fallbackManningN;
            // Central differences over valid neighbours (one-sided at edges and holes), at the
            // tile's own spacing so that a coarse tile shades like the fine ones it stands for.
            const int s = stride;
            int cl = c, cr = c, rl = r, rr = r;
            if (c - s >= 0 && t.nodeValid(c - s, r)) cl = c - s;
            if (c + s < cols && t.nodeValid(c + s, r)) cr = c + s;
            if (r - s >= 0 && t.nodeValid(c, r - s)) rl = r - s;
            if (r + s < rows && t.nodeValid(c, r + s)) rr = r + s;
            float dhdx = 0.f, dhdz = 0.f;
            if (t.nodeValid(c, r)) {
                if (cr != cl) dhdx = (h(cr, r) - h(cl, r)) / (float(cr - cl) * dx);
                if (rr != rl) dhdz = (h(c, rr) - h(c, rl)) / (float(rr - rl) * dz);
            }
            osg::Vec3 n(-dhdx, 1.f, -dhdz);
            n.normalize();
            (*normals)[k] = n;
            if (slopeTexture) {
                float* texel = reinterpret_cast<float*>(slopes->data(i, j));
                texel[0] = dhdx;
                texel[1] = dhdz;
                (*slopeUv)[k].set((float(i) + 0.5f) / float(nc), (float(j) + 0.5f) / float(nr));
            }
        }
    // Triangles by eq. (4.1)'s split; counter-clockwise seen from above (+y), normals up.
    osg::ref_ptr<osg::DrawElementsUInt> tris = new osg::DrawElementsUInt(GL_TRIANGLES);
    tris->reserve(std::size_t(nc - 1) * std::size_t(nr - 1) * 6);
    for (int j = 0; j + 1 < nr; ++j)
        for (int i = 0; i + 1 < nc; ++i) {
            const unsigned i00 = unsigned(j * nc + i), i10 = i00 + 1, i01 = i00 + unsigned(nc), i11 = i01 + 1;
            const int m0 = cs[std::size_t(i)], m1 = cs[std::size_t(i) + 1];
            const int n0 = rs[std::size_t(j)], n1 = rs[std::size_t(j) + 1];
            const bool v00 = t.nodeValid(m0, n0), v10 = t.nodeValid(m1, n0), v01 = t.nodeValid(m0, n1),
                       v11 = t.nodeValid(m1, n1);
            if (v00 && v01 && v11) {  // triangle 1: (m,n), (m,n+1), (m+1,n+1)
                tris->push_back(i00);
                tris->push_back(i01);
                tris->push_back(i11);
            }
            if (v00 && v10 && v11) {  // triangle 2: (m,n), (m+1,n), (m+1,n+1)
                tris->push_back(i00);
                tris->push_back(i11);
                tris->push_back(i10);
            }
        }
    triangles = tris->size() / 3;
    osg::ref_ptr<osg::Geometry> g = new osg::Geometry;
    g->setName("terrain mesh");
    g->setUseDisplayList(false);
    g->setUseVertexBufferObjects(true);
    g->setVertexArray(verts.get());
    g->setNormalArray(normals.get(), osg::Array::BIND_PER_VERTEX);
    g->setTexCoordArray(0, manning.get(), osg::Array::BIND_PER_VERTEX);
    g->addPrimitiveSet(tris.get());
    osg::ref_ptr<osg::Geode> geode = new osg::Geode;
    geode->addDrawable(g.get());
    osg::StateSet* ss = geode->getOrCreateStateSet();
    if (slopeTexture) {
        g->setTexCoordArray(1, slopeUv.get(), osg::Array::BIND_PER_VERTEX);
        osg::ref_ptr<osg::Texture2D> tex = new osg::Texture2D(slopes.get());
        tex->setFilter(osg::Texture::MIN_FILTER, osg::Texture::LINEAR_MIPMAP_LINEAR);
        tex->setFilter(osg::Texture::MAG_FILTER, osg::Texture::LINEAR);
        tex->setUseHardwareMipMapGeneration(true);
        tex->setWrap(osg::Texture::WRAP_S, osg::Texture::CLAMP_TO_EDGE);
        tex->setWrap(osg::Texture::WRAP_T, osg::Texture::CLAMP_TO_EDGE);
        tex->setResizeNonPowerOfTwoHint(false);
        ss->setTextureAttribute(kSlopeTextureUnit, tex.get(), osg::StateAttribute::ON);
    }
    ss->addUniform(new osg::Uniform("u_slopeTexture", slopeTexture ? 1.f : 0.f));
    // Picking and the cursor read-out intersect this mesh: a k-d tree keeps that fast.
    osg::ref_ptr<osg::KdTreeBuilder> kd = new osg::KdTreeBuilder;
    geode->accept(*kd);
    return geode;
}

// ---- the paged quadtree -------------------------------------------------------------------------

constexpr int kTileCells = 64;  ///< cells across one tile at any level (65 x 65 vertices)
constexpr const char* kTileExtension = "gisfluid_tile";

/// What the pager's loader needs to build a tile: the heightfield, which outlives the viewer.
struct TileSource {
    const Heightfield* terrain = nullptr;
    float fallbackManningN = 0.f;
};
std::mutex g_sourcesMutex;
std::map<int, TileSource> g_sources;
int g_nextSource = 1;

osg::ref_ptr<osg::Node> quadNode(int source, int level, int c0, int r0);

/// The pager's pseudo-loader: "<source>_<level>_<c0>_<r0>.gisfluid_tile" is the four children of
/// that quadtree node, built from the heightfield in memory (on the pager's thread).
class TileLoader : public osgDB::ReaderWriter {
public:
    TileLoader() { supportsExtension(kTileExtension, "gisfluid terrain tile (built in memory)"); }
    const char* className() const override { return "gisfluid terrain tiles"; }
    ReadResult readNode(const std::string& name, const osgDB::Options*) const override {
        if (osgDB::getLowerCaseFileExtension(name) != kTileExtension) return ReadResult::FILE_NOT_HANDLED;
        int source = 0, level = 0, c0 = 0, r0 = 0;
        if (std::sscanf(osgDB::getSimpleFileName(name).c_str(), "%d_%d_%d_%d", &source, &level, &c0, &r0) != 4)
            return ReadResult::FILE_NOT_FOUND;
        {
            std::lock_guard<std::mutex> lock(g_sourcesMutex);
            if (!g_sources.count(source)) return ReadResult::FILE_NOT_FOUND;
        }
        osg::ref_ptr<osg::Group> children = new osg::Group;
        const int half = (kTileCells << level) / 2;
        for (int q = 0; q < 4; ++q) {
            osg::ref_ptr<osg::Node> n = quadNode(source, level - 1, c0 + (q & 1) * half, r0 + (q >> 1) * half);
            if (n) children->addChild(n.get());
        }
        return ReadResult(children.get());
    }
};

void registerTileLoader() {
    static bool once = [] {
        osgDB::Registry::instance()->addReaderWriter(new TileLoader);
        return true;
    }();
    (void)once;
}

/// A quadtree node: its own tile at a stride of 2^level, and, when the camera comes close, its
/// four children from the pager (leaves, level 0, are the full-resolution surface).
osg::ref_ptr<osg::Node> quadNode(int source, int level, int c0, int r0) {
    TileSource src;
    {
        std::lock_guard<std::mutex> lock(g_sourcesMutex);
        const auto it = g_sources.find(source);
        if (it == g_sources.end()) return nullptr;  // the terrain is gone (a late pager request)
        src = it->second;
    }
    const Heightfield& t = *src.terrain;
    const int span = kTileCells << level;
    if (c0 >= t.cols() - 1 || r0 >= t.rows() - 1) return nullptr;
    const int c1 = std::min(c0 + span, t.cols() - 1), r1 = std::min(r0 + span, t.rows() - 1);
    std::size_t triangles = 0;
    osg::ref_ptr<osg::Geode> tile = buildTile(t, c0, r0, c1, r1, 1 << level, src.fallbackManningN, triangles);
    if (level == 0) return tile;
    osg::ref_ptr<osg::PagedLOD> lod = new osg::PagedLOD;
    lod->setCenterMode(osg::LOD::USER_DEFINED_CENTER);
    const osg::BoundingBox& bb = tile->getBoundingBox();
    lod->setCenter(bb.center());
    lod->setRadius(bb.radius());
    // Screen-size ranges: a tile is replaced by its four children once it covers more than
    // ~400 pixels, so each drawn quad stays a few pixels wide and the triangles drawn per
    // frame are bounded by the window's size, not the DEM's.
    lod->setRangeMode(osg::LOD::PIXEL_SIZE_ON_SCREEN);
    lod->addChild(tile.get(), 0.f, 400.f);
    char name[96];
    std::snprintf(name, sizeof name, "%d_%d_%d_%d.%s", source, level, c0, r0, kTileExtension);
    lod->setFileName(1, name);
    lod->setRange(1, 400.f, 1e30f);
    return lod;
}

}  // namespace

TerrainNode::TerrainNode(const Heightfield& t, float fallbackManningN, std::size_t pagedAbove) {
    setName("terrain");
    setNodeMask(kTerrainMask);
    const std::size_t nodes = std::size_t(t.cols()) * std::size_t(t.rows());
    if (nodes <= pagedAbove) {
        // one mesh, exactly the surface the fluid touches
        osg::ref_ptr<osg::Geode> geode = buildTile(t, 0, 0, t.cols() - 1, t.rows() - 1, 1, fallbackManningN, m_triangles);
        m_geometry = geode->getDrawable(0)->asGeometry();
        addChild(geode.get());
    } else {
        // A quadtree of tiles paged in and out by OSG's DatabasePager: full resolution near the
        // camera, coarse far away, a bounded number of triangles per frame whatever the DEM's size.
        registerTileLoader();
        {
            std::lock_guard<std::mutex> lock(g_sourcesMutex);
            m_source = g_nextSource++;
            g_sources[m_source] = TileSource{&t, fallbackManningN};
        }
        int level = 0;
        while ((kTileCells << level) < std::max(t.cols(), t.rows()) - 1) ++level;
        m_levels = level + 1;
        osg::ref_ptr<osg::Node> root = quadNode(m_source, level, 0, 0);
        addChild(root.get());
    }
    osg::StateSet* ss = getOrCreateStateSet();
    ss->setAttributeAndModes(loadProgram("terrain").get(), osg::StateAttribute::ON);
    ss->addUniform(new osg::Uniform("u_minHeight", t.minHeight()));
    ss->addUniform(new osg::Uniform("u_maxHeight", std::max(t.maxHeight(), t.minHeight() + 1e-3f)));
    m_verticalScale = new osg::Uniform("u_verticalScale", 1.0f);
    ss->addUniform(m_verticalScale.get());
    m_showRoughness = new osg::Uniform("u_showRoughness", 0.0f);
    ss->addUniform(m_showRoughness.get());
    m_seaLevel = new osg::Uniform("u_seaLevel", -3.0e38f);  // no sea
    ss->addUniform(m_seaLevel.get());
    m_showImagery = new osg::Uniform("u_showImagery", 0.0f);
    ss->addUniform(m_showImagery.get());
    // node (c, r) at world (c dx, r dz) -> texture ((c + 0.5) / cols, (r + 0.5) / rows)
    ss->addUniform(new osg::Uniform("u_nodeCell", osg::Vec2(t.dx(), t.dz())));
    ss->addUniform(new osg::Uniform("u_nodeCount", osg::Vec2(float(t.cols()), float(t.rows()))));
    ss->addUniform(new osg::Uniform("u_imagery", 1));
    m_showFootprint = new osg::Uniform("u_showFootprint", 0.0f);
    ss->addUniform(m_showFootprint.get());
    m_footprintOrigin = new osg::Uniform("u_footprintOrigin", osg::Vec2(0.f, 0.f));
    ss->addUniform(m_footprintOrigin.get());
    m_footprintSize = new osg::Uniform("u_footprintSize", osg::Vec2(1.f, 1.f));
    ss->addUniform(m_footprintSize.get());
    ss->addUniform(new osg::Uniform("u_footprint", 2));
    ss->addUniform(new osg::Uniform("u_slopes", kSlopeTextureUnit));
    ss->setMode(GL_CULL_FACE, osg::StateAttribute::OFF);
}

TerrainNode::~TerrainNode() {
    if (m_source > 0) {
        std::lock_guard<std::mutex> lock(g_sourcesMutex);
        g_sources.erase(m_source);
    }
}

void TerrainNode::setVerticalScale(float s) { m_verticalScale->set(s); }

void TerrainNode::setSeaLevel(double level) {
    m_seaLevel->set(std::isnan(level) ? -3.0e38f : float(level));
}

void TerrainNode::setImagery(const io::ImageryOnGrid& image) {
    if (image.width <= 0 || image.height <= 0) return;
    osg::ref_ptr<osg::Image> img = new osg::Image;
    img->allocateImage(image.width, image.height, 1, GL_RGBA, GL_UNSIGNED_BYTE);
    std::memcpy(img->data(), image.rgba.data(), image.rgba.size());  // row 0 (north) at t = 0
    osg::ref_ptr<osg::Texture2D> tex = new osg::Texture2D(img.get());
    tex->setFilter(osg::Texture::MIN_FILTER, osg::Texture::LINEAR_MIPMAP_LINEAR);
    tex->setFilter(osg::Texture::MAG_FILTER, osg::Texture::LINEAR);
    tex->setWrap(osg::Texture::WRAP_S, osg::Texture::CLAMP_TO_EDGE);
    tex->setWrap(osg::Texture::WRAP_T, osg::Texture::CLAMP_TO_EDGE);
    tex->setResizeNonPowerOfTwoHint(false);
    // the shader samples it; the fixed-function texture mode stays off
    getOrCreateStateSet()->setTextureAttribute(1, tex.get(), osg::StateAttribute::ON);
    m_hasImagery = true;
}

void TerrainNode::setImageryShown(bool shown) {
    m_imageryShown = shown && m_hasImagery;
    m_showImagery->set(m_imageryShown ? 1.0f : 0.0f);
}

void TerrainNode::setFootprint(const FootprintRaster& f, float depthMax) {
    if (f.empty()) {
        m_footprintSize->set(osg::Vec2(0.f, 0.f));  // nothing inside: the shader tints no cell
        return;
    }
    constexpr int kMaxTexels = 8192;  // what every GL 2 driver takes, and far over a flood's box
    const int k = std::max(1, (std::max(f.cols, f.rows) + kMaxTexels - 1) / kMaxTexels);
    const int w = (f.cols + k - 1) / k, h = (f.rows + k - 1) / k;
    if (!m_footprintImage || m_footprintImage->s() != w || m_footprintImage->t() != h) {
        m_footprintImage = new osg::Image;
        m_footprintImage->allocateImage(w, h, 1, GL_RGBA, GL_UNSIGNED_BYTE);
        osg::ref_ptr<osg::Texture2D> tex = new osg::Texture2D(m_footprintImage.get());
        // nearest: each DEM cell one flat square, as a raster layer is drawn
        tex->setFilter(osg::Texture::MIN_FILTER, osg::Texture::NEAREST);
        tex->setFilter(osg::Texture::MAG_FILTER, osg::Texture::NEAREST);
        tex->setWrap(osg::Texture::WRAP_S, osg::Texture::CLAMP_TO_EDGE);
        tex->setWrap(osg::Texture::WRAP_T, osg::Texture::CLAMP_TO_EDGE);
        tex->setResizeNonPowerOfTwoHint(false);
        tex->setDataVariance(osg::Object::DYNAMIC);
        getOrCreateStateSet()->setTextureAttribute(2, tex.get(), osg::StateAttribute::ON);
    }
    unsigned char* px = m_footprintImage->data();
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
            float d = -1.f;  // the largest of the block's cells (-1: no water over any)
            for (int r = j * k; r < std::min(f.rows, (j + 1) * k); ++r)
                for (int c = i * k; c < std::min(f.cols, (i + 1) * k); ++c)
                    d = std::max(d, f.maxDepth[std::size_t(r) * std::size_t(f.cols) + std::size_t(c)]);
            unsigned char* q = px + 4 * (std::size_t(j) * std::size_t(w) + std::size_t(i));
            q[0] = (unsigned char)std::lround(255.f * std::clamp(d / std::max(depthMax, 1e-6f), 0.f, 1.f));
            q[1] = q[2] = 0;
            q[3] = d >= 0.f ? 255 : 0;
        }
    m_footprintImage->dirty();
    m_footprintOrigin->set(osg::Vec2(float(f.col0), float(f.row0)));
    m_footprintSize->set(osg::Vec2(float(w * k), float(h * k)));  // in cells: a texel holds k x k
}

void TerrainNode::setFootprintShown(bool shown) {
    m_footprintShown = shown;
    m_showFootprint->set(shown ? 1.0f : 0.0f);
}

void TerrainNode::setRoughnessShown(bool shown) {
    m_roughnessShown = shown;
    m_showRoughness->set(shown ? 1.0f : 0.0f);
}

}  // namespace gisfluid::viewer
