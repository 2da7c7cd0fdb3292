// Volume access (Appendix A): trilinear sampling, clamp addressing, corner order,
// strided views, 64-bit offsets, and native scalar types against their float copies.
#include "TestFields.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <type_traits>

namespace pbvr
{
namespace
{

std::vector<float> randomValues(size_t n, unsigned seed)
{
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-10.0f, 10.0f);
  std::vector<float> v(n);
  for (float& x : v)
    x = u(rng);
  return v;
}

TEST(Volume, TrilinearMatchesWeightedSumAtRandomPoints)
{
  const glm::ivec3 dims(6, 5, 4);
  const std::vector<float> v = randomValues(size_t(dims.x) * dims.y * dims.z, 1);
  const VolumeView<float> vol(test::describe(v, dims));
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> ux(0.0f, 5.0f), uy(0.0f, 4.0f), uz(0.0f, 3.0f);
  double maxErr = 0.0;
  for (int n = 0; n < 5000; ++n)
  {
    const glm::vec3 p(ux(rng), uy(rng), uz(rng));
    const double ref = test::referenceTrilinear(v, dims, glm::dvec3(p));
    const double err = std::abs(double(vol.sample(p)) - ref);
    maxErr = std::max(maxErr, err);
    // Values are O(10); float interpolation loses a few ulps of that.
    ASSERT_LE(err, 2e-5) << "p = " << p.x << " " << p.y << " " << p.z;
  }
  // Voxel positions return the voxel (weights 0 and 1; a + (b - a) * 1 may be off by an ulp).
  for (int k = 0; k < dims.z; ++k)
    for (int j = 0; j < dims.y; ++j)
      for (int i = 0; i < dims.x; ++i)
        EXPECT_NEAR(vol.sample(glm::vec3(i, j, k)), v[size_t(i) + dims.x * (j + size_t(dims.y) * k)], 1e-5);
  std::printf("[ trilinear ] 5000 random points, max |sample - reference| = %.3g\n", maxErr);
}

TEST(Volume, ClampAddressingGivesTheEdgeValueOutsideTheBox)
{
  const glm::ivec3 dims(5, 4, 6);
  const std::vector<float> v = randomValues(size_t(dims.x) * dims.y * dims.z, 3);
  const VolumeView<float> vol(test::describe(v, dims));
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-20.0f, 25.0f);
  for (int n = 0; n < 3000; ++n)
  {
    const glm::vec3 p(u(rng), u(rng), u(rng));
    const glm::vec3 q = glm::clamp(p, glm::vec3(0.0f), glm::vec3(dims - 1));
    // The edge value: the sample at the nearest point of the box, by the reference.
    EXPECT_NEAR(vol.sample(p), test::referenceTrilinear(v, dims, glm::dvec3(q)), 2e-5);
    EXPECT_EQ(vol.sample(p), vol.sample(q));
  }
  // Far outside, beyond any corner, is the corner voxel itself.
  EXPECT_EQ(vol.sample(glm::vec3(-1e30f)), v.front());
  EXPECT_NEAR(vol.sample(glm::vec3(1e30f)), v.back(), 1e-5);
  // A NaN coordinate must not address memory outside the volume (clamps to 0).
  EXPECT_TRUE(std::isfinite(vol.sample(glm::vec3(std::nanf(""), 1.0f, 1.0f))));
}

TEST(Volume, AxesOfOneVoxelSampleTheRemainingAxes)
{
  // Each axis of one voxel in turn, and all three: the field is constant along it.
  const glm::ivec3 cases[] = { { 1, 4, 5 }, { 4, 1, 5 }, { 4, 5, 1 }, { 1, 1, 6 }, { 1, 1, 1 } };
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-2.0f, 8.0f);
  for (const glm::ivec3 dims : cases)
  {
    const std::vector<float> v = randomValues(size_t(dims.x) * dims.y * dims.z, 6);
    const VolumeView<float> vol(test::describe(v, dims));
    EXPECT_EQ(vol.cellCount(), glm::max(dims - 1, glm::ivec3(1)));
    for (int n = 0; n < 500; ++n)
    {
      const glm::vec3 p(u(rng), u(rng), u(rng));
      const float s = vol.sample(p);
      ASSERT_TRUE(std::isfinite(s));
      EXPECT_NEAR(s, test::referenceTrilinear(v, dims, glm::dvec3(p)), 2e-5)
        << "dims " << dims.x << "x" << dims.y << "x" << dims.z;
    }
    if (dims == glm::ivec3(1))
      EXPECT_EQ(vol.sample(glm::vec3(0.3f, -4.0f, 7.0f)), v[0]);
  }
}

