// The mapper at the extremes (issue 6), each case against a reference rendering of the
// same world-space surface, compared in voxels (pbvrMeasurement::CompareDepths):
//  - a direction matrix that flips x, one that rotates 90 degrees about z, and negative
//    spacing: the same world field sampled on the transformed grid renders the same
//    surface (<= 2 mismatched pixels, max depth error 0.01 voxel), and the same grid with
//    its direction ignored does not (> 100 mismatched pixels): the mapper honours it;
//  - spacing 1e-6 and 1e6 against spacing 1 (camera reset to the data);
//  - extents that do not start at 0 against extent 0 with the origin moved;
//  - origin 1e7 against origin 0 with the camera moved with the data, over a 10-frame
//    orbit of predicted frames: no shimmer, no shift;
//  - a window resized every frame (each frame invalidated, "viewport size changed", and
//    hits), and a 1 x 1 window whose one pixel sees the sphere.
#include "pbvrMeasurement.h"

#include "vtkPredictionBufferFrameStatistics.h"

#include <cstring>
#include <iostream>

namespace
{

/// A sphere of radius 8 (world units times `scale`) about an off-centre world point,
/// sampled on `image` (its geometry set), through its index -> physical transform.
void FillSphere(vtkImageData* image, double scale = 1.0)
{
  const double c[3] = { 13.0 * scale, 11.0 * scale, 12.5 * scale };
  pbvrImageTest::FillDistance(image, c);
}

struct Comparison
{
  pbvrMeasurement::DepthComparison c;
  bool Ok(int maxMismatch, double maxVoxels) const
  {
    return this->c.HitsBoth > 200 && this->c.Mismatch <= maxMismatch && this->c.Max() <= maxVoxels;
  }
};

/// Renders `a` and `b` in scenes of their own with the same camera (reset to a's bounds,
/// turned) and compares the depths.
Comparison RenderBoth(vtkImageData* a, vtkImageData* b, double iso, double voxel, const char* what)
{
  pbvrMeasurement::IsoScene sa(a, iso, 160, 160), sb(b, iso, 160, 160);
  pbvrMeasurement::SetObliqueCamera(sa.Renderer, a);
  sb.Renderer->GetActiveCamera()->DeepCopy(sa.Renderer->GetActiveCamera());
  sa.Window->Render();
  sb.Window->Render();
  Comparison r;
  r.c = pbvrMeasurement::CompareDepths(pbvrMeasurement::Unprojector(sa.Renderer), pbvrMeasurement::ReadDepth(sa.Renderer),
    pbvrMeasurement::Unprojector(sb.Renderer), pbvrMeasurement::ReadDepth(sb.Renderer), voxel);
  std::cout << what << ": hits " << r.c.HitsA << " / " << r.c.HitsB << ", mismatch " << r.c.Mismatch
            << " pixels, depth error max " << r.c.Max() << " voxel, median " << r.c.Median() << "\n";
  return r;
}

vtkSmartPointer<vtkImageData> Grid(const int dims[3], const double origin[3], const double spacing[3],
  const double* direction = nullptr)
{
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(dims[0], dims[1], dims[2]);
  image->SetOrigin(origin[0], origin[1], origin[2]);
  image->SetSpacing(spacing[0], spacing[1], spacing[2]);
  if (direction)
    image->SetDirectionMatrix(direction);
  return image;
}

} // namespace

