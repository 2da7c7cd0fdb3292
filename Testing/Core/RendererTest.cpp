// The CPU backend end to end: window depth, opaque geometry, projections, determinism,
// prediction accuracy on a smooth surface, statistics and bad input.
#include "TestFields.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>

using namespace pbvr;

namespace
{

struct SphereScene
{
  glm::ivec3 dims{ 64 };
  glm::dvec3 centre{ 31.5 };
  double radius = 20.0;
  std::vector<float> data = test::sampleGrid<float>(dims, test::SphereField{ centre });
  VolumeDesc vol = test::describe(data, dims);

  FrameRequest request(double degrees, int size = 96, bool parallel = false) const
  {
    return test::lookAtRequest(vol, test::orbitEye(centre, 150.0, degrees), centre, size, size, radius, parallel);
  }
};

struct Frame
{
  std::vector<uint8_t> rgba;
  std::vector<float> depth, prediction;
  FrameStatistics stats;
};

// Renders an orbit of `frames` frames of `step` degrees and returns each frame.
std::vector<Frame> orbit(const SphereScene& s, int threads, int frames, double step)
{
  CpuRenderer cpu(threads);
  VolumeBricks bricks;
  View view;
  std::vector<Frame> out;
  for (int f = 0; f < frames; ++f)
  {
    Frame fr;
    EXPECT_EQ(cpu.render(s.request(f * step), bricks, view, fr.stats), Status::Ok);
    fr.rgba = view.rgba;
    fr.depth = view.depth;
    fr.prediction.assign(view.prediction.read(), view.prediction.read() + view.depth.size());
    out.push_back(std::move(fr));
  }
  return out;
}

} // namespace

TEST(Renderer, HitsAndWindowDepthMatchTheAnalyticSphere)
{
  for (bool parallel : { false, true })
  {
    const SphereScene s;
    const FrameRequest r = s.request(30.0, 64, parallel);
    CpuRenderer cpu;
    VolumeBricks bricks;
    View view;
    FrameStatistics st;
    ASSERT_EQ(cpu.render(r, bricks, view, st), Status::Ok);
    FrameParams p;
    p.width = p.height = 64;
    p.camera = cameraOf(r);
    int compared = 0, disagree = 0;
    double maxErr = 0.0, maxErrAll = 0.0, maxWindow = 0.0;
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 64; ++x)
      {
        const int i = y * 64 + x;
        const Ray ray = makePixelRay(p, s.dims, x, y).ray;
        const double tTrue = test::raySphere(ray, s.centre, s.radius);
        const bool hit = view.rgba[4 * i + 3] == 255;
        if ((tTrue >= 0.0) != hit)
        {
          ++disagree; // only a silhouette pixel may differ, by the interpolant's error
          continue;
        }
        if (!hit)
          continue;
        ++compared;
        // Depth along the ray, in voxels, against the closed form. Grazing rays
        // (|cos| < 0.5 against the normal) amplify the interpolant's error by 1/cos.
        const double t = view.prediction.read()[i];
        const glm::dvec3 hitPoint = glm::dvec3(ray.origin) + tTrue * glm::dvec3(ray.dir);
        const double cosine = std::abs(glm::dot(glm::normalize(hitPoint - s.centre), glm::dvec3(ray.dir)));
        maxErrAll = std::max(maxErrAll, std::abs(t - tTrue));
        if (cosine > 0.5)
          maxErr = std::max(maxErr, std::abs(t - tTrue));
        // The window depth is the projection of the hit point (not a linear map of t).
        const glm::dvec4 clip = r.worldToClip * glm::dvec4(glm::dvec3(ray.origin) + t * glm::dvec3(ray.dir), 1.0);
        maxWindow = std::max(maxWindow, std::abs(0.5 * clip.z / clip.w + 0.5 - double(view.depth[i])));
      }
    std::printf("%s: %d hit pixels, %d silhouette disagreements, depth error max %.4f voxel (%.4f with grazing), "
                "window depth vs projected hit %.2e\n",
      parallel ? "parallel" : "perspective", compared, disagree, maxErr, maxErrAll, maxWindow);
    EXPECT_GT(compared, 500);
    EXPECT_LE(disagree, 8);
    EXPECT_LT(maxErr, 0.05);
    EXPECT_LT(maxWindow, 1e-6);
  }
}

TEST(Renderer, OpaqueGeometryInFrontStopsTheRays)
{
  const SphereScene s;
  FrameRequest r = s.request(0.0, 64);
  // An opaque wall in front of the sphere over the left half of the image.
  std::vector<float> wall(64 * 64, 1.0f);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 32; ++x)
      wall[y * 64 + x] = 0.5f; // window depth 0.5 is close to the near plane in front of the sphere
  r.opaqueDepth = wall.data();
  CpuRenderer cpu;
  VolumeBricks bricks;
  View view;
  FrameStatistics st;
  ASSERT_EQ(cpu.render(r, bricks, view, st), Status::Ok);
  int leftHits = 0, rightHits = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x)
      (x < 32 ? leftHits : rightHits) += view.rgba[4 * (y * 64 + x) + 3] == 255;
  EXPECT_EQ(leftHits, 0);
  EXPECT_GT(rightHits, 300);
}

