// Backend selection: AUTO renders with CUDA where the build has it and a device exists,
// else on the CPU, with one log line saying which and why however many frames follow;
// CUDA requested without a device is an error on every frame, and each such frame is
// rendered validly on the CPU (equal to a CPU-requested frame). Where a device exists,
// AUTO and CUDA must pick it and agree with the CPU frame.
#include "pbvrMeasurement.h"

#include "vtkCommand.h"
#include "vtkLogger.h"
#include "vtkPredictionBufferFrameStatistics.h"

#include <cstring>
#include <iostream>
#include <string>
#include <vector>

namespace
{
using namespace pbvrMeasurement;

std::vector<std::string> BackendLines;

void CaptureLog(void*, const vtkLogger::Message& m)
{
  if (m.message && std::strstr(m.message, "vtkPredictionBufferVolumeMapper: "))
    BackendLines.emplace_back(m.message);
}

class ErrorCounter : public vtkCommand
{
public:
  static ErrorCounter* New() { return new ErrorCounter; }
  void Execute(vtkObject*, unsigned long, void* data) override
  {
    ++this->Count;
    // The message without VTK's "ERROR: In file, line" prefix (printed below).
    this->Last = data ? static_cast<const char*>(data) : "";
    const size_t start = this->Last.find("): ");
    if (start != std::string::npos)
      this->Last = this->Last.substr(start + 3);
    while (!this->Last.empty() && (this->Last.back() == '\n' || this->Last.back() == ' '))
      this->Last.pop_back();
  }
  int Count = 0;
  std::string Last;
};

int Failures = 0;
void Check(bool ok, const std::string& what)
{
  if (!ok)
  {
    std::cout << "FAILED: " << what << "\n";
    ++Failures;
  }
}

bool StartsWith(const std::string& s, const char* prefix)
{
  return s.rfind(prefix, 0) == 0;
}

// Renders the oblique view of `image` with the given backend; returns the window depth.
std::vector<float> RenderOnce(IsoScene& s, vtkImageData* image)
{
  SetObliqueCamera(s.Renderer, image);
  s.Window->Render();
  return ReadDepth(s.Renderer);
}

// RenderOnce, then `turns` frames each turned 1 degree further; the last frame's depth.
std::vector<float> RenderTurned(IsoScene& s, vtkImageData* image, int turns)
{
  RenderOnce(s, image);
  for (int i = 0; i < turns; ++i)
  {
    s.Renderer->GetActiveCamera()->Azimuth(1.0);
    s.Window->Render();
  }
  return ReadDepth(s.Renderer);
}

// The CPU frame and the frame under test: the same one where both are CPU frames, within
// the CPU/CUDA agreement limits of Testing/Core/BackendAgreement.h where one is CUDA
// (those of a full frame, or of predicted frames, which inherit earlier differences).
void CheckAgrees(IsoScene& ref, const std::vector<float>& zRef, IsoScene& test, const std::vector<float>& zTest,
  bool cuda, const std::string& what, bool predicted = false)
{
  if (!cuda)
  {
    Check(zRef == zTest, what + ": the CPU fallback frame equals the CPU-requested frame");
    return;
  }
  const DepthComparison c = CompareDepths(Unprojector(ref.Renderer), zRef, Unprojector(test.Renderer), zTest, 1.0);
  std::cout << what << ": mismatch " << c.MismatchPercent() << " %, depth error p99 " << c.P99() << " voxels\n";
  Check(c.MismatchPercent() <= (predicted ? 0.2 : 0.05) && c.P99() <= 0.01, what + ": CUDA agrees with the CPU");
}
} // namespace

