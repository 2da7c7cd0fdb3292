// Parallel projection: bucky (uint8, isovalue 80) inside its outline. Parallel rays start
// on the camera plane rather than at the eye; the outline, drawn by OpenGL with the same
// projection, shows that the cast rays match it.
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
#include "vtkXMLImageDataReader.h"

int TestPredictionBufferParallel(int argc, char* argv[])
{
  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(PBVR_DATA_DIR "/bucky/bucky.vti");

  vtkNew<vtkPredictionBufferVolumeMapper> mapper;
  mapper->SetInputConnection(reader->GetOutputPort());
  vtkNew<vtkColorTransferFunction> colour;
  colour->AddRGBPoint(80.0, 0.4, 0.7, 1.0);
  vtkNew<vtkVolumeProperty> property;
  property->SetColor(colour);
  property->ShadeOn();
  property->SetInterpolationTypeToLinear();
  property->GetIsoSurfaceValues()->SetValue(0, 80.0);
  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);
  volume->SetProperty(property);

  vtkNew<vtkOutlineSource> outline;
  reader->Update();
  outline->SetBounds(reader->GetOutput()->GetBounds());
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

  vtkCamera* camera = renderer->GetActiveCamera();
  camera->ParallelProjectionOn();
  renderer->ResetCamera();
  camera->Azimuth(35);
  camera->Elevation(25);
  camera->OrthogonalizeViewUp();
  renderer->ResetCameraClippingRange();
  window->Render();

  // VTK 9.2's image comparison forgives a pixel whose 3x3 mean differs by less than 105
  // (of 765, summed over RGB) or that matches within a shift of 2 pixels. The outline is
  // rasterised by OpenGL; 1.0 leaves room for drivers' line rules. Calibrated: the
  // surface moved one voxel against the outline scores 2.7, rays cast from the eye (as
  // for perspective) 504.
  const int result = vtkRegressionTestImageThreshold(window, 1.0);
  if (result == vtkRegressionTester::DO_INTERACTOR)
    interactor->Start();
  return !result;
}