TEST(Renderer, OutputIsBitwiseIdenticalBetweenRunsAndThreadCounts)
{
  const SphereScene s;
  const auto a = orbit(s, 1, 6, 1.0), b = orbit(s, 2, 6, 1.0), c = orbit(s, 2, 6, 1.0);
  for (size_t f = 0; f < a.size(); ++f)
    for (const auto* other : { &b[f], &c[f] })
    {
      EXPECT_EQ(a[f].rgba, other->rgba) << "frame " << f;
      EXPECT_EQ(0, std::memcmp(a[f].depth.data(), other->depth.data(), a[f].depth.size() * sizeof(float)));
      EXPECT_EQ(0, std::memcmp(a[f].prediction.data(), other->prediction.data(),
                     a[f].prediction.size() * sizeof(float)));
      EXPECT_EQ(a[f].stats.samples, other->stats.samples);
      EXPECT_EQ(a[f].stats.hits, other->stats.hits);
      EXPECT_EQ(a[f].stats.bricksSkipped, other->stats.bricksSkipped);
    }
}

TEST(Renderer, PredictedFramesMatchFullTraversalOnASmoothSurface)
{
  // The paper's 1 degree per frame: compare each predicted frame with a full traversal of
  // the same camera. Thresholds: mismatch < 0.5 % of pixels, depth error within the
  // refinement tolerance (a step of at most 1/kappaMin voxels halved once per bisection).
  const SphereScene s;
  CpuRenderer cpu;
  VolumeBricks bricks;
  View predicted, reference;
  FrameStatistics st, stRef;
  double worstMismatch = 0.0, worstDepth = 0.0;
  int predictedFrames = 0;
  for (int f = 0; f < 10; ++f)
  {
    const FrameRequest r = s.request(1.0 * f);
    ASSERT_EQ(cpu.render(r, bricks, predicted, st), Status::Ok);
    FrameRequest full = r;
    full.still = true;
    ASSERT_EQ(cpu.render(full, bricks, reference, stRef), Status::Ok);
    ASSERT_NE(stRef.kind, FrameKind::Predicted);
    if (st.kind != FrameKind::Predicted)
      continue;
    ++predictedFrames;
    int mismatch = 0;
    const int n = r.width * r.height;
    for (int i = 0; i < n; ++i)
    {
      const bool hp = predicted.rgba[4 * i + 3] == 255, hr = reference.rgba[4 * i + 3] == 255;
      mismatch += hp != hr;
      if (hp && hr)
      {
        const double d = std::abs(predicted.prediction.read()[i] - reference.prediction.read()[i]);
        worstDepth = std::max(worstDepth, d);
      }
    }
    worstMismatch = std::max(worstMismatch, 100.0 * mismatch / n);
    EXPECT_GT(st.pixels[int(TraversalKind::Local)], 0u);
    EXPECT_GT(st.pixels[int(TraversalKind::Sparse)], 0u);
  }
  std::printf("predicted frames %d: worst mismatch %.3f %%, worst depth difference %.4f voxel\n", predictedFrames,
    worstMismatch, worstDepth);
  EXPECT_EQ(predictedFrames, 9);
  EXPECT_LT(worstMismatch, 0.5);
  EXPECT_LT(worstDepth, test::refinedBracket(TraversalSettings{}));
}

// quietTilesOf, the CPU's short cut for kept misses: a tile is quiet only where no hit lies
// within the radius of any of its pixels (against a brute-force search of random sparse
// hits), and it is quiet wherever no hit lies within the radius plus a tile (it works in
// whole tiles), so the short cut is taken away from the surface.
TEST(Renderer, QuietTilesHoldNoHitWithinTheRadius)
{
  std::mt19937 rng(3);
  int quietTiles = 0, busyTiles = 0;
  for (int trial = 0; trial < 60; ++trial)
  {
    const int w = 17 + int(rng() % 60), h = 9 + int(rng() % 50), radius = 1 + int(rng() % 12);
    std::vector<float> t(size_t(w) * h, kHitBoxMissSurface);
    for (int k = int(rng() % 6); k > 0; --k)
      t[rng() % t.size()] = 10.0f; // a few hits
    if (trial % 5 == 0)
      t[rng() % t.size()] = kMissBox;
    const int tx = quietTilesAcross(w), ty = quietTilesAcross(h);
    std::vector<uint8_t> hit(size_t(tx) * ty), quiet(size_t(tx) * ty);
    quietTilesOf(t.data(), w, h, radius, hit.data(), quiet.data());
    // Brute force: a hit within `reach` (either axis) of some pixel of tile (i, j).
    auto hitWithin = [&](int i, int j, int reach) {
      bool near = false;
      for (int y = std::max(0, j * kQuietTile - reach); y < std::min(h, (j + 1) * kQuietTile + reach); ++y)
        for (int x = std::max(0, i * kQuietTile - reach); x < std::min(w, (i + 1) * kQuietTile + reach); ++x)
          near |= t[size_t(y) * w + x] >= 0.0f;
      return near;
    };
    for (int j = 0; j < ty; ++j)
      for (int i = 0; i < tx; ++i)
      {
        const bool q = quiet[size_t(j) * tx + i];
        ASSERT_FALSE(q && hitWithin(i, j, radius)) << "trial " << trial << " tile " << i << ", " << j;
        ASSERT_TRUE(q || hitWithin(i, j, radius + kQuietTile)) << "trial " << trial << " tile " << i << ", " << j;
        quietTiles += q;
        busyTiles += !q;
      }
  }
  EXPECT_GT(quietTiles, 100);
  EXPECT_GT(busyTiles, 100);
}

