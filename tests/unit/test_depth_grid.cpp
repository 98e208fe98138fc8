// DepthGrid: water depth per DEM cell from the particles (volume over the cell / its area).
// The known case is a flat-bottom pool of known depth, as a lattice and after settling in SPH.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include "gisfluid/core/DepthGrid.h"
#include "gisfluid/core/Simulation.h"
#include "gisfluid/core/SyntheticTerrain.h"
#include "TestTerrains.h"

using namespace gisfluid;

namespace {

/// A flat DEM at 5 m of `size` x `size` m with `spacing` m cells (TestTerrains.h's).
Heightfield flatGrid(double size, double spacing) { return *test_terrains::flatTerrain(size, spacing); }

/// Particles at rest spacing 2r filling [x0,x1] x [ground, ground+depth] x [z0,z1].
Particles lattice(float r, float x0, float x1, float z0, float z1, float ground, float depth,
                  float vx = 0.f, float vz = 0.f) {
    Particles p;
    const float s = 2.f * r;
    const int nx = int(std::lround((x1 - x0) / s)), nz = int(std::lround((z1 - z0) / s)),
              ny = int(std::lround(depth / s));
    std::uint32_t id = 0;
    for (int j = 0; j < ny; ++j)
        for (int k = 0; k < nz; ++k)
            for (int i = 0; i < nx; ++i)
                p.push(x0 + (i + 0.5f) * s, ground + (j + 0.5f) * s, z0 + (k + 0.5f) * s, vx, 0.f, vz, 0.f, id++);
    return p;
}

}  // namespace

TEST(DepthGrid, ALatticePoolOfKnownDepthGivesThatDepthInEveryCoveredCellAndZeroElsewhere) {
    const Heightfield t = flatGrid(20.0, 2.0);  // 11 x 11 pixels of 2 m, pixel c covers [2c-1, 2c+1]
    const float r = 0.25f;
    const Particles p = lattice(r, 3.f, 11.f, 3.f, 11.f, 5.f, 1.f);  // pixels 2..5 fully, depth 1 m
    DepthGrid g(t);
    g.compute(p, r, std::pow(2.0 * r, 3));
    for (int row = 0; row < t.rows(); ++row)
        for (int col = 0; col < t.cols(); ++col) {
            const bool inside = col >= 2 && col <= 5 && row >= 2 && row <= 5;
            if (inside)
                EXPECT_NEAR(g.depth(col, row), 1.0, 1e-5) << col << "," << row;
            else
                EXPECT_EQ(g.depth(col, row), 0.f) << col << "," << row;
        }
    EXPECT_NEAR(g.totalVolume(), double(p.size()) * std::pow(2.0 * r, 3), 1e-9);
    double area = 0;
    EXPECT_EQ(g.wetCells(0.1f, &area), 16u);
    EXPECT_NEAR(area, 16 * 4.0, 1e-9);
    EXPECT_EQ(g.wetIndices().size(), 16u);
}

TEST(DepthGrid, BorderPixelsUseTheirInsideAreaSoAPoolOverTheWholeGridIsEvenToTheEdge) {
    const Heightfield t = flatGrid(12.0, 2.0);  // 7 x 7 nodes; extent [0, 12]
    const float r = 0.25f;
    const Particles p = lattice(r, 0.f, 12.f, 0.f, 12.f, 5.f, 1.5f);
    DepthGrid g(t);
    g.compute(p, r, std::pow(2.0 * r, 3));
    for (int row = 0; row < t.rows(); ++row)
        for (int col = 0; col < t.cols(); ++col) EXPECT_NEAR(g.depth(col, row), 1.5, 1e-5) << col << "," << row;
    EXPECT_NEAR(g.cellArea(0, 0), 1.0, 1e-12);   // a quarter pixel at a corner
    EXPECT_NEAR(g.cellArea(0, 3), 2.0, 1e-12);   // half a pixel on an edge
    EXPECT_NEAR(g.cellArea(3, 3), 4.0, 1e-12);
}

TEST(DepthGrid, VolumeIsConservedForScatteredParticlesOfAnySizeAgainstTheCell) {
    const Heightfield t = flatGrid(30.0, 3.0);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.f, 30.f);
    for (float r : {0.1f, 1.f, 4.f}) {  // footprints from a tenth of a cell to several cells
        Particles p;
        for (std::uint32_t i = 0; i < 500; ++i) p.push(u(rng), 6.f, u(rng), 0, 0, 0, 0, i);
        DepthGrid g(t);
        const double v = std::pow(2.0 * r, 3);
        g.compute(p, r, v);
        double sum = 0;
        for (int row = 0; row < t.rows(); ++row)
            for (int col = 0; col < t.cols(); ++col) sum += g.depth(col, row) * g.cellArea(col, row);
        EXPECT_NEAR(sum / (500 * v), 1.0, 1e-5) << "r = " << r;
        EXPECT_NEAR(g.totalVolume() / (500 * v), 1.0, 1e-9);
    }
}

