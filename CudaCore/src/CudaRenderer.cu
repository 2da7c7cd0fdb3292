// The CUDA backend: one thread per pixel calling the core's renderPixel, the function the
// CPU backend calls, on a VolumeView<T> over a device buffer of the volume's native type.
//
// Why a buffer and not a 3D texture (the paper keeps float 3D textures): renderPixel
// samples through VolumeView<T>, which reads a cell's 8 corner voxels and interpolates
// them with the core's own trilinear(); that code path is what the CPU tests validate
// and what makes the two backends agree. Hardware filtering cannot replace it (its
// weights have 8 fractional bits, far coarser than the refinement's convergence and
// the CPU's float weights), and point-sampled texture fetches would need a second view
// type with its own copy of sample() and gradient(), which the core forbids. What a
// texture adds beyond that is its 3D-tiled layout (better cache reuse for rays that
// run along y or z); on sm_70 and later plain global loads go through the same unified
// L1/texture cache. The buffer also keeps every native type exact, including int32,
// uint32 and double, which textures cannot filter or normalise exactly. A texture view
// is the measured follow-up once VolumeView can take an accessor.
//
// Every core header is included, so this unit is also the proof that the whole core
// compiles for the device (CI has nvcc but no GPU).
#include "pbvr/Bricks.h"
#include "pbvr/Config.h"
#include "pbvr/CudaRenderer.h"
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

#include <cuda_runtime.h>

#include <chrono>
#include <cstring>
#include <map>
#include <vector>

namespace pbvr
{

namespace
{

using Clock = std::chrono::steady_clock;

// Integer totals of one frame, summed on the device: the same for any block size and
// any order of the blocks.
struct Totals
{
  unsigned long long pixels[int(TraversalKind::Count)];
  unsigned long long hits, samples, cells, bricksSkipped;
};
constexpr int kTotals = int(TraversalKind::Count) + 4;
static_assert(sizeof(Totals) == kTotals * sizeof(unsigned long long), "Totals is summed as an array");

template <class T>
__global__ void renderKernel(VolumeView<T> vol, BrickGrid grid, FrameParams params, FrameBuffers out, Totals* totals)
{
  // Per-block sums in shared memory, then one global atomic per counter and block.
  // A block may have fewer threads than counters (1x1 is a valid block size).
  __shared__ unsigned int block[kTotals];
  const int tid = int(threadIdx.y * blockDim.x + threadIdx.x);
  const int threads = int(blockDim.x * blockDim.y);
  for (int k = tid; k < kTotals; k += threads)
    block[k] = 0u;
  __syncthreads();

  const int x = int(blockIdx.x * blockDim.x + threadIdx.x);
  const int y = int(blockIdx.y * blockDim.y + threadIdx.y);
  if (x < params.width && y < params.height)
  {
    const PixelResult px = renderPixel(vol, grid, params, out, x, y);
    atomicAdd(&block[int(px.kind)], 1u);
    const int base = int(TraversalKind::Count);
    if (px.hit)
      atomicAdd(&block[base], 1u);
    atomicAdd(&block[base + 1], px.counters.samples);
    atomicAdd(&block[base + 2], px.counters.cells);
    atomicAdd(&block[base + 3], px.counters.bricksSkipped);
  }
  __syncthreads();
  // Totals is kTotals consecutive unsigned long longs.
  for (int k = tid; k < kTotals; k += threads)
    if (block[k] != 0u)
      atomicAdd(reinterpret_cast<unsigned long long*>(totals) + k, (unsigned long long)block[k]);
}

// Predictor::Reprojection, pass 1: each hit of the last frame lands on a pixel of this
// one (reprojectHit, as on the CPU); the nearest wins by an atomic minimum of the bits.
__global__ void reprojectScatterKernel(FrameParams now, FrameParams then, const float* in, unsigned int* out)
{
  const int x = int(blockIdx.x * blockDim.x + threadIdx.x);
  const int y = int(blockIdx.y * blockDim.y + threadIdx.y);
  if (x >= now.width || y >= now.height)
    return;
  size_t slot;
  uint32_t bits;
  if (reprojectHit(now, then, x, y, in[size_t(y) * size_t(now.width) + size_t(x)], slot, bits))
    atomicMin(out + slot, bits);
}

// Pass 2: a pixel no hit landed on keeps its own last value.
__global__ void reprojectFillKernel(size_t n, const float* in, float* out)
{
  const size_t i = size_t(blockIdx.x) * blockDim.x + threadIdx.x;
  if (i < n && __float_as_uint(out[i]) == kReprojectionUnwritten)
    out[i] = in[i];
}

// The outcome of one CUDA call as a Status, keeping the first failure's message.
struct Check
{
  std::string* message;
  Status status = Status::Ok;

