// The means of issue 8 that change which pixels are searched how: the rolling refresh,
// certified local traversal, kept misses (with the screen-motion bound they rely on)
// and the screen rectangle outside of which no ray is generated.
#include "TestFields.h"

#include "pbvr/Renderer.h"
#include "pbvr/Traversal.h"
#include "pbvr/VolumeBricks.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <random>

using namespace pbvr;

namespace
{

// A sphere off the volume's centre: orbiting the volume, it sweeps across the screen,
// so surfaces enter rays that missed them the frame before.
struct OffCentreScene
{
  glm::ivec3 dims{ 48 };
  std::vector<float> data = test::sampleGrid<float>(dims, test::SphereField{ glm::dvec3(16.0, 23.5, 30.0) });
  VolumeDesc vol = test::describe(data, dims);
  glm::dvec3 centre{ 23.5 };

  FrameRequest request(double degrees, int size = 96, bool parallel = false) const
  {
    return test::lookAtRequest(vol, test::orbitEye(centre, 120.0, degrees), centre, size, size, 10.0, parallel);
  }
};

// A column of 12 x 12 x 64 voxels, 0 but for a sheet one voxel thick at z = 31 and a slab
// from z = 50 on (each where asked for), both 1: at iso 0.9 the sheet is 0.2 voxel thick
// along z, thinner than any step.
const glm::ivec3 kSheetDims(12, 12, 64);
std::vector<float> sheetAndSlab(bool sheet, bool slab)
{
  const glm::ivec3 d = kSheetDims;
  std::vector<float> v(size_t(d.x) * d.y * d.z, 0.0f);
  for (int z = 0; z < d.z; ++z)
    for (int i = 0; i < d.x * d.y; ++i)
      v[size_t(z) * d.x * d.y + i] = (sheet && z == 31) || (slab && z >= 50) ? 1.0f : 0.0f;
  return v;
}

int count(const View& v, TraversalKind k)
{
  return int(std::count(v.traversal.begin(), v.traversal.end(), uint8_t(k)));
}

} // namespace

TEST(Refresh, RollingRefreshVerifiesEveryPixelOnceInAlphaFramesWithoutFullFrames)
{
  const OffCentreScene s;
  // With kept misses too: a miss kept without a search is still verified in its phase.
  for (int run = 0; run < 4; ++run)
  {
    const bool keep = run >= 2;
    const int alpha = run % 2 ? 10 : 3;
    CpuRenderer cpu(1);
    VolumeBricks bricks;
    View view;
    FrameStatistics st;
    std::vector<int> fullCount(96 * 96, 0), boxFrames(96 * 96, 0);
    for (int f = 0; f <= 2 * alpha; ++f)
    {
      FrameRequest r = s.request(0.5 * f);
      r.settings.fullRefreshInterval = alpha;
      r.settings.refreshMode = RefreshMode::Rolling;
      r.settings.keepMisses = keep;
      ASSERT_EQ(cpu.render(r, bricks, view, st), Status::Ok);
      EXPECT_EQ(st.kind, f == 0 ? FrameKind::FullInvalidated : FrameKind::Predicted) << "frame " << f;
      if (f == 0 || f > alpha)
        continue;
      // Frames 1..alpha hold every phase once.
      for (size_t i = 0; i < fullCount.size(); ++i)
      {
        fullCount[i] += view.traversal[i] == uint8_t(TraversalKind::Full);
        boxFrames[i] += view.traversal[i] != uint8_t(TraversalKind::None);
      }
      // A phase is about 1/alpha of the pixels, not a band or nothing.
      const double share = double(st.pixels[int(TraversalKind::Full)]) /
        double(st.pixels[int(TraversalKind::Full)] + st.pixels[int(TraversalKind::Local)] +
          st.pixels[int(TraversalKind::Sparse)] + st.pixels[int(TraversalKind::KeptMiss)]);
      EXPECT_GT(share, 0.5 / alpha) << "alpha " << alpha << " frame " << f;
      EXPECT_LT(share, 1.5 / alpha + 0.02) << "alpha " << alpha << " frame " << f;
    }
    int inBoxEveryFrame = 0;
    for (size_t i = 0; i < fullCount.size(); ++i)
      if (boxFrames[i] == alpha)
      {
        ++inBoxEveryFrame;
        EXPECT_GE(fullCount[i], 1) << "pixel " << i << " never verified, alpha " << alpha << " keep " << keep;
      }
    EXPECT_GT(inBoxEveryFrame, 2000);
  }
}

