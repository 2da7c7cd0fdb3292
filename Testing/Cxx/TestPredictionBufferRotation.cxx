// Prediction during rotation against full traversal: 30 frames turning the camera by one
// degree each, rendered by a mapper with the prediction on and by one with it off (every
// frame full, the reference). Per frame: the mismatch % of the hit masks and the depth
// error in voxels; and the statistics must show local and sparse traversal in the
// predicted frames and a full frame every FullRefreshInterval frames. The predicting
// mapper runs the paper's algorithm (periodic refresh, uncertified local traversal);
// the defaults' certification is tested in the core (CertifiedLocalFindsTheNearerSurface).
//
// Both mappers solve full traversal's hits EXACTly, so the reference is the first root of
// the trilinear field along each ray. Then every prediction error is one of two kinds,
// both inherent to the prediction, and both put the predicted surface behind the true one
// or nowhere:
//  - Fig. 5 of the paper: where a nearer surface moves over the predicted one (rims,
//    occluding edges), local traversal returns the crossing nearest the prediction, which
//    lies behind the first one. With steps of 1/4 voxel (KappaMin = KappaMax = 4), 1182 of
//    the 1184 headsq pixels whose t was off by more than a voxel after one predicted frame
//    were of this kind (599 pixels with the default steps).
//  - Sparse steps of 3.3 to 10 voxels (the paper's kappa) step over features thinner
//    than a step: in bucky, 396 of the 552 pixels off by more than a voxel after one
//    predicted frame had the true surface nearer the prediction than the one returned.
// A pixel that settled on a wrong surface finds it again from there, so the errors grow
// until the periodic refresh; the large-error tail (p99, max) is therefore not small.
// What the prediction must never do is invent a surface: a predicted hit brackets a sign
// change of the trilinear field, so the exact first root is there or nearer. The test
// asserts this exactly (no pixel hit by the prediction alone, none more than a voxel in
// front: bisection leaves at most 10 / 2^5 index units, 0.67 voxel of headsq).
// With the default LINEAR solve the prediction errors measure the same (headsq worst
// mismatch 0.198 %, 9.58 % of hits behind; bucky 0.575 %, 12.25 %), but full traversal
// is then 0.02 voxel (median) from the trilinear surface and misses two crossings inside
// one cell, which shows as pixels "in front" or "only predicted" (up to 11 a frame).
// This test found full traversal losing roots that lie on a cell face (Traversal.h,
// fullTraversal): one pixel of headsq in 30 frames was hit by the prediction alone.
#include "pbvrMeasurement.h"

#include "vtkPredictionBufferFrameStatistics.h"

#include <cstdio>