  bool operator()(cudaError_t e, const char* what)
  {
    if (e == cudaSuccess)
      return true;
    if (status == Status::Ok)
    {
      status = e == cudaErrorMemoryAllocation ? Status::OutOfMemory : Status::DeviceError;
      *message = std::string(what) + ": " + cudaGetErrorString(e);
    }
    cudaGetLastError(); // clear a non-sticky error so the next frame may succeed
    return false;
  }
};

// A device allocation that only grows: no allocation per frame.
struct DeviceBuffer
{
  void* ptr = nullptr;
  size_t bytes = 0;

  bool reserve(size_t n, Check& check)
  {
    if (n <= bytes)
      return true;
    release();
    if (!check(cudaMalloc(&ptr, n), "cudaMalloc"))
    {
      ptr = nullptr;
      return false;
    }
    bytes = n;
    return true;
  }
  void release()
  {
    if (ptr)
      cudaFree(ptr);
    ptr = nullptr;
    bytes = 0;
  }
  template <class T>
  T* as() const
  {
    return static_cast<T*>(ptr);
  }
};

// What the device copy of the volume was made from.
struct VolumeKey
{
  const void* data = nullptr;
  ScalarType type = ScalarType::Float32;
  glm::ivec3 dims{ 0 };
  glm::i64vec3 strides{ 0 };
  uint64_t version = 0;
  bool valid = false;

  bool operator==(const VolumeKey& o) const
  {
    return valid && o.valid && data == o.data && type == o.type && dims == o.dims && strides == o.strides &&
      version == o.version;
  }
};

// What the device copy of the bricks was made from. The statistics are re-sent when
// they were rebuilt this frame or when anything here differs (a kappa change re-steps
// the bricks without rebuilding them).
struct BricksKey
{
  const VolumeBricks* owner = nullptr;
  const BrickStatistics* data = nullptr;
  size_t count = 0;
  float kappaMin = 0.0f, kappaMax = 0.0f;
  bool valid = false;

  bool operator==(const BricksKey& o) const
  {
    return valid && o.valid && owner == o.owner && data == o.data && count == o.count && kappaMin == o.kappaMin &&
      kappaMax == o.kappaMax;
  }
};

// One view's device buffers: the two prediction halves and the frame's images.
struct DeviceView
{
  DeviceBuffer prediction[2], rgba, depth, traversal, opaque, reprojected;
  int current = 0;             ///< the half the next frame reads
  uint64_t frameIndex = ~0ull; ///< the view's frame index the read half belongs to

