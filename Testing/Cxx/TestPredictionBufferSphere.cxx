// The isosurface of a sampled distance field: a shaded sphere.
#include "pbvrImageTest.h"

int TestPredictionBufferSphere(int argc, char* argv[])
{
  vtkSmartPointer<vtkImageData> image = pbvrImageTest::SphereField();

  pbvrImageTest::IsoScene scene(20.0, 0.9, 0.6, 0.3);
  scene.Mapper->SetInputData(image);
  scene.Renderer->ResetCamera();
  scene.Window->Render();

  return pbvrImageTest::CompareWithBaseline(argc, argv, scene.Window, 0.05);
}
