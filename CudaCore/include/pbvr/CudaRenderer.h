// The CUDA backend's host interface. Plain C++ with no CUDA type in it, so g++
// translation units (the mapper, the tests) can hold and call it without the toolkit's
// headers. It is defined by CudaRenderer.cu where the build has CUDA and by
// CudaRendererStub.cpp otherwise, which reports "not built": callers never need #ifdef.
#pragma once

#include "pbvr/Renderer.h"

#include <memory>
#include <string>

namespace pbvr
{

/// True when this build contains the CUDA backend (nvcc was found at configure time).
bool cudaBackendBuilt();

/// True when the CUDA backend can render here: the build has it, a device is present and
/// the kernel has an image for it. Otherwise `why` (when given) says which, starting with
/// "not built" or "no CUDA device"; on success it receives the device's name.
bool cudaDeviceAvailable(std::string* why = nullptr);

/// The CUDA backend (paper 4.6): one thread per pixel, each calling the same renderPixel
/// as the CPU backend. The volume is kept on the device in its native type and uploaded
/// only when the data (pointer, type, dims, strides or dataVersion) changes; the bricks
/// when they are rebuilt or re-stepped; each view's prediction buffer lives on the device
/// as two halves, read one and write the other, swapped after the frame. Colour, depth,
/// traversal kinds and the written prediction half are copied back into the View every
/// frame, so a View reads the same after a CUDA frame as after a CPU one and the two
/// backends may alternate on it. Device memory is allocated only when a size grows.
class CudaRenderer : public Renderer
{
public:
  /// A renderer on the current device, or null with the reason in `why` (as
  /// cudaDeviceAvailable gives it).
  static std::unique_ptr<CudaRenderer> create(std::string* why = nullptr);
  ~CudaRenderer() override;
  CudaRenderer(const CudaRenderer&) = delete;
  CudaRenderer& operator=(const CudaRenderer&) = delete;

  const char* name() const override { return "cuda"; }
  /// As CpuRenderer::render. A failed CUDA call gives Status::DeviceError (message in
  /// lastError()) and the blank frame of a failed render.
  Status render(const FrameRequest& request, VolumeBricks& bricks, View& view, FrameStatistics& stats) override;

  /// Threads per block in pixels, x by y (the paper's Table 1 sweeps 4x4 to 16x16). The
  /// default 16x8 (four warps, each 16x2 pixels: neighbouring rays in one warp) awaits the
  /// device measurement of Testing/Device/run.sh. Outside 1..1024 threads, or above the
  /// kernel's limit on this device, render() returns Status::InvalidSettings.
  int blockWidth = 16;
  int blockHeight = 8;

  /// The device's name, e.g. "NVIDIA H100 80GB HBM3".
  const std::string& deviceName() const;
  /// The last frame's kernel alone, in milliseconds (CUDA events; no copies, no planning).
  double lastKernelMs() const;
  /// The message of the last failed CUDA call, or empty.
  const std::string& lastError() const;
  /// Device bytes held: volume, bricks and every view's buffers.
  size_t deviceBytes() const;
  /// Frees the device buffers of `view` (call before a View is destroyed, or they stay
  /// until the renderer is; a View at a reused address is still rendered correctly).
  void forget(const View& view);

private:
  CudaRenderer();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace pbvr
