// Volume access over native scalar types (paper Appendix A): clamp addressing, trilinear
// sampling and central-difference gradients. Coordinates are *index space*: voxel
// (i, j, k) sits at the point (i, j, k), so a volume of dims n spans [0, n-1] per axis and
// cell (i, j, k) is the box [i, i+1] x [j, j+1] x [k, k+1].
#pragma once

#include "pbvr/Config.h"

#include <cstring>
#include <type_traits>

// The x86-64-v3 copy of the CPU code (CpuKernels.h) samples a cell's corners four lanes
// at a time (VolumeView::sampleLanes). Elsewhere (the baseline copy, CUDA) samples are
// scalar.
#if defined(__AVX2__) && defined(__FMA__) && !defined(__CUDA_ARCH__)
#include <immintrin.h>
#define PBVR_SAMPLE_LANES 1
#else
#define PBVR_SAMPLE_LANES 0
#endif

namespace pbvr
{

#if PBVR_SAMPLE_LANES
/// The least and the greatest of a vector's 4 lanes.
inline float leastOfLanes(__m128 m)
{
  m = _mm_min_ps(m, _mm_movehl_ps(m, m));
  return _mm_cvtss_f32(_mm_min_ss(m, _mm_movehdup_ps(m)));
}

inline float greatestOfLanes(__m128 m)
{
  m = _mm_max_ps(m, _mm_movehl_ps(m, m));
  return _mm_cvtss_f32(_mm_max_ss(m, _mm_movehdup_ps(m)));
}
#endif

enum class ScalarType : uint8_t
{
  Int8,
  UInt8,
  Int16,
  UInt16,
  Int32,
  UInt32,
  Float32,
  Float64
};

/// Size in bytes of one value of `type`.
inline int scalarSize(ScalarType type)
{
  switch (type)
  {
    case ScalarType::Int8:
    case ScalarType::UInt8: return 1;
    case ScalarType::Int16:
    case ScalarType::UInt16: return 2;
    case ScalarType::Int32:
    case ScalarType::UInt32:
    case ScalarType::Float32: return 4;
    case ScalarType::Float64: return 8;
  }
  return 0;
}

/// The arithmetic type used for values of T. Every type is read natively and widened in
/// registers; double stays double because float would overflow or lose its range.
template <class T>
struct RealOf
{
  using type = float;
};
template <>
struct RealOf<double>
{
  using type = double;
};

/// A type-erased description of caller-owned scalars (no copy is made). Strides are in
/// elements and may describe one component of a multi-component array.
struct VolumeDesc
{
  ScalarType type = ScalarType::Float32;
  const void* data = nullptr;
  glm::ivec3 dims{ 0 };
  glm::vec3 spacing{ 1.0f };
  glm::i64vec3 strides{ 0 }; ///< zero means packed: {1, nx, nx*ny}

  glm::i64vec3 effectiveStrides() const
  {
    if (strides.x != 0 || strides.y != 0 || strides.z != 0)
      return strides;
    return { 1, int64_t(dims.x), int64_t(dims.x) * int64_t(dims.y) };
  }
  int64_t voxelCount() const { return int64_t(dims.x) * int64_t(dims.y) * int64_t(dims.z); }
};

/// Trilinear interpolation of the 8 corner values of a cell (corner index ix + 2 iy + 4 iz)
/// at local coordinates f in [0,1]^3. The one copy of the interpolation formula.
template <class Real>
PBVR_FORCEINLINE PBVR_HOSTDEV Real trilinear(const Real c[8], glm::vec3 f)
{
  const Real fx = f.x, fy = f.y, fz = f.z;
  const Real x00 = c[0] + (c[1] - c[0]) * fx;
  const Real x10 = c[2] + (c[3] - c[2]) * fx;
  const Real x01 = c[4] + (c[5] - c[4]) * fx;
  const Real x11 = c[6] + (c[7] - c[6]) * fx;
  const Real y0 = x00 + (x10 - x00) * fy;
  const Real y1 = x01 + (x11 - x01) * fy;
  return y0 + (y1 - y0) * fz;
}

/// A typed view over native scalars with clamp addressing (the edge voxel repeats, as
/// CUDA's cudaAddressModeClamp does in the paper).
template <class T>
struct VolumeView
{
  using Scalar = T;
  using Real = typename RealOf<T>::type;

