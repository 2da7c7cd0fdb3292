// The prediction buffer itself, colour coded (GetPredictionImage): after a few frames of
// rotation without an interactor (so no frame is "still" and all but the first are
// predicted), bucky's hits show in grey by depth (near is light), rays through its holes
// that cross the box but miss the surface in blue, and rays that miss the box in black.
// "No information" (red) cannot appear: a rendered frame classifies every pixel. The image
// is drawn pixel for pixel in a second window, which is the one tested. It records what
// sparse and local traversal find: a change to them changes it (and needs a new baseline).
#include "pbvrImageTest.h"

#include "vtkActor2D.h"
#include "vtkImageMapper.h"
#include "vtkPredictionBufferFrameStatistics.h"
#include "vtkXMLImageDataReader.h"

#include <cstdlib>
#include <iostream>

int TestPredictionBufferPredictionImage(int argc, char* argv[])
{
  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(PBVR_DATA_DIR "/bucky/bucky.vti");

  // No interactor on this window: a frame is then still only when the camera stays put.
  pbvrImageTest::IsoScene scene(80.0, 0.4, 0.7, 1.0, false);
  scene.Mapper->SetInputConnection(reader->GetOutputPort());
  scene.Renderer->SetBackground(0.0, 0.0, 0.0); // VTK's default: this window is not tested
  vtkPredictionBufferVolumeMapper* mapper = scene.Mapper;
  // The paper's buffer states (the baseline image): every predicted miss searched again,
  // the paper's kappa.
  mapper->SetRefreshModeToPeriodic();
  mapper->SetFullRefreshInterval(10);
  mapper->SetKappaMin(0.1);
  mapper->SetKappaMax(0.3);
  mapper->CertifyLocalOff();
  mapper->RetraverseLostHitsOff();
  mapper->SearchNeighbourDepthsOff();
  mapper->KeepMissesOff();
  vtkRenderer* renderer = scene.Renderer;
  vtkRenderWindow* window = scene.Window;
  renderer->ResetCamera();
  renderer->GetActiveCamera()->Elevation(20);
  renderer->GetActiveCamera()->OrthogonalizeViewUp();
  // Turns of 3 degrees, within MaximumPredictionAngle (30); frames 2 to 5 are predicted
  // (FullRefreshInterval is 10).
  for (int frame = 0; frame < 5; ++frame)
  {
    if (frame > 0)
      renderer->GetActiveCamera()->Azimuth(3);
    window->Render();
  }
  vtkPredictionBufferFrameStatistics* stats = mapper->GetLastFrameStatistics();
  if (!stats->GetPredicted() || stats->GetPixelsLocal() == 0)
  {
    std::cerr << "The last frame was not predicted: " << stats->GetFrameKind() << " ("
              << stats->GetInvalidationReason() << "), " << stats->GetPixelsLocal() << " local pixels\n";
    return EXIT_FAILURE;
  }

  vtkImageData* prediction = mapper->GetPredictionImage(renderer);
  int dims[3];
  prediction->GetDimensions(dims);
  if (dims[0] != 300 || dims[1] != 300 || prediction->GetNumberOfScalarComponents() != 3)
  {
    std::cerr << "The prediction image is " << dims[0] << " x " << dims[1] << " x "
              << prediction->GetNumberOfScalarComponents() << ", not 300 x 300 RGB\n";
    return EXIT_FAILURE;
  }
  vtkNew<vtkImageMapper> imageMapper;
  imageMapper->SetInputData(prediction);
  imageMapper->SetColorWindow(255.0);
  imageMapper->SetColorLevel(127.5);
  vtkNew<vtkActor2D> imageActor;
  imageActor->SetMapper(imageMapper);
  vtkNew<vtkRenderer> imageRenderer;
  imageRenderer->AddActor2D(imageActor);
  vtkNew<vtkRenderWindow> imageWindow;
  imageWindow->SetSize(300, 300);
  imageWindow->AddRenderer(imageRenderer);
  vtkNew<vtkRenderWindowInteractor> interactor;
  interactor->SetRenderWindow(imageWindow);
  imageWindow->Render();

  // VTK 9.2's image comparison forgives a pixel whose 3x3 mean differs by less than 105
  // (of 765, summed over RGB) or that matches within a shift of 2 pixels. The image is
  // the buffer itself, drawn pixel for pixel, the same on any OpenGL, so 0.05 passes no
  // pixel beyond that. Calibrated: one predicted frame fewer scores 60, the image flipped
  // 892.
  return pbvrImageTest::CompareWithBaseline(argc, argv, imageWindow, 0.05);
}
