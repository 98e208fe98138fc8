// The viewer's scene graph without a GL context: the terrain mesh uses the solver's triangle
// split (eq. 4.1) and skips nodata, the world-to-OSG map, and the fluid geometry updated in place
// (the same osg::Geometry and arrays frame after frame).
#include <algorithm>
#include <gtest/gtest.h>

#include <osgGA/OrbitManipulator>
#include <osgUtil/IntersectionVisitor>
#include <osgUtil/LineSegmentIntersector>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>

#include "gisfluid/core/Scene.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/SyntheticTerrain.h"
#include "BowlWithBlock.h"
#include "gisfluid/viewer/FluidNode.h"
#include "gisfluid/viewer/GpuWater.h"
#include "gisfluid/viewer/Hud.h"
#include "gisfluid/viewer/SceneFrame.h"
#include "gisfluid/viewer/SimulationCallback.h"
#include "gisfluid/viewer/TerrainNode.h"
#include "gisfluid/viewer/ViewerApp.h"

#include <osg/PagedLOD>
#include <osg/Texture2D>
#include <osgDB/ReadFile>

using namespace gisfluid;
using namespace gisfluid::viewer;
using gisfluid::test::BowlWithBlock;

namespace {

/// A bumpy 9 x 7 grid with non-square cells, and one nodata node.
Heightfield bumpy(bool withHole) {
    const int cols = 9, rows = 7;
    std::vector<float> h(cols * rows);
    std::vector<std::uint8_t> valid(cols * rows, 1);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.f, 5.f);
    for (float& v : h) v = u(rng);
    if (withHole) valid[3 * cols + 4] = 0;
    return Heightfield(cols, rows, 2.f, 3.f, h, valid);
}


/// The drawn height under (x, z); @p finest: on the finest tiles of a paged terrain (the LOD's
/// last child at every level), else on what a view would draw.
double heightUnder(osg::Node& node, double x, double z, bool& hit, bool finest = false) {
    osg::ref_ptr<osgUtil::LineSegmentIntersector> li =
        new osgUtil::LineSegmentIntersector(osg::Vec3d(x, 1000.0, z), osg::Vec3d(x, -1000.0, z));
    osgUtil::IntersectionVisitor iv(li.get());
    if (finest) iv.setLODSelectionMode(osgUtil::IntersectionVisitor::USE_HIGHEST_LEVEL_OF_DETAIL);
    node.accept(iv);
    hit = li->containsIntersections();
    return hit ? li->getFirstIntersection().getLocalIntersectPoint().y() : 0.0;
}

/// At @p n random points the drawn terrain is the heightfield's eq. (4.1) surface to 1e-3 m
/// (the other diagonal of a cell would be off by metres).
void expectDrawnIsTheSampledSurface(osg::Node& node, const Heightfield& t, int n, unsigned seed, bool finest) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> ux(0.01f, t.extentX() - 0.01f), uz(0.01f, t.extentZ() - 0.01f);
    for (int i = 0; i < n; ++i) {
        const float x = ux(rng), z = uz(rng);
        float h = 0.f;
        ASSERT_TRUE(t.sample(x, z, h));
        bool hit = false;
        const double drawn = heightUnder(node, x, z, hit, finest);
        ASSERT_TRUE(hit) << x << "," << z;
        EXPECT_NEAR(drawn, h, 1e-3) << "at " << x << "," << z;
    }
}

}  // namespace

TEST(TerrainNode, SameTriangleSplitAsHeightfieldSample) {
    const Heightfield t = bumpy(false);
    osg::ref_ptr<TerrainNode> node = new TerrainNode(t);
    EXPECT_EQ(node->triangleCount(), std::size_t(2 * 8 * 6));
    expectDrawnIsTheSampledSurface(*node, t, 500, 3, false);
}

TEST(TerrainNode, NodataTrianglesAreNotDrawn) {
    const Heightfield t = bumpy(true);
    osg::ref_ptr<TerrainNode> node = new TerrainNode(t);
    // Node (4,3) touches 6 triangles of the split.
    EXPECT_EQ(node->triangleCount(), std::size_t(2 * 8 * 6 - 6));
    bool hit = true;
    heightUnder(*node, 4 * 2.0 + 0.2, 3 * 3.0 + 0.1, hit);
    EXPECT_FALSE(hit);
    float h;
    EXPECT_FALSE(t.sample(4 * 2.f + 0.2f, 3 * 3.f + 0.1f, h));
}

