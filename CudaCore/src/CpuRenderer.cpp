#include "pbvr/Renderer.h"

#include "CpuKernels.h"
#include "ScreenBox.h"

#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>

namespace pbvr
{

namespace
{

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0)
{
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

bool finiteMatrix(const glm::mat4& m)
{
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r]))
        return false;
  return true;
}

/// Point i (0..26) of the box [0, boxHi]: its corners, edge and face centres and centre,
/// where the motion bounds look for the largest move.
glm::vec3 boxPoint(int i, glm::vec3 boxHi)
{
  return 0.5f * glm::vec3(float(i % 3), float((i / 3) % 3), float(i / 9)) * boxHi;
}

const CpuKernels& kernelsOf(CpuCode code)
{
#if defined(PBVR_HAVE_CPU_V3)
  if (code == CpuCode::X86_64_V3)
    return pbvrCpuKernelsV3;
#endif
  (void)code;
  return pbvrCpuKernelsBaseline;
}

/// Runs `pass` (which may use TBB) in an arena of `threads` threads, or in the default
/// one (every core) where `threads` is 0.
template <class Pass>
void inArena(int threads, Pass&& pass)
{
  if (threads > 0)
    tbb::task_arena(threads).execute(pass);
  else
    pass();
}

} // namespace

bool cpuCodeRuns(CpuCode code)
{
  switch (code)
  {
    case CpuCode::Baseline: return true;
    case CpuCode::X86_64_V3:
#if defined(PBVR_HAVE_CPU_V3)
      return __builtin_cpu_supports("x86-64-v3");
#else
      return false;
#endif
  }
  return false;
}

CpuCode bestCpuCode()
{
  // PBVR_CPU_CODE=baseline: the images of a machine without AVX2, to the bit, anywhere.
  static const CpuCode best = [] {
    const char* want = std::getenv("PBVR_CPU_CODE");
    const bool baseline = want && std::strcmp(want, "baseline") == 0;
    return !baseline && cpuCodeRuns(CpuCode::X86_64_V3) ? CpuCode::X86_64_V3 : CpuCode::Baseline;
  }();
  return best;
}

const char* toString(CpuCode code)
{
  return code == CpuCode::X86_64_V3 ? "x86-64-v3" : "baseline";
}

bool CpuRenderer::setCode(CpuCode code)
{
  if (!cpuCodeRuns(code))
    return false;
  code_ = code;
  return true;
}

double sampleCostNs(const VolumeDesc& desc, int hits)
{
  return kernelsOf(bestCpuCode()).sampleCostNs(desc, hits);
}

void blankView(const FrameRequest& r, View& view)
{
  const bool sizeOk = r.width >= 1 && r.height >= 1 && r.width <= 65536 && r.height <= 65536;
  const size_t n = sizeOk ? size_t(r.width) * size_t(r.height) : 0;
  try
  {
    view.rgba.assign(4 * n, 0);
    view.depth.assign(n, 1.0f);
    view.traversal.assign(n, uint8_t(TraversalKind::None));
  }
  catch (const std::bad_alloc&)
  {
    view.rgba.clear();
    view.depth.clear();
    view.traversal.clear();
  }
  view.prediction.invalidate(InvalidationReason::Requested);
}

int screenMotionPixels(const glm::mat4& from, const glm::mat4& to, glm::vec3 boxHi, int width, int height, int cap)
{
  float most = 0.0f;
  for (int i = 0; i < 27; ++i)
  {
    const glm::vec4 p(boxPoint(i, boxHi), 1.0f);
    const glm::vec4 a = from * p, b = to * p;
    if (!(a.w > 0.0f) || !(b.w > 0.0f))
      return -1;
    most = std::max(most, glm::length(clipToPixel(a, width, height) - clipToPixel(b, width, height)));
  }
  const float bound = 1.25f * most + 1.0f;
  return bound <= float(cap) ? int(std::ceil(bound)) : -1;
}

float depthMotionVoxels(const FrameParams& now, glm::ivec3 dims)
{
  const FrameParams then = lastFrameParams(now);
  float most = 0.0f;
  for (int i = 0; i < 27; ++i)
  {
    const glm::vec3 p = boxPoint(i, glm::vec3(dims - 1));
    most = std::max(most, std::fabs(depthAlongRays(now.camera, p) - depthAlongRays(then.camera, p)));
  }
  return most;
}

void screenBoxOf(const glm::mat4& indexToClip, glm::vec3 boxLo, glm::vec3 boxHi, int width, int height,
  glm::ivec2& lo, glm::ivec2& hi, float margin)
{
  screenBox(indexToClip, boxLo, boxHi, width, height, lo, hi, margin);
}

