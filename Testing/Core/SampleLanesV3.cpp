// Compiled for x86-64-v3 (Testing/Core/CMakeLists.txt), where VolumeView::sample reads a
// cell's corners in vector registers (sampleLanes). Only plain functions leave this file:
// the executable's other file, built for the baseline, must not use the core's inline
// functions, or the linker could keep this file's AVX2 copy of them for both.
#include "SampleLanes.h"

#include "TestFields.h"

#include "pbvr/Frame.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#if !PBVR_SAMPLE_LANES
#error "this file must be compiled with AVX2 and FMA"
#endif

namespace
{

using namespace pbvr;

// Values over T's whole range (a float's within +-1e6), at points inside, on the faces and
// edges, outside the box, and NaN: sampleLanes against sampleScalar and gradientLanes
// against gradientScalar<2>, to the bit.
template <class T>
LanesCheck check(glm::ivec3 dims, int64_t xStride, unsigned seed)
{
  std::mt19937 rng(seed);
  const int64_t n = int64_t(dims.x) * dims.y * dims.z;
  // Every element random; the volume's values are every xStride-th (`values`, packed).
  std::vector<T> data(size_t(n * xStride)), values(static_cast<size_t>(n));
  for (T& v : data)
  {
    if constexpr (std::is_floating_point_v<T>)
      v = std::uniform_real_distribution<T>(-1e6f, 1e6f)(rng);
    else
      v = T(std::uniform_int_distribution<long long>(std::numeric_limits<T>::lowest(), std::numeric_limits<T>::max())(rng));
  }
  for (int64_t i = 0; i < n; ++i)
    values[size_t(i)] = data[size_t(i * xStride)];
  VolumeDesc d = test::describe(data, dims, { 0.7f, 1.3f, 2.1f });
  d.strides = { xStride, xStride * dims.x, xStride * dims.x * dims.y };
  const VolumeView<T> vol(d);
  const glm::vec3 hi(dims - 1);
  const double range = std::is_floating_point_v<T> ? 2e6 : double(std::numeric_limits<T>::max()) - double(std::numeric_limits<T>::lowest());
  std::uniform_real_distribution<float> u(-0.25f, 1.25f);
  LanesCheck r;
  for (int k = 0; k < 20000; ++k)
  {
    glm::vec3 p(u(rng) * hi.x, u(rng) * hi.y, u(rng) * hi.z);
    if (k % 7 == 0) // on a voxel, a face or an edge of the box
      p = glm::round(p);
    if (k % 101 == 0)
      p[k % 3] = std::numeric_limits<float>::quiet_NaN();
    const float a = vol.sample(p), b = vol.sampleScalar(p);
    ++r.points;
    r.lanes += vol.cornerSteps.x == 1;
    r.mismatches += std::memcmp(&a, &b, sizeof a) != 0;
    // sampleScalar reads its corners as sampleLanes does (cellCorners); both against the
    // weighted sum of the 8 voxels, read here one by one.
    r.offReference += !(std::fabs(double(a) - test::referenceTrilinear(values, dims, glm::dvec3(p))) <= 1e-5 * range);
    const glm::vec3 g = vol.template gradientOf<2>(p), h = vol.template gradientScalar<2>(p);
    const bool inside = vol.template insideFaces<1>(p);
    r.gradients += inside;
    r.gradientLanes += inside && vol.cornerSteps.x == 1;
    r.gradientMismatches += std::memcmp(&g, &h, sizeof g) != 0;
  }
  // Full traversal's cells: corners and range against the 8 voxels, read one by one (the
  // values are finite, where the range is specified).
  const glm::ivec3 cells = vol.cellCount();
  std::mt19937 cellRng(seed + 100);
  for (int k = 0; k < 4000; ++k)
  {
    glm::ivec3 c;
    for (int a = 0; a < 3; ++a)
      c[a] = std::uniform_int_distribution<int>(0, cells[a] - 1)(cellRng);
    float v[8], lo, hi;
    vol.cellCorners(c, v, lo, hi);
    float refLo = 0.0f, refHi = 0.0f;
    bool same = true;
    for (int i = 0; i < 8; ++i)
    {
      const glm::ivec3 q = glm::min(c + glm::ivec3(i & 1, (i >> 1) & 1, (i >> 2) & 1), dims - 1);
      const float x = float(values[size_t(q.x + int64_t(dims.x) * (q.y + int64_t(dims.y) * q.z))]);
      refLo = i == 0 ? x : std::min(refLo, x);
      refHi = i == 0 ? x : std::max(refHi, x);
      same = same && v[i] == x;
    }
    ++r.cells;
    r.rangeMismatches += !(same && lo == refLo && hi == refHi);
  }
  return r;
}

} // namespace