TEST(SceneFrame, WorldToOsgIsZUpAndScalesOnlyHeight) {
    const osg::Vec3d p = osg::Vec3d(1, 2, 3) * worldToOsg(2.0);
    EXPECT_DOUBLE_EQ(p.x(), 1.0);
    EXPECT_DOUBLE_EQ(p.y(), -3.0);  // rows run south: OSG y (north) = -z
    EXPECT_DOUBLE_EQ(p.z(), 4.0);   // up, exaggerated
    EXPECT_GT(worldToOsg(1.0).getRotate().length(), 0.0);
}

TEST(FluidNode, MeshIsUpdatedInPlace) {
    BowlWithBlock water;
    Simulation& sim = water.sim;
    osg::ref_ptr<FluidNode> fluid = new FluidNode(sim, SurfaceMode::Mesh);
    SimulationRunner runner(sim, 1.0 / 30.0);  // synchronous: the surface is built on publish
    const MarchingCubesSettings mc = surfaceSettings(sim, 0.5, -1.0);
    runner.setSurface(&mc);
    runner.publishNow();
    fluid->update(runner.latest());
    // the fine surface, then its far levels (SurfaceLod), each a geometry of its own
    const std::size_t drawables = 1 + runner.latest()->levels.size();
    ASSERT_EQ(runner.latest()->levels.size(), surfaceLevelCells().size());
    ASSERT_EQ(fluid->getNumDrawables(), drawables);
    osg::Geometry* g = fluid->getDrawable(0)->asGeometry();
    std::vector<const osg::Drawable*> levelGeoms;
    for (std::size_t k = 1; k < drawables; ++k) levelGeoms.push_back(fluid->getDrawable(unsigned(k)));
    ASSERT_NE(g, nullptr);
    const osg::Array* verts = g->getVertexArray();
    const osg::PrimitiveSet* prims = g->getPrimitiveSet(0);
    EXPECT_GT(fluid->triangles(), 0u);
    EXPECT_EQ(std::size_t(prims->getNumIndices()), 3 * fluid->triangles());
    const double surface0 = sim.stageMs().surface;
    EXPECT_GT(surface0, 0.0);
    for (int f = 0; f < 5; ++f) {
        runner.advanceFrameNow();
        runner.publishNow();
        fluid->update(runner.latest());
        EXPECT_EQ(fluid->shownSerial(), runner.latest()->serial);
        EXPECT_EQ(fluid->getNumDrawables(), drawables);
        EXPECT_EQ(fluid->getDrawable(0), g);
        for (std::size_t k = 1; k < drawables; ++k) EXPECT_EQ(fluid->getDrawable(unsigned(k)), levelGeoms[k - 1]);
        EXPECT_EQ(g->getVertexArray(), verts);
        EXPECT_EQ(g->getNumPrimitiveSets(), 1u);
        EXPECT_EQ(g->getPrimitiveSet(0), prims);
        EXPECT_EQ(std::size_t(prims->getNumIndices()), 3 * fluid->triangles());
    }
    EXPECT_EQ(fluid->geometriesCreated(), int(drawables));
    // The particles view is built once, on the first toggle, and reused after.
    fluid->toggle();
    fluid->toggle();
    fluid->toggle();
    EXPECT_EQ(fluid->geometriesCreated(), int(drawables) + 1);
    EXPECT_EQ(fluid->shown(), SurfaceMode::Particles);
}