TEST(Volume, CellCornersOrderIsXPlusTwoYPlusFourZ)
{
  // f = i + 10 j + 100 k: each corner value names its voxel.
  const glm::ivec3 dims(4, 3, 5);
  const auto v = test::sampleGrid<float>(dims, [](glm::dvec3 p) { return p.x + 10.0 * p.y + 100.0 * p.z; });
  const VolumeView<float> vol(test::describe(v, dims));
  for (int k = 0; k < dims.z - 1; ++k)
    for (int j = 0; j < dims.y - 1; ++j)
      for (int i = 0; i < dims.x - 1; ++i)
      {
        float c[8];
        vol.cellCorners({ i, j, k }, c);
        for (int n = 0; n < 8; ++n)
          EXPECT_EQ(c[n], float((i + (n & 1)) + 10 * (j + ((n >> 1) & 1)) + 100 * (k + ((n >> 2) & 1))));
      }
  // On an axis of one voxel the "+1" corner is the same voxel (clamped).
  const glm::ivec3 flat(3, 1, 2);
  const auto w = test::sampleGrid<float>(flat, [](glm::dvec3 p) { return p.x + 10.0 * p.y + 100.0 * p.z; });
  const VolumeView<float> fv(test::describe(w, flat));
  float c[8];
  fv.cellCorners({ 1, 0, 0 }, c);
  const float expected[8] = { 1, 2, 1, 2, 101, 102, 101, 102 };
  for (int n = 0; n < 8; ++n)
    EXPECT_EQ(c[n], expected[n]) << "corner " << n;
}

TEST(Volume, StridedComponentSamplesLikeItsPackedCopy)
{
  // Component 1 of a 2-component interleaved array, described by strides in elements.
  const glm::ivec3 dims(7, 5, 6);
  const size_t n = size_t(dims.x) * dims.y * dims.z;
  const std::vector<float> packed = randomValues(n, 7), other = randomValues(n, 8);
  std::vector<float> interleaved(2 * n);
  for (size_t i = 0; i < n; ++i)
  {
    interleaved[2 * i] = other[i];
    interleaved[2 * i + 1] = packed[i];
  }
  VolumeDesc d;
  d.type = ScalarType::Float32;
  d.data = interleaved.data() + 1;
  d.dims = dims;
  d.strides = { 2, 2 * dims.x, 2 * int64_t(dims.x) * dims.y };
  const VolumeView<float> strided(d), ref(test::describe(packed, dims));
  EXPECT_EQ(strided.strides, d.strides);
  EXPECT_EQ(ref.strides, glm::i64vec3(1, dims.x, int64_t(dims.x) * dims.y));
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(-1.0f, 7.0f);
  for (int k = 0; k < 3000; ++k)
  {
    const glm::vec3 p(u(rng), u(rng), u(rng));
    ASSERT_EQ(strided.sample(p), ref.sample(p));
    const glm::vec3 ga = strided.gradient(p, 4), gb = ref.gradient(p, 4);
    ASSERT_EQ(ga, gb);
  }
}