// The short cut changes no frame: every predicted frame of an orbit, as CpuRenderer draws
// it (with quiet tiles), is to the bit the frame renderPixel draws from the same buffer
// and parameters without them (every kept miss read its star); and most kept misses lay
// in a quiet tile.
TEST(Renderer, QuietTilesKeepTheSameMissesAsTheStar)
{
  const SphereScene s;
  CpuRenderer cpu(1);
  // renderPixel below is this file's code, the baseline's (CpuCode): to the bit, only
  // against the same code, and with the rays starting where prepareFrame's do.
  ASSERT_TRUE(cpu.setCode(CpuCode::Baseline));
  cpu.brickFronts = false;
  VolumeBricks bricks;
  View view;
  FrameStatistics st;
  uint64_t kept = 0, keptQuiet = 0;
  for (int f = 0; f < 8; ++f)
  {
    const FrameRequest r = s.request(1.0 * f, 128);
    View probe = view;
    FrameParams p;
    ASSERT_EQ(prepareFrame(r, bricks, probe, p, st), Status::Ok);
    ASSERT_EQ(cpu.render(r, bricks, view, st), Status::Ok);
    if (st.kind != FrameKind::Predicted)
      continue;
    ASSERT_GT(p.motionRadius, 0);
    const size_t n = size_t(r.width) * r.height;
    std::vector<float> out(n);
    std::vector<uint8_t> rgba(4 * n), kind(n);
    std::vector<float> depth(n);
    const FrameBuffers fb{ probe.prediction.read(), out.data(), rgba.data(), depth.data(), kind.data() };
    ASSERT_EQ(p.quietTiles, nullptr);
    const VolumeView<float> vol(s.vol);
    for (int y = 0; y < r.height; ++y)
      for (int x = 0; x < r.width; ++x)
        renderPixel(vol, bricks.grid(), p, fb, x, y);
    EXPECT_EQ(rgba, view.rgba) << "frame " << f;
    EXPECT_EQ(depth, view.depth) << "frame " << f;
    EXPECT_EQ(kind, view.traversal) << "frame " << f;
    const int tx = quietTilesAcross(r.width);
    std::vector<uint8_t> hit(view.quietTiles.size() / 2), quiet(view.quietTiles.size() / 2);
    quietTilesOf(probe.prediction.read(), r.width, r.height, p.motionRadius, hit.data(), quiet.data());
    for (size_t i = 0; i < n; ++i)
      if (kind[i] == uint8_t(TraversalKind::KeptMiss))
      {
        ++kept;
        keptQuiet += quiet[(i / r.width) / kQuietTile * tx + (i % r.width) / kQuietTile];
      }
  }
  std::printf("[ figures  ] kept misses %llu, %llu of them in quiet tiles\n", (unsigned long long)kept,
    (unsigned long long)keptQuiet);
  EXPECT_GT(kept, 1000u);
  EXPECT_GT(keptQuiet, kept / 2);
}

