// The core alone on the bench's orbit, for instruction counts (callgrind) and side-by-side
// timing of two builds (performance.md). `./pbvr build` builds it:
//   build/Tools/pbvr_coredriver DATA.vti ISO FRAMES THREADS [full]
// 512² (SIZE=n), the bench's start view and distance, 1° of azimuth a frame, CpuRenderer
// called directly with the mapper's defaults and a headlight. It prints the mean frame time
// (frames 1 on) and a hash of the colour and depth images. Environment:
//   STATS=1        a line per frame: its kind, time, hits, samples, pixels by traversal, the
//                  motion radius and the fronts' shell (blocks, and the bricks that hold them);
//   CG=k, CGSTOP=k callgrind counts from frame k (to the end, or to frame CGSTOP), when run
//                  as valgrind --tool=callgrind --instr-atstart=no;
//   ISO2=v ISO2AT=k the isovalue moves to v at frame k, rendered interactively (a preview);
//   NOFRONT=1      no brick fronts (nor backs); NOBACK=1 no brick backs;
//   PREDICTOR=n    TraversalSettings::predictor;
//   ALPHA=n        TraversalSettings::fullRefreshInterval; NEIGHBOURS=0, RETRAVERSE=0 and
//                  KEEPMISSES=0 turn off searchNeighbourDepths, retraverseLostHits, keepMisses.
#include "pbvr/Renderer.h"
#include "pbvr/VolumeBricks.h"
#include <vtkCamera.h>
#include <vtkImageData.h>
#include <vtkPointData.h>
#include <vtkDataArray.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkXMLImageDataReader.h>
#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#else
#define CALLGRIND_START_INSTRUMENTATION
#define CALLGRIND_STOP_INSTRUMENTATION
#endif
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

static glm::dmat4 toGlm(vtkMatrix4x4* m)
{
  glm::dmat4 r;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      r[j][i] = m->GetElement(i, j);
  return r;
}

static uint64_t fnv(const void* p, size_t n, uint64_t h)
{
  const uint8_t* b = static_cast<const uint8_t*>(p);
  for (size_t i = 0; i < n; ++i)
    h = (h ^ b[i]) * 1099511628211ull;
  return h;
}