// The far levels: a view draws the coarsest whose cube is no wider than a pixel at the water
// (FluidNode::levelFor), the fine surface where a pixel is smaller than the first level's cube.
TEST(FluidNode, AViewDrawsTheCoarsestLevelWhoseCubeIsNoWiderThanAPixel) {
    // a 100 m pool at r = 1 m (levels of 4, 16 and 64 m cubes) in a bowl 400 m wide
    const Scene scene = BowlWithBlock::bowlScene(400, 20, 1.0);
    auto terrain = std::make_shared<const Heightfield>(makeSyntheticTerrain(scene.terrain.syntheticSpec));
    Simulation sim(resolveConfig(scene, terrain.get()), terrain);
    BlockSpec b;
    b.min[0] = 150; b.min[1] = 2; b.min[2] = 150;
    b.max[0] = 250; b.max[1] = 8; b.max[2] = 250;
    sim.addBlock(b);
    ViewerSettings vs;
    vs.offscreen = true;
    vs.surface = SurfaceMode::Mesh;
    vs.width = 320;
    vs.height = 200;
    ViewerApp app(sim, vs);
    app.simulation().setAutoAdvance(false);
    app.renderFrame();
    FluidNode* fluid = app.fluid();
    ASSERT_NE(fluid, nullptr);
    ASSERT_GT(fluid->triangles(), 0u);
    auto* orbit = dynamic_cast<osgGA::OrbitManipulator*>(app.viewer().getCameraManipulator());
    ASSERT_NE(orbit, nullptr);
    const float r = sim.particleRadius();
    const osg::BoundingBox box = fluid->getDrawable(0)->getBoundingBox();
    int last = -1;
    for (double distance : {60.0, 600.0, 3000.0, 12000.0, 60000.0}) {
        orbit->setCenter(box.center());
        orbit->setDistance(distance);
        app.renderFrame();
        app.renderFrame();  // the cull of a frame whose camera is the manipulator's
        const int level = fluid->levelDrawn();
        // the metres a pixel covers at the water's nearest point, by projecting 1 m there
        osg::Camera* cam = app.viewer().getCamera();
        const osg::Matrixd vpw = cam->getViewMatrix() * cam->getProjectionMatrix() * cam->getViewport()->computeWindowMatrix();
        osg::Vec3d eye, centre, up;
        cam->getViewMatrixAsLookAt(eye, centre, up);
        const osg::Vec3d nearest(std::clamp(eye.x(), double(box.xMin()), double(box.xMax())),
                                 std::clamp(eye.y(), double(box.yMin()), double(box.yMax())),
                                 std::clamp(eye.z(), double(box.zMin()), double(box.zMax())));
        osg::Vec3d side = (nearest - eye) ^ up;
        side.normalize();
        const double mpp = 1.0 / ((nearest + side) * vpw - nearest * vpw).length();
        SCOPED_TRACE("distance " + std::to_string(distance) + " m, a pixel " + std::to_string(mpp) + " m: level " +
                     std::to_string(level));
        std::printf("distance %.0f m: a pixel %.2f m, level %d drawn\n", distance, mpp, level);
        EXPECT_GE(level, last);  // farther, never finer
        last = level;
        // the level's cube is no wider than a pixel, the next level's wider
        if (level > 0) {
            EXPECT_LE(surfaceLevelCells()[std::size_t(level) - 1] * r, mpp * 1.05);
        }
        if (level < int(surfaceLevelCells().size())) {
            EXPECT_GT(surfaceLevelCells()[std::size_t(level)] * r, mpp * 0.95);
        }
    }
    // 60 km away a pixel is ~160 m, the 100 m pool under one: still drawn (no small-feature
    // culling), as the coarsest level
    EXPECT_EQ(last, int(surfaceLevelCells().size()));
}

TEST(FluidNode, WaterIsColouredByDepthThenBySpeed) {
    // a_value per vertex: its height above the terrain under it, at most its column's water;
    // after key u (toggle), the mean
    // speed of the particles in its column, so between the slowest and the fastest particle
    BowlWithBlock water;
    Simulation& sim = water.sim;
    const std::shared_ptr<const Heightfield>& terrain = water.terrain;
    osg::ref_ptr<FluidNode> fluid = new FluidNode(sim, SurfaceMode::Mesh);
    SimulationRunner runner(sim, 1.0 / 30.0);
    const MarchingCubesSettings mc = surfaceSettings(sim, 0.5, -1.0);
    runner.setSurface(&mc);
    for (int f = 0; f < 10; ++f) runner.advanceFrameNow();  // the block starts to fall: speeds > 0
    runner.publishNow();
    fluid->update(runner.latest());
    osg::Geometry* g = fluid->getDrawable(0)->asGeometry();
    ASSERT_NE(g, nullptr);
    const SimulationSnapshot& s = *runner.latest();
    const auto* values = dynamic_cast<const osg::FloatArray*>(g->getVertexAttribArray(6));
    ASSERT_NE(values, nullptr);
    ASSERT_EQ(values->size(), s.mesh.vertexCount());
    ASSERT_GT(values->size(), 0u);
    EXPECT_EQ(fluid->waterColour(), WaterColour::Depth);
    // the depth is the height above the terrain, capped by the water of the 3 x 3 columns
    // (x, z cells of 4 r) around the vertex: their particles' (2r)^3 each over their area,
    // counted here particle by particle
    const float r = sim.particleRadius(), cell = 4.f * r, spacing = 2.f * r;
    int sampled = 0, capped = 0;
    for (std::size_t i = 0; i < values->size(); ++i) {
        const float* p = &s.mesh.positions[3 * i];
        float ground = 0.f;
        if (!terrain->sample(p[0], p[2], ground)) continue;
        const double cx = std::floor(p[0] / cell), cz = std::floor(p[2] / cell);
        int count = 0;
        for (std::size_t j = 0; j < s.size(); ++j)
            if (std::abs(std::floor(s.x[j] / cell) - cx) <= 1 && std::abs(std::floor(s.z[j] / cell) - cz) <= 1) ++count;
        const float column = float(count) * spacing * spacing * spacing / (9.f * cell * cell);
        const float height = std::max(0.f, p[1] - ground);
        EXPECT_NEAR((*values)[i], std::min(height, column), 1e-4f);
        capped += column < height;
        ++sampled;
    }
    EXPECT_GT(sampled, 100);
    // the block is still falling, in the air above the bowl: all of it reads its column's water
    EXPECT_EQ(capped, sampled) << "the falling block reads as deep as the height it falls from";
    EXPECT_EQ(fluid->toggleWaterColour(), WaterColour::Speed);
    const auto [lo, hi] = std::minmax_element(s.speed.begin(), s.speed.end());
    ASSERT_EQ(s.speed.size(), s.size());
    EXPECT_GT(*hi, 0.1f);
    int coloured = 0;
    for (std::size_t i = 0; i < values->size(); ++i) {
        if ((*values)[i] < 0.f) continue;  // no particle in or around its column
        EXPECT_GE((*values)[i], *lo - 1e-4f);
        EXPECT_LE((*values)[i], *hi + 1e-4f);
        ++coloured;
    }
    EXPECT_GT(coloured, int(values->size()) / 2);
    EXPECT_EQ(fluid->toggleWaterColour(), WaterColour::Depth);
}

