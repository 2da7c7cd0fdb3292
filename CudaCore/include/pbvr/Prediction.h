// The prediction buffer's per-pixel values (paper 4.1) and Algorithm 1's choice of
// traversal. One float per pixel: a hit stores its ray parameter t >= 0 (rays start at
// the eye, or at the camera plane for parallel projection, and are clipped to t >= 0),
// and the other three states are negative flags.
#pragma once

#include "pbvr/Config.h"

namespace pbvr
{

enum class PredictionState : uint8_t
{
  Hit,               ///< the ray hit the surface at t = value
  HitBoxMissSurface, ///< the ray crossed the volume's box but not the surface
  MissBox,           ///< the ray missed the box
  NoInfo             ///< nothing known (first frame, or invalidated)
};

constexpr float kHitBoxMissSurface = -1.0f;
constexpr float kMissBox = -2.0f;
constexpr float kNoInfo = -3.0f;

PBVR_HOSTDEV inline PredictionState predictionState(float d)
{
  if (d >= 0.0f)
    return PredictionState::Hit;
  if (d == kHitBoxMissSurface)
    return PredictionState::HitBoxMissSurface;
  if (d == kMissBox)
    return PredictionState::MissBox;
  return PredictionState::NoInfo; // kNoInfo, and any value that is none of the above (NaN)
}

/// How the periodic verification by full traversal (4.4) is spread over frames.
enum class RefreshMode : uint8_t
{
  Periodic, ///< the paper: every alpha-th frame is fully traversed
  Rolling   ///< every predicted frame fully traverses the pixels of one of alpha phases
};

/// Where a predicted frame's per-pixel starting t comes from.
enum class Predictor : uint8_t
{
  SamePixel,    ///< the paper: the pixel's own value from the last frame
  Reprojection, ///< the last frame's hit points projected into this frame's view (Klein et al. 2005)
  /// Reprojection on frames whose camera moved a point of the box by more than
  /// kAdaptiveReprojectionSteps steps in depth, the pixel's own value on the others
  Adaptive
};

/// Predictor::Adaptive reprojects a frame where some point of the box moved by more than
/// this many of the largest steps (1/kappaMin) in depth since the last frame. Surfaces
/// that recede by more than a step are no longer bracketed where the pixel last found
/// them; their hits are lost and fully traversed, and reprojection, which moves each t
/// with its surface, pays for its pass. Set between the measured cases (performance.md,
/// the seventh pass): at 1 degree a frame engine's box moves up to about 3.4 voxels
/// (1 step) and the pixel's own value is 2-5 % faster; at 5 degrees headsq's moves up to
/// about 5.6 (1.7 steps) and reprojection has 4.7x fewer mismatched pixels for 2.8 % more
/// time.
constexpr float kAdaptiveReprojectionSteps = 1.5f;

enum class TraversalKind : uint8_t
{
  None,   ///< no traversal: the ray misses the box
  Full,
  Sparse,
  Local,
  KeptMiss, ///< predicted miss kept without a traversal (TraversalSettings::keepMisses)
  Count
};

/// Algorithm 1's dispatch. `boxHit` is this frame's ray/box test (always made: it is
/// cheap and gives the span). Where the printed algorithm trusts "missed box" blindly, a
/// pixel predicted to miss the box whose ray now enters it has no information about the
/// surface, so it gets full traversal. A full frame (periodic refresh, still camera,
/// prediction off) uses full traversal for every ray that enters the box.
PBVR_HOSTDEV inline TraversalKind chooseTraversal(PredictionState s, bool boxHit, bool fullFrame)
{
  if (!boxHit)
    return TraversalKind::None;
  if (fullFrame)
    return TraversalKind::Full;
  switch (s)
  {
    case PredictionState::Hit: return TraversalKind::Local;
    case PredictionState::HitBoxMissSurface: return TraversalKind::Sparse;
    default: return TraversalKind::Full;
  }
}

} // namespace pbvr