namespace
{
using namespace pbvrMeasurement;

// Upper bounds on the worst predicted frame.
struct Limits
{
  double Mismatch;   // % of pixels
  double Median;     // depth error, voxels
  double P99;        // depth error, voxels
  double OffFarther; // % of the pixels hit by both where the predicted surface is > 1 voxel behind
};

struct Case
{
  const char* Name;
  const char* File;
  double Isovalue;
  Limits Limit;
};

int Rotate(const Case& c)
{
  vtkSmartPointer<vtkImageData> image = ReadVolume(std::string(PBVR_DATA_DIR) + "/" + c.File);
  if (!image)
    return 1;
  const double voxel = MinimumSpacing(image);
  const int frames = 30;

  IsoScene predicted(image, c.Isovalue), full(image, c.Isovalue);
  full.Mapper->PredictionEnabledOff();
  predicted.Mapper->SetIntersectionModeToExact();
  full.Mapper->SetIntersectionModeToExact();
  // The paper's algorithm, whose errors this test characterises: periodic full frames,
  // no certification, every predicted miss searched again, the paper's kappa.
  predicted.Mapper->SetRefreshModeToPeriodic();
  predicted.Mapper->SetFullRefreshInterval(10);
  predicted.Mapper->SetKappaMin(0.1);
  predicted.Mapper->SetKappaMax(0.3);
  predicted.Mapper->CertifyLocalOff();
  predicted.Mapper->RetraverseLostHitsOff();
  predicted.Mapper->SearchNeighbourDepthsOff();
  predicted.Mapper->KeepMissesOff();
  predicted.Mapper->SetRefinementIterations(5); // the limits below were measured with 5
  SetObliqueCamera(predicted.Renderer, image);
  full.Renderer->GetActiveCamera()->DeepCopy(predicted.Renderer->GetActiveCamera());
  const int interval = predicted.Mapper->GetFullRefreshInterval();

  int failed = 0;
  Limits worst = { 0.0, 0.0, 0.0, 0.0 };
  double worstMax = 0.0, worstP95 = 0.0, worstNearer = 0.0;
  vtkIdType onlyPredicted = 0, inFront = 0;
  for (int f = 0; f <= frames; ++f)
  {
    if (f > 0)
    {
      predicted.Renderer->GetActiveCamera()->Azimuth(1.0);
      full.Renderer->GetActiveCamera()->Azimuth(1.0);
    }
    predicted.Window->Render();
    vtkPredictionBufferFrameStatistics* st = predicted.Mapper->GetLastFrameStatistics();
    const bool isPredicted = st->GetPredicted();
    const std::string kind = st->GetFrameKind();
    const vtkTypeInt64 pixLocal = st->GetPixelsLocal(), pixSparse = st->GetPixelsSparse(),
                       pixFull = st->GetPixelsFull();
    full.Window->Render();
    const DepthComparison d = CompareDepths(Unprojector(predicted.Renderer), ReadDepth(predicted.Renderer),
      Unprojector(full.Renderer), ReadDepth(full.Renderer), voxel);
    const double both = std::max<vtkIdType>(1, d.HitsBoth);
    const double farther = 100.0 * d.OffFarther / both, nearer = 100.0 * d.OffNearer / both;
    std::printf("%s frame %2d %-23s local %5lld sparse %5lld full %5lld | mismatch %.3f %% (%lld only predicted, "
                "%lld only full) | depth error (voxels) median %.4f p95 %.3f p99 %.3f max %.3f rmse %.3f | > 1 voxel "
                "behind %.2f %%, in front %.3f %% of %lld\n",
      c.Name, f, kind.c_str(), static_cast<long long>(pixLocal), static_cast<long long>(pixSparse),
      static_cast<long long>(pixFull), d.MismatchPercent(), static_cast<long long>(d.HitsA - d.HitsBoth),
      static_cast<long long>(d.HitsB - d.HitsBoth), d.Median(), d.P95(), d.P99(), d.Max(), d.Rmse(), farther, nearer,
      static_cast<long long>(d.HitsBoth));
    std::fflush(stdout); // keep the lines whole between the mapper's log lines on stderr

    // Frame 0 is full (nothing known); then alpha - 1 predicted frames and a periodic full one.
    const bool expectFull = f % interval == 0;
    const char* expectKind = f == 0 ? "full (no prediction)" : expectFull ? "full (periodic refresh)" : "predicted";
    if (kind != expectKind || isPredicted == expectFull)
    {
      std::cerr << c.Name << " frame " << f << ": kind \"" << kind << "\", expected \"" << expectKind << "\".\n";
      failed = 1;
    }
    if (!isPredicted)
    {
      // A full frame is the reference's computation: the refresh repairs every error.
      if (d.Mismatch != 0 || d.Max() != 0.0)
      {
        std::cerr << c.Name << " frame " << f << ": full frame differs from full traversal (mismatch " << d.Mismatch
                  << " pixels, max depth error " << d.Max() << " voxels).\n";
        failed = 1;
      }
      continue;
    }
    if (pixLocal <= 0 || pixSparse <= 0)
    {
      std::cerr << c.Name << " frame " << f << ": predicted with " << pixLocal << " local and " << pixSparse
                << " sparse pixels; both traversals should be used.\n";
      failed = 1;
    }
    worst.Mismatch = std::max(worst.Mismatch, d.MismatchPercent());
    worst.Median = std::max(worst.Median, d.Median());
    worst.P99 = std::max(worst.P99, d.P99());
    worst.OffFarther = std::max(worst.OffFarther, farther);
    worstNearer = std::max(worstNearer, nearer);
    onlyPredicted += d.HitsA - d.HitsBoth;
    inFront += d.OffNearer;
    worstP95 = std::max(worstP95, d.P95());
    worstMax = std::max(worstMax, d.Max());
  }
  std::printf("%s predicted frames, worst: mismatch %.3f %%, depth error median %.4f, p95 %.3f, p99 %.3f, max %.3f "
              "voxels; > 1 voxel behind %.2f %%, in front %.3f %%\n",
    c.Name, worst.Mismatch, worst.Median, worstP95, worst.P99, worstMax, worst.OffFarther, worstNearer);
  std::fflush(stdout);

  const struct
  {
    const char* What;
    double Got, Limit;
  } checks[] = {
    { "mismatch %", worst.Mismatch, c.Limit.Mismatch },
    { "median depth error (voxels)", worst.Median, c.Limit.Median },
    { "99th percentile depth error (voxels)", worst.P99, c.Limit.P99 },
    { "% of hits > 1 voxel behind", worst.OffFarther, c.Limit.OffFarther },
  };
  for (const auto& k : checks)
    if (!(k.Got < k.Limit))
    {
      std::cerr << c.Name << ": worst " << k.What << " over the predicted frames is " << k.Got << ", expected < "
                << k.Limit << ".\n";
      failed = 1;
    }
  // The prediction invents no surface (see the top of the file).
  if (onlyPredicted != 0 || inFront != 0)
  {
    std::cerr << c.Name << ": over the predicted frames, " << onlyPredicted << " pixels hit where full traversal "
              << "found no surface and " << inFront << " pixels more than a voxel in front of its surface.\n";
    failed = 1;
  }
  return failed;
}

} // namespace

int TestPredictionBufferRotation(int, char*[])
{
  // 256x256, oblique view, 1 degree per frame, the paper's settings (Rotate) and EXACT
  // (alpha 10, kappa 0.1-0.3, 5 bisections). Worst predicted frame measured (CPU backend, Mesa):
  //   headsq 500: mismatch 0.204 %, median 0.0006, p99 117.2, max 142.3 voxels, 9.62 % behind
  //   bucky 80:   mismatch 0.645 %, median 0.0002, p99 23.6,  max 32.2 voxels, 12.38 % behind
  // p95 is 0.006-0.012 voxel one frame after a full frame and reaches 58.2 (headsq) and
  // 18.0 (bucky) voxels at the end of a refresh period. The limits leave 25-50 % above
  // the measured figures (the frames are deterministic; the margin is for legitimate
  // changes of the traversal). A local traversal that loses its walk toward the eye
  // measured mismatch 20.4 % / 4.2 %, median 44 / 4 voxels, 98 % / 59 % behind. The
  // median bounds the refinement: 5 bisections of a step of at most 10 voxels, then a
  // linear solve.
  const Case cases[] = {
    { "headsq", "headsq/headsq.vti", 500.0, { 0.3, 0.005, 150.0, 12.0 } },
    { "bucky", "bucky/bucky.vti", 80.0, { 1.0, 0.005, 30.0, 16.0 } },
  };
  int failed = 0;
  for (const Case& c : cases)
    failed |= Rotate(c);
  return failed;
}