LanesCheck sampleLanesAgainstScalar(int type, bool packed)
{
  const glm::ivec3 dims(17, 12, 10);
  const int64_t xs = packed ? 1 : 2;
  switch (type)
  {
    case 0: return check<int8_t>(dims, xs, 1);
    case 1: return check<uint8_t>(dims, xs, 2);
    case 2: return check<int16_t>(dims, xs, 3);
    case 3: return check<uint16_t>(dims, xs, 4);
    case 4: return check<int32_t>(dims, xs, 5);
    default: return check<float>(dims, xs, 6);
  }
}

LanesCheck sampleLanesOnThinVolume()
{
  // One voxel thick in y and z: their corner steps are 0 (the cell repeats its voxel).
  return check<int16_t>(glm::ivec3(9, 1, 1), 1, 7);
}

NeighbourCheck neighbourLanesAgainstLoop()
{
  using namespace pbvr;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  NeighbourCheck r;
  // Screens of 3 to 40 pixels a side: the row reads must stay on the screen at its edges.
  for (const glm::ivec2 size : { glm::ivec2(3, 3), glm::ivec2(4, 3), glm::ivec2(9, 7), glm::ivec2(40, 31) })
    for (int screen = 0; screen < 60; ++screen)
    {
      // Hits of a few depths (ties), misses' states, NaN.
      std::vector<float> t(size_t(size.x) * size_t(size.y));
      for (float& v : t)
      {
        const float c = u(rng);
        v = c < 0.1f ? kHitBoxMissSurface
          : c < 0.15f ? kMissBox
          : c < 0.2f ? kNoInfo
          : c < 0.23f ? std::numeric_limits<float>::quiet_NaN()
          : c < 0.4f ? float(int(u(rng) * 4.0f)) * 2.5f
          : u(rng) * 20.0f;
      }
      int64_t step[8];
      starSteps(size.x, step);
      for (int y = 1; y < size.y - 1; ++y)
        for (int x = 1; x < size.x - 1; ++x)
        {
          const int64_t i = int64_t(y) * size.x + x;
          // Some own depths put nearer (own - 1) or the line's edge (2 own - 1) on the
          // hits' grid of 2.5, where < and <= differ.
          const float c = u(rng);
          const float own = c < 0.2f ? kFar
            : c < 0.4f ? float(int(u(rng) * 4.0f)) * 2.5f + kNeighbourNearerVoxels
            : c < 0.6f ? (float(int(u(rng) * 8.0f)) * 2.5f + kNeighbourNearerVoxels) * 0.5f
            : u(rng) * 22.0f;
          const float nearer = own - kNeighbourNearerVoxels, edge = 2.0f * own - kNeighbourNearerVoxels;
          float tn[8];
          for (int k = 0; k < 8; ++k)
            tn[k] = t[size_t(i + step[k])];
          const float loop = nearestNearerNeighbour(tn, nearer, edge);
          const float lanes = nearestNearerNeighbourLanes(t.data(), i, size.x, nearer, edge);
          float nearestHit = kFar;
          for (const float v : tn)
            nearestHit = v >= 0.0f && v < nearer && v < nearestHit ? v : nearestHit;
          ++r.checked;
          r.found += loop < kFar;
          r.lineExcluded += loop != nearestHit;
          r.mismatches += std::memcmp(&loop, &lanes, sizeof loop) != 0;
        }
    }
  return r;
}
