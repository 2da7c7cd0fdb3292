/**
 * @class   vtkPredictionBufferVolumeMapper
 * @brief   Isosurface ray casting accelerated during rotation by a prediction buffer.
 *
 * Renders the isosurface given by the volume property's first iso-surface value
 * (vtkVolumeProperty::GetIsoSurfaceValues) of vtkImageData point scalars of any native
 * type, by ray casting. Each pixel remembers where its ray met the surface (the
 * prediction buffer of Braley et al.); while the camera rotates, the next frame starts
 * each search there (local traversal), steps sparsely where the previous ray missed the
 * surface, and uses full Amanatides–Woo traversal where nothing is known. Each pixel is
 * verified by full traversal once in FullRefreshInterval predicted frames (RefreshMode),
 * and every still frame is rendered by full traversal. By default a predicted hit is
 * certified (CertifyLocal: nothing nearer lies in front of it) and misses far from any
 * hit are kept without a search (KeepMisses).
 *
 * A drop-in replacement for vtkGPUVolumeRayCastMapper with the ISOSURFACE blend mode:
 * the surface colour comes from the colour transfer function at the isovalue, shading
 * from the property (Ambient, Diffuse, Specular, SpecularPower, Shade) and the
 * renderer's lights. The surface is written with its true window depth, so it composites
 * with opaque geometry in either order; rays stop at opaque geometry already drawn.
 *
 * Ghost cells (a piece of distributed data with ghost levels, marked DUPLICATECELL in the
 * cell ghost array) are sampled, so interpolation and normals at the piece's faces see
 * the neighbouring data, but hits in them are not drawn: the piece that owns those cells
 * draws them, and depth compositing of the pieces gives the one-piece picture.
 *
 * Prediction state is kept per renderer and is invalidated (the reason is in
 * GetLastFrameStatistics) when the isovalue, the data, the volume's matrix, the
 * viewport size or a setting changes, or when the view turns too far between frames.
 * A frame is "still" (full traversal) when the camera did not move, or when the render
 * window's desired update rate is at or below its interactor's still update rate.
 */
#ifndef vtkPredictionBufferVolumeMapper_h
#define vtkPredictionBufferVolumeMapper_h

#include "pbvrMapperModule.h" // for export macro
#include "vtkVolumeMapper.h"

#include <memory> // for std::unique_ptr

class vtkImageData;
class vtkPredictionBufferFrameStatistics;
class vtkRenderer;

class PBVRMAPPER_EXPORT vtkPredictionBufferVolumeMapper : public vtkVolumeMapper
{
public:
  static vtkPredictionBufferVolumeMapper* New();
  vtkTypeMacro(vtkPredictionBufferVolumeMapper, vtkVolumeMapper);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  enum IntersectionModes
  {
    LINEAR = 0, ///< field linear between cell entry and exit (paper, Appendix A.1)
    EXACT = 1   ///< the trilinear field along the ray solved as a cubic in each cell
  };

  enum RefreshModes
  {
    PERIODIC = 0, ///< the paper: every FullRefreshInterval-th frame is fully traversed
    ROLLING = 1   ///< each predicted frame fully traverses 1/FullRefreshInterval of the pixels
  };

  enum Predictors
  {
    SAME_PIXEL = 0,   ///< the paper: each pixel starts from its own last hit
    REPROJECTION = 1, ///< the last frame's hit points projected into this view
    ADAPTIVE = 2      ///< SAME_PIXEL while the camera moves little, REPROJECTION beyond
  };

  enum Backends
  {
    AUTO = 0, ///< CUDA where the build has it and a device exists, else the CPU
    CPU = 1,
    CUDA = 2
  };

  ///@{
  /// Use the previous frame's hits to start this frame's search (default on). Off: every
  /// frame by full traversal.
  vtkSetMacro(PredictionEnabled, bool);
  vtkGetMacro(PredictionEnabled, bool);
  vtkBooleanMacro(PredictionEnabled, bool);
  ///@}

