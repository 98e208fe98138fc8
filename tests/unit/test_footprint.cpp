// Where the water has been (FootprintTracker, the viewer's key w): the cells some particle's
// 2r x 2r square overlapped in some frame, each with the largest depth it held, the depth
// --max-depth writes (DepthGrid::computeSurface), checked against a brute force over every
// particle and every cell of the DEM; the box holds every such cell; the runner's snapshots
// carry it, and a reset forgets it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <vector>

#include "gisfluid/core/DepthGrid.h"
#include "gisfluid/core/Footprint.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/SimulationRunner.h"
#include "gisfluid/core/SyntheticTerrain.h"
#include "TestTerrains.h"

using namespace gisfluid;

namespace {

/// A 12 degree slope of 60 x 30 m in 2 m cells, falling along +x.
std::shared_ptr<const Heightfield> slope() { return test_terrains::slopeTerrain(60, 30, 2, 20, 12); }

/// A source near the slope's top: its water runs down it, wetting new cells every frame and
/// leaving cells behind that it no longer covers.
std::unique_ptr<Simulation> runOff(const std::shared_ptr<const Heightfield>& t) {
    Scene scene;
    scene.fluid.particleRadius = 0.25;
    auto sim = std::make_unique<Simulation>(resolveConfig(scene, t.get()), t);
    sim->addSourceLocal(8.f, 15.f, 20.0, 0.0, 1.5);
    return sim;
}

}  // namespace

TEST(Footprint, EachCellHoldsTheLargestDepthOfAnyFrameAndTheBoxHoldsEveryWetCell) {
    const auto t = slope();
    auto sim = runOff(t);
    FootprintTracker tracker(*t);
    DepthGrid grid(*t);
    std::vector<float> brute(std::size_t(t->cols()) * std::size_t(t->rows()), -1.f);  // -1: no water yet
    const float r = sim->particleRadius(), dx = t->dx(), dz = t->dz();
    const float xMax = float(t->cols() - 1) * dx, zMax = float(t->rows() - 1) * dz;
    FootprintRaster before;
    std::size_t shrunk = 0;  // cells wet once and drier now: what the maximum keeps
    for (int f = 0; f < 75; ++f) {  // 2.5 s: the release ends at 1.5 s and its water runs on
        sim->advance(1.0 / 30.0);
        tracker.update(sim->particles(), sim->particleRadius(), double(sim->particleVolume()), sim->supportRadius());
        grid.computeSurface(sim->particles(), sim->particleRadius(), double(sim->particleVolume()),
                            sim->supportRadius());
        // a cell is under water when some particle's square overlaps its pixel (clipped to the
        // grid's extent) by a positive area
        const Particles& p = sim->particles();
        for (int row = 0; row < t->rows(); ++row)
            for (int c = 0; c < t->cols(); ++c) {
                const float x0 = std::max(0.f, (float(c) - 0.5f) * dx), x1 = std::min(xMax, (float(c) + 0.5f) * dx);
                const float z0 = std::max(0.f, (float(row) - 0.5f) * dz), z1 = std::min(zMax, (float(row) + 0.5f) * dz);
                bool under = false;
                for (std::size_t i = 0; i < p.size() && !under; ++i)
                    under = p.x[i] + r > x0 && p.x[i] - r < x1 && p.z[i] + r > z0 && p.z[i] - r < z1;
                if (!under) continue;
                float& b = brute[grid.index(c, row)];
                const float d = std::max(0.f, grid.depth(c, row));
                if (d < b) shrunk += 1;
                b = std::max(b, d);
            }
        const FootprintRaster& now = tracker.raster();
        // the box only grows, and no cell's value falls
        if (!before.empty()) {
            ASSERT_LE(now.col0, before.col0);
            ASSERT_LE(now.row0, before.row0);
            ASSERT_GE(now.col0 + now.cols, before.col0 + before.cols);
            ASSERT_GE(now.row0 + now.rows, before.row0 + before.rows);
            for (int r = before.row0; r < before.row0 + before.rows; ++r)
                for (int c = before.col0; c < before.col0 + before.cols; ++c)
                    ASSERT_GE(now.at(c, r), before.at(c, r)) << c << "," << r << " frame " << f;
        }
        // its deepest cell, kept as it grows (the viewer's depth ramp reads it, not a scan)
        ASSERT_FLOAT_EQ(now.deepest, std::max(0.f, *std::max_element(brute.begin(), brute.end()))) << "frame " << f;
        before = now;
    }
    const FootprintRaster& fp = tracker.raster();
    ASSERT_FALSE(fp.empty());
    std::size_t wet = 0;
    for (int r = 0; r < t->rows(); ++r)
        for (int c = 0; c < t->cols(); ++c) {
            const float b = brute[grid.index(c, r)];
            EXPECT_FLOAT_EQ(fp.at(c, r), b) << c << "," << r;
            wet += b >= 0.f;
        }
    std::printf("%zu cells wet, %zu times a cell drier than before, box %d x %d of %d x %d\n", wet, shrunk, fp.cols,
                fp.rows, t->cols(), t->rows());
    EXPECT_GE(wet, 60u);        // the run-off covered a strip of the slope
    EXPECT_GE(shrunk, 500u);    // and left cells behind: the maximum is not the last frame's depth
    EXPECT_EQ(fp.at(-1, 0), -1.f);  // outside the box: no water
    // the box is the wet cells' bounding box, not the DEM
    EXPECT_LT(std::size_t(fp.cols) * std::size_t(fp.rows), brute.size());
    bool edge[4] = {false, false, false, false};
    for (int r = fp.row0; r < fp.row0 + fp.rows; ++r) {
        edge[0] |= fp.at(fp.col0, r) >= 0.f;
        edge[1] |= fp.at(fp.col0 + fp.cols - 1, r) >= 0.f;
    }
    for (int c = fp.col0; c < fp.col0 + fp.cols; ++c) {
        edge[2] |= fp.at(c, fp.row0) >= 0.f;
        edge[3] |= fp.at(c, fp.row0 + fp.rows - 1) >= 0.f;
    }
    EXPECT_TRUE(edge[0] && edge[1] && edge[2] && edge[3]);  // each side of the box holds a wet cell
    EXPECT_GT(fp.deepest, 0.f);
    tracker.clear();
    EXPECT_TRUE(tracker.raster().empty());
    EXPECT_EQ(tracker.raster().deepest, 0.f);
}