TEST(DepthGrid, CellSpeedIsTheMagnitudeOfTheMeanVelocityAndAStaleFrameIsCleared) {
    const Heightfield t = flatGrid(20.0, 2.0);
    const float r = 0.25f;
    DepthGrid g(t);
    g.compute(lattice(r, 3.f, 11.f, 3.f, 11.f, 5.f, 1.f, 3.f, 4.f), r, std::pow(2.0 * r, 3));
    EXPECT_NEAR(g.speed(3, 3), 5.0, 1e-5);
    EXPECT_EQ(g.speed(8, 8), 0.f);
    // The next frame: the water is elsewhere; the old cells are dry again.
    g.compute(lattice(r, 13.f, 17.f, 13.f, 17.f, 5.f, 0.5f), r, std::pow(2.0 * r, 3));
    EXPECT_EQ(g.depth(3, 3), 0.f);
    EXPECT_EQ(g.speed(3, 3), 0.f);
    EXPECT_NEAR(g.depth(7, 7), 0.5, 1e-5);
    EXPECT_EQ(g.wetIndices().size(), 4u);
}

// The documented error (docs/gis-outputs.md): a 1 m pool in a tank, settled for 3 s of WCSPH,
// measured per 2 m cell holding 32 particles. The pool's mean is exact (volume is conserved);
// single cells scatter by 1.4 % rms, at most 2.1 % (one particle is 3 % of a cell). Before wcsph
// had the boundary density map SPH gathered particles at the walls and left the middle of so thin
// a pool low: 6 % rms, 20 % at most; with the tank's floor on the ground counted twice by the
// map, the pool never settled (14 % rms).
TEST(DepthGrid, ASettledSphPoolOfOneMetreReadsOneMetreOnAverageAndWithinThreePercentRmsPerCell) {
    auto terrain = std::make_shared<const Heightfield>(flatGrid(20.0, 2.0));
    Scene sc;
    // wcsph: dfsph's wall particles rest r/2 off the walls (its boundary pushes with p_i once and
    // its rebound band is r/2), so 4 % of the pool's footprints fall into the cells outside
    sc.fluid.method = "wcsph";
    sc.fluid.particleRadius = 0.25;
    sc.box.enabled = true;
    sc.box.min[0] = 3.0; sc.box.min[1] = 5.0; sc.box.min[2] = 3.0;
    sc.box.max[0] = 11.0; sc.box.max[1] = 9.0; sc.box.max[2] = 11.0;
    BlockSpec b;
    b.min[0] = 3.0; b.min[1] = 5.0; b.min[2] = 3.0;
    b.max[0] = 11.0; b.max[1] = 6.0; b.max[2] = 11.0;
    sc.blocks.push_back(b);
    Simulation sim(resolveConfig(sc, terrain.get()), terrain);
    sim.addBlock(b);
    const std::size_t n = sim.particles().size();
    ASSERT_EQ(n, 16u * 16u * 2u);
    for (int f = 0; f < 90; ++f) sim.advance(1.0 / 30.0);
    ASSERT_EQ(sim.particles().size(), n);
    DepthGrid g(*terrain);
    g.compute(sim.particles(), sim.particleRadius(), sim.particleVolume());
    double sum = 0, worst = 0, sq = 0;
    for (int row = 2; row <= 5; ++row)
        for (int col = 2; col <= 5; ++col) {
            sum += g.depth(col, row) * g.cellArea(col, row);
            worst = std::max(worst, std::fabs(g.depth(col, row) - 1.0));
            sq += (g.depth(col, row) - 1.0) * (g.depth(col, row) - 1.0);
        }
    const double rms = std::sqrt(sq / 16.0);
    EXPECT_LT(rms, 0.03) << "rms per-cell error (m)";
    EXPECT_LT(worst, 0.05) << "largest per-cell error (m)";
    EXPECT_NEAR(sum / 64.0, 1.0, 1e-3);  // the mean depth over the tank's 16 cells: 1 m
    std::printf("settled pool (wcsph): per-cell depth error rms %.4f m, largest %.4f m, of 1 m\n", rms,
                worst);
}