TEST(Refresh, PeriodicModeKeepsThePapersFullFrames)
{
  const OffCentreScene s;
  CpuRenderer cpu(1);
  VolumeBricks bricks;
  View view;
  FrameStatistics st;
  for (int f = 0; f <= 10; ++f)
  {
    FrameRequest r = s.request(0.5 * f);
    r.settings.refreshMode = RefreshMode::Periodic;
    r.settings.fullRefreshInterval = 5;
    ASSERT_EQ(cpu.render(r, bricks, view, st), Status::Ok);
    const bool full = f % 5 == 0;
    EXPECT_EQ(st.kind != FrameKind::Predicted, full) << "frame " << f;
    // Predicted frames fully traverse only the rays that newly enter the box, along its
    // outline (24 to 33 of 9216 pixels here), not a rolling share (about 1800).
    if (!full)
      EXPECT_LT(count(view, TraversalKind::Full), 100) << "frame " << f;
  }
}

// Fig. 5: two slabs along z, the far one predicted. Uncertified local traversal finds
// the far slab again; certified, it finds the near one in the same frame.
TEST(Refresh, CertifiedLocalFindsTheNearerSurface)
{
  const glm::ivec3 dims(12, 12, 64);
  std::vector<float> v(size_t(dims.x) * dims.y * dims.z, 0.0f);
  for (int z = 0; z < dims.z; ++z)
    for (int i = 0; i < dims.x * dims.y; ++i)
      v[size_t(z) * dims.x * dims.y + i] = (z >= 14 && z <= 16) || (z >= 44 && z <= 46) ? 1.0f : 0.0f;
  const VolumeDesc desc = test::describe(v, dims);
  const VolumeView<float> vol(desc);
  VolumeBricks bricks;
  ASSERT_EQ(bricks.build(desc, 8), Status::Ok);
  bricks.assignSteps(0.1f, 0.3f);
  const BrickGrid grid = bricks.grid();
  Ray ray;
  ray.origin = glm::vec3(5.3f, 6.1f, -10.0f);
  ray.dir = glm::vec3(0.0f, 0.0f, 1.0f);
  const Interval span = intersectBox(ray, glm::vec3(0.0f), glm::vec3(dims - 1), 0.0f, kFar);
  const float farT = 10.0f + 43.5f, nearT = 10.0f + 13.5f;
  TraversalCounters n;
  const TraversalResult plain = localTraversal(vol, grid, ray, span, farT, 0.5f, 5, n, false);
  ASSERT_TRUE(plain.hit);
  EXPECT_NEAR(plain.t, farT, 0.5f); // the configuration of Fig. 5: the far slab again
  TraversalCounters nc;
  const TraversalResult certified = localTraversal(vol, grid, ray, span, farT, 0.5f, 5, nc, true);
  ASSERT_TRUE(certified.hit);
  EXPECT_NEAR(certified.t, nearT, 0.5f);
  EXPECT_GT(nc.samples, n.samples);
  // Where nothing lies in front, certification finds the same surface (from brackets of
  // its own, so to within the refinement's resolution, not to the bit).
  TraversalCounters n2;
  const TraversalResult same = localTraversal(vol, grid, ray, span, nearT, 0.5f, 5, n2, true);
  ASSERT_TRUE(same.hit);
  EXPECT_NEAR(same.t, localTraversal(vol, grid, ray, span, nearT, 0.5f, 5, n2, false).t, 0.1f);
}

