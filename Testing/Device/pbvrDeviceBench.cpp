// The device check's renderer half (Testing/Device/run.sh): renders the same orbits on
// the CPU and CUDA backends, asserts that they agree (BackendAgreement.h's limits), then
// times full, predicted and reprojected rotation at each image size on the CPU and, for
// each block size (reprojected: the first only), on CUDA. Writes agreement.md/json and
// bench.md/json under --out and prints both.
// Without a device the GPU half is skipped (said so in the output) and the CPU half runs.
//
//   pbvrDeviceBench --out DIR [--data DIR] [--extra NAME=PATH:ISO] [--frames N]
//                   [--cpu-frames N] [--sizes 512,1024] [--blocks 8x8,16x8,16x16]
//                   [--agree-frames N]
// Exit status: 0 agreement held (or no device), 1 it did not, 2 bad arguments or data.
#include "BackendAgreement.h"
#include "TestFields.h"
#include "pbvr/CudaRenderer.h"
#include "pbvrVti.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

using namespace pbvr;

namespace
{

struct Scene
{
  std::string name;
  std::vector<float> sphere; ///< the analytic scene's voxels
  test::VtiVolume file;      ///< a file scene's voxels
  VolumeDesc vol;
  double iso = 0.0;
  glm::dvec3 centre{ 0.0 };
  double dist = 0.0;

  void frame()
  {
    const glm::dvec3 extent = glm::dvec3(vol.dims - 1) * glm::dvec3(vol.spacing);
    centre = 0.5 * extent;
    // The bounding sphere fills about 90 % of the 30-degree view's height.
    dist = 0.5 * glm::length(extent) / (0.9 * std::tan(glm::radians(15.0)));
  }
  FrameRequest request(int degree, int size, bool prediction, Predictor predictor = Predictor::SamePixel) const
  {
    FrameRequest r = test::lookAtRequest(vol, test::orbitEye(centre, dist, double(degree)), centre, size, size, iso);
    r.settings.predictionEnabled = prediction;
    r.settings.predictor = predictor;
    return r;
  }
};

std::vector<std::string> split(const std::string& s, char c)
{
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, c))
    if (!item.empty())
      out.push_back(item);
  return out;
}

double mean(const std::vector<double>& v)
{
  double s = 0.0;
  for (double x : v)
    s += x;
  return v.empty() ? 0.0 : s / double(v.size());
}

