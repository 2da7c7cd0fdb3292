// Compiles every core header under nvcc and instantiates the per-pixel function for
// every native scalar type in a kernel, so that CI (which has nvcc but no GPU) proves
// the host+device core stays device-clean. The CUDA backend builds on this kernel.
#include "pbvr/Bricks.h"
#include "pbvr/Config.h"
#include "pbvr/Frame.h"
#include "pbvr/Prediction.h"
#include "pbvr/PredictionBuffer.h"
#include "pbvr/Ray.h"
#include "pbvr/Renderer.h"
#include "pbvr/Shading.h"
#include "pbvr/Status.h"
#include "pbvr/Traversal.h"
#include "pbvr/Volume.h"
#include "pbvr/VolumeBricks.h"

namespace pbvr
{

template <class T>
__global__ void renderPixelsKernel(VolumeView<T> vol, BrickGrid grid, FrameParams params, FrameBuffers out)
{
  const int x = int(blockIdx.x * blockDim.x + threadIdx.x);
  const int y = int(blockIdx.y * blockDim.y + threadIdx.y);
  if (x < params.width && y < params.height)
    renderPixel(vol, grid, params, out, x, y);
}

#define PBVR_INSTANTIATE(T)                                                                                          \
  template __global__ void renderPixelsKernel<T>(VolumeView<T>, BrickGrid, FrameParams, FrameBuffers);
PBVR_INSTANTIATE(int8_t)
PBVR_INSTANTIATE(uint8_t)
PBVR_INSTANTIATE(int16_t)
PBVR_INSTANTIATE(uint16_t)
PBVR_INSTANTIATE(int32_t)
PBVR_INSTANTIATE(uint32_t)
PBVR_INSTANTIATE(float)
PBVR_INSTANTIATE(double)
#undef PBVR_INSTANTIATE

} // namespace pbvr