// A one-voxel sheet, thinner than every step, at a depth that puts no step's sample inside
// it: sparse traversal steps over it. Predicted there (a full traversal found it), the
// certified walk samples at the prediction and keeps it.
TEST(Refresh, CertifiedLocalKeepsAPredictedSheetThinnerThanAStep)
{
  const glm::ivec3 dims(12, 12, 64);
  std::vector<float> v(size_t(dims.x) * dims.y * dims.z, 0.0f);
  for (int i = 0; i < dims.x * dims.y; ++i)
    v[size_t(31) * dims.x * dims.y + i] = 1.0f;
  const VolumeDesc desc = test::describe(v, dims);
  const VolumeView<float> vol(desc);
  VolumeBricks bricks;
  ASSERT_EQ(bricks.build(desc, 8), Status::Ok);
  bricks.assignSteps(0.3f, 0.3f); // every step 3.33 voxels
  const BrickGrid grid = bricks.grid();
  Ray ray;
  ray.origin = glm::vec3(5.3f, 6.1f, -10.0f);
  ray.dir = glm::vec3(0.0f, 0.0f, 1.0f);
  const Interval span = intersectBox(ray, glm::vec3(0.0f), glm::vec3(dims - 1), 0.0f, kFar);
  const float iso = 0.9f;
  // The sheet's field exceeds 0.9 only on z in (30.9, 31.1).
  TraversalCounters n;
  const TraversalResult full = fullTraversal(vol, ray, span, iso, IntersectionMode::Linear, n, &grid);
  ASSERT_TRUE(full.hit);
  ASSERT_NEAR(full.t, 10.0f + 30.9f, 1e-3f);
  ASSERT_FALSE(sparseTraversal(vol, grid, ray, span, iso, 5, n).hit); // the sheet is stepped over
  const TraversalResult certified = localTraversal(vol, grid, ray, span, full.t, iso, 5, n, true);
  ASSERT_TRUE(certified.hit);
  EXPECT_NEAR(certified.t, full.t, 1e-2f);
}

// The same sheet, with a solid slab behind it, predicted 0.6 voxel behind where it now
// lies (it moved toward the eye): the walk samples at the prediction outside the sheet
// and steps over it to the slab. That hit lies beyond a step from the prediction, so with
// retraverseLostHits the pixel is fully traversed and shows the sheet; without, the slab.
// A surface found again within a step of its prediction is not traversed again.
TEST(Refresh, ALostThinSheetIsFullyTraversedAtOnce)
{
  const glm::ivec3 dims = kSheetDims;
  const std::vector<float> withSheet = sheetAndSlab(true, true), slabOnly = sheetAndSlab(false, true);
  PixelRay pr;
  pr.ray.origin = glm::vec3(5.3f, 6.1f, -10.0f);
  pr.ray.dir = glm::vec3(0.0f, 0.0f, 1.0f);
  pr.span = intersectBox(pr.ray, glm::vec3(0.0f), glm::vec3(dims - 1), 0.0f, kFar);
  const float iso = 0.9f, sheetT = 10.0f + 30.9f, slabT = 10.0f + 49.9f;
  TraversalSettings s;
  s.kappaMin = s.kappaMax = 0.3f; // every step 3.33 voxels
  s.refinementIterations = 5;
  auto search = [&](const std::vector<float>& data, float predicted, bool retraverse, TraversalKind& kind,
                  TraversalCounters& n) {
    const VolumeDesc desc = test::describe(data, dims);
    VolumeBricks bricks;
    EXPECT_EQ(bricks.build(desc, 8), Status::Ok);
    bricks.assignSteps(s.kappaMin, s.kappaMax);
    s.retraverseLostHits = retraverse;
    kind = TraversalKind::Local;
    return predictedHitSearch(VolumeView<float>(desc), bricks.grid(), pr, predicted, iso, s, n, kind);
  };
  TraversalKind kind;
  TraversalCounters n;
  const TraversalResult kept = search(withSheet, sheetT + 0.6f, false, kind, n);
  ASSERT_TRUE(kept.hit);
  EXPECT_NEAR(kept.t, slabT, 1e-2f); // stepped over: the sheet vanishes for this frame
  EXPECT_EQ(kind, TraversalKind::Local);
  const TraversalResult again = search(withSheet, sheetT + 0.6f, true, kind, n);
  ASSERT_TRUE(again.hit);
  EXPECT_NEAR(again.t, sheetT, 1e-3f);
  EXPECT_EQ(kind, TraversalKind::Full);
  // The slab predicted half a voxel off is found within a step: local traversal's hit.
  TraversalCounters nLocal, nFull;
  const TraversalResult moved = search(slabOnly, slabT + 0.5f, true, kind, nLocal);
  ASSERT_TRUE(moved.hit);
  EXPECT_NEAR(moved.t, slabT, 1e-2f);
  EXPECT_EQ(kind, TraversalKind::Local);
  fullTraversal(VolumeView<float>(test::describe(slabOnly, dims)), pr.ray, pr.span, iso, IntersectionMode::Linear,
    nFull, nullptr);
  EXPECT_LT(nLocal.samples + nLocal.cells, nFull.samples + nFull.cells);
}

