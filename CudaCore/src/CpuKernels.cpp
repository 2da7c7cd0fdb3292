// The CPU backend's hot code; see CpuKernels.h. This file is compiled once per copy;
// PBVR_CPU_V3_COPY marks the x86-64-v3 one.
#include "CpuKernels.h"
#include "ScreenBox.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>

#if defined(PBVR_CPU_V3_COPY)
#define PBVR_CPU_KERNELS pbvrCpuKernelsV3
#define PBVR_CPU_KERNELS_CODE pbvr::CpuCode::X86_64_V3
#else
#define PBVR_CPU_KERNELS pbvrCpuKernelsBaseline
#define PBVR_CPU_KERNELS_CODE pbvr::CpuCode::Baseline
#endif

namespace pbvr
{
namespace
{

/// The pixels [x0, x1) x [y0, y1) of a frame with FrameParams::pixelStride k > 1 (x0 and
/// y0 multiples of k): the first pixel of each k x k square is rendered and its outputs
/// fill the square. The statistics count each square's pixels under its ray's traversal
/// and hit, and the ray's work once.
template <class V>
void renderSquares(const V& vol, const BrickGrid& grid, const FrameParams& p, const FrameBuffers& out, int x0, int y0,
  int x1, int y1, Totals& local)
{
  const int k = p.pixelStride;
  for (int y = y0; y < y1; y += k)
    for (int x = x0; x < x1; x += k)
    {
      const PixelResult px = renderPixel(vol, grid, p, out, x, y);
      const int64_t from = int64_t(y) * p.width + x;
      const int w = std::min(k, x1 - x), h = std::min(k, y1 - y);
      for (int dy = 0; dy < h; ++dy)
        for (int dx = 0; dx < w; ++dx)
        {
          const int64_t to = from + int64_t(dy) * p.width + dx;
          if (to == from)
            continue;
          if (out.rgba)
            std::memcpy(out.rgba + 4 * to, out.rgba + 4 * from, 4);
          if (out.depth)
            out.depth[to] = out.depth[from];
          if (out.traversal)
            out.traversal[to] = out.traversal[from];
          if (out.predictionOut)
            out.predictionOut[to] = out.predictionOut[from];
        }
      local.add(px, uint64_t(w) * uint64_t(h));
    }
}

void renderTiles(const TileJob& job, int begin, int end, Totals& local)
{
  const FrameParams& params = *job.params;
  const FrameBuffers& out = job.out;
  const BrickGrid& grid = job.grid;
  const int width = params.width, height = params.height, tile = job.tile, stride = params.pixelStride;
  visitVolume(*job.volume, [&](auto vol) {
    for (int t = begin; t != end; ++t)
    {
      const int x0 = (t % job.tilesX) * tile, y0 = (t / job.tilesX) * tile;
      const int x1 = std::min(x0 + tile, width), y1 = std::min(y0 + tile, height);
      if (stride > 1)
      {
        renderSquares(vol, grid, params, out, x0, y0, x1, y1, local);
        continue;
      }
      for (int y = y0; y < y1; ++y)
      {
        // The row's pixels outside the box's screen rectangle are written as fills:
        // renderPixel would give each the same outputs.
        const bool rowSees = y >= params.boxLo.y && y <= params.boxHi.y;
        const int xa = rowSees ? std::clamp(params.boxLo.x, x0, x1) : x1;
        const int xb = rowSees ? std::clamp(params.boxHi.x + 1, xa, x1) : x1;
        const int64_t row = int64_t(y) * width;
        writeOutsideBox(out, row + x0, xa - x0);
        writeOutsideBox(out, row + xb, x1 - xb);
        local.pixels[int(TraversalKind::None)] += uint64_t((xa - x0) + (x1 - xb));
        for (int x = xa; x < xb; ++x)
          local.add(renderPixel(vol, grid, params, out, x, y), 1);
      }
    }
  });
}

/// brickFrontsOf (Renderer.h).
bool brickFronts(const FrameParams& p, const FrontBlocks& blocks, std::vector<FrontRect>& rects,
  std::vector<uint32_t>& bands, float* front, float* back)
{
  const int w = p.width, h = p.height;
  const Camera& cam = p.camera;
  const glm::vec3 eye = cam.eye;
  // A perspective pixel's ray starts at the eye; the fronts need it to be the line that
  // projects to the pixel's centre, which holds where that line passes the eye.
  if (!cam.parallel)
    for (const glm::ivec2 q : { glm::ivec2(w / 2, h / 2), glm::ivec2(0, 0), glm::ivec2(w - 1, h - 1) })
    {
      const glm::vec2 n = pixelCentreNdc(p, q.x, q.y);
      const glm::vec3 pn = unproject(cam.clipToIndex, n.x, n.y, -1.0f);
      const glm::vec3 pf = unproject(cam.clipToIndex, n.x, n.y, 1.0f);
      const glm::vec3 d = glm::normalize(pf - pn), e = eye - pn;
      if (!(glm::length(e - glm::dot(e, d) * d) <= 1e-4f * (1.0f + glm::length(e))))
        return false;
    }
  const float iso = float(p.isovalue);
  if (!blocks.hasShell || blocks.shellIso != iso)
    return false;
  const glm::vec3 cells(blocks.cells), margin = 1e-3f + 1e-5f * glm::abs(eye);
  auto holdsEye = [&](glm::vec3 lo, glm::vec3 hi) {
    return !cam.parallel && glm::all(glm::greaterThanEqual(eye, lo - margin)) &&
      glm::all(glm::lessThanEqual(eye, hi + margin));
  };
  // The faces of the box [lo, hi] (bits as FrontShellBlock::faces) turned to the eye
  // (s = 1) or away from it (s = -1), within the margin; for parallel rays, against or
  // along their direction. A ray from the eye enters the box by a face turned to it and
  // leaves by one turned away.
  auto facesTurned = [&](glm::vec3 lo, glm::vec3 hi, float s) {
    uint32_t bits = 0;
    for (int a = 0; a < 3; ++a)
    {
      const bool low = cam.parallel ? s * cam.rayDir[a] >= 0.0f : s * (lo[a] - eye[a]) >= -margin[a];
      const bool high = cam.parallel ? s * cam.rayDir[a] <= 0.0f : s * (eye[a] - hi[a]) >= -margin[a];
      bits |= uint32_t(low) << (2 * a) | uint32_t(high) << (2 * a + 1);
    }
    return bits;
  };
  auto boxOf = [&](glm::ivec3 b, glm::vec3& lo, glm::vec3& hi) {
    lo = glm::vec3(b * kFrontBlock);
    hi = glm::min(lo + float(kFrontBlock), cells);
  };
  // Along parallel rays (depthAlongRays), the least or the greatest depth of a corner of
  // the box [lo, hi].
  auto cornerDepth = [&](glm::vec3 lo, glm::vec3 hi, bool greatest) {
    const glm::vec3 e = (hi - lo) * cam.depthAxis;
    return glm::dot(lo - eye, cam.depthAxis) +
      glm::dot(greatest ? glm::max(e, glm::vec3(0.0f)) : glm::min(e, glm::vec3(0.0f)), glm::vec3(1.0f));
  };
  // The greatest t of any point of the bricks that hold the block [lo, hi] (the union of
  // those it overlaps, where the brick size is no multiple of kFrontBlock), plus a margin
  // for the rays' rounding: the distance of the farthest corner from the eye, or along
  // parallel rays the greatest depth of a corner.
  const int brick = std::max(1, p.settings.brickSize);
  auto backOf = [&](glm::vec3 lo, glm::vec3 hi) {
    const glm::ivec3 l(lo), h(hi);
    const glm::vec3 bl(l / brick * brick), bh(glm::min((h + brick - 1) / brick * brick, blocks.cells));
    const float t =
      cam.parallel ? cornerDepth(bl, bh, true) : glm::length(glm::max(glm::abs(bl - eye), glm::abs(bh - eye)));
    return t * (1.0f + 1e-5f) + 1e-3f;
  };
  // The blocks that hold the eye (within the margin; at most 3 a side are tried, clamped to
  // the grid) cover the screen at t = 0 where they may hold the isovalue, in the shell or
  // not.
  const glm::vec3 maxBlock(blocks.count - 1);
  const glm::ivec3 eyeLo(glm::clamp(glm::floor((eye - margin) / float(kFrontBlock)) - 1.0f, glm::vec3(0.0f), maxBlock));
  const glm::ivec3 eyeHi(glm::clamp(glm::floor((eye + margin) / float(kFrontBlock)), glm::vec3(0.0f), maxBlock));
  // Each open block takes the next slot of `rects`, whose size is the slots and is kept
  // between frames (no allocation or clearing in a steady view). Where the slots run out
  // the pass is repeated with as many as it needed.
  std::atomic<size_t> used{ 0 };
  auto visit = [&](size_t slots) {
    used = 0;
    auto keep = [&](FrontRect r) {
      const size_t k = used.fetch_add(1, std::memory_order_relaxed);
      if (k < slots)
        rects[k] = r;
    };
    for (int z = eyeLo.z; z <= eyeHi.z && !cam.parallel; ++z)
      for (int y = eyeLo.y; y <= eyeHi.y; ++y)
        for (int x = eyeLo.x; x <= eyeHi.x; ++x)
        {
          const glm::ivec3 b(x, y, z);
          const BrickRange& r = blocks.ranges[blocks.indexOf(b)];
          glm::vec3 lo, hi;
          boxOf(b, lo, hi);
          if (containsIso(r.min, r.max, iso) && holdsEye(lo, hi))
            keep({ 0, 0, w - 1, h - 1, 0.0f, backOf(lo, hi) });
        }
    // The shell's blocks, in parallel, as fronts. A ray from the eye enters a block through
    // a face turned to the eye (for parallel rays, to their direction). Where no such face
    // is one of the shell's (every neighbour behind them may hold the isovalue) the ray
    // was in that neighbour first, at a t no greater.
    tbb::parallel_for(tbb::blocked_range<size_t>(0, blocks.shellSize), [&](const tbb::blocked_range<size_t>& range) {
      for (size_t k = range.begin(); k != range.end(); ++k)
      {
        const FrontShellBlock& entry = blocks.shell[k];
        glm::vec3 lo, hi;
        boxOf(entry.block, lo, hi);
        if (holdsEye(lo, hi))
          continue; // drawn above
        if ((facesTurned(lo, hi, 1.0f) & entry.faces) == 0)
          continue;
        // The least t: the eye's distance from the box, or along parallel rays the
        // least depth of a corner (depthAlongRays); less a margin for the rays' rounding.
        const float t = cam.parallel ? cornerDepth(lo, hi, false)
                                     : glm::length(glm::max(glm::max(lo - eye, eye - hi), glm::vec3(0.0f)));
        glm::ivec2 a, c;
        screenBox(cam.indexToClip, lo, hi, w, h, a, c, kFrontMarginPixels);
        if (a.x <= c.x && a.y <= c.y) // else off screen
          keep({ a.x, a.y, c.x, c.y, std::max(0.0f, t * (1.0f - 1e-5f) - 1e-3f), -1.0f });
      }
    });
    // The backs, per brick of the shell's blocks (FrontShellBrick), in parallel. A ray
    // leaves a block through a face turned away from the eye; where no such face is one of
    // the shell's, it goes on into a neighbour that may hold the isovalue, at a t no less.
    // So the last such block a ray meets has a shell face turned away, and a face turned
    // away from one of a brick's blocks is turned away from the union of their boxes too.
    if (back)
      tbb::parallel_for(
        tbb::blocked_range<size_t>(0, blocks.shellBrickCount), [&](const tbb::blocked_range<size_t>& range) {
          for (size_t k = range.begin(); k != range.end(); ++k)
          {
            const FrontShellBrick& entry = blocks.shellBricks[k];
            const glm::vec3 lo(entry.lo), hi(entry.hi);
            if ((facesTurned(lo, hi, -1.0f) & entry.faces) == 0)
              continue;
            glm::ivec2 a, c;
            screenBox(cam.indexToClip, lo, hi, w, h, a, c, kFrontMarginPixels);
            if (a.x <= c.x && a.y <= c.y) // else off screen
              keep({ a.x, a.y, c.x, c.y, kFar, backOf(lo, hi) });
          }
        });
    return used.load();
  };
  size_t n = visit(rects.size());
  if (n > rects.size())
  {
    rects.resize(n);
    n = visit(n);
  }
  // Blocks that cover the whole screen (the eye's, or one with a corner behind its plane)
  // are one t, the least of theirs (and one back, the greatest), rather than rectangles.
  // (The slots' order varies from run to run; the least t over a pixel's rectangles does
  // not.)
  float screenT = kFar, screenBack = -1.0f;
  size_t kept = 0;
  for (size_t k = 0; k < n; ++k)
  {
    const FrontRect& r = rects[k];
    if (r.x0 == 0 && r.y0 == 0 && r.x1 == w - 1 && r.y1 == h - 1)
    {
      screenT = std::min(screenT, r.t);
      screenBack = std::max(screenBack, r.tBack);
    }
    else
      rects[kept++] = r;
  }
  // The rectangles listed by the bands of kBand rows they reach (a counting sort: `bands`
  // holds the bands' starts, then the lists), so that each band, drawn by one thread,
  // reads only its own.
  constexpr int kBand = 8;
  static_assert(kBand % int(kBackTile) == 0, "a tile of the backs lies in one band");
  const int nBands = (h + kBand - 1) / kBand;
  size_t entries = 0;
  for (size_t k = 0; k < kept; ++k)
    entries += size_t(rects[k].y1 / kBand - rects[k].y0 / kBand + 1);
  bands.resize(size_t(nBands) + 1 + entries);
  uint32_t* start = bands.data();
  uint32_t* list = start + nBands + 1;
  std::fill(start, list, 0u); // the lists are written whole below
  for (size_t k = 0; k < kept; ++k)
    for (int band = rects[k].y0 / kBand; band <= rects[k].y1 / kBand; ++band)
      ++start[band + 1];
  for (int band = 0; band < nBands; ++band)
    start[band + 1] += start[band];
  for (size_t k = 0; k < kept; ++k)
    for (int band = rects[k].y0 / kBand; band <= rects[k].y1 / kBand; ++band)
      list[start[band]++] = uint32_t(k);
  // Each start has moved to its band's end, which is the next band's start.
  for (int band = nBands; band > 0; --band)
    start[band] = start[band - 1];
  start[0] = 0;
  tbb::parallel_for(tbb::blocked_range<int>(0, nBands), [&](const tbb::blocked_range<int>& range) {
    for (int band = range.begin(); band != range.end(); ++band)
    {
      const int y0 = band * kBand, y1 = std::min(y0 + kBand, h);
      std::fill(front + size_t(y0) * size_t(w), front + size_t(y1) * size_t(w), screenT);
      // The backs' tiles of this band's rows (kBackTile divides kBand).
      const int T = int(kBackTile), tw = backTilesAcross(w), ty0 = y0 / T, ty1 = (y1 + T - 1) / T;
      if (back)
        std::fill(back + size_t(ty0) * size_t(tw), back + size_t(ty1) * size_t(tw), screenBack);
      for (uint32_t e = start[band]; e != start[band + 1]; ++e)
      {
        // A copy: through a reference the stores to `front` and `back` could change the
        // rectangle (float aliases float), which kept the loops below from vector code.
        const FrontRect r = rects[list[e]];
        for (int y = std::max(r.y0, y0); y <= std::min(r.y1, y1 - 1); ++y)
        {
          // A front's rectangle leaves the backs alone, and a back's the fronts.
          const size_t row = size_t(y) * size_t(w);
          if (r.t < kFar)
            for (int x = r.x0; x <= r.x1; ++x)
              front[row + x] = std::min(front[row + x], r.t);
        }
        if (r.tBack >= 0.0f)
          for (int ty = std::max(r.y0 / T, ty0); ty <= std::min(r.y1 / T, ty1 - 1); ++ty)
          {
            float* row = back + size_t(ty) * size_t(tw);
            for (int tx = r.x0 / T; tx <= r.x1 / T; ++tx)
              row[tx] = std::max(row[tx], r.tBack);
          }
      }
    }
  });
  return true;
}

double sampleCost(const VolumeDesc& desc, int hits)
{
  return visitVolume(desc, [&](auto vol) {
    using Real = typename decltype(vol)::Real;
    const glm::vec3 hi = glm::max(glm::vec3(vol.dims - 1), glm::vec3(0.0f));
    uint32_t state = 12345u;
    auto next = [&] {
      state = state * 1664525u + 1013904223u;
      return float(state >> 8) * (1.0f / 16777216.0f);
    };
    Real sink = Real(0);
    const auto t0 = std::chrono::steady_clock::now();
    for (int h = 0; h < hits; ++h)
    {
      const glm::vec3 p(next() * hi.x, next() * hi.y, next() * hi.z);
      const glm::vec3 d = glm::normalize(glm::vec3(next() - 0.5f, next() - 0.5f, next() - 0.5f) + 1e-3f);
      float ta = 0.0f, tb = 3.0f;
      const Real fa = vol.sample(p), fb = vol.sample(p + tb * d), mid = Real(0.5) * (fa + fb);
      sink += fa + fb;
      for (int i = 0; i < 5; ++i)
      {
        // Each step depends on the last one's value, as bisection's does; hits do not
        // depend on each other, as pixels do not.
        const float tm = 0.5f * (ta + tb);
        const Real f = vol.sample(p + tm * d);
        sink += f;
        (f > mid ? tb : ta) = tm;
      }
      const glm::vec<3, Real> g = vol.gradient(p + ta * d, 2);
      sink += g.x + g.y + g.z;
    }
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    // Keep the work: a result the optimiser could prove unused would not be computed.
    volatile Real keep = sink;
    (void)keep;
    return ms * 1e6 / (13.0 * double(hits));
  });
}

} // namespace
} // namespace pbvr

// Seen from outside its library (the v3 copy is built with hidden visibility and a
// version script that exports this table alone).
extern "C" __attribute__((visibility("default"))) const pbvr::CpuKernels PBVR_CPU_KERNELS = { PBVR_CPU_KERNELS_CODE,
  pbvr::renderTiles, pbvr::sampleCost, pbvr::brickFronts };