  void release()
  {
    for (DeviceBuffer* b : { &prediction[0], &prediction[1], &rgba, &depth, &traversal, &opaque, &reprojected })
      b->release();
    frameIndex = ~0ull;
  }
  size_t bytes() const
  {
    return prediction[0].bytes + prediction[1].bytes + rgba.bytes + depth.bytes + traversal.bytes + opaque.bytes +
      reprojected.bytes;
  }
};

// Device and kernel checks shared by cudaDeviceAvailable and create().
bool probeDevice(int* deviceOut, std::string* why)
{
  int count = 0;
  const cudaError_t e = cudaGetDeviceCount(&count);
  if (e != cudaSuccess || count < 1)
  {
    // Without an NVIDIA driver the runtime answers "insufficient driver", not "no device".
    const std::string detail = e == cudaErrorInsufficientDriver
      ? "no NVIDIA driver, or one older than this CUDA runtime"
      : e == cudaErrorNoDevice || e == cudaSuccess ? "no CUDA-capable device is present"
                                                   : cudaGetErrorString(e);
    if (why)
      *why = "no CUDA device (" + detail + (e != cudaSuccess ? std::string(", ") + cudaGetErrorName(e) : "") + ")";
    cudaGetLastError();
    return false;
  }
  int device = 0;
  cudaGetDevice(&device);
  cudaDeviceProp prop;
  if (cudaGetDeviceProperties(&prop, device) != cudaSuccess)
  {
    if (why)
      *why = "no CUDA device (cudaGetDeviceProperties failed)";
    cudaGetLastError();
    return false;
  }
  // A device of an architecture the build has no code for (CMAKE_CUDA_ARCHITECTURES).
  cudaFuncAttributes attr;
  const cudaError_t k = cudaFuncGetAttributes(&attr, renderKernel<float>);
  if (k != cudaSuccess)
  {
    if (why)
      *why = std::string("no CUDA device this build can run on (") + prop.name + ", sm_" +
        std::to_string(prop.major * 10 + prop.minor) + ": " + cudaGetErrorString(k) + ")";
    cudaGetLastError();
    return false;
  }
  if (why)
    *why = prop.name;
  if (deviceOut)
    *deviceOut = device;
  return true;
}

template <class T>
int maxThreadsOf()
{
  cudaFuncAttributes attr;
  return cudaFuncGetAttributes(&attr, renderKernel<T>) == cudaSuccess ? attr.maxThreadsPerBlock : 0;
}

} // namespace

bool cudaBackendBuilt()
{
  return true;
}

bool cudaDeviceAvailable(std::string* why)
{
  return probeDevice(nullptr, why);
}

struct CudaRenderer::Impl
{
  int device = 0;
  std::string deviceName, lastError;
  cudaStream_t stream = nullptr;
  cudaEvent_t start = nullptr, stop = nullptr;
  double kernelMs = 0.0;

  DeviceBuffer volume, bricks, totals;
  VolumeKey volumeKey;
  BricksKey bricksKey;
  std::vector<unsigned char> staging; ///< gather buffer for strided volumes
  std::map<const View*, DeviceView> views;

  ~Impl()
  {
    cudaSetDevice(device);
    for (auto& kv : views)
      kv.second.release();
    volume.release();
    bricks.release();
    totals.release();
    if (start)
      cudaEventDestroy(start);
    if (stop)
      cudaEventDestroy(stop);
    if (stream)
      cudaStreamDestroy(stream);
  }

  // The volume packed on the device, re-sent only when what it was made from changed.
  bool uploadVolume(const VolumeDesc& v, uint64_t version, Check& check)
  {
    VolumeKey key;
    key.data = v.data;
    key.type = v.type;
    key.dims = v.dims;
    key.strides = v.effectiveStrides();
    key.version = version;
    key.valid = true;
    if (key == volumeKey)
      return true;
    volumeKey.valid = false;
    const size_t size = size_t(scalarSize(v.type));
    const size_t n = size_t(v.voxelCount());
    if (!volume.reserve(n * size, check))
      return false;
    const glm::i64vec3 s = key.strides;
    const glm::i64vec3 packed{ 1, int64_t(v.dims.x), int64_t(v.dims.x) * int64_t(v.dims.y) };
    const void* src = v.data;
    if (s != packed)
    {
      // One component of an interleaved array, or any other layout: gathered on the host.
      try
      {
        staging.resize(n * size);
      }
      catch (const std::bad_alloc&)
      {
        check.status = Status::OutOfMemory;
        check.message->assign("staging buffer for a strided volume");
        return false;
      }
      const auto* in = static_cast<const unsigned char*>(v.data);
      unsigned char* outp = staging.data();
      for (int k = 0; k < v.dims.z; ++k)
        for (int j = 0; j < v.dims.y; ++j)
          for (int i = 0; i < v.dims.x; ++i, outp += size)
            std::memcpy(outp, in + size_t(int64_t(i) * s.x + int64_t(j) * s.y + int64_t(k) * s.z) * size, size);
      src = staging.data();
    }
    if (!check(cudaMemcpyAsync(volume.ptr, src, n * size, cudaMemcpyHostToDevice, stream), "volume upload") ||
      !check(cudaStreamSynchronize(stream), "volume upload"))
      return false;
    volumeKey = key;
    return true;
  }