// brickFrontsOf, where the rays start and end: no ray meets a block (kFrontBlock^3 cells)
// that may hold the isovalue before its pixel's front, nor leaves a brick that holds one
// after its pixel's back. The first such block of each pixel's ray, found by walking the
// block grid from the box, is entered at a t no less than the front; the bricks that hold
// the last are left at a t no greater than the back. Cameras outside the volume
// (perspective and parallel, along an axis too), inside it in empty space, inside a block
// that may hold the isovalue, and inside a ball of such blocks (a plateau at the
// isovalue) where the eye's block is none of the shell's (FrontBlocks::shell): every front
// there must be 0. Bricks of 8 cells (the default, 2 blocks) and of 6 (where a block may
// lie in two).
TEST(Renderer, BrickFrontsAndBacksHoldEveryRaysBricksThatMayHoldTheIsovalue)
{
  const SphereScene s;
  const glm::dvec3 c = s.centre;
  struct Case
  {
    const char* name;
    glm::dvec3 eye, target;
    bool parallel, outside;
    bool plateau = false; // the field clamped to at least 10 about the centre, isovalue 10
  };
  const glm::dvec3 off(0.5, -0.5, 0.0);
  const Case cases[] = {
    { "perspective", test::orbitEye(c, 150.0, 30.0), c + off, false, true },
    { "parallel", test::orbitEye(c, 150.0, 75.0), c + off, true, true },
    { "along z", c + glm::dvec3(0.0, 0.0, 120.0), c + off, false, true },
    // So far that a block is about a pixel across: some lie between pixel centres.
    { "far", test::orbitEye(c, 900.0, 40.0), c + off, false, true },
    // Looking across the sphere, so that the far plane lies beyond it.
    { "inside, in empty space", c + glm::dvec3(3.0, 2.0, 1.0), c + glm::dvec3(-30.0, 1.0, 2.0), false, false },
    { "inside, in a brick on the surface", c + glm::dvec3(20.0, 0.5, 0.5), c + glm::dvec3(-20.0, 3.0, 1.0), false,
      false },
    { "inside a ball of blocks at the isovalue", c + glm::dvec3(0.3, 0.2, 0.1), c + glm::dvec3(-20.0, 3.0, 1.0), false,
      false, true },
  };
  std::vector<float> plateau = s.data;
  for (float& v : plateau)
    v = std::max(v, 10.0f);
  const VolumeDesc plateauVol = test::describe(plateau, s.dims);
  // Each copy of the CPU code (CpuCode) computes them for the renderers that use it.
  for (const CpuCode code : { CpuCode::Baseline, CpuCode::X86_64_V3 })
  {
    if (!cpuCodeRuns(code))
      continue;
    SCOPED_TRACE(toString(code));
    for (const Case& k : cases)
      for (const int brick : { 8, 6 })
    {
      SCOPED_TRACE("bricks of " + std::to_string(brick));
      FrameRequest r = test::lookAtRequest(k.plateau ? plateauVol : s.vol, k.eye, k.target, 96, 96,
        k.plateau ? 10.0 : s.radius, k.parallel);
      r.settings.brickSize = brick;
      VolumeBricks bricks;
      View view;
      FrameParams p;
      FrameStatistics st;
      ASSERT_EQ(prepareFrame(r, bricks, view, p, st), Status::Ok);
      bricks.updateFrontShell(float(r.isovalue));
      const FrontBlocks blocks = bricks.frontBlocks();
      std::vector<FrontRect> rects;
      std::vector<uint32_t> bands;
      const int tiles = backTilesAcross(r.width);
      std::vector<float> front(size_t(r.width) * r.height, -1.0f), back(size_t(tiles) * backTilesAcross(r.height), -2.0f);
      ASSERT_TRUE(brickFrontsOf(p, blocks, rects, bands, front.data(), back.data(), code)) << k.name;
      int rays = 0, raysMeeting = 0, skipping = 0, ending = 0;
      for (int y = 0; y < r.height; ++y)
        for (int x = 0; x < r.width; ++x)
        {
          const float f = front[size_t(y) * r.width + x], e = back[size_t(y / kBackTile) * tiles + x / kBackTile];
          ASSERT_GE(f, 0.0f) << k.name; // every pixel written
          ASSERT_GE(e, -1.0f) << k.name;
          if (k.plateau)
            ASSERT_EQ(f, 0.0f) << k.name;
          const PixelRay pr = makePixelRay(p, s.vol.dims, x, y);
          if (pr.span.empty())
            continue;
          ++rays;
          Ray inBricks;
          inBricks.origin = pr.ray.at(pr.span.t0) / float(kFrontBlock);
          inBricks.dir = pr.ray.dir / float(kFrontBlock);
          CellWalk walk;
          walk.begin(inBricks, Interval{ 0.0f, pr.span.t1 - pr.span.t0 }, blocks.count);
          glm::ivec3 b, last(-1);
          float u0, u1;
          bool first = true;
          while (walk.next(b, u0, u1))
          {
            const BrickRange& range = blocks.ranges[blocks.indexOf(b)];
            if (!containsIso(range.min, range.max, float(r.isovalue)))
              continue;
            if (first)
            {
              ++raysMeeting;
              ASSERT_LE(f, pr.span.t0 + u0) << k.name << ", pixel " << x << ", " << y;
              skipping += f > pr.span.t0 + 1.0f;
              first = false;
            }
            last = b;
          }
          if (first)
            continue;
          // The bricks that hold the last block the ray meets, as backOf takes them.
          const glm::ivec3 lo = last * kFrontBlock, hi = glm::min(lo + kFrontBlock, blocks.cells);
          const glm::vec3 bl(lo / brick * brick), bh(glm::min((hi + brick - 1) / brick * brick, blocks.cells));
          const Interval inBrick = intersectBox(pr.ray, bl, bh, pr.span.t0, pr.span.t1);
          ASSERT_FALSE(inBrick.empty()) << k.name << ", pixel " << x << ", " << y;
          ASSERT_GE(e, inBrick.t1) << k.name << ", pixel " << x << ", " << y;
          ending += e < pr.span.t1 - 1.0f;
        }
      std::printf("[ figures  ] %s, %s, bricks of %d: %d rays in the box, %d meet a block that may hold the surface, "
                  "%d start a voxel or more later, %d end a voxel or more sooner\n",
        toString(code), k.name, brick, rays, raysMeeting, skipping, ending);
      EXPECT_GT(raysMeeting, rays / 4) << k.name;
      // Outside, the fronts skip the empty space around the sphere for most rays that meet it,
      // and the backs the space behind it.
      if (k.outside)
      {
        EXPECT_GT(skipping, raysMeeting / 2) << k.name;
        EXPECT_GT(ending, raysMeeting / 2) << k.name;
      }
    }
  }
}

