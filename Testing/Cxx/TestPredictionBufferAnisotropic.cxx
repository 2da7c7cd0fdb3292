// Anisotropic spacing (1, 2, 0.5): a sphere in world space sampled on a 48 x 40 x 100
// grid whose box is 47 x 78 x 49.5. The surface must look round (spacing applied to the
// rays and to the normals) and sit centred in the box's outline; a mapper that ignored
// the spacing would draw a 47 x 39 x 99 ellipsoid.
#include "vtkPredictionBufferVolumeMapper.h"

#include "vtkActor.h"
#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkContourValues.h"
#include "vtkImageData.h"
#include "vtkNew.h"
#include "vtkOutlineSource.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkRegressionTestImage.h"
#include "vtkRenderWindow.h"
#include "vtkRenderWindowInteractor.h"
#include "vtkRenderer.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <cmath>

int TestPredictionBufferAnisotropic(int argc, char* argv[])
{
  const int dims[3] = { 48, 40, 100 };
  const double spacing[3] = { 1.0, 2.0, 0.5 };
  vtkNew<vtkImageData> image;
  image->SetDimensions(dims);
  image->SetSpacing(spacing);
  image->AllocateScalars(VTK_FLOAT, 1);
  double centre[3];
  for (int a = 0; a < 3; ++a)
    centre[a] = 0.5 * (dims[a] - 1) * spacing[a];
  auto* v = static_cast<float*>(image->GetScalarPointer());
  for (int k = 0; k < dims[2]; ++k)
    for (int j = 0; j < dims[1]; ++j)
      for (int i = 0; i < dims[0]; ++i)
      {
        const double x = i * spacing[0] - centre[0], y = j * spacing[1] - centre[1], z = k * spacing[2] - centre[2];
        *v++ = float(std::sqrt(x * x + y * y + z * z));
      }
  const double iso = 20.0;

  vtkNew<vtkPredictionBufferVolumeMapper> mapper;
  mapper->SetInputData(image);
  vtkNew<vtkColorTransferFunction> colour;
  colour->AddRGBPoint(iso, 0.9, 0.6, 0.3);
  vtkNew<vtkVolumeProperty> property;
  property->SetColor(colour);
  property->ShadeOn();
  property->SetInterpolationTypeToLinear();
  property->GetIsoSurfaceValues()->SetValue(0, iso);
  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);
  volume->SetProperty(property);

  vtkNew<vtkOutlineSource> outline;
  outline->SetBounds(image->GetBounds());
  vtkNew<vtkPolyDataMapper> outlineMapper;
  outlineMapper->SetInputConnection(outline->GetOutputPort());
  vtkNew<vtkActor> outlineActor;
  outlineActor->SetMapper(outlineMapper);
  outlineActor->GetProperty()->SetColor(1.0, 1.0, 0.3);

  vtkNew<vtkRenderer> renderer;
  renderer->AddVolume(volume);
  renderer->AddActor(outlineActor);
  renderer->SetBackground(0.1, 0.1, 0.2);
  vtkNew<vtkRenderWindow> window;
  window->SetSize(300, 300);
  window->AddRenderer(renderer);
  vtkNew<vtkRenderWindowInteractor> interactor;
  interactor->SetRenderWindow(window);
  renderer->ResetCamera();
  renderer->GetActiveCamera()->Azimuth(25);
  renderer->GetActiveCamera()->Elevation(20);
  renderer->GetActiveCamera()->OrthogonalizeViewUp();
  renderer->ResetCameraClippingRange();
  window->Render();

  // VTK 9.2's image comparison forgives a pixel whose 3x3 mean differs by less than 105
  // (of 765, summed over RGB) or that matches within a shift of 2 pixels. The outline is
  // rasterised by OpenGL; 1.0 leaves room for drivers' line rules. Calibrated: the sphere
  // moved one voxel (2) along y scores 21, stretched by 2 % along y 3.6.
  const int result = vtkRegressionTestImageThreshold(window, 1.0);
  if (result == vtkRegressionTester::DO_INTERACTOR)
    interactor->Start();
  return !result;
}