// The gradient is the central difference of trilinear samples (A.2). Away from the faces
// it is computed as one interpolation of corner differences per axis instead of from the
// samples; both ways must give the samples' difference up to rounding, for every native
// type, both orders, anisotropic spacing and points inside, near and outside the faces
// (where clamping takes the samples' own path). The tolerance is the float resolution of
// the samples' positions, not of the values: p + k e is rounded to float, which moves it
// by up to 2^-22 voxels where it crosses a power of two (the interpolation of
// differences works at p itself), so even a double volume agrees to about 1e-8 only.
template <class T>
void checkGradientIsTheSamplesDifference(const char* name, double range, double relTol)
{
  const glm::ivec3 dims(13, 11, 9);
  std::mt19937 rng(17 + sizeof(T));
  std::uniform_real_distribution<double> value(-range, range);
  std::vector<T> v(size_t(dims.x) * dims.y * dims.z);
  for (T& x : v)
    x = T(std::is_unsigned<T>::value ? std::fabs(value(rng)) : value(rng));
  VolumeDesc d = test::describe(v, dims);
  d.spacing = glm::vec3(0.5f, 2.0f, 1.25f);
  const VolumeView<T> vol(d);
  std::uniform_real_distribution<float> u(-1.5f, 13.5f);
  double worst = 0.0;
  int interior = 0;
  for (int n = 0; n < 4000; ++n)
  {
    const glm::vec3 p(u(rng), u(rng), u(rng) * 0.7f);
    for (const int order : { 2, 4 })
    {
      const int r = order == 4 ? 2 : 1;
      interior += order == 2 && glm::all(glm::greaterThanEqual(p, glm::vec3(float(r)))) &&
        glm::all(glm::lessThan(p, glm::vec3(dims - 1 - r)));
      const auto g = vol.gradient(p, order);
      for (int a = 0; a < 3; ++a)
      {
        glm::vec3 e(0.0f);
        e[a] = 1.0f;
        auto at = [&](float k) { return double(vol.sample(p + k * e)); };
        const double ref = (order == 4 ? (-at(2.0f) + 8.0 * at(1.0f) - 8.0 * at(-1.0f) + at(-2.0f)) / 12.0
                                       : (at(1.0f) - at(-1.0f)) / 2.0) / double(d.spacing[a]);
        const double err = std::fabs(double(g[a]) - ref) / range;
        worst = std::max(worst, err);
        ASSERT_LE(err, relTol) << "order " << order << " axis " << a << " p " << p.x << " " << p.y << " " << p.z;
      }
    }
  }
  std::printf("[ gradient ] %s: %d of 4000 points inside the faces; max |gradient - samples' difference| = %.3g "
              "of the range\n",
    name, interior, worst);
  EXPECT_GT(interior, 600);
}

TEST(Volume, GradientIsTheSamplesDifference)
{
  checkGradientIsTheSamplesDifference<uint8_t>("uint8", 255.0, 1e-6);
  checkGradientIsTheSamplesDifference<int16_t>("int16", 30000.0, 1e-6);
  checkGradientIsTheSamplesDifference<float>("float", 10.0, 1e-6);
  checkGradientIsTheSamplesDifference<double>("double", 1e6, 1e-6);
}

TEST(Volume, OffsetsAreComputedIn64Bits)
{
  // Packed strides of a volume over 2^32 voxels (described, never read).
  VolumeDesc big;
  big.dims = { 65536, 65536, 3 };
  EXPECT_EQ(big.effectiveStrides(), glm::i64vec3(1, 65536, int64_t(1) << 32));
  EXPECT_EQ(big.voxelCount(), int64_t(3) << 32);

  // A view whose per-axis products i * strides.x and j * strides.y exceed 2^31 (and
  // 2^32) but whose sum addresses a small buffer: voxel (i, i, 0) is element i. Only
  // those voxels are read, so nothing outside the buffer is touched.
  const int64_t s = (int64_t(1) << 33) + 5;
  std::vector<int16_t> buf(16);
  for (size_t i = 0; i < buf.size(); ++i)
    buf[i] = int16_t(3 * i + 1);
  VolumeView<int16_t> view;
  view.data = buf.data();
  view.dims = { 16, 16, 1 };
  view.strides = { s + 1, -s, 0 };
  for (int i = 0; i < 16; ++i)
  {
    if (i > 0)
      ASSERT_GT(double(i) * double(view.strides.x), 4294967296.0);
    EXPECT_EQ(view.at(i, i, 0), float(3 * i + 1));
  }
}

// ---- Native scalar types render exactly like their float conversion -------------------

template <class T>
class VolumeNativeType : public ::testing::Test
{
};
using ScalarTypes = ::testing::Types<int8_t, uint8_t, int16_t, uint16_t, int32_t, uint32_t, float, double>;
TYPED_TEST_SUITE(VolumeNativeType, ScalarTypes);

TYPED_TEST(VolumeNativeType, ExtremeValuesAreReadThroughTheDescribedType)
{
  // The type's own range ends, read through visitVolume's dispatch on the ScalarType:
  // a wrong view type (int8 for uint8, say) changes these values.
  using T = TypeParam;
  const std::vector<T> v{ std::numeric_limits<T>::lowest(), std::numeric_limits<T>::max(), T(0), T(1) };
  const VolumeDesc d = test::describe(v, { 4, 1, 1 });
  visitVolume(d, [&](auto vol) {
    using Real = typename decltype(vol)::Real;
    ASSERT_TRUE((std::is_same<typename decltype(vol)::Scalar, T>::value));
    ASSERT_TRUE((std::is_same<Real, typename std::conditional<std::is_same<T, double>::value, double, float>::type>::value));
    for (int i = 0; i < 4; ++i)
    {
      EXPECT_EQ(vol.at(i, 0, 0), Real(v[size_t(i)]));
      EXPECT_EQ(vol.native(i, 0, 0), v[size_t(i)]);
    }
  });
}

