// One fuzz case of the core, decoded from a byte string: a random small volume (any
// native type, smooth, noisy, plateau or constant values, NaN and +-Inf in float
// types), spacing (1e-3 to 1e3 per axis, either sign), direction (rotations, flips),
// origin (up to 1e7), isovalue (a voxel's value, the range's ends, outside it, between),
// settings (every traversal setting over its range), camera (perspective or parallel,
// inside or outside the volume, near and far planes anywhere) and image size (1 to 40),
// then a short sequence of frames with small, zero and huge turns, isovalue changes and
// resizes, rendered interactively (isovalue changes previewed, a ray per square of 1 to 3
// pixels) or not. The same case runs under googletest (FuzzTest.cpp, seeded) and
// libFuzzer (FuzzTarget.cpp).
//
// Invariants checked on every frame:
//  - the frame renders (Status::Ok) and is valid (frameViolations: depth finite in
//    [0, 1] and 1 exactly where missed, alpha 0/255 with the prediction's hit, flags
//    otherwise, statistics accounting for every pixel);
//  - no hit lies nearer than the ray's box entry, or beyond its exit (the visible span);
//  - after the sequence, a still frame of the last camera is bitwise equal to a fresh
//    full render of it: predicted history never leaks into a full frame.
#pragma once

#include "FrameChecks.h"

#include <glm/gtc/matrix_transform.hpp>

