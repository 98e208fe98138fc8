// Tests of Heightfield::sample (eq. 4.1): exactness at nodes and on planes, the diagonal split,
// holes at nodata and outside the extent, and the valid-node statistics.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "gisfluid/core/Error.h"
#include "gisfluid/core/Heightfield.h"

using gisfluid::Heightfield;
using gisfluid::InputError;

namespace {

Heightfield plane(int cols, int rows, float dx, float dz, float a, float b, float c) {
    std::vector<float> h(std::size_t(cols) * rows);
    for (int r = 0; r < rows; ++r)
        for (int col = 0; col < cols; ++col) h[std::size_t(r) * cols + col] = a * col * dx + b * r * dz + c;
    return Heightfield(cols, rows, dx, dz, std::move(h));
}

}  // namespace

TEST(Heightfield, ExactAtEveryNodeIncludingTheLastRowAndColumn) {
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> u(-50.f, 800.f);
    const int cols = 9, rows = 6;
    for (float dx : {1.f, 0.3f, 30.f})
        for (float dz : {1.f, 0.7f, 12.5f}) {
            std::vector<float> h(cols * rows);
            for (float& v : h) v = u(rng);
            const Heightfield hf(cols, rows, dx, dz, h);
            for (int r = 0; r < rows; ++r)
                for (int c = 0; c < cols; ++c) {
                    float y = -1e9f;
                    Eigen::Vector3f n;
                    ASSERT_TRUE(hf.sample(c * dx, r * dz, y, &n)) << c << "," << r << " dx=" << dx << " dz=" << dz;
                    if (c < cols - 1 && r < rows - 1) {
                        // Ver1 of its own cell: u = w = 0, the stored value exactly
                        EXPECT_EQ(y, hf.node(c, r)) << c << "," << r << " dx=" << dx << " dz=" << dz;
                    } else {
                        // the last row/column belongs to the cell before it (u or w = 1): exact
                        // up to the rounding of h00 + (h10 - h00), a few ulps of the height range
                        EXPECT_NEAR(y, hf.node(c, r), 4.f * std::numeric_limits<float>::epsilon() * 850.f)
                            << c << "," << r << " dx=" << dx << " dz=" << dz;
                    }
                    EXPECT_NEAR(n.norm(), 1.f, 1e-5f);
                    EXPECT_GT(n.y(), 0.f);
                }
        }
}

TEST(Heightfield, PlanesAreReproducedWithTheirNormal) {
    std::mt19937 rng(2);
    struct P { float a, b, c, dx, dz; };
    const P planes[] = {{0.f, 0.f, 12.f, 1.f, 1.f},      {0.5f, -0.25f, 3.f, 2.f, 0.5f},
                        {-1.2f, 0.8f, 100.f, 0.3f, 1.7f}, {3.f, 2.f, -40.f, 5.f, 25.f},
                        {0.01f, -0.02f, 1500.f, 30.f, 30.f}};
    for (const P& pl : planes) {
        const int cols = 11, rows = 7;
        const Heightfield hf = plane(cols, rows, pl.dx, pl.dz, pl.a, pl.b, pl.c);
        const Eigen::Vector3f expectN = Eigen::Vector3f(-pl.a, 1.f, -pl.b).normalized();
        std::uniform_real_distribution<float> ux(0.f, hf.extentX()), uz(0.f, hf.extentZ());
        const float scale = std::abs(pl.c) + std::abs(pl.a) * hf.extentX() + std::abs(pl.b) * hf.extentZ();
        for (int t = 0; t < 2000; ++t) {
            const float x = ux(rng), z = uz(rng);
            float y;
            Eigen::Vector3f n;
            ASSERT_TRUE(hf.sample(x, z, y, &n));
            EXPECT_NEAR(y, pl.a * x + pl.b * z + pl.c, 2e-6f * scale + 1e-6f) << x << "," << z;
            EXPECT_NEAR(n.norm(), 1.f, 1e-5f);
            EXPECT_GT(n.y(), 0.f);
            EXPECT_NEAR((n - expectN).norm(), 0.f, 1e-4f) << x << "," << z;
        }
    }
}

