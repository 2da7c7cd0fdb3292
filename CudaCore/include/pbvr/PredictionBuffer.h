// The prediction buffer of one view (paper 4.1, 4.6): two float images, one read and one
// written per frame, swapped after the frame. It also decides, once per frame and the
// same way for every backend, whether the frame may use the prediction at all.
#pragma once

#include "pbvr/Frame.h"

#include <vector>

namespace pbvr
{

enum class InvalidationReason : uint8_t
{
  None,
  FirstFrame,
  Isovalue,
  Data,
  VolumeMatrix,
  Viewport,
  Settings,
  CameraJump, ///< the view turned further than the prediction can follow
  Requested,  ///< invalidate() called by the owner
  Preview     ///< the last frame was a SparsePreview, whose hits are not trusted
};

enum class FrameKind : uint8_t
{
  Predicted,       ///< Algorithm 1 with the previous frame's buffer
  FullPeriodic,    ///< every alpha-th frame (4.4), RefreshMode::Periodic
  FullStill,       ///< the camera did not move (4.2)
  FullInvalidated, ///< the buffer holds no information
  FullDisabled,    ///< prediction switched off
  /// An isovalue change in an interactive render: sparse traversal of every ray, for a
  /// quick picture while the isovalue moves. Its hits do not seed the prediction: the
  /// next frame is full (reason Preview), a still one as always.
  SparsePreview
};

const char* toString(InvalidationReason r);
const char* toString(FrameKind k);

/// Everything whose change makes the stored depths meaningless.
struct PredictionKey
{
  double isovalue = 0.0;
  uint64_t dataVersion = 0;
  glm::dmat4 indexToWorld{ 1.0 };
  int width = 0, height = 0;
  TraversalSettings settings;
};

struct FramePlan
{
  bool fullFrame = true;  ///< no pixel reads the prediction
  bool sparseFrame = false; ///< FrameKind::SparsePreview: every ray by sparse traversal
  int refreshPhase = -1; ///< rolling refresh: the phase whose pixels are fully traversed, or -1
  FrameKind kind = FrameKind::FullInvalidated;
  InvalidationReason invalidation = InvalidationReason::None;
};

class PredictionBuffer
{
public:
  /// Largest change of view direction between two frames that the prediction is
  /// trusted across; beyond it the buffer is invalidated (reason CameraJump).
  float maxPredictionAngleDeg = 30.0f;

  /// Plans the next frame: resizes and invalidates as the key demands, then chooses a
  /// full or predicted frame. `still` forces a full frame (the interactor's still render);
  /// `interactive` (an interactive render) lets an isovalue change be a SparsePreview.
  FramePlan beginFrame(const PredictionKey& key, const Camera& camera, bool still, bool interactive = false);
  /// Swaps the halves: what was written becomes what the next frame reads.
  void endFrame();
  /// Resets every pixel to "no information".
  void invalidate(InvalidationReason reason = InvalidationReason::Requested);

  const float* read() const { return halves_[current_].data(); }
  float* write() { return halves_[1 - current_].data(); }
  int width() const { return width_; }
  int height() const { return height_; }
  size_t bytes() const { return (halves_[0].size() + halves_[1].size()) * sizeof(float); }
  uint64_t frameIndex() const { return frames_; }
  /// The camera of the last planned frame; false before the first.
  bool lastCamera(Camera& camera) const
  {
    camera = lastCamera_;
    return hasCamera_;
  }

private:
  std::vector<float> halves_[2];
  int current_ = 0;
  int width_ = 0, height_ = 0;
  bool hasKey_ = false, hasCamera_ = false;
  PredictionKey key_;
  Camera lastCamera_;
  glm::vec3 lastViewDir_{ 0.0f };
  int framesSinceFull_ = 0;
  int rollingPhase_ = 0;
  bool lastFull_ = true;
  uint64_t frames_ = 0;
  InvalidationReason pending_ = InvalidationReason::FirstFrame;
};

} // namespace pbvr
