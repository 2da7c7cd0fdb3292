// The prediction buffer (paper 4.1): its four states, Algorithm 1's routing, the
// double buffer, invalidation and the choice between full and predicted frames.
#include "TestFields.h"

#include <gtest/gtest.h>

#include <algorithm>

using namespace pbvr;

namespace
{

constexpr PredictionState kStates[] = { PredictionState::Hit, PredictionState::HitBoxMissSurface,
  PredictionState::MissBox, PredictionState::NoInfo };

// A sphere volume and a camera whose view the box fills completely, so every ray
// enters the box.
struct Scene
{
  glm::ivec3 dims{ 48 };
  std::vector<float> data = test::sampleGrid<float>(dims, test::SphereField{ glm::dvec3(23.5) });
  VolumeDesc vol = test::describe(data, dims);
  glm::dvec3 centre{ 23.5 };

  FrameRequest request(double degrees, double dist = 150.0, int size = 48) const
  {
    return test::lookAtRequest(vol, test::orbitEye(centre, dist, degrees), centre, size, size, 15.0);
  }
};

} // namespace

TEST(Prediction, ValuesEncodeTheFourStates)
{
  EXPECT_EQ(predictionState(0.0f), PredictionState::Hit);
  EXPECT_EQ(predictionState(123.5f), PredictionState::Hit);
  EXPECT_EQ(predictionState(kHitBoxMissSurface), PredictionState::HitBoxMissSurface);
  EXPECT_EQ(predictionState(kMissBox), PredictionState::MissBox);
  EXPECT_EQ(predictionState(kNoInfo), PredictionState::NoInfo);
  EXPECT_EQ(predictionState(std::nanf("")), PredictionState::NoInfo); // unknown means no information
}

TEST(Prediction, Algorithm1RoutesEachStateToItsTraversal)
{
  for (PredictionState s : kStates)
  {
    EXPECT_EQ(chooseTraversal(s, false, false), TraversalKind::None); // a ray that misses the box
    EXPECT_EQ(chooseTraversal(s, false, true), TraversalKind::None);
    EXPECT_EQ(chooseTraversal(s, true, true), TraversalKind::Full); // full frame
  }
  EXPECT_EQ(chooseTraversal(PredictionState::Hit, true, false), TraversalKind::Local);
  EXPECT_EQ(chooseTraversal(PredictionState::HitBoxMissSurface, true, false), TraversalKind::Sparse);
  EXPECT_EQ(chooseTraversal(PredictionState::NoInfo, true, false), TraversalKind::Full);
  // Predicted to miss the box but the ray now enters it: nothing is known, so full.
  EXPECT_EQ(chooseTraversal(PredictionState::MissBox, true, false), TraversalKind::Full);
}

TEST(Prediction, RenderPixelRunsTheTraversalItsStateSelects)
{
  // Every pixel sees the box (camera close); pixel i gets state i % 4 as its prediction.
  const Scene s;
  FrameRequest r = s.request(0.0, 40.0, 32);
  VolumeBricks bricks;
  ASSERT_EQ(bricks.update(s.vol, 0, 8, 0.1f, 0.3f), Status::Ok);
  FrameParams p;
  p.width = p.height = 32;
  p.camera = cameraOf(r);
  p.isovalue = r.isovalue;
  p.fullFrame = false;
  const int n = 32 * 32;
  std::vector<float> in(n), out(n, 99.0f), depth(n);
  std::vector<uint8_t> rgba(4 * n), kind(n);
  const float values[4] = { 30.0f, kHitBoxMissSurface, kMissBox, kNoInfo };
  for (int i = 0; i < n; ++i)
    in[i] = values[i % 4];
  const std::vector<float> inBefore = in;
  FrameBuffers fb{ in.data(), out.data(), rgba.data(), depth.data(), kind.data() };
  const VolumeView<float> vol(s.vol);
  const TraversalKind want[4] = { TraversalKind::Local, TraversalKind::Sparse, TraversalKind::Full,
    TraversalKind::Full };
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x)
    {
      const int i = y * 32 + x;
      ASSERT_FALSE(makePixelRay(p, s.dims, x, y).span.empty()) << "the scene must put the box behind every pixel";
      const PixelResult res = renderPixel(vol, bricks.grid(), p, fb, x, y);
      EXPECT_EQ(res.kind, want[i % 4]) << "pixel " << i;
      EXPECT_EQ(kind[i], uint8_t(want[i % 4]));
      // The next prediction is written: a hit depth or "hit box, missed surface".
      EXPECT_TRUE(res.hit ? out[i] >= 0.0f : out[i] == kHitBoxMissSurface);
    }
  EXPECT_EQ(in, inBefore) << "the read half of the double buffer must never be written";
}

