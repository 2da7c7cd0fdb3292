// One frame's inputs and the per-pixel function (Algorithm 1) that the CPU backend and
// the CUDA kernel both call: ray generation, the traversal the pixel's prediction state
// selects, shading, window depth and the next prediction value.
#pragma once

#include "pbvr/Bricks.h"
#include "pbvr/Config.h"
#include "pbvr/Prediction.h"
#include "pbvr/Ray.h"
#include "pbvr/Shading.h"
#include "pbvr/Traversal.h"
#include "pbvr/Volume.h"

namespace pbvr
{

/// The settings that trade speed for accuracy; each is measured in the benchmark.
struct TraversalSettings
{
  bool predictionEnabled = true;
  int fullRefreshInterval = 10; ///< alpha: a full-traversal frame every alpha frames (4.4)
  float kappaMin = 0.1f;        ///< paper 4.5; dt = 1/kappa voxels
  float kappaMax = 0.3f;
  int brickSize = 8;            ///< cells per brick edge
  int refinementIterations = 5; ///< bisection iterations after a sparse/local bracket
  int normalOrder = 2;          ///< 2 or 4: O(h^2) or O(h^4) central differences
  IntersectionMode intersectionMode = IntersectionMode::Linear;
  /// Sparse traversal for every ray that needs a search (no full traversal, no local):
  /// the benchmark's "sparse-only" mode, the paper's fast but lossy baseline.
  bool sparseOnly = false;
};

/// The camera as the per-pixel code needs it, in index space (see makeCamera).
struct Camera
{
  glm::mat4 indexToClip{ 1.0f };
  glm::mat4 clipToIndex{ 1.0f };
  glm::vec3 eye{ 0.0f };          ///< camera position in index space
  bool parallel = false;
  glm::mat3 indexToWorldDir{ 1.0f }; ///< linear part of index -> world, for view vectors
  glm::mat3 normalToWorld{ 1.0f };   ///< maps a physical-unit gradient to a world normal
};

/// Builds the index-space camera. All products and the inverse are formed in double
/// before rounding to float: index space stays near the origin however far the data
/// lies from the world origin, so float rays keep their precision.
inline Camera makeCamera(const glm::dmat4& indexToWorld, const glm::dmat4& worldToClip, const glm::dvec3& eyeWorld,
  bool parallel, glm::vec3 spacing)
{
  Camera c;
  const glm::dmat4 indexToClip = worldToClip * indexToWorld;
  c.indexToClip = glm::mat4(indexToClip);
  c.clipToIndex = glm::mat4(glm::inverse(indexToClip));
  c.eye = glm::vec3(glm::dvec3(glm::inverse(indexToWorld) * glm::dvec4(eyeWorld, 1.0)));
  c.parallel = parallel;
  const glm::dmat3 L(indexToWorld);
  c.indexToWorldDir = glm::mat3(L);
  // The volume's gradient is per unit of spacing; index -> physical is diag(1/spacing),
  // so a world normal is L^-T diag(spacing) g.
  const glm::dmat3 S(glm::dvec3(spacing.x, 0, 0), glm::dvec3(0, spacing.y, 0), glm::dvec3(0, 0, spacing.z));
  c.normalToWorld = glm::mat3(glm::transpose(glm::inverse(L)) * S);
  return c;
}

struct FrameParams
{
  int width = 0, height = 0;
  Camera camera;
  double isovalue = 0.0;
  TraversalSettings settings;
  ShadingParams shading;
  bool fullFrame = true;               ///< every ray by full traversal this frame
  const float* opaqueDepth = nullptr;  ///< window depth of opaque geometry per pixel, or null
};

/// Per-pixel outputs. Pixel (x, y) is at index x + width * y, y = 0 the bottom row
/// (OpenGL's convention). predictionIn is only read, predictionOut only written: the two
/// halves of the double buffer.
struct FrameBuffers
{
  const float* predictionIn = nullptr;
  float* predictionOut = nullptr;
  uint8_t* rgba = nullptr;       ///< 4 bytes per pixel, alpha 0 where the surface is missed
  float* depth = nullptr;        ///< window depth in [0, 1], 1 where missed
  uint8_t* traversal = nullptr;  ///< optional: the TraversalKind each pixel used
};

struct PixelResult
{
  TraversalKind kind = TraversalKind::None;
  bool hit = false;
  TraversalCounters counters;
};

/// The primary ray of pixel (x, y) and its visible span: from the near plane (or the
/// eye, t >= 0) to the far plane or the opaque depth at the pixel, clipped to the box.
struct PixelRay
{
  Ray ray;
  Interval span;
};

PBVR_HOSTDEV inline glm::vec3 unproject(const glm::mat4& clipToIndex, float ndcX, float ndcY, float ndcZ)
{
  const glm::vec4 h = clipToIndex * glm::vec4(ndcX, ndcY, ndcZ, 1.0f);
  return glm::vec3(h) / h.w;
}

PBVR_HOSTDEV inline PixelRay makePixelRay(const FrameParams& p, glm::ivec3 dims, int x, int y)
{
  const float nx = 2.0f * (float(x) + 0.5f) / float(p.width) - 1.0f;
  const float ny = 2.0f * (float(y) + 0.5f) / float(p.height) - 1.0f;
  const glm::vec3 pn = unproject(p.camera.clipToIndex, nx, ny, -1.0f);
  const glm::vec3 pf = unproject(p.camera.clipToIndex, nx, ny, 1.0f);
  PixelRay r;
  r.ray.dir = glm::normalize(pf - pn);
  // Rays start at the eye (or the camera plane for parallel projection), not at the
  // near plane, so a pixel's t does not jump when the clipping range is reset.
  const glm::vec3& e = p.camera.eye;
  r.ray.origin = p.camera.parallel ? pn + glm::dot(e - pn, r.ray.dir) * r.ray.dir : e;
  float tNear = fmaxf(0.0f, glm::dot(pn - r.ray.origin, r.ray.dir));
  float tFar = glm::dot(pf - r.ray.origin, r.ray.dir);
  if (p.opaqueDepth)
  {
    const float z = p.opaqueDepth[int64_t(y) * p.width + x];
    if (z < 1.0f)
      tFar = fminf(tFar, glm::dot(unproject(p.camera.clipToIndex, nx, ny, 2.0f * z - 1.0f) - r.ray.origin, r.ray.dir));
  }
  r.span = intersectBox(r.ray, glm::vec3(0.0f), glm::vec3(dims - 1), tNear, tFar);
  return r;
}

/// Algorithm 1 for pixel (x, y).
template <class V>
PBVR_HOSTDEV PixelResult renderPixel(
  const V& vol, const BrickGrid& grid, const FrameParams& p, const FrameBuffers& out, int x, int y)
{
  using Real = typename V::Real;
  const int64_t i = int64_t(y) * p.width + x;
  const PixelRay pr = makePixelRay(p, vol.dims, x, y);
  const float predicted = p.fullFrame || !out.predictionIn ? kNoInfo : out.predictionIn[i];
  PixelResult res;
  res.kind = chooseTraversal(predictionState(predicted), !pr.span.empty(), p.fullFrame);
  if (p.settings.sparseOnly && res.kind != TraversalKind::None)
    res.kind = TraversalKind::Sparse;

  const Real iso = Real(p.isovalue);
  const TraversalSettings& s = p.settings;
  TraversalResult hit;
  switch (res.kind)
  {
    case TraversalKind::Full:
      hit = fullTraversal(vol, pr.ray, pr.span, iso, s.intersectionMode, res.counters, &grid);
      break;
    case TraversalKind::Sparse:
      hit = sparseTraversal(vol, grid, pr.ray, pr.span, iso, s.refinementIterations, res.counters);
      break;
    case TraversalKind::Local:
      hit = localTraversal(vol, grid, pr.ray, pr.span, predicted, iso, s.refinementIterations, res.counters);
      break;
    default: break;
  }
  res.hit = hit.hit;

  if (out.traversal)
    out.traversal[i] = uint8_t(res.kind);
  if (out.predictionOut)
    out.predictionOut[i] = hit.hit ? hit.t : (pr.span.empty() ? kMissBox : kHitBoxMissSurface);

  uint8_t* rgba = out.rgba ? out.rgba + 4 * i : nullptr;
  if (!hit.hit)
  {
    if (rgba)
      rgba[0] = rgba[1] = rgba[2] = rgba[3] = 0;
    if (out.depth)
      out.depth[i] = 1.0f;
    return res;
  }

  const glm::vec3 pos = pr.ray.at(hit.t);
  const glm::vec3 view = glm::normalize(p.camera.indexToWorldDir * pr.ray.dir);
  glm::vec<3, Real> g = vol.gradient(pos, s.normalOrder);
  res.counters.samples += uint32_t(V::gradientSamples(s.normalOrder));
  // Scale before rounding to float: a double field's gradient may exceed float's range.
  const Real gmax = glm::max(fabs(g.x), glm::max(fabs(g.y), fabs(g.z)));
  glm::vec3 n = gmax > Real(0) ? p.camera.normalToWorld * glm::vec3(g / gmax) : -view;
  const float nlen = glm::length(n);
  n = nlen > 0.0f ? n / nlen : -view; // a flat field (plateau) faces the eye
  if (rgba)
  {
    const glm::vec3 c = phongShade(p.shading, n, -view);
    for (int k = 0; k < 3; ++k)
      rgba[k] = uint8_t(c[k] * 255.0f + 0.5f);
    rgba[3] = 255;
  }
  if (out.depth)
  {
    const glm::vec4 clip = p.camera.indexToClip * glm::vec4(pos, 1.0f);
    out.depth[i] = clampf(0.5f * (clip.z / clip.w) + 0.5f, 0.0f, 1.0f);
  }
  return res;
}

} // namespace pbvr
