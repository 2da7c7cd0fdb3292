// Each change that makes the stored hit depths meaningless must invalidate the
// prediction: the frame after it is fully traversed, equal in colour and depth to the
// first frame of a new mapper given the same state, and the statistics name the reason.
// Every change is made together with a one-degree turn that alone would give a
// predicted frame, so a missed invalidation shows as a predicted frame (and, where the
// change moves the surface, as a wrong image).
#include "pbvrMeasurement.h"

#include "vtkDataArray.h"
#include "vtkPredictionBufferFrameStatistics.h"
#include "vtkTransform.h"

#include <cstdio>
#include <functional>

namespace
{
using namespace pbvrMeasurement;

// Everything the changes below touch, applied the same way to the scene under test and
// to a new one.
struct State
{
  double Isovalue = 500.0;
  double Position[3] = { 0.0, 0.0, 0.0 };
  double RotationZ = 0.0; // degrees, as the volume's user matrix
  int Size[2] = { 256, 256 };
  double KappaMax = 0.4; // the default: the first frame is rendered before Apply

  void Apply(IsoScene& s) const
  {
    s.Property->GetIsoSurfaceValues()->SetValue(0, this->Isovalue);
    s.Volume->SetPosition(this->Position[0], this->Position[1], this->Position[2]);
    vtkNew<vtkTransform> user;
    user->RotateZ(this->RotationZ);
    s.Volume->SetUserMatrix(this->RotationZ != 0.0 ? user->GetMatrix() : nullptr);
    s.Window->SetSize(this->Size[0], this->Size[1]);
    s.Mapper->SetKappaMax(this->KappaMax);
  }
};

struct Frame
{
  std::vector<unsigned char> Colour;
  std::vector<float> Depth;
};

Frame Grab(IsoScene& s)
{
  return { ReadColour(s.Renderer), ReadDepth(s.Renderer) };
}

// The last frame of `s` against the first frame of a new mapper given the same state and
// camera (sparse-only if asked).
struct Difference
{
  bool SameSize = false;
  int Colour = 0;          // largest difference of a colour value
  size_t ColourValues = 0; // values that differ
  float Depth = 0.0f;      // largest difference of a window depth
  size_t DepthPixels = 0;  // pixels whose depth differs

  // Two renders of the same traversal and state: the same arithmetic, so equal up to one
  // step of 8-bit colour and of the 24-bit depth buffer.
  bool Same() const { return this->SameSize && this->Colour <= 1 && this->Depth <= 1.0f / 16777215.0f * 1.01f; }
};

Difference AgainstNewMapper(vtkImageData* image, const State& state, IsoScene& s, bool sparseOnly = false)
{
  const Frame got = Grab(s);
  IsoScene fresh(image, state.Isovalue);
  state.Apply(fresh);
  fresh.Mapper->SetSparseOnly(sparseOnly);
  fresh.Renderer->GetActiveCamera()->DeepCopy(s.Renderer->GetActiveCamera());
  fresh.Window->Render();
  const Frame want = Grab(fresh);
  Difference d;
  d.SameSize = got.Colour.size() == want.Colour.size() && got.Depth.size() == want.Depth.size();
  if (!d.SameSize)
    return d;
  for (size_t i = 0; i < got.Colour.size(); ++i)
  {
    const int c = std::abs(int(got.Colour[i]) - int(want.Colour[i]));
    d.Colour = std::max(d.Colour, c);
    d.ColourValues += c != 0;
  }
  for (size_t i = 0; i < got.Depth.size(); ++i)
  {
    const float z = std::abs(got.Depth[i] - want.Depth[i]);
    d.Depth = std::max(d.Depth, z);
    d.DepthPixels += z != 0.0f;
  }
  return d;
}

// Turns the camera by one degree, applies the state and renders. True when the frame
// was predicted.
bool Turn(IsoScene& s, const State& state)
{
  s.Renderer->GetActiveCamera()->Azimuth(1.0);
  state.Apply(s);
  s.Window->Render();
  return s.Mapper->GetLastFrameStatistics()->GetPredicted();
}

} // namespace