  ///@{
  /// Sparse traversal (steps of 1/kappa voxels, then refinement) for every ray instead
  /// of full traversal, with or without prediction (default off). Faster than full
  /// traversal, but it can step over thin or grazed surfaces: a baseline, not exact.
  vtkSetMacro(SparseOnly, bool);
  vtkGetMacro(SparseOnly, bool);
  vtkBooleanMacro(SparseOnly, bool);
  ///@}

  ///@{
  /// alpha: one frame in this many is rendered by full traversal, repairing surfaces
  /// that local traversal cannot see (default 20, the paper 10; 1 = always full).
  vtkSetClampMacro(FullRefreshInterval, int, 1, VTK_INT_MAX);
  vtkGetMacro(FullRefreshInterval, int);
  ///@}

  ///@{
  /// How that verification is spread (default ROLLING). PERIODIC: the paper's whole
  /// frame every alpha frames, a frame-time spike. ROLLING: every predicted frame fully
  /// traverses a scattered 1/alpha of the pixels, so each pixel is still verified within
  /// alpha frames but no frame pays for all of them.
  vtkSetClampMacro(RefreshMode, int, PERIODIC, ROLLING);
  vtkGetMacro(RefreshMode, int);
  void SetRefreshModeToPeriodic() { this->SetRefreshMode(PERIODIC); }
  void SetRefreshModeToRolling() { this->SetRefreshMode(ROLLING); }
  ///@}

  ///@{
  /// Silhouette-aware refresh (default 0: off). A predicted pixel with a neighbour,
  /// within the distance anything on screen moved since the last frame, that was
  /// predicted nearer by more than SilhouetteThreshold voxels is fully traversed: it lies
  /// next to a depth edge, where a nearer surface can move over the predicted one (paper
  /// Fig. 5).
  vtkSetClampMacro(SilhouetteThreshold, double, 0.0, VTK_DOUBLE_MAX);
  vtkGetMacro(SilhouetteThreshold, double);
  ///@}

  ///@{
  /// Keep predicted misses (default on). A pixel that missed the surface last frame,
  /// with no hit within the distance anything on screen moved since, misses again
  /// without a traversal: a surface can only reach its ray by moving across the screen.
  /// The refresh verifies these pixels like the others. Not applied while opaque
  /// geometry shares the view.
  vtkSetMacro(KeepMisses, bool);
  vtkGetMacro(KeepMisses, bool);
  vtkBooleanMacro(KeepMisses, bool);
  ///@}

  ///@{
  /// Where a predicted pixel's search starts (default ADAPTIVE). REPROJECTION moves
  /// each of the last frame's hits to the pixel its point projects to in this view
  /// (Klein et al. 2005), so the start follows the rotation; pixels no hit lands on keep
  /// their own value. ADAPTIVE reprojects the frames on which some point of the volume's
  /// box moved by more than 1.5 steps (1.5/KappaMin voxels) in depth, and keeps each
  /// pixel's own value on the others, where the reprojection pass costs more than it
  /// saves. Both backends run it.
  vtkSetClampMacro(Predictor, int, SAME_PIXEL, ADAPTIVE);
  vtkGetMacro(Predictor, int);
  ///@}

  ///@{
  /// Certified local traversal (default on). A predicted hit is searched for from where
  /// the ray enters the volume, sparsely, skipping the bricks that cannot hold the
  /// isovalue and sampling at the predicted depth, so a nearer surface that moved over the
  /// predicted one is found in the same frame instead of at the next refresh. Off: local
  /// traversal around the predicted depth only (the paper's), faster.
  vtkSetMacro(CertifyLocal, bool);
  vtkGetMacro(CertifyLocal, bool);
  vtkBooleanMacro(CertifyLocal, bool);
  ///@}

  ///@{
  /// A predicted hit whose surface the search no longer finds within one step of the
  /// predicted depth (it finds none, or one farther away) is fully traversed in the same
  /// frame (default on): the surface moved away, or it is thinner than a step and was
  /// stepped over. Thin parts then stay on screen while the view turns.
  vtkSetMacro(RetraverseLostHits, bool);
  vtkGetMacro(RetraverseLostHits, bool);
  vtkBooleanMacro(RetraverseLostHits, bool);
  ///@}