// The fronts only shorten empty space: full frames are the same to the bit with them and
// without, from fewer cells, and predicted frames hit the same pixels at t within a
// hundredth of a voxel. (The walks' steps are laid from where they start, so their
// brackets differ, and with them the final linear solve's error: 0.0035 voxel at most
// here, where 3 bisections leave brackets of up to 0.42 voxel.)
TEST(Renderer, BrickFrontsChangeNoFullFrameAndPredictedOnesWithinAHundredthOfAVoxel)
{
  const SphereScene s;
  for (const bool predict : { false, true })
  {
    CpuRenderer with(2), without(2);
    without.brickFronts = false;
    VolumeBricks b1, b2;
    View v1, v2;
    FrameStatistics st1, st2;
    uint64_t samplesWith = 0, samplesWithout = 0, skippedWith = 0, skippedWithout = 0, cellsWith = 0, cellsWithout = 0;
    float largest = 0.0f;
    for (int f = 0; f < 6; ++f)
    {
      FrameRequest r = s.request(3.0 * f, 128, f % 2 == 1);
      r.settings.predictionEnabled = predict;
      ASSERT_EQ(with.render(r, b1, v1, st1), Status::Ok);
      ASSERT_EQ(without.render(r, b2, v2, st2), Status::Ok);
      samplesWith += st1.samples;
      samplesWithout += st2.samples;
      skippedWith += st1.bricksSkipped;
      skippedWithout += st2.bricksSkipped;
      const float *t1 = v1.prediction.read(), *t2 = v2.prediction.read();
      if (!predict)
      {
        EXPECT_EQ(v1.rgba, v2.rgba) << "frame " << f;
        EXPECT_EQ(0, std::memcmp(v1.depth.data(), v2.depth.data(), v1.depth.size() * sizeof(float))) << f;
        // The cells of blocks that cannot hold the isovalue, in front of the first that
        // may, are no longer read: the same hits from fewer cells.
        EXPECT_LE(st1.cells, st2.cells) << "frame " << f;
        cellsWith += st1.cells;
        cellsWithout += st2.cells;
      }
      for (size_t i = 0; i < v1.depth.size(); ++i)
      {
        ASSERT_EQ(t1[i] >= 0.0f, t2[i] >= 0.0f) << "frame " << f << ", pixel " << i;
        if (t1[i] >= 0.0f)
        {
          ASSERT_NEAR(t1[i], t2[i], 1e-2f) << "frame " << f << ", pixel " << i;
          largest = std::max(largest, std::fabs(t1[i] - t2[i]));
        }
      }
    }
    std::printf("[ figures  ] %s: bricks passed without a sample %llu with the fronts, %llu without; t differs by "
                "%.2g voxel at most\n",
      predict ? "predicted" : "full", (unsigned long long)skippedWith, (unsigned long long)skippedWithout, largest);
    EXPECT_LT(skippedWith, skippedWithout * 3 / 4);
    if (!predict)
    {
      std::printf("[ figures  ] full: cells read %llu with the fronts, %llu without\n",
        (unsigned long long)cellsWith, (unsigned long long)cellsWithout);
      EXPECT_EQ(samplesWith, samplesWithout);
      EXPECT_LT(cellsWith, cellsWithout);
    }
  }
}

// The backs only shorten empty space behind the surface: every frame is the same to the
// bit with them and without, from fewer samples and cells. A rippled torus (several
// crossings a ray, thin parts, rays through its hole) and a sphere; perspective and
// parallel; bricks of 8 and 6 cells; full, sparse-only, predicted (reprojected after a
// 25-degree jump), uncertified local traversal and the paper's periodic refresh; opaque
// geometry over half the screen, and an isovalue previewed and then rendered in full. The
// uncertified traversal predicts from the same pixel, so that after the jump many
// predictions lie far from the surface, some behind their ray's back: its backward walk
// then starts at the back instead, whose steps could round differently in principle
// (Renderer.h, brickBacks), and in these frames do not.
TEST(Renderer, BrickBacksChangeNoFrame)
{
  const glm::ivec3 dims(48, 44, 40);
  const test::RippledTorusField rippled;
  const glm::dvec3 centre = rippled.centre;
  const std::vector<float> torus = test::sampleGrid<float>(dims, rippled);
  const std::vector<float> sphere = test::sampleGrid<float>(dims, test::SphereField{ centre });
  std::vector<float> wall(80 * 72, 1.0f);
  for (int i = 0; i < 80 * 36; ++i)
    wall[i] = 0.97f;
  struct Mode
  {
    const char* name;
    bool predict, sparseOnly, certify;
    RefreshMode refresh;
  };
  const Mode modes[] = { { "full", false, false, true, RefreshMode::Rolling },
    { "sparse-only", true, true, true, RefreshMode::Rolling }, { "predicted", true, false, true, RefreshMode::Rolling },
    { "uncertified", true, false, false, RefreshMode::Rolling },
    { "periodic", true, false, true, RefreshMode::Periodic } };
  uint64_t samplesWith = 0, samplesWithout = 0, cellsWith = 0, cellsWithout = 0;
  for (const bool onTorus : { true, false })
    for (const bool parallel : { false, true })
      for (const int brick : { 8, 6 })
        for (const Mode& m : modes)
        {
          SCOPED_TRACE(std::string(onTorus ? "torus, " : "sphere, ") + (parallel ? "parallel, " : "perspective, ") +
            "bricks of " + std::to_string(brick) + ", " + m.name);
          const VolumeDesc vol = test::describe(onTorus ? torus : sphere, dims);
          CpuRenderer with(2), without(2);
          without.brickBacks = false;
          VolumeBricks b1, b2;
          View v1, v2;
          const double degrees[] = { 0, 1, 2, 3, 28, 29, 30, 31, 32, 33 };
          for (int f = 0; f < 10; ++f)
          {
            SCOPED_TRACE("frame " + std::to_string(f));
            const double iso = f >= 6 ? (onTorus ? 4.5 : 16.0) : (onTorus ? 3.0 : 15.0);
            FrameRequest r = test::lookAtRequest(vol, test::orbitEye(centre, 80.0, degrees[f]), centre, 80, 72, iso,
              parallel);
            r.settings.brickSize = brick;
            r.settings.predictionEnabled = m.predict;
            r.settings.sparseOnly = m.sparseOnly;
            r.settings.certifyLocal = m.certify;
            r.settings.refreshMode = m.refresh;
            r.settings.fullRefreshInterval = 4;
            if (!m.certify)
              r.settings.predictor = Predictor::SamePixel;
            r.interactive = f == 6; // the isovalue's preview, then full frames
            r.opaqueDepth = f == 2 || f == 3 ? wall.data() : nullptr;
            FrameStatistics st1, st2;
            ASSERT_EQ(with.render(r, b1, v1, st1), Status::Ok);
            ASSERT_EQ(without.render(r, b2, v2, st2), Status::Ok);
            ASSERT_EQ(v1.rgba, v2.rgba);
            ASSERT_EQ(0, std::memcmp(v1.depth.data(), v2.depth.data(), v1.depth.size() * sizeof(float)));
            ASSERT_EQ(0, std::memcmp(v1.prediction.read(), v2.prediction.read(), v1.depth.size() * sizeof(float)));
            ASSERT_EQ(v1.traversal, v2.traversal);
            ASSERT_EQ(st1.hits, st2.hits);
            ASSERT_LE(st1.samples, st2.samples);
            ASSERT_LE(st1.cells, st2.cells);
            samplesWith += st1.samples;
            samplesWithout += st2.samples;
            cellsWith += st1.cells;
            cellsWithout += st2.cells;
          }
        }
  std::printf("[ figures  ] samples %llu with the backs, %llu without; cells %llu with, %llu without\n",
    (unsigned long long)samplesWith, (unsigned long long)samplesWithout, (unsigned long long)cellsWith,
    (unsigned long long)cellsWithout);
  EXPECT_LT(samplesWith, samplesWithout);
  // Drawn per brick (FrontShellBrick) they save 4.0 % of the cells here (per block, 4.8 %).
  EXPECT_LT(cellsWith, cellsWithout * 97 / 100);
}