  const T* data = nullptr;
  glm::ivec3 dims{ 0 };
  glm::i64vec3 strides{ 0 };
  glm::vec3 spacing{ 1.0f };
  /// From a cell's first corner to its far corner on each axis: the stride, or zero on an
  /// axis of one voxel, whose one degenerate cell repeats its voxel. Known once per volume
  /// rather than tested for every cell: a cell below cellCount() always has its far
  /// corner inside the volume on an axis of two voxels or more.
  glm::i64vec3 cornerSteps{ 0 };
  /// The largest coordinate and the last cell on each axis, for sample's clamp: also
  /// known once per volume, not converted from dims for every sample.
  glm::vec3 upper{ 0.0f };
  glm::ivec3 lastCell{ 0 };
  // cornerSteps, upper and lastCell are set by the constructor from a VolumeDesc. A view
  // whose fields are filled in one by one can only use at() and native().

  VolumeView() = default;
  explicit VolumeView(const VolumeDesc& d)
    : data(static_cast<const T*>(d.data))
    , dims(d.dims)
    , strides(d.effectiveStrides())
    , spacing(d.spacing)
    , cornerSteps(d.dims.x > 1 ? strides.x : 0, d.dims.y > 1 ? strides.y : 0, d.dims.z > 1 ? strides.z : 0)
    , upper(glm::vec3(d.dims - 1))
    , lastCell(cellCount() - 1)
  {
  }

  /// Number of cells per axis; an axis of one voxel has one degenerate cell.
  PBVR_HOSTDEV glm::ivec3 cellCount() const { return glm::max(dims - 1, glm::ivec3(1)); }

  /// Value at voxel (i, j, k), which must be inside the volume. 64-bit offsets: volumes
  /// may exceed 2^31 voxels.
  PBVR_HOSTDEV Real at(int i, int j, int k) const { return Real(native(i, j, k)); }

  /// The stored value itself, before widening to Real (int32 and uint32 values above 2^24
  /// do not survive the float conversion; brick ranges must see the exact value).
  PBVR_HOSTDEV T native(int i, int j, int k) const { return *address({ i, j, k }); }

  /// Where voxel c is stored.
  PBVR_FORCEINLINE PBVR_HOSTDEV const T* address(glm::ivec3 c) const
  {
    return data + (int64_t(c.x) * strides.x + int64_t(c.y) * strides.y + int64_t(c.z) * strides.z);
  }

  /// Where a cell's 8 corners lie from its first, in cellCorners' order (bit 0 x, bit 1 y,
  /// bit 2 z): one base offset and three steps instead of eight three-term offsets, since
  /// this runs for every cell and every sample.
  PBVR_FORCEINLINE PBVR_HOSTDEV void cornerOffsets(int64_t o[8]) const
  {
    const int64_t dx = cornerSteps.x, dy = cornerSteps.y, dz = cornerSteps.z;
    o[0] = 0;
    o[1] = dx;
    o[2] = dy;
    o[3] = dx + dy;
    o[4] = dz;
    o[5] = dx + dz;
    o[6] = dy + dz;
    o[7] = dx + dy + dz;
  }

  /// The 8 corner values of cell c, a cell of the volume (0 <= c < cellCount()). In the
  /// x86-64-v3 copy, with packed x, read as sampleLanes reads them (cornerQuad).
  PBVR_FORCEINLINE PBVR_HOSTDEV void cellCorners(glm::ivec3 c, Real v[8]) const
  {
    Real lo, hi; // unused: the compiler drops them
    cellCorners(c, v, lo, hi);
  }

