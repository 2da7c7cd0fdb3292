/**
 * @class   vtkPredictionBufferFrameStatistics
 * @brief   What the last frame of a vtkPredictionBufferVolumeMapper cost and did.
 *
 * A read-only record filled by the mapper after each frame: the pixels each traversal
 * kind handled, the field samples taken, the bricks crossed without a sample, the
 * frame's own time, the kind of frame (predicted or one of the full-traversal reasons)
 * and why the prediction was invalidated, if it was.
 */
#ifndef vtkPredictionBufferFrameStatistics_h
#define vtkPredictionBufferFrameStatistics_h

#include "pbvrMapperModule.h" // for export macro
#include "vtkObject.h"

#include <string> // for std::string

class PBVRMAPPER_EXPORT vtkPredictionBufferFrameStatistics : public vtkObject
{
public:
  static vtkPredictionBufferFrameStatistics* New();
  vtkTypeMacro(vtkPredictionBufferFrameStatistics, vtkObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  ///@{
  /// Pixels per traversal kind: no traversal (the ray misses the box), full, sparse, local.
  vtkGetMacro(PixelsNone, vtkTypeInt64);
  vtkGetMacro(PixelsFull, vtkTypeInt64);
  vtkGetMacro(PixelsSparse, vtkTypeInt64);
  vtkGetMacro(PixelsLocal, vtkTypeInt64);
  /// Pixels predicted to miss that kept the miss without a traversal (KeepMisses).
  vtkGetMacro(PixelsKeptMiss, vtkTypeInt64);
  ///@}

  /// The bound on screen motion since the last frame that the predicted pixels used, in
  /// pixels (silhouette refresh, kept misses); -1 on full frames or when unknown.
  vtkGetMacro(MotionRadius, int);

  /// Whether the prediction was reprojected into this frame's view (Predictor
  /// REPROJECTION, or ADAPTIVE on a frame whose camera moved enough).
  vtkGetMacro(Reprojected, bool);

  ///@{
  /// OpaqueDepthRead: the depth buffer was read back, because a renderer drawn so far
  /// holds a visible prop other than a volume (without one it is not read: it cannot hold
  /// opaque geometry). OpaqueDepthUsed: the rays stopped at the depth of opaque geometry
  /// found there.
  vtkGetMacro(OpaqueDepthRead, bool);
  vtkGetMacro(OpaqueDepthUsed, bool);
  ///@}

  /// The side of the pixel squares one ray filled: in a preview on the CPU the sample
  /// distance it took (vtkPredictionBufferVolumeMapper::PreviewSampleDistance, or the one
  /// AutoAdjustPreviewSampleDistance chose), else 1.
  vtkGetMacro(SampleDistance, int);

  /// Pixels that hit the surface.
  vtkGetMacro(Hits, vtkTypeInt64);
  /// Trilinear field evaluations (traversal, refinement and normals).
  vtkGetMacro(Samples, vtkTypeInt64);
  /// Cells whose corners full traversal read.
  vtkGetMacro(Cells, vtkTypeInt64);
  /// Brick crossings skipped without a sample, over all rays (a region of such bricks
  /// passed in one move counts once).
  vtkGetMacro(BricksSkipped, vtkTypeInt64);
  /// The frame's own time in the mapper: core frame plus display, in milliseconds.
  vtkGetMacro(FrameTimeMs, double);
  /// The core's part of FrameTimeMs (planning, bricks when rebuilt, pixels).
  vtkGetMacro(TraversalTimeMs, double);
  /// Time spent rebuilding brick statistics this frame (0 when they were current).
  vtkGetMacro(BrickBuildMs, double);
  /// Bytes held for this view: prediction buffer halves, images and bricks.
  vtkGetMacro(BufferBytes, vtkTypeInt64);
  /// Frames rendered in this view so far.
  vtkGetMacro(FrameIndex, vtkTypeInt64);
  /// True when the frame used the prediction (false: full traversal everywhere).
  vtkGetMacro(Predicted, bool);
  /// "predicted", "full (periodic refresh)", "full (still camera)", ...
  const char* GetFrameKind() const { return this->FrameKind.c_str(); }
  /// Why the prediction was invalidated before this frame, or "none".
  const char* GetInvalidationReason() const { return this->InvalidationReason.c_str(); }
  /// The backend that rendered the frame ("cpu" or "cuda").
  const char* GetBackend() const { return this->Backend.c_str(); }
  /// Why that backend: "requested", "auto: CUDA device NVIDIA H100 ...", "auto: no CUDA
  /// device (...)", "auto: not built: ...", or, when CUDA was requested and could not
  /// render, "cuda requested, <why>: CPU fallback".
  const char* GetBackendReason() const { return this->BackendReason.c_str(); }

  /// Filled by the mapper (not for users).
  void SetValues(vtkTypeInt64 none, vtkTypeInt64 full, vtkTypeInt64 sparse, vtkTypeInt64 local, vtkTypeInt64 hits,
    vtkTypeInt64 samples, vtkTypeInt64 cells, vtkTypeInt64 bricksSkipped, double frameMs, double traversalMs,
    double brickMs, vtkTypeInt64 bytes, vtkTypeInt64 frameIndex, bool predicted, const char* kind,
    const char* reason, const char* backend);
  /// Filled by the mapper (not for users).
  void SetBackendReason(const char* reason);
  /// Filled by the mapper (not for users).
  void SetPredictionDetails(vtkTypeInt64 keptMiss, int motionRadius, bool reprojected);
  /// Filled by the mapper (not for users).
  void SetOpaqueDepth(bool read, bool used);
  /// Filled by the mapper (not for users).
  void SetSampleDistance(int distance);

protected:
  vtkPredictionBufferFrameStatistics() = default;
  ~vtkPredictionBufferFrameStatistics() override = default;

  vtkTypeInt64 PixelsNone = 0;
  vtkTypeInt64 PixelsFull = 0;
  vtkTypeInt64 PixelsSparse = 0;
  vtkTypeInt64 PixelsLocal = 0;
  vtkTypeInt64 PixelsKeptMiss = 0;
  int MotionRadius = -1;
  bool Reprojected = false;
  bool OpaqueDepthRead = false;
  bool OpaqueDepthUsed = false;
  int SampleDistance = 1;
  vtkTypeInt64 Hits = 0;
  vtkTypeInt64 Samples = 0;
  vtkTypeInt64 Cells = 0;
  vtkTypeInt64 BricksSkipped = 0;
  double FrameTimeMs = 0.0;
  double TraversalTimeMs = 0.0;
  double BrickBuildMs = 0.0;
  vtkTypeInt64 BufferBytes = 0;
  vtkTypeInt64 FrameIndex = 0;
  bool Predicted = false;
  std::string FrameKind = "none";
  std::string InvalidationReason = "none";
  std::string Backend = "none";
  std::string BackendReason = "none";

private:
  vtkPredictionBufferFrameStatistics(const vtkPredictionBufferFrameStatistics&) = delete;
  void operator=(const vtkPredictionBufferFrameStatistics&) = delete;
};

#endif