TEST(Prediction, DoubleBufferReadsOneHalfAndWritesTheOther)
{
  const Scene s;
  CpuRenderer cpu;
  VolumeBricks bricks;
  View view;
  FrameStatistics st;
  ASSERT_EQ(cpu.render(s.request(0.0), bricks, view, st), Status::Ok);
  for (int f = 1; f <= 3; ++f)
  {
    const float* readBefore = view.prediction.read();
    const float* writeBefore = view.prediction.write();
    ASSERT_NE(readBefore, writeBefore);
    const std::vector<float> snapshot(readBefore, readBefore + 48 * 48);
    ASSERT_EQ(cpu.render(s.request(0.5 * f), bricks, view, st), Status::Ok);
    ASSERT_EQ(st.kind, FrameKind::Predicted);
    // The halves swapped; the half that was read is untouched by the frame.
    EXPECT_EQ(view.prediction.read(), writeBefore);
    EXPECT_EQ(view.prediction.write(), readBefore);
    EXPECT_TRUE(std::equal(snapshot.begin(), snapshot.end(), readBefore));
    // What was written is this frame's result: hit depths exactly where the image is hit.
    for (int i = 0; i < 48 * 48; ++i)
      EXPECT_EQ(view.prediction.read()[i] >= 0.0f, view.rgba[4 * i + 3] == 255) << "pixel " << i;
  }
}

TEST(Prediction, InvalidationResetsEveryPixelToNoInformation)
{
  const Scene s;
  const FrameRequest base = s.request(0.0);
  struct Change
  {
    const char* what;
    InvalidationReason reason;
    void (*apply)(FrameRequest&);
  };
  const Change changes[] = {
    { "isovalue", InvalidationReason::Isovalue, [](FrameRequest& r) { r.isovalue += 1.0; } },
    { "data", InvalidationReason::Data, [](FrameRequest& r) { r.dataVersion += 1; } },
    { "matrix", InvalidationReason::VolumeMatrix, [](FrameRequest& r) { r.indexToWorld[3][0] += 1.0; } },
    { "viewport", InvalidationReason::Viewport, [](FrameRequest& r) { r.width += 1; } },
    { "settings", InvalidationReason::Settings, [](FrameRequest& r) { r.settings.kappaMax = 0.5f; } },
  };
  for (const Change& c : changes)
  {
    PredictionBuffer pb;
    FramePlan plan = pb.beginFrame(predictionKeyOf(base), cameraOf(base), false);
    EXPECT_EQ(plan.invalidation, InvalidationReason::FirstFrame);
    std::fill(pb.write(), pb.write() + 48 * 48, 12.0f); // a frame of hits
    pb.endFrame();
    FrameRequest r = s.request(0.5);
    c.apply(r);
    plan = pb.beginFrame(predictionKeyOf(r), cameraOf(r), false);
    EXPECT_EQ(plan.invalidation, c.reason) << c.what;
    EXPECT_EQ(plan.kind, FrameKind::FullInvalidated) << c.what;
    EXPECT_TRUE(plan.fullFrame);
    const size_t n = size_t(r.width) * r.height;
    EXPECT_TRUE(std::all_of(pb.read(), pb.read() + n, [](float v) { return v == kNoInfo; })) << c.what;
  }
  // An explicit request, too.
  PredictionBuffer pb;
  pb.beginFrame(predictionKeyOf(base), cameraOf(base), false);
  std::fill(pb.write(), pb.write() + 48 * 48, 12.0f);
  pb.endFrame();
  pb.invalidate();
  EXPECT_TRUE(std::all_of(pb.read(), pb.read() + 48 * 48, [](float v) { return v == kNoInfo; }));
  EXPECT_EQ(pb.beginFrame(predictionKeyOf(base), cameraOf(s.request(0.5)), false).invalidation, InvalidationReason::Requested);
}