  /// cellCorners, and the least and greatest of the 8 values: full traversal's test of a
  /// cell's range. In the v3 copy they come from the registers the corners are read into,
  /// not from 14 scalar comparisons. (With a NaN corner the range is unspecified: the
  /// cell's solve finds no root in it either way.)
  PBVR_FORCEINLINE PBVR_HOSTDEV void cellCorners(glm::ivec3 c, Real v[8], Real& lo, Real& hi) const
  {
#if PBVR_SAMPLE_LANES
    if constexpr (kLanes)
      if (cornerSteps.x == 1)
      {
        __m128 a, b;
        cellQuads(c, a, b);
        _mm_storeu_ps(v, a);
        _mm_storeu_ps(v + 4, b);
        lo = leastOfLanes(_mm_min_ps(a, b));
        hi = greatestOfLanes(_mm_max_ps(a, b));
        return;
      }
#endif
    const T* p = address(c);
    int64_t o[8];
    cornerOffsets(o);
    for (int i = 0; i < 8; ++i)
      v[i] = Real(p[o[i]]);
    lo = hi = v[0];
    for (int i = 1; i < 8; ++i)
    {
      lo = v[i] < lo ? v[i] : lo;
      hi = v[i] > hi ? v[i] : hi;
    }
  }

  /// The cell that contains index-space point p, clamped into the volume.
  PBVR_HOSTDEV glm::ivec3 cellOf(glm::vec3 p) const
  {
    const glm::ivec3 n = cellCount();
    return { cellIndex(p.x, n.x), cellIndex(p.y, n.y), cellIndex(p.z, n.z) };
  }

  /// Trilinear sample at index-space point p with clamp addressing.
  PBVR_FORCEINLINE PBVR_HOSTDEV Real sample(glm::vec3 p) const
  {
#if PBVR_SAMPLE_LANES
    if constexpr (kLanes)
      if (cornerSteps.x == 1)
        return sampleLanes(p);
#endif
    return sampleScalar(p);
  }

  /// sample as `trilinear` of the corners' array: the definition that sampleLanes follows.
  /// (In the v3 copy cellCorners reads the array as sampleLanes reads its corners.)
  PBVR_FORCEINLINE PBVR_HOSTDEV Real sampleScalar(glm::vec3 p) const
  {
    glm::ivec3 c;
    const glm::vec3 f = locate(p, c);
    Real v[8];
    cellCorners(c, v);
    return trilinear(v, f);
  }

  /// The cell c that sample reads at point p (clamped into the volume) and p's position
  /// in it, in [0, 1]^3.
  PBVR_FORCEINLINE PBVR_HOSTDEV glm::vec3 locate(glm::vec3 p, glm::ivec3& c) const
  {
    const glm::vec3 q = { clampf(p.x, 0.0f, upper.x), clampf(p.y, 0.0f, upper.y), clampf(p.z, 0.0f, upper.z) };
    // q >= 0, so truncation is floor (floorf is a library call on x86-64 without SSE4.1),
    // and q <= dims - 1, so only the last voxel plane needs the cell below it: cellOf(q).
    c = { glm::min(int(q.x), lastCell.x), glm::min(int(q.y), lastCell.y), glm::min(int(q.z), lastCell.z) };
    return glm::min(q - glm::vec3(c), glm::vec3(1.0f));
  }

#if PBVR_SAMPLE_LANES
  /// The scalar types sampleLanes reads: widened to float in vector registers. (Unsigned
  /// 32-bit values and doubles have no such widening; they are sampled one corner at a time.)
  static constexpr bool kLanes = std::is_same_v<Real, float> && !std::is_same_v<T, uint32_t>;

  /// sampleScalar with the corners in vector registers: with packed x (cornerSteps.x ==
  /// 1) a corner's x neighbour is the next element, so the 8 corners are 4 loads of 2,
  /// widened 4 at a time, where the scalar code spent most of a sample's instructions
  /// on 8 loads and 8 conversions. trilinear's operations are the same, in the same order
  /// and with the same roundings, so the two agree to the bit
  /// (core.Volume.SampleLanesMatchScalarForEachType).
  PBVR_FORCEINLINE Real sampleLanes(glm::vec3 p) const
  {
    glm::ivec3 c;
    const glm::vec3 f = locate(p, c);
    __m128 a, b;
    cellQuads(c, a, b);
    return trilinearLanes(a, b, f);
  }

