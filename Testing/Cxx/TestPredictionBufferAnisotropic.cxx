// Anisotropic spacing (1, 2, 0.5): a sphere in world space sampled on a 48 x 40 x 100
// grid whose box is 47 x 78 x 49.5. The surface must look round (spacing applied to the
// rays and to the normals) and sit centred in the box's outline; a mapper that ignored
// the spacing would draw a 47 x 39 x 99 ellipsoid.
#include "pbvrImageTest.h"

int TestPredictionBufferAnisotropic(int argc, char* argv[])
{
  const int dims[3] = { 48, 40, 100 };
  const double spacing[3] = { 1.0, 2.0, 0.5 };
  vtkNew<vtkImageData> image;
  image->SetDimensions(dims);
  image->SetSpacing(spacing);
  double centre[3];
  for (int a = 0; a < 3; ++a)
    centre[a] = 0.5 * (dims[a] - 1) * spacing[a];
  pbvrImageTest::FillDistance(image, centre);

  pbvrImageTest::IsoScene scene(20.0, 0.9, 0.6, 0.3);
  scene.Mapper->SetInputData(image);
  scene.Renderer->AddActor(pbvrImageTest::OutlineActor(image->GetBounds()));
  pbvrImageTest::TurnCamera(scene.Renderer, 25, 20);
  scene.Window->Render();

  // VTK 9.2's image comparison forgives a pixel whose 3x3 mean differs by less than 105
  // (of 765, summed over RGB) or that matches within a shift of 2 pixels. The outline is
  // rasterised by OpenGL; 1.0 leaves room for drivers' line rules. Calibrated: the sphere
  // moved one voxel (2) along y scores 21, stretched by 2 % along y 3.6.
  return pbvrImageTest::CompareWithBaseline(argc, argv, scene.Window, 1.0);
}
