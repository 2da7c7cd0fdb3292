// The backend interface. A frame request carries the whole scene in core terms; a View
// holds what belongs to one view (renderer + viewport): its prediction buffer and its
// output images. The host-side planning (validation, invalidation, full or predicted
// frame) is shared by every backend; only the per-pixel loop differs.
#pragma once

#include "pbvr/Frame.h"
#include "pbvr/PredictionBuffer.h"
#include "pbvr/Status.h"
#include "pbvr/VolumeBricks.h"

#include <vector>

namespace pbvr
{

/// The largest FrameRequest::previewSampleDistance.
constexpr int kMaxPreviewSampleDistance = 16;

struct FrameRequest
{
  VolumeDesc volume;
  uint64_t dataVersion = 0;             ///< changes whenever the scalars change
  glm::dmat4 indexToWorld{ 1.0 };       ///< volume matrix x index-to-physical
  glm::dmat4 worldToClip{ 1.0 };
  glm::dvec3 eyeWorld{ 0.0 };           ///< camera position
  bool parallel = false;
  int width = 0, height = 0;
  double isovalue = 0.0;
  TraversalSettings settings;
  ShadingParams shading;
  bool still = false;                   ///< still render: full traversal
  bool interactive = false;             ///< interactive render: an isovalue change is a SparsePreview
  /// A SparsePreview traces one ray per square of this many pixels on a side, at the
  /// square's first pixel, whose outputs fill the square (VTK's ImageSampleDistance of an
  /// interactive render). 1: a ray per pixel. The CPU backend only: on a GPU the preview
  /// is cheap, and it traces every pixel.
  int previewSampleDistance = 1;
  const float* opaqueDepth = nullptr;   ///< width x height window depths, or null
};

/// The instruction set the CPU backend's per-pixel code was compiled for. x86-64-v3 (AVX2,
/// FMA, BMI2, ...) is faster (performance.md, the fourteenth pass); with fused
/// multiply-adds its frames differ from the baseline's in the last bits, as CUDA's do. Its
/// copy exists in x86-64 builds with PBVR_CPU_DISPATCH on.
enum class CpuCode : uint8_t
{
  Baseline, ///< the compiler's baseline (or PBVR_CPU_ARCH): runs everywhere the build does
  X86_64_V3
};
const char* toString(CpuCode code);
/// Whether this build has the code and this processor can run it.
bool cpuCodeRuns(CpuCode code);
/// The fastest code that runs here, or Baseline where the environment variable
/// PBVR_CPU_CODE is "baseline": what a CpuRenderer starts with.
CpuCode bestCpuCode();

struct FrameStatistics
{
  uint64_t pixels[int(TraversalKind::Count)] = {}; ///< pixels per traversal kind
  uint64_t hits = 0;
  uint64_t samples = 0;       ///< trilinear field evaluations (traversal + refinement + normals)
  uint64_t cells = 0;         ///< cells whose corners full traversal read
  uint64_t bricksSkipped = 0; ///< brick crossings skipped without a sample, over all rays (a region: one)
  double timeMs = 0.0;        ///< the frame's own time: planning, bricks if rebuilt, pixels
  double brickBuildMs = 0.0;
  bool bricksRebuilt = false;
  FrameKind kind = FrameKind::FullInvalidated;
  InvalidationReason invalidation = InvalidationReason::None;
  uint64_t frameIndex = 0;
  int motionRadius = -1;      ///< the screen-motion bound the predicted pixels used, pixels; -1 none
  int sampleDistance = 1;     ///< the side of the pixel squares one ray filled (FrameParams::pixelStride)
  bool reprojected = false;   ///< the prediction was reprojected into this frame's view
  size_t bufferBytes = 0;     ///< prediction buffer (and reprojection) + output images + bricks
  CpuCode cpuCode = CpuCode::Baseline; ///< the CPU backend: the copy of its code that rendered the frame
};

/// A block's part of FrameParams::brickFront and brickBack (brickFrontsOf): pixels
/// [x0, x1] x [y0, y1], the least t of any of the block's points along any ray (kFar where
/// it is not drawn as a front) and the greatest of any point of the bricks that hold it
/// (-1 where it is not drawn as a back).
struct FrontRect
{
  int x0, y0, x1, y1;
  float t;
  float tBack;
};

/// Per-view state and outputs.
struct View
{
  PredictionBuffer prediction;
  std::vector<uint8_t> rgba;
  std::vector<float> depth;
  std::vector<uint8_t> traversal; ///< TraversalKind per pixel of the last frame
  std::vector<float> reprojected; ///< Predictor::Reprojection: the buffer this frame reads
  std::vector<uint8_t> quietTiles; ///< FrameParams::quietTiles (CPU backend)
  std::vector<float> brickFront;     ///< FrameParams::brickFront (CPU backend)
  std::vector<float> brickBack;      ///< FrameParams::brickBack (CPU backend)
  std::vector<FrontRect> frontRects; ///< brickFrontsOf's scratch
  std::vector<uint32_t> frontBands;  ///< brickFrontsOf's scratch
};

class Renderer
{
public:
  virtual ~Renderer() = default;
  virtual const char* name() const = 0;
  /// Renders one frame into `view`. On a status other than Ok the view's images are
  /// cleared to "missed" (a blank but valid frame) and the prediction is invalidated.
  virtual Status render(const FrameRequest& request, VolumeBricks& bricks, View& view, FrameStatistics& stats) = 0;
};

/// The CPU backend: oneTBB over image tiles, the same renderPixel as the CUDA kernel.
/// Output is bitwise identical for any thread count, with one CpuCode (pixels are
/// independent and the statistics are integer sums).
class CpuRenderer : public Renderer
{
public:
  /// threads <= 0: as many as oneTBB's default arena.
  explicit CpuRenderer(int threads = 0)
    : threads_(threads)
  {
  }
  const char* name() const override { return "cpu"; }
  void setThreads(int threads) { threads_ = threads; }
  int threads() const { return threads_; }
  /// Tile edge in pixels (the unit of parallel work).
  int tileSize = 16;
  /// Each frame starts its rays at the blocks of kFrontBlock^3 cells that may hold the
  /// isovalue (FrameParams::brickFront). Off, they start at the box: full traversal gives
  /// the same frames to the bit, and the sampled walks, whose steps are then laid from
  /// elsewhere, the same hits at t within their refinement's error.
  bool brickFronts = true;
  /// With brickFronts, each frame also ends its rays after the last brick that holds such
  /// a block (FrameParams::brickBack): the same frames to the bit, from shorter walks,
  /// since no crossing lies behind it and every walk's steps up to that brick's end are
  /// the same. (One exception in principle: the uncertified local traversal's backward
  /// walk starts at the prediction clamped into the span, so a prediction behind the back
  /// starts it at the back, and its steps could round differently. None did in the tests'
  /// and the bench's frames.) Off, for measuring it, they end at the box.
  bool brickBacks = true;
  CpuCode code() const { return code_; }
  /// Renders with `code` from the next frame on; false (and no change) where it does not
  /// run (cpuCodeRuns).
  bool setCode(CpuCode code);
  Status render(const FrameRequest& request, VolumeBricks& bricks, View& view, FrameStatistics& stats) override;

private:
  int threads_;
  CpuCode code_ = bestCpuCode();
};

/// What of a request the prediction buffer's validity depends on.
inline PredictionKey predictionKeyOf(const FrameRequest& r)
{
  PredictionKey k;
  k.isovalue = r.isovalue;
  k.dataVersion = r.dataVersion;
  k.indexToWorld = r.indexToWorld;
  k.width = r.width;
  k.height = r.height;
  k.settings = r.settings;
  return k;
}

/// The index-space camera of a request.
inline Camera cameraOf(const FrameRequest& r)
{
  return makeCamera(r.indexToWorld, r.worldToClip, r.eyeWorld, r.parallel, r.volume.spacing);
}

/// What a view's last SparsePreview took: its sample distance (FrameStatistics::
/// sampleDistance; 0: no preview yet) and pixels, its traversal's time without a brick
/// rebuild (a one-off), and the rest of its time (display, depth read-back).
struct PreviewCost
{
  int distance = 0;
  int64_t pixels = 0;
  double traversalMs = 0.0, otherMs = 0.0;
};

/// The least preview sample distance in [least, most] at which `last` would have fitted
/// `budgetMs` with `pixels` pixels: the traversal's time scales with the rays (1 /
/// distance^2 of the pixels), the rest does not. A finer distance than the last one must
/// fit 3/4 of the budget, so that one slow frame does not make a drag's previews
/// alternate. Without a last preview or a budget: `least`; when nothing fits: `most`.
int previewSampleDistanceFor(const PreviewCost& last, int64_t pixels, double budgetMs, int least, int most);

/// Shared host part of a frame: validates the request, brings bricks up to date, plans
/// the frame with the view's prediction buffer and fills `params`.
Status prepareFrame(const FrameRequest& request, VolumeBricks& bricks, View& view, FrameParams& params,
  FrameStatistics& stats);

/// A bound, in pixels, on how far any point of the box [0, boxHi] moved on a width x
/// height screen from camera `from` to camera `to`: the largest move of the box's corners,
/// edge and face centres and centre, times 1.25, plus one pixel. A projective map moves
/// interior points less than the extreme ones in every ordinary view; the margin covers
/// the rest.
/// -1 when a point is behind either camera (the bound would be meaningless) or the
/// bound exceeds `cap`.
int screenMotionPixels(const glm::mat4& from, const glm::mat4& to, glm::vec3 boxHi, int width, int height, int cap = 32);

/// The largest change, in voxels, of the t at which the rays reach a point of the box (its
/// corners, edge and face centres and centre) from the last frame's camera to this
/// frame's (depthAlongRays): what decides Predictor::Adaptive. `now` must have a previous
/// camera.
float depthMotionVoxels(const FrameParams& now, glm::ivec3 dims);
/// The pixels that can see the box [boxLo, boxHi], into lo and hi (inclusive): those whose
/// centre lies in the bounding rectangle of its corners' projections widened by `margin`
/// pixels (a ray that meets the box passes through a point of it, which projects inside
/// the corners' hull onto its pixel's centre). lo > hi where the box is off screen. Leaves
/// the whole screen when a corner is not in front of the camera.
void screenBoxOf(const glm::mat4& indexToClip, glm::vec3 boxLo, glm::vec3 boxHi, int width, int height,
  glm::ivec2& lo, glm::ivec2& hi, float margin = 2.0f);

/// The margin, in pixels, of the brick fronts' rectangles (screenBoxOf): far above the
/// rounding of a projection or of a pixel's ray (about 1e-4 pixel at 512²), far below a
/// pixel, so that each rectangle covers only the pixels whose rays can meet its block.
constexpr float kFrontMarginPixels = 0.05f;

/// Nanoseconds per trilinear sample of `vol` on one thread, sampled the way the minimum
/// work of a hit samples: around each of `hits` random points, a 2-sample bracket of 3
/// voxels, 5 bisection points inside it and an O(h^2) gradient (13 samples); with the
/// code a new CpuRenderer renders with (bestCpuCode).
double sampleCostNs(const VolumeDesc& vol, int hits);

/// Predictor::Reprojection on the CPU: `out` becomes `in` (the last frame's buffer, seen
/// from `now.previousCamera`) with every hit moved to the pixel its point projects to in
/// `now`'s view and given its t along that pixel's ray (reprojectHit); where several land
/// on one pixel the nearest wins. Pixels no hit lands on keep their own last value.
void reproject(const FrameParams& now, const float* in, float* out);

/// FrameParams::quietTiles of the prediction `t` (width x height) for screen motion
/// `radius` > 0: `quiet` gets ceil(width / kQuietTile) x ceil(height / kQuietTile)
/// bytes, 1 for a tile none of whose pixels has a hit (t >= 0) within `radius` pixels
/// along either axis. It works in whole tiles, so it may leave such a tile at 0 when a
/// hit lies within `radius` + kQuietTile (the star is then read). `hitTiles` is scratch
/// of the same size.
void quietTilesOf(const float* t, int width, int height, int radius, uint8_t* hitTiles, uint8_t* quiet);

/// FrameParams::brickFront and brickBack for `p`'s camera and the blocks of `blocks`
/// (kFrontBlock^3 cells, finer than the bricks) that may hold `p.isovalue`: `front` (width
/// x height) gets, per pixel, the least t of the blocks whose rectangle covers it, kFar
/// where none does. Each such block covers its screenBoxOf rectangle (margin
/// kFrontMarginPixels) at the least t of any of its points. A ray that meets the block does
/// so at a point of it that projects onto the ray's pixel, so no ray meets such a block
/// before its pixel's front. Only blocks that a ray from the eye can enter from outside
/// them are drawn: one entered from a block that may hold the isovalue lies behind that
/// block's t. They are the shell's (FrontBlocks::shell, which `blocks` must hold for
/// `p.isovalue`) with a face turned to the eye, and the blocks that hold the eye. A block
/// with a corner behind (or almost on) the eye's plane covers the screen.
/// `back`, where not null, gets the same for the end of the rays, per tile of kBackTile²
/// pixels (backTilesAcross(width) x backTilesAcross(height), row by row): the greatest t
/// of the boxes whose rectangle covers one of its pixels, -1 where none does, each box at
/// the greatest t of any point of the bricks of `p.settings.brickSize` cells that hold it.
/// Those drawn are the shell's bricks (FrontShellBrick: the union of a brick's shell
/// blocks) with a shell face turned away from the eye (a ray leaves the last block that
/// may hold the isovalue it meets through one) and the blocks that hold the eye. So a ray
/// leaves the last brick that holds a block that may hold the isovalue before its tile's
/// back: a sampled walk's steps, which brick faces cut, are the same up to there.
/// Returns false, with both untouched, where the rays do not start at the eye (an unusual
/// projection) or there is no shell for the isovalue, and the frame is then rendered
/// without. `rects` and `bands` are scratch. `code` is the copy of the CPU code that
/// computes them (CpuRenderer uses its own, code()); it must run here (cpuCodeRuns), else
/// the baseline's is used.
bool brickFrontsOf(const FrameParams& p, const FrontBlocks& blocks, std::vector<FrontRect>& rects,
  std::vector<uint32_t>& bands, float* front, float* back = nullptr, CpuCode code = bestCpuCode());

/// Validation alone (also used by callers that want the message before rendering).
Status validate(const FrameRequest& request);

/// The output of a failed frame, shared by every backend: a valid blank image of the
/// requested size (none if the size is invalid) and an invalidated prediction.
void blankView(const FrameRequest& request, View& view);

} // namespace pbvr
