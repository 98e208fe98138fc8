// The viewer's scene graph without a GL context: the terrain mesh uses the solver's triangle
// split (eq. 4.1) and skips nodata, the world-to-OSG map, and the fluid geometry updated in place
// (the same osg::Geometry and arrays frame after frame).
#include <gtest/gtest.h>

#include <osgUtil/IntersectionVisitor>
#include <osgUtil/LineSegmentIntersector>
#include <cmath>
#include <memory>
#include <random>

#include "gisfluid/core/Scene.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/SyntheticTerrain.h"
#include "gisfluid/viewer/FluidNode.h"
#include "gisfluid/viewer/SceneFrame.h"
#include "gisfluid/viewer/TerrainNode.h"

#include <osg/PagedLOD>
#include <osgDB/ReadFile>

using namespace gisfluid;
using namespace gisfluid::viewer;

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
    Scene scene;
    scene.terrain.synthetic = true;
    scene.terrain.syntheticSpec.type = "bowl";
    scene.terrain.syntheticSpec.sizeX = 20;
    scene.terrain.syntheticSpec.sizeZ = 20;
    scene.terrain.syntheticSpec.depth = 4;
    scene.fluid.particleRadius = 0.25;
    auto terrain = std::make_shared<const Heightfield>(makeSyntheticTerrain(scene.terrain.syntheticSpec));
    Simulation sim(resolveConfig(scene, terrain.get()), terrain);
    BlockSpec b;
    b.min[0] = 8; b.min[1] = 1; b.min[2] = 8;
    b.max[0] = 12; b.max[1] = 3; b.max[2] = 12;
    sim.addBlock(b);
    osg::ref_ptr<FluidNode> fluid = new FluidNode(sim, SurfaceMode::Mesh);
    SimulationRunner runner(sim, 1.0 / 30.0);  // synchronous: the surface is built on publish
    const MarchingCubesSettings mc = surfaceSettings(sim, 0.5, -1.0);
    runner.setSurface(&mc);
    runner.publishNow();
    fluid->update(runner.latest());
    ASSERT_EQ(fluid->getNumDrawables(), 1u);
    osg::Geometry* g = fluid->getDrawable(0)->asGeometry();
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
        EXPECT_EQ(fluid->getNumDrawables(), 1u);
        EXPECT_EQ(fluid->getDrawable(0), g);
        EXPECT_EQ(g->getVertexArray(), verts);
        EXPECT_EQ(g->getNumPrimitiveSets(), 1u);
        EXPECT_EQ(g->getPrimitiveSet(0), prims);
        EXPECT_EQ(std::size_t(prims->getNumIndices()), 3 * fluid->triangles());
    }
    EXPECT_EQ(fluid->geometriesCreated(), 1);
    // The particles view is built once, on the first toggle, and reused after.
    fluid->toggle();
    fluid->toggle();
    fluid->toggle();
    EXPECT_EQ(fluid->geometriesCreated(), 2);
    EXPECT_EQ(fluid->shown(), SurfaceMode::Particles);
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
