// The CUDA backend's interface in a build without CUDA (nvcc not found, or PBVR_CUDA=OFF):
// every query answers "not built", so callers need no #ifdef.
#include "pbvr/CudaRenderer.h"

namespace pbvr
{

namespace
{
const char* const kNotBuilt = "not built: this build has no CUDA backend (configure with nvcc and PBVR_CUDA=AUTO or ON)";
const std::string kEmpty;
} // namespace

bool cudaBackendBuilt()
{
  return false;
}

bool cudaDeviceAvailable(std::string* why)
{
  if (why)
    *why = kNotBuilt;
  return false;
}

struct CudaRenderer::Impl
{
};

CudaRenderer::CudaRenderer() = default;
CudaRenderer::~CudaRenderer() = default;

std::unique_ptr<CudaRenderer> CudaRenderer::create(std::string* why)
{
  cudaDeviceAvailable(why);
  return nullptr;
}

// Unreachable: create() never returns a renderer in this build.
Status CudaRenderer::render(const FrameRequest& r, VolumeBricks&, View& view, FrameStatistics& stats)
{
  stats = FrameStatistics{};
  blankView(r, view);
  return Status::DeviceError;
}

const std::string& CudaRenderer::deviceName() const
{
  return kEmpty;
}

double CudaRenderer::lastKernelMs() const
{
  return 0.0;
}

const std::string& CudaRenderer::lastError() const
{
  static const std::string message = kNotBuilt;
  return message;
}

size_t CudaRenderer::deviceBytes() const
{
  return 0;
}

void CudaRenderer::forget(const View&) {}

} // namespace pbvr