#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace pbvr::fuzz
{

using test::Frame;
using test::frameViolations;
using test::renderOnce;
using test::renderWith;

/// Reads the case's parameters from the bytes; past their end every read is zero.
class ByteSource
{
public:
  ByteSource(const uint8_t* data, size_t size)
    : data_(data)
    , size_(size)
  {
  }
  uint32_t u32()
  {
    uint32_t v = 0;
    for (int k = 0; k < 4; ++k)
      v = (v << 8) | (pos_ < size_ ? data_[pos_++] : 0u);
    return v;
  }
  uint8_t u8() { return pos_ < size_ ? data_[pos_++] : 0u; }
  double unit() { return u32() / 4294967296.0; }               ///< [0, 1)
  double range(double lo, double hi) { return lo + (hi - lo) * unit(); }
  int pick(int n) { return int(u8() % uint8_t(n)); }              ///< [0, n), n <= 256

private:
  const uint8_t* data_;
  size_t size_, pos_ = 0;
};

template <class T>
T clampToType(double v)
{
  if (std::is_floating_point<T>::value)
    return T(v);
  const double lo = double(std::numeric_limits<T>::lowest()), hi = double(std::numeric_limits<T>::max());
  return T(std::fmin(std::fmax(std::round(v), lo), hi));
}

struct Volume
{
  ScalarType type;
  glm::ivec3 dims;
  std::vector<uint8_t> bytes; ///< the native values
  std::vector<double> values; ///< the same values as double
};

template <class T>
void fill(Volume& v, ByteSource& in, std::mt19937& rng)
{
  const size_t n = size_t(v.dims.x) * v.dims.y * v.dims.z;
  const int kind = in.pick(5); // sphere, ramp, noise, plateau, constant
  const double amplitude = std::is_floating_point<T>::value ? std::pow(10.0, in.range(-3.0, 30.0))
                                                            : double(std::numeric_limits<T>::max()) * in.range(0.01, 1.0);
  const double offset = std::is_signed<T>::value ? -0.5 * amplitude : 0.0;
  const glm::dvec3 c = glm::dvec3(v.dims - 1) * glm::dvec3(in.unit(), in.unit(), in.unit());
  const glm::dvec3 g = glm::normalize(glm::dvec3(in.range(-1, 1), in.range(-1, 1), in.range(-1, 1)) + 1e-9);
  const double nonFinite = std::is_floating_point<T>::value && in.pick(3) == 0 ? 0.05 : 0.0;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  v.bytes.resize(n * sizeof(T));
  v.values.resize(n);
  const double diag = std::max(1.0, glm::length(glm::dvec3(v.dims - 1)));
  size_t i = 0;
  for (int z = 0; z < v.dims.z; ++z)
    for (int y = 0; y < v.dims.y; ++y)
      for (int x = 0; x < v.dims.x; ++x, ++i)
      {
        const glm::dvec3 p(x, y, z);
        double s = 0.0; // in [0, 1]
        switch (kind)
        {
          case 0: s = glm::length(p - c) / diag; break;
          case 1: s = 0.5 + 0.5 * glm::dot(p - c, g) / diag; break;
          case 2: s = u(rng); break;
          case 3: s = glm::length(p - c) < 0.3 * diag ? 0.75 : 0.25; break;
          default: s = 0.5; break;
        }
        T t = clampToType<T>(offset + amplitude * s);
        if (nonFinite > 0.0 && u(rng) < nonFinite)
        {
          const double which = u(rng);
          t = T(which < 0.4 ? std::numeric_limits<double>::quiet_NaN()
                            : (which < 0.7 ? std::numeric_limits<double>::infinity()
                                           : -std::numeric_limits<double>::infinity()));
        }
        std::memcpy(v.bytes.data() + i * sizeof(T), &t, sizeof(T));
        v.values[i] = double(t);
      }
}

inline Volume makeVolume(ByteSource& in, std::mt19937& rng)
{
  Volume v;
  v.type = ScalarType(in.pick(8));
  for (int a = 0; a < 3; ++a)
    v.dims[a] = in.pick(4) == 0 ? 1 + in.pick(2) : 1 + in.pick(20);
  switch (v.type)
  {
    case ScalarType::Int8: fill<int8_t>(v, in, rng); break;
    case ScalarType::UInt8: fill<uint8_t>(v, in, rng); break;
    case ScalarType::Int16: fill<int16_t>(v, in, rng); break;
    case ScalarType::UInt16: fill<uint16_t>(v, in, rng); break;
    case ScalarType::Int32: fill<int32_t>(v, in, rng); break;
    case ScalarType::UInt32: fill<uint32_t>(v, in, rng); break;
    case ScalarType::Float32: fill<float>(v, in, rng); break;
    case ScalarType::Float64: fill<double>(v, in, rng); break;
  }
  return v;
}

inline double chooseIsovalue(ByteSource& in, const Volume& v)
{
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double x : v.values)
    if (std::isfinite(x))
      lo = std::min(lo, x), hi = std::max(hi, x);
  if (!(lo <= hi))
    return in.range(-1.0, 1.0);
  switch (in.pick(6))
  {
    case 0: return lo;
    case 1: return hi;
    case 2: return hi + (hi - lo + 1.0) * in.range(0.001, 1.0);  // above the range
    case 3: return lo - (hi - lo + 1.0) * in.range(0.001, 1.0);  // below it
    case 4:
    {
      const double x = v.values[size_t(in.u32()) % v.values.size()];
      return std::isfinite(x) ? x : 0.5 * (lo + hi);
    }
    default: return lo + (hi - lo) * in.unit();
  }
}

/// What the cases exercised, summed over runs (to see that the fuzzing reaches deep).
struct Coverage
{
  uint64_t cases = 0, frames = 0, predicted = 0, hits = 0, pixels = 0, nonFinite = 0;
};