int TestPredictionBufferBackend(int, char*[])
{
  vtkLogger::AddCallback("pbvr-backend-test", CaptureLog, nullptr, vtkLogger::VERBOSITY_INFO);
  const bool device = vtkPredictionBufferVolumeMapper::IsCUDAAvailable();
  std::cout << "CUDA device present: " << (device ? "yes" : "no") << ", build has CUDA: " << PBVR_HAVE_CUDA << "\n";
  vtkSmartPointer<vtkImageData> image = pbvrImageTest::SphereField();

  // The reference: the CPU, requested.
  IsoScene cpu(image, 20.0);
  cpu.Mapper->SetBackendToCPU();
  const std::vector<float> zCpu = RenderOnce(cpu, image);
  vtkPredictionBufferFrameStatistics* st = cpu.Mapper->GetLastFrameStatistics();
  Check(std::string(st->GetBackend()) == "cpu" && std::string(st->GetBackendReason()) == "requested",
    std::string("CPU requested: backend ") + st->GetBackend() + " (" + st->GetBackendReason() + ")");
  Check(st->GetHits() > 1000, "the CPU frame hits the sphere");

  // AUTO: the device where there is one, else the CPU with the reason; one log line.
  BackendLines.clear();
  IsoScene autoScene(image, 20.0);
  const std::vector<float> zAuto = RenderOnce(autoScene, image);
  for (int f = 0; f < 3; ++f)
  {
    autoScene.Renderer->GetActiveCamera()->Azimuth(1.0);
    autoScene.Window->Render();
  }
  st = autoScene.Mapper->GetLastFrameStatistics();
  const std::string autoBackend = st->GetBackend(), autoReason = st->GetBackendReason();
  std::cout << "AUTO: " << autoBackend << " (" << autoReason << ")\n";
  if (device)
    Check(autoBackend == "cuda" && StartsWith(autoReason, "auto: CUDA device "), "AUTO picks the CUDA device");
  else
  {
    Check(autoBackend == "cpu", "AUTO without a device renders on the CPU");
    Check(StartsWith(autoReason, PBVR_HAVE_CUDA ? "auto: no CUDA device" : "auto: not built"),
      "AUTO's reason says why: " + autoReason);
  }
  Check(BackendLines.size() == 1, "one backend log line over four frames, got " + std::to_string(BackendLines.size()));
  if (!BackendLines.empty())
    Check(BackendLines[0].find(autoBackend + " backend (" + autoReason + ")") != std::string::npos,
      "the log line names the backend and the reason: " + BackendLines[0]);
  CheckAgrees(cpu, zCpu, autoScene, zAuto, device, "AUTO");

  // CUDA requested: without a device an error on each frame and a valid CPU frame.
  IsoScene cudaScene(image, 20.0);
  cudaScene.Mapper->SetBackendToCUDA();
  vtkNew<ErrorCounter> errors;
  cudaScene.Mapper->AddObserver(vtkCommand::ErrorEvent, errors);
  const std::vector<float> zCuda = RenderOnce(cudaScene, image);
  st = cudaScene.Mapper->GetLastFrameStatistics();
  std::cout << "CUDA requested: " << st->GetBackend() << " (" << st->GetBackendReason() << "), errors "
            << errors->Count << (errors->Count ? ": " + errors->Last : std::string()) << "\n";
  if (device)
  {
    Check(errors->Count == 0 && std::string(st->GetBackend()) == "cuda", "CUDA requested renders on the device");
    CheckAgrees(cpu, zCpu, cudaScene, zCuda, true, "CUDA requested");
  }
  else
  {
    Check(errors->Count == 1, "CUDA requested without a device is an error");
    Check(errors->Last.find("The CUDA backend was requested but cannot run: ") != std::string::npos &&
        errors->Last.find(PBVR_HAVE_CUDA ? "no CUDA device" : "not built") != std::string::npos,
      "the error says why: " + errors->Last);
    Check(std::string(st->GetBackend()) == "cpu" && StartsWith(st->GetBackendReason(), "cuda requested, ") &&
        std::string(st->GetFrameKind()) != "not rendered" && st->GetHits() > 1000,
      "the frame was rendered on the CPU");
    CheckAgrees(cpu, zCpu, cudaScene, zCuda, false, "CUDA requested");
    cudaScene.Renderer->GetActiveCamera()->Azimuth(1.0);
    cudaScene.Window->Render();
    Check(errors->Count == 2, "every frame that asks for CUDA without a device is an error");
    Check(cudaScene.Mapper->GetLastFrameStatistics()->GetPredicted(), "the fallback frames keep the prediction");
    Check(!cudaScene.Mapper->GetLastFrameStatistics()->GetReprojected(),
      "at 1 degree a frame the adaptive predictor keeps each pixel's own value");
  }

  // The reprojection predictor on each backend: a full frame, then three predicted ones
  // (1 degree each) whose predictions are reprojected. With a device AUTO and CUDA render
  // them there and agree with the CPU's within the limits of predicted frames; without
  // one AUTO renders on the CPU, and CUDA requested is an error on each frame, each frame
  // equal to the CPU's.
  IsoScene cpuReproj(image, 20.0);
  cpuReproj.Mapper->SetBackendToCPU();
  cpuReproj.Mapper->SetPredictor(vtkPredictionBufferVolumeMapper::REPROJECTION);
  const std::vector<float> zCpuReproj = RenderTurned(cpuReproj, image, 3);
  Check(cpuReproj.Mapper->GetLastFrameStatistics()->GetPredicted() &&
      cpuReproj.Mapper->GetLastFrameStatistics()->GetReprojected(),
    "the CPU's reprojection frames are predicted and reprojected");
  for (int backend : { vtkPredictionBufferVolumeMapper::AUTO, vtkPredictionBufferVolumeMapper::CUDA })
  {
    const std::string name = backend == vtkPredictionBufferVolumeMapper::AUTO ? "AUTO" : "CUDA";
    IsoScene reproj(image, 20.0);
    reproj.Mapper->SetPredictor(vtkPredictionBufferVolumeMapper::REPROJECTION);
    reproj.Mapper->SetBackend(backend);
    vtkNew<ErrorCounter> reprojErrors;
    reproj.Mapper->AddObserver(vtkCommand::ErrorEvent, reprojErrors);
    const std::vector<float> zReproj = RenderTurned(reproj, image, 3);
    st = reproj.Mapper->GetLastFrameStatistics();
    const int wantErrors = backend == vtkPredictionBufferVolumeMapper::CUDA && !device ? 4 : 0;
    Check(std::string(st->GetBackend()) == (device ? "cuda" : "cpu") && st->GetPredicted() && st->GetReprojected() &&
        reprojErrors->Count == wantErrors,
      "reprojection, " + name + ": backend " + st->GetBackend() + " (" + st->GetBackendReason() + "), errors " +
        std::to_string(reprojErrors->Count));
    CheckAgrees(cpuReproj, zCpuReproj, reproj, zReproj, device, "reprojection predictor, " + name, true);
  }

  // A block the device cannot run is refused and that frame is rendered on the CPU.
  if (device)
  {
    IsoScene big(image, 20.0);
    big.Mapper->SetCudaBlockSize(32, 32);
    vtkNew<ErrorCounter> bigErrors;
    big.Mapper->AddObserver(vtkCommand::ErrorEvent, bigErrors);
    const std::vector<float> zBig = RenderOnce(big, image);
    const std::string b = big.Mapper->GetLastFrameStatistics()->GetBackend();
    std::cout << "block 32x32: " << b << ", errors " << bigErrors->Count << "\n";
    Check((b == "cuda" && bigErrors->Count == 0) || (b == "cpu" && bigErrors->Count == 1),
      "a 32x32 block renders on the device or falls back with one error");
    CheckAgrees(cpu, zCpu, big, zBig, b == "cuda", "block 32x32");
  }

  vtkLogger::RemoveCallback("pbvr-backend-test");
  std::cout << (Failures ? "FAILED" : "passed") << "\n";
  return Failures ? 1 : 0;
}
