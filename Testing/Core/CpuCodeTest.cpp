// CpuCode: the x86-64-v3 copy of the per-pixel code against the baseline copy. Built
// from the same sources without fused multiply-adds, the two must give the same frames
// to the bit, and the same work, on every kind of frame and scalar type.
#include "TestFields.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <string>

using namespace pbvr;

namespace
{

// A torus with ripples on it: thin parts and several crossings per ray, so that the
// full, sparse, local and cell-by-cell searches, the cubic solve and refinement all run.
struct RippledTorus
{
  glm::dvec3 centre{ 23.5, 21.5, 19.5 };
  double operator()(glm::dvec3 p) const
  {
    return test::TorusField{ centre, 13.0 }(p) + 1.5 * std::sin(0.9 * p.x) * std::cos(0.7 * p.y + 0.3 * p.z);
  }
};

struct Recorded
{
  std::vector<uint8_t> rgba;
  std::vector<float> depth, prediction;
  FrameStatistics stats;
};

// One sequence of frames: full, predicted at 1 degree a frame, a 25 degree jump
// (reprojection), opaque geometry, then an interactive isovalue change previewed at a
// sample distance of 2 and the full frame after it.
template <class T>
std::vector<Recorded> sequence(CpuCode code, double scale)
{
  const glm::ivec3 dims(48, 44, 40);
  const RippledTorus field;
  // Clamped into T's range: an integer type holds the field up to where it saturates.
  const double lo = double(std::numeric_limits<T>::lowest()), hi = double(std::numeric_limits<T>::max());
  const std::vector<T> data =
    test::sampleGrid<T>(dims, [&](glm::dvec3 p) { return std::clamp(scale * field(p), lo, hi); });
  const VolumeDesc vol = test::describe(data, dims);
  CpuRenderer cpu(2);
  EXPECT_TRUE(cpu.setCode(code));
  VolumeBricks bricks;
  View view;
  std::vector<float> wall(80 * 72, 1.0f);
  for (int i = 0; i < 80 * 36; ++i)
    wall[i] = 0.97f;
  std::vector<Recorded> out;
  auto render = [&](double degrees, double iso, bool interactive, const float* opaque) {
    FrameRequest r = test::lookAtRequest(vol, test::orbitEye(field.centre, 80.0, degrees), field.centre, 80, 72,
      scale * iso);
    r.interactive = interactive;
    r.opaqueDepth = opaque;
    r.previewSampleDistance = 2;
    Recorded f;
    EXPECT_EQ(cpu.render(r, bricks, view, f.stats), Status::Ok);
    f.rgba = view.rgba;
    f.depth = view.depth;
    f.prediction.assign(view.prediction.read(), view.prediction.read() + view.depth.size());
    out.push_back(std::move(f));
  };
  for (int f = 0; f < 6; ++f)
    render(f, 3.0, true, nullptr);
  render(30.0, 3.0, true, nullptr);
  render(31.0, 3.0, true, wall.data());
  render(32.0, 3.0, true, nullptr);
  render(32.0, 4.0, true, nullptr);
  render(32.0, 4.0, false, nullptr);
  return out;
}

template <class T>
void expectSameFrames(double scale)
{
  if (!cpuCodeRuns(CpuCode::X86_64_V3))
    GTEST_SKIP() << "no x86-64-v3 code in this build, or this processor cannot run it";
  const auto a = sequence<T>(CpuCode::Baseline, scale), b = sequence<T>(CpuCode::X86_64_V3, scale);
  ASSERT_EQ(a.size(), b.size());
  bool preview = false;
  for (size_t f = 0; f < a.size(); ++f)
  {
    SCOPED_TRACE("frame " + std::to_string(f));
    EXPECT_GT(a[f].stats.hits, 500u);
    preview |= a[f].stats.kind == FrameKind::SparsePreview && a[f].stats.sampleDistance == 2;
    EXPECT_EQ(a[f].stats.kind, b[f].stats.kind);
    EXPECT_EQ(a[f].rgba, b[f].rgba);
    EXPECT_EQ(0, std::memcmp(a[f].depth.data(), b[f].depth.data(), a[f].depth.size() * sizeof(float)));
    EXPECT_EQ(0, std::memcmp(a[f].prediction.data(), b[f].prediction.data(), a[f].prediction.size() * sizeof(float)));
    EXPECT_EQ(a[f].stats.samples, b[f].stats.samples);
    EXPECT_EQ(a[f].stats.cells, b[f].stats.cells);
    EXPECT_EQ(a[f].stats.bricksSkipped, b[f].stats.bricksSkipped);
    for (int k = 0; k < int(TraversalKind::Count); ++k)
      EXPECT_EQ(a[f].stats.pixels[k], b[f].stats.pixels[k]) << "traversal kind " << k;
  }
  EXPECT_TRUE(preview) << "the sequence has no preview at a sample distance of 2";
  EXPECT_TRUE(a[6].stats.reprojected) << "the 25 degree jump was not reprojected";
}

} // namespace

TEST(CpuCode, BothCodesGiveTheSameFramesToTheBitUInt8)
{
  expectSameFrames<uint8_t>(20.0);
}

TEST(CpuCode, BothCodesGiveTheSameFramesToTheBitInt16)
{
  expectSameFrames<int16_t>(500.0);
}

TEST(CpuCode, BothCodesGiveTheSameFramesToTheBitFloat)
{
  expectSameFrames<float>(1.0);
}

TEST(CpuCode, BothCodesGiveTheSameFramesToTheBitDouble)
{
  expectSameFrames<double>(1.0);
}

TEST(CpuCode, ARendererStartsWithTheBestCodeAndRefusesOneThatCannotRun)
{
  CpuRenderer cpu;
  EXPECT_EQ(cpu.code(), bestCpuCode());
  EXPECT_TRUE(cpuCodeRuns(CpuCode::Baseline));
  EXPECT_EQ(bestCpuCode(), cpuCodeRuns(CpuCode::X86_64_V3) ? CpuCode::X86_64_V3 : CpuCode::Baseline);
  EXPECT_TRUE(cpu.setCode(CpuCode::Baseline));
  EXPECT_EQ(cpu.code(), CpuCode::Baseline);
  EXPECT_EQ(cpu.setCode(CpuCode::X86_64_V3), cpuCodeRuns(CpuCode::X86_64_V3));
  EXPECT_EQ(cpu.code(), cpuCodeRuns(CpuCode::X86_64_V3) ? CpuCode::X86_64_V3 : CpuCode::Baseline);
  EXPECT_STREQ(toString(CpuCode::Baseline), "baseline");
  EXPECT_STREQ(toString(CpuCode::X86_64_V3), "x86-64-v3");
}