  bool uploadBricks(const VolumeBricks& b, const FrameRequest& r, bool rebuilt, Check& check)
  {
    BricksKey key;
    key.owner = &b;
    key.data = b.statistics().data();
    key.count = b.statistics().size();
    key.kappaMin = r.settings.kappaMin;
    key.kappaMax = r.settings.kappaMax;
    key.valid = true;
    if (!rebuilt && key == bricksKey)
      return true;
    bricksKey.valid = false;
    // One buffer: the bricks, then their regions (16-byte bricks keep the regions aligned).
    const size_t n = key.count * sizeof(BrickStatistics), m = b.regions().size() * sizeof(BrickRange);
    if (!bricks.reserve(n + m, check) ||
      !check(cudaMemcpyAsync(bricks.ptr, key.data, n, cudaMemcpyHostToDevice, stream), "brick upload") ||
      !check(cudaMemcpyAsync(static_cast<char*>(bricks.ptr) + n, b.regions().data(), m, cudaMemcpyHostToDevice, stream),
        "brick region upload"))
      return false;
    bricksKey = key;
    return true;
  }

  template <class T>
  void launch(const VolumeView<T>& vol, const BrickGrid& grid, const FrameParams& p, const FrameBuffers& out,
    dim3 blocks, dim3 threads)
  {
    renderKernel<T><<<blocks, threads, 0, stream>>>(vol, grid, p, out, totals.as<Totals>());
  }