void reproject(const FrameParams& now, const float* in, float* out)
{
  const int w = now.width, h = now.height;
  const size_t n = size_t(w) * size_t(h);
  const FrameParams then = lastFrameParams(now);
  // Pass 1 scatters the hits, keeping the nearest that lands on each pixel.
  auto* bits = reinterpret_cast<uint32_t*>(out);
  std::fill(bits, bits + n, kReprojectionUnwritten);
  tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
    for (int y = rows.begin(); y != rows.end(); ++y)
      for (int x = 0; x < w; ++x)
      {
        size_t slot;
        uint32_t want;
        if (!reprojectHit(now, then, x, y, in[size_t(y) * w + x], slot, want))
          continue;
        uint32_t have = __atomic_load_n(bits + slot, __ATOMIC_RELAXED);
        while (want < have)
          if (__atomic_compare_exchange_n(bits + slot, &have, want, true, __ATOMIC_RELAXED, __ATOMIC_RELAXED))
            break;
      }
  });
  // Pass 2: a pixel no hit landed on keeps its own last value (a miss, or a hit the
  // reprojection lost to rounding at a silhouette).
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i)
      if (bits[i] == kReprojectionUnwritten)
        out[i] = in[i];
  });
}

void quietTilesOf(const float* t, int w, int h, int radius, uint8_t* hit, uint8_t* quiet)
{
  const int T = kQuietTile, tx = quietTilesAcross(w), ty = quietTilesAcross(h);
  // By rows of tiles, in parallel: it reads the whole prediction before the render can
  // start. A whole tile's row of pixels is tested in a loop of fixed length, which the
  // compiler unrolls: 5.5 instructions a pixel, where one loop to the tile's end took 11.
  tbb::parallel_for(tbb::blocked_range<int>(0, ty), [&](const tbb::blocked_range<int>& range) {
    for (int j = range.begin(); j != range.end(); ++j)
    {
      uint8_t* tiles = hit + size_t(j) * size_t(tx);
      std::fill(tiles, tiles + tx, uint8_t(0));
      for (int y = j * T; y < std::min(h, j * T + T); ++y)
      {
        const float* row = t + size_t(y) * size_t(w);
        for (int i = 0; i < tx; ++i)
        {
          const float* px = row + size_t(i) * size_t(T);
          bool any = false;
          if (i * T + T <= w)
            for (int k = 0; k < T; ++k)
              any |= px[k] >= 0.0f;
          else
            for (int k = 0; k < w - i * T; ++k)
              any |= px[k] >= 0.0f;
          tiles[i] |= uint8_t(any);
        }
      }
    }
  });
  // A tile is quiet when no tile that the square of half-side `radius` around any of its
  // pixels reaches holds a hit (the star of keepsMiss lies inside that square).
  tbb::parallel_for(tbb::blocked_range<int>(0, ty), [&](const tbb::blocked_range<int>& range) {
    for (int j = range.begin(); j != range.end(); ++j)
    {
      const int b0 = std::max(0, j * T - radius) / T, b1 = std::min(h - 1, j * T + T - 1 + radius) / T;
      for (int i = 0; i < tx; ++i)
      {
        const int a0 = std::max(0, i * T - radius) / T, a1 = std::min(w - 1, i * T + T - 1 + radius) / T;
        bool any = false;
        for (int b = b0; b <= b1 && !any; ++b)
          for (int a = a0; a <= a1; ++a)
            any |= bool(hit[size_t(b) * size_t(tx) + size_t(a)]);
        quiet[size_t(j) * size_t(tx) + size_t(i)] = uint8_t(!any);
      }
    }
  });
}

bool brickFrontsOf(const FrameParams& p, const FrontBlocks& blocks, std::vector<FrontRect>& rects,
  std::vector<uint32_t>& bands, float* front, float* back, CpuCode code)
{
  return kernelsOf(cpuCodeRuns(code) ? code : CpuCode::Baseline).brickFronts(p, blocks, rects, bands, front, back);
}

