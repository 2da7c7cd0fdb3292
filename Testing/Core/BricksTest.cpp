// Variance bricking (paper 4.5): statistics against a naive per-brick computation,
// conservative rounding, the kappa map (Eq. 2), update semantics, and the property that
// makes skipping safe: a brick whose range excludes the isovalue is never sampled.
#include "TestFields.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <random>
#include <type_traits>

namespace pbvr
{
namespace
{

struct NaiveBrick
{
  double min, max, variance; ///< min, max: NaN when no voxel is finite
};

// Naive statistics: voxels [bB, min((b+1)B, dims-1)] inclusive per axis; range and
// two-pass population variance over the finite ones (NaN and +-inf never hold an
// isovalue). Bricks in x-fastest order.
template <class T>
std::vector<NaiveBrick> naiveBricks(const std::vector<T>& v, glm::ivec3 dims, int B, glm::ivec3& count)
{
  const glm::ivec3 cells = glm::max(dims - 1, glm::ivec3(1));
  count = (cells + B - 1) / B;
  std::vector<NaiveBrick> out;
  for (int bz = 0; bz < count.z; ++bz)
    for (int by = 0; by < count.y; ++by)
      for (int bx = 0; bx < count.x; ++bx)
      {
        const glm::ivec3 b(bx, by, bz), lo = b * B, hi = glm::min((b + 1) * B, dims - 1);
        std::vector<double> vals;
        for (int k = lo.z; k <= hi.z; ++k)
          for (int j = lo.y; j <= hi.y; ++j)
            for (int i = lo.x; i <= hi.x; ++i)
            {
              const double x = double(v[size_t(i) + size_t(dims.x) * (j + size_t(dims.y) * k)]);
              if (std::isfinite(x))
                vals.push_back(x);
            }
        NaiveBrick nb{ std::nan(""), std::nan(""), 0.0 };
        if (!vals.empty())
        {
          nb.min = *std::min_element(vals.begin(), vals.end());
          nb.max = *std::max_element(vals.begin(), vals.end());
          double mean = 0.0;
          for (double x : vals)
            mean += x;
          mean /= double(vals.size());
          for (double x : vals)
            nb.variance += (x - mean) * (x - mean);
          nb.variance /= double(vals.size());
        }
        out.push_back(nb);
      }
  return out;
}

template <class T>
std::vector<T> randomData(glm::ivec3 dims, double lo, double hi, unsigned seed)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  return test::sampleGrid<T>(dims, [&](glm::dvec3) { return std::is_integral<T>::value ? std::floor(u(rng)) : u(rng); });
}

template <class T>
void checkStatistics(const std::vector<T>& data, glm::ivec3 dims, int B)
{
  SCOPED_TRACE(::testing::Message() << "dims " << dims.x << "x" << dims.y << "x" << dims.z << " B " << B);
  VolumeBricks bricks;
  ASSERT_EQ(bricks.build(test::describe(data, dims), B), Status::Ok);
  glm::ivec3 count;
  const std::vector<NaiveBrick> ref = naiveBricks(data, dims, B, count);
  const BrickGrid g = bricks.grid();
  ASSERT_EQ(g.count, count);
  ASSERT_EQ(g.cells, glm::max(dims - 1, glm::ivec3(1)));
  ASSERT_EQ(bricks.statistics().size(), ref.size());
  double vMin = INFINITY, vMax = -INFINITY;
  for (size_t b = 0; b < ref.size(); ++b)
  {
    const BrickStatistics& s = bricks.statistics()[b];
    // These types' values are exact in float: outward rounding changes nothing.
    EXPECT_EQ(double(s.min), ref[b].min) << "brick " << b;
    EXPECT_EQ(double(s.max), ref[b].max) << "brick " << b;
    EXPECT_NEAR(s.variance, ref[b].variance, 1e-5 * std::max(1.0, ref[b].variance)) << "brick " << b;
    vMin = std::min(vMin, ref[b].variance);
    vMax = std::max(vMax, ref[b].variance);
  }
  EXPECT_NEAR(bricks.varianceMin(), vMin, 1e-5 * std::max(1.0, vMin));
  EXPECT_NEAR(bricks.varianceMax(), vMax, 1e-5 * std::max(1.0, vMax));
  // The brick fronts' blocks: the ranges of bricks of kFrontBlock cells, whatever B is.
  glm::ivec3 blockCount;
  const std::vector<NaiveBrick> blockRef = naiveBricks(data, dims, kFrontBlock, blockCount);
  const FrontBlocks f = bricks.frontBlocks();
  ASSERT_EQ(f.count, blockCount);
  ASSERT_EQ(f.cells, g.cells);
  for (size_t b = 0; b < blockRef.size(); ++b)
  {
    EXPECT_EQ(double(f.ranges[b].min), blockRef[b].min) << "block " << b;
    EXPECT_EQ(double(f.ranges[b].max), blockRef[b].max) << "block " << b;
  }
}

template <class T>
void checkStatisticsForAllShapes(double lo, double hi)
{
  const glm::ivec3 shapes[] = { { 13, 9, 7 }, { 13, 1, 7 }, { 1, 9, 7 }, { 1, 1, 13 }, { 17, 9, 1 }, { 1, 1, 1 } };
  unsigned seed = 30;
  for (const glm::ivec3 dims : shapes)
    for (int B : { 1, 4, 8 })
      checkStatistics(randomData<T>(dims, lo, hi, seed++), dims, B);
}

TEST(Bricks, StatisticsMatchNaiveComputationUInt8) { checkStatisticsForAllShapes<uint8_t>(0.0, 256.0); }
TEST(Bricks, StatisticsMatchNaiveComputationInt16) { checkStatisticsForAllShapes<int16_t>(-32768.0, 32768.0); }
TEST(Bricks, StatisticsMatchNaiveComputationFloat) { checkStatisticsForAllShapes<float>(-1e3, 1e3); }

TEST(Bricks, VarianceOfLargeOffsetDataIsAccurate)
{
  // Values near 1e7 varying by a few units: a naive E[x^2] - E[x]^2 in float or double
  // without a shift would lose it.
  const glm::ivec3 dims(9, 9, 9);
  std::vector<float> v = randomData<float>(dims, 0.0, 4.0, 40);
  for (float& x : v)
    x = float(1e7 + std::floor(x));
  checkStatistics(v, dims, 4);
}

// Outward rounding: for values that float cannot hold, [min, max] must still contain
// every voxel, and be the tightest float interval that does.
template <class T>
void checkConservative(const std::vector<T>& values)
{
  const glm::ivec3 dims(int(values.size()), 1, 1);
  VolumeBricks bricks;
  ASSERT_EQ(bricks.build(test::describe(values, dims), 1), Status::Ok);
  for (size_t b = 0; b + 1 < values.size(); ++b)
  {
    const double lo = std::min(double(values[b]), double(values[b + 1]));
    const double hi = std::max(double(values[b]), double(values[b + 1]));
    const BrickStatistics& s = bricks.statistics()[b];
    SCOPED_TRACE(::testing::Message() << "brick " << b << " values " << lo << " .. " << hi);
    EXPECT_LE(double(s.min), lo);
    EXPECT_GE(double(s.max), hi);
    // Tightest: the next float inward is already inside the true range.
    EXPECT_GT(double(std::nextafter(s.min, INFINITY)), lo);
    EXPECT_LT(double(std::nextafter(s.max, -INFINITY)), hi);
    // The traversal asks with the isovalue rounded to float: still contained.
    for (T x : { values[b], values[b + 1] })
      EXPECT_TRUE(containsIso(s.min, s.max, float(x)));
  }
}

TEST(Bricks, RangeRoundsOutwardForInt32)
{
  // 16777217 = 2^24 + 1 is the first int32 that float cannot represent.
  checkConservative<int32_t>({ 16777217, 16777217, 16777219, 2147483647, 2147483647, -2147483647, -16777217 });
  checkConservative<uint32_t>({ 16777217u, 4294967295u, 4294967295u, 33554435u });
}

TEST(Bricks, RangeRoundsOutwardForDouble)
{
  checkConservative<double>({ 1e300, 1e300, -1e300, 0.1, 0.1, 1.0 + 1e-12, 3e38, -3.4028235677973366e38 });
  // A brick of 1e300 contains the isovalue 1e300 (float(1e300) is +inf).
  const std::vector<double> v{ 1e300, 1e300 };
  VolumeBricks bricks;
  ASSERT_EQ(bricks.build(test::describe(v, { 2, 1, 1 }), 8), Status::Ok);
  EXPECT_TRUE(containsIso(bricks.statistics()[0].min, bricks.statistics()[0].max, float(1e300)));
  EXPECT_FALSE(containsIso(bricks.statistics()[0].min, bricks.statistics()[0].max, 1e30f));
}

TEST(Bricks, BrickOfOnlyNaNNeverContainsAnIsovalue)
{
  // 9x5x5 with B = 4: bricks x = 0 (voxels x 0..4) and x = 1 (voxels x 4..8). Voxels
  // x >= 4 are NaN: brick 1 is all NaN, brick 0 keeps its finite voxels x 0..3.
  const glm::ivec3 dims(9, 5, 5);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const auto v = test::sampleGrid<float>(dims, [&](glm::dvec3 p) { return p.x >= 4.0 ? double(nan) : 5.0 + p.x; });
  VolumeBricks bricks;
  ASSERT_EQ(bricks.build(test::describe(v, dims), 4), Status::Ok);
  ASSERT_EQ(bricks.statistics().size(), size_t(2 * 1 * 1));
  const BrickStatistics& allNaN = bricks.statistics()[1];
  for (float iso : { 0.0f, 5.0f, 7.0f, -1e30f, 1e30f, -INFINITY, INFINITY, nan })
    EXPECT_FALSE(containsIso(allNaN.min, allNaN.max, iso)) << "iso " << iso;
  // The partly NaN brick keeps the range of its finite voxels (x = 0..3: 5..8).
  EXPECT_EQ(bricks.statistics()[0].min, 5.0f);
  EXPECT_EQ(bricks.statistics()[0].max, 8.0f);
  EXPECT_EQ(bricks.statistics()[1].variance, 0.0f);
  // The fronts' blocks of 4 cells are these bricks: the NaN one holds nothing either.
  static_assert(kFrontBlock == 4, "the layout above assumes blocks of 4 cells");
  const FrontBlocks f = bricks.frontBlocks();
  ASSERT_EQ(f.count, glm::ivec3(2, 1, 1));
  for (float iso : { 0.0f, 5.0f, 7.0f, -INFINITY, INFINITY, nan })
    EXPECT_FALSE(containsIso(f.ranges[1].min, f.ranges[1].max, iso)) << "iso " << iso;
  EXPECT_EQ(f.ranges[0].min, 5.0f);
  EXPECT_EQ(f.ranges[0].max, 8.0f);
}

// A region's range is the union of its bricks' ranges (so it excludes an isovalue only
// where each of its bricks does): checked against the bricks themselves, on a volume
// whose brick counts are not multiples of kRegionBricks (partial regions at the far
// faces) and with a region whose bricks are all NaN (no range: it contains nothing).
TEST(Bricks, RegionRangeIsTheUnionOfItsBricks)
{
  const glm::ivec3 dims(37, 22, 13); // bricks of 4 cells: 9 x 6 x 3, regions 3 x 2 x 1
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const auto v = test::sampleGrid<float>(dims, [&](glm::dvec3 p) {
    return p.x >= 17.0 ? double(nan) : std::sin(0.3 * p.x) * 10.0 + p.y - 0.5 * p.z;
  });
  VolumeBricks bricks;
  ASSERT_EQ(bricks.build(test::describe(v, dims), 4), Status::Ok);
  const BrickGrid g = bricks.grid();
  ASSERT_EQ(g.count, glm::ivec3(9, 6, 3));
  ASSERT_EQ(g.regionCount, glm::ivec3(3, 2, 1));
  ASSERT_EQ(bricks.regions().size(), size_t(6));
  ASSERT_EQ(g.regions, bricks.regions().data());
  for (int r = 0; r < 6; ++r)
  {
    const glm::ivec3 q(r % 3, (r / 3) % 2, 0);
    float lo = INFINITY, hi = -INFINITY;
    for (int z = 0; z < g.count.z; ++z)
      for (int y = 0; y < g.count.y; ++y)
        for (int x = 0; x < g.count.x; ++x)
          if (glm::ivec3(x, y, z) / kRegionBricks == q)
          {
            const BrickStatistics& b = bricks.statistics()[size_t(g.indexOf({ x, y, z }))];
            if (b.min <= b.max)
            {
              lo = std::min(lo, b.min);
              hi = std::max(hi, b.max);
            }
          }
    const BrickRange& range = bricks.regions()[size_t(r)];
    if (lo > hi)
    {
      // Region x = 2 (cells 32..35, voxels x >= 32) is all NaN.
      EXPECT_EQ(q.x, 2);
      EXPECT_TRUE(std::isnan(range.min) && std::isnan(range.max)) << "region " << r;
      glm::ivec3 a, b;
      for (float iso : { -1e30f, 0.0f, 5.0f, 1e30f, -INFINITY, INFINITY })
        EXPECT_TRUE(g.regionEmpty(q * kRegionBricks, iso, a, b)) << "region " << r << " iso " << iso;
      continue;
    }
    EXPECT_EQ(range.min, lo) << "region " << r;
    EXPECT_EQ(range.max, hi) << "region " << r;
    glm::ivec3 a, b;
    EXPECT_FALSE(g.regionEmpty(q * kRegionBricks + 1, 0.5f * (lo + hi), a, b));
    ASSERT_TRUE(g.regionEmpty(q * kRegionBricks, hi + 1.0f, a, b));
    EXPECT_EQ(a, q * kRegionBricks);
    EXPECT_EQ(b, glm::min(a + kRegionBricks, g.count)) << "region " << r;
  }
}

// The clearance map is each brick's chessboard distance to the nearest brick that may
// hold the isovalue, capped at kClearanceMax: checked against brute force on a field
// with scattered small features and a NaN slab (whose bricks hold nothing), for several
// isovalues, one that no brick holds among them. The grid carries the map for its own
// isovalue only, and emptyBox ignores it for another.
TEST(Bricks, ClearanceIsTheChessboardDistanceToABrickThatMayHoldTheIsovalue)
{
  const glm::ivec3 dims(61, 45, 30); // bricks of 4 cells: 15 x 11 x 8
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const auto v = test::sampleGrid<float>(dims, [&](glm::dvec3 p) {
    if (p.z >= 25.0)
      return double(nan);
    // Bumps at a few points, each a few bricks across, in an otherwise flat field.
    const glm::dvec3 at[3] = { { 10, 7, 5 }, { 47, 33, 18 }, { 30, 40, 9 } };
    double f = 0.0;
    for (const glm::dvec3& a : at)
      f = std::fmax(f, 10.0 - glm::length(p - a));
    return f;
  });
  VolumeBricks bricks;
  ASSERT_EQ(bricks.build(test::describe(v, dims), 4), Status::Ok);
  EXPECT_EQ(bricks.grid().clearance, nullptr);
  const glm::ivec3 n = bricks.grid().count;
  ASSERT_EQ(n, glm::ivec3(15, 11, 8));
  int farthest = 0;
  for (const float iso : { 1.0f, 6.0f, 9.5f, 100.0f })
  {
    bricks.updateClearance(iso);
    const BrickGrid g = bricks.grid();
    ASSERT_EQ(g.clearance, bricks.clearance().data());
    ASSERT_EQ(g.clearanceIso, iso);
    ASSERT_EQ(bricks.clearance().size(), size_t(n.x) * n.y * n.z);
    std::vector<glm::ivec3> holding;
    for (int z = 0; z < n.z; ++z)
      for (int y = 0; y < n.y; ++y)
        for (int x = 0; x < n.x; ++x)
        {
          const BrickStatistics& b = bricks.statistics()[size_t(g.indexOf({ x, y, z }))];
          if (containsIso(b.min, b.max, iso))
            holding.push_back({ x, y, z });
        }
    EXPECT_EQ(holding.empty(), iso == 100.0f);
    for (int z = 0; z < n.z; ++z)
      for (int y = 0; y < n.y; ++y)
        for (int x = 0; x < n.x; ++x)
        {
          int d = kClearanceMax;
          for (const glm::ivec3& h : holding)
          {
            const glm::ivec3 e = glm::abs(h - glm::ivec3(x, y, z));
            d = std::min(d, std::max(e.x, std::max(e.y, e.z)));
          }
          ASSERT_EQ(int(g.clearance[g.indexOf({ x, y, z })]), d) << x << " " << y << " " << z << " iso " << iso;
          if (d < kClearanceMax)
            farthest = std::max(farthest, d);
        }
    // Another isovalue than the map's: emptyBox gives at most the brick's region.
    glm::ivec3 lo, hi;
    const glm::ivec3 b(7, 5, 7);
    ASSERT_GE(g.clearance[g.indexOf(b)], 2) << "iso " << iso;
    ASSERT_TRUE(g.emptyBox(b, iso, lo, hi));
    const int c = g.clearance[g.indexOf(b)];
    EXPECT_EQ(lo, glm::max(b - (c - 1), glm::ivec3(0)));
    EXPECT_EQ(hi, glm::min(b + c, n));
    glm::ivec3 rlo, rhi;
    if (g.emptyBox(b, iso + 0.25f, lo, hi))
    {
      ASSERT_TRUE(g.regionEmpty(b, iso + 0.25f, rlo, rhi));
      EXPECT_EQ(lo, rlo);
      EXPECT_EQ(hi, rhi);
    }
  }
  EXPECT_GE(farthest, 5); // the map was tested beyond a region's width
}

// The fronts' shell (FrontShellBlock) is every block that may hold the isovalue with the
// faces whose neighbour cannot (or lies outside the grid), in index order; its bricks
// (FrontShellBrick) group its blocks by the brick that holds each block's low corner, each
// with the union of their boxes and of their faces. Checked against a direct computation,
// with bricks a multiple of the blocks and not, and a NaN slab that holds nothing.
TEST(Bricks, FrontShellIsTheBlocksBesideOnesThatCannotHoldTheIsovalueGroupedByBrick)
{
  const glm::ivec3 dims(50, 37, 29); // cells 49 x 36 x 28: blocks 13 x 9 x 7, the last ones partial
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const auto v = test::sampleGrid<float>(dims, [&](glm::dvec3 p) {
    return p.x >= 40.0 && p.x < 45.0 ? double(nan) : 20.0 - glm::length(p - glm::dvec3(24, 17, 13));
  });
  for (const int B : { 8, 6 })
    for (const float iso : { 1.0f, 12.0f, 100.0f })
    {
      SCOPED_TRACE(::testing::Message() << "bricks of " << B << ", iso " << iso);
      VolumeBricks bricks;
      ASSERT_EQ(bricks.build(test::describe(v, dims), B), Status::Ok);
      EXPECT_FALSE(bricks.frontBlocks().hasShell);
      bricks.updateFrontShell(iso);
      const FrontBlocks f = bricks.frontBlocks();
      ASSERT_TRUE(f.hasShell);
      ASSERT_EQ(f.shellIso, iso);
      const glm::ivec3 n = f.count;
      ASSERT_EQ(n, glm::ivec3(13, 9, 7));
      // The blocks' ranges from the voxels, not from the library's; the faces by the six
      // steps, bit k for step k (x low, x high, y low, ...).
      glm::ivec3 counted;
      const std::vector<NaiveBrick> ref = naiveBricks(v, dims, kFrontBlock, counted);
      ASSERT_EQ(counted, n);
      auto holds = [&](glm::ivec3 b) {
        if (b.x < 0 || b.y < 0 || b.z < 0 || b.x >= n.x || b.y >= n.y || b.z >= n.z)
          return false;
        const NaiveBrick& r = ref[size_t(b.x + n.x * (b.y + n.y * b.z))];
        return r.min <= double(iso) && double(iso) <= r.max; // false for NaN
      };
      const glm::ivec3 steps[6] = { { -1, 0, 0 }, { 1, 0, 0 }, { 0, -1, 0 }, { 0, 1, 0 }, { 0, 0, -1 }, { 0, 0, 1 } };
      std::vector<FrontShellBlock> shell;
      std::map<int64_t, FrontShellBrick> byBrick;
      for (int z = 0; z < n.z; ++z)
        for (int y = 0; y < n.y; ++y)
          for (int x = 0; x < n.x; ++x)
          {
            const glm::ivec3 b(x, y, z);
            uint32_t faces = 0;
            for (int k = 0; k < 6; ++k)
              if (!holds(b + steps[k]))
                faces |= 1u << k;
            if (!holds(b) || faces == 0)
              continue;
            shell.push_back({ b, faces });
            const glm::ivec3 lo = b * kFrontBlock, hi = glm::min(lo + kFrontBlock, f.cells);
            const auto at = byBrick.emplace(bricks.grid().indexOf(lo / B), FrontShellBrick{ lo, hi, faces });
            FrontShellBrick& g = at.first->second;
            g.lo = glm::min(g.lo, lo);
            g.hi = glm::max(g.hi, hi);
            g.faces |= faces;
          }
      EXPECT_EQ(shell.empty(), iso == 100.0f);
      ASSERT_EQ(f.shellSize, shell.size());
      for (size_t k = 0; k < shell.size(); ++k)
      {
        ASSERT_EQ(f.shell[k].block, shell[k].block) << k;
        ASSERT_EQ(f.shell[k].faces, shell[k].faces) << k;
      }
      ASSERT_EQ(f.shellBrickCount, byBrick.size());
      if (!shell.empty())
        EXPECT_LT(byBrick.size(), shell.size()); // fewer rectangles than blocks
      for (size_t k = 0; k < f.shellBrickCount; ++k)
      {
        const FrontShellBrick& got = f.shellBricks[k];
        const auto want = byBrick.find(bricks.grid().indexOf(got.lo / B));
        ASSERT_NE(want, byBrick.end()) << k;
        EXPECT_EQ(got.lo, want->second.lo) << k;
        EXPECT_EQ(got.hi, want->second.hi) << k;
        EXPECT_EQ(got.faces, want->second.faces) << k;
      }
    }
}

TEST(Bricks, KappaFromVarianceIsTheLinearMap)
{
  const float kMin = 0.1f, kMax = 0.3f, vMin = 2.0f, vMax = 10.0f;
  EXPECT_FLOAT_EQ(kappaFromVariance(vMin, vMin, vMax, kMin, kMax), kMin);
  EXPECT_FLOAT_EQ(kappaFromVariance(vMax, vMin, vMax, kMin, kMax), kMax);
  EXPECT_FLOAT_EQ(kappaFromVariance(6.0f, vMin, vMax, kMin, kMax), 0.2f);
  for (float v = vMin; v <= vMax; v += 0.5f)
    EXPECT_NEAR(kappaFromVariance(v, vMin, vMax, kMin, kMax), kMin + (v - vMin) * (kMax - kMin) / (vMax - vMin), 1e-7);
  // Guard vMax == vMin: nothing to rank, the most careful step (documented).
  EXPECT_EQ(kappaFromVariance(3.0f, 3.0f, 3.0f, kMin, kMax), kMax);
  EXPECT_EQ(kappaFromVariance(0.0f, 0.0f, 0.0f, 0.2f, 0.7f), 0.7f);
  EXPECT_FLOAT_EQ(stepFromKappa(0.25f), 4.0f);
}

TEST(Bricks, AssignStepsGivesOneOverKappa)
{
  const glm::ivec3 dims(17, 13, 9);
  // Variance that varies from brick to brick: noise whose amplitude grows with x.
  std::mt19937 rng(50);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto v = test::sampleGrid<float>(dims, [&](glm::dvec3 p) { return 10.0 + p.x * p.x * u(rng); });
  VolumeBricks bricks;
  ASSERT_EQ(bricks.build(test::describe(v, dims), 4), Status::Ok);
  glm::ivec3 count;
  const std::vector<NaiveBrick> ref = naiveBricks(v, dims, 4, count);
  double vMin = INFINITY, vMax = -INFINITY;
  for (const NaiveBrick& b : ref)
  {
    vMin = std::min(vMin, b.variance);
    vMax = std::max(vMax, b.variance);
  }
  ASSERT_GT(vMax, vMin);
  for (float kMin : { 0.1f, 0.5f })
  {
    const float kMax = 3.0f * kMin;
    bricks.assignSteps(kMin, kMax);
    for (size_t b = 0; b < ref.size(); ++b)
    {
      const double kappa = kMin + (ref[b].variance - vMin) * (kMax - kMin) / (vMax - vMin);
      EXPECT_NEAR(bricks.statistics()[b].dt, 1.0 / kappa, 1e-4 / kappa) << "brick " << b;
    }
  }
}

TEST(Bricks, UpdateRebuildsOnlyWhenTheDataOrBrickSizeChange)
{
  const glm::ivec3 dims(9, 9, 9);
  std::vector<float> v = randomData<float>(dims, 0.0, 10.0, 60);
  const VolumeDesc d = test::describe(v, dims);
  VolumeBricks bricks;
  bool rebuilt = false;
  ASSERT_EQ(bricks.update(d, 1, 4, 0.1f, 0.3f, &rebuilt), Status::Ok);
  EXPECT_TRUE(rebuilt);
  const float max0 = bricks.statistics()[0].max;
  ASSERT_EQ(bricks.update(d, 1, 4, 0.1f, 0.3f, &rebuilt), Status::Ok);
  EXPECT_FALSE(rebuilt);

  // Same version: the scalars are taken as unchanged even if edited (the version is the
  // caller's promise), so the old statistics stay.
  v[0] = 1000.0f;
  ASSERT_EQ(bricks.update(d, 1, 4, 0.1f, 0.3f, &rebuilt), Status::Ok);
  EXPECT_FALSE(rebuilt);
  EXPECT_EQ(bricks.statistics()[0].max, max0);

  // A kappa change reassigns steps without a rebuild.
  const double vMin = bricks.varianceMin(), vMax = bricks.varianceMax();
  ASSERT_EQ(bricks.update(d, 1, 4, 0.5f, 1.0f, &rebuilt), Status::Ok);
  EXPECT_FALSE(rebuilt);
  for (const BrickStatistics& s : bricks.statistics())
    EXPECT_NEAR(s.dt, 1.0 / (0.5 + (s.variance - vMin) * 0.5 / (vMax - vMin)), 1e-5);
  EXPECT_EQ(bricks.statistics()[0].max, max0);

  // A new data version rebuilds: the edit is now seen.
  ASSERT_EQ(bricks.update(d, 2, 4, 0.5f, 1.0f, &rebuilt), Status::Ok);
  EXPECT_TRUE(rebuilt);
  EXPECT_EQ(bricks.statistics()[0].max, 1000.0f);
  // And the steps still follow the current kappa range after the rebuild.
  for (const BrickStatistics& s : bricks.statistics())
  {
    EXPECT_GE(s.dt, 1.0f - 1e-6f);
    EXPECT_LE(s.dt, 2.0f + 1e-6f);
  }

  // Brick size change.
  ASSERT_EQ(bricks.update(d, 2, 8, 0.5f, 1.0f, &rebuilt), Status::Ok);
  EXPECT_TRUE(rebuilt);
  EXPECT_EQ(bricks.grid().size, 8);
  EXPECT_EQ(bricks.grid().count, glm::ivec3(1));

  // Another pointer under the same version rebuilds.
  std::vector<float> copy = v;
  copy[0] = -5.0f;
  ASSERT_EQ(bricks.update(test::describe(copy, dims), 2, 8, 0.5f, 1.0f, &rebuilt), Status::Ok);
  EXPECT_TRUE(rebuilt);
  EXPECT_EQ(bricks.statistics()[0].min, -5.0f);
  ASSERT_EQ(bricks.update(test::describe(copy, dims), 2, 8, 0.5f, 1.0f, &rebuilt), Status::Ok);
  EXPECT_FALSE(rebuilt);
}

// ---- A brick that cannot hold the isovalue is never sampled ------------------------------

// Forwards to VolumeView<float> and records every trilinear sample position.
struct RecordingView
{
  using Real = float;
  VolumeView<float> vol;
  glm::ivec3 dims;
  std::vector<glm::vec3>* log;