  Status frame(const FrameRequest& r, VolumeBricks& hostBricks, View& view, FrameParams params,
    FrameStatistics& stats, int bw, int bh)
  {
    Check check{ &lastError };
    lastError.clear();
    if (!check(cudaSetDevice(device), "cudaSetDevice"))
      return check.status;
    if (!uploadVolume(r.volume, r.dataVersion, check) ||
      !uploadBricks(hostBricks, r, stats.bricksRebuilt, check) || !totals.reserve(sizeof(Totals), check))
      return check.status;

    const size_t n = size_t(r.width) * size_t(r.height);
    DeviceView& dv = views[&view];
    const size_t oldPixels = dv.depth.bytes / sizeof(float);
    if (!dv.prediction[0].reserve(n * sizeof(float), check) || !dv.prediction[1].reserve(n * sizeof(float), check) ||
      !dv.rgba.reserve(4 * n, check) || !dv.depth.reserve(n * sizeof(float), check) ||
      !dv.traversal.reserve(n, check))
      return check.status;
    if (dv.depth.bytes / sizeof(float) != oldPixels)
      dv.frameIndex = ~0ull; // reallocated: the halves hold nothing
    // A predicted frame reads the previous frame's half. It is on the device when this
    // renderer wrote the view's last frame; otherwise (first CUDA frame of the view, or
    // the CPU rendered in between) the host's read half is sent.
    if (!params.fullFrame && dv.frameIndex != view.prediction.frameIndex())
      if (!check(cudaMemcpyAsync(dv.prediction[dv.current].ptr, view.prediction.read(), n * sizeof(float),
                   cudaMemcpyHostToDevice, stream),
            "prediction upload"))
        return check.status;
    if (r.opaqueDepth)
    {
      if (!dv.opaque.reserve(n * sizeof(float), check) ||
        !check(cudaMemcpyAsync(dv.opaque.ptr, r.opaqueDepth, n * sizeof(float), cudaMemcpyHostToDevice, stream),
          "opaque depth upload"))
        return check.status;
      params.opaqueDepth = dv.opaque.as<float>();
    }

    FrameBuffers out;
    out.predictionIn = dv.prediction[dv.current].as<float>();
    out.predictionOut = dv.prediction[1 - dv.current].as<float>();
    out.rgba = dv.rgba.as<uint8_t>();
    out.depth = dv.depth.as<float>();
    out.traversal = dv.traversal.as<uint8_t>();
    BrickGrid grid = hostBricks.grid();
    grid.bricks = bricks.as<BrickStatistics>();
    if (grid.regions)
      grid.regions = reinterpret_cast<const BrickRange*>(grid.bricks + hostBricks.statistics().size());
    // The clearance map is not uploaded: the walks leave the same boxes brick by brick and
    // by region, to the same state (CellWalk::leaveBox), so the frame is the same.
    grid.clearance = nullptr;
    VolumeDesc d = r.volume;
    d.data = volume.ptr;
    d.strides = glm::i64vec3(0); // packed on the device

    if (!check(cudaMemsetAsync(totals.ptr, 0, sizeof(Totals), stream), "cudaMemset"))
      return check.status;
    const dim3 threads{ unsigned(bw), unsigned(bh) };
    const dim3 blocks{ unsigned((r.width + bw - 1) / bw), unsigned((r.height + bh - 1) / bh) };
    cudaEventRecord(start, stream);
    if (params.reproject)
    {
      static_assert(kReprojectionUnwritten == 0xFFFFFFFFu, "the memset below writes it byte by byte");
      if (!dv.reprojected.reserve(n * sizeof(float), check) ||
        !check(cudaMemsetAsync(dv.reprojected.ptr, 0xFF, n * sizeof(float), stream), "cudaMemset")) // unwritten
        return check.status;
      reprojectScatterKernel<<<blocks, threads, 0, stream>>>(params, lastFrameParams(params),
        out.predictionIn, dv.reprojected.as<unsigned int>());
      reprojectFillKernel<<<unsigned((n + 255) / 256), 256, 0, stream>>>(
        n, out.predictionIn, dv.reprojected.as<float>());
      out.predictionIn = dv.reprojected.as<float>();
    }
    visitVolume(d, [&](auto vol) { launch(vol, grid, params, out, blocks, threads); });
    if (!check(cudaGetLastError(), "kernel launch"))
      return check.status;
    cudaEventRecord(stop, stream);

    Totals t;
    if (!check(cudaMemcpyAsync(view.rgba.data(), dv.rgba.ptr, 4 * n, cudaMemcpyDeviceToHost, stream), "copy back") ||
      !check(cudaMemcpyAsync(view.depth.data(), dv.depth.ptr, n * sizeof(float), cudaMemcpyDeviceToHost, stream),
        "copy back") ||
      !check(cudaMemcpyAsync(view.traversal.data(), dv.traversal.ptr, n, cudaMemcpyDeviceToHost, stream), "copy back") ||
      !check(cudaMemcpyAsync(view.prediction.write(), out.predictionOut, n * sizeof(float), cudaMemcpyDeviceToHost,
               stream),
        "copy back") ||
      !check(cudaMemcpyAsync(&t, totals.ptr, sizeof(Totals), cudaMemcpyDeviceToHost, stream), "copy back") ||
      !check(cudaStreamSynchronize(stream), "kernel"))
      return check.status;
    float ms = 0.0f;
    cudaEventElapsedTime(&ms, start, stop);
    kernelMs = double(ms);

    for (int k = 0; k < int(TraversalKind::Count); ++k)
      stats.pixels[k] = t.pixels[k];
    stats.hits = t.hits;
    stats.samples = t.samples;
    stats.cells = t.cells;
    stats.bricksSkipped = t.bricksSkipped;
    // The written half is what the next frame of this view reads.
    dv.current = 1 - dv.current;
    dv.frameIndex = view.prediction.frameIndex() + 1; // endFrame() advances it by one
    return Status::Ok;
  }