// searchNeighbourDepths' search: the sheet of ALostThinSheetIsFullyTraversedAtOnce, with
// the slab behind it predicted (the sheet is new to this pixel) and the sheet's depth
// known from a neighbour. The walk steps over the sheet to the slab, and without a
// prediction (a searched miss, tp at the span's end) over it to nothing; the cells within
// a step of the neighbour's depth hold it. Cells past tp are not searched.
TEST(Refresh, CellsAroundANeighboursDepthHoldASheetThinnerThanAStep)
{
  const glm::ivec3 dims = kSheetDims;
  const Ray ray{ glm::vec3(5.3f, 6.1f, -10.0f), glm::vec3(0.0f, 0.0f, 1.0f) };
  const Interval span = intersectBox(ray, glm::vec3(0.0f), glm::vec3(dims - 1), 0.0f, kFar);
  const float iso = 0.9f, sheetT = 10.0f + 30.9f, slabT = 10.0f + 49.9f, step = 1.0f / 0.3f;
  for (const bool slab : { true, false })
  {
    const std::vector<float> data = sheetAndSlab(true, slab);
    const VolumeDesc desc = test::describe(data, dims);
    const VolumeView<float> vol(desc);
    VolumeBricks bricks;
    ASSERT_EQ(bricks.build(desc, 8), Status::Ok);
    bricks.assignSteps(0.3f, 0.3f);
    const float tp = slab ? slabT + kLocalPivotOffset : span.t1;
    // The neighbour's crossing lies a little off this ray's (the sheet is seen at an angle there).
    const Interval cells{ sheetT + 0.7f - step, sheetT + 0.7f + step };
    TraversalCounters n;
    const TraversalResult walked = certifiedLocalTraversal(vol, bricks.grid(), ray, span, tp, iso, 5, n);
    EXPECT_EQ(walked.hit, slab);
    if (slab)
      EXPECT_NEAR(walked.t, slabT, 1e-2f);
    TraversalCounters nCells;
    const TraversalResult found = certifiedLocalTraversalWithCells(
      vol, bricks.grid(), ray, span, tp, iso, 5, nCells, cells, IntersectionMode::Linear);
    ASSERT_TRUE(found.hit) << "slab " << slab;
    EXPECT_NEAR(found.t, sheetT, 1e-3f) << "slab " << slab;
    EXPECT_GT(nCells.cells, 0u);
    EXPECT_LE(nCells.cells, 8u); // the window's cells, up to the sheet: not the ray's
    if (slab)
    {
      // The same window wholly behind tp (a neighbour's depth farther than the prediction).
      TraversalCounters nBehind;
      const Interval behind{ slabT + 2.0f, slabT + 4.0f };
      const TraversalResult kept = certifiedLocalTraversalWithCells(
        vol, bricks.grid(), ray, span, tp, iso, 5, nBehind, behind, IntersectionMode::Linear);
      EXPECT_NEAR(kept.t, walked.t, 0.0f);
      EXPECT_EQ(nBehind.cells, 0u);
    }
  }
}