/// Runs the case; returns an empty string, or what failed.
inline std::string runCase(const uint8_t* data, size_t size, Coverage* coverage = nullptr)
{
  ByteSource in(data, size);
  std::mt19937 rng(in.u32());
  const Volume vol = makeVolume(in, rng);

  VolumeDesc desc;
  desc.type = vol.type;
  desc.data = vol.bytes.data();
  desc.dims = vol.dims;
  glm::dvec3 spacing;
  for (int a = 0; a < 3; ++a)
    spacing[a] = (in.pick(5) == 0 ? -1.0 : 1.0) * std::pow(10.0, in.pick(3) == 0 ? in.range(-3.0, 3.0) : 0.0);
  desc.spacing = glm::vec3(spacing);
  glm::dmat4 direction(1.0);
  if (in.pick(2))
    direction = glm::rotate(glm::dmat4(1.0), in.range(-3.2, 3.2),
      glm::normalize(glm::dvec3(in.range(-1, 1), in.range(-1, 1), in.range(-1, 1)) + 1e-9));
  if (in.pick(4) == 0)
    direction = direction * glm::scale(glm::dmat4(1.0), glm::dvec3(-1.0, 1.0, 1.0));
  const glm::dvec3 origin = in.pick(3) == 0
    ? glm::dvec3(in.range(-1e7, 1e7), in.range(-1e7, 1e7), in.range(-1e7, 1e7))
    : glm::dvec3(in.range(-10, 10), in.range(-10, 10), in.range(-10, 10));
  const glm::dmat4 indexToWorld =
    glm::translate(glm::dmat4(1.0), origin) * direction * glm::scale(glm::dmat4(1.0), glm::dvec3(desc.spacing));

  FrameRequest r;
  r.volume = desc;
  r.indexToWorld = indexToWorld;
  r.isovalue = chooseIsovalue(in, vol);
  TraversalSettings& s = r.settings;
  s.predictionEnabled = in.pick(5) != 0;
  s.fullRefreshInterval = 1 + in.pick(12);
  s.kappaMin = float(in.range(0.05, 1.0));
  s.kappaMax = s.kappaMin * float(in.range(1.0, 4.0));
  s.brickSize = 1 + in.pick(16);
  s.refinementIterations = in.pick(11);
  s.normalOrder = in.pick(2) ? 4 : 2;
  s.intersectionMode = in.pick(2) ? IntersectionMode::Exact : IntersectionMode::Linear;
  r.interactive = in.pick(2) != 0; // its isovalue changes are sparse previews
  r.previewSampleDistance = 1 + in.pick(3); // their squares
  r.shading.lightCount = in.pick(3);
  for (int k = 0; k < r.shading.lightCount; ++k)
    r.shading.lights[k].direction =
      glm::normalize(glm::vec3(float(in.range(-1, 1)), float(in.range(-1, 1)), float(in.range(-1, 1))) + 1e-6f);

  const glm::dvec3 centre = glm::dvec3(indexToWorld * glm::dvec4(glm::dvec3(vol.dims - 1) * 0.5, 1.0));
  const double worldDiag = std::max(1e-9, glm::length(glm::dvec3(indexToWorld * glm::dvec4(glm::dvec3(vol.dims - 1), 0.0))));
  const double dist = worldDiag * (in.pick(4) == 0 ? in.range(0.01, 0.5) : in.range(0.6, 6.0)) + 1e-6;
  const bool parallel = in.pick(3) == 0;
  const double fov = in.range(5.0, 100.0);
  const double nearF = in.pick(4) == 0 ? in.range(0.3, 1.2) : in.range(0.001, 0.2);
  const double farF = nearF + in.range(0.1, 10.0);
  double yaw = in.range(0.0, 360.0), pitch = in.range(-80.0, 80.0);
  int width = 1 + in.pick(40), height = 1 + in.pick(40);
  const int frames = 3 + in.pick(6);

  auto cameraFor = [&](FrameRequest& q) {
    const double a = glm::radians(yaw), b = glm::radians(pitch);
    const glm::dvec3 dir(std::cos(b) * std::sin(a), std::sin(b), std::cos(b) * std::cos(a));
    const glm::dvec3 eye = centre + dist * dir;
    const glm::dmat4 view = glm::lookAt(eye, centre, std::abs(dir.y) > 0.99 ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0));
    const double aspect = double(q.width) / double(q.height), half = dist * std::tan(glm::radians(0.5 * fov));
    q.worldToClip = (parallel ? glm::ortho(-half * aspect, half * aspect, -half, half, nearF * dist, farF * dist)
                              : glm::perspective(glm::radians(fov), aspect, nearF * dist, farF * dist)) *
      view;
    q.eyeWorld = eye;
    q.parallel = parallel;
  };

  if (coverage)
  {
    coverage->cases += 1;
    coverage->nonFinite += std::any_of(vol.values.begin(), vol.values.end(), [](double x) { return !std::isfinite(x); });
  }
  std::ostringstream why;
  CpuRenderer cpu;
  VolumeBricks bricks;
  View view;
  for (int f = 0; f < frames; ++f)
  {
    if (f > 0)
    {
      switch (in.pick(8))
      {
        case 0: break;                                              // no turn
        case 1: yaw += in.range(30.0, 180.0); break;                // a huge turn
        case 2: r.isovalue = chooseIsovalue(in, vol); break;        // a new isovalue
        case 3: width = 1 + in.pick(40), height = 1 + in.pick(40); break; // a resize
        default: yaw += in.range(-3.0, 3.0), pitch = std::fmax(-85.0, std::fmin(85.0, pitch + in.range(-2.0, 2.0)));
      }
    }
    r.width = width;
    r.height = height;
    cameraFor(r);
    const Frame fr = renderWith(cpu, bricks, view, r);
    if (coverage)
    {
      coverage->frames += 1;
      coverage->predicted += fr.stats.kind == FrameKind::Predicted;
      coverage->hits += fr.stats.hits;
      coverage->pixels += uint64_t(r.width) * uint64_t(r.height);
    }
    if (fr.status != Status::Ok)
    {
      why << "frame " << f << ": status " << statusMessage(fr.status);
      return why.str();
    }
    if (const int bad = frameViolations(fr))
    {
      why << "frame " << f << " (" << toString(fr.stats.kind) << "): " << bad << " invariant violations";
      return why.str();
    }
    // No hit outside the ray's visible span: never nearer than the box entry. A preview's
    // square holds the hit of its first pixel's ray.
    const int k = fr.stats.kind == FrameKind::SparsePreview ? r.previewSampleDistance : 1;
    if (fr.stats.sampleDistance != k)
    {
      why << "frame " << f << ": sample distance " << fr.stats.sampleDistance << ", not " << k;
      return why.str();
    }
    FrameParams p;
    p.width = r.width;
    p.height = r.height;
    p.camera = cameraOf(r);
    for (int y = 0; y < r.height; ++y)
      for (int x = 0; x < r.width; ++x)
      {
        const size_t i = size_t(y) * r.width + x;
        if (!fr.hit(i))
          continue;
        // The frame's rays may come from the x86-64-v3 copy of the code (CpuCode), whose
        // fused multiply-adds round otherwise than this file's code: a ray that grazes the
        // box can enter it there and miss it here. The box is widened by that rounding.
        const PixelRay pr = viewRay(p, x - x % k, y - y % k);
        const float e = 1e-4f * (1.0f + float(std::max({ vol.dims.x, vol.dims.y, vol.dims.z })));
        const Interval span = intersectBox(pr.ray, glm::vec3(-e), glm::vec3(vol.dims - 1) + e, pr.span.t0, pr.span.t1);
        const float tol = 1e-4f * (1.0f + std::fabs(span.t0) + std::fabs(span.t1));
        if (span.empty() || fr.t[i] < span.t0 - tol || fr.t[i] > span.t1 + tol)
        {
          why << "frame " << f << " (" << toString(fr.stats.kind) << "), pixel " << x << "," << y << ": hit t "
              << fr.t[i] << " outside its span [" << span.t0 << ", " << span.t1 << "]";
          return why.str();
        }
      }
  }
  // A still frame after the sequence equals a fresh full render of the same camera.
  const Frame still = renderWith(cpu, bricks, view, r);
  const Frame fresh = renderOnce(r);
  if (still.stats.kind == FrameKind::Predicted)
    return "the repeated camera gave a predicted frame, not a still one";
  if (still.rgba != fresh.rgba || still.depth != fresh.depth || still.t != fresh.t)
    return std::string("the still frame (") + toString(still.stats.kind) + ") differs from a fresh full render";
  return {};
}

} // namespace pbvr::fuzz