  /// Cell c's corners 0-3 (z = 0) in a and 4-7 (z = 1) in b, x fastest, with packed x.
  PBVR_FORCEINLINE void cellQuads(glm::ivec3 c, __m128& a, __m128& b) const
  {
    const T* base = packedAddress(c);
    a = cornerQuad(base, cornerSteps.y);
    b = cornerQuad(base + cornerSteps.z, cornerSteps.y);
  }

  /// trilinear of the values a (corners 0-3) and b (4-7). Each lerp a + (b - a) t is
  /// written as trilinear writes it, a multiply and an add, which the compiler contracts
  /// into one fused multiply-add exactly where it contracts trilinear's (with -O2 and up).
  PBVR_FORCEINLINE static float trilinearLanes(__m128 a, __m128 b, glm::vec3 f)
  {
    auto lerp = [](__m128 u, __m128 v, __m128 t) { return _mm_add_ps(_mm_mul_ps(_mm_sub_ps(v, u), t), u); };
    // x00 x10 x01 x11, then y0 y1, then the value.
    const __m128 lo = _mm_shuffle_ps(a, b, _MM_SHUFFLE(2, 0, 2, 0)); // corners 0 2 4 6
    const __m128 hi = _mm_shuffle_ps(a, b, _MM_SHUFFLE(3, 1, 3, 1)); // corners 1 3 5 7
    const __m128 x = lerp(lo, hi, _mm_set1_ps(f.x));
    const __m128 y = lerp(_mm_shuffle_ps(x, x, _MM_SHUFFLE(2, 0, 2, 0)), _mm_shuffle_ps(x, x, _MM_SHUFFLE(3, 1, 3, 1)),
      _mm_set1_ps(f.y));
    return _mm_cvtss_f32(lerp(y, _mm_movehdup_ps(y), _mm_set1_ps(f.z)));
  }

  /// gradientScalar<2> inside the faces (insideFaces<1>), with packed x, in vector
  /// registers: 12 loads instead of 32. Each axis' 8 differences are the scalar code's, of
  /// the same values in the same order, and go through the same interpolation
  /// (trilinearLanes), so the gradient is the same to the bit.
  PBVR_FORCEINLINE glm::vec3 gradientLanes(glm::vec3 p) const
  {
    const glm::ivec3 c(int(p.x), int(p.y), int(p.z));
    const glm::vec3 f = p - glm::vec3(c);
    const T* base = packedAddress(c);
    const int64_t dy = strides.y, dz = strides.z;
    // The 4 rows (y, z) of the cell, each's 4 voxels x - 1 .. x + 2; the cell's own corners
    // are the middle two of each (a: z = 0, b: z = 1), and along x the differences are
    // x+1 - (x-1) and x+2 - x.
    const __m128 r00 = rowOf4(base - 1), r10 = rowOf4(base + dy - 1), r01 = rowOf4(base + dz - 1),
                 r11 = rowOf4(base + dy + dz - 1);
    const __m128 a = _mm_shuffle_ps(r00, r10, _MM_SHUFFLE(2, 1, 2, 1)), b = _mm_shuffle_ps(r01, r11, _MM_SHUFFLE(2, 1, 2, 1));
    auto alongX = [](__m128 r0, __m128 r1) {
      return _mm_sub_ps(_mm_shuffle_ps(r0, r1, _MM_SHUFFLE(3, 2, 3, 2)), _mm_shuffle_ps(r0, r1, _MM_SHUFFLE(1, 0, 1, 0)));
    };
    // y: rows y - 1 and y + 2 (m); the differences y+1 - (y-1) and y+2 - y.
    auto alongY = [&](__m128 own, const T* p) {
      const __m128 m = cornerQuad(p - dy, 3 * dy);
      return _mm_sub_ps(_mm_shuffle_ps(own, m, _MM_SHUFFLE(3, 2, 3, 2)), _mm_shuffle_ps(m, own, _MM_SHUFFLE(1, 0, 1, 0)));
    };
    const float gx = trilinearLanes(alongX(r00, r10), alongX(r01, r11), f);
    const float gy = trilinearLanes(alongY(a, base), alongY(b, base + dz), f);
    const float gz = trilinearLanes(
      _mm_sub_ps(b, cornerQuad(base - dz, dy)), _mm_sub_ps(cornerQuad(base + 2 * dz, dy), a), f);
    return { centralDifference(gx, 0.0f, 2) / spacing.x, centralDifference(gy, 0.0f, 2) / spacing.y,
      centralDifference(gz, 0.0f, 2) / spacing.z };
  }