TEST(FluidNode, ParticlesModeBuildsNoSurface) {
    Scene scene;
    scene.terrain.synthetic = true;
    scene.fluid.particleRadius = 0.5;
    auto terrain = std::make_shared<const Heightfield>(makeSyntheticTerrain(scene.terrain.syntheticSpec));
    Simulation sim(resolveConfig(scene, terrain.get()), terrain);
    BlockSpec b;
    b.min[0] = 40; b.min[1] = 1; b.min[2] = 40;
    b.max[0] = 44; b.max[1] = 3; b.max[2] = 44;
    const std::size_t n = sim.addBlock(b);
    osg::ref_ptr<FluidNode> fluid = new FluidNode(sim, SurfaceMode::Particles);
    SimulationRunner runner(sim, 1.0 / 30.0);  // no surface settings: the snapshot has no mesh
    runner.publishNow();
    EXPECT_FALSE(runner.latest()->hasMesh);
    fluid->update(runner.latest());
    EXPECT_EQ(sim.stageMs().surface, 0.0);
    EXPECT_EQ(fluid->triangles(), 0u);
    const osg::Geometry* g = fluid->getDrawable(0)->asGeometry();
    EXPECT_EQ(g->getVertexArray()->getNumElements(), n);
}

namespace {

/// Loads every paged child of @p node down to the leaves (what the pager does near the camera).
void loadAllTiles(osg::Node* node, int& pagedLods) {
    if (auto* plod = dynamic_cast<osg::PagedLOD*>(node)) {
        ++pagedLods;
        if (plod->getNumChildren() < 2) {
            osg::ref_ptr<osg::Node> children = osgDB::readNodeFile(plod->getFileName(1));
            ASSERT_TRUE(children) << plod->getFileName(1);
            plod->addChild(children.get());
        }
    }
    if (osg::Group* g = node->asGroup())
        for (unsigned i = 0; i < g->getNumChildren(); ++i) loadAllTiles(g->getChild(i), pagedLods);
}

}  // namespace

TEST(TerrainNode, APagedQuadtreesLeavesAreTheFullResolutionSurface) {
    // 300 x 200 nodes drawn as a paged quadtree (forced: pagedAbove = 0): the tiles cover the
    // whole DEM, and its leaves, loaded as the pager would, are the surface the fluid touches.
    const int cols = 300, rows = 200;
    std::vector<float> h(std::size_t(cols) * rows);
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) h[std::size_t(r) * cols + c] = 5.f * std::sin(0.11f * c) * std::cos(0.07f * r) + 0.01f * c;
    const Heightfield t(cols, rows, 2.f, 3.f, h);
    osg::ref_ptr<TerrainNode> node = new TerrainNode(t, 0.f, 0);
    ASSERT_TRUE(node->paged());
    EXPECT_EQ(node->levels(), 4);  // 64, 128, 256 cells; the root spans 512 >= 299
    int pagedLods = 0;
    loadAllTiles(node.get(), pagedLods);
    // the tiles that overlap 299 x 199 cells: the root, 2 of span 256, 6 of 128 (leaves: 64)
    EXPECT_EQ(pagedLods, 1 + 2 + 6);
    expectDrawnIsTheSampledSurface(*node, t, 300, 5, true);
}

