// Shared by the regression image tests: a distance field, an isosurface scene in a
// 300 x 300 window, the data's outline, the camera turn most views use, and the
// comparison with the baseline image. What is particular to a scene stays in its test.
// pbvrMeasurement.h builds its scene on the same volume (IsoVolume).
#ifndef pbvrImageTest_h
#define pbvrImageTest_h

#include "vtkPredictionBufferVolumeMapper.h"

#include "vtkActor.h"
#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkContourValues.h"
#include "vtkImageData.h"
#include "vtkMath.h"
#include "vtkNew.h"
#include "vtkOutlineSource.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkRegressionTestImage.h"
#include "vtkRenderWindow.h"
#include "vtkRenderWindowInteractor.h"
#include "vtkRenderer.h"
#include "vtkSmartPointer.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <cmath>

namespace pbvrImageTest
{

/// Allocates float scalars over the extent of `image` (its origin and spacing set) and
/// fills them with the world distance to `centre`: the isosurface at r is a sphere of
/// radius r.
inline void FillDistance(vtkImageData* image, const double centre[3])
{
  image->AllocateScalars(VTK_FLOAT, 1);
  const int* e = image->GetExtent();
  auto* v = static_cast<float*>(image->GetScalarPointer());
  for (int k = e[4]; k <= e[5]; ++k)
    for (int j = e[2]; j <= e[3]; ++j)
      for (int i = e[0]; i <= e[1]; ++i)
      {
        const int ijk[3] = { i, j, k };
        double x[3];
        image->TransformIndexToPhysicalPoint(ijk, x);
        *v++ = float(std::sqrt(vtkMath::Distance2BetweenPoints(x, centre)));
      }
}

/// 64^3 voxels of the distance to their centre: the isosurface at r is a sphere of
/// radius r voxels.
inline vtkSmartPointer<vtkImageData> SphereField()
{
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(64, 64, 64);
  const double centre[3] = { 31.5, 31.5, 31.5 };
  FillDistance(image, centre);
  return image;
}

/// One shaded isosurface of one colour (also the volume of pbvrMeasurement::IsoScene).
/// The caller gives the mapper its input.
struct IsoVolume
{
  vtkNew<vtkPredictionBufferVolumeMapper> Mapper;
  vtkNew<vtkColorTransferFunction> Colour;
  vtkNew<vtkVolumeProperty> Property;
  vtkNew<vtkVolume> Volume;

  IsoVolume(double isovalue, double r, double g, double b)
  {
    this->Colour->AddRGBPoint(isovalue, r, g, b);
    this->Property->SetColor(this->Colour);
    this->Property->ShadeOn();
    this->Property->SetInterpolationTypeToLinear();
    this->Property->GetIsoSurfaceValues()->SetValue(0, isovalue);
    this->Volume->SetMapper(this->Mapper);
    this->Volume->SetProperty(this->Property);
  }
};

/// The volume in a renderer of a 300 x 300 window. With `interactive` the window has an
/// interactor (frames are then still unless one interacts; without it, frames with
/// camera motion are predicted).
struct IsoScene : IsoVolume
{
  vtkNew<vtkRenderer> Renderer;
  vtkNew<vtkRenderWindow> Window;
  vtkSmartPointer<vtkRenderWindowInteractor> Interactor;

  IsoScene(double isovalue, double r, double g, double b, bool interactive = true)
    : IsoVolume(isovalue, r, g, b)
  {
    this->Renderer->AddVolume(this->Volume);
    this->Renderer->SetBackground(0.1, 0.1, 0.2);
    this->Window->SetSize(300, 300);
    this->Window->AddRenderer(this->Renderer);
    if (interactive)
    {
      this->Interactor = vtkSmartPointer<vtkRenderWindowInteractor>::New();
      this->Interactor->SetRenderWindow(this->Window);
    }
  }

  vtkCamera* Camera() { return this->Renderer->GetActiveCamera(); }
};

/// The box of `bounds` in yellow lines.
inline vtkSmartPointer<vtkActor> OutlineActor(const double bounds[6])
{
  vtkNew<vtkOutlineSource> outline;
  outline->SetBounds(bounds);
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputConnection(outline->GetOutputPort());
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetColor(1.0, 1.0, 0.3);
  return actor;
}

/// Resets the camera of `ren` to its props, turns it about the focal point and dollies
/// it (a dolly of 1 is left out), then fits the clipping range.
inline void TurnCamera(vtkRenderer* ren, double azimuth, double elevation, double dolly = 1.0)
{
  vtkCamera* camera = ren->GetActiveCamera();
  ren->ResetCamera();
  camera->Azimuth(azimuth);
  camera->Elevation(elevation);
  camera->OrthogonalizeViewUp();
  if (dolly != 1.0)
    camera->Dolly(dolly);
  ren->ResetCameraClippingRange();
}

/// Compares `window` with the test's baseline image (vtkRegressionTestImageThreshold)
/// and returns the test's exit status; with -I, starts the window's interactor.
inline int CompareWithBaseline(int argc, char* argv[], vtkRenderWindow* window, double threshold)
{
  const int result = vtkRegressionTestImageThreshold(window, threshold);
  if (result == vtkRegressionTester::DO_INTERACTOR)
    window->GetInteractor()->Start();
  return !result;
}

} // namespace pbvrImageTest

#endif