// The whole frame: a sheet thinner than a step covers half of a slab, and as the view
// turns its edge moves over pixels that saw the slab. Those are predicted at the slab, and
// their walks step over the sheet. Without searchNeighbourDepths each waits for its
// refresh; with it, the sheet's depth at the next pixel is searched cell by cell and the
// sheet spreads with its edge. Both against full traversal of the same frames.
TEST(Refresh, NeighbourDepthsSpreadAThinSheetAsItsEdgeMoves)
{
  const glm::ivec3 dims(48);
  std::vector<float> data(size_t(dims.x) * dims.y * dims.z, 0.0f);
  for (int z = 0; z < dims.z; ++z)
    for (int y = 0; y < dims.y; ++y)
      for (int x = 0; x < dims.x; ++x)
        data[(size_t(z) * dims.y + y) * dims.x + x] = z <= 8 || (z == 29 && x <= 24) ? 1.0f : 0.0f;
  const VolumeDesc vol = test::describe(data, dims);
  const glm::dvec3 centre(23.5);
  const int size = 96, frames = 12;
  int wrong[2] = { 0, 0 };
  for (const bool neighbours : { false, true })
  {
    CpuRenderer cpu(1);
    VolumeBricks bricksFull, bricksPredict;
    View full, predicted;
    FrameStatistics st;
    for (int f = 0; f < frames; ++f)
    {
      FrameRequest r = test::lookAtRequest(vol, test::orbitEye(centre, 120.0, -3.0 * f), centre, size, size, 0.9);
      r.settings.searchNeighbourDepths = neighbours;
      FrameRequest rf = r;
      rf.settings.predictionEnabled = false;
      ASSERT_EQ(cpu.render(rf, bricksFull, full, st), Status::Ok);
      ASSERT_EQ(cpu.render(r, bricksPredict, predicted, st), Status::Ok);
      const float* a = full.prediction.read();
      const float* b = predicted.prediction.read();
      for (size_t i = 0; i < size_t(size) * size; ++i)
        wrong[neighbours] += (a[i] >= 0.0f) != (b[i] >= 0.0f) || std::abs(a[i] - b[i]) > 1.0f;
    }
  }
  EXPECT_GT(wrong[0], 100); // the scene has the stepped-over sheet it is about
  EXPECT_LT(wrong[1], wrong[0] / 4) << wrong[1] << " against " << wrong[0];
}

// An oblique plane's depths step by more than kNeighbourNearerVoxels from pixel to pixel,
// but the line through two opposite neighbours' depths passes the pixel's own: no window
// is searched there. A nearer part at one neighbour, a nearer neighbour with no hit
// opposite it (the surface's edge), and a searched miss next to hits each give the
// window within a step of the nearer depth.
TEST(Refresh, NeighbourWindowsSkipAnObliqueSurfaceButNotWhatLiesInFrontOfIt)
{
  FrameParams p;
  p.width = 9;
  p.height = 7;
  const float step = p.settings.largestStep();
  std::vector<float> plane(size_t(p.width) * p.height);
  for (int y = 0; y < p.height; ++y)
    for (int x = 0; x < p.width; ++x)
      plane[size_t(y) * p.width + x] = 100.0f + 2.5f * float(x) + 0.5f * float(y);
  for (int y = 1; y + 1 < p.height; ++y)
    for (int x = 1; x + 1 < p.width; ++x)
      EXPECT_TRUE(neighbourCells(p, plane.data(), x, y, plane[size_t(y) * p.width + x]).empty()) << x << "," << y;

  const int x = 4, y = 3;
  const size_t i = size_t(y) * p.width + x;
  const float own = plane[i];
  auto expectWindowAround = [&](const std::vector<float>& t, float pixel, float nearer) {
    const Interval w = neighbourCells(p, t.data(), x, y, pixel);
    EXPECT_FLOAT_EQ(w.t0, nearer - step);
    EXPECT_FLOAT_EQ(w.t1, nearer + step);
  };
  std::vector<float> inFront = plane;
  inFront[i + p.width - 1] = 80.0f; // a thin part that the neighbour at (3, 4) found
  expectWindowAround(inFront, own, 80.0f);
  std::vector<float> edge = plane;
  edge[i + 1] = kHitBoxMissSurface; // the row ends at the pixel: (3, 3), 2.5 nearer, counts
  expectWindowAround(edge, own, plane[i - 1]);
  expectWindowAround(plane, kFar, plane[i - p.width - 1]); // a searched miss: the nearest hit
  const std::vector<float> misses(plane.size(), kHitBoxMissSurface);
  EXPECT_TRUE(neighbourCells(p, misses.data(), x, y, kFar).empty());
}

