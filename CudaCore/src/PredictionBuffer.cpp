#include "pbvr/PredictionBuffer.h"

#include <algorithm>
#include <cmath>

namespace pbvr
{

const char* toString(InvalidationReason r)
{
  switch (r)
  {
    case InvalidationReason::None: return "none";
    case InvalidationReason::FirstFrame: return "first frame";
    case InvalidationReason::Isovalue: return "isovalue changed";
    case InvalidationReason::Data: return "data changed";
    case InvalidationReason::VolumeMatrix: return "volume matrix changed";
    case InvalidationReason::Viewport: return "viewport size changed";
    case InvalidationReason::Settings: return "traversal settings changed";
    case InvalidationReason::CameraJump: return "camera turned too far";
    case InvalidationReason::Requested: return "invalidation requested";
    case InvalidationReason::Preview: return "after a sparse preview";
  }
  return "unknown";
}

const char* toString(FrameKind k)
{
  switch (k)
  {
    case FrameKind::Predicted: return "predicted";
    case FrameKind::FullPeriodic: return "full (periodic refresh)";
    case FrameKind::FullStill: return "full (still camera)";
    case FrameKind::FullInvalidated: return "full (no prediction)";
    case FrameKind::FullDisabled: return "full (prediction off)";
    case FrameKind::SparsePreview: return "sparse (isovalue preview)";
  }
  return "unknown";
}

namespace
{

bool sameSettings(const TraversalSettings& a, const TraversalSettings& b)
{
  return a.predictionEnabled == b.predictionEnabled && a.fullRefreshInterval == b.fullRefreshInterval &&
    a.kappaMin == b.kappaMin && a.kappaMax == b.kappaMax && a.brickSize == b.brickSize &&
    a.refinementIterations == b.refinementIterations && a.normalOrder == b.normalOrder &&
    a.intersectionMode == b.intersectionMode;
}

// A camera that did not move: equal up to float rounding (VTK re-renders a screenshot
// with a copy of the camera whose view angle went through a float).
bool nearlyEqual(const glm::mat4& a, const glm::mat4& b)
{
  float scale = 0.0f, diff = 0.0f;
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
    {
      scale = std::fmax(scale, std::fabs(a[c][r]));
      diff = std::fmax(diff, std::fabs(a[c][r] - b[c][r]));
    }
  return diff <= 1e-6f * scale;
}

glm::vec3 centreViewDirection(const Camera& c)
{
  return glm::normalize(unproject(c.clipToIndex, 0.0f, 0.0f, 1.0f) - unproject(c.clipToIndex, 0.0f, 0.0f, -1.0f));
}

} // namespace

void PredictionBuffer::invalidate(InvalidationReason reason)
{
  std::fill(halves_[current_].begin(), halves_[current_].end(), kNoInfo);
  pending_ = reason;
}

FramePlan PredictionBuffer::beginFrame(
  const PredictionKey& key, const Camera& camera, bool still, bool interactive)
{
  InvalidationReason reason = pending_;
  // After a preview the key is still compared: the next isovalue of a dragged slider is
  // an isovalue change, and may be previewed in turn.
  if ((reason == InvalidationReason::None || reason == InvalidationReason::Preview) && hasKey_)
  {
    if (key.width != key_.width || key.height != key_.height)
      reason = InvalidationReason::Viewport;
    else if (key.isovalue != key_.isovalue)
      reason = InvalidationReason::Isovalue;
    else if (key.dataVersion != key_.dataVersion)
      reason = InvalidationReason::Data;
    else if (key.indexToWorld != key_.indexToWorld)
      reason = InvalidationReason::VolumeMatrix;
    else if (!sameSettings(key.settings, key_.settings))
      reason = InvalidationReason::Settings;
  }
  const glm::vec3 dir = centreViewDirection(camera);
  if (reason == InvalidationReason::None && hasCamera_)
  {
    const float c = clampf(glm::dot(dir, lastViewDir_), -1.0f, 1.0f);
    if (std::acos(c) * 57.29577951f > maxPredictionAngleDeg)
      reason = InvalidationReason::CameraJump;
  }
  const size_t pixels = size_t(key.width) * size_t(key.height);
  if (halves_[0].size() != pixels)
  {
    halves_[0].assign(pixels, kNoInfo);
    halves_[1].assign(pixels, kNoInfo);
    current_ = 0;
  }
  width_ = key.width;
  height_ = key.height;
  if (reason != InvalidationReason::None)
    std::fill(halves_[current_].begin(), halves_[current_].end(), kNoInfo);

  const bool sameCamera = hasCamera_ && nearlyEqual(camera.indexToClip, lastCamera_.indexToClip);
  FramePlan plan;
  plan.invalidation = reason;
  // Only an isovalue change: the case of a slider dragged through values, where a full
  // frame per value is the latency the user feels. The reference (prediction off) and
  // a still render stay exact.
  if (reason == InvalidationReason::Isovalue && interactive && !still && key.settings.predictionEnabled)
    plan.kind = FrameKind::SparsePreview;
  else if (reason != InvalidationReason::None)
    plan.kind = FrameKind::FullInvalidated;
  else if (!key.settings.predictionEnabled)
    plan.kind = FrameKind::FullDisabled;
  else if (still || sameCamera)
    plan.kind = FrameKind::FullStill;
  else if (key.settings.refreshMode == RefreshMode::Periodic &&
    framesSinceFull_ >= key.settings.fullRefreshInterval - 1)
    plan.kind = FrameKind::FullPeriodic;
  else
    plan.kind = FrameKind::Predicted;
  plan.fullFrame = plan.kind != FrameKind::Predicted;
  plan.sparseFrame = plan.kind == FrameKind::SparsePreview;
  if (!plan.fullFrame && key.settings.refreshMode == RefreshMode::Rolling)
  {
    // Modulo alpha here too: alpha may have shrunk since the phase was counted.
    plan.refreshPhase = rollingPhase_ % key.settings.fullRefreshInterval;
    rollingPhase_ = (plan.refreshPhase + 1) % key.settings.fullRefreshInterval;
  }

  key_ = key;
  hasKey_ = true;
  lastCamera_ = camera;
  lastViewDir_ = dir;
  hasCamera_ = true;
  lastFull_ = plan.fullFrame;
  pending_ = plan.sparseFrame ? InvalidationReason::Preview : InvalidationReason::None;
  return plan;
}

void PredictionBuffer::endFrame()
{
  current_ = 1 - current_;
  framesSinceFull_ = lastFull_ ? 0 : framesSinceFull_ + 1;
  ++frames_;
}

} // namespace pbvr
