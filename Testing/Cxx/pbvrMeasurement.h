// Shared by the measurement tests: loading the volumes, an isosurface scene in its own
// window, and the comparison of two window depth buffers in voxel units (DESIGN.md,
// "Accuracy vocabulary": mismatch %, depth error).
#ifndef pbvrMeasurement_h
#define pbvrMeasurement_h

#include "pbvrImageTest.h"

#include "vtkCamera.h"
#include "vtkImageData.h"
#include "vtkMath.h"
#include "vtkMatrix4x4.h"
#include "vtkNew.h"
#include "vtkPointData.h"
#include "vtkRenderWindow.h"
#include "vtkRenderer.h"
#include "vtkSmartPointer.h"
#include "vtkUnsignedCharArray.h"
#include "vtkXMLImageDataReader.h"
#include "vtksys/SystemTools.hxx"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

namespace pbvrMeasurement
{

/// The volume at `path`, or null (with a message) when the file is absent.
inline vtkSmartPointer<vtkImageData> ReadVolume(const std::string& path)
{
  if (!vtksys::SystemTools::FileExists(path, true))
  {
    std::cout << "Volume not found: " << path << "\n";
    return nullptr;
  }
  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkSmartPointer<vtkImageData> image = reader->GetOutput();
  if (!image || !image->GetPointData()->GetScalars())
  {
    std::cout << "Volume without scalars: " << path << "\n";
    return nullptr;
  }
  return image;
}

inline double MinimumSpacing(vtkImageData* image)
{
  const double* s = image->GetSpacing();
  return std::min(std::abs(s[0]), std::min(std::abs(s[1]), std::abs(s[2])));
}

/// One isosurface volume in a renderer of its own window: no interactor, so frames with
/// camera motion are predicted.
struct IsoScene : pbvrImageTest::IsoVolume
{
  vtkNew<vtkRenderer> Renderer;
  vtkNew<vtkRenderWindow> Window;

  IsoScene(vtkImageData* image, double isovalue, int width = 256, int height = 256)
    : pbvrImageTest::IsoVolume(isovalue, 0.9, 0.75, 0.6)
  {
    this->Mapper->SetInputData(image);
    this->Renderer->AddVolume(this->Volume);
    this->Renderer->SetBackground(0.1, 0.1, 0.2);
    this->Window->SetSize(width, height);
    // One sample per pixel: depth and colour are read back pixel by pixel.
    this->Window->SetMultiSamples(0);
    this->Window->AddRenderer(this->Renderer);
  }
};

/// An oblique view of `image`: the camera of the depth comparisons.
inline void SetObliqueCamera(vtkRenderer* ren, vtkImageData* image)
{
  ren->ResetCamera(image->GetBounds());
  vtkCamera* cam = ren->GetActiveCamera();
  cam->Azimuth(30.0);
  cam->Elevation(20.0);
  cam->OrthogonalizeViewUp();
  ren->ResetCameraClippingRange(image->GetBounds());
}

/// The window depth of the whole viewport of `ren` (bottom row first).
inline std::vector<float> ReadDepth(vtkRenderer* ren)
{
  int w = 0, h = 0, x0 = 0, y0 = 0;
  ren->GetTiledSizeAndOrigin(&w, &h, &x0, &y0);
  std::vector<float> z(size_t(w) * size_t(h));
  ren->GetRenderWindow()->GetZbufferData(x0, y0, x0 + w - 1, y0 + h - 1, z.data());
  return z;
}

/// The RGB colour of the whole viewport of `ren` (bottom row first).
inline std::vector<unsigned char> ReadColour(vtkRenderer* ren)
{
  int w = 0, h = 0, x0 = 0, y0 = 0;
  ren->GetTiledSizeAndOrigin(&w, &h, &x0, &y0);
  vtkNew<vtkUnsignedCharArray> rgb;
  ren->GetRenderWindow()->GetPixelData(x0, y0, x0 + w - 1, y0 + h - 1, 0, rgb, 0);
  return std::vector<unsigned char>(rgb->GetPointer(0), rgb->GetPointer(0) + 3 * size_t(w) * size_t(h));
}

/// Maps window depths of one renderer's pixels back to world points through its camera
/// as it was for the last frame.
class Unprojector
{
public:
  explicit Unprojector(vtkRenderer* ren)
  {
    int x0 = 0, y0 = 0;
    ren->GetTiledSizeAndOrigin(&this->Width, &this->Height, &x0, &y0);
    vtkMatrix4x4::DeepCopy(this->ClipToWorld,
      ren->GetActiveCamera()->GetCompositeProjectionTransformMatrix(double(this->Width) / this->Height, -1, 1));
    vtkMatrix4x4::Invert(this->ClipToWorld, this->ClipToWorld);
  }