// The star's two paths (fixed index steps away from the edges, checked steps near them)
// read exactly the pixels along a row, column or diagonal within the radius.
TEST(Refresh, StarReadsItsArmsAndNothingElse)
{
  const int w = 23, h = 17;
  std::mt19937 rng(3);
  std::bernoulli_distribution sparse(0.02);
  for (int trial = 0; trial < 40; ++trial)
  {
    std::vector<uint8_t> mask(size_t(w) * h);
    for (auto& m : mask)
      m = sparse(rng);
    for (int r : { 0, 1, 2, 3, 5, 8, 12, 30 })
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
        {
          bool want = false;
          for (int dy = -r; dy <= r; ++dy)
            for (int dx = -r; dx <= r; ++dx)
            {
              const bool arm = (dx != 0 || dy != 0) && (dx == 0 || dy == 0 || std::abs(dx) == std::abs(dy));
              const int qx = x + dx, qy = y + dy;
              if (arm && qx >= 0 && qx < w && qy >= 0 && qy < h && mask[size_t(qy) * w + qx])
                want = true;
            }
          const bool got = anyInStar(w, h, x, y, r, [&](int64_t j) { return mask[size_t(j)] != 0; });
          ASSERT_EQ(got, want) << "pixel " << x << "," << y << " radius " << r << " trial " << trial;
        }
  }
}

TEST(Refresh, ScreenMotionBoundsEveryPointOfTheBox)
{
  const OffCentreScene s;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.0f, 47.0f);
  for (double step : { 0.25, 1.0, 5.0 })
    for (bool parallel : { false, true })
    {
      const FrameRequest a = s.request(10.0, 96, parallel), b = s.request(10.0 + step, 96, parallel);
      const Camera ca = cameraOf(a), cb = cameraOf(b);
      const int bound = screenMotionPixels(ca.indexToClip, cb.indexToClip, glm::vec3(47.0f), 96, 96, 1000);
      ASSERT_GT(bound, 0);
      float most = 0.0f;
      for (int k = 0; k < 20000; ++k)
      {
        const glm::vec4 p(u(rng), u(rng), u(rng), 1.0f);
        const glm::vec4 pa = ca.indexToClip * p, pb = cb.indexToClip * p;
        const glm::vec2 d = 48.0f * (glm::vec2(pa) / pa.w - glm::vec2(pb) / pb.w);
        most = std::max(most, glm::length(d));
      }
      EXPECT_LE(most, float(bound)) << "step " << step << " parallel " << parallel;
      EXPECT_LT(float(bound), 1.25f * most + 3.0f); // a bound, not a give-up
    }
  // A camera that jumped far gives no bound under the cap.
  const Camera a = cameraOf(s.request(0.0)), b = cameraOf(s.request(90.0));
  EXPECT_EQ(screenMotionPixels(a.indexToClip, b.indexToClip, glm::vec3(47.0f), 96, 96, 32), -1);
}

TEST(Refresh, KeptMissesLoseNoSurfaceThatMovesAcrossTheScreen)
{
  const OffCentreScene s;
  CpuRenderer cpu(1);
  VolumeBricks bricks;
  View kept, searched;
  int keptTotal = 0;
  for (int f = 0; f <= 20; ++f)
  {
    // The camera pans: the sphere crosses about 3 pixels a frame.
    const glm::dvec3 pan(2.0 * f - 20.0, 0.0, 0.0);
    FrameRequest r = test::lookAtRequest(s.vol, s.centre + pan + glm::dvec3(0, 10, 120), s.centre + pan, 96, 96, 10.0);
    r.settings.keepMisses = true;
    FrameStatistics st, st2;
    ASSERT_EQ(cpu.render(r, bricks, kept, st), Status::Ok);
    r.settings.keepMisses = false;
    ASSERT_EQ(cpu.render(r, bricks, searched, st2), Status::Ok);
    keptTotal += int(st.pixels[int(TraversalKind::KeptMiss)]);
    EXPECT_EQ(st2.pixels[int(TraversalKind::KeptMiss)], 0u);
    // Same hit mask: every miss that was kept would have been a miss when searched.
    int differ = 0;
    for (size_t i = 0; i < kept.rgba.size() / 4; ++i)
      differ += (kept.rgba[4 * i + 3] == 255) != (searched.rgba[4 * i + 3] == 255);
    EXPECT_EQ(differ, 0) << "frame " << f;
    if (f > 0)
      EXPECT_GT(st.motionRadius, 0) << "frame " << f;
  }
  EXPECT_GT(keptTotal, 20 * 1000);
}