TEST(Heightfield, DiagonalSplitRunsFromNodeMNToNodeM1N1) {
    // One 2 m x 1 m cell (non-square). Raising only node (0, 1) lifts triangle 1 (w >= u) and
    // leaves triangle 2 (w < u) flat; raising only node (1, 0) does the opposite. The split is on
    // the cell fractions: x = 1.0, z = 0.6 has u = 0.5 < w = 0.6, so it is in triangle 1 although
    // (z - z0) / (x - x0) = 0.6 < 1 (the paper's literal test, meant for square cells).
    const float H = 4.f;
    {
        const Heightfield hf(2, 2, 2.f, 1.f, {0.f, 0.f, H, 0.f});  // node (col 0, row 1) raised
        float y;
        Eigen::Vector3f n;
        ASSERT_TRUE(hf.sample(1.0f, 0.6f, y, &n));
        EXPECT_NEAR(y, (0.6f - 0.5f) * H, 1e-5f);  // triangle 1: h = (w - u) H
        // its normal: h = H (z/dz - x/dx): (-dh/dx, 1, -dh/dz) = (H/2, 1, -H)
        EXPECT_NEAR((n - Eigen::Vector3f(H / 2.f, 1.f, -H).normalized()).norm(), 0.f, 1e-5f);
        ASSERT_TRUE(hf.sample(1.4f, 0.6f, y, &n));  // u = 0.7 > w: triangle 2, flat
        EXPECT_EQ(y, 0.f);
        EXPECT_NEAR((n - Eigen::Vector3f(0, 1, 0)).norm(), 0.f, 1e-6f);
        ASSERT_TRUE(hf.sample(0.2f, 0.9f, y));
        EXPECT_NEAR(y, (0.9f - 0.1f) * H, 1e-5f);
        // on the diagonal itself both triangles agree (0 here)
        ASSERT_TRUE(hf.sample(1.2f, 0.6f, y));
        EXPECT_NEAR(y, 0.f, 1e-5f);
    }
    {
        const Heightfield hf(2, 2, 2.f, 1.f, {0.f, H, 0.f, 0.f});  // node (col 1, row 0) raised
        float y;
        ASSERT_TRUE(hf.sample(1.0f, 0.6f, y));  // triangle 1: flat
        EXPECT_EQ(y, 0.f);
        ASSERT_TRUE(hf.sample(1.4f, 0.6f, y));  // triangle 2: h = (u - w) H
        EXPECT_NEAR(y, (0.7f - 0.6f) * H, 1e-5f);
        ASSERT_TRUE(hf.sample(1.9f, 0.05f, y));
        EXPECT_NEAR(y, (0.95f - 0.05f) * H, 1e-5f);
    }
    {
        // the shared diagonal node (1, 1) raised: both triangles rise, height = min(u, w) H
        const Heightfield hf(2, 2, 2.f, 1.f, {0.f, 0.f, 0.f, H});
        std::mt19937 rng(3);
        std::uniform_real_distribution<float> uu(0.f, 1.f);
        for (int t = 0; t < 200; ++t) {
            const float u = uu(rng), w = uu(rng);
            float y;
            ASSERT_TRUE(hf.sample(u * 2.f, w, y));
            EXPECT_NEAR(y, std::min(u, w) * H, 1e-5f);
        }
    }
}

TEST(Heightfield, OutsideTheExtentIsNotGround) {
    const Heightfield hf = plane(5, 4, 2.f, 3.f, 0.1f, 0.2f, 7.f);  // extent 8 x 9
    EXPECT_FLOAT_EQ(hf.extentX(), 8.f);
    EXPECT_FLOAT_EQ(hf.extentZ(), 9.f);
    float y = 123.f;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float bad[][2] = {{-0.001f, 1.f}, {1.f, -0.001f}, {8.001f, 1.f}, {1.f, 9.001f},
                            {-5.f, -5.f},   {100.f, 100.f}, {nan, 1.f},    {1.f, nan}};
    for (const auto& q : bad) {
        EXPECT_FALSE(hf.sample(q[0], q[1], y)) << q[0] << "," << q[1];
        EXPECT_FALSE(hf.inside(q[0], q[1])) << q[0] << "," << q[1];
    }
    EXPECT_EQ(y, 123.f);  // untouched on failure
    // the boundary is inside, and sampled
    const float edge[][2] = {{0.f, 0.f}, {8.f, 9.f}, {8.f, 0.f}, {0.f, 9.f}, {4.f, 9.f}, {8.f, 4.5f}};
    for (const auto& q : edge) {
        EXPECT_TRUE(hf.inside(q[0], q[1]));
        ASSERT_TRUE(hf.sample(q[0], q[1], y)) << q[0] << "," << q[1];
        EXPECT_NEAR(y, 0.1f * q[0] + 0.2f * q[1] + 7.f, 1e-5f);
    }
}

