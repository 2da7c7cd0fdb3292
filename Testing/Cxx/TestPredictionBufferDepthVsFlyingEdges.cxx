// The window depth the mapper writes for an isosurface against the depth of the
// vtkFlyingEdges3D surface of the same data and isovalue drawn as polygons, in identical
// windows and cameras. Both approximate the trilinear isosurface (the mapper: linear in
// each cell along the ray; flying edges: linear along cell edges, then flat triangles), so
// they agree to a fraction of a voxel except where the surface is thinner than a cell and
// one of them sees a sheet that the other does not (flying edges looks for crossings on
// cell edges only): in headsq 1150 the ray cast is more than a voxel in front of the
// polygons at 544 pixels and behind them at 117; the max is 83 voxels.
// Measured depth difference in voxels of the smallest spacing, median / p95 / p99:
//   headsq 500  0.051 / 0.31 / 0.75     headsq 1150 0.180 / 1.11 / 13.4 (thin bone)
//   neghip 87   0.022 / 0.19 / 0.40     engine 70   0.003 / 0.065 / 0.15
//   engine 180  0.0005 / 0.048 / 0.11
// The assertion is the median below half a voxel on every volume.
#include "pbvrMeasurement.h"

#include "vtkActor.h"
#include "vtkFlyingEdges3D.h"
#include "vtkPolyDataMapper.h"

#include <cstdio>

namespace
{

struct Case
{
  const char* Name;
  std::string Path;
  double Isovalue;
  bool Optional; // from PBVR_SHARED_DATA_DIR: skipped where absent
};

// Returns 0 on success, 1 on failure, 2 when the volume is absent.
int Measure(const Case& c)
{
  using namespace pbvrMeasurement;
  vtkSmartPointer<vtkImageData> image = ReadVolume(c.Path);
  if (!image)
    return 2;
  const double voxel = MinimumSpacing(image);

  IsoScene ray(image, c.Isovalue);
  SetObliqueCamera(ray.Renderer, image);
  ray.Window->Render();
  const std::vector<float> zRay = ReadDepth(ray.Renderer);
  const Unprojector uRay(ray.Renderer);

  vtkNew<vtkFlyingEdges3D> edges;
  edges->SetInputData(image);
  edges->SetValue(0, c.Isovalue);
  edges->ComputeNormalsOn();
  edges->ComputeScalarsOff();
  vtkNew<vtkPolyDataMapper> polyMapper;
  polyMapper->SetInputConnection(edges->GetOutputPort());
  polyMapper->ScalarVisibilityOff();
  vtkNew<vtkActor> actor;
  actor->SetMapper(polyMapper);
  vtkNew<vtkRenderer> polyRen;
  polyRen->AddActor(actor);
  polyRen->SetBackground(0.1, 0.1, 0.2);
  polyRen->GetActiveCamera()->DeepCopy(ray.Renderer->GetActiveCamera());
  vtkNew<vtkRenderWindow> polyWin;
  polyWin->SetSize(ray.Window->GetSize());
  polyWin->SetMultiSamples(0);
  polyWin->AddRenderer(polyRen);
  polyWin->Render();
  const std::vector<float> zPoly = ReadDepth(polyRen);
  const Unprojector uPoly(polyRen);

  const DepthComparison d = CompareDepths(uRay, zRay, uPoly, zPoly, voxel);
  std::printf("%-8s iso %-6g: hits ray %lld, flying edges %lld, both %lld; mismatch %.3f %%; depth difference "
              "(voxels of %g) median %.4f, p95 %.4f, p99 %.4f, max %.3f, rmse %.4f; > 1 voxel: ray nearer %lld, "
              "farther %lld; triangles %lld\n",
    c.Name, c.Isovalue, static_cast<long long>(d.HitsA), static_cast<long long>(d.HitsB),
    static_cast<long long>(d.HitsBoth), d.MismatchPercent(), voxel, d.Median(), d.P95(), d.P99(), d.Max(), d.Rmse(),
    static_cast<long long>(d.OffNearer), static_cast<long long>(d.OffFarther),
    static_cast<long long>(edges->GetOutput()->GetNumberOfCells()));
  std::fflush(stdout);

  int failed = 0;
  if (d.HitsBoth < d.Pixels / 20)
  {
    std::cerr << c.Name << ": only " << d.HitsBoth << " of " << d.Pixels
              << " pixels hit by both: the view does not show the surface.\n";
    failed = 1;
  }
  if (!(d.Median() < 0.5))
  {
    std::cerr << c.Name << ": median depth difference " << d.Median() << " voxels, expected < 0.5.\n";
    failed = 1;
  }
  // Mismatch measured (256x256, oblique view): headsq 500 0.060 %, headsq 1150 0.087 %,
  // neghip 0.027 %, engine 70 0.000 %, engine 180 0.008 %: silhouette pixels, where a
  // triangle's edge and the ray's cell crossing round differently. 1 % would mean whole
  // regions missing.
  if (!(d.MismatchPercent() < 1.0))
  {
    std::cerr << c.Name << ": hit-mask mismatch " << d.MismatchPercent() << " %, expected < 1 %.\n";
    failed = 1;
  }
  return failed;
}

} // namespace

int TestPredictionBufferDepthVsFlyingEdges(int, char*[])
{
  const std::string data = PBVR_DATA_DIR, shared = PBVR_SHARED_DATA_DIR;
  const Case cases[] = {
    { "headsq", data + "/headsq/headsq.vti", 500.0, false },
    { "headsq", data + "/headsq/headsq.vti", 1150.0, false },
    { "neghip", data + "/neghip/neghip.vti", 87.0, false },
    { "engine", shared + "/engine/engine.vti", 70.0, true },
    { "engine", shared + "/engine/engine.vti", 180.0, true },
  };
  int failed = 0;
  for (const Case& c : cases)
  {
    const int r = Measure(c);
    if (r == 2 && c.Optional)
      std::cout << c.Name << " skipped: not in " << shared << "\n";
    else
      failed |= r != 0;
  }
  return failed;
}