struct Frame
{
  std::vector<float> depth;
  std::vector<uint8_t> rgba, traversal;
  std::vector<uint8_t> hit;
};

// Two frames from one view: a full first frame, then a predicted frame 2 degrees on, so
// full, sparse and local traversal (and the bricks) all see the native type.
template <class T>
std::vector<Frame> renderTwoFrames(const std::vector<T>& data, glm::ivec3 dims)
{
  const VolumeDesc d = test::describe(data, dims);
  const glm::dvec3 target = glm::dvec3(dims - 1) * 0.5;
  CpuRenderer renderer;
  VolumeBricks bricks;
  View view;
  std::vector<Frame> frames;
  for (double deg : { 20.0, 22.0 })
  {
    FrameRequest r = test::lookAtRequest(d, test::orbitEye(target, 60.0, deg), target, 96, 96, 60.5);
    r.settings.brickSize = 4;
    FrameStatistics st;
    EXPECT_EQ(renderer.render(r, bricks, view, st), Status::Ok);
    Frame f;
    f.depth = view.depth;
    f.rgba = view.rgba;
    f.traversal = view.traversal;
    for (size_t i = 0; i < view.depth.size(); ++i)
      f.hit.push_back(view.rgba[4 * i + 3] != 0);
    frames.push_back(std::move(f));
  }
  return frames;
}

TYPED_TEST(VolumeNativeType, GivesTheSameHitsAsItsFloatConversion)
{
  using T = TypeParam;
  const glm::ivec3 dims(24, 22, 26);
  // Integers in [0, 120], exact in every type: a sphere-like ramp of radius 10 at iso 60.5.
  const glm::dvec3 c(11.3, 10.6, 12.2);
  auto field = [&](glm::dvec3 p) {
    const double r = glm::length(p - c);
    return std::round(std::min(std::max(60.0 + 3.0 * (r - 10.0), 0.0), 120.0));
  };
  const std::vector<T> native = test::sampleGrid<T>(dims, field);
  std::vector<float> asFloat(native.size());
  for (size_t i = 0; i < native.size(); ++i)
    asFloat[i] = float(native[i]);
  for (size_t i = 0; i < native.size(); ++i)
    ASSERT_EQ(double(asFloat[i]), field(glm::dvec3(i % dims.x, (i / dims.x) % dims.y, i / (dims.x * dims.y))));

  const std::vector<Frame> a = renderTwoFrames(native, dims), b = renderTwoFrames(asFloat, dims);
  size_t hits = 0;
  double maxDepthDiff = 0.0;
  for (size_t f = 0; f < a.size(); ++f)
  {
    ASSERT_EQ(a[f].hit, b[f].hit) << "frame " << f;
    EXPECT_EQ(a[f].traversal, b[f].traversal) << "frame " << f;
    for (size_t i = 0; i < a[f].depth.size(); ++i)
    {
      hits += a[f].hit[i];
      maxDepthDiff = std::max(maxDepthDiff, double(std::abs(a[f].depth[i] - b[f].depth[i])));
      if (std::is_same<T, double>::value)
        ASSERT_NEAR(a[f].depth[i], b[f].depth[i], 1e-5) << "frame " << f << " pixel " << i;
      else // every other type computes in float from the same float values: bitwise
        ASSERT_EQ(std::memcmp(&a[f].depth[i], &b[f].depth[i], sizeof(float)), 0) << "frame " << f << " pixel " << i;
    }
    if (!std::is_same<T, double>::value)
      EXPECT_EQ(a[f].rgba, b[f].rgba) << "frame " << f;
  }
  // The first frame is full traversal; the second must have used local traversal, so the
  // prediction path is compared too.
  EXPECT_EQ(std::count(a[0].traversal.begin(), a[0].traversal.end(), uint8_t(TraversalKind::Local)), 0);
  EXPECT_GT(std::count(a[1].traversal.begin(), a[1].traversal.end(), uint8_t(TraversalKind::Local)), 1000);
  // The comparison is only meaningful if the surface is in view in both frames.
  EXPECT_GT(hits, size_t(2000));
  std::printf("[ native ] %zu hit pixels over 2 frames, max |depth - depth(float)| = %.3g\n", hits, maxDepthDiff);
}

} // namespace
} // namespace pbvr