// The depth a flood model means (computeSurface): the height above the ground up to which the
// interpolated density stays >= rho0/2. A pool at rest spacing reads its nominal depth (its top
// layer + r) in every cell it covers; a lone particle reads dry wherever it is, where counting
// its volume made every cell under it a few cm "wet".
TEST(DepthGrid, TheSurfaceDepthOfAStillPoolIsItsDepthAndALoneParticleIsDry) {
    const Heightfield t = flatGrid(20.0, 2.0);
    const float r = 0.25f, h = 4.f * r;
    const double V = std::pow(2.0 * r, 3);
    for (float H : {0.5f, 1.f, 2.f}) {  // 1, 2 and 4 particle layers
        const Particles p = lattice(r, 3.f, 11.f, 3.f, 11.f, 5.f, H);
        DepthGrid g(t);
        g.computeSurface(p, r, V, h);
        for (int row = 0; row < t.rows(); ++row)
            for (int col = 0; col < t.cols(); ++col) {
                const bool inside = col >= 2 && col <= 5 && row >= 2 && row <= 5;
                const bool edge = inside && (col == 2 || col == 5 || row == 2 || row == 5);
                if (inside && !edge) {  // the pool's inner cells: its depth to 3 % of a layer's share
                    EXPECT_NEAR(g.depth(col, row), H, 0.03 * 2 * r) << "H " << H << " at " << col << "," << row;
                } else if (edge) {  // the edge's density falls off over a support: within a layer
                    EXPECT_NEAR(g.depth(col, row), H, 2 * r) << "H " << H << " at " << col << "," << row;
                } else if (col < 1 || col > 6 || row < 1 || row > 6) {
                    EXPECT_EQ(g.depth(col, row), 0.f) << col << "," << row;
                }
            }
        EXPECT_NEAR(g.totalVolume(), double(p.size()) * V, 1e-9);  // the volume is still counted
    }
    // one particle a radius over the ground, anywhere in a cell; and a straight string of them
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(2.f, 18.f);
    for (int k = 0; k < 20; ++k) {
        Particles p;
        p.push(u(rng), 5.f + r, u(rng), 1.f, 0.f, 0.f, 0.f, 0);
        DepthGrid g(t);
        g.computeSurface(p, r, V, h);
        double area = 0;
        EXPECT_EQ(g.wetCells(1e-6f, &area), 0u) << "a lone particle reads wet at " << p.x[0] << "," << p.z[0];
        g.compute(p, r, V);
        EXPECT_GT(g.wetCells(1e-3f), 0u);  // where the volume count makes it wet
    }
    // a string of particles is a rivulet, water: wet, under one layer's depth
    Particles line;
    for (int i = 0; i < 20; ++i) line.push(4.f + 2 * r * i, 5.f + r, 9.3f, 1.f, 0.f, 0.f, 0.f, std::uint32_t(i));
    DepthGrid g(t);
    g.computeSurface(line, r, V, h);
    EXPECT_GT(g.wetCells(1e-6f), 0u);
    for (std::size_t k = 0; k < g.wetIndices().size(); ++k) EXPECT_LT(g.wetDepthAt(k), 2 * r);
}

// A column's neighbours are looked up through a table of the occupied columns' bounding box
// where that box is small, else by binary search (OccupiedColumns in DepthGrid.cpp). Two pools
// in opposite corners of a 2 km DEM make the box 1800 columns across, which takes the search;
// each pool alone takes the table. Far apart, the pools do not see each other: each cell's
// depth and speed must be the same, to the bit, either way.
TEST(DepthGrid, TheSurfaceDepthOfTwoFarPoolsIsEachPoolsAloneWhicheverLookupIsUsed) {
    const Heightfield t = flatGrid(2000.0, 10.0);
    const float r = 0.5f, h = 4.f * r;
    const double V = std::pow(2.0 * r, 3);
    const Particles a = lattice(r, 52.f, 88.f, 41.f, 79.f, 5.f, 2.f, 1.f, 0.f);
    const Particles b = lattice(r, 1902.f, 1946.f, 1911.f, 1939.f, 5.f, 3.f, 0.f, -2.f);
    Particles both = a;
    for (std::size_t i = 0; i < b.size(); ++i) both.push(b.x[i], b.y[i], b.z[i], b.vx[i], b.vy[i], b.vz[i], 0.f, std::uint32_t(a.size() + i));
    DepthGrid ga(t), gb(t), g(t);
    ga.computeSurface(a, r, V, h);
    gb.computeSurface(b, r, V, h);
    g.computeSurface(both, r, V, h);
    ASSERT_GT(ga.wetIndices().size(), 4u);
    ASSERT_GT(gb.wetIndices().size(), 4u);
    EXPECT_EQ(g.wetIndices().size(), ga.wetIndices().size() + gb.wetIndices().size());
    for (int row = 0; row < t.rows(); ++row)
        for (int col = 0; col < t.cols(); ++col) {
            const DepthGrid& alone = col < t.cols() / 2 ? ga : gb;
            ASSERT_EQ(g.depth(col, row), alone.depth(col, row)) << col << "," << row;
            ASSERT_EQ(g.speed(col, row), alone.speed(col, row)) << col << "," << row;
        }
    // and each pool reads its depth (its top layer + r) in its inner cells
    EXPECT_NEAR(ga.depth(7, 6), 2.0, 0.03 * 2 * r);
    EXPECT_NEAR(gb.depth(192, 192), 3.0, 0.03 * 2 * r);
}
