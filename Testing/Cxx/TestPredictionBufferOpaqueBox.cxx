// Depth compositing with opaque geometry in both orders: a bar (vtkCubeSource) pierces
// the isosurface of a sphere at a slant, so its left end is in front of the surface and
// hides it, its middle is inside the sphere and hidden, and its right end is behind the
// surface, hidden by it, and shows only beyond the sphere's silhouette. The scene is drawn
// twice, the bar before the surface (as opaque geometry is) and after it, so that the
// window depth the mapper writes (gl_FragDepth) is tested against geometry on both sides.
#include "pbvrImageTest.h"

#include "vtkCubeSource.h"
#include "vtkPredictionBufferFrameStatistics.h"
#include "vtkUnsignedCharArray.h"

#include <cstdlib>
#include <iostream>

int TestPredictionBufferOpaqueBox(int argc, char* argv[])
{
  // Distance to the centre: the isosurface at 20 is a sphere of radius 20 voxels.
  vtkSmartPointer<vtkImageData> image = pbvrImageTest::SphereField();
  pbvrImageTest::IsoScene scene(20.0, 0.9, 0.6, 0.3);
  scene.Mapper->SetInputData(image);

  // A 120 x 8 x 8 bar turned 60 degrees about y, so that its -x end comes toward the
  // camera (+z) and its +x end goes away from it. It crosses 12 voxels below the centre,
  // where the sphere's silhouette is narrower, so both ends clear the silhouette.
  vtkNew<vtkCubeSource> bar;
  bar->SetXLength(120.0);
  bar->SetYLength(8.0);
  bar->SetZLength(8.0);
  vtkNew<vtkPolyDataMapper> barMapper;
  barMapper->SetInputConnection(bar->GetOutputPort());
  vtkNew<vtkActor> barActor;
  barActor->SetMapper(barMapper);
  barActor->SetPosition(31.5, 31.5 - 12.0, 31.5);
  barActor->RotateY(60.0);
  barActor->GetProperty()->SetColor(0.3, 0.8, 0.4);

  vtkRenderer* renderer = scene.Renderer;
  vtkRenderWindow* window = scene.Window;
  renderer->AddActor(barActor);
  window->SetMultiSamples(0);
  vtkCamera* camera = renderer->GetActiveCamera();
  renderer->ResetCamera();
  camera->Elevation(15);
  camera->OrthogonalizeViewUp();
  camera->Dolly(1.6);
  renderer->ResetCameraClippingRange();

  // 1. The bar drawn first, as opaque geometry is: rays stop at its depth where it is in
  // front, and the surface fails the depth test where it is behind the bar.
  window->Render();
  vtkNew<vtkUnsignedCharArray> before;
  window->GetPixelData(0, 0, 299, 299, 0, before, 0);
  vtkPredictionBufferFrameStatistics* stats = scene.Mapper->GetLastFrameStatistics();
  if (!stats->GetOpaqueDepthRead() || !stats->GetOpaqueDepthUsed())
  {
    std::cerr << "The bar drawn before the volume did not stop the rays (depth read " << stats->GetOpaqueDepthRead()
              << ", used " << stats->GetOpaqueDepthUsed() << ").\n";
    return EXIT_FAILURE;
  }
  // Hidden, it draws nothing: the depth buffer is not read back, and the rays run on.
  barActor->VisibilityOff();
  window->Render();
  if (stats->GetOpaqueDepthRead() || stats->GetOpaqueDepthUsed())
  {
    std::cerr << "With the bar hidden the depth buffer was still read (" << stats->GetOpaqueDepthRead()
              << ") or used (" << stats->GetOpaqueDepthUsed() << ").\n";
    return EXIT_FAILURE;
  }
  barActor->VisibilityOn();

  // 2. The bar drawn after the surface, in a layer that keeps the depth buffer: now the
  // rays see no bar, and only the window depth the mapper wrote decides both occlusions.
  // The camera (and so its clipping range) is shared, so the image must be the same.
  renderer->RemoveActor(barActor);
  vtkNew<vtkRenderer> overlay;
  overlay->SetLayer(1);
  overlay->PreserveDepthBufferOn();
  overlay->SetActiveCamera(camera);
  overlay->AddActor(barActor);
  window->SetNumberOfLayers(2);
  window->AddRenderer(overlay);
  window->Render();
  vtkNew<vtkUnsignedCharArray> after;
  window->GetPixelData(0, 0, 299, 299, 0, after, 0);
  if (stats->GetOpaqueDepthRead() || stats->GetOpaqueDepthUsed())
  {
    std::cerr << "With the bar in a later layer the depth buffer was read (" << stats->GetOpaqueDepthRead()
              << ") or used (" << stats->GetOpaqueDepthUsed() << ").\n";
    return EXIT_FAILURE;
  }
  vtkIdType differ = 0;
  for (vtkIdType i = 0; i < before->GetNumberOfValues(); i += 3)
    for (int c = 0; c < 3; ++c)
      if (std::abs(int(before->GetValue(i + c)) - int(after->GetValue(i + c))) > 8)
      {
        ++differ;
        break;
      }
  // The bar's rasterised depth and the surface's projected hit round differently, which
  // can flip a pixel where the two cross; a wrong depth flips whole regions.
  if (differ > 30)
  {
    std::cerr << differ << " pixels differ between the bar drawn before and after the surface.\n";
    return EXIT_FAILURE;
  }

  // VTK 9.2's image comparison forgives a pixel whose 3x3 mean differs by less than 105
  // (of 765, summed over RGB) or that matches within a shift of 2 pixels. The bar is
  // rasterised by OpenGL; 5 leaves room for drivers. Calibrated: the surface's depth
  // written as 0.99999 (the bar seen through it) scores 77, the image flipped 89. (The
  // depth written as 0 is not seen here, rays stop at the bar: the comparison above
  // catches it: 498 pixels differ.)
  return pbvrImageTest::CompareWithBaseline(argc, argv, window, 5.0);
}
