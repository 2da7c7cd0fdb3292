// A real CT volume: the skin of headsq (int16, spacing 3.2 x 3.2 x 1.5) at isovalue 500,
// shaded, seen from the front-left as in VTK's Medical examples.
#include "vtkPredictionBufferVolumeMapper.h"

#include "vtkCamera.h"
#include "vtkColorTransferFunction.h"
#include "vtkContourValues.h"
#include "vtkNew.h"
#include "vtkRegressionTestImage.h"
#include "vtkRenderWindow.h"
#include "vtkRenderWindowInteractor.h"
#include "vtkRenderer.h"
#include "vtkVolume.h"
#include "vtkVolumeProperty.h"
#include "vtkXMLImageDataReader.h"

int TestPredictionBufferRealVolume(int argc, char* argv[])
{
  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(PBVR_DATA_DIR "/headsq/headsq.vti");

  vtkNew<vtkPredictionBufferVolumeMapper> mapper;
  mapper->SetInputConnection(reader->GetOutputPort());
  vtkNew<vtkColorTransferFunction> colour;
  colour->AddRGBPoint(500.0, 1.0, 0.49, 0.25);
  vtkNew<vtkVolumeProperty> property;
  property->SetColor(colour);
  property->ShadeOn();
  property->SetInterpolationTypeToLinear();
  property->GetIsoSurfaceValues()->SetValue(0, 500.0);
  vtkNew<vtkVolume> volume;
  volume->SetMapper(mapper);
  volume->SetProperty(property);

  vtkNew<vtkRenderer> renderer;
  renderer->AddVolume(volume);
  renderer->SetBackground(0.1, 0.1, 0.2);
  vtkNew<vtkRenderWindow> window;
  window->SetSize(300, 300);
  window->AddRenderer(renderer);
  vtkNew<vtkRenderWindowInteractor> interactor;
  interactor->SetRenderWindow(window);

  // The patient's superior axis is -z in this data set: look at the face (from -y).
  vtkCamera* camera = renderer->GetActiveCamera();
  camera->SetFocalPoint(0, 0, 0);
  camera->SetPosition(0, -1, 0);
  camera->SetViewUp(0, 0, -1);
  renderer->ResetCamera();
  camera->Azimuth(30);
  camera->Elevation(30);
  camera->OrthogonalizeViewUp();
  camera->Dolly(1.3);
  renderer->ResetCameraClippingRange();
  window->Render();

  // VTK 9.2's image comparison forgives a pixel whose 3x3 mean differs by less than 105
  // (of 765, summed over RGB) or that matches within a shift of 2 pixels. This image is the
  // mapper's own CPU output drawn 1:1, the same on any OpenGL, so 0.05 passes no pixel
  // beyond that. Calibrated: the bone (1150) instead of the skin scores 112, the view
  // turned by 5 degrees 13, the image flipped 543; an isovalue of 700 scores 0.
  const int result = vtkRegressionTestImageThreshold(window, 0.05);
  if (result == vtkRegressionTester::DO_INTERACTOR)
    interactor->Start();
  return !result;
}