  ///@{
  /// Where a neighbouring pixel last found the surface nearer than this pixel's
  /// prediction (or found it while this pixel missed), this pixel's ray within a step of
  /// that depth is searched cell by cell (default on): a part thinner than a step that
  /// one pixel found spreads to its neighbours instead of waiting for their refresh.
  vtkSetMacro(SearchNeighbourDepths, bool);
  vtkGetMacro(SearchNeighbourDepths, bool);
  vtkBooleanMacro(SearchNeighbourDepths, bool);
  ///@}

  ///@{
  /// The range of kappa mapped from brick variance; the step of sparse and local
  /// traversal is 1/kappa voxels (defaults 0.3 and 0.4: 2.5 to 3.3 voxels; the paper's 0.1
  /// and 0.3 give 3.3 to 10). Larger kappa: smaller steps, fewer missed surfaces, slower.
  vtkSetClampMacro(KappaMin, double, 1e-3, 1e3);
  vtkGetMacro(KappaMin, double);
  vtkSetClampMacro(KappaMax, double, 1e-3, 1e3);
  vtkGetMacro(KappaMax, double);
  ///@}

  ///@{
  /// Cells per brick edge for the brick statistics (default 8).
  vtkSetClampMacro(BrickSize, int, 1, 1024);
  vtkGetMacro(BrickSize, int);
  ///@}

  ///@{
  /// Bisection iterations after sparse or local traversal brackets the surface with a
  /// full step (default 3): each halves the depth error bound; a final linear solve
  /// follows. A bracket cut short by a brick's face is bisected only to the same width.
  vtkSetClampMacro(RefinementIterations, int, 0, 30);
  vtkGetMacro(RefinementIterations, int);
  ///@}

  ///@{
  /// Order of the central differences for normals: 2 (6 samples) or 4 (12 samples).
  /// Other values are refused with an error.
  virtual void SetNormalOrder(int order);
  vtkGetMacro(NormalOrder, int);
  ///@}

  ///@{
  /// How full traversal solves the hit inside a cell (default EXACT: the trilinear
  /// field's first crossing, which the sampled walks of predicted frames also see).
  vtkSetClampMacro(IntersectionMode, int, LINEAR, EXACT);
  vtkGetMacro(IntersectionMode, int);
  void SetIntersectionModeToLinear() { this->SetIntersectionMode(LINEAR); }
  void SetIntersectionModeToExact() { this->SetIntersectionMode(EXACT); }
  ///@}

  ///@{
  /// Where the rays are cast (default AUTO). AUTO renders with CUDA when the build has
  /// it and a device is present, else on the CPU, and says which and why in one log
  /// line (vtkLogger, INFO) the first time. CUDA without a device is an error, and that
  /// frame is rendered on the CPU. GetLastFrameStatistics()->GetBackend() and
  /// GetBackendReason() say which backend rendered a frame and why.
  vtkSetClampMacro(Backend, int, AUTO, CUDA);
  vtkGetMacro(Backend, int);
  void SetBackendToAuto() { this->SetBackend(AUTO); }
  void SetBackendToCPU() { this->SetBackend(CPU); }
  void SetBackendToCUDA() { this->SetBackend(CUDA); }
  ///@}

  /// The instruction set the CPU backend's per-pixel code runs in on this machine:
  /// "x86-64-v3" where the build has that copy and the processor can run it, else
  /// "baseline". The first is faster; with fused multiply-adds its images differ from the
  /// second's in the last bits. The environment variable PBVR_CPU_CODE=baseline asks for
  /// the second; it is read once, when the first mapper is made or this is first called.
  static const char* GetCpuCode();

  ///@{
  /// CUDA threads per block, x by y pixels (default 16 x 8; the paper's Table 1 sweeps
  /// 4 x 4 to 16 x 16). Each is clamped to 1..32; a block the device cannot run (the
  /// kernel's registers allow 512 threads on Hopper) is refused with an error and the
  /// frame is rendered on the CPU. The image does not depend on it.
  virtual void SetCudaBlockSize(int x, int y);
  void SetCudaBlockSize(const int xy[2]) { this->SetCudaBlockSize(xy[0], xy[1]); }
  vtkGetVector2Macro(CudaBlockSize, int);
  ///@}