Status validate(const FrameRequest& r)
{
  const VolumeDesc& v = r.volume;
  if (!v.data || v.dims.x < 1 || v.dims.y < 1 || v.dims.z < 1)
    return Status::InvalidVolume;
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(v.spacing[a]) || v.spacing[a] == 0.0f)
      return Status::InvalidVolume;
  if (r.width < 1 || r.height < 1 || r.width > 65536 || r.height > 65536)
    return Status::InvalidViewport;
  const TraversalSettings& s = r.settings;
  if (s.fullRefreshInterval < 1 || !(s.kappaMin > 0.0f) || !(s.kappaMax >= s.kappaMin) ||
    !std::isfinite(s.kappaMax) || s.brickSize < 1 || s.refinementIterations < 0 || s.refinementIterations > 30 ||
    (s.normalOrder != 2 && s.normalOrder != 4) || !(s.silhouetteVoxels >= 0.0f) ||
    (s.refreshMode != RefreshMode::Periodic && s.refreshMode != RefreshMode::Rolling) ||
    (s.predictor != Predictor::SamePixel && s.predictor != Predictor::Reprojection &&
      s.predictor != Predictor::Adaptive) ||
    r.shading.lightCount < 0 || r.shading.lightCount > kMaxLights || !std::isfinite(r.isovalue) ||
    r.previewSampleDistance < 1 || r.previewSampleDistance > kMaxPreviewSampleDistance)
    return Status::InvalidSettings;
  return Status::Ok;
}

int previewSampleDistanceFor(const PreviewCost& last, int64_t pixels, double budgetMs, int least, int most)
{
  if (last.distance < 1 || last.pixels < 1 || pixels < 1 || !(budgetMs > 0.0))
    return least;
  // The last preview's traversal time per ray, times the rays at the distance tried.
  const double perRayMs = last.traversalMs * double(last.distance) * double(last.distance) / double(last.pixels);
  for (int k = least; k < most; ++k)
    if (last.otherMs + perRayMs * double(pixels) / (double(k) * k) <= (k < last.distance ? 0.75 : 1.0) * budgetMs)
      return k;
  return std::max(least, most);
}

Status prepareFrame(const FrameRequest& r, VolumeBricks& bricks, View& view, FrameParams& params,
  FrameStatistics& stats)
{
  Status st = validate(r);
  if (st != Status::Ok)
    return st;
  const Camera camera = cameraOf(r);
  if (!finiteMatrix(camera.clipToIndex) || !finiteMatrix(camera.indexToClip) || !std::isfinite(camera.eye.x) ||
    !std::isfinite(camera.eye.y) || !std::isfinite(camera.eye.z))
    return Status::InvalidCamera;

  const auto tb = Clock::now();
  st = bricks.update(r.volume, r.dataVersion, r.settings.brickSize, r.settings.kappaMin, r.settings.kappaMax,
    &stats.bricksRebuilt);
  if (st != Status::Ok)
    return st;
  stats.brickBuildMs = stats.bricksRebuilt ? msSince(tb) : 0.0;

  const PredictionKey key = predictionKeyOf(r);
  const size_t n = size_t(r.width) * size_t(r.height);
  FramePlan plan;
  Camera lastCamera;
  const bool hadCamera = view.prediction.lastCamera(lastCamera);
  try
  {
    plan = view.prediction.beginFrame(key, camera, r.still, r.interactive);
    view.rgba.resize(4 * n);
    view.depth.resize(n);
    view.traversal.resize(n);
  }
  catch (const std::bad_alloc&)
  {
    return Status::OutOfMemory;
  }

  params.width = r.width;
  params.height = r.height;
  params.camera = camera;
  params.isovalue = r.isovalue;
  params.settings = r.settings;
  // A preview is this frame sparse-only: the per-pixel code needs nothing else.
  params.settings.sparseOnly = r.settings.sparseOnly || plan.sparseFrame;
  params.shading = r.shading;
  params.fullFrame = plan.fullFrame;
  params.pixelStride = plan.sparseFrame ? r.previewSampleDistance : 1;
  params.refreshPhase = plan.refreshPhase;
  screenBoxOf(camera.indexToClip, glm::vec3(0.0f), glm::vec3(r.volume.dims - 1), r.width, r.height, params.boxLo,
    params.boxHi);
  params.motionRadius = !plan.fullFrame && hadCamera ? screenMotionPixels(lastCamera.indexToClip, camera.indexToClip,
                                                         glm::vec3(r.volume.dims - 1), r.width, r.height)
                                                     : -1;
  params.opaqueDepth = r.opaqueDepth;
  params.hasPreviousCamera = hadCamera;
  params.previousCamera = lastCamera;
  const Predictor predictor = r.settings.predictor;
  params.reproject = !plan.fullFrame && hadCamera &&
    (predictor == Predictor::Reprojection ||
      (predictor == Predictor::Adaptive &&
        depthMotionVoxels(params, r.volume.dims) > kAdaptiveReprojectionSteps * r.settings.largestStep()));

  stats.kind = plan.kind;
  stats.invalidation = plan.invalidation;
  stats.frameIndex = view.prediction.frameIndex();
  stats.motionRadius = params.motionRadius;
  stats.reprojected = params.reproject;
  stats.bufferBytes = view.prediction.bytes() + view.rgba.size() + view.depth.size() * sizeof(float) +
    view.traversal.size() + view.reprojected.size() * sizeof(float) + view.quietTiles.size() +
    (view.brickFront.size() + view.brickBack.size()) * sizeof(float) + view.frontRects.capacity() * sizeof(FrontRect) +
    view.frontBands.capacity() * sizeof(uint32_t) + bricks.bytes();
  return Status::Ok;
}