// Bricks that cannot hold the isovalue are never sampled, even at a ray's last point: with
// an isovalue above the field's range no block may hold it, and full, sparse-only and
// predicted frames take no sample and read no cell, with the brick fronts as without them.
// (With them every ray's front lies past its span. Started there, a walk sampled its one
// point: a sample a ray in the box that the walk over the bricks does not take.)
TEST(Renderer, RaysWhoseFrontLiesPastTheirSpanTakeNoSample)
{
  const SphereScene s;
  const double iso = 1000.0; // the field is a distance within the 64^3 box: at most 55
  for (const bool fronts : { true, false })
    for (const int mode : { 0, 1, 2 }) // full, sparse-only, predicted
    {
      CpuRenderer renderer(2);
      renderer.brickFronts = fronts;
      VolumeBricks bricks;
      View view;
      uint64_t samples = 0, cells = 0, hits = 0, inBox = 0;
      for (int f = 0; f < 4; ++f)
      {
        FrameRequest r = s.request(2.0 * f);
        r.isovalue = iso;
        r.settings.predictionEnabled = mode == 2;
        r.settings.sparseOnly = mode == 1;
        FrameStatistics st;
        ASSERT_EQ(renderer.render(r, bricks, view, st), Status::Ok);
        samples += st.samples;
        cells += st.cells;
        hits += st.hits;
        inBox += 96u * 96u - st.pixels[int(TraversalKind::None)];
      }
      SCOPED_TRACE(std::string(fronts ? "fronts, " : "no fronts, ") +
        (mode == 0 ? "full" : mode == 1 ? "sparse-only" : "predicted"));
      EXPECT_EQ(hits, 0u);
      EXPECT_GT(inBox, 4u * 96u * 96u / 4); // the box fills much of the screen
      EXPECT_EQ(samples, 0u);
      EXPECT_EQ(cells, 0u);
    }
}

TEST(Renderer, StatisticsAccountForEveryPixel)
{
  const SphereScene s;
  const auto frames = orbit(s, 0, 3, 1.0);
  for (const Frame& f : frames)
  {
    uint64_t total = 0;
    for (uint64_t n : f.stats.pixels)
      total += n;
    EXPECT_EQ(total, 96u * 96u);
    uint64_t hits = 0;
    for (size_t i = 3; i < f.rgba.size(); i += 4)
      hits += f.rgba[i] == 255;
    EXPECT_EQ(f.stats.hits, hits);
    // Every hit pays at least its normal's 6 samples.
    EXPECT_GE(f.stats.samples, 6 * hits);
    EXPECT_GT(f.stats.bufferBytes, 2 * 96u * 96u * sizeof(float));
  }
  EXPECT_TRUE(frames[0].stats.bricksRebuilt);
  EXPECT_FALSE(frames[1].stats.bricksRebuilt);
  EXPECT_GT(frames[0].stats.cells, 0u);
  EXPECT_GT(frames[1].stats.bricksSkipped, 0u);
}