  /// Nanoseconds one trilinear sample of the last rendered volume takes on one CPU
  /// thread, sampled as a hit samples (a bracket, its bisection and a gradient around
  /// each of `hits` random points): the unit of the benchmark's limit_ratio. -1, with an
  /// error, before the first frame.
  double MeasureSampleCost(int hits = 200000);

  /// The samples a hit costs with the current settings: its bracket (2), the
  /// refinement's RefinementIterations and the gradient's 6 or 12 (NormalOrder). A
  /// bracket cut short by a brick's face takes fewer bisections.
  int GetMinimumSamplesPerHit();

  /// True when this build has the CUDA backend and a CUDA device is present.
  static bool IsCUDAAvailable();

  ///@{
  /// CPU threads (default 0: all cores).
  vtkSetClampMacro(NumberOfThreads, int, 0, 4096);
  vtkGetMacro(NumberOfThreads, int);
  ///@}

  ///@{
  /// The component of a multi-component scalar array that is rendered (default 0). A
  /// component the array does not have is an error and the frame is not rendered.
  vtkSetClampMacro(ScalarComponent, int, 0, VTK_INT_MAX);
  vtkGetMacro(ScalarComponent, int);
  ///@}

  ///@{
  /// Largest turn of the view direction between two frames that the prediction is
  /// trusted across, in degrees (default 30); beyond it the frame is fully traversed.
  /// Certified search keeps a predicted frame exact up to its steps at any turn; the
  /// guard is for speed: at 30 degrees a frame the prediction was still 1.10-1.13x faster
  /// than full traversal, at 45 degrees 1.03-1.06x (performance.md, the seventh pass).
  vtkSetClampMacro(MaximumPredictionAngle, double, 0.0, 180.0);
  vtkGetMacro(MaximumPredictionAngle, double);
  ///@}

  ///@{
  /// The render window's desired update rate at or below which a frame is still (full
  /// traversal). Negative (default): the window interactor's still update rate, and no
  /// frame is still by its rate without an interactor. Applications that mark still
  /// renders by the rate themselves set it: ParaView renders still frames at 0.002 and
  /// interactive ones at 5, so its representation sets 1.
  vtkSetMacro(StillUpdateRate, double);
  vtkGetMacro(StillUpdateRate, double);
  ///@}

  ///@{
  /// Preview isovalue changes in interactive renders (default on). A frame whose isovalue
  /// changed, rendered interactively (the window's desired update rate above the still
  /// rate, see StillUpdateRate), is drawn by sparse traversal of every ray: 1.5-1.7x
  /// faster than the full frame an isovalue change otherwise costs, at sparse
  /// traversal's accuracy: it may step over parts thinner than a step (on engine and
  /// headsq, 0.04-1.3 % of its pixels differed from the full frame's). The next frame is
  /// a full one, and so is every still frame; the preview never seeds the prediction.
  /// Without an interactor and no StillUpdateRate no render is interactive.
  vtkSetMacro(PreviewIsovalueChanges, bool);
  vtkGetMacro(PreviewIsovalueChanges, bool);
  vtkBooleanMacro(PreviewIsovalueChanges, bool);
  ///@}

  ///@{
  /// The preview's image sample distance, in pixels (default 1; at most 16): a preview
  /// traces one ray per square of this side and fills the square with it, as VTK's ray
  /// cast mappers do with ImageSampleDistance in an interactive render. 2 takes a
  /// quarter of the rays: the preview becomes blocky at the surface's edges, and the
  /// still frame after it is exact as before (performance.md, the eleventh pass). With
  /// AutoAdjustPreviewSampleDistance on, the least distance a preview takes. The CPU
  /// backend only: on CUDA every pixel is traced.
  vtkSetClampMacro(PreviewSampleDistance, int, 1, 16);
  vtkGetMacro(PreviewSampleDistance, int);
  ///@}