int main(int argc, char** argv)
{
  if (argc < 5)
  {
    std::fprintf(stderr, "usage: %s DATA.vti ISO FRAMES THREADS [full]\n", argv[0]);
    return 2;
  }
  const double iso = atof(argv[2]);
  const int frames = atoi(argv[3]), threads = atoi(argv[4]);
  const bool full = argc > 5 && !strcmp(argv[5], "full");
  const int cg = getenv("CG") ? atoi(getenv("CG")) : -1;
  const int size = getenv("SIZE") ? atoi(getenv("SIZE")) : 512;
  vtkNew<vtkXMLImageDataReader> rd;
  rd->SetFileName(argv[1]);
  rd->Update();
  vtkImageData* img = rd->GetOutput();
  vtkDataArray* s = img->GetPointData()->GetScalars();
  if (!s)
  {
    std::fprintf(stderr, "no point scalars in %s\n", argv[1]);
    return 2;
  }
  pbvr::VolumeDesc desc;
  switch (s->GetDataType())
  {
    case VTK_UNSIGNED_CHAR: desc.type = pbvr::ScalarType::UInt8; break;
    case VTK_SHORT: desc.type = pbvr::ScalarType::Int16; break;
    case VTK_UNSIGNED_SHORT: desc.type = pbvr::ScalarType::UInt16; break;
    case VTK_FLOAT: desc.type = pbvr::ScalarType::Float32; break;
    case VTK_DOUBLE: desc.type = pbvr::ScalarType::Float64; break;
    default: std::fprintf(stderr, "unsupported scalar type %s\n", s->GetDataTypeAsString()); return 2;
  }
  const int* ext = img->GetExtent();
  desc.dims = glm::ivec3(ext[1] - ext[0] + 1, ext[3] - ext[2] + 1, ext[5] - ext[4] + 1);
  desc.data = s->GetVoidPointer(0);
  const double* sp = img->GetSpacing();
  desc.spacing = glm::vec3(sp[0], sp[1], sp[2]);

  double b[6];
  img->GetBounds(b);
  const double c[3] = { (b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2 };
  const double radius = 0.5 * std::sqrt((b[1] - b[0]) * (b[1] - b[0]) + (b[3] - b[2]) * (b[3] - b[2]) + (b[5] - b[4]) * (b[5] - b[4]));
  vtkNew<vtkCamera> cam;
  cam->SetFocalPoint(c[0], c[1], c[2]);
  cam->SetViewUp(0, 0, -1);
  const double dist = radius / std::sin(cam->GetViewAngle() / 2 * M_PI / 180) / 1.3;
  cam->SetPosition(c[0], c[1] + dist, c[2]);
  cam->Elevation(15);
  cam->OrthogonalizeViewUp();
  cam->SetClippingRange(std::max(dist - 1.05 * radius, 1e-3 * dist), dist + 1.05 * radius);

  pbvr::FrameRequest req;
  req.volume = desc;
  req.dataVersion = 1;
  vtkNew<vtkMatrix4x4> i2p;
  for (int a = 0; a < 3; ++a)
  {
    i2p->SetElement(a, a, sp[a]);
    i2p->SetElement(a, 3, img->GetOrigin()[a] + ext[2 * a] * sp[a]);
  }
  req.indexToWorld = toGlm(i2p);
  req.width = req.height = size;
  req.isovalue = iso;
  req.settings.predictionEnabled = !full;
  if (getenv("PREDICTOR"))
    req.settings.predictor = pbvr::Predictor(atoi(getenv("PREDICTOR")));
  if (getenv("ALPHA"))
    req.settings.fullRefreshInterval = atoi(getenv("ALPHA"));
  auto off = [](const char* name) { return getenv(name) && !strcmp(getenv(name), "0"); };
  req.settings.searchNeighbourDepths = !off("NEIGHBOURS");
  req.settings.retraverseLostHits = !off("RETRAVERSE");
  req.settings.keepMisses = !off("KEEPMISSES");
  req.shading.lightCount = 1;
  pbvr::CpuRenderer ren(threads);
  if (getenv("NOFRONT"))
    ren.brickFronts = false;
  if (getenv("NOBACK"))
    ren.brickBacks = false;
  pbvr::VolumeBricks bricks;
  pbvr::View view;
  uint64_t h = 1469598103934665603ull;
  double sum = 0;
  int n = 0;
  for (int f = 0; f < frames; ++f)
  {
    if (f)
      cam->Azimuth(1.0);
    req.worldToClip = toGlm(cam->GetCompositeProjectionTransformMatrix(1.0, -1, 1));
    double e[3], fp[3];
    cam->GetPosition(e);
    cam->GetFocalPoint(fp);
    req.eyeWorld = glm::dvec3(e[0], e[1], e[2]);
    req.shading.lights[0].direction = glm::vec3(glm::normalize(glm::dvec3(e[0] - fp[0], e[1] - fp[1], e[2] - fp[2])));
    if (getenv("ISO2") && f == atoi(getenv("ISO2AT")))
      req.isovalue = atof(getenv("ISO2"));
    req.interactive = getenv("ISO2") != nullptr;
    if (f == cg)
      CALLGRIND_START_INSTRUMENTATION;
    pbvr::FrameStatistics st;
    const auto t0 = std::chrono::steady_clock::now();
    const pbvr::Status r = ren.render(req, bricks, view, st);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (r != pbvr::Status::Ok)
    {
      std::fprintf(stderr, "render failed: %s\n", pbvr::statusMessage(r));
      return 1;
    }
    if (getenv("CGSTOP") && f == atoi(getenv("CGSTOP")))
      CALLGRIND_STOP_INSTRUMENTATION;
    if (f >= 1)
    {
      sum += ms;
      ++n;
    }
    h = fnv(view.rgba.data(), view.rgba.size(), h);
    h = fnv(view.depth.data(), view.depth.size() * 4, h);
    if (getenv("STATS"))
    {
      const pbvr::FrontBlocks fb = bricks.frontBlocks();
      printf("frame %d kind %d %.2f ms hits %llu samples %llu full %llu local %llu sparse %llu kept %llu radius %d "
             "shell %zu blocks %zu bricks\n", f, int(st.kind), ms,
        (unsigned long long)st.hits, (unsigned long long)st.samples,
        (unsigned long long)st.pixels[int(pbvr::TraversalKind::Full)], (unsigned long long)st.pixels[int(pbvr::TraversalKind::Local)],
        (unsigned long long)st.pixels[int(pbvr::TraversalKind::Sparse)], (unsigned long long)st.pixels[int(pbvr::TraversalKind::KeptMiss)], st.motionRadius,
        fb.shellSize, fb.shellBrickCount);
    }
  }
  CALLGRIND_STOP_INSTRUMENTATION;
  printf("mean_ms %.3f hash %016llx\n", n ? sum / n : 0.0, (unsigned long long)h);
  return 0;
}