TEST(Refresh, NoPixelOutsideTheScreenRectangleSeesTheBox)
{
  const OffCentreScene s;
  const glm::dvec3 c(23.5);
  // Outside, near, grazing and inside the volume, perspective and parallel.
  const glm::dvec3 eyes[] = { c + glm::dvec3(0, 0, 120), c + glm::dvec3(70, 10, 40), c + glm::dvec3(0, 0, 30),
    c + glm::dvec3(23.4, 23.4, 60), c + glm::dvec3(1, 2, 3) };
  for (const glm::dvec3& eye : eyes)
    for (bool parallel : { false, true })
    {
      FrameRequest r = test::lookAtRequest(s.vol, eye, c, 80, 60, 10.0, parallel);
      FrameParams p;
      p.width = r.width;
      p.height = r.height;
      p.camera = cameraOf(r);
      // The box's own margin, and the brick fronts' (which leaves out every pixel whose
      // centre lies more than a twentieth of a pixel outside the corners' rectangle).
      for (const float margin : { 2.0f, kFrontMarginPixels })
      {
        glm::ivec2 lo, hi;
        screenBoxOf(p.camera.indexToClip, glm::vec3(0.0f), glm::vec3(47.0f), r.width, r.height, lo, hi, margin);
        int inside = 0;
        for (int y = 0; y < r.height; ++y)
          for (int x = 0; x < r.width; ++x)
          {
            const bool seesBox = !makePixelRay(p, s.dims, x, y).span.empty();
            const bool inRect = x >= lo.x && x <= hi.x && y >= lo.y && y <= hi.y;
            inside += inRect;
            EXPECT_FALSE(seesBox && !inRect)
              << "pixel " << x << "," << y << " parallel " << parallel << " margin " << margin;
          }
        EXPECT_GT(inside, 0);
      }
    }
}

// Klein et al.'s reprojection as the predictor: after a turn, the last frame's hits
// moved to where they now project start nearer the new hits than each pixel's own last
// value does, and the frame is the same surface.
TEST(Refresh, ReprojectionPredictsTheTurnedViewBetterThanThePixelsOwnValue)
{
  const OffCentreScene s;
  for (bool parallel : { false, true })
  {
    CpuRenderer cpu(2);
    VolumeBricks bricks;
    View view, reference;
    FrameStatistics st;
    FrameRequest r0 = s.request(0.0, 96, parallel);
    r0.settings.predictor = Predictor::Reprojection;
    ASSERT_EQ(cpu.render(r0, bricks, view, st), Status::Ok);
    const std::vector<float> own(view.prediction.read(), view.prediction.read() + 96 * 96);
    FrameRequest r1 = s.request(6.0, 96, parallel);
    r1.settings = r0.settings;
    ASSERT_EQ(cpu.render(r1, bricks, view, st), Status::Ok);
    ASSERT_EQ(st.kind, FrameKind::Predicted);
    ASSERT_EQ(view.reprojected.size(), own.size());
    FrameRequest full = r1;
    full.settings.predictionEnabled = false;
    ASSERT_EQ(cpu.render(full, bricks, reference, st), Status::Ok);
    const float* truth = reference.prediction.read();
    std::vector<double> errOwn, errReprojected;
    int hitStates = 0, ownHitStates = 0, truthHits = 0;
    for (size_t i = 0; i < own.size(); ++i)
    {
      truthHits += truth[i] >= 0.0f;
      hitStates += truth[i] >= 0.0f && view.reprojected[i] >= 0.0f;
      ownHitStates += truth[i] >= 0.0f && own[i] >= 0.0f;
      if (truth[i] >= 0.0f && own[i] >= 0.0f && view.reprojected[i] >= 0.0f)
      {
        errOwn.push_back(std::abs(own[i] - truth[i]));
        errReprojected.push_back(std::abs(view.reprojected[i] - truth[i]));
      }
    }
    ASSERT_GT(errOwn.size(), 500u);
    auto median = [](std::vector<double> v) {
      std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
      return v[v.size() / 2];
    };
    const double mOwn = median(errOwn), mRep = median(errReprojected);
    std::printf("parallel %d: median |t - truth| own %.3f, reprojected %.3f voxels; hit states on true hits %d / %d "
                "(own %d)\n", int(parallel), mOwn, mRep, hitStates, truthHits, ownHitStates);
    EXPECT_LT(mRep, 0.5 * mOwn);
    EXPECT_LT(mRep, 0.5); // within half a voxel of the turned view's hits
    EXPECT_GE(hitStates, ownHitStates);
    // The predicted frame itself draws the same surface as full traversal.
    int differ = 0;
    for (size_t i = 0; i < own.size(); ++i)
      differ += (view.rgba[4 * i + 3] == 255) != (reference.rgba[4 * i + 3] == 255);
    EXPECT_LT(differ, 20) << "parallel " << parallel;
  }
}