  ///@{
  /// Fit the preview into the volume's allocated render time (default on), as VTK's ray
  /// cast mappers do with AutoAdjustSampleDistances. VTK allots the time from the
  /// window's desired update rate (an interactor asks for 15 frames a second, ParaView
  /// for 5). Each preview's distance is the least, from PreviewSampleDistance up to
  /// MaximumPreviewSampleDistance, at which the view's last preview would have fitted:
  /// its traversal scaled by the rays (1 / distance^2), its display as it was. A finer
  /// distance than the last one must fit three quarters of the time, so that one slow
  /// frame does not make a dragged slider's previews alternate. A view's first preview
  /// goes by the view's last full frame instead, which traversed every ray in full and
  /// cost more than a preview does (1.5-2.0x in performance.md's runs), and without one
  /// takes PreviewSampleDistance. The statistics' SampleDistance says what a frame took.
  vtkSetMacro(AutoAdjustPreviewSampleDistance, bool);
  vtkGetMacro(AutoAdjustPreviewSampleDistance, bool);
  vtkBooleanMacro(AutoAdjustPreviewSampleDistance, bool);
  vtkSetClampMacro(MaximumPreviewSampleDistance, int, 1, 16);
  vtkGetMacro(MaximumPreviewSampleDistance, int);
  ///@}

  /// Statistics of the last frame rendered (in any renderer).
  vtkPredictionBufferFrameStatistics* GetLastFrameStatistics();

  /// Forget every view's prediction: the next frame of each is fully traversed.
  void InvalidatePrediction();

  /**
   * The prediction buffer written by the last frame in `ren` (the last renderer used
   * when null), colour coded as in the paper's figures: hits in grey by depth (near is
   * light), "hit box, missed surface" blue, "missed box" black, "no information" red.
   * RGB unsigned char, one pixel per viewport pixel; empty before the first frame.
   */
  vtkImageData* GetPredictionImage(vtkRenderer* ren = nullptr);

  /**
   * Writes the last frame of `ren` (the last renderer used when null) as a
   * multi-channel float OpenEXR file: R, G, B, A (shaded colour), Z (window depth, 1 where
   * missed), T (ray parameter in voxels, -1 where missed) and S (prediction state: 0 hit,
   * 1 hit box but missed surface, 2 missed box, 3 no information). Returns false with an
   * error when there is no frame or the file cannot be written.
   */
  bool WriteFrameEXR(const char* path, vtkRenderer* ren = nullptr);

  void Render(vtkRenderer* ren, vtkVolume* vol) override;
  void ReleaseGraphicsResources(vtkWindow* window) override;

protected:
  vtkPredictionBufferVolumeMapper();
  ~vtkPredictionBufferVolumeMapper() override;

  bool PredictionEnabled = true;
  bool SparseOnly = false;
  int FullRefreshInterval = 20;
  int RefreshMode = ROLLING;
  double SilhouetteThreshold = 0.0;
  bool KeepMisses = true;
  bool CertifyLocal = true;
  bool RetraverseLostHits = true;
  bool SearchNeighbourDepths = true;
  int Predictor = ADAPTIVE;
  double KappaMin = 0.3;
  double KappaMax = 0.4;
  int BrickSize = 8;
  int RefinementIterations = 3;
  int NormalOrder = 2;
  int IntersectionMode = EXACT;
  int Backend = AUTO;
  int NumberOfThreads = 0;
  int ScalarComponent = 0;
  int CudaBlockSize[2] = { 16, 8 };
  double MaximumPredictionAngle = 30.0;
  double StillUpdateRate = -1.0;
  bool PreviewIsovalueChanges = true;
  int PreviewSampleDistance = 1;
  bool AutoAdjustPreviewSampleDistance = true;
  int MaximumPreviewSampleDistance = 4;

private:
  vtkPredictionBufferVolumeMapper(const vtkPredictionBufferVolumeMapper&) = delete;
  void operator=(const vtkPredictionBufferVolumeMapper&) = delete;

  struct Internals;
  std::unique_ptr<Internals> Impl;
};

#endif