namespace {
/// Every terrain tile under @p node (its geodes) against its slope texture (unit 3, what
/// terrain.frag shades with): a vertex's texture coordinates (unit 1) are its texel's centre and
/// that texel holds the vertex normal's slope (-nx/ny, -nz/ny). @return the tiles checked.
int expectSlopeTexelsAreTheVertexSlopes(osg::Node* node) {
    int tiles = 0;
    if (osg::Geode* geode = node->asGeode()) {
        const osg::Geometry* g = geode->getDrawable(0)->asGeometry();
        const osg::StateSet* ss = geode->getStateSet();
        EXPECT_TRUE(g && ss);
        if (!g || !ss) return 0;
        const auto* tex = dynamic_cast<const osg::Texture2D*>(ss->getTextureAttribute(3, osg::StateAttribute::TEXTURE));
        EXPECT_TRUE(tex);
        if (!tex) return 0;
        EXPECT_EQ(tex->getFilter(osg::Texture::MAG_FILTER), osg::Texture::LINEAR);  // bilinear in a cell
        const osg::Image* img = tex->getImage();
        const auto* verts = static_cast<const osg::Vec3Array*>(g->getVertexArray());
        const auto* normals = static_cast<const osg::Vec3Array*>(g->getNormalArray());
        const auto* uv = dynamic_cast<const osg::Vec2Array*>(g->getTexCoordArray(1));
        EXPECT_TRUE(img && uv && uv->size() == verts->size());
        if (!img || !uv) return 0;
        EXPECT_EQ(std::size_t(img->s()) * std::size_t(img->t()), verts->size());
        EXPECT_EQ(img->getInternalTextureFormat(), GLint(GL_RG32F));
        for (std::size_t k = 0; k < verts->size(); ++k) {
            const float fi = (*uv)[k].x() * float(img->s()) - 0.5f, fj = (*uv)[k].y() * float(img->t()) - 0.5f;
            const int i = int(std::lround(fi)), j = int(std::lround(fj));
            EXPECT_NEAR(fi, float(i), 1e-3f);
            EXPECT_NEAR(fj, float(j), 1e-3f);
            EXPECT_EQ(std::size_t(j) * std::size_t(img->s()) + std::size_t(i), k) << "texels in vertex order";
            const float* texel = reinterpret_cast<const float*>(img->data(i, j));
            const osg::Vec3& n = (*normals)[k];
            EXPECT_NEAR(texel[0], -n.x() / n.y(), 1e-4f) << "vertex " << k;
            EXPECT_NEAR(texel[1], -n.z() / n.y(), 1e-4f) << "vertex " << k;
        }
        return 1;
    }
    if (osg::Group* group = node->asGroup())
        for (unsigned i = 0; i < group->getNumChildren(); ++i) tiles += expectSlopeTexelsAreTheVertexSlopes(group->getChild(i));
    return tiles;
}
}  // namespace

// The hillshade's slope per pixel (terrain.frag): bilinear over each cell from a texture of the
// nodes' slopes, the same slopes as the vertex normals, in the one mesh and in every paged tile
// (a tile at stride 2^level has its own texels, the slopes at its spacing).
TEST(TerrainNode, EachTileCarriesItsNodesSlopesForThePerPixelHillshade) {
    const Heightfield t = bumpy(true);
    osg::ref_ptr<TerrainNode> node = new TerrainNode(t);
    EXPECT_EQ(expectSlopeTexelsAreTheVertexSlopes(node.get()), 1);
    const int cols = 300, rows = 200;
    std::vector<float> h(std::size_t(cols) * rows);
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) h[std::size_t(r) * cols + c] = 5.f * std::sin(0.11f * c) * std::cos(0.07f * r);
    const Heightfield big(cols, rows, 2.f, 3.f, h);
    osg::ref_ptr<TerrainNode> paged = new TerrainNode(big, 0.f, 0);
    int pagedLods = 0;
    loadAllTiles(paged.get(), pagedLods);
    // the 9 coarse tiles of the quadtree and the 5 x 4 leaves of 64 cells over 299 x 199 cells
    EXPECT_EQ(expectSlopeTexelsAreTheVertexSlopes(paged.get()), 9 + 5 * 4);
}

namespace {
/// True when m is 1, 2 or 5 times a power of ten.
bool roundLength(double m) {
    const double k = std::floor(std::log10(m) + 1e-9);
    const double mant = m / std::pow(10.0, k);
    for (double r : {1.0, 2.0, 5.0})
        if (std::abs(mant - r) < 1e-9 * r) return true;
    return false;
}
}  // namespace

