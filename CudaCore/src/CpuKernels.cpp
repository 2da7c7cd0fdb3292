// The CPU backend's hot code; see CpuKernels.h. This file is compiled once per copy;
// PBVR_CPU_V3_COPY marks the x86-64-v3 one.
#include "CpuKernels.h"

#include <algorithm>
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
  pbvr::renderTiles, pbvr::sampleCost };