  void WorldPoint(int x, int y, float z, double p[3]) const
  {
    // Pixel centres, as both the rasteriser and the mapper's rays sample them.
    const double ndc[4] = { 2.0 * (x + 0.5) / this->Width - 1.0, 2.0 * (y + 0.5) / this->Height - 1.0,
      2.0 * double(z) - 1.0, 1.0 };
    double h[4];
    vtkMatrix4x4::MultiplyPoint(this->ClipToWorld, ndc, h);
    for (int k = 0; k < 3; ++k)
      p[k] = h[k] / h[3];
  }

  int Width = 0, Height = 0;

private:
  double ClipToWorld[16];
};

inline double Percentile(std::vector<double> v, double q)
{
  if (v.empty())
    return 0.0;
  const size_t k = std::min(v.size() - 1, size_t(q * double(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

/// Hit masks and depth differences of two renderings of the same view.
struct DepthComparison
{
  vtkIdType Pixels = 0;
  vtkIdType HitsA = 0, HitsB = 0, HitsBoth = 0, Mismatch = 0;
  std::vector<double> Voxels; ///< |depth A - depth B| along the pixel's ray, in voxels, where both hit
  /// Pixels hit by both whose depths differ by more than one voxel: A nearer, A farther.
  vtkIdType OffNearer = 0, OffFarther = 0;

  double MismatchPercent() const { return this->Pixels ? 100.0 * this->Mismatch / this->Pixels : 0.0; }
  double Median() const { return Percentile(this->Voxels, 0.5); }
  double P95() const { return Percentile(this->Voxels, 0.95); }
  double P99() const { return Percentile(this->Voxels, 0.99); }
  double Max() const
  {
    return this->Voxels.empty() ? 0.0 : *std::max_element(this->Voxels.begin(), this->Voxels.end());
  }
  double Rmse() const
  {
    double s = 0.0;
    for (double d : this->Voxels)
      s += d * d;
    return this->Voxels.empty() ? 0.0 : std::sqrt(s / this->Voxels.size());
  }
};

/// Compares two depth images of views of the same size. A pixel is hit where its depth
/// is below 1 (the cleared value). Both depths of a pixel unproject onto the same pixel
/// ray, so their distance is the distance along the ray.
inline DepthComparison CompareDepths(const Unprojector& a, const std::vector<float>& za, const Unprojector& b,
  const std::vector<float>& zb, double voxelSize)
{
  DepthComparison c;
  c.Pixels = vtkIdType(za.size());
  for (int y = 0; y < a.Height; ++y)
    for (int x = 0; x < a.Width; ++x)
    {
      const size_t i = size_t(y) * a.Width + x;
      const bool ha = za[i] < 1.0f, hb = zb[i] < 1.0f;
      c.HitsA += ha;
      c.HitsB += hb;
      c.Mismatch += ha != hb;
      if (!ha || !hb)
        continue;
      ++c.HitsBoth;
      double pa[3], pb[3];
      a.WorldPoint(x, y, za[i], pa);
      b.WorldPoint(x, y, zb[i], pb);
      const double d = std::sqrt(vtkMath::Distance2BetweenPoints(pa, pb)) / voxelSize;
      c.Voxels.push_back(d);
      c.OffNearer += d > 1.0 && za[i] < zb[i];
      c.OffFarther += d > 1.0 && za[i] > zb[i];
    }
  return c;
}

} // namespace pbvrMeasurement

#endif