int TestPredictionBufferInvalidation(int, char*[])
{
  vtkSmartPointer<vtkImageData> image = ReadVolume(std::string(PBVR_DATA_DIR) + "/headsq/headsq.vti");
  if (!image)
    return EXIT_FAILURE;
  State state;
  IsoScene scene(image, state.Isovalue);
  SetObliqueCamera(scene.Renderer, image);
  scene.Window->Render();

  int failed = 0;
  auto check = [&](const char* what, const char* reason, const std::function<void()>& change) {
    // Two predicted frames first: the buffer holds hits that the change makes stale.
    for (int k = 0; k < 2; ++k)
      if (!Turn(scene, state))
      {
        std::cerr << what << ": the frame before the change was not predicted ("
                  << scene.Mapper->GetLastFrameStatistics()->GetFrameKind() << ").\n";
        failed = 1;
      }
    change();
    Turn(scene, state);
    vtkPredictionBufferFrameStatistics* st = scene.Mapper->GetLastFrameStatistics();
    const std::string gotReason = st->GetInvalidationReason(), gotKind = st->GetFrameKind();
    const Difference d = AgainstNewMapper(image, state, scene);
    std::printf("%-22s reason \"%s\", kind \"%s\"; against a new mapper: max colour difference %d (%zu values), "
                "max depth difference %g (%zu pixels)\n",
      what, gotReason.c_str(), gotKind.c_str(), d.Colour, d.ColourValues, double(d.Depth), d.DepthPixels);

    if (gotReason != reason || gotKind != "full (no prediction)")
    {
      std::cerr << what << ": reason \"" << gotReason << "\" and kind \"" << gotKind << "\", expected \"" << reason
                << "\" and \"full (no prediction)\".\n";
      failed = 1;
    }
    // Both frames are full traversals of the same state.
    if (!d.Same())
    {
      std::cerr << what << ": the frame differs from a new mapper's (sizes " << (d.SameSize ? "equal" : "differ")
                << ", colour " << d.Colour << ", depth " << d.Depth << ").\n";
      failed = 1;
    }
    // The prediction comes back on the next turn.
    if (!Turn(scene, state))
    {
      std::cerr << what << ": the frame after the invalidated one was not predicted.\n";
      failed = 1;
    }
  };

  check("isovalue", "isovalue changed", [&] { state.Isovalue = 1150.0; });
  check("data", "data changed", [&] {
    // Cut the head open: zero the top third of the slices.
    vtkDataArray* scalars = image->GetPointData()->GetScalars();
    const int* dims = image->GetDimensions();
    const vtkIdType slice = vtkIdType(dims[0]) * dims[1];
    for (vtkIdType i = slice * (2 * dims[2] / 3); i < slice * dims[2]; ++i)
      scalars->SetComponent(i, 0, 0.0);
    scalars->Modified();
  });
  check("volume position", "volume matrix changed", [&] { state.Position[0] = 12.0; });
  check("volume user matrix", "volume matrix changed", [&] { state.RotationZ = 5.0; });
  check("window size", "viewport size changed", [&] {
    state.Size[0] = 240;
    state.Size[1] = 200;
  });
  check("KappaMax", "traversal settings changed", [&] { state.KappaMax = 0.6; });

  // An isovalue change in an interactive render (ParaView's rates: the window asks for
  // 5 frames a second, still is 1 or below) is a sparse preview: sparse-only's first
  // frame of the new state. The next one, interactive still, is the full frame, and the
  // one after it predicted. With PreviewIsovalueChanges off, or in a still render, the
  // change is a full frame. The preview's sample distance is fixed until it is tested
  // below: adjusted, it would depend on how fast this machine renders.
  scene.Mapper->AutoAdjustPreviewSampleDistanceOff();
  scene.Mapper->SetStillUpdateRate(1.0);
  scene.Window->SetDesiredUpdateRate(5.0);
  auto expect = [&](const char* what, const char* kind, const char* reason, bool sparseOnly) {
    vtkPredictionBufferFrameStatistics* st = scene.Mapper->GetLastFrameStatistics();
    const std::string gotKind = st->GetFrameKind(), gotReason = st->GetInvalidationReason();
    const Difference d = AgainstNewMapper(image, state, scene, sparseOnly);
    std::printf("%-22s reason \"%s\", kind \"%s\"; against a new %s mapper: colour %d, depth %g\n", what,
      gotReason.c_str(), gotKind.c_str(), sparseOnly ? "sparse-only" : "full", d.Colour, double(d.Depth));
    if (gotKind != kind || gotReason != reason || !d.Same())
    {
      std::cerr << what << ": expected kind \"" << kind << "\", reason \"" << reason << "\" and the image of a new "
                << (sparseOnly ? "sparse-only" : "full") << " mapper.\n";
      failed = 1;
    }
  };
  Turn(scene, state);
  Turn(scene, state);
  state.Isovalue = 500.0;
  Turn(scene, state);
  expect("interactive isovalue", "sparse (isovalue preview)", "isovalue changed", true);
  Turn(scene, state);
  expect("after the preview", "full (no prediction)", "after a sparse preview", false);
  if (!Turn(scene, state))
  {
    std::cerr << "the frame after the preview's full frame was not predicted.\n";
    failed = 1;
  }
  scene.Mapper->PreviewIsovalueChangesOff();
  state.Isovalue = 1150.0;
  Turn(scene, state);
  expect("preview off", "full (no prediction)", "isovalue changed", false);
  scene.Mapper->PreviewIsovalueChangesOn();
  scene.Window->SetDesiredUpdateRate(0.5);
  Turn(scene, state);
  state.Isovalue = 500.0;
  Turn(scene, state);
  expect("still render", "full (no prediction)", "isovalue changed", false);

  // A preview at sample distance k: each k x k square is one colour and depth, which the
  // ray-per-pixel preview (a new sparse-only mapper) is not; the statistics say k. The
  // frame after it is the full one.
  auto expectSquares = [&](const char* what, int k) {
    vtkPredictionBufferFrameStatistics* st = scene.Mapper->GetLastFrameStatistics();
    const std::string kind = st->GetFrameKind();
    const int distance = st->GetSampleDistance();
    const Frame got = Grab(scene);
    const int w = state.Size[0], h = state.Size[1];
    size_t mixed = 0, hit = 0;
    for (int y = 0; y < h && got.Depth.size() == size_t(w) * h; ++y)
      for (int x = 0; x < w; ++x)
      {
        const size_t i = size_t(y) * w + x, first = size_t(y - y % k) * w + (x - x % k);
        mixed += got.Depth[i] != got.Depth[first] || got.Colour[3 * i] != got.Colour[3 * first] ||
          got.Colour[3 * i + 1] != got.Colour[3 * first + 1] || got.Colour[3 * i + 2] != got.Colour[3 * first + 2];
        hit += got.Depth[i] < 1.0f;
      }
    const Difference d = AgainstNewMapper(image, state, scene, true);
    std::printf("%-22s kind \"%s\", sample distance %d; %zu of %zu pixels hit, %zu unlike their square's first; "
                "against a new sparse-only mapper: %zu colour values differ\n",
      what, kind.c_str(), distance, hit, got.Depth.size(), mixed, d.ColourValues);
    if (kind != "sparse (isovalue preview)" || distance != k || got.Depth.size() != size_t(w) * h || mixed != 0 ||
      hit < 1000 || d.ColourValues == 0)
    {
      std::cerr << what << ": expected a preview of uniform " << k << " x " << k
                << " squares with hits, unlike the ray-per-pixel preview.\n";
      failed = 1;
    }
    Turn(scene, state);
    expect("after it", "full (no prediction)", "after a sparse preview", false);
  };
  scene.Mapper->SetPreviewSampleDistance(2);
  scene.Window->SetDesiredUpdateRate(5.0);
  Turn(scene, state);
  state.Isovalue = 1150.0;
  Turn(scene, state);
  expectSquares("preview, distance 2", 2);

  // AutoAdjustPreviewSampleDistance. A window that asks for a million frames a second
  // leaves the volume a microsecond, which no preview fits: the next one takes
  // MaximumPreviewSampleDistance. With 1000 s (a window rate of 1e-3, above a still rate
  // of 1e-4) the least distance fits again: a ray per pixel, a new sparse-only mapper's
  // frame.
  scene.Mapper->AutoAdjustPreviewSampleDistanceOn();
  scene.Mapper->SetPreviewSampleDistance(1);
  scene.Mapper->SetMaximumPreviewSampleDistance(3);
  scene.Window->SetDesiredUpdateRate(1e6);
  state.Isovalue = 500.0;
  Turn(scene, state);
  expectSquares("over its time", 3);
  scene.Mapper->SetStillUpdateRate(1e-4);
  scene.Window->SetDesiredUpdateRate(1e-3);
  state.Isovalue = 1150.0;
  Turn(scene, state);
  if (scene.Mapper->GetLastFrameStatistics()->GetSampleDistance() != 1)
  {
    std::cerr << "a preview with 1000 s to go by: sample distance "
              << scene.Mapper->GetLastFrameStatistics()->GetSampleDistance() << ", expected 1.\n";
    failed = 1;
  }
  expect("within its time", "sparse (isovalue preview)", "isovalue changed", true);

  // A view's first preview goes by the view's last full frame: with a microsecond, the
  // maximum at once.
  {
    IsoScene first(image, 500.0);
    SetObliqueCamera(first.Renderer, image);
    first.Window->SetSize(state.Size[0], state.Size[1]);
    first.Window->Render();
    first.Mapper->SetStillUpdateRate(1.0);
    first.Mapper->SetMaximumPreviewSampleDistance(3);
    first.Window->SetDesiredUpdateRate(1e6);
    first.Property->GetIsoSurfaceValues()->SetValue(0, 1150.0);
    first.Window->Render();
    vtkPredictionBufferFrameStatistics* st = first.Mapper->GetLastFrameStatistics();
    std::printf("a view's first preview  kind \"%s\", sample distance %d\n", st->GetFrameKind(),
      st->GetSampleDistance());
    if (std::string(st->GetFrameKind()) != "sparse (isovalue preview)" || st->GetSampleDistance() != 3)
    {
      std::cerr << "a view's first preview, after a full frame, with a microsecond: expected sample distance 3.\n";
      failed = 1;
    }
  }
  return failed;
}
