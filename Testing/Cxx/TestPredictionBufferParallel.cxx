// Parallel projection: bucky (uint8, isovalue 80) inside its outline. Parallel rays start
// on the camera plane rather than at the eye; the outline, drawn by OpenGL with the same
// projection, shows that the cast rays match it.
#include "pbvrImageTest.h"

#include "vtkXMLImageDataReader.h"

int TestPredictionBufferParallel(int argc, char* argv[])
{
  vtkNew<vtkXMLImageDataReader> reader;
  reader->SetFileName(PBVR_DATA_DIR "/bucky/bucky.vti");
  reader->Update();

  pbvrImageTest::IsoScene scene(80.0, 0.4, 0.7, 1.0);
  scene.Mapper->SetInputConnection(reader->GetOutputPort());
  scene.Renderer->AddActor(pbvrImageTest::OutlineActor(reader->GetOutput()->GetBounds()));

  scene.Camera()->ParallelProjectionOn();
  pbvrImageTest::TurnCamera(scene.Renderer, 35, 25);
  scene.Window->Render();

  // VTK 9.2's image comparison forgives a pixel whose 3x3 mean differs by less than 105
  // (of 765, summed over RGB) or that matches within a shift of 2 pixels. The outline is
  // rasterised by OpenGL; 1.0 leaves room for drivers' line rules. Calibrated: the
  // surface moved one voxel against the outline scores 2.7, rays cast from the eye (as
  // for perspective) 504.
  return pbvrImageTest::CompareWithBaseline(argc, argv, scene.Window, 1.0);
}
