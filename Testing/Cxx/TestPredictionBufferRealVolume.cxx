// A real CT volume: the skin of headsq (int16, spacing 3.2 x 3.2 x 1.5) at isovalue 500,
// shaded, seen from the front-left as in VTK's Medical examples.
#include "pbvrImageTest.h"

#include "vtkXMLImageDataReader.h"

int TestPredictionBufferRealVolume(int argc, char* argv[])
{
  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(PBVR_DATA_DIR "/headsq/headsq.vti");

  pbvrImageTest::IsoScene scene(500.0, 1.0, 0.49, 0.25);
  scene.Mapper->SetInputConnection(reader->GetOutputPort());

  // The patient's superior axis is -z in this data set: look at the face (from -y).
  vtkCamera* camera = scene.Camera();
  camera->SetFocalPoint(0, 0, 0);
  camera->SetPosition(0, -1, 0);
  camera->SetViewUp(0, 0, -1);
  pbvrImageTest::TurnCamera(scene.Renderer, 30, 30, 1.3);
  scene.Window->Render();

  // VTK 9.2's image comparison forgives a pixel whose 3x3 mean differs by less than 105
  // (of 765, summed over RGB) or that matches within a shift of 2 pixels. This image is the
  // mapper's own CPU output drawn 1:1, the same on any OpenGL, so 0.05 passes no pixel
  // beyond that. Calibrated: the bone (1150) instead of the skin scores 112, the view
  // turned by 5 degrees 13, the image flipped 543; an isovalue of 700 scores 0.
  return pbvrImageTest::CompareWithBaseline(argc, argv, scene.Window, 0.05);
}