// An interactive isovalue change (FrameKind::SparsePreview) is the sparse-only frame of
// the new isovalue, to the bit, with no full traversal; the frame after it, interactive
// still, is the full traversal's, to the bit.
TEST(Renderer, AnInteractiveIsovalueChangeIsTheSparseFrameThenTheFullOne)
{
  const SphereScene s;
  auto render = [](CpuRenderer& cpu, VolumeBricks& b, View& v, const FrameRequest& r, Frame& f) {
    ASSERT_EQ(cpu.render(r, b, v, f.stats), Status::Ok);
    f.rgba = v.rgba;
    f.depth = v.depth;
  };
  CpuRenderer cpu(2);
  VolumeBricks bricks;
  View view;
  Frame f0, f1, preview, after;
  FrameRequest r = s.request(0.0);
  r.interactive = true;
  render(cpu, bricks, view, r, f0);
  r = s.request(1.0);
  r.interactive = true;
  render(cpu, bricks, view, r, f1);
  ASSERT_EQ(f1.stats.kind, FrameKind::Predicted);
  r.isovalue = s.radius + 2.5;
  render(cpu, bricks, view, r, preview);
  EXPECT_EQ(preview.stats.kind, FrameKind::SparsePreview);
  EXPECT_EQ(preview.stats.pixels[int(TraversalKind::Full)], 0u);
  EXPECT_GT(preview.stats.pixels[int(TraversalKind::Sparse)], 1000u);
  render(cpu, bricks, view, r, after);
  EXPECT_EQ(after.stats.kind, FrameKind::FullInvalidated);
  EXPECT_EQ(after.stats.invalidation, InvalidationReason::Preview);

  Frame sparse, full;
  FrameRequest sr = r;
  sr.interactive = false;
  sr.settings.sparseOnly = true;
  CpuRenderer one(1);
  VolumeBricks b1, b2;
  View v1, v2;
  render(one, b1, v1, sr, sparse);
  sr.settings.sparseOnly = false;
  render(one, b2, v2, sr, full);
  EXPECT_EQ(preview.rgba, sparse.rgba);
  EXPECT_EQ(preview.depth, sparse.depth);
  EXPECT_EQ(after.rgba, full.rgba);
  EXPECT_EQ(after.depth, full.depth);
  EXPECT_LT(preview.stats.samples + preview.stats.cells, full.stats.samples + full.stats.cells);
}

// FrameRequest::previewSampleDistance: the preview's squares each hold their first
// pixel's outputs, and those pixels are the ray-per-pixel preview's; other frames ignore
// it. 3 divides neither the image (97 pixels) nor the tile (16), so squares are cut by
// both the image's edges and rounded tiles.
TEST(Renderer, APreviewWithASampleDistanceFillsEachSquareWithItsFirstPixel)
{
  const SphereScene s;
  const int size = 97, k = 3;
  auto render = [](CpuRenderer& cpu, VolumeBricks& b, View& v, const FrameRequest& r, Frame& f) {
    ASSERT_EQ(cpu.render(r, b, v, f.stats), Status::Ok);
    f.rgba = v.rgba;
    f.depth = v.depth;
  };
  // The same drag at a sample distance of `distance`: 1 (a ray per pixel) and k below.
  auto drag = [&](int distance, Frame& predicted, Frame& preview, Frame& after) {
    CpuRenderer cpu(2);
    VolumeBricks bricks;
    View view;
    Frame f0;
    FrameRequest r = s.request(0.0, size);
    r.interactive = true;
    r.previewSampleDistance = distance;
    render(cpu, bricks, view, r, f0);
    r = s.request(1.0, size);
    r.interactive = true;
    r.previewSampleDistance = distance;
    render(cpu, bricks, view, r, predicted);
    r.isovalue = s.radius + 2.5;
    render(cpu, bricks, view, r, preview);
    render(cpu, bricks, view, r, after);
  };
  Frame predicted1, preview1, after1, predictedK, previewK, afterK;
  drag(1, predicted1, preview1, after1);
  drag(k, predictedK, previewK, afterK);

  ASSERT_EQ(previewK.stats.kind, FrameKind::SparsePreview);
  EXPECT_EQ(previewK.stats.sampleDistance, k);
  EXPECT_EQ(predictedK.stats.sampleDistance, 1);
  EXPECT_EQ(afterK.stats.sampleDistance, 1);
  uint64_t pixels = 0;
  for (uint64_t n : previewK.stats.pixels)
    pixels += n;
  EXPECT_EQ(pixels, uint64_t(size) * size);
  int hits = 0;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x)
    {
      const size_t i = size_t(y) * size + x, first = size_t(y - y % k) * size + (x - x % k);
      ASSERT_EQ(previewK.depth[i], previewK.depth[first]) << x << ", " << y;
      for (int c = 0; c < 4; ++c)
        ASSERT_EQ(previewK.rgba[4 * i + c], previewK.rgba[4 * first + c]) << x << ", " << y;
      if (i != first)
        continue;
      ASSERT_EQ(previewK.depth[i], preview1.depth[i]) << x << ", " << y;
      for (int c = 0; c < 4; ++c)
        ASSERT_EQ(previewK.rgba[4 * i + c], preview1.rgba[4 * i + c]) << x << ", " << y;
      hits += preview1.depth[i] < 1.0f;
    }
  EXPECT_GT(hits, 100);
  // A ninth of the rays: the work at most a third of the full-resolution preview's.
  EXPECT_LT(3 * previewK.stats.samples, preview1.stats.samples);
  // Frames other than the preview: the same to the bit.
  EXPECT_EQ(predictedK.rgba, predicted1.rgba);
  EXPECT_EQ(predictedK.depth, predicted1.depth);
  EXPECT_EQ(afterK.stats.kind, FrameKind::FullInvalidated);
  EXPECT_EQ(afterK.rgba, after1.rgba);
  EXPECT_EQ(afterK.depth, after1.depth);

  CpuRenderer cpu;
  VolumeBricks bricks;
  View view;
  FrameStatistics st;
  for (int bad : { 0, -1, kMaxPreviewSampleDistance + 1 })
  {
    FrameRequest r = s.request(0.0, size);
    r.previewSampleDistance = bad;
    EXPECT_EQ(cpu.render(r, bricks, view, st), Status::InvalidSettings) << bad;
  }
}