TEST(Footprint, TheRunnersSnapshotsCarryItOnceWantedAndAResetForgetsIt) {
    const auto t = slope();
    auto sim = runOff(t), twin = runOff(t);
    SimulationRunner runner(*sim, 1.0 / 30.0);
    for (int f = 0; f < 5; ++f) runner.advanceFrameNow();
    runner.publishNow();
    EXPECT_FALSE(runner.latest()->hasFootprint);  // not wanted: no depth is measured
    runner.setFootprintWanted();
    FootprintTracker tracker(*t);
    for (int f = 0; f < 5; ++f) twin->advance(1.0 / 30.0);
    // the runner samples the footprint at once when it is first wanted, then every
    // windowRecordEvery frames (every 3rd of 1/30 s: 0.1 s apart)
    ASSERT_EQ(windowRecordEvery(1.0 / 30.0), 3);
    EXPECT_EQ(windowRecordEvery(0.25), 1);
    for (int f = 0; f < 40; ++f) {
        runner.advanceFrameNow();
        twin->advance(1.0 / 30.0);
        const long frame = 5 + f + 1;
        if (f == 0 || frame % 3 == 0)
            tracker.update(twin->particles(), twin->particleRadius(), double(twin->particleVolume()),
                           twin->supportRadius());
    }
    runner.publishNow();
    const auto s = runner.latest();
    ASSERT_TRUE(s->hasFootprint);
    ASSERT_FALSE(s->footprint.empty());
    // the synchronous runner is the plain loop to the bit: the same depths as a tracker beside it
    const FootprintRaster& want = tracker.raster();
    EXPECT_EQ(s->footprint.col0, want.col0);
    EXPECT_EQ(s->footprint.row0, want.row0);
    EXPECT_EQ(s->footprint.cols, want.cols);
    EXPECT_EQ(s->footprint.rows, want.rows);
    EXPECT_EQ(s->footprint.maxDepth, want.maxDepth);
    runner.requestReset();
    runner.publishNow();
    EXPECT_TRUE(runner.latest()->hasFootprint);
    EXPECT_TRUE(runner.latest()->footprint.empty());
    EXPECT_EQ(runner.latest()->size(), 0u);
}
