// CpuCode: the x86-64-v3 copy of the per-pixel code against the baseline copy. Built
// from the same sources, they differ as the CPU and CUDA backends do (fused multiply-adds)
// and must agree within the same limits, on every kind of frame and scalar type.
#include "BackendAgreement.h"
#include "TestFields.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <string>

using namespace pbvr;

namespace
{

// One sequence of frames, rendered by both codes side by side: full, predicted at 1 degree
// a frame, a 25 degree jump (reprojection), opaque geometry, then an interactive isovalue
// change previewed at a sample distance of 2 and the full frame after it. Each frame of
// the v3 code is held to the CPU-against-CUDA limits around the baseline's. (Where the
// build does not optimise, as the sanitizer build's -O1, GCC forms no fused multiply-add
// and the two agree to the bit.)
template <class T>
void expectAgreement(double scale)
{
  if (!cpuCodeRuns(CpuCode::X86_64_V3))
    GTEST_SKIP() << "no x86-64-v3 code in this build, or this processor cannot run it";
  const glm::ivec3 dims(48, 44, 40);
  const test::RippledTorusField field;
  // Clamped into T's range: an integer type holds the field up to where it saturates.
  const double lo = double(std::numeric_limits<T>::lowest()), hi = double(std::numeric_limits<T>::max());
  const std::vector<T> data =
    test::sampleGrid<T>(dims, [&](glm::dvec3 p) { return std::clamp(scale * field(p), lo, hi); });
  const VolumeDesc vol = test::describe(data, dims);
  CpuRenderer base(2), v3(2);
  ASSERT_TRUE(base.setCode(CpuCode::Baseline));
  ASSERT_TRUE(v3.setCode(CpuCode::X86_64_V3));
  VolumeBricks baseBricks, v3Bricks;
  View baseView, v3View;
  std::vector<float> wall(80 * 72, 1.0f);
  for (int i = 0; i < 80 * 36; ++i)
    wall[i] = 0.97f;
  int frame = 0;
  bool preview = false, reprojected = false;
  auto render = [&](double degrees, double iso, bool interactive, const float* opaque) {
    SCOPED_TRACE("frame " + std::to_string(frame++));
    FrameRequest r = test::lookAtRequest(vol, test::orbitEye(field.centre, 80.0, degrees), field.centre, 80, 72,
      scale * iso);
    r.interactive = interactive;
    r.opaqueDepth = opaque;
    r.previewSampleDistance = 2;
    FrameStatistics a, b;
    ASSERT_EQ(base.render(r, baseBricks, baseView, a), Status::Ok);
    ASSERT_EQ(v3.render(r, v3Bricks, v3View, b), Status::Ok);
    EXPECT_GT(a.hits, 500u);
    EXPECT_EQ(a.kind, b.kind);
    EXPECT_EQ(a.cpuCode, CpuCode::Baseline);
    EXPECT_EQ(b.cpuCode, CpuCode::X86_64_V3);
    preview |= a.kind == FrameKind::SparsePreview && a.sampleDistance == 2;
    reprojected |= a.reprojected;
    const test::Agreement agree = test::compareViews(baseView, v3View);
    EXPECT_TRUE(test::within(agree, a.kind == FrameKind::Predicted ? test::kOrbitLimits : test::kFullFrameLimits))
      << test::toString(agree);
  };
  for (int f = 0; f < 6; ++f)
    render(f, 3.0, true, nullptr);
  render(30.0, 3.0, true, nullptr);
  render(31.0, 3.0, true, wall.data());
  render(32.0, 3.0, true, nullptr);
  render(32.0, 4.0, true, nullptr);
  render(32.0, 4.0, false, nullptr);
  EXPECT_TRUE(preview) << "the sequence has no preview at a sample distance of 2";
  EXPECT_TRUE(reprojected) << "the 25 degree jump was not reprojected";
}

} // namespace

TEST(CpuCode, BothCodesAgreeAsTheBackendsDoUInt8)
{
  expectAgreement<uint8_t>(20.0);
}

TEST(CpuCode, BothCodesAgreeAsTheBackendsDoInt16)
{
  expectAgreement<int16_t>(500.0);
}

TEST(CpuCode, BothCodesAgreeAsTheBackendsDoFloat)
{
  expectAgreement<float>(1.0);
}

TEST(CpuCode, BothCodesAgreeAsTheBackendsDoDouble)
{
  expectAgreement<double>(1.0);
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