// Predictor::Adaptive reprojects exactly the frames whose box moved by more than
// kAdaptiveReprojectionSteps steps in depth (depthMotionVoxels), and each of its frames is
// to the bit the one that predictor would have drawn from the same buffer: small turns
// keep each pixel's own value, large ones are reprojected, for both projections.
TEST(Refresh, AdaptivePredictorReprojectsTheFramesWhoseBoxMovedFarInDepth)
{
  const OffCentreScene s;
  for (bool parallel : { false, true })
  {
    CpuRenderer cpu(1);
    VolumeBricks bricks;
    View view;
    FrameStatistics st;
    int reprojected = 0, own = 0;
    double degrees = 0.0;
    for (double turn : { 0.0, 0.5, 0.5, 6.0, 6.0, 0.25, 8.0, 0.5 })
    {
      degrees += turn;
      FrameRequest r = s.request(degrees, 96, parallel);
      r.settings.kappaMin = r.settings.kappaMax = 1.0f; // steps of a voxel: the threshold is 1.5 voxels
      r.settings.predictor = Predictor::Adaptive;
      View probe = view;
      FrameParams p;
      ASSERT_EQ(prepareFrame(r, bricks, probe, p, st), Status::Ok);
      const bool expect =
        !p.fullFrame && p.hasPreviousCamera && depthMotionVoxels(p, s.dims) > kAdaptiveReprojectionSteps * 1.0f;
      View asOwn = view, asReprojected = view;
      FrameRequest ro = r, rr = r;
      ro.settings.predictor = Predictor::SamePixel;
      rr.settings.predictor = Predictor::Reprojection;
      ASSERT_EQ(cpu.render(ro, bricks, asOwn, st), Status::Ok);
      ASSERT_EQ(cpu.render(rr, bricks, asReprojected, st), Status::Ok);
      ASSERT_EQ(cpu.render(r, bricks, view, st), Status::Ok);
      EXPECT_EQ(st.reprojected, expect) << degrees;
      const View& want = expect ? asReprojected : asOwn;
      EXPECT_EQ(view.rgba, want.rgba) << degrees;
      EXPECT_EQ(view.depth, want.depth) << degrees;
      EXPECT_EQ(view.traversal, want.traversal) << degrees;
      reprojected += expect;
      own += !expect && st.kind == FrameKind::Predicted;
    }
    // The turns above hold both kinds of frame (half a degree moves this box's points by
    // 0.2-0.3 voxel in depth, six degrees by 2.6-3.3).
    EXPECT_GE(reprojected, 2) << "parallel " << parallel;
    EXPECT_GE(own, 3) << "parallel " << parallel;
  }
}