TEST(Prediction, AFullFrameEveryAlphaFramesAndOnStillCameras)
{
  const Scene s;
  for (int alpha : { 1, 3, 10 })
  {
    PredictionBuffer pb;
    int full = 0, frames = 0;
    for (int f = 0; f < 3 * alpha + 1; ++f, ++frames)
    {
      FrameRequest r = s.request(0.5 * f);
      r.settings.fullRefreshInterval = alpha;
      r.settings.refreshMode = RefreshMode::Periodic;
      const FramePlan plan = pb.beginFrame(predictionKeyOf(r), cameraOf(r), false);
      pb.endFrame();
      EXPECT_EQ(plan.refreshPhase, -1);
      // Frame 0 has no information; then one full frame in every alpha.
      const bool wantFull = f % alpha == 0;
      EXPECT_EQ(plan.fullFrame, wantFull) << "alpha " << alpha << " frame " << f;
      if (f > 0 && wantFull)
        EXPECT_EQ(plan.kind, FrameKind::FullPeriodic);
      full += plan.fullFrame;
    }
    EXPECT_EQ(full, 4) << "alpha " << alpha;
  }
  // A camera that did not move, or a still render, gets full traversal (4.2).
  PredictionBuffer pb;
  const FrameRequest r = s.request(0.0);
  pb.beginFrame(predictionKeyOf(r), cameraOf(r), false);
  pb.endFrame();
  EXPECT_EQ(pb.beginFrame(predictionKeyOf(r), cameraOf(r), false).kind, FrameKind::FullStill);
  pb.endFrame();
  const FrameRequest moved = s.request(1.0);
  EXPECT_EQ(pb.beginFrame(predictionKeyOf(moved), cameraOf(moved), true).kind, FrameKind::FullStill);
  pb.endFrame();
  // Prediction off: always full.
  FrameRequest off = s.request(2.0);
  off.settings.predictionEnabled = false;
  pb.beginFrame(predictionKeyOf(off), cameraOf(off), false);
  pb.endFrame();
  off = s.request(3.0);
  off.settings.predictionEnabled = false;
  EXPECT_EQ(pb.beginFrame(predictionKeyOf(off), cameraOf(off), false).kind, FrameKind::FullDisabled);
}

// An isovalue change in an interactive render is a sparse preview; the frame after it is
// full (its hits are not trusted as predictions) unless the isovalue moved again; a
// still render, a render that is not interactive, the reference (prediction off) and
// any other change stay full.
TEST(Prediction, AnInteractiveIsovalueChangeIsASparsePreviewAndTheNextFrameFull)
{
  const Scene s;
  PredictionBuffer pb;
  auto plan = [&](double degrees, double iso, bool still, bool interactive, bool predict = true) {
    FrameRequest r = s.request(degrees);
    r.isovalue = iso;
    r.settings.predictionEnabled = predict;
    const FramePlan p = pb.beginFrame(predictionKeyOf(r), cameraOf(r), still, interactive);
    std::fill(pb.write(), pb.write() + 48 * 48, 12.0f); // every pixel hit
    pb.endFrame();
    return p;
  };
  EXPECT_EQ(plan(0.0, 0.5, false, true).kind, FrameKind::FullInvalidated); // first frame
  EXPECT_EQ(plan(0.5, 0.5, false, true).kind, FrameKind::Predicted);
  FramePlan p = plan(1.0, 0.6, false, true);
  EXPECT_EQ(p.kind, FrameKind::SparsePreview);
  EXPECT_EQ(p.invalidation, InvalidationReason::Isovalue);
  EXPECT_TRUE(p.fullFrame && p.sparseFrame);
  // A slider dragged on: each new isovalue is previewed.
  EXPECT_EQ(plan(1.0, 0.7, false, true).kind, FrameKind::SparsePreview);
  // It stops: the same camera and isovalue, still interactive, get a full frame whose
  // buffer holds no information from the preview.
  p = plan(1.0, 0.7, false, true);
  EXPECT_EQ(p.kind, FrameKind::FullInvalidated);
  EXPECT_EQ(p.invalidation, InvalidationReason::Preview);
  EXPECT_FALSE(p.sparseFrame);
  EXPECT_EQ(plan(1.5, 0.7, false, true).kind, FrameKind::Predicted);
  // A preview, then a rotation: full, then predicted again.
  EXPECT_EQ(plan(2.0, 0.6, false, true).kind, FrameKind::SparsePreview);
  FrameRequest r = s.request(2.5);
  r.isovalue = 0.6;
  p = pb.beginFrame(predictionKeyOf(r), cameraOf(r), false, true);
  EXPECT_EQ(p.kind, FrameKind::FullInvalidated);
  EXPECT_TRUE(std::all_of(pb.read(), pb.read() + 48 * 48, [](float v) { return v == kNoInfo; }));
  pb.endFrame();
  EXPECT_EQ(plan(3.0, 0.6, false, true).kind, FrameKind::Predicted);
  // Not interactive, or still: full.
  EXPECT_EQ(plan(3.5, 0.5, false, false).kind, FrameKind::FullInvalidated);
  EXPECT_EQ(plan(4.0, 0.5, false, true).kind, FrameKind::Predicted);
  EXPECT_EQ(plan(4.0, 0.6, true, true).kind, FrameKind::FullInvalidated);
  // Another change while interactive (here the data): full.
  FrameRequest d = s.request(4.5);
  d.isovalue = 0.6;
  d.dataVersion = 9;
  EXPECT_EQ(pb.beginFrame(predictionKeyOf(d), cameraOf(d), false, true).kind, FrameKind::FullInvalidated);
  pb.endFrame();
  // The reference, prediction off: full whatever the render.
  EXPECT_EQ(plan(5.0, 0.6, false, true, false).kind, FrameKind::FullInvalidated); // data, settings
  EXPECT_EQ(plan(5.5, 0.5, false, true, false).kind, FrameKind::FullInvalidated);
  EXPECT_EQ(plan(6.0, 0.5, false, true, false).kind, FrameKind::FullDisabled);
}

