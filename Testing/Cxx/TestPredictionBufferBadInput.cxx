// Bad input to the mapper (issue 6): non-image input, no scalars, cell scalars, a
// multi-component array with a component it does not have, an empty extent, a removed
// array, no renderer, a property without an isovalue. Each must raise a vtkErrorMacro on the
// mapper (seen by an error observer), leave a blank but valid frame (no pixel with depth
// below 1, statistics "not rendered" with no hits), and the next valid input must render
// (hits, no error). Also: a chosen component of a multi-component array renders the same
// surface as the single-component array, and changing the input's scalar type between
// renders renders the new data; a volume without a property renders with VTK's default
// property (isovalue 0), without an error, as VTK's own mappers do.
#include "pbvrMeasurement.h"

#include "vtkCellData.h"
#include "vtkDoubleArray.h"
#include "vtkFloatArray.h"
#include "vtkPointData.h"
#include "vtkPredictionBufferFrameStatistics.h"
#include "vtkRectilinearGrid.h"
#include "vtkTestErrorObserver.h"
#include "vtkUnsignedShortArray.h"

#include <cstring>
#include <functional>
#include <iostream>
#include <string>

namespace
{

vtkSmartPointer<vtkImageData> Sphere(int n)
{
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(n, n, n);
  const double c[3] = { 0.5 * (n - 1), 0.5 * (n - 1), 0.5 * (n - 1) };
  pbvrImageTest::FillDistance(image, c);
  image->GetPointData()->GetScalars()->SetName("distance");
  return image;
}

int HitPixels(vtkRenderer* ren)
{
  int n = 0;
  for (float z : pbvrMeasurement::ReadDepth(ren))
    n += z < 1.0f;
  return n;
}

} // namespace

