// pbvr core configuration: the host/device annotation and the few math helpers that
// every core header shares. The core is header-only C++17 + GLM and compiles under a
// host compiler and under nvcc alike.
#pragma once

// PBVR_FORCEINLINE marks the small functions of the sampling and walking loops (a
// sample, a walk's step, a brick test). GCC's -O3 heuristics kept some of them out of
// line, and which ones moved with unrelated changes: calls in the innermost loops.
#if defined(__CUDACC__)
// GLM reads CUDA_VERSION, which only <cuda.h> defines; without it GLM_FORCE_CUDA fails.
#include <cuda.h>
#ifndef GLM_FORCE_CUDA
#define GLM_FORCE_CUDA
#endif
#define PBVR_HOSTDEV __host__ __device__
#define PBVR_NOINLINE __noinline__
#define PBVR_FORCEINLINE __forceinline__
#else
#define PBVR_HOSTDEV
#if defined(__GNUC__)
#define PBVR_NOINLINE __attribute__((noinline))
#define PBVR_FORCEINLINE inline __attribute__((always_inline))
#else
#define PBVR_NOINLINE
#define PBVR_FORCEINLINE inline
#endif
#endif

#include <glm/glm.hpp>

#include <cmath>
#include <cstdint>

namespace pbvr
{

// A large finite value stands in for infinity: finite arithmetic keeps comparisons
// meaningful under any floating-point mode.
constexpr float kFar = 3.0e38f;

// min and max as one comparison each. fminf/fmaxf must treat NaN specially and are
// library calls on x86-64 without SSE4.1: in the sampling loop they cost about 7 % of a
// predicted frame. Like fminf/fmaxf, a NaN first operand yields the second.
PBVR_HOSTDEV inline float minf(float a, float b)
{
  return a < b ? a : b;
}

PBVR_HOSTDEV inline float maxf(float a, float b)
{
  return a > b ? a : b;
}

/// v limited to [lo, hi] (lo <= hi). A NaN fails the first test and lands on `lo`, so a
/// NaN coordinate can never address memory outside the volume.
PBVR_HOSTDEV inline float clampf(float v, float lo, float hi)
{
  return v > lo ? minf(v, hi) : lo;
}

PBVR_HOSTDEV inline int clampi(int v, int lo, int hi)
{
  return v < lo ? lo : (v > hi ? hi : v);
}

/// The cell [i, i + 1) of an axis of n cells that holds coordinate v, clamped to 0..n-1 (a
/// NaN gives 0). For the clamped v >= 0 truncation is floor, without floorf: a library
/// call on x86-64 without SSE4.1.
PBVR_HOSTDEV inline int cellIndex(float v, int n)
{
  return clampi(int(clampf(v, 0.0f, float(n))), 0, n - 1);
}

} // namespace pbvr
