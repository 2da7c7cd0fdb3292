// Shared helpers of the core tests: analytic fields sampled on grids, volume
// descriptions, and cameras built the way the mapper builds them (world -> clip from a
// look-at and a projection, index -> world from origin and spacing).
#pragma once

#include "pbvr/Renderer.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

namespace pbvr::test
{

/// Samples f at every voxel (index-space point (i, j, k)) into a packed vector of T.
template <class T, class F>
std::vector<T> sampleGrid(glm::ivec3 dims, F&& f)
{
  std::vector<T> v(size_t(dims.x) * dims.y * dims.z);
  size_t n = 0;
  for (int k = 0; k < dims.z; ++k)
    for (int j = 0; j < dims.y; ++j)
      for (int i = 0; i < dims.x; ++i)
        v[n++] = T(f(glm::dvec3(i, j, k)));
  return v;
}

template <class T>
constexpr ScalarType scalarTypeOf();
template <> constexpr ScalarType scalarTypeOf<int8_t>() { return ScalarType::Int8; }
template <> constexpr ScalarType scalarTypeOf<uint8_t>() { return ScalarType::UInt8; }
template <> constexpr ScalarType scalarTypeOf<int16_t>() { return ScalarType::Int16; }
template <> constexpr ScalarType scalarTypeOf<uint16_t>() { return ScalarType::UInt16; }
template <> constexpr ScalarType scalarTypeOf<int32_t>() { return ScalarType::Int32; }
template <> constexpr ScalarType scalarTypeOf<uint32_t>() { return ScalarType::UInt32; }
template <> constexpr ScalarType scalarTypeOf<float>() { return ScalarType::Float32; }
template <> constexpr ScalarType scalarTypeOf<double>() { return ScalarType::Float64; }

template <class T>
VolumeDesc describe(const std::vector<T>& data, glm::ivec3 dims, glm::vec3 spacing = glm::vec3(1.0f))
{
  VolumeDesc d;
  d.type = scalarTypeOf<T>();
  d.data = data.data();
  d.dims = dims;
  d.spacing = spacing;
  return d;
}

/// Trilinear interpolation written from its definition, the weighted sum of the 8 voxels
/// around p, in double with clamp addressing (p is clamped to [0, n-1] first): the
/// independent reference for VolumeView::sample and for roots of the interpolant.
template <class T>
double referenceTrilinear(const std::vector<T>& v, glm::ivec3 dims, glm::dvec3 p)
{
  int i0[3], i1[3];
  double f[3];
  for (int a = 0; a < 3; ++a)
  {
    const double q = std::fmin(std::fmax(p[a], 0.0), double(dims[a] - 1));
    i0[a] = std::min(int(std::floor(q)), std::max(dims[a] - 2, 0));
    i1[a] = std::min(i0[a] + 1, dims[a] - 1);
    f[a] = q - i0[a];
  }
  double s = 0.0;
  for (int c = 0; c < 8; ++c)
  {
    const int bx = c & 1, by = (c >> 1) & 1, bz = (c >> 2) & 1;
    const double w = (bx ? f[0] : 1.0 - f[0]) * (by ? f[1] : 1.0 - f[1]) * (bz ? f[2] : 1.0 - f[2]);
    const size_t x = size_t(bx ? i1[0] : i0[0]), y = size_t(by ? i1[1] : i0[1]), z = size_t(bz ? i1[2] : i0[2]);
    s += w * double(v[x + size_t(dims.x) * (y + size_t(dims.y) * z)]);
  }
  return s;
}

/// Distance from a centre: the sphere of radius R is the isosurface f = R.
struct SphereField
{
  glm::dvec3 centre;
  double operator()(glm::dvec3 p) const { return glm::length(p - centre); }
};

/// Torus around the z axis through `centre`: iso R_minor about a ring of radius R_major.
struct TorusField
{
  glm::dvec3 centre;
  double major;
  double operator()(glm::dvec3 p) const
  {
    const glm::dvec3 q = p - centre;
    const double ring = std::sqrt(q.x * q.x + q.y * q.y) - major;
    return std::sqrt(ring * ring + q.z * q.z);
  }
};

/// A torus with ripples on it, for a 48 x 44 x 40 volume: thin parts and several crossings
/// per ray, so that the full, sparse, local and cell-by-cell searches, the cubic solve and
/// refinement all run.
struct RippledTorusField
{
  glm::dvec3 centre{ 23.5, 21.5, 19.5 };
  double operator()(glm::dvec3 p) const
  {
    return TorusField{ centre, 13.0 }(p) + 1.5 * std::sin(0.9 * p.x) * std::cos(0.7 * p.y + 0.3 * p.z);
  }
};

/// A linear ramp g . p + c: its trilinear interpolant is exact, so is every hit.
struct RampField
{
  glm::dvec3 g;
  double c;
  double operator()(glm::dvec3 p) const { return glm::dot(g, p) + c; }
};

/// First t >= 0 where the ray meets the sphere |p - c| = R, or -1.
inline double raySphere(const Ray& r, glm::dvec3 c, double R)
{
  const glm::dvec3 o = glm::dvec3(r.origin) - c, d = glm::dvec3(r.dir);
  const double b = glm::dot(o, d), cc = glm::dot(o, o) - R * R, disc = b * b - cc;
  if (disc < 0.0)
    return -1.0;
  const double s = std::sqrt(disc);
  const double t0 = -b - s, t1 = -b + s;
  return t0 >= 0.0 ? t0 : (t1 >= 0.0 ? t1 : -1.0);
}

/// A frame request looking at `target` (world) from `eye`, perspective or parallel,
/// with index -> world = translate(origin) * scale(spacing).
inline FrameRequest lookAtRequest(const VolumeDesc& vol, glm::dvec3 eye, glm::dvec3 target, int width, int height,
  double iso, bool parallel = false, glm::dvec3 origin = glm::dvec3(0.0))
{
  FrameRequest r;
  r.volume = vol;
  r.indexToWorld = glm::scale(glm::translate(glm::dmat4(1.0), origin), glm::dvec3(vol.spacing));
  const glm::dvec3 forward = glm::normalize(target - eye);
  const glm::dvec3 up = std::abs(forward.y) > 0.99 ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0);
  const glm::dmat4 view = glm::lookAt(eye, target, up);
  const double dist = glm::length(eye - target);
  const double aspect = double(width) / double(height);
  // The parallel view frames the target as the 30-degree perspective view does.
  const double halfHeight = dist * std::tan(glm::radians(15.0));
  const glm::dmat4 proj = parallel
    ? glm::ortho(-halfHeight * aspect, halfHeight * aspect, -halfHeight, halfHeight, 0.1 * dist, 3.0 * dist)
    : glm::perspective(glm::radians(30.0), aspect, 0.1 * dist, 3.0 * dist);
  r.worldToClip = proj * view;
  r.eyeWorld = eye;
  r.parallel = parallel;
  r.width = width;
  r.height = height;
  r.isovalue = iso;
  r.shading.lightCount = 1;
  r.shading.lights[0].direction = glm::vec3(glm::normalize(eye - target)); // a headlight
  return r;
}

/// Eye position on a circle of radius `dist` around `target` in the x-z plane.
inline glm::dvec3 orbitEye(glm::dvec3 target, double dist, double degrees)
{
  const double a = glm::radians(degrees);
  return target + dist * glm::dvec3(std::sin(a), 0.15, std::cos(a));
}

/// What a predicted frame's hit may be off by, in voxels: the sparse or local step that
/// bracketed it (at most 1/kappaMin), halved by each bisection; the final linear solve
/// stays inside that bracket, and so does the root.
inline double refinedBracket(const TraversalSettings& s)
{
  return double(s.largestStep()) / double(1 << s.refinementIterations);
}

} // namespace pbvr::test
