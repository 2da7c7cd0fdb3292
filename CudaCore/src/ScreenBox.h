// screenBoxOf's body, inline for both compiled copies: the brick fronts (CpuKernels.cpp)
// project every block of the shell with it, and the per-frame box (CpuRenderer.cpp) once.
#pragma once

#include "pbvr/Renderer.h"

#include <cmath>

namespace pbvr
{

/// screenBoxOf (Renderer.h).
inline void screenBox(const glm::mat4& indexToClip, glm::vec3 boxLo, glm::vec3 boxHi, int width, int height,
  glm::ivec2& lo, glm::ivec2& hi, float margin)
{
  lo = glm::ivec2(0);
  hi = glm::ivec2(width - 1, height - 1);
  // The corners from one product and the box's three edges: the fronts project tens of
  // thousands of boxes a frame. Corner i adds the edges its bits name, as 0/1 factors
  // (exact, so the sums are those of adding the edges) in a loop the compiler turns
  // into vector code: a third of the fronts' instructions went here corner by corner.
  const glm::vec3 e = boxHi - boxLo;
  const glm::vec4 c0 = indexToClip * glm::vec4(boxLo, 1.0f);
  const glm::vec4 ex = indexToClip[0] * e.x, ey = indexToClip[1] * e.y, ez = indexToClip[2] * e.z;
  static constexpr float bit0[8] = { 0, 1, 0, 1, 0, 1, 0, 1 }, bit1[8] = { 0, 0, 1, 1, 0, 0, 1, 1 },
                         bit2[8] = { 0, 0, 0, 0, 1, 1, 1, 1 };
  float px[8], py[8];
  int unreliable = 0;
  for (int i = 0; i < 8; ++i)
  {
    auto corner = [&](int k) { return c0[k] + bit0[i] * ex[k] + bit1[i] * ey[k] + bit2[i] * ez[k]; };
    const float x = corner(0), y = corner(1), z = corner(2), cw = corner(3);
    // Behind the eye, or so near its plane that the projection is unreliable.
    unreliable |= !(cw > 1e-6f * (std::fabs(x) + std::fabs(y) + std::fabs(z)));
    // clipToPixel, written out on scalars so that the loop is vector code.
    px[i] = (x / cw + 1.0f) * 0.5f * float(width);
    py[i] = (y / cw + 1.0f) * 0.5f * float(height);
  }
  if (unreliable)
    return;
  glm::vec2 a(px[0], py[0]), b = a;
  for (int i = 1; i < 8; ++i)
  {
    a = glm::min(a, glm::vec2(px[i], py[i]));
    b = glm::max(b, glm::vec2(px[i], py[i]));
  }
  // Pixel x's centre is x + 0.5: the pixels whose centres lie in [a - margin, b + margin].
  const glm::vec2 limit(float(width - 1), float(height - 1));
  const glm::vec2 fl = glm::clamp(glm::ceil(a - 0.5f - margin), glm::vec2(-1.0f), limit + 1.0f);
  const glm::vec2 fh = glm::clamp(glm::floor(b - 0.5f + margin), glm::vec2(-1.0f), limit + 1.0f);
  lo = glm::max(glm::ivec2(fl), glm::ivec2(0));
  hi = glm::min(glm::ivec2(fh), glm::ivec2(width - 1, height - 1));
  if (fh.x < 0.0f || fh.y < 0.0f || fl.x > limit.x || fl.y > limit.y || fl.x > fh.x || fl.y > fh.y)
  {
    lo = glm::ivec2(1);
    hi = glm::ivec2(0); // the box is off screen, or between pixel centres: no pixel sees it
  }
}

} // namespace pbvr