// The scale bar is a round length spanning about a fifth of the view at the view's centre
// distance: for a 30 degree perspective 1280 x 720 view, from 50 m to 3000 km away.
TEST(Hud, ScaleBarIsARoundLengthSpanningAFifthOfTheView) {
    const double w = 1280.0, h = 720.0;
    for (double d : {50.0, 137.0, 1234.0, 9000.0, 47000.0, 3.0e6}) {
        const double mpp = 2.0 * d * std::tan(osg::DegreesToRadians(15.0)) / h;
        const ScaleBar bar = chooseScaleBar(mpp, w);
        SCOPED_TRACE("distance " + std::to_string(d) + " m: " + bar.label);
        EXPECT_TRUE(roundLength(bar.metres)) << bar.metres;
        const double fraction = bar.pixels / w;
        EXPECT_NEAR(bar.pixels * mpp, bar.metres, 1e-9 * bar.metres);
        EXPECT_GE(fraction, kScaleBarFraction / std::sqrt(2.5) - 1e-9);
        EXPECT_LE(fraction, kScaleBarFraction * std::sqrt(2.5) + 1e-9);
        // no other round length is nearer to the aim (in ratio)
        const double aim = kScaleBarFraction * w * mpp;
        for (double k = -2; k <= 8; ++k)
            for (double m : {1.0, 2.0, 5.0})
                EXPECT_GE(std::abs(std::log(m * std::pow(10.0, k) / aim)),
                          std::abs(std::log(bar.metres / aim)) - 1e-12);
    }
    EXPECT_EQ(chooseScaleBar(0.5 * 1000.0 / (0.2 * w), w).label, "500 m");  // 500 m is exactly the aim
    EXPECT_EQ(chooseScaleBar(2000.0 / (0.2 * w), w).label, "2 km");
    EXPECT_EQ(chooseScaleBar(0.0, w).metres, 0.0);  // no scale: no bar
}

// The Hud's map aids read the camera: the scale bar is the one for the metres per pixel at the
// orbit's centre, and the north arrow points up the screen for a camera looking north (from the
// south, as the start view) and to the left for a camera looking west.
TEST(Hud, MapAidsFollowTheCamera) {
    const Scene scene = BowlWithBlock::bowlScene(2000, 40, 2.0);
    auto terrain = std::make_shared<const Heightfield>(makeSyntheticTerrain(scene.terrain.syntheticSpec));
    Simulation sim(resolveConfig(scene, terrain.get()), terrain);
    osg::ref_ptr<Hud> hud = new Hud(sim, nullptr, 1280, 720);
    MapView mv;
    mv.centre.set(1000, -1000, 0);
    mv.projection = osg::Matrixd::perspective(30.0, 1280.0 / 720.0, 1.0, 1e5);
    for (double d : {300.0, 2500.0}) {
        mv.distance = d;
        const double elev = osg::DegreesToRadians(50.0);
        const osg::Vec3d eye = mv.centre + osg::Vec3d(0.0, -std::cos(elev), std::sin(elev)) * d;
        mv.view = osg::Matrixd::lookAt(eye, mv.centre, osg::Vec3d(0, 0, 1));
        hud->updateMapAids(mv, false);
        const double mpp = 2.0 * d * std::tan(osg::DegreesToRadians(15.0)) / 720.0;
        EXPECT_DOUBLE_EQ(hud->scaleBar().metres, chooseScaleBar(mpp, 1280.0).metres);
        EXPECT_NEAR(hud->scaleBar().pixels, chooseScaleBar(mpp, 1280.0).pixels, 1e-6 * hud->scaleBar().pixels);
        EXPECT_NEAR(hud->northAngle(), 0.5 * osg::PI, 1e-6);
    }
    // looking west (the eye east of the centre): north is to the right
    const osg::Vec3d eye = mv.centre + osg::Vec3d(1000.0, 0.0, 800.0);
    mv.view = osg::Matrixd::lookAt(eye, mv.centre, osg::Vec3d(0, 0, 1));
    hud->updateMapAids(mv, true);
    EXPECT_NEAR(std::cos(hud->northAngle()), 1.0, 1e-6);
}