  /// address(c) where x is packed (strides.x == 1): one multiplication fewer.
  PBVR_FORCEINLINE const T* packedAddress(glm::ivec3 c) const
  {
    return data + (int64_t(c.x) + int64_t(c.y) * strides.y + int64_t(c.z) * strides.z);
  }

  /// The values at p .. p + 3 as floats.
  PBVR_FORCEINLINE static __m128 rowOf4(const T* p)
  {
    if constexpr (sizeof(T) == 1)
      return toFloats(_mm_loadu_si32(p));
    else if constexpr (sizeof(T) == 2)
      return toFloats(_mm_loadu_si64(p));
    else
      return toFloats(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
  }

  /// The values at p, p + 1, p + dy and p + dy + 1 as floats.
  PBVR_FORCEINLINE static __m128 cornerQuad(const T* p, int64_t dy)
  {
    if constexpr (sizeof(T) == 1)
    {
      uint16_t r0, r1;
      std::memcpy(&r0, p, 2);
      std::memcpy(&r1, p + dy, 2);
      return toFloats(_mm_insert_epi16(_mm_cvtsi32_si128(r0), r1, 1));
    }
    else if constexpr (sizeof(T) == 2)
      return toFloats(_mm_unpacklo_epi32(_mm_loadu_si32(p), _mm_loadu_si32(p + dy)));
    else
      return toFloats(_mm_unpacklo_epi64(_mm_loadu_si64(p), _mm_loadu_si64(p + dy)));
  }

  /// The 4 values of type T at the start of v, as floats (T's own conversion to float).
  PBVR_FORCEINLINE static __m128 toFloats(__m128i v)
  {
    if constexpr (std::is_same_v<T, float>)
      return _mm_castsi128_ps(v);
    else if constexpr (sizeof(T) == 1)
      return _mm_cvtepi32_ps(std::is_signed_v<T> ? _mm_cvtepi8_epi32(v) : _mm_cvtepu8_epi32(v));
    else if constexpr (sizeof(T) == 2)
      return _mm_cvtepi32_ps(std::is_signed_v<T> ? _mm_cvtepi16_epi32(v) : _mm_cvtepu16_epi32(v));
    else
      return _mm_cvtepi32_ps(v); // int32
  }
#else
  static constexpr bool kLanes = false;
#endif

  /// Gradient in physical units (per unit of spacing) at index-space point p, by central
  /// differences of O(h^2) (6 samples) or O(h^4) (12 samples), h = one voxel (Appendix A.2).
  PBVR_HOSTDEV glm::vec<3, Real> gradient(glm::vec3 p, int order) const
  {
    return order == 4 ? gradientOf<4>(p) : gradientOf<2>(p);
  }

  /// gradient of a constant order (its choices then made at compile time).
  template <int order>
  PBVR_HOSTDEV glm::vec<3, Real> gradientOf(glm::vec3 p) const
  {
#if PBVR_SAMPLE_LANES
    if constexpr (kLanes && order == 2)
      if (cornerSteps.x == 1 && insideFaces<1>(p))
        return gradientLanes(p);
#endif
    return gradientScalar<order>(p);
  }

  /// Whether every sample of a gradient at p, up to r voxels from it, lies inside the
  /// volume, unclamped.
  template <int r>
  PBVR_FORCEINLINE PBVR_HOSTDEV bool insideFaces(glm::vec3 p) const
  {
    return p.x >= float(r) && p.y >= float(r) && p.z >= float(r) && p.x < float(dims.x - 1 - r) &&
      p.y < float(dims.y - 1 - r) && p.z < float(dims.z - 1 - r);
  }

  /// gradientOf one corner at a time: the definition that gradientLanes follows.
  template <int order>
  PBVR_HOSTDEV glm::vec<3, Real> gradientScalar(glm::vec3 p) const
  {
    constexpr int r = order == 4 ? 2 : 1; // the farthest sample from p, in voxels
    // Away from the faces, where no sample is clamped, the samples p +- k e lie in the cells
    // c +- k e of p's cell c, at p's own fraction f. The interpolant is linear in the corner
    // values, so each axis' difference of samples is one interpolation of the corners'
    // differences: 3 interpolations instead of 6 or 12.
    if (insideFaces<r>(p))
    {
      const glm::ivec3 c(int(p.x), int(p.y), int(p.z));
      const glm::vec3 f = p - glm::vec3(c);
      // The cell's own corners are read once for all three axes; along axis a a corner's
      // neighbour 1 voxel ahead or behind is either another of its corners or a voxel
      // beyond the cell (32 reads for order 2 instead of 48). The differences are of the
      // same voxels, so the gradient is the same to the bit.
      const T* base = address(c);
      int64_t corner[8];
      cornerOffsets(corner);
      Real own[8];
      for (int i = 0; i < 8; ++i)
        own[i] = Real(base[corner[i]]);
      const glm::vec<3, Real> g(axisDifference<0>(base, corner, own, f, order),
        axisDifference<1>(base, corner, own, f, order), axisDifference<2>(base, corner, own, f, order));
      return g;
    }
    glm::vec<3, Real> g;
    for (int a = 0; a < 3; ++a)
    {
      glm::vec3 e(0.0f);
      e[a] = 1.0f;
      const Real d2 = order == 4 ? sample(p + 2.0f * e) - sample(p - 2.0f * e) : Real(0);
      g[a] = centralDifference(sample(p + e) - sample(p - e), d2, order) / Real(spacing[a]);
    }
    return g;
  }

  /// gradient's difference along axis A at cell-local point f, from the cell's corners
  /// `own` at `base` and their offsets `corner` (A a constant, so that the choice by
  /// corner is made at compile time).
  template <int A>
  PBVR_FORCEINLINE PBVR_HOSTDEV Real axisDifference(
    const T* base, const int64_t corner[8], const Real own[8], glm::vec3 f, int order) const
  {
    constexpr int bit = 1 << A; // cellCorners' index: bit 0 x, bit 1 y, bit 2 z
    const int64_t sa = cornerSteps[A]; // the stride: inside the faces no axis has one voxel
    Real d1[8], d2[8];
    for (int i = 0; i < 8; ++i)
    {
      const T* q = base + corner[i];
      d1[i] = (i & bit) ? Real(q[sa]) - own[i ^ bit] : own[i | bit] - Real(q[-sa]);
      if (order == 4)
        d2[i] = Real(q[2 * sa]) - Real(q[-2 * sa]);
    }
    const Real far = order == 4 ? trilinear(d2, f) : Real(0);
    return centralDifference(trilinear(d1, f), far, order) / Real(spacing[A]);
  }

  /// The central difference of A.2 from the differences of the samples one voxel (d1)
  /// and two voxels (d2, order 4 only) either side of the point.
  PBVR_HOSTDEV static Real centralDifference(Real d1, Real d2, int order)
  {
    return order == 4 ? (Real(8) * d1 - d2) / Real(12) : d1 / Real(2);
  }

  /// Field samples a gradient of this order costs.
  PBVR_HOSTDEV static int gradientSamples(int order) { return order == 4 ? 12 : 6; }
};

/// Calls f(VolumeView<T>) with the view of the native type of `desc`.
template <class F>
decltype(auto) visitVolume(const VolumeDesc& desc, F&& f)
{
  switch (desc.type)
  {
    case ScalarType::Int8: return f(VolumeView<int8_t>(desc));
    case ScalarType::UInt8: return f(VolumeView<uint8_t>(desc));
    case ScalarType::Int16: return f(VolumeView<int16_t>(desc));
    case ScalarType::UInt16: return f(VolumeView<uint16_t>(desc));
    case ScalarType::Int32: return f(VolumeView<int32_t>(desc));
    case ScalarType::UInt32: return f(VolumeView<uint32_t>(desc));
    case ScalarType::Float32: return f(VolumeView<float>(desc));
    case ScalarType::Float64: break;
  }
  return f(VolumeView<double>(desc));
}

} // namespace pbvr