  int maxThreadsCache[8] = {};

  // The kernel's largest block on this device (its registers per thread decide), per type.
  int maxThreads(ScalarType type)
  {
    int& cached = maxThreadsCache[int(type) & 7];
    if (cached == 0)
      cached = queryMaxThreads(type);
    return cached;
  }

  static int queryMaxThreads(ScalarType type)
  {
    switch (type)
    {
      case ScalarType::Int8: return maxThreadsOf<int8_t>();
      case ScalarType::UInt8: return maxThreadsOf<uint8_t>();
      case ScalarType::Int16: return maxThreadsOf<int16_t>();
      case ScalarType::UInt16: return maxThreadsOf<uint16_t>();
      case ScalarType::Int32: return maxThreadsOf<int32_t>();
      case ScalarType::UInt32: return maxThreadsOf<uint32_t>();
      case ScalarType::Float32: return maxThreadsOf<float>();
      case ScalarType::Float64: break;
    }
    return maxThreadsOf<double>();
  }
};

CudaRenderer::CudaRenderer()
  : impl_(new Impl)
{
}

CudaRenderer::~CudaRenderer() = default;

std::unique_ptr<CudaRenderer> CudaRenderer::create(std::string* why)
{
  int device = 0;
  std::string name;
  if (!probeDevice(&device, &name))
  {
    if (why)
      *why = name;
    return nullptr;
  }
  std::unique_ptr<CudaRenderer> r(new CudaRenderer);
  Impl& in = *r->impl_;
  in.device = device;
  in.deviceName = name;
  if (cudaSetDevice(device) != cudaSuccess || cudaStreamCreateWithFlags(&in.stream, cudaStreamNonBlocking) != cudaSuccess ||
    cudaEventCreate(&in.start) != cudaSuccess || cudaEventCreate(&in.stop) != cudaSuccess)
  {
    if (why)
      *why = std::string("no CUDA device usable (") + cudaGetErrorString(cudaGetLastError()) + ")";
    return nullptr;
  }
  if (why)
    *why = name;
  return r;
}

Status CudaRenderer::render(const FrameRequest& r, VolumeBricks& bricks, View& view, FrameStatistics& stats)
{
  const auto t0 = Clock::now();
  stats = FrameStatistics{};
  impl_->kernelMs = 0.0;
  const int threads = blockWidth * blockHeight;
  Status st = blockWidth < 1 || blockHeight < 1 || threads > 1024 ? Status::InvalidSettings : Status::Ok;
  if (st == Status::Ok && validate(r) == Status::Ok && threads > impl_->maxThreads(r.volume.type))
    st = Status::InvalidSettings; // more threads than the kernel's registers allow on this device
  FrameParams params;
  if (st == Status::Ok)
    st = prepareFrame(r, bricks, view, params, stats);
  if (st == Status::Ok)
    st = impl_->frame(r, bricks, view, params, stats, blockWidth, blockHeight);
  if (st != Status::Ok)
  {
    blankView(r, view);
    stats.timeMs = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    return st;
  }
  view.prediction.endFrame();
  stats.timeMs = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  return Status::Ok;
}

const std::string& CudaRenderer::deviceName() const
{
  return impl_->deviceName;
}

double CudaRenderer::lastKernelMs() const
{
  return impl_->kernelMs;
}

const std::string& CudaRenderer::lastError() const
{
  return impl_->lastError;
}

size_t CudaRenderer::deviceBytes() const
{
  size_t b = impl_->volume.bytes + impl_->bricks.bytes + impl_->totals.bytes;
  for (const auto& kv : impl_->views)
    b += kv.second.bytes();
  return b;
}

void CudaRenderer::forget(const View& view)
{
  auto it = impl_->views.find(&view);
  if (it == impl_->views.end())
    return;
  cudaSetDevice(impl_->device);
  it->second.release();
  impl_->views.erase(it);
}

} // namespace pbvr