int TestPredictionBufferExtremes(int, char*[])
{
  int failures = 0;
  auto check = [&](bool ok, const char* what) {
    if (!ok)
    {
      std::cerr << "FAILED: " << what << "\n";
      ++failures;
    }
  };
  const int dims[3] = { 27, 25, 26 };
  const double zero[3] = { 0, 0, 0 }, one[3] = { 1, 1, 1 };
  vtkSmartPointer<vtkImageData> plain = Grid(dims, zero, one);
  FillSphere(plain);

  // Direction matrices and negative spacing: the same world box, sampled the other way.
  {
    const double flipX[9] = { -1, 0, 0, 0, 1, 0, 0, 0, 1 };
    const double originFlip[3] = { 26, 0, 0 };
    vtkSmartPointer<vtkImageData> flipped = Grid(dims, originFlip, one, flipX);
    FillSphere(flipped);
    check(RenderBoth(plain, flipped, 8.0, 1.0, "direction flips x").Ok(2, 0.01), "direction flips x");
    flipped->SetDirectionMatrix(1, 0, 0, 0, 1, 0, 0, 0, 1); // the same samples, direction ignored
    const Comparison ignored = RenderBoth(plain, flipped, 8.0, 1.0, "  (the same grid with its direction ignored)");
    check(ignored.c.Mismatch > 100, "ignoring the direction should change the picture");

    const double rotZ[9] = { 0, -1, 0, 1, 0, 0, 0, 0, 1 }; // index x -> world y, index y -> world -x
    const int dimsRot[3] = { dims[1], dims[0], dims[2] };
    const double originRot[3] = { 26, 0, 0 };
    vtkSmartPointer<vtkImageData> rotated = Grid(dimsRot, originRot, one, rotZ);
    FillSphere(rotated);
    check(RenderBoth(plain, rotated, 8.0, 1.0, "direction rotates 90 degrees about z").Ok(2, 0.01),
      "direction rotation");

    const double negative[3] = { -1, 1, 1 };
    vtkSmartPointer<vtkImageData> neg = Grid(dims, originFlip, negative);
    FillSphere(neg);
    check(RenderBoth(plain, neg, 8.0, 1.0, "negative spacing (-1, 1, 1)").Ok(2, 0.01), "negative spacing");
  }
  // Spacing 1e-6 and 1e6: the field scales with the spacing, and so does the isovalue.
  for (double s : { 1e-6, 1e6 })
  {
    const double sp[3] = { s, s, s };
    vtkSmartPointer<vtkImageData> scaled = Grid(dims, zero, sp);
    FillSphere(scaled, s);
    pbvrMeasurement::IsoScene sa(plain, 8.0, 160, 160), sb(scaled, 8.0 * s, 160, 160);
    pbvrMeasurement::SetObliqueCamera(sa.Renderer, plain);
    pbvrMeasurement::SetObliqueCamera(sb.Renderer, scaled);
    sa.Window->Render();
    sb.Window->Render();
    // Both in voxels: the scaled scene's world distances divided by its spacing.
    const pbvrMeasurement::DepthComparison a = pbvrMeasurement::CompareDepths(pbvrMeasurement::Unprojector(sa.Renderer),
      pbvrMeasurement::ReadDepth(sa.Renderer), pbvrMeasurement::Unprojector(sa.Renderer),
      pbvrMeasurement::ReadDepth(sb.Renderer), 1.0);
    std::cout << "spacing " << s << " vs 1: hits " << a.HitsA << " / " << a.HitsB << ", mismatch " << a.Mismatch
              << " pixels, window depth difference (as voxels of the unit scene) max " << a.Max() << "\n";
    check(a.HitsBoth > 200 && a.Mismatch <= 2 && a.Max() <= 0.01, s < 1 ? "spacing 1e-6" : "spacing 1e6");
  }
  // Extents that do not start at 0, the origin moved so the world box is the same.
  {
    vtkNew<vtkImageData> shifted;
    shifted->SetExtent(10, 10 + dims[0] - 1, -5, -5 + dims[1] - 1, 100, 100 + dims[2] - 1);
    shifted->SetOrigin(-10, 5, -100);
    FillSphere(shifted);
    check(RenderBoth(plain, shifted, 8.0, 1.0, "extent (10, -5, 100) vs 0").Ok(0, 1e-3), "extent not at 0");
  }
  // Origin 1e7, the camera moved with the data, over an orbit of predicted frames.
  {
    const double far[3] = { 1e7, -1e7, 1e7 };
    vtkSmartPointer<vtkImageData> away = Grid(dims, far, one);
    {
      const double c[3] = { 1e7 + 13.0, -1e7 + 11.0, 1e7 + 12.5 };
      pbvrImageTest::FillDistance(away, c);
    }
    pbvrMeasurement::IsoScene sa(plain, 8.0, 160, 160), sb(away, 8.0, 160, 160);
    pbvrMeasurement::SetObliqueCamera(sa.Renderer, plain);
    double worst = 0.0;
    vtkIdType worstMismatch = 0, predicted = 0;
    for (int f = 0; f < 10; ++f)
    {
      if (f > 0)
        sa.Renderer->GetActiveCamera()->Azimuth(1.0);
      vtkCamera* ca = sa.Renderer->GetActiveCamera();
      vtkCamera* cb = sb.Renderer->GetActiveCamera();
      cb->DeepCopy(ca);
      double p[3], fp[3];
      ca->GetPosition(p);
      ca->GetFocalPoint(fp);
      cb->SetPosition(p[0] + far[0], p[1] + far[1], p[2] + far[2]);
      cb->SetFocalPoint(fp[0] + far[0], fp[1] + far[1], fp[2] + far[2]);
      sa.Renderer->ResetCameraClippingRange();
      sb.Renderer->ResetCameraClippingRange();
      sa.Window->Render();
      sb.Window->Render();
      predicted += sb.Mapper->GetLastFrameStatistics()->GetPredicted();
      // Each pixel's hit point in both scenes, the far scene's moved back by the offset.
      const pbvrMeasurement::Unprojector ua(sa.Renderer), ub(sb.Renderer);
      const std::vector<float> za = pbvrMeasurement::ReadDepth(sa.Renderer), zb = pbvrMeasurement::ReadDepth(sb.Renderer);
      vtkIdType both = 0, mismatch = 0;
      for (int y = 0; y < ua.Height; ++y)
        for (int x = 0; x < ua.Width; ++x)
        {
          const size_t i = size_t(y) * ua.Width + x;
          const bool ha = za[i] < 1.0f, hb = zb[i] < 1.0f;
          mismatch += ha != hb;
          if (!ha || !hb)
            continue;
          ++both;
          double pa[3], pb[3];
          ua.WorldPoint(x, y, za[i], pa);
          ub.WorldPoint(x, y, zb[i], pb);
          for (int k = 0; k < 3; ++k)
            pb[k] -= far[k];
          worst = std::max(worst, std::sqrt(vtkMath::Distance2BetweenPoints(pa, pb)));
        }
      worstMismatch = std::max(worstMismatch, mismatch);
      check(both > 200, "origin 1e7: hits");
    }
    // The far scene's window depth goes through 24-bit depth and a double unprojection of
    // points near 1e7 (an ulp of 2e-9): what remains is the mapper's own difference.
    std::cout << "origin 1e7 vs 0, 10 frames (" << predicted << " predicted): worst mismatch " << worstMismatch
              << " pixels, worst hit-point distance " << worst << " voxel\n";
    check(predicted >= 7 && worstMismatch <= 2 && worst <= 0.01, "origin 1e7: no shimmer, no shift");
  }
  // A window resized every frame, then a 1 x 1 window.
  {
    pbvrMeasurement::IsoScene s(plain, 8.0, 120, 120);
    pbvrMeasurement::SetObliqueCamera(s.Renderer, plain);
    for (int f = 0; f < 6; ++f)
    {
      s.Window->SetSize(120 + 13 * f, 120 - 9 * f);
      s.Renderer->GetActiveCamera()->Azimuth(0.5);
      s.Window->Render();
      vtkPredictionBufferFrameStatistics* st = s.Mapper->GetLastFrameStatistics();
      const bool ok = st->GetHits() > 200 && (f == 0 || std::strcmp(st->GetInvalidationReason(), "viewport size changed") == 0);
      std::cout << "resize frame " << f << ": " << 120 + 13 * f << "x" << 120 - 9 * f << ", " << st->GetHits()
                << " hits, " << st->GetFrameKind() << " (" << st->GetInvalidationReason() << ")\n";
      check(ok, "resize every frame");
    }
    s.Window->SetSize(1, 1);
    s.Renderer->ResetCamera(plain->GetBounds());
    s.Renderer->GetActiveCamera()->SetFocalPoint(13.0, 11.0, 12.5);
    s.Renderer->ResetCameraClippingRange();
    s.Window->Render();
    const std::vector<float> z = pbvrMeasurement::ReadDepth(s.Renderer);
    std::cout << "1x1 window: depth " << (z.empty() ? -1.0f : z[0]) << ", " << s.Mapper->GetLastFrameStatistics()->GetHits()
              << " hit\n";
    check(z.size() == 1 && z[0] < 1.0f && s.Mapper->GetLastFrameStatistics()->GetHits() == 1, "1x1 window");
  }
  std::cout << (failures ? "FAILED: " : "passed: ") << failures << " failure(s)\n";
  return failures ? EXIT_FAILURE : EXIT_SUCCESS;
}