// The preview's distance fitted to a time budget: traversal time scales with the rays,
// the rest does not, and a finer distance than the last must fit 3/4 of the budget.
TEST(Renderer, APreviewSampleDistanceIsTheLeastThatFitsTheBudget)
{
  const int64_t px = 512 * 512;
  EXPECT_EQ(previewSampleDistanceFor(PreviewCost{}, px, 66.0, 1, 4), 1); // no preview yet
  const PreviewCost one{ 1, px, 100.0, 10.0 };                            // 110 ms at a ray per pixel
  EXPECT_EQ(previewSampleDistanceFor(one, px, 0.0, 2, 4), 2);             // no budget: the least
  EXPECT_EQ(previewSampleDistanceFor(one, px, std::nan(""), 1, 4), 1);
  EXPECT_EQ(previewSampleDistanceFor(one, px, 200.0, 1, 4), 1);           // fits
  EXPECT_EQ(previewSampleDistanceFor(one, px, 66.0, 1, 4), 2);            // 10 + 100 / 4 = 35 ms
  EXPECT_EQ(previewSampleDistanceFor(one, px, 30.0, 1, 4), 3);            // 10 + 100 / 9 = 21 ms
  EXPECT_EQ(previewSampleDistanceFor(one, px, 15.0, 1, 4), 4);            // 10 + 100 / 16 = 16 ms: none fits
  EXPECT_EQ(previewSampleDistanceFor(one, px, 5.0, 1, 4), 4);             // the rest alone is over
  EXPECT_EQ(previewSampleDistanceFor(one, 2 * px, 66.0, 1, 4), 2);        // 10 + 200 / 4 = 60 ms
  EXPECT_EQ(previewSampleDistanceFor(one, 4 * px, 66.0, 1, 4), 3);        // 10 + 400 / 4 = 110 ms
  EXPECT_EQ(previewSampleDistanceFor(one, px, 66.0, 3, 2), 3);            // the least wins
  // At 2, 10 ms of traversal: 40 + 10 = 50 ms at 1, which must fit 3/4 of the budget.
  const PreviewCost two{ 2, px, 10.0, 10.0 };
  EXPECT_EQ(previewSampleDistanceFor(two, px, 66.0, 1, 4), 2);  // 50 > 49.5
  EXPECT_EQ(previewSampleDistanceFor(two, px, 67.0, 1, 4), 1);  // 50 <= 50.25
  EXPECT_EQ(previewSampleDistanceFor(two, px, 15.0, 1, 4), 3);  // 10 + 40 / 9 = 14.4 ms
}

TEST(Renderer, BadInputGivesAStatusAndABlankFrameThenRecovers)
{
  const SphereScene s;
  CpuRenderer cpu;
  VolumeBricks bricks;
  View view;
  FrameStatistics st;
  struct Case
  {
    const char* what;
    Status want;
    void (*apply)(FrameRequest&);
  };
  const Case cases[] = {
    { "null data", Status::InvalidVolume, [](FrameRequest& r) { r.volume.data = nullptr; } },
    { "zero dimension", Status::InvalidVolume, [](FrameRequest& r) { r.volume.dims.y = 0; } },
    { "zero spacing", Status::InvalidVolume, [](FrameRequest& r) { r.volume.spacing.z = 0.0f; } },
    { "NaN spacing", Status::InvalidVolume, [](FrameRequest& r) { r.volume.spacing.x = std::nanf(""); } },
    { "zero width", Status::InvalidViewport, [](FrameRequest& r) { r.width = 0; } },
    { "alpha 0", Status::InvalidSettings, [](FrameRequest& r) { r.settings.fullRefreshInterval = 0; } },
    { "kappa 0", Status::InvalidSettings, [](FrameRequest& r) { r.settings.kappaMin = 0.0f; } },
    { "kappa range reversed", Status::InvalidSettings, [](FrameRequest& r) { r.settings.kappaMax = 0.05f; } },
    { "normal order 3", Status::InvalidSettings, [](FrameRequest& r) { r.settings.normalOrder = 3; } },
    { "refinement 99", Status::InvalidSettings, [](FrameRequest& r) { r.settings.refinementIterations = 99; } },
    { "brick 0", Status::InvalidSettings, [](FrameRequest& r) { r.settings.brickSize = 0; } },
    { "9 lights", Status::InvalidSettings, [](FrameRequest& r) { r.shading.lightCount = 9; } },
    { "NaN isovalue", Status::InvalidSettings, [](FrameRequest& r) { r.isovalue = std::nan(""); } },
    { "singular camera", Status::InvalidCamera, [](FrameRequest& r) { r.worldToClip = glm::dmat4(0.0); } },
  };
  for (const Case& c : cases)
  {
    FrameRequest r = s.request(0.0, 32);
    c.apply(r);
    EXPECT_EQ(cpu.render(r, bricks, view, st), c.want) << c.what;
    EXPECT_NE(std::string(statusMessage(c.want)), "");
    if (r.width > 0)
    {
      ASSERT_EQ(view.rgba.size(), 4u * 32 * 32) << c.what;
      EXPECT_TRUE(std::all_of(view.rgba.begin(), view.rgba.end(), [](uint8_t v) { return v == 0; })) << c.what;
      EXPECT_TRUE(std::all_of(view.depth.begin(), view.depth.end(), [](float v) { return v == 1.0f; })) << c.what;
    }
    // The next valid request renders the surface.
    ASSERT_EQ(cpu.render(s.request(0.0, 32), bricks, view, st), Status::Ok) << c.what;
    EXPECT_GT(st.hits, 100u) << c.what;
    EXPECT_NE(st.kind, FrameKind::Predicted) << "a failed frame leaves no prediction to trust: " << c.what;
  }
}
