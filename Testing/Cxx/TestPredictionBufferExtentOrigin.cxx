// An image whose extent does not start at 0 and whose origin is not 0: the cast
// isosurface must lie where vtkFlyingEdges3D puts the same isosurface (rings of it drawn
// on top) and inside the data's outline. An index -> world error of even one voxel shows
// as rings coming off the shaded surface or hidden under it.
#include "pbvrImageTest.h"

#include "vtkAppendPolyData.h"
#include "vtkCutter.h"
#include "vtkFlyingEdges3D.h"
#include "vtkPlane.h"

int TestPredictionBufferExtentOrigin(int argc, char* argv[])
{
  vtkNew<vtkImageData> image;
  image->SetExtent(10, 73, -5, 58, 3, 66);
  image->SetOrigin(-40.0, 25.0, 12.5);
  image->SetSpacing(0.75, 0.75, 0.75);
  // Distance to a world point off the box's centre (at index 30, 20, 40), so that a
  // surface shifted by the extent start or the origin cannot land back in place.
  const int centreIndex[3] = { 30, 20, 40 };
  double centre[3];
  image->TransformIndexToPhysicalPoint(centreIndex, centre);
  pbvrImageTest::FillDistance(image, centre);
  const double iso = 12.0;

  pbvrImageTest::IsoScene scene(iso, 0.9, 0.6, 0.3);
  scene.Mapper->SetInputData(image);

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

  scene.Renderer->AddActor(ringActor);
  scene.Renderer->AddActor(pbvrImageTest::OutlineActor(image->GetBounds()));
  pbvrImageTest::TurnCamera(scene.Renderer, 30, 20, 1.2);
  scene.Window->Render();

  // VTK 9.2's image comparison forgives a pixel whose 3x3 mean differs by less than 105
  // (of 765, summed over RGB) or that matches within a shift of 2 pixels. The rings and
  // the outline are rasterised by OpenGL (line width 1 instead of 2 scores 0); 5 leaves
  // room for drivers. Calibrated: the surface moved half a voxel along x scores 44, one
  // voxel along x 100, one voxel along z 153; a fifth of a voxel scores 0.
  return pbvrImageTest::CompareWithBaseline(argc, argv, scene.Window, 5.0);
}
