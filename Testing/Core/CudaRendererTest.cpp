// The CUDA backend against the CPU backend: identical FrameRequests rendered by both
// must agree within BackendAgreement.h's limits (the same per-pixel code; only the
// floating-point contraction differs). Tests that need a device skip with the reason
// where none is present, and ctest reports them as skipped. Set PBVR_REQUIRE_CUDA=1
// (Testing/Device/run.sh does on a GPU machine) to make a missing device a failure.
#include "BackendAgreement.h"
#include "TestFields.h"
#include "pbvr/CudaRenderer.h"
#include "pbvrVti.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <string>

using namespace pbvr;

namespace
{

bool deviceRequired()
{
  const char* v = std::getenv("PBVR_REQUIRE_CUDA");
  return v && std::strcmp(v, "1") == 0;
}

// The renderer, or a skip (a failure under PBVR_REQUIRE_CUDA=1) saying why not.
#define PBVR_CUDA_RENDERER(name)                                                                                     \
  std::string why_##name;                                                                                            \
  std::unique_ptr<CudaRenderer> name = CudaRenderer::create(&why_##name);                                            \
  if (!name)                                                                                                         \
  {                                                                                                                  \
    if (deviceRequired())                                                                                            \
      FAIL() << "PBVR_REQUIRE_CUDA=1 but " << why_##name;                                                           \
    GTEST_SKIP() << "needs a CUDA device: " << why_##name;                                                          \
  }

struct Scene
{
  glm::ivec3 dims{ 64 };
  glm::dvec3 centre{ 31.5 };
  double dist = 150.0;
  double iso = 20.0;
  std::vector<float> data;
  VolumeDesc vol;

  static Scene sphere()
  {
    Scene s;
    s.data = test::sampleGrid<float>(s.dims, test::SphereField{ s.centre });
    s.vol = test::describe(s.data, s.dims);
    return s;
  }
  static Scene torus()
  {
    Scene s;
    s.iso = 6.0;
    s.data = test::sampleGrid<float>(s.dims, test::TorusField{ s.centre, 18.0 });
    s.vol = test::describe(s.data, s.dims);
    return s;
  }
  FrameRequest request(double degrees, int size = 128) const
  {
    return test::lookAtRequest(vol, test::orbitEye(centre, dist, degrees), centre, size, size, iso);
  }
};

struct Pair
{
  CpuRenderer cpu;
  VolumeBricks cpuBricks, gpuBricks;
  View cpuView, gpuView;
  FrameStatistics cpuStats, gpuStats;
};

// Renders `r` on both backends (each with its own bricks and view) and compares.
test::Agreement renderBoth(CudaRenderer& gpu, Pair& p, const FrameRequest& r)
{
  EXPECT_EQ(p.cpu.render(r, p.cpuBricks, p.cpuView, p.cpuStats), Status::Ok);
  EXPECT_EQ(gpu.render(r, p.gpuBricks, p.gpuView, p.gpuStats), Status::Ok) << gpu.lastError();
  EXPECT_EQ(p.cpuStats.kind, p.gpuStats.kind); // the host plans both frames alike
  return test::compareViews(p.cpuView, p.gpuView);
}

// An orbit of `frames` frames of 1 degree with prediction; every frame within `limits`.
void expectOrbitAgrees(CudaRenderer& gpu, const Scene& s, int frames, int size,
  Predictor predictor = Predictor::SamePixel)
{
  Pair p;
  int predicted = 0;
  for (int f = 0; f < frames; ++f)
  {
    FrameRequest r = s.request(f, size);
    r.settings.predictor = predictor;
    const test::Agreement a = renderBoth(gpu, p, r);
    predicted += p.gpuStats.kind == FrameKind::Predicted;
    const test::AgreementLimits& l = f == 0 ? test::kFullFrameLimits : test::kOrbitLimits;
    EXPECT_TRUE(test::within(a, l)) << "frame " << f << ": " << test::toString(a);
    EXPECT_GT(p.gpuStats.hits, 0u);
    const double hitDiff = std::fabs(double(p.gpuStats.hits) - double(p.cpuStats.hits));
    EXPECT_LE(hitDiff, 0.01 * l.mismatchPercent * double(a.pixels) + 0.5) << "frame " << f;
  }
  EXPECT_GE(predicted, frames / 2) << "the orbit must exercise predicted frames";
}

template <class T>
void expectTypeAgrees(CudaRenderer& gpu, double scale)
{
  const Scene s = Scene::sphere();
  const std::vector<T> data = test::sampleGrid<T>(s.dims, [&](glm::dvec3 q) { return scale * glm::length(q - s.centre); });
  FrameRequest r = s.request(25.0);
  r.volume = test::describe(data, s.dims);
  r.isovalue = scale * s.iso;
  Pair p;
  const test::Agreement a = renderBoth(gpu, p, r);
  EXPECT_TRUE(test::within(a, test::kFullFrameLimits)) << int(r.volume.type) << ": " << test::toString(a);
  EXPECT_GT(a.bothHit, 1000);
}

} // namespace

TEST(CudaBackend, SaysWhyItCannotRun)
{
  std::string why;
  const bool available = cudaDeviceAvailable(&why);
  EXPECT_FALSE(why.empty());
  std::string whyCreate;
  const std::unique_ptr<CudaRenderer> r = CudaRenderer::create(&whyCreate);
  EXPECT_EQ(available, r != nullptr);
  EXPECT_EQ(why, whyCreate);
  if (!cudaBackendBuilt())
  {
    EXPECT_FALSE(available);
    EXPECT_EQ(why.rfind("not built", 0), 0u) << why;
  }
  else if (!available)
    EXPECT_EQ(why.rfind("no CUDA device", 0), 0u) << why;
  else
  {
    EXPECT_STREQ(r->name(), "cuda");
    EXPECT_EQ(r->deviceName(), why);
  }
  if (deviceRequired())
    EXPECT_TRUE(available) << "PBVR_REQUIRE_CUDA=1 but " << why;
}

TEST(CudaRenderer, AgreesWithCpuForEveryScalarType)
{
  PBVR_CUDA_RENDERER(gpu);
  expectTypeAgrees<int8_t>(*gpu, 1.0);
  expectTypeAgrees<uint8_t>(*gpu, 4.0);
  expectTypeAgrees<int16_t>(*gpu, 100.0);
  expectTypeAgrees<uint16_t>(*gpu, 1000.0);
  expectTypeAgrees<int32_t>(*gpu, 1e5);
  expectTypeAgrees<uint32_t>(*gpu, 1e6);
  expectTypeAgrees<float>(*gpu, 1.0);
  expectTypeAgrees<double>(*gpu, 1.0);
}

TEST(CudaRenderer, PredictedOrbitAgreesWithCpu)
{
  PBVR_CUDA_RENDERER(gpu);
  expectOrbitAgrees(*gpu, Scene::sphere(), 25, 128);
  expectOrbitAgrees(*gpu, Scene::torus(), 25, 128);
}

// Reprojection's scatter pass on the device (an atomic minimum) against the CPU's (a
// compare-and-swap loop): the same nearest point wins each pixel.
TEST(CudaRenderer, ReprojectedOrbitAgreesWithCpu)
{
  PBVR_CUDA_RENDERER(gpu);
  expectOrbitAgrees(*gpu, Scene::sphere(), 25, 128, Predictor::Reprojection);
  expectOrbitAgrees(*gpu, Scene::torus(), 25, 128, Predictor::Reprojection);
}

// An interactive isovalue change is a sparse preview on the device too, then full.
TEST(CudaRenderer, IsovaluePreviewAgreesWithCpu)
{
  PBVR_CUDA_RENDERER(gpu);
  const Scene s = Scene::torus();
  Pair p;
  for (int f = 0; f < 4; ++f)
  {
    FrameRequest r = s.request(f, 128);
    r.interactive = true;
    r.isovalue = f < 2 ? s.iso : s.iso + 1.5;
    const test::Agreement a = renderBoth(*gpu, p, r);
    const FrameKind want[] = { FrameKind::FullInvalidated, FrameKind::Predicted, FrameKind::SparsePreview,
      FrameKind::FullInvalidated };
    EXPECT_EQ(p.gpuStats.kind, want[f]) << "frame " << f;
    EXPECT_TRUE(test::within(a, f == 1 ? test::kOrbitLimits : test::kFullFrameLimits)) << "frame " << f << ": "
                                                                                        << test::toString(a);
  }
}

TEST(CudaRenderer, HeadsqOrbitAgreesWithCpu)
{
  PBVR_CUDA_RENDERER(gpu);
  const test::VtiVolume h = test::readVti(std::string(PBVR_DATA_DIR) + "/headsq/headsq.vti");
  ASSERT_TRUE(h.error.empty()) << h.error;
  Scene s;
  s.vol = h.desc;
  s.dims = h.desc.dims;
  s.centre = glm::dvec3(h.desc.dims - 1) * glm::dvec3(h.desc.spacing) * 0.5;
  s.dist = 500.0;
  s.iso = 500.0;
  expectOrbitAgrees(*gpu, s, 25, 256);
}

TEST(CudaRenderer, BlockSizeDoesNotChangeTheFrame)
{
  PBVR_CUDA_RENDERER(gpu);
  const Scene s = Scene::torus();
  // Two frames each: a full one, then a predicted one reading the first's half.
  auto render = [&](int bw, int bh, View& view, FrameStatistics& st) {
    gpu->blockWidth = bw;
    gpu->blockHeight = bh;
    VolumeBricks bricks;
    EXPECT_EQ(gpu->render(s.request(0.0, 100), bricks, view, st), Status::Ok) << bw << "x" << bh;
    EXPECT_EQ(gpu->render(s.request(1.0, 100), bricks, view, st), Status::Ok) << bw << "x" << bh;
    EXPECT_EQ(st.kind, FrameKind::Predicted);
  };
  View ref;
  FrameStatistics refStats;
  render(16, 8, ref, refStats);
  // Partial warps (7x3, 4x4) and blocks that do not divide the 100-pixel image.
  const int sizes[][2] = { { 4, 4 }, { 8, 8 }, { 16, 16 }, { 32, 4 }, { 7, 3 }, { 1, 1 } };
  for (const auto& b : sizes)
  {
    View v;
    FrameStatistics st;
    render(b[0], b[1], v, st);
    EXPECT_EQ(v.rgba, ref.rgba) << b[0] << "x" << b[1];
    EXPECT_EQ(v.depth, ref.depth) << b[0] << "x" << b[1];
    EXPECT_EQ(v.traversal, ref.traversal) << b[0] << "x" << b[1];
    EXPECT_EQ(0, std::memcmp(v.prediction.read(), ref.prediction.read(), ref.depth.size() * sizeof(float)));
    EXPECT_EQ(st.samples, refStats.samples);
    EXPECT_EQ(st.hits, refStats.hits);
    for (int k = 0; k < int(TraversalKind::Count); ++k)
      EXPECT_EQ(st.pixels[k], refStats.pixels[k]);
  }
  // Impossible blocks are refused with a blank, valid frame.
  for (const auto& b : { std::pair<int, int>{ 0, 8 }, { 64, 32 } })
  {
    gpu->blockWidth = b.first;
    gpu->blockHeight = b.second;
    View v;
    VolumeBricks bricks;
    FrameStatistics st;
    EXPECT_EQ(gpu->render(s.request(0.0, 100), bricks, v, st), Status::InvalidSettings);
    ASSERT_EQ(v.depth.size(), 100u * 100u);
    EXPECT_EQ(std::count(v.depth.begin(), v.depth.end(), 1.0f), 100 * 100);
  }
}

TEST(CudaRenderer, UploadsTheVolumeOnlyWhenTheDataVersionChanges)
{
  PBVR_CUDA_RENDERER(gpu);
  Scene s = Scene::sphere();
  FrameRequest r = s.request(10.0);
  r.dataVersion = 1;
  r.still = true;
  Pair p;
  renderBoth(*gpu, p, r);
  const std::vector<uint8_t> before = p.gpuView.rgba;
  const uint64_t hitsBefore = p.gpuStats.hits;
  // New values in the same memory under the same version: the documented contract is
  // that the device copy stays, so the frame does not change.
  const std::vector<float> shrunk =
    test::sampleGrid<float>(s.dims, [&](glm::dvec3 q) { return glm::length(q - s.centre) + 6.0; });
  std::memcpy(s.data.data(), shrunk.data(), shrunk.size() * sizeof(float));
  ASSERT_EQ(gpu->render(r, p.gpuBricks, p.gpuView, p.gpuStats), Status::Ok);
  EXPECT_EQ(p.gpuView.rgba, before);
  // A new version is uploaded: the sphere shrinks by 6 voxels, as on the CPU.
  r.dataVersion = 2;
  const test::Agreement a = renderBoth(*gpu, p, r);
  EXPECT_NE(p.gpuView.rgba, before);
  EXPECT_TRUE(test::within(a, test::kFullFrameLimits)) << test::toString(a);
  EXPECT_LT(double(p.gpuStats.hits), 0.8 * double(hitsBefore));
}

TEST(CudaRenderer, StridedVolumeOpaqueDepthAndParallelAgree)
{
  PBVR_CUDA_RENDERER(gpu);
  const Scene s = Scene::sphere();
  // Component 1 of an interleaved two-component array; component 0 is noise.
  std::vector<float> interleaved(2 * s.data.size());
  for (size_t i = 0; i < s.data.size(); ++i)
  {
    interleaved[2 * i] = float((i * 7919) % 97);
    interleaved[2 * i + 1] = s.data[i];
  }
  for (bool parallel : { false, true })
  {
    FrameRequest r = test::lookAtRequest(s.vol, test::orbitEye(s.centre, s.dist, 40.0), s.centre, 120, 90, s.iso,
      parallel);
    r.volume.data = interleaved.data() + 1;
    r.volume.strides = { 2, 2 * s.dims.x, int64_t(2) * s.dims.x * s.dims.y };
    // Opaque geometry over the left half of the image at the window depth of the point
    // half a radius in front of the sphere's centre: it hides the sphere's outer ring
    // there and leaves its middle, so rays end inside the volume.
    const glm::dvec3 towardEye = glm::normalize(r.eyeWorld - s.centre);
    const glm::dvec4 c = r.worldToClip * glm::dvec4(s.centre + 0.5 * s.iso * towardEye, 1.0);
    const float zCentre = float(0.5 * c.z / c.w + 0.5);
    std::vector<float> opaque(size_t(120) * 90, 1.0f);
    for (int y = 0; y < 90; ++y)
      for (int x = 0; x < 60; ++x)
        opaque[size_t(y) * 120 + x] = zCentre;
    r.opaqueDepth = opaque.data();
    Pair p;
    const test::Agreement a = renderBoth(*gpu, p, r);
    EXPECT_TRUE(test::within(a, test::kFullFrameLimits)) << "parallel " << parallel << ": " << test::toString(a);
    EXPECT_GT(a.bothHit, 500);
    // The plane hid part of the sphere on the left, not all of it.
    int left = 0, right = 0;
    for (int y = 0; y < 90; ++y)
      for (int x = 0; x < 120; ++x)
        (x < 60 ? left : right) += p.gpuView.rgba[4 * (size_t(y) * 120 + x) + 3] != 0;
    EXPECT_GT(left, 50);
    EXPECT_LT(left, right - 50);
  }
}

TEST(CudaRenderer, BackendsMayAlternateOnOneView)
{
  PBVR_CUDA_RENDERER(gpu);
  const Scene s = Scene::torus();
  // One view rendered by CPU and CUDA in turn: each frame reads the prediction the
  // other backend wrote. The reference renders every frame on the CPU.
  CpuRenderer cpu;
  VolumeBricks refBricks, bricks;
  View ref, mixed;
  for (int f = 0; f < 12; ++f)
  {
    const FrameRequest r = s.request(f * 1.0);
    FrameStatistics rs, ms;
    ASSERT_EQ(cpu.render(r, refBricks, ref, rs), Status::Ok);
    Renderer& backend = f % 3 == 1 ? static_cast<Renderer&>(cpu) : *gpu;
    ASSERT_EQ(backend.render(r, bricks, mixed, ms), Status::Ok) << gpu->lastError();
    EXPECT_EQ(rs.kind, ms.kind) << "frame " << f;
    const test::Agreement a = test::compareViews(ref, mixed);
    EXPECT_TRUE(test::within(a, f == 0 ? test::kFullFrameLimits : test::kOrbitLimits))
      << "frame " << f << " on " << backend.name() << ": " << test::toString(a);
  }
}

TEST(CudaRenderer, BadInputGivesABlankValidFrame)
{
  PBVR_CUDA_RENDERER(gpu);
  const Scene s = Scene::sphere();
  FrameRequest r = s.request(0.0, 32);
  r.volume.data = nullptr;
  VolumeBricks bricks;
  View v;
  FrameStatistics st;
  EXPECT_EQ(gpu->render(r, bricks, v, st), Status::InvalidVolume);
  ASSERT_EQ(v.rgba.size(), 4u * 32 * 32);
  EXPECT_EQ(std::count(v.rgba.begin(), v.rgba.end(), uint8_t(0)), 4 * 32 * 32);
  // The renderer recovers on the next good frame.
  EXPECT_EQ(gpu->render(s.request(0.0, 32), bricks, v, st), Status::Ok);
  EXPECT_GT(st.hits, 0u);
  EXPECT_GT(gpu->deviceBytes(), 0u);
  gpu->forget(v);
}