int TestPredictionBufferBadInput(int, char*[])
{
  vtkSmartPointer<vtkImageData> valid = Sphere(24);
  pbvrMeasurement::IsoScene scene(valid, 8.0, 96, 96);
  scene.Renderer->ResetCamera();
  vtkNew<vtkTest::ErrorObserver> errors;
  scene.Mapper->AddObserver(vtkCommand::ErrorEvent, errors);
  scene.Mapper->AddObserver(vtkCommand::WarningEvent, errors);
  int failures = 0;

  auto expectValid = [&](const char* after) {
    errors->Clear();
    scene.Window->Render();
    const int hits = HitPixels(scene.Renderer);
    const vtkTypeInt64 statHits = scene.Mapper->GetLastFrameStatistics()->GetHits();
    const bool ok = !errors->GetError() && hits > 200 && statHits == hits;
    std::cout << "  then valid input: " << hits << " hit pixels (statistics " << statHits << "), "
              << (errors->GetError() ? "an error" : "no error") << (ok ? "" : "  <-- FAILED") << "\n";
    if (!ok)
    {
      std::cerr << "after " << after << ": the next valid input did not render: " << errors->GetErrorMessage() << "\n";
      ++failures;
    }
    return hits;
  };
  // `drawn`: the window was rendered (a frame exists to be blank); Render called alone
  // draws into no frame, and only the statistics can say it rendered nothing.
  auto expectRefused = [&](const char* what, const std::function<void()>& render, bool drawn = true) {
    errors->Clear();
    render();
    const int hits = drawn ? HitPixels(scene.Renderer) : 0;
    const bool error = errors->GetError();
    const vtkTypeInt64 statHits = scene.Mapper->GetLastFrameStatistics()->GetHits();
    std::string message = errors->GetErrorMessage();
    message = message.substr(0, message.find_last_not_of("\n") + 1);
    const size_t line = message.find_last_of('\n');
    message = line == std::string::npos ? message : message.substr(line + 1);
    const std::string kind = scene.Mapper->GetLastFrameStatistics()->GetFrameKind();
    const bool ok = error && hits == 0 && statHits == 0 && kind == "not rendered";
    std::cout << what << ": " << (error ? "error" : "NO ERROR") << ", statistics '" << kind << "' \""
              << message.substr(0, 160)
              << "\", " << hits << " hit pixels" << (ok ? "" : "  <-- FAILED") << "\n";
    if (!ok)
      ++failures;
  };
  auto renderWindow = [&]() { scene.Window->Render(); };

  const int reference = expectValid("the first frame");

  // Non-image input: a rectilinear grid with point scalars.
  {
    vtkNew<vtkRectilinearGrid> grid;
    grid->SetDimensions(8, 8, 8);
    vtkNew<vtkDoubleArray> coords;
    for (int i = 0; i < 8; ++i)
      coords->InsertNextValue(i);
    grid->SetXCoordinates(coords);
    grid->SetYCoordinates(coords);
    grid->SetZCoordinates(coords);
    vtkNew<vtkFloatArray> s;
    s->SetNumberOfTuples(512);
    s->Fill(1.0f);
    grid->GetPointData()->SetScalars(s);
    scene.Mapper->SetInputData(grid);
    expectRefused("non-image input (vtkRectilinearGrid)", renderWindow);
    scene.Mapper->SetInputData(valid);
    expectValid("non-image input");
  }
  // No scalars at all.
  {
    vtkNew<vtkImageData> empty;
    empty->SetDimensions(24, 24, 24);
    scene.Mapper->SetInputData(empty);
    expectRefused("no scalars", renderWindow);
    scene.Mapper->SetInputData(valid);
    expectValid("no scalars");
  }
  // Cell scalars only.
  {
    vtkNew<vtkImageData> cells;
    cells->SetDimensions(24, 24, 24);
    vtkNew<vtkFloatArray> s;
    s->SetNumberOfTuples(cells->GetNumberOfCells());
    s->Fill(8.0f);
    cells->GetCellData()->SetScalars(s);
    scene.Mapper->SetInputData(cells);
    expectRefused("cell scalars", renderWindow);
    scene.Mapper->SetInputData(valid);
    expectValid("cell scalars");
  }
  // Three components: the distance in component 1, junk in 0 and 2.
  {
    vtkNew<vtkImageData> multi;
    multi->SetDimensions(24, 24, 24);
    vtkNew<vtkFloatArray> s;
    s->SetNumberOfComponents(3);
    s->SetNumberOfTuples(24 * 24 * 24);
    vtkDataArray* d = valid->GetPointData()->GetScalars();
    for (vtkIdType i = 0; i < s->GetNumberOfTuples(); ++i)
    {
      s->SetComponent(i, 0, 100.0 + (i % 7));
      s->SetComponent(i, 1, d->GetComponent(i, 0));
      s->SetComponent(i, 2, -5.0);
    }
    multi->GetPointData()->SetScalars(s);
    scene.Mapper->SetInputData(multi);
    scene.Mapper->SetScalarComponent(3);
    expectRefused("3 components, ScalarComponent 3", renderWindow);
    scene.Mapper->SetScalarComponent(1);
    errors->Clear();
    scene.Window->Render();
    const int hits = HitPixels(scene.Renderer);
    std::cout << "3 components, ScalarComponent 1: " << hits << " hit pixels (single component: " << reference
              << ")\n";
    if (errors->GetError() || hits != reference)
    {
      std::cerr << "component 1 did not render the surface of the single-component array\n";
      ++failures;
    }
    scene.Mapper->SetScalarComponent(0); // junk >= 100: no surface at 8
    scene.Window->Render();
    if (HitPixels(scene.Renderer) != 0)
    {
      std::cerr << "component 0 (values >= 100) should have no surface at 8\n";
      ++failures;
    }
    scene.Mapper->SetInputData(valid);
    expectValid("multi-component input");
  }
  // Empty extent.
  {
    vtkNew<vtkImageData> none;
    none->SetExtent(0, -1, 0, -1, 0, -1);
    vtkNew<vtkFloatArray> s;
    none->GetPointData()->SetScalars(s);
    scene.Mapper->SetInputData(none);
    expectRefused("empty extent", renderWindow);
    scene.Mapper->SetInputData(valid);
    expectValid("empty extent");
  }
  // A selected array removed between renders.
  {
    vtkSmartPointer<vtkImageData> named = Sphere(24);
    vtkNew<vtkFloatArray> other;
    other->SetName("other");
    other->SetNumberOfTuples(24 * 24 * 24);
    other->Fill(0.0f);
    named->GetPointData()->AddArray(other);
    scene.Mapper->SetInputData(named);
    scene.Mapper->SetScalarModeToUsePointFieldData();
    scene.Mapper->SelectScalarArray("distance");
    expectValid("selecting the array by name");
    vtkSmartPointer<vtkDataArray> keep = named->GetPointData()->GetArray("distance");
    named->GetPointData()->RemoveArray("distance");
    named->Modified();
    expectRefused("selected array removed", renderWindow);
    named->GetPointData()->AddArray(keep);
    named->Modified();
    expectValid("the removed array");
    scene.Mapper->SetScalarModeToDefault();
    scene.Mapper->SetInputData(valid);
  }
  // The scalar type changes between renders: float, then unsigned short (x 100), then back.
  {
    vtkSmartPointer<vtkImageData> changing = Sphere(24);
    scene.Mapper->SetInputData(changing);
    expectValid("float input");
    vtkNew<vtkUnsignedShortArray> u16;
    vtkDataArray* f = changing->GetPointData()->GetScalars();
    u16->SetNumberOfTuples(f->GetNumberOfTuples());
    for (vtkIdType i = 0; i < f->GetNumberOfTuples(); ++i)
      u16->SetValue(i, static_cast<unsigned short>(100.0 * f->GetComponent(i, 0) + 0.5));
    changing->GetPointData()->SetScalars(u16);
    scene.Property->GetIsoSurfaceValues()->SetValue(0, 800.0);
    const int hits16 = expectValid("the change to unsigned short");
    if (std::abs(hits16 - reference) > reference / 50)
    {
      std::cerr << "unsigned short data (x 100, iso 800) should show the same sphere: " << hits16 << " vs "
                << reference << " pixels\n";
      ++failures;
    }
    scene.Property->GetIsoSurfaceValues()->SetValue(0, 8.0);
    scene.Mapper->SetInputData(valid);
    expectValid("the change back");
  }
  // No renderer: Render called directly.
  expectRefused("Render without a renderer", [&]() { scene.Mapper->Render(nullptr, scene.Volume); }, false);
  expectValid("Render without a renderer");
  // A property without an isovalue: refused.
  scene.Property->GetIsoSurfaceValues()->SetNumberOfContours(0);
  expectRefused("volume property without an isovalue", renderWindow);
  scene.Property->GetIsoSurfaceValues()->SetValue(0, 8.0);
  expectValid("a property without an isovalue");
  // A volume without a property: vtkVolume makes VTK's default one, whose one isovalue is
  // 0, and renders with it as VTK's own mappers do (no error). The distance field's
  // minimum is 0.87, so the frame is rendered and blank.
  {
    vtkNew<vtkVolume> bare;
    bare->SetMapper(scene.Mapper);
    scene.Renderer->RemoveVolume(scene.Volume);
    scene.Renderer->AddVolume(bare);
    errors->Clear();
    scene.Window->Render();
    const std::string kind = scene.Mapper->GetLastFrameStatistics()->GetFrameKind();
    const int hits = HitPixels(scene.Renderer);
    std::cout << "volume without a property: " << (errors->GetError() ? "an error" : "no error") << ", statistics '"
              << kind << "', " << hits << " hit pixels (default isovalue 0, below the data)\n";
    if (errors->GetError() || hits != 0 || kind == "not rendered")
    {
      std::cerr << "a volume without a property should render with VTK's default property\n";
      ++failures;
    }
    bare->SetProperty(scene.Property);
    expectValid("volume without a property");
    scene.Renderer->RemoveVolume(bare);
    scene.Renderer->AddVolume(scene.Volume);
  }
  // MeasureSampleCost samples the last frame's scalars: after a render it measures; once
  // that array has let its memory go (Initialize frees it) it must refuse with an error,
  // not read freed memory; with the values back and a new render it measures again.
  {
    errors->Clear();
    const double before = scene.Mapper->MeasureSampleCost(2000);
    const bool measured = before > 0.0 && !errors->GetError();
    vtkDataArray* s = valid->GetPointData()->GetScalars();
    vtkSmartPointer<vtkDataArray> saved = vtkSmartPointer<vtkDataArray>::Take(s->NewInstance());
    saved->DeepCopy(s);
    s->Initialize();
    errors->Clear();
    const double stale = scene.Mapper->MeasureSampleCost(2000);
    const bool refused = stale < 0.0 && errors->GetError();
    s->DeepCopy(saved);
    s->Modified();
    expectValid("an array that let its memory go");
    errors->Clear();
    const double after = scene.Mapper->MeasureSampleCost(2000);
    const bool again = after > 0.0 && !errors->GetError();
    std::cout << "MeasureSampleCost: " << before << " ns after a render, " << stale << " once the array freed its memory, "
              << after << " after the next render" << (measured && refused && again ? "" : "  <-- FAILED") << "\n";
    if (!(measured && refused && again))
      ++failures;
  }
  std::cout << (failures ? "FAILED: " : "passed: ") << failures << " failure(s)\n";
  return failures ? EXIT_FAILURE : EXIT_SUCCESS;
}