double p95(std::vector<double> v)
{
  if (v.empty())
    return 0.0;
  const size_t k = std::min(v.size() - 1, size_t(0.95 * double(v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + long(k), v.end());
  return v[k];
}

struct Timing
{
  std::string scene, backend, block, mode;
  int size = 0, frames = 0, predicted = 0;
  double meanMs = 0.0, p95Ms = 0.0, kernelMs = 0.0, predictedMeanMs = 0.0;
};

// An orbit of `frames` frames of 1 degree on one backend. Frame 0 (the volume upload and
// the brick build) is left out of the means.
// Modes: full traversal, prediction from the pixel's own value, prediction reprojected.
enum class Mode
{
  Full,
  Predicted,
  Reprojected
};

Timing timeOrbit(Renderer& backend, CudaRenderer* cuda, const Scene& s, int size, Mode mode, int frames)
{
  const bool prediction = mode != Mode::Full;
  const Predictor predictor = mode == Mode::Reprojected ? Predictor::Reprojection : Predictor::SamePixel;
  VolumeBricks bricks;
  View view;
  std::vector<double> all, predictedMs, kernel;
  Timing t;
  for (int f = 0; f < frames; ++f)
  {
    FrameStatistics st;
    if (backend.render(s.request(f, size, prediction, predictor), bricks, view, st) != Status::Ok)
    {
      std::fprintf(stderr, "render failed on %s%s%s\n", backend.name(), cuda ? ": " : "",
        cuda ? cuda->lastError().c_str() : "");
      return t;
    }
    if (f == 0)
      continue;
    all.push_back(st.timeMs);
    if (st.kind == FrameKind::Predicted)
      predictedMs.push_back(st.timeMs);
    if (cuda)
      kernel.push_back(cuda->lastKernelMs());
  }
  t.scene = s.name;
  t.backend = backend.name();
  t.mode = mode == Mode::Full ? "full" : (mode == Mode::Predicted ? "predicted" : "reprojected");
  t.size = size;
  t.frames = int(all.size());
  t.predicted = int(predictedMs.size());
  t.meanMs = mean(all);
  t.p95Ms = p95(all);
  t.kernelMs = mean(kernel);
  t.predictedMeanMs = mean(predictedMs);
  return t;
}

struct AgreementRow
{
  std::string scene;
  int frames = 0, predicted = 0, failed = 0;
  test::Agreement worstFull, worstPredicted;
};

// The worst of two agreements, metric by metric.
void worst(test::Agreement& w, const test::Agreement& a)
{
  if (w.pixels == 0)
  {
    w = a;
    return;
  }
  w.mismatched = std::max(w.mismatched, a.mismatched);
  w.colourOff = std::max(w.colourOff, a.colourOff);
  w.traversalDiffer = std::max(w.traversalDiffer, a.traversalDiffer);
  w.depthRmse = std::max(w.depthRmse, a.depthRmse);
  w.depthP99 = std::max(w.depthP99, a.depthP99);
  w.depthMax = std::max(w.depthMax, a.depthMax);
  w.windowDepthMax = std::max(w.windowDepthMax, a.windowDepthMax);
  w.colourMax = std::max(w.colourMax, a.colourMax);
  w.bothHit = std::min(w.bothHit, a.bothHit);
}

AgreementRow agree(CudaRenderer& gpu, const Scene& s, int size, int frames)
{
  CpuRenderer cpu;
  VolumeBricks cb, gb;
  View cv, gv;
  AgreementRow row;
  row.scene = s.name;
  for (int f = 0; f < frames; ++f)
  {
    const FrameRequest r = s.request(f, size, true);
    FrameStatistics cs, gs;
    const Status a = cpu.render(r, cb, cv, cs), b = gpu.render(r, gb, gv, gs);
    const test::Agreement m = test::compareViews(cv, gv);
    const bool predicted = gs.kind == FrameKind::Predicted;
    const bool ok = a == Status::Ok && b == Status::Ok && cs.kind == gs.kind &&
      test::within(m, predicted ? test::kOrbitLimits : test::kFullFrameLimits);
    if (!ok)
    {
      ++row.failed;
      std::printf("  %s frame %d (%s): %s%s%s\n", s.name.c_str(), f, toString(gs.kind), test::toString(m).c_str(),
        b == Status::Ok ? "" : " -- CUDA: ", b == Status::Ok ? "" : gpu.lastError().c_str());
    }
    ++row.frames;
    row.predicted += predicted;
    if (predicted)
      worst(row.worstPredicted, m);
    else
      worst(row.worstFull, m);
  }
  return row;
}

std::string fmt(const char* f, double v)
{
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

} // namespace

int main(int argc, char** argv)
{
  std::string out, data = PBVR_DATA_DIR;
  std::vector<std::string> extra;
  int frames = 30, agreeFrames = 30, cpuFrames = 0; // cpuFrames 0: as many as frames
  std::vector<int> sizes = { 512, 1024 };
  std::vector<std::pair<int, int>> blocks = { { 8, 8 }, { 16, 8 }, { 16, 16 } };
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    const bool more = i + 1 < argc;
    if (a == "--out" && more)
      out = argv[++i];
    else if (a == "--data" && more)
      data = argv[++i];
    else if (a == "--extra" && more)
      extra.push_back(argv[++i]);
    else if (a == "--frames" && more)
      frames = std::max(2, std::atoi(argv[++i]));
    else if (a == "--cpu-frames" && more)
      cpuFrames = std::max(2, std::atoi(argv[++i]));
    else if (a == "--agree-frames" && more)
      agreeFrames = std::max(1, std::atoi(argv[++i]));
    else if (a == "--sizes" && more)
    {
      sizes.clear();
      for (const std::string& s : split(argv[++i], ','))
        sizes.push_back(std::atoi(s.c_str()));
    }
    else if (a == "--blocks" && more)
    {
      blocks.clear();
      for (const std::string& s : split(argv[++i], ','))
      {
        const std::vector<std::string> xy = split(s, 'x');
        if (xy.size() == 2)
          blocks.emplace_back(std::atoi(xy[0].c_str()), std::atoi(xy[1].c_str()));
      }
    }
    else
    {
      std::fprintf(stderr,
        "usage: %s --out DIR [--data DIR] [--extra NAME=PATH:ISO] [--frames N] [--cpu-frames N] [--agree-frames N] "
        "[--sizes 512,1024] [--blocks 8x8,16x8,16x16]\n",
        argv[0]);
      return 2;
    }
  }
  if (out.empty())
  {
    std::fprintf(stderr, "--out DIR is required\n");
    return 2;
  }

  // --- Scenes: the analytic sphere, headsq from Data/, and any --extra volume.
  std::vector<std::unique_ptr<Scene>> scenes;
  {
    auto s = std::make_unique<Scene>();
    s->name = "sphere";
    const glm::ivec3 dims(128);
    s->sphere = test::sampleGrid<float>(dims, test::SphereField{ glm::dvec3(63.5) });
    s->vol = test::describe(s->sphere, dims);
    s->iso = 48.0;
    s->frame();
    scenes.push_back(std::move(s));
  }
  std::vector<std::string> files = { "headsq=" + data + "/headsq/headsq.vti:500" };
  files.insert(files.end(), extra.begin(), extra.end());
  for (const std::string& spec : files)
  {
    const size_t eq = spec.find('='), colon = spec.rfind(':');
    if (eq == std::string::npos || colon == std::string::npos || colon < eq)
    {
      std::fprintf(stderr, "bad volume '%s' (NAME=PATH:ISO)\n", spec.c_str());
      return 2;
    }
    auto s = std::make_unique<Scene>();
    s->name = spec.substr(0, eq);
    s->file = test::readVti(spec.substr(eq + 1, colon - eq - 1));
    if (!s->file.error.empty())
    {
      std::fprintf(stderr, "%s\n", s->file.error.c_str());
      return 2;
    }
    s->vol = s->file.desc;
    s->iso = std::atof(spec.c_str() + colon + 1);
    s->frame();
    scenes.push_back(std::move(s));
  }

  std::string why;
  std::unique_ptr<CudaRenderer> gpu = CudaRenderer::create(&why);
  const unsigned cores = std::thread::hardware_concurrency();
  std::printf("pbvrDeviceBench: %u CPU threads; CUDA: %s\n", cores, gpu ? why.c_str() : ("SKIPPED, " + why).c_str());

  // --- Agreement, CPU against CUDA, on the same orbits.
  int failed = 0;
  std::ostringstream amd, ajs;
  amd << "| scene | frames (predicted) | failed | full: mismatch % / depth p99 / max (voxels) / colour off % | "
         "predicted: mismatch % / depth p99 / max (voxels) / colour off % / traversal differs % |\n"
         "|---|---|---|---|---|\n";
  ajs << "{\n  \"device\": \"" << (gpu ? why : "") << "\",\n  \"skipped\": " << (gpu ? "false" : "true")
      << ",\n  \"limits\": {\"full\": [" << test::kFullFrameLimits.mismatchPercent << ", "
      << test::kFullFrameLimits.depthP99 << ", " << test::kFullFrameLimits.colourOffPercent << ", "
      << test::kFullFrameLimits.traversalPercent << "], \"orbit\": [" << test::kOrbitLimits.mismatchPercent << ", "
      << test::kOrbitLimits.depthP99 << ", " << test::kOrbitLimits.colourOffPercent << ", "
      << test::kOrbitLimits.traversalPercent << "]},\n  \"scenes\": [";
  if (gpu)
  {
    std::printf("\nAgreement, CPU vs CUDA (block 16x8), %d-frame orbits of 1 degree at 512^2 with prediction:\n",
      agreeFrames);
    bool first = true;
    for (const auto& s : scenes)
    {
      const AgreementRow r = agree(*gpu, *s, 512, agreeFrames);
      failed += r.failed;
      const test::Agreement& f = r.worstFull;
      const test::Agreement& p = r.worstPredicted;
      amd << "| " << r.scene << " | " << r.frames << " (" << r.predicted << ") | " << r.failed << " | "
          << fmt("%.4f", f.mismatchPercent()) << " / " << fmt("%.2e", f.depthP99) << " / " << fmt("%.3g", f.depthMax)
          << " / " << fmt("%.3f", f.colourOffPercent()) << " | " << fmt("%.4f", p.mismatchPercent()) << " / "
          << fmt("%.2e", p.depthP99) << " / " << fmt("%.3g", p.depthMax) << " / " << fmt("%.3f", p.colourOffPercent())
          << " / " << fmt("%.4f", p.traversalPercent()) << " |\n";
      ajs << (first ? "" : ",") << "\n    {\"scene\": \"" << r.scene << "\", \"frames\": " << r.frames
          << ", \"predicted\": " << r.predicted << ", \"failed\": " << r.failed
          << ", \"full\": {\"mismatch_percent\": " << f.mismatchPercent() << ", \"depth_p99\": " << f.depthP99
          << ", \"depth_max\": " << f.depthMax << "}, \"predicted_frames\": {\"mismatch_percent\": "
          << p.mismatchPercent() << ", \"depth_p99\": " << p.depthP99 << ", \"depth_max\": " << p.depthMax
          << ", \"traversal_percent\": " << p.traversalPercent() << "}}";
      first = false;
    }
    std::printf("%s", amd.str().c_str());
    std::printf("agreement: %s (%d frames outside the limits)\n", failed ? "FAILED" : "passed", failed);
  }
  else
  {
    amd << "| all | - | - | SKIPPED: " << why << " | |\n";
    std::printf("\nAgreement CPU vs CUDA: SKIPPED (%s)\n", why.c_str());
  }
  ajs << "\n  ]\n}\n";

  // --- Timings: full and predicted rotation, each size, CPU and each CUDA block size.
  if (cpuFrames == 0)
    cpuFrames = frames;
  std::printf("\nFrame times (ms), orbits of 1 degree per frame (CUDA %d frames, CPU %d), mean over frames 1.. "
              "(frame 0 uploads the volume and builds the bricks):\n",
    frames, cpuFrames);
  std::vector<Timing> rows;
  CpuRenderer cpu;
  for (const auto& s : scenes)
    for (int size : sizes)
      for (Mode mode : { Mode::Full, Mode::Predicted, Mode::Reprojected })
      {
        Timing t = timeOrbit(cpu, nullptr, *s, size, mode, cpuFrames);
        t.block = "-";
        rows.push_back(t);
        std::fflush(stdout);
        for (const auto& b : blocks)
        {
          if (!gpu || (mode == Mode::Reprojected && &b != &blocks.front()))
            break; // reprojection at the first block size of --blocks only
          gpu->blockWidth = b.first;
          gpu->blockHeight = b.second;
          Timing g = timeOrbit(*gpu, gpu.get(), *s, size, mode, frames);
          g.block = std::to_string(b.first) + "x" + std::to_string(b.second);
          rows.push_back(g);
        }
      }
  std::ostringstream md, js;
  md << "| scene | size | mode | backend | block | mean ms | p95 ms | kernel ms | predicted-frame mean ms | "
        "predicted frames |\n|---|---|---|---|---|---|---|---|---|---|\n";
  js << "{\n  \"device\": \"" << (gpu ? why : "") << "\",\n  \"gpu_skipped\": " << (gpu ? "false" : "true")
     << ",\n  \"cpu_threads\": " << cores << ",\n  \"frames\": " << frames << ",\n  \"cpu_frames\": " << cpuFrames
     << ",\n  \"rows\": [";
  for (size_t i = 0; i < rows.size(); ++i)
  {
    const Timing& t = rows[i];
    md << "| " << t.scene << " | " << t.size << "² | " << t.mode << " | " << t.backend << " | " << t.block << " | "
       << fmt("%.2f", t.meanMs) << " | " << fmt("%.2f", t.p95Ms) << " | "
       << (t.backend == "cuda" ? fmt("%.3f", t.kernelMs) : std::string("-")) << " | "
       << (t.predicted ? fmt("%.2f", t.predictedMeanMs) : std::string("-")) << " | " << t.predicted << "/" << t.frames
       << " |\n";
    js << (i ? "," : "") << "\n    {\"scene\": \"" << t.scene << "\", \"size\": " << t.size << ", \"mode\": \"" << t.mode
       << "\", \"backend\": \"" << t.backend << "\", \"block\": \"" << t.block << "\", \"mean_ms\": " << t.meanMs
       << ", \"p95_ms\": " << t.p95Ms << ", \"kernel_ms\": " << t.kernelMs
       << ", \"predicted_mean_ms\": " << t.predictedMeanMs << ", \"predicted_frames\": " << t.predicted
       << ", \"frames\": " << t.frames << "}";
  }
  js << "\n  ]\n}\n";
  if (!gpu)
    md << "\nCUDA rows SKIPPED: " << why << "\n";
  std::printf("%s", md.str().c_str());

  std::ofstream(out + "/agreement.md") << amd.str();
  std::ofstream(out + "/agreement.json") << ajs.str();
  std::ofstream(out + "/bench.md") << "Device: " << (gpu ? why : "none (" + why + ")") << "; CPU threads: " << cores
                                   << "\n\n"
                                   << md.str();
  std::ofstream(out + "/bench.json") << js.str();
  return failed ? 1 : 0;
}
