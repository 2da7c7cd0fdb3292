// An image whose extent does not start at 0 and whose origin is not 0: the cast
// isosurface must lie where vtkFlyingEdges3D puts the same isosurface (rings of it drawn
// on top) and inside the data's outline. An index -> world error of even one voxel shows
// as rings coming off the shaded surface or hidden under it.
#include "vtkPredictionBufferVolumeMapper.h"

#include "vtkActor.h"
#include "vtkAppendPolyData.h"
#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkContourValues.h"
#include "vtkCutter.h"
#include "vtkFlyingEdges3D.h"
#include "vtkImageData.h"
#include "vtkMath.h"
#include "vtkNew.h"
#include "vtkOutlineSource.h"
#include "vtkPlane.h"
#include "vtkPolyDataMapper.h"
#include "vtkProperty.h"
#include "vtkRegressionTestImage.h"
#include "vtkRenderWindow.h"
#include "vtkRenderWindowInteractor.h"
#include "vtkRenderer.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"

#include <cmath>

int TestPredictionBufferExtentOrigin(int argc, char* argv[])
{
  vtkNew<vtkImageData> image;
  image->SetExtent(10, 73, -5, 58, 3, 66);
  image->SetOrigin(-40.0, 25.0, 12.5);
  image->SetSpacing(0.75, 0.75, 0.75);
  image->AllocateScalars(VTK_FLOAT, 1);
  // Distance to a world point off the box's centre (at index 30, 20, 40), so that a
  // surface shifted by the extent start or the origin cannot land back in place.
  const int centreIndex[3] = { 30, 20, 40 };
  double centre[3];
  image->TransformIndexToPhysicalPoint(centreIndex, centre);
  auto* v = static_cast<float*>(image->GetScalarPointer());
  for (int k = 3; k <= 66; ++k)
    for (int j = -5; j <= 58; ++j)
      for (int i = 10; i <= 73; ++i)
      {
        const int ijk[3] = { i, j, k };
        double x[3];
        image->TransformIndexToPhysicalPoint(ijk, x);
        *v++ = float(std::sqrt(vtkMath::Distance2BetweenPoints(x, centre)));
      }
  const double iso = 12.0;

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

  // The reference: vtkFlyingEdges3D's surface of the same data, cut into rings by planes
  // 3 apart through the centre (normals x and y). The rings are pulled slightly toward
  // the camera: their chords lie a hair inside the curved surface, and the rings on the
  // back of the sphere must stay hidden by it.
  vtkNew<vtkFlyingEdges3D> contour;
  contour->SetInputData(image);
  contour->SetValue(0, iso);
  contour->ComputeNormalsOff();
  vtkNew<vtkAppendPolyData> rings;
  for (int a = 0; a < 2; ++a)
  {
    vtkNew<vtkPlane> plane;
    plane->SetOrigin(centre);
    double normal[3] = { 0.0, 0.0, 0.0 };
    normal[a] = 1.0;
    plane->SetNormal(normal);
    vtkNew<vtkCutter> cutter;
    cutter->SetInputConnection(contour->GetOutputPort());
    cutter->SetCutFunction(plane);
    cutter->GenerateValues(7, -9.0, 9.0);
    rings->AddInputConnection(cutter->GetOutputPort());
  }
  vtkNew<vtkPolyDataMapper> ringMapper;
  ringMapper->SetInputConnection(rings->GetOutputPort());
  ringMapper->ScalarVisibilityOff();
  ringMapper->SetResolveCoincidentTopologyToPolygonOffset();
  ringMapper->SetRelativeCoincidentTopologyLineOffsetParameters(-2.0, -12.0);
  vtkNew<vtkActor> ringActor;
  ringActor->SetMapper(ringMapper);
  ringActor->GetProperty()->SetColor(0.1, 0.2, 0.9);
  ringActor->GetProperty()->SetLineWidth(2.0);
  ringActor->GetProperty()->LightingOff();

  vtkNew<vtkOutlineSource> outline;
  outline->SetBounds(image->GetBounds());
  vtkNew<vtkPolyDataMapper> outlineMapper;
  outlineMapper->SetInputConnection(outline->GetOutputPort());
  vtkNew<vtkActor> outlineActor;
  outlineActor->SetMapper(outlineMapper);
  outlineActor->GetProperty()->SetColor(1.0, 1.0, 0.3);

  vtkNew<vtkRenderer> renderer;
  renderer->AddVolume(volume);
  renderer->AddActor(ringActor);
  renderer->AddActor(outlineActor);
  renderer->SetBackground(0.1, 0.1, 0.2);
  vtkNew<vtkRenderWindow> window;
  window->SetSize(300, 300);
  window->AddRenderer(renderer);
  vtkNew<vtkRenderWindowInteractor> interactor;
  interactor->SetRenderWindow(window);
  renderer->ResetCamera();
  renderer->GetActiveCamera()->Azimuth(30);
  renderer->GetActiveCamera()->Elevation(20);
  renderer->GetActiveCamera()->OrthogonalizeViewUp();
  renderer->GetActiveCamera()->Dolly(1.2);
  renderer->ResetCameraClippingRange();
  window->Render();

  // VTK 9.2's image comparison forgives a pixel whose 3x3 mean differs by less than 105
  // (of 765, summed over RGB) or that matches within a shift of 2 pixels. The rings and
  // the outline are rasterised by OpenGL (line width 1 instead of 2 scores 0); 5 leaves
  // room for drivers. Calibrated: the surface moved half a voxel along x scores 44, one
  // voxel along x 100, one voxel along z 153; a fifth of a voxel scores 0.
  const int result = vtkRegressionTestImageThreshold(window, 5.0);
  if (result == vtkRegressionTester::DO_INTERACTOR)
    interactor->Start();
  return !result;
}
