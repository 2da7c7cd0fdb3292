// One frame's inputs and the per-pixel function (Algorithm 1) that the CPU backend and
// the CUDA kernel both call: ray generation, the traversal the pixel's prediction state
// selects, shading, window depth and the next prediction value.
#pragma once

#include "pbvr/Bricks.h"
#include "pbvr/Config.h"
#include "pbvr/Prediction.h"
#include "pbvr/Ray.h"
#include "pbvr/Shading.h"
#include "pbvr/Traversal.h"
#include "pbvr/Volume.h"

#include <cstring>

namespace pbvr
{

/// The settings that trade speed for accuracy; each is measured in the benchmark.
struct TraversalSettings
{
  bool predictionEnabled = true;
  /// alpha: a full-traversal frame every alpha frames (4.4), or 1/alpha of the pixels each
  /// predicted frame (RefreshMode::Rolling). The paper uses 10. With searchNeighbourDepths
  /// a part that the refresh finds spreads to the next pixels, so the refresh matters
  /// less: at 512², 20 took 0.93-0.98x the time of 10 without it, with 2.5-6.8x fewer
  /// mismatched pixels (performance.md, the sixth pass).
  int fullRefreshInterval = 20;
  /// dt = 1/kappa voxels (paper 4.5). The paper's range is 0.1-0.3; 0.3-0.4 (steps of 2.5
  /// to 3.3 voxels) brings the depth p99 of headsq under half a voxel and the mismatch of
  /// engine from 0.16 to 0.06 %, for 5-8 % more time (performance.md).
  float kappaMin = 0.3f;
  float kappaMax = 0.4f;
  /// The longest step of sparse and local traversal, 1/kappaMin voxels.
  PBVR_HOSTDEV float largestStep() const { return 1.0f / kappaMin; }
  int brickSize = 8;            ///< cells per brick edge
  /// Bisection iterations after a sparse/local bracket. 3 leaves a bracket of at most
  /// 0.42 voxel for the final linear solve: as accurate as 5 against full traversal and
  /// the analytic fields, and 5 % faster (performance.md).
  int refinementIterations = 3;
  int normalOrder = 2;          ///< 2 or 4: O(h^2) or O(h^4) central differences
  /// How full traversal solves a hit in a cell. Exact: sparse and local walks sample the
  /// trilinear field, so they see the crossings inside a cell that Linear, which looks
  /// only at a cell's entry and exit, does not: with Linear as the reference, most of
  /// headsq-1150's predicted pixels off by more than half a voxel were the prediction's
  /// nearer (true) crossing. Exact costs full traversal 2-9 % and a predicted frame 0-1.5 %
  /// (performance.md, the eighth pass).
  IntersectionMode intersectionMode = IntersectionMode::Exact;
  /// Sparse traversal for every ray that needs a search (no full traversal, no local):
  /// the benchmark's "sparse-only" mode, the paper's fast but lossy baseline.
  bool sparseOnly = false;
  /// How the prediction is verified by full traversal every alpha frames: the paper's
  /// whole frame at once (a frame-time spike), or 1/alpha of the pixels every predicted
  /// frame, each pixel in turn (RefreshMode).
  RefreshMode refreshMode = RefreshMode::Rolling;
  /// Silhouette-aware refresh: a predicted pixel with a neighbour within the frame's
  /// screen motion (FrameParams::motionRadius) whose predicted t is nearer by more than
  /// this many voxels is fully traversed: a nearer surface moving over a farther one
  /// (Fig. 5) arrives from such a neighbour. 0 turns it off.
  float silhouetteVoxels = 0.0f;
  /// A pixel predicted to miss the surface keeps the miss without a traversal when no
  /// pixel within the frame's screen motion was predicted to hit: a surface can only enter
  /// its ray by moving across the screen from one of them. Not used near opaque geometry
  /// (which, moving away, may uncover more of the ray) or when the motion is unknown.
  bool keepMisses = true;
  /// Certified local traversal: a predicted hit is searched for by one sparse walk from
  /// the span's start, sampled at the predicted t (certifiedLocalTraversal; bricks that
  /// cannot hold the isovalue cost no sample), so a nearer surface is found at once (Fig. 5).
  bool certifyLocal = true;
  /// A predicted hit that local traversal loses (no hit, or one farther than the largest
  /// step beyond the prediction) is fully traversed in the same frame: the surface moved
  /// away, or it was thinner than a step and the walk stepped over it (predictedHitSearch).
  bool retraverseLostHits = true;
  /// Where one of a pixel's eight neighbours last hit the surface nearer than the pixel's
  /// own prediction (by more than kNeighbourNearerVoxels), or hit it at all while the
  /// pixel missed, the pixel's ray within a step of that neighbour's t is searched cell by
  /// cell (neighbourCells): a part thinner than a step that the neighbour found, by a
  /// refresh or by chance, is not stepped over, and spreads from pixel to pixel.
  bool searchNeighbourDepths = true;
  /// The starting t of a predicted pixel: its own last value, or the nearest of the last
  /// frame's hit points that project into it in this frame's view, or (Adaptive) the first
  /// while the camera moves little and the second when it moves more.
  Predictor predictor = Predictor::Adaptive;
};

/// The samples a hit costs with these settings: the two ends of its bracket, the
/// refinement's bisections and the gradient (the benchmark's limit_ratio counts these,
/// the floor). A bracket cut short by a brick's face takes fewer bisections.
inline int minimumHitSamples(const TraversalSettings& s)
{
  return 2 + s.refinementIterations + VolumeView<float>::gradientSamples(s.normalOrder);
}

/// The camera as the per-pixel code needs it, in index space (see makeCamera).
struct Camera
{
  glm::mat4 indexToClip{ 1.0f };
  glm::mat4 clipToIndex{ 1.0f };
  glm::vec3 eye{ 0.0f };          ///< camera position in index space
  bool parallel = false;
  glm::mat3 indexToWorldDir{ 1.0f }; ///< linear part of index -> world, for view vectors
  glm::mat3 normalToWorld{ 1.0f };   ///< maps a physical-unit gradient to a world normal
  /// The primary rays as linear functions of a pixel centre's normalised device
  /// coordinates (u, v), formed in double by makeCamera: with perspective, the direction
  /// from the eye toward the far plane's point at (u, v) is along rayBase + u rayU + v rayV;
  /// with parallel projection that is the ray's origin (on the camera plane: through the
  /// eye, parallel to the near plane) and every ray's direction is rayDir.
  glm::vec3 rayBase{ 0.0f, 0.0f, 1.0f }, rayU{ 1.0f, 0.0f, 0.0f }, rayV{ 0.0f, 1.0f, 0.0f }, rayDir{ 0.0f, 0.0f, 1.0f };
  /// Parallel projection: a point p lies at t = dot(p - eye, depthAxis) along the rays.
  glm::vec3 depthAxis{ 0.0f, 0.0f, 1.0f };
  /// The near and far clipping planes: their unit normals (toward the far side) and
  /// signed distances from the rays' start along them. That start is the eye, or a point
  /// of the camera plane, which is parallel to both, so the distances are the frame's and a
  /// ray of direction d reaches the near plane at t = nearDistance / dot(nearNormal, d).
  glm::vec3 nearNormal{ 0.0f, 0.0f, 1.0f }, farNormal{ 0.0f, 0.0f, 1.0f };
  float nearDistance = -1.0f, farDistance = 1.0f;
};

/// The index-space point at normalised device coordinates (x, y, z), in float for the
/// pixels or in double for makeCamera.
template <class T>
PBVR_HOSTDEV inline glm::vec<3, T> unproject(const glm::mat<4, 4, T>& clipToIndex, T ndcX, T ndcY, T ndcZ)
{
  const glm::vec<4, T> h = clipToIndex * glm::vec<4, T>(ndcX, ndcY, ndcZ, T(1));
  return glm::vec<3, T>(h) / h.w;
}

/// Builds the index-space camera. All products and the inverse are formed in double
/// before rounding to float: index space stays near the origin however far the data
/// lies from the world origin, so float rays keep their precision.
inline Camera makeCamera(const glm::dmat4& indexToWorld, const glm::dmat4& worldToClip, const glm::dvec3& eyeWorld,
  bool parallel, glm::vec3 spacing)
{
  Camera c;
  const glm::dmat4 indexToClip = worldToClip * indexToWorld;
  c.indexToClip = glm::mat4(indexToClip);
  c.clipToIndex = glm::mat4(glm::inverse(indexToClip));
  c.eye = glm::vec3(glm::dvec3(glm::inverse(indexToWorld) * glm::dvec4(eyeWorld, 1.0)));
  c.parallel = parallel;
  const glm::dmat3 L(indexToWorld);
  c.indexToWorldDir = glm::mat3(L);
  // The volume's gradient is per unit of spacing; index -> physical is diag(1/spacing),
  // so a world normal is L^-T diag(spacing) g.
  const glm::dmat3 S(glm::dvec3(spacing.x, 0, 0), glm::dvec3(0, spacing.y, 0), glm::dvec3(0, 0, spacing.z));
  c.normalToWorld = glm::mat3(glm::transpose(glm::inverse(L)) * S);
  // The rays: each a few multiply-adds a pixel instead of two unprojections, each with
  // its divisions (viewRay). A projective map is linear before its division by w.
  const glm::dmat4 clipToIndex = glm::inverse(indexToClip);
  const glm::dvec3 e(c.eye);
  auto homogeneous = [&](double u, double v, double z) { return clipToIndex * glm::dvec4(u, v, z, 1.0); };
  auto point = [&](double u, double v, double z) { return unproject(clipToIndex, u, v, z); };
  // Clip-space z = -w on the near plane and z = w on the far one: rows 3 +- 2 of the map.
  const glm::dmat4 m = glm::transpose(indexToClip); // its columns are indexToClip's rows
  const glm::dvec4 nearPlane = m[3] + m[2], farPlane = m[3] - m[2];
  glm::dvec3 base, du, dv;
  if (parallel)
  {
    // An affine map: the near plane's point is linear in (u, v), and so is the point where
    // its ray crosses the camera plane. That plane is parallel to the near one, so every
    // ray reaches the near plane at the same t > 0. (The plane through the eye square to
    // the rays is not parallel to it with anisotropic spacing or a sheared view: off the
    // screen's middle the near plane could lie behind a ray's start.)
    const glm::dvec3 d = glm::normalize(point(0, 0, 1) - point(0, 0, -1));
    const glm::dvec3 n(nearPlane), depthAxis = n / glm::dot(n, d);
    auto toCameraPlane = [&](glm::dvec3 q) { return q - glm::dot(q, depthAxis) * d; }; // along -d
    const glm::dvec3 p0 = point(0, 0, -1);
    base = e + toCameraPlane(p0 - e);
    du = toCameraPlane(point(1, 0, -1) - p0);
    dv = toCameraPlane(point(0, 1, -1) - p0);
    c.rayDir = glm::vec3(d);
    c.depthAxis = glm::vec3(depthAxis);
  }
  else
  {
    // The far plane's point minus the eye, times its w (same sign over the screen): linear.
    auto towardFar = [&](double u, double v) {
      const glm::dvec4 h = homogeneous(u, v, 1);
      return (glm::dvec3(h) - e * h.w) * (homogeneous(0, 0, 1).w < 0.0 ? -1.0 : 1.0);
    };
    const double scale = 1.0 / glm::length(towardFar(0, 0)); // keeps float's range: only the direction counts
    base = towardFar(0, 0) * scale;
    du = (towardFar(1, 0) - towardFar(0, 0)) * scale;
    dv = (towardFar(0, 1) - towardFar(0, 0)) * scale;
  }
  c.rayBase = glm::vec3(base);
  c.rayU = glm::vec3(du);
  c.rayV = glm::vec3(dv);
  // Plane q holds the points p with dot(xyz, p) + w = 0.
  auto plane = [&](glm::dvec4 q, glm::vec3& normal, float& distance) {
    const double length = glm::length(glm::dvec3(q));
    normal = glm::vec3(glm::dvec3(q) / length);
    distance = float(-(glm::dot(glm::dvec3(q), e) + q.w) / length);
  };
  plane(nearPlane, c.nearNormal, c.nearDistance);
  plane(farPlane, c.farNormal, c.farDistance);
  return c;
}

/// The rolling refresh's phase of pixel (x, y) for alpha phases: a fixed hash, so each
/// pixel is fully traversed once every alpha predicted frames and the pixels of one
/// phase are scattered over the image rather than in bands. The hash is taken to
/// [0, alpha) by its high bits (h alpha / 2^32), the best mixed, with no division: a
/// remainder cost every pixel an integer division in its chain.
PBVR_HOSTDEV inline int refreshPhaseOf(int x, int y, int alpha)
{
  uint32_t h = uint32_t(x) * 0x9E3779B1u ^ uint32_t(y) * 0x85EBCA77u;
  h ^= h >> 15;
  h *= 0x2C1B3C6Du;
  h ^= h >> 12;
  return int((uint64_t(h) * uint32_t(alpha)) >> 32);
}

/// The side, in pixels, of the tiles of FrameParams::brickBack: a quarter of the writes
/// and memory of a back per pixel, for the same instructions a frame within 1 % (each
/// tile's back is the latest of its pixels'; performance.md, the twenty-fourth pass).
constexpr uint32_t kBackTile = 2;

/// How many tiles of brickBack cover `pixels` pixels along one axis.
PBVR_HOSTDEV inline int backTilesAcross(int pixels)
{
  return (pixels + int(kBackTile) - 1) / int(kBackTile);
}

struct FrameParams
{
  int width = 0, height = 0;
  Camera camera;
  double isovalue = 0.0;
  TraversalSettings settings;
  ShadingParams shading;
  bool fullFrame = true;               ///< every ray by full traversal this frame
  /// FrameRequest::previewSampleDistance in a SparsePreview, else 1: the CPU backend then
  /// renders the first pixel of each square of this side and fills the square with it.
  int pixelStride = 1;
  int refreshPhase = -1;               ///< rolling refresh: pixels of this phase are fully traversed
  int motionRadius = -1;               ///< bound on any surface point's move since the last frame, pixels; -1 unknown
  /// Pixels outside [boxLo, boxHi] (inclusive) cannot see the volume's box: they are
  /// missed without generating a ray (see screenBoxOf). Default: the whole screen.
  glm::ivec2 boxLo{ 0 }, boxHi{ 1 << 30 };
  const float* opaqueDepth = nullptr;  ///< window depth of opaque geometry per pixel, or null
  /// Optional (the CPU backend makes it, quietTilesOf): a byte per kQuietTile² tile of
  /// the screen, row by row, 1 only where no pixel within motionRadius of any of the
  /// tile's pixels was predicted to hit. keepsMiss then needs no star test there.
  const uint8_t* quietTiles = nullptr;
  /// Optional (the CPU backend makes it, brickFrontsOf): per pixel, a t before which its
  /// ray meets no block of kFrontBlock^3 cells that may hold the isovalue. The ray's span
  /// starts there, so the empty space in front of the surface costs no walk a move.
  const float* brickFront = nullptr;
  /// Optional, with brickFront (brickFrontsOf): per tile of kBackTile² pixels, a t after
  /// which none of their rays meets a brick that holds such a block. The rays' spans end
  /// there, so the empty space behind the surface costs no walk a move either.
  const float* brickBack = nullptr;
  int brickBackTiles = 0; ///< backTilesAcross(width): brickBack's tiles a row
  bool hasPreviousCamera = false;      ///< the last frame's camera, for Predictor::Reprojection
  bool reproject = false;              ///< this frame's prediction is reprojected (prepareFrame decides)
  Camera previousCamera;               ///< (see lastFrameParams)
};

/// Per-pixel outputs. Pixel (x, y) is at index x + width * y, y = 0 the bottom row
/// (OpenGL's convention). predictionIn is only read, predictionOut only written: the two
/// halves of the double buffer.
struct FrameBuffers
{
  const float* predictionIn = nullptr;
  float* predictionOut = nullptr;
  uint8_t* rgba = nullptr;       ///< 4 bytes per pixel, alpha 0 where the surface is missed
  float* depth = nullptr;        ///< window depth in [0, 1], 1 where missed
  uint8_t* traversal = nullptr;  ///< optional: the TraversalKind each pixel used
};

struct PixelResult
{
  TraversalKind kind = TraversalKind::None;
  bool hit = false;
  TraversalCounters counters;
};

/// The primary ray of pixel (x, y) and its visible span: from the near plane (or the
/// eye, t >= 0) to the far plane or the opaque depth at the pixel, clipped to the box.
struct PixelRay
{
  Ray ray;
  Interval span;
};

/// Where clip-space point c lands on a width x height screen, in pixel units: pixel x
/// covers [x, x + 1) (the inverse of makePixelRay's pixel centre x + 0.5).
PBVR_HOSTDEV inline glm::vec2 clipToPixel(glm::vec4 c, int width, int height)
{
  return { (c.x / c.w + 1.0f) * 0.5f * float(width), (c.y / c.w + 1.0f) * 0.5f * float(height) };
}

/// The centre of pixel (x, y) in normalised device coordinates.
PBVR_HOSTDEV inline glm::vec2 pixelCentreNdc(const FrameParams& p, int x, int y)
{
  // (2x + 1 - w) / w: exact up to the one division, and 0 at the centre of an odd width.
  return { float(2 * x + 1 - p.width) / float(p.width), float(2 * y + 1 - p.height) / float(p.height) };
}

/// The primary ray of pixel (x, y), with the part of it between the near plane (or the
/// eye, t >= 0) and the far plane as its span: makePixelRay before the box and the opaque
/// depth clip it, and all that reprojectHit needs of the last frame's rays.
PBVR_HOSTDEV inline PixelRay viewRay(const FrameParams& p, int x, int y)
{
  const glm::vec2 n = pixelCentreNdc(p, x, y);
  const Camera& c = p.camera;
  const glm::vec3 q = c.rayBase + n.x * c.rayU + n.y * c.rayV;
  PixelRay r;
  // Rays start at the eye (or the camera plane for parallel projection), not at the
  // near plane, so a pixel's t does not jump when the clipping range is reset.
  r.ray.dir = c.parallel ? c.rayDir : glm::normalize(q);
  r.ray.origin = c.parallel ? q : c.eye;
  r.span = { maxf(c.nearDistance / glm::dot(c.nearNormal, r.ray.dir), 0.0f),
    c.farDistance / glm::dot(c.farNormal, r.ray.dir) };
  return r;
}

PBVR_FORCEINLINE PBVR_HOSTDEV PixelRay makePixelRay(const FrameParams& p, glm::ivec3 dims, int x, int y)
{
  PixelRay r = viewRay(p, x, y);
  float tFar = r.span.t1;
  if (p.opaqueDepth)
  {
    const float z = p.opaqueDepth[int64_t(y) * p.width + x];
    if (z < 1.0f)
    {
      const glm::vec2 n = pixelCentreNdc(p, x, y);
      tFar = minf(glm::dot(unproject(p.camera.clipToIndex, n.x, n.y, 2.0f * z - 1.0f) - r.ray.origin, r.ray.dir), tFar);
    }
  }
  r.span = intersectBox(r.ray, glm::vec3(0.0f), glm::vec3(dims - 1), r.span.t0, tFar);
  return r;
}

/// Predictor::Reprojection (Klein et al. 2005) marks a pixel that no hit of the last frame
/// landed on with these bits: a NaN, so never a t, and above the bits of every t >= 0.
constexpr uint32_t kReprojectionUnwritten = 0xFFFFFFFFu;

/// The frame `now` as the last frame saw it: its camera, and no opaque depth (which
/// belongs to this frame). What reprojectHit reads the last frame's rays from.
inline FrameParams lastFrameParams(const FrameParams& now)
{
  FrameParams then = now;
  then.camera = now.previousCamera;
  then.opaqueDepth = nullptr;
  return then;
}

/// The t at which the rays of camera `c` reach point p: its distance from the eye, or for
/// parallel rays, which start on the camera plane, its depth from that plane along them.
PBVR_HOSTDEV inline float depthAlongRays(const Camera& c, glm::vec3 p)
{
  return c.parallel ? glm::dot(p - c.eye, c.depthAxis) : glm::length(p - c.eye);
}

/// Predictor::Reprojection for pixel (x, y) of the last frame, whose value was `t`: the
/// index of the pixel of this frame that its hit point lands on, and the point's t along
/// that pixel's ray as float bits. A t >= 0 orders as its bits do, so the nearest of the
/// points landing on a pixel is an atomic minimum of the bits, in any order of threads.
/// False for a miss, and for a point that lands off the screen or behind the eye.
PBVR_HOSTDEV inline bool reprojectHit(const FrameParams& now, const FrameParams& then,
  int x, int y, float t, size_t& slot, uint32_t& bits)
{
  if (!(t >= 0.0f))
    return false;
  const glm::vec3 p = viewRay(then, x, y).ray.at(t);
  const glm::vec4 c = now.camera.indexToClip * glm::vec4(p, 1.0f);
  if (!(c.w > 0.0f))
    return false;
  const glm::vec2 q = clipToPixel(c, now.width, now.height);
  if (!(q.x >= 0.0f && q.x < float(now.width) && q.y >= 0.0f && q.y < float(now.height)))
    return false;
  const float tn = depthAlongRays(now.camera, p);
  if (!(tn >= 0.0f))
    return false;
  slot = size_t(int(q.y)) * size_t(now.width) + size_t(int(q.x));
#if defined(__CUDA_ARCH__)
  bits = __float_as_uint(tn);
#else
  std::memcpy(&bits, &tn, sizeof bits);
#endif
  return true;
}

/// Direction k (0..7) of the neighbourhood star: row, column and diagonals.
PBVR_HOSTDEV inline glm::ivec2 starDirection(int k)
{
  const int x = k < 2 ? 1 - 2 * k : (k < 4 ? 0 : (k < 6 ? 1 : -1));
  const int y = k < 2 ? 0 : (k < 4 ? 5 - 2 * k : (k % 2 ? -1 : 1));
  return { x, y };
}

/// The index steps of starDirection(0..7) on a screen `width` pixels wide: away from the
/// screen's edges a neighbour is a fixed step from the pixel, with no bounds test.
PBVR_HOSTDEV inline void starSteps(int64_t width, int64_t step[8])
{
  const int64_t w = width;
  const int64_t s[8] = { 1, -1, w, -w, 1 + w, 1 - w, -1 + w, -1 - w };
  for (int k = 0; k < 8; ++k)
    step[k] = s[k];
}

/// Whether `test(i)` holds for the index i of a pixel at most `radius` pixels from (x, y)
/// along its row, column or diagonals. A star, not a disc: 8 reads per pixel of radius,
/// against a traversal's hundreds; what slips between its arms is verified by the
/// refresh.
template <class Test>
PBVR_HOSTDEV inline bool anyInStar(int width, int height, int x, int y, int radius, Test&& test)
{
  if (x >= radius && y >= radius && x < width - radius && y < height - radius)
  {
    // Away from the screen's edges (almost every pixel) each arm is a fixed index step
    // and needs no bounds test, and one radius's eight reads are taken together: a pixel
    // kept as a miss makes all 8 r reads, none of them succeeding.
    const int64_t i = int64_t(y) * width + x;
    int64_t step[8];
    starSteps(width, step);
    for (int d = 1; d <= radius; ++d)
    {
      bool any = false;
      for (int k = 0; k < 8; ++k)
        any |= bool(test(i + d * step[k]));
      if (any)
        return true;
    }
    return false;
  }
  for (int d = 1; d <= radius; ++d)
    for (int k = 0; k < 8; ++k)
    {
      const glm::ivec2 q = glm::ivec2(x, y) + d * starDirection(k);
      if (q.x >= 0 && q.x < width && q.y >= 0 && q.y < height && test(int64_t(q.y) * width + q.x))
        return true;
    }
  return false;
}

/// The outputs of `count` missed pixels from index i on, in one row: traversal `kind`, the
/// prediction `state` (kMissBox or kHitBoxMissSurface), transparent, far. One loop per
/// buffer, so a run of such pixels is written as a fill. The pointers are read once: a
/// byte stored through `out`'s own pointers may alias `out`, so read in the loops, each
/// was read again (and tested) after every byte, and a pixel's four bytes of colour were
/// four stores instead of one.
PBVR_HOSTDEV inline void writeMisses(const FrameBuffers& out, int64_t i, int count, TraversalKind kind, float state)
{
  uint8_t* const traversal = out.traversal;
  float* const prediction = out.predictionOut;
  uint8_t* const rgba = out.rgba;
  float* const depth = out.depth;
  for (int k = 0; traversal && k < count; ++k)
    traversal[i + k] = uint8_t(kind);
  for (int k = 0; prediction && k < count; ++k)
    prediction[i + k] = state;
  for (int k = 0; rgba && k < 4 * count; ++k)
    rgba[4 * i + k] = 0;
  for (int k = 0; depth && k < count; ++k)
    depth[i + k] = 1.0f;
}

/// Pixels that cannot see the box (most of a screen where the volume is small): no
/// traversal, a predicted box miss.
PBVR_HOSTDEV inline void writeOutsideBox(const FrameBuffers& out, int64_t i, int count)
{
  writeMisses(out, i, count, TraversalKind::None, kMissBox);
}

/// The side, in pixels, of the tiles of FrameParams::quietTiles.
constexpr int kQuietTile = 8;

/// How many quiet tiles cover `pixels` pixels along one axis.
PBVR_HOSTDEV inline int quietTilesAcross(int pixels)
{
  return (pixels + kQuietTile - 1) / kQuietTile;
}

/// Kept misses (TraversalSettings::keepMisses): no pixel within the frame's screen motion
/// was predicted to hit, and no opaque geometry lies there. In a quiet tile (a square
/// around the pixel that holds its star has no hit) the star is not read: the answer is
/// the same, for a byte instead of 8 reads per pixel of radius.
PBVR_FORCEINLINE PBVR_HOSTDEV bool keepsMiss(const FrameParams& p, const float* predictionIn, int x, int y, int64_t i)
{
  const int r = p.motionRadius;
  const float* t = predictionIn;
  if (!(p.settings.keepMisses && r > 0))
    return false;
  if (p.quietTiles && !p.opaqueDepth &&
    p.quietTiles[(y / kQuietTile) * quietTilesAcross(p.width) + x / kQuietTile])
    return true;
  return !anyInStar(p.width, p.height, x, y, r, [&](int64_t j) { return t[j] >= 0.0f; }) &&
    !(p.opaqueDepth &&
      (p.opaqueDepth[i] < 1.0f ||
        anyInStar(p.width, p.height, x, y, r, [&](int64_t j) { return p.opaqueDepth[j] < 1.0f; })));
}

/// The search of a pixel predicted to hit at t = `predicted`: local traversal, then, where
/// that loses the predicted surface and TraversalSettings::retraverseLostHits is set, full
/// traversal, and `kind` becomes Full. Within one step of the prediction the walk, which
/// samples at the prediction, brackets the same surface if it is still there and at least
/// a step thick; a miss or a farther hit means it is not. A thin part found by a refresh is
/// so found again in every frame, instead of waiting up to alpha frames for the next.
template <class V>
PBVR_HOSTDEV TraversalResult predictedHitSearch(const V& vol, const BrickGrid& grid, const PixelRay& pr,
  float predicted, typename V::Real iso, const TraversalSettings& s, TraversalCounters& n, TraversalKind& kind,
  Interval cells = {})
{
  const TraversalResult hit = localTraversal(
    vol, grid, pr.ray, pr.span, predicted, iso, s.refinementIterations, n, s.certifyLocal, cells, s.intersectionMode);
  if (!s.retraverseLostHits || (hit.hit && hit.t <= predicted + s.largestStep()))
    return hit;
  kind = TraversalKind::Full;
  return fullTraversal(vol, pr.ray, pr.span, iso, s.intersectionMode, n, &grid);
}

/// How much nearer than a pixel's own prediction a neighbour's last hit must be for
/// searchNeighbourDepths: a voxel, so that the depth steps between neighbours on a
/// surface seen obliquely (a fraction of a voxel per pixel) do not count.
constexpr float kNeighbourNearerVoxels = 1.0f;

/// The neighbour of pixel (x, y) opposite star direction k (starDirection(oppositeStar(k))
/// is -starDirection(k)).
PBVR_HOSTDEV inline int oppositeStar(int k)
{
  return k < 4 ? k ^ 1 : 11 - k;
}

/// neighbourCells' choice among the 8 neighbours' t, `tn` in starDirection's order: the
/// least hit (t >= 0) nearer than `nearer` that the line through it and the opposite
/// neighbour does not explain (that neighbour is no hit, or tq + to < `edge`); kFar where
/// none is.
PBVR_HOSTDEV inline float nearestNearerNeighbour(const float tn[8], float nearer, float edge)
{
  float nearest = kFar;
  for (int k = 0; k < 8; ++k)
  {
    const float tq = tn[k];
    if (!(tq >= 0.0f && tq < nearer && tq < nearest))
      continue;
    const float to = tn[oppositeStar(k)];
    if (!(to >= 0.0f && tq + to >= edge))
      nearest = tq;
  }
  return nearest;
}

#if PBVR_SAMPLE_LANES
/// nearestNearerNeighbour of the pixel at index i of a screen `width` pixels wide, off
/// the screen's edges, in vector registers (the x86-64-v3 copy): its three rows in three
/// loads, starDirection's order by permutes, the tests on all 8 at once and the least by
/// a reduction, instead of eight loads and a loop of branches. The same value: the tests
/// are the loop's, and the least of the values does not depend on their order. Kept out
/// of line: inlined, it made the pixel loop's code for every other pixel longer (the
/// isovalue preview, which never calls it, 0.9 % more instructions).
PBVR_NOINLINE float nearestNearerNeighbourLanes(const float* t, int64_t i, int64_t width, float nearer, float edge)
{
  // Each row read from where its 4 values lie on the screen for every pixel off its edges.
  const __m128 above = _mm_loadu_ps(t + i - width - 1); // -w-1, -w, -w+1, -w+2
  const __m128 row = _mm_loadu_ps(t + i - 1);           // -1, 0, +1, +2
  const __m128 below = _mm_loadu_ps(t + i + width - 2); // w-2, w-1, w, w+1
  // starDirection's order: +1, -1, +w, -w, 1+w, 1-w, -1+w, -1-w.
  const __m256 aboveRow = _mm256_set_m128(row, above), belowTwice = _mm256_set_m128(below, below);
  const __m256 tn = _mm256_blend_ps(_mm256_permutevar8x32_ps(aboveRow, _mm256_setr_epi32(6, 4, 0, 1, 0, 2, 0, 0)),
    _mm256_permutevar8x32_ps(belowTwice, _mm256_setr_epi32(0, 0, 2, 0, 3, 0, 1, 0)), 0x54); // +w, 1+w, -1+w from below
  const __m256 to = _mm256_permutevar8x32_ps(tn, _mm256_setr_epi32(1, 0, 3, 2, 7, 6, 5, 4)); // oppositeStar
  const __m256 zero = _mm256_setzero_ps();
  const __m256 nearerHit =
    _mm256_and_ps(_mm256_cmp_ps(tn, zero, _CMP_GE_OQ), _mm256_cmp_ps(tn, _mm256_set1_ps(nearer), _CMP_LT_OQ));
  const __m256 onLine = _mm256_and_ps(
    _mm256_cmp_ps(to, zero, _CMP_GE_OQ), _mm256_cmp_ps(_mm256_add_ps(tn, to), _mm256_set1_ps(edge), _CMP_GE_OQ));
  const __m256 v = _mm256_blendv_ps(_mm256_set1_ps(kFar), tn, _mm256_andnot_ps(onLine, nearerHit));
  return leastOfLanes(_mm_min_ps(_mm256_castps256_ps128(v), _mm256_extractf128_ps(v, 1)));
}
#endif

/// TraversalSettings::searchNeighbourDepths for pixel (x, y), predicted to hit at `own`
/// (kFar for a searched miss): the part of its ray within a step of the nearest t that one
/// of its eight neighbours was predicted to hit in front of it, more than
/// kNeighbourNearerVoxels nearer; empty where none was. On a surface seen obliquely one
/// neighbour is nearer and the opposite one farther by about as much: the line through
/// their depths passes the pixel's own, and nothing lies in front of it. Only a neighbour
/// in front of that line (or with no opposite hit) counts: it saw something the pixel's
/// walk may step over. Eight reads of the prediction, which the neighbouring pixels have
/// just read too (the diagonals found a quarter more of headsq's thin bone than the row
/// and column alone).
PBVR_HOSTDEV inline Interval neighbourCells(const FrameParams& p, const float* t, int x, int y, float own)
{
  const float nearer = own - kNeighbourNearerVoxels, edge = 2.0f * own - kNeighbourNearerVoxels;
  const int64_t i = int64_t(y) * p.width + x;
  float nearest;
  if (x > 0 && y > 0 && x < p.width - 1 && y < p.height - 1)
  {
#if PBVR_SAMPLE_LANES
    nearest = nearestNearerNeighbourLanes(t, i, p.width, nearer, edge);
#else
    float tn[8];
    int64_t step[8];
    starSteps(p.width, step);
    for (int k = 0; k < 8; ++k)
      tn[k] = t[i + step[k]];
    nearest = nearestNearerNeighbour(tn, nearer, edge);
#endif
  }
  else
  {
    // A neighbour off the screen has no information.
    float tn[8];
    for (int k = 0; k < 8; ++k)
    {
      const glm::ivec2 q = glm::ivec2(x, y) + starDirection(k);
      tn[k] = q.x >= 0 && q.x < p.width && q.y >= 0 && q.y < p.height ? t[int64_t(q.y) * p.width + q.x] : kNoInfo;
    }
    nearest = nearestNearerNeighbour(tn, nearer, edge);
  }
  if (!(nearest < kFar))
    return {};
  const float step = p.settings.largestStep();
  return { nearest - step, nearest + step };
}

/// Algorithm 1 for pixel (x, y). Inlined into its caller's loop: returned from a call, the
/// result went through memory in pieces and was read back whole, which the CPU cannot
/// forward from its stores (a stall every pixel).
template <class V>
PBVR_FORCEINLINE PBVR_HOSTDEV PixelResult renderPixel(
  const V& vol, const BrickGrid& grid, const FrameParams& p, const FrameBuffers& out, int x, int y)
{
  using Real = typename V::Real;
  const int64_t i = int64_t(y) * p.width + x;
  PixelResult res;
  if (x < p.boxLo.x || y < p.boxLo.y || x > p.boxHi.x || y > p.boxHi.y)
  {
    writeOutsideBox(out, i, 1);
    return res;
  }
  const float predicted = p.fullFrame || !out.predictionIn ? kNoInfo : out.predictionIn[i];
  const TraversalSettings& s = p.settings;
  const bool refreshed = p.refreshPhase >= 0 && refreshPhaseOf(x, y, s.fullRefreshInterval) == p.refreshPhase;
  // A kept miss is decided before its ray is made: the ray (most of such a pixel's cost)
  // could only say that it now misses the box as well, which changes neither the picture
  // nor what may be kept (a ray that misses the box misses the surface).
  if (predictionState(predicted) == PredictionState::HitBoxMissSurface && !refreshed && !s.sparseOnly &&
    keepsMiss(p, out.predictionIn, x, y, i))
  {
    writeMisses(out, i, 1, TraversalKind::KeptMiss, kHitBoxMissSurface);
    res.kind = TraversalKind::KeptMiss;
    return res;
  }
  PixelRay pr = makePixelRay(p, vol.dims, x, y);
  // A front at or past the span's end, or a back at or before its start: no block that
  // may hold the isovalue lies on the ray's visible part (brickFrontsOf; its margins put
  // a front before every such block and a back after), so the ray misses, and no search
  // is made to find that out (the pixel keeps the traversal it was given, in the
  // statistics). Started at its end, a walk would still have sampled its one point.
  bool frontMisses = false;
  if (p.brickFront && !pr.span.empty())
  {
    frontMisses = p.brickFront[i] >= pr.span.t1;
    pr.span.t0 = minf(maxf(pr.span.t0, p.brickFront[i]), pr.span.t1);
    if (p.brickBack)
    {
      const float back = p.brickBack[int64_t(uint32_t(y) / kBackTile) * p.brickBackTiles + uint32_t(x) / kBackTile];
      frontMisses |= back <= pr.span.t0;
      pr.span.t1 = maxf(minf(pr.span.t1, back), pr.span.t0);
    }
  }
  res.kind = chooseTraversal(predictionState(predicted), !pr.span.empty(), p.fullFrame);
  if (res.kind != TraversalKind::None && res.kind != TraversalKind::Full)
  {
    const int r = p.motionRadius;
    const float* t = out.predictionIn;
    const float nearer = predicted - s.silhouetteVoxels;
    if (refreshed)
      res.kind = TraversalKind::Full;
    else if (res.kind == TraversalKind::Local && s.silhouetteVoxels > 0.0f && r > 0 &&
      anyInStar(p.width, p.height, x, y, r, [&](int64_t j) { return t[j] >= 0.0f && t[j] < nearer; }))
      res.kind = TraversalKind::Full;
  }
  if (s.sparseOnly && res.kind != TraversalKind::None)
    res.kind = TraversalKind::Sparse;

  const Real iso = Real(p.isovalue);
  TraversalResult hit;
  switch (frontMisses ? TraversalKind::None : res.kind)
  {
    case TraversalKind::Full:
      hit = fullTraversal(vol, pr.ray, pr.span, iso, s.intersectionMode, res.counters, &grid);
      break;
    case TraversalKind::Sparse:
    {
      // A searched miss with a neighbour's hit next to it: the search is the certified
      // walk's, with no predicted t of its own (tp at the span's end).
      const Interval cells = s.searchNeighbourDepths && !s.sparseOnly && pr.span.t1 > pr.span.t0
        ? neighbourCells(p, out.predictionIn, x, y, kFar)
        : Interval{};
      hit = cells.empty()
        ? sparseTraversal(vol, grid, pr.ray, pr.span, iso, s.refinementIterations, res.counters)
        : certifiedLocalTraversalWithCells(vol, grid, pr.ray, pr.span, pr.span.t1, iso, s.refinementIterations,
            res.counters, cells, s.intersectionMode);
      break;
    }
    case TraversalKind::Local:
    {
      const Interval cells = s.searchNeighbourDepths && s.certifyLocal
        ? neighbourCells(p, out.predictionIn, x, y, predicted)
        : Interval{};
      hit = predictedHitSearch(vol, grid, pr, predicted, iso, s, res.counters, res.kind, cells);
      break;
    }
    default: break;
  }
  res.hit = hit.hit;
  if (!hit.hit)
  {
    writeMisses(out, i, 1, res.kind, pr.span.empty() ? kMissBox : kHitBoxMissSurface);
    return res;
  }
  if (out.traversal)
    out.traversal[i] = uint8_t(res.kind);
  if (out.predictionOut)
    out.predictionOut[i] = hit.t;

  uint8_t* rgba = out.rgba ? out.rgba + 4 * i : nullptr;

  const glm::vec3 pos = pr.ray.at(hit.t);
  const glm::vec3 view = glm::normalize(p.camera.indexToWorldDir * pr.ray.dir);
  glm::vec<3, Real> g = vol.gradient(pos, s.normalOrder);
  res.counters.samples += uint32_t(V::gradientSamples(s.normalOrder));
  // Scale before rounding to float: a double field's gradient may exceed float's range.
  const Real gmax = glm::max(fabs(g.x), glm::max(fabs(g.y), fabs(g.z)));
  glm::vec3 n = gmax > Real(0) ? p.camera.normalToWorld * glm::vec3(g / gmax) : -view;
  const float nlen = glm::length(n);
  n = nlen > 0.0f ? n / nlen : -view; // a flat field (plateau) faces the eye
  if (rgba)
  {
    const glm::vec3 c = phongShade(p.shading, n, -view);
    for (int k = 0; k < 3; ++k)
      rgba[k] = uint8_t(c[k] * 255.0f + 0.5f);
    rgba[3] = 255;
  }
  if (out.depth)
  {
    const glm::vec4 clip = p.camera.indexToClip * glm::vec4(pos, 1.0f);
    out.depth[i] = clampf(0.5f * (clip.z / clip.w) + 0.5f, 0.0f, 1.0f);
  }
  return res;
}

} // namespace pbvr