// The Hud's ms/frame are a simulated frame's stage times: the totals' difference over the
// frames advanced since the last refresh that saw one. The window draws more often than the
// solver's thread finishes frames, so a refresh with no new frame keeps the last figures (it
// showed the zero difference: "neighbours 0.0 density 0.0 ..." in most drawn frames).
TEST(Hud, StageTimesAreAFramesAndSurviveRefreshesWithoutANewFrame) {
    const Scene scene = BowlWithBlock::bowlScene(2000, 40, 2.0);
    auto terrain = std::make_shared<const Heightfield>(makeSyntheticTerrain(scene.terrain.syntheticSpec));
    Simulation sim(resolveConfig(scene, terrain.get()), terrain);
    osg::ref_ptr<Hud> hud = new Hud(sim, nullptr, 1280, 720);
    SimulationSnapshot snap;
    snap.frame = 4;
    snap.stageMs.neighbors = 8.0;  // 2.0 a frame over the first 4
    snap.stageMs.density = 12.0;
    hud->refresh(&snap, 30.0, 5.0, "mesh", false, 1.0, false);
    EXPECT_NE(hud->statsText().find("neighbours 2.0  density 3.0"), std::string::npos) << hud->statsText();
    hud->refresh(&snap, 30.0, 5.0, "mesh", false, 1.0, false);  // drawn again, no frame advanced
    EXPECT_NE(hud->statsText().find("neighbours 2.0  density 3.0"), std::string::npos) << hud->statsText();
    snap.frame = 6;
    snap.stageMs.neighbors = 9.0;  // 0.5 a frame over the next 2
    snap.stageMs.density = 22.0;
    hud->refresh(&snap, 30.0, 5.0, "mesh", false, 1.0, false);
    EXPECT_NE(hud->statsText().find("neighbours 0.5  density 5.0"), std::string::npos) << hud->statsText();
    snap = SimulationSnapshot{};  // a new run: its totals start again, nothing to show yet
    hud->refresh(&snap, 30.0, 5.0, "mesh", false, 1.0, false);
    EXPECT_NE(hud->statsText().find("neighbours 0.0  density 0.0"), std::string::npos) << hud->statsText();
    EXPECT_EQ(hud->statsText().find("results"), std::string::npos) << "a run recording nothing shows no results stage";
    snap.frame = 4;  // a run that records results (key o's, the footprint, GIS outputs): 5 ms a frame
    snap.stageMs.results = 20.0;
    hud->refresh(&snap, 30.0, 5.0, "mesh", false, 1.0, false);
    EXPECT_NE(hud->statsText().find("render 5.0  results 5.0"), std::string::npos) << hud->statsText();
}

// A GPU run's image (ViewerSettings::gpuWater, off-screen through OSMesa): the Hud shows the
// GPU run's particle count, time, device and the sources of the CPU Simulation beside it (its
// host, which emits into it), not the idle CPU snapshot's empty water, nor "sources 0" as the
// GPU image's snapshot (no particles, no sources) made it before.
TEST(Hud, GpuImageShowsItsDeviceAndTheHostsSources) {
    BowlWithBlock w;
    w.sim.addSourceLocal(6.f, 6.f, 0.5);
    w.sim.addSourceLocal(14.f, 14.f, 0.5);
    ASSERT_EQ(w.sim.sources().size(), 2u);
    ViewerSettings vs;
    vs.offscreen = true;
    vs.gpuWater = true;
    vs.surface = SurfaceMode::Particles;
    vs.width = 320;
    vs.height = 200;
    ViewerApp app(w.sim, vs);
    app.simulation().setAutoAdvance(false);
    GpuWaterBuffers none;  // no buffers: nothing drawn, the count as given
    none.count = 4321;
    SimulationCounters c;
    c.simTime = 2.5;
    app.setDeviceLabel("gpu: test renderer, osmesa");
    app.setGpuWater(none, osg::BoundingBox(0, 0, 0, 20, 4, 20), 2.5, 75, c, w.sim.sources());
    app.renderFrame();
    const std::string text = app.hud().statsText();
    EXPECT_NE(text.find("sources 2"), std::string::npos) << text;
    EXPECT_NE(text.find("particles 4321"), std::string::npos) << text;
    EXPECT_NE(text.find("t = 2.50 s"), std::string::npos) << text;
    EXPECT_NE(text.find(" on gpu: test renderer, osmesa"), std::string::npos) << text;
    // one source fewer on the host: the next frame's count follows
    ASSERT_TRUE(w.sim.removeNearestSource(14.f, 14.f));
    app.setGpuWater(none, osg::BoundingBox(0, 0, 0, 20, 4, 20), 2.5, 75, c, w.sim.sources());
    app.renderFrame();
    EXPECT_NE(app.hud().statsText().find("sources 1"), std::string::npos) << app.hud().statsText();
}