// Rolling refresh: consecutive predicted frames take the phases 0..alpha-1 in turn, and a
// change of alpha (which invalidates the buffer) never leaves a phase no pixel has: after 7
// predicted frames of alpha 10 and a switch to 4, the next 4 predicted frames take each of
// 0..3 once.
TEST(Prediction, RollingPhasesStayInRangeWhenAlphaChanges)
{
  const Scene s;
  PredictionBuffer pb;
  int f = 0;
  auto plan = [&](int alpha) {
    FrameRequest r = s.request(0.5 * f++);
    r.settings.fullRefreshInterval = alpha;
    r.settings.refreshMode = RefreshMode::Rolling;
    const FramePlan p = pb.beginFrame(predictionKeyOf(r), cameraOf(r), false);
    pb.endFrame();
    return p;
  };
  EXPECT_TRUE(plan(10).fullFrame); // no information yet
  for (int k = 0; k < 7; ++k)
    EXPECT_EQ(plan(10).refreshPhase, k);
  EXPECT_EQ(plan(4).kind, FrameKind::FullInvalidated); // alpha is a traversal setting
  std::vector<int> seen;
  for (int k = 0; k < 4; ++k)
  {
    const FramePlan p = plan(4);
    ASSERT_EQ(p.kind, FrameKind::Predicted);
    EXPECT_GE(p.refreshPhase, 0);
    EXPECT_LT(p.refreshPhase, 4);
    seen.push_back(p.refreshPhase);
  }
  std::sort(seen.begin(), seen.end());
  EXPECT_EQ(seen, (std::vector<int>{ 0, 1, 2, 3 }));
}

TEST(Prediction, ACameraJumpIsNotTrusted)
{
  const Scene s;
  PredictionBuffer pb;
  pb.maxPredictionAngleDeg = 10.0f;
  FrameRequest r = s.request(0.0);
  pb.beginFrame(predictionKeyOf(r), cameraOf(r), false);
  pb.endFrame();
  r = s.request(9.0);
  EXPECT_EQ(pb.beginFrame(predictionKeyOf(r), cameraOf(r), false).kind, FrameKind::Predicted);
  pb.endFrame();
  r = s.request(9.0 + 30.0);
  const FramePlan plan = pb.beginFrame(predictionKeyOf(r), cameraOf(r), false);
  EXPECT_EQ(plan.invalidation, InvalidationReason::CameraJump);
  EXPECT_TRUE(plan.fullFrame);
}