  explicit RecordingView(const VolumeDesc& d, std::vector<glm::vec3>* l)
    : vol(d)
    , dims(d.dims)
    , log(l)
  {
  }
  glm::ivec3 cellCount() const { return vol.cellCount(); }
  glm::ivec3 cellOf(glm::vec3 p) const { return vol.cellOf(p); }
  float sample(glm::vec3 p) const
  {
    log->push_back(p);
    return vol.sample(p);
  }
  void cellCorners(glm::ivec3 c, float v[8]) const { vol.cellCorners(c, v); }
  void cellCorners(glm::ivec3 c, float v[8], float& lo, float& hi) const { vol.cellCorners(c, v, lo, hi); }
  glm::vec3 gradient(glm::vec3 p, int order) const { return vol.gradient(p, order); }
  static int gradientSamples(int order) { return VolumeView<float>::gradientSamples(order); }
};

TEST(Bricks, BrickThatCannotHoldTheIsovalueIsNeverSampled)
{
  // 41^3 voxels, B = 8: 5^3 bricks. Background 0, a blob of 100, a slab of 200 and a
  // slab of NaN (bricks x = 4 hold only NaN): bricks of a constant far from the iso 50,
  // bricks without a finite voxel, and bricks with the crossing.
  const glm::ivec3 dims(41, 41, 41);
  const glm::dvec3 c(17.3, 21.1, 19.6);
  const auto v = test::sampleGrid<float>(dims, [&](glm::dvec3 p) {
    if (p.x >= 32.0)
      return std::nan("");
    if (p.z >= 33.0)
      return 200.0;
    return glm::length(p - c) <= 6.0 ? 100.0 : 0.0;
  });
  const float iso = 50.0f;
  const int B = 8;
  glm::ivec3 count;
  const std::vector<NaiveBrick> ref = naiveBricks(v, dims, B, count);
  std::vector<bool> excluded(ref.size());
  int nExcluded = 0;
  for (size_t b = 0; b < ref.size(); ++b)
    nExcluded += (excluded[b] = !(ref[b].min <= iso && iso <= ref[b].max));
  ASSERT_GT(nExcluded, 60);
  ASSERT_LT(nExcluded, int(ref.size()));

  const VolumeDesc d = test::describe(v, dims);
  VolumeBricks bricks;
  std::vector<glm::vec3> log;
  const RecordingView rv(d, &log);
  const glm::vec3 hiBox(dims - 1);

  // The brick whose box holds p strictly inside, and how deep: the distance from p to the
  // nearest face of that box (0 on a face or outside the volume).
  auto brickDepth = [&](glm::vec3 p, int& index) -> double {
    glm::ivec3 b;
    double depth = 1e30;
    for (int a = 0; a < 3; ++a)
    {
      const double q = std::min(std::max(double(p[a]), 0.0), double(hiBox[a]));
      b[a] = std::min(int(q / B), count[a] - 1);
      const double lo = double(b[a] * B), hi = std::min(double((b[a] + 1) * B), double(hiBox[a]));
      depth = std::min({ depth, double(p[a]) - lo, hi - double(p[a]) });
    }
    index = b.x + count.x * (b.y + count.y * b.z);
    return std::max(depth, 0.0);
  };

  std::mt19937 rng(70);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f), unit(0.0f, 1.0f);
  int rays = 0, hits = 0;
  uint64_t samples = 0, skipped = 0;
  double maxIntrusion = 0.0;
  for (float kappaMin : { 0.1f, 0.5f })
  {
    ASSERT_EQ(bricks.update(d, 1, B, kappaMin, 3.0f * kappaMin), Status::Ok);
    const BrickGrid grid = bricks.grid();
    for (int n = 0; n < 1500; ++n, ++rays)
    {
      // From outside toward a random point in the volume; a third of them aimed at the
      // blob so the walks go through skipped bricks into sampled ones and back.
      glm::vec3 target(unit(rng) * hiBox.x, unit(rng) * hiBox.y, unit(rng) * hiBox.z);
      if (n % 3 == 0)
        target = glm::vec3(c) + 4.0f * glm::vec3(u(rng), u(rng), u(rng));
      glm::vec3 dir(u(rng), u(rng), u(rng));
      if (n % 10 == 0) // axis-parallel rays run along brick faces and edges
        dir = glm::vec3(0.0f), dir[n % 3] = 1.0f, target = glm::floor(target / float(B)) * float(B);
      if (glm::length(dir) < 1e-3f)
        dir = glm::vec3(0.0f, 0.0f, 1.0f);
      Ray r;
      r.dir = glm::normalize(dir);
      r.origin = target - 80.0f * r.dir;
      const Interval span = intersectBox(r, glm::vec3(0.0f), hiBox, 0.0f, kFar);
      TraversalCounters counters;
      log.clear();
      const TraversalResult s = sparseTraversal(rv, grid, r, span, iso, 5, counters);
      const float tp = span.empty() ? 0.0f : span.t0 + unit(rng) * (span.t1 - span.t0);
      const TraversalResult l = localTraversal(rv, grid, r, span, tp, iso, 5, counters);
      hits += s.hit + l.hit;
      samples += log.size();
      skipped += counters.bricksSkipped;
      for (const glm::vec3& p : log)
      {
        int b;
        const double depth = brickDepth(p, b);
        if (!excluded[size_t(b)])
          continue;
        // A sample taken where the walk leaves a brick lies on the shared face up to the
        // float rounding of ray.at(t) (a few 1e-6 voxels); its trilinear weights on the
        // excluded brick's own voxels are of that size. Anything deeper is a real sample.
        maxIntrusion = std::max(maxIntrusion, depth);
        ASSERT_LE(depth, 1e-4) << "sample (" << p.x << ", " << p.y << ", " << p.z << ") inside brick " << b
                               << " of range [" << ref[size_t(b)].min << ", " << ref[size_t(b)].max << "], ray " << n
                               << " kappaMin " << kappaMin;
      }
    }
  }
  // Not vacuous: the walks sampled, skipped and found the surface.
  EXPECT_GT(hits, 500);
  EXPECT_GT(skipped, uint64_t(1000));
  EXPECT_GT(samples, uint64_t(10000));
  std::printf("[ brick skip ] %d rays x (sparse + local): %llu samples, %llu brick crossings skipped, %d hits, "
              "%d of %zu bricks excluded, deepest sample inside an excluded brick %.3g voxels\n",
    rays, (unsigned long long)samples, (unsigned long long)skipped, hits, nExcluded, ref.size(), maxIntrusion);
}

} // namespace
} // namespace pbvr