// The depth ramp (DepthRamp): one particle diameter at the least, then the 1-2-5 number at or
// above the deepest water seen, never smaller while the run goes on; fixed where the scene says.
TEST(DepthRamp, StartsAtADiameterAndGrowsToTheRoundDepthAboveTheDeepestSeen) {
    DepthRamp a(0.25f, 0.0);
    EXPECT_FALSE(a.fixed());
    EXPECT_FLOAT_EQ(a.top(), 0.5f);
    EXPECT_FALSE(a.see(0.3f));
    EXPECT_FLOAT_EQ(a.top(), 0.5f);
    EXPECT_TRUE(a.see(0.7f));
    EXPECT_FLOAT_EQ(a.top(), 1.f);
    EXPECT_FALSE(a.see(1.f));  // at the top: the legend's ">= 1" holds it
    EXPECT_TRUE(a.see(1.2f));
    EXPECT_FLOAT_EQ(a.top(), 2.f);
    EXPECT_TRUE(a.see(3.1f));
    EXPECT_FLOAT_EQ(a.top(), 5.f);
    EXPECT_FALSE(a.see(0.1f));  // shallower water later: the colours keep their meaning
    EXPECT_FLOAT_EQ(a.top(), 5.f);
    EXPECT_FALSE(a.see(std::nanf("")));
    EXPECT_FALSE(a.see(INFINITY));
    EXPECT_FLOAT_EQ(a.top(), 5.f);
    a.reset();
    EXPECT_FLOAT_EQ(a.top(), 0.5f);
    // the bundled Jacksboro flood's particles (r = 4.5 m): 10 m at the least, 20 m for 13 m
    DepthRamp j(4.5f, 0.0);
    EXPECT_FLOAT_EQ(j.top(), 10.f);
    EXPECT_TRUE(j.see(13.f));
    EXPECT_FLOAT_EQ(j.top(), 20.f);
    // render.depth_max: that, whatever the water
    DepthRamp f(0.25f, 3.0);
    EXPECT_TRUE(f.fixed());
    EXPECT_FLOAT_EQ(f.top(), 3.f);
    EXPECT_FALSE(f.see(100.f));
    f.reset();
    EXPECT_FLOAT_EQ(f.top(), 3.f);
}

namespace {

bool isRound(float v) {  // 1, 2 or 5 x 10^k
    const double p = std::pow(10.0, std::floor(std::log10(double(v)) + 1e-9));
    for (double m : {1.0, 2.0, 5.0, 10.0})
        if (std::abs(double(v) - m * p) <= 1e-5 * v) return true;
    return false;
}

/// A small off-screen image of the bowl's water, quiet.
ViewerSettings smallOffscreen() {
    ViewerSettings vs;
    vs.offscreen = true;
    vs.width = 320;
    vs.height = 200;
    vs.quiet = true;
    return vs;
}

std::string atLeast(float v) {
    char text[32];
    std::snprintf(text, sizeof text, ">= %g", double(v));
    return text;
}

}  // namespace

// Off-screen, the block falling into the bowl: the water's colours, the footprint's and both
// legends take the ramp grown with the water; the footprint gets a legend of its own only while
// the water's tells speed.
TEST(DepthRamp, TheWaterTheFootprintAndTheirLegendsShareTheRampGrownWithTheWater) {
    BowlWithBlock w;
    ViewerSettings vs = smallOffscreen();
    vs.footprint = true;
    ViewerApp app(w.sim, vs);
    ASSERT_NE(app.fluid(), nullptr);
    EXPECT_FLOAT_EQ(app.depthRampTop(), 0.5f);  // no water drawn yet: a diameter
    float deepest = 0.f;
    for (int f = 0; f < 40; ++f) {
        app.renderFrame();
        deepest = std::max(deepest, app.fluid()->deepestShown());
        ASSERT_GE(app.depthRampTop(), deepest) << "frame " << f;
    }
    // the 2 m tall block in the bowl: its water is deeper than the ramp's least
    EXPECT_GT(deepest, 1.f);
    const float top = app.depthRampTop();
    EXPECT_TRUE(isRound(top)) << top;
    EXPECT_LE(top, 2.5f * deepest + 1e-4f) << "the ramp is far above the deepest water: its colours all light";
    EXPECT_EQ(app.hud().waterLegendTop(), atLeast(top));
    EXPECT_EQ(app.hud().footprintLegendTop(), atLeast(top));
    // the water's legend tells depth: the footprint's colours are its, no second legend
    EXPECT_FALSE(app.hud().footprintLegendShown());
    ASSERT_EQ(app.fluid()->toggleWaterColour(), WaterColour::Speed);
    app.hud().setWaterLegend(true);
    app.renderFrame();
    EXPECT_TRUE(app.hud().footprintLegendShown());
    EXPECT_EQ(app.hud().footprintLegendTop(), atLeast(app.depthRampTop()));
    EXPECT_NE(app.hud().waterLegendTop(), atLeast(app.depthRampTop()));  // the speed ramp's
    EXPECT_EQ(app.fluid()->deepestShown(), 0.f);  // coloured by speed: no depth measured
}

TEST(DepthRamp, ASceneDepthMaxIsTheRampWhateverTheWater) {
    BowlWithBlock w;
    ViewerSettings vs = smallOffscreen();
    vs.depthMax = 0.3;
    ViewerApp app(w.sim, vs);
    for (int f = 0; f < 40; ++f) app.renderFrame();
    EXPECT_GT(app.fluid()->deepestShown(), 0.3f);
    EXPECT_FLOAT_EQ(app.depthRampTop(), 0.3f);
    EXPECT_EQ(app.hud().waterLegendTop(), ">= 0.3");
}
