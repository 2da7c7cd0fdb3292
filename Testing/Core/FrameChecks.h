// Shared by the extremes, fuzz and soak tests: one rendered frame copied out of its view,
// and the invariants every frame must satisfy whatever the input. No googletest here:
// the libFuzzer target (FuzzTarget.cpp) uses it too.
#pragma once

#include "pbvr/Renderer.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace pbvr::test
{

struct Frame
{
  Status status = Status::Ok;
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;
  std::vector<float> depth, t; ///< t: the prediction buffer this frame wrote
  FrameStatistics stats;

  bool hit(size_t i) const { return t[i] >= 0.0f; }
  int hits() const { return int(std::count_if(t.begin(), t.end(), [](float v) { return v >= 0.0f; })); }
};

inline Frame renderWith(CpuRenderer& cpu, VolumeBricks& bricks, View& view, const FrameRequest& r)
{
  Frame f;
  f.status = cpu.render(r, bricks, view, f.stats);
  f.width = r.width;
  f.height = r.height;
  f.rgba = view.rgba;
  f.depth = view.depth;
  const size_t n = size_t(r.width) * size_t(r.height);
  if (f.status == Status::Ok)
    f.t.assign(view.prediction.read(), view.prediction.read() + n);
  return f;
}

inline Frame renderOnce(const FrameRequest& r)
{
  CpuRenderer cpu;
  VolumeBricks bricks;
  View view;
  return renderWith(cpu, bricks, view, r);
}

/// Violations of what every frame must be: depth finite in [0, 1] and 1 exactly where
/// the surface is missed, alpha 0 or 255 and 255 exactly where the prediction holds a
/// finite t >= 0, every other prediction value one of the flags, and the statistics
/// accounting for every pixel and every hit.
inline int frameViolations(const Frame& f)
{
  const size_t n = size_t(f.width) * size_t(f.height);
  if (f.rgba.size() != 4 * n || f.depth.size() != n || f.t.size() != n)
    return 1 << 30;
  int bad = 0;
  uint64_t hits = 0;
  for (size_t i = 0; i < n; ++i)
  {
    const float z = f.depth[i], t = f.t[i];
    const uint8_t a = f.rgba[4 * i + 3];
    const bool hit = t >= 0.0f;
    hits += hit;
    bad += !(z >= 0.0f && z <= 1.0f);
    bad += !(a == 0 || a == 255);
    bad += hit != (a == 255);
    bad += hit ? !std::isfinite(t) : !(t == kHitBoxMissSurface || t == kMissBox);
    bad += !hit && z != 1.0f;
  }
  uint64_t pixels = 0;
  for (uint64_t p : f.stats.pixels)
    pixels += p;
  bad += pixels != n;
  bad += hits != f.stats.hits;
  return bad;
}

} // namespace pbvr::test