TEST(Heightfield, TrianglesTouchingNodataAreHoles) {
    // 3 x 3 nodes, unit cells, the centre node (1, 1) is nodata. Every triangle uses its cell's
    // diagonal nodes (m, n) and (m+1, n+1), so cells (0,0) and (1,1) are holes entirely; cell
    // (1,0) keeps triangle 2 and cell (0,1) keeps triangle 1.
    std::vector<float> h = {1, 2, 3, 4, 5, 6, 7, 8, 9};
    std::vector<std::uint8_t> valid = {1, 1, 1, 1, 0, 1, 1, 1, 1};
    const Heightfield hf(3, 3, 1.f, 1.f, h, valid);
    float y;
    EXPECT_FALSE(hf.sample(0.3f, 0.6f, y));  // cell (0,0) triangle 1
    EXPECT_FALSE(hf.sample(0.6f, 0.3f, y));  // cell (0,0) triangle 2
    EXPECT_FALSE(hf.sample(1.3f, 1.6f, y));  // cell (1,1) triangle 1
    EXPECT_FALSE(hf.sample(1.6f, 1.3f, y));  // cell (1,1) triangle 2
    EXPECT_FALSE(hf.sample(1.2f, 0.8f, y));  // cell (1,0) triangle 1: (1,0), (1,1), (2,1)
    EXPECT_FALSE(hf.sample(0.2f, 1.1f, y));  // cell (0,1) triangle 2: (0,1), (1,1), (1,2)
    EXPECT_FALSE(hf.sample(1.f, 1.f, y));    // the nodata node itself
    ASSERT_TRUE(hf.sample(1.8f, 0.2f, y));   // cell (1,0) triangle 2: (1,0), (2,0), (2,1)
    // h = h(1,0) + u (h(2,0) - h(1,0)) + w (h(2,1) - h(2,0)) = 2 + 0.8 + 0.2 * 3
    EXPECT_NEAR(y, 2.f + 0.8f * 1.f + 0.2f * 3.f, 1e-5f);
    ASSERT_TRUE(hf.sample(0.2f, 1.8f, y));   // cell (0,1) triangle 1: (0,1), (0,2), (1,2)
    EXPECT_NEAR(y, 4.f + 0.2f * 1.f + 0.8f * 3.f, 1e-5f);
    EXPECT_EQ(hf.validNodes(), 8u);

    // a NaN elevation is nodata too, even when the mask says valid
    std::vector<float> h2 = {0, 0, 0, std::numeric_limits<float>::quiet_NaN()};
    const Heightfield hf2(2, 2, 1.f, 1.f, h2);
    EXPECT_FALSE(hf2.nodeValid(1, 1));
    EXPECT_FALSE(hf2.sample(0.5f, 0.4f, y));
    EXPECT_FALSE(hf2.sample(0.4f, 0.5f, y));
    EXPECT_EQ(hf2.validNodes(), 3u);
}

TEST(Heightfield, MinMaxOverValidNodesOnly) {
    std::vector<float> h = {5.f, -3.f, 1e9f, 12.5f, -1e9f, 7.f};
    std::vector<std::uint8_t> valid = {1, 1, 0, 1, 0, 1};
    const Heightfield hf(3, 2, 10.f, 10.f, h, valid);
    EXPECT_EQ(hf.minHeight(), -3.f);
    EXPECT_EQ(hf.maxHeight(), 12.5f);
    EXPECT_EQ(hf.validNodes(), 4u);
    std::vector<float> inf = {std::numeric_limits<float>::infinity(), 2.f, 4.f, 3.f};
    const Heightfield hf2(2, 2, 1.f, 1.f, inf);
    EXPECT_EQ(hf2.minHeight(), 2.f);
    EXPECT_EQ(hf2.maxHeight(), 4.f);
    // no valid node at all: a defined (0, 0) range rather than +-FLT_MAX
    const Heightfield hf3(2, 2, 1.f, 1.f, {1.f, 2.f, 3.f, 4.f}, {0, 0, 0, 0});
    EXPECT_EQ(hf3.validNodes(), 0u);
    EXPECT_EQ(hf3.minHeight(), 0.f);
    EXPECT_EQ(hf3.maxHeight(), 0.f);
    float y;
    EXPECT_FALSE(hf3.sample(0.5f, 0.5f, y));
}

TEST(Heightfield, RejectsMalformedGrids) {
    EXPECT_THROW(Heightfield(1, 5, 1.f, 1.f, std::vector<float>(5)), InputError);
    EXPECT_THROW(Heightfield(5, 1, 1.f, 1.f, std::vector<float>(5)), InputError);
    EXPECT_THROW(Heightfield(2, 2, 0.f, 1.f, std::vector<float>(4)), InputError);
    EXPECT_THROW(Heightfield(2, 2, 1.f, -1.f, std::vector<float>(4)), InputError);
    EXPECT_THROW(Heightfield(2, 2, std::numeric_limits<float>::quiet_NaN(), 1.f, std::vector<float>(4)),
                 InputError);
    EXPECT_THROW(Heightfield(2, 2, 1.f, 1.f, std::vector<float>(3)), InputError);
    EXPECT_THROW(Heightfield(2, 2, 1.f, 1.f, std::vector<float>(4), std::vector<std::uint8_t>(3, 1)),
                 InputError);
    EXPECT_NO_THROW(Heightfield(2, 2, 1.f, 1.f, std::vector<float>(4)));
}