Status CpuRenderer::render(const FrameRequest& r, VolumeBricks& bricks, View& view, FrameStatistics& stats)
{
  const auto t0 = Clock::now();
  stats = FrameStatistics{};
  FrameParams params;
  const Status st = prepareFrame(r, bricks, view, params, stats);
  if (st != Status::Ok)
  {
    blankView(r, view);
    stats.timeMs = msSince(t0);
    return st;
  }

  const CpuKernels& kernels = kernelsOf(code_);
  stats.cpuCode = kernels.code;
  // Built here, not in prepareFrame: the CUDA backend walks the regions instead.
  const size_t bricksBefore = bricks.bytes();
  bricks.updateClearance(float(r.isovalue));
  if (brickFronts)
    bricks.updateFrontShell(float(r.isovalue));
  stats.bufferBytes += bricks.bytes() - bricksBefore;
  FrameBuffers out;
  out.predictionIn = view.prediction.read();
  out.predictionOut = view.prediction.write();
  if (params.reproject)
  {
    try
    {
      view.reprojected.resize(size_t(r.width) * size_t(r.height));
    }
    catch (const std::bad_alloc&)
    {
      blankView(r, view);
      stats.timeMs = msSince(t0);
      return Status::OutOfMemory;
    }
    auto pass = [&] {
      reproject(params, out.predictionIn, view.reprojected.data());
    };
    inArena(threads_, pass);
    out.predictionIn = view.reprojected.data();
  }
  if (!params.fullFrame && params.motionRadius > 0 && params.settings.keepMisses && !params.opaqueDepth)
  {
    // Where the scratch cannot be had, keepsMiss reads its stars: the same frame.
    const size_t tiles = size_t(quietTilesAcross(r.width)) * size_t(quietTilesAcross(r.height));
    try
    {
      view.quietTiles.resize(2 * tiles);
      auto pass = [&] {
        quietTilesOf(out.predictionIn, r.width, r.height, params.motionRadius, view.quietTiles.data(),
          view.quietTiles.data() + tiles);
      };
      inArena(threads_, pass);
      params.quietTiles = view.quietTiles.data() + tiles;
    }
    catch (const std::bad_alloc&)
    {
    }
  }
  if (brickFronts)
  {
    // Where the buffers cannot be had, the rays start and end at the box: the same frame.
    try
    {
      view.brickFront.resize(size_t(r.width) * size_t(r.height));
      view.brickBack.resize(
        brickBacks ? size_t(backTilesAcross(r.width)) * size_t(backTilesAcross(r.height)) : 0);
      float* back = brickBacks ? view.brickBack.data() : nullptr;
      bool made = false;
      auto pass = [&] {
        made = kernels.brickFronts(
          params, bricks.frontBlocks(), view.frontRects, view.frontBands, view.brickFront.data(), back);
      };
      inArena(threads_, pass);
      params.brickFront = made ? view.brickFront.data() : nullptr;
      params.brickBack = made ? back : nullptr;
      params.brickBackTiles = backTilesAcross(r.width);
    }
    catch (const std::bad_alloc&)
    {
    }
  }
  out.rgba = view.rgba.data();
  out.depth = view.depth.data();
  out.traversal = view.traversal.data();

  tbb::combinable<Totals> totals;
  // A tile holds whole squares of pixelStride: each square's pixels are written by the
  // thread that renders its first pixel, and by no other.
  const int stride = params.pixelStride;
  stats.sampleDistance = stride;
  const int tile = (std::max(1, tileSize) + stride - 1) / stride * stride;
  const int tilesX = (r.width + tile - 1) / tile, tilesY = (r.height + tile - 1) / tile;

  const TileJob job{ &r.volume, bricks.grid(), &params, out, tile, tilesX };
  auto body = [&](const tbb::blocked_range<int>& range) {
    Totals local;
    kernels.renderTiles(job, range.begin(), range.end(), local);
    local.addTo(totals.local());
  };
  const tbb::blocked_range<int> all(0, tilesX * tilesY);
  inArena(threads_, [&] { tbb::parallel_for(all, body); });

  // Integer sums: the same totals whatever the order the tiles finished in.
  totals.combine_each([&](const Totals& t) { t.addTo(stats); });
  view.prediction.endFrame();
  stats.timeMs = msSince(t0);
  return Status::Ok;
}

} // namespace pbvr
