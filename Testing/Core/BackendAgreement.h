// How far two renderings of the same FrameRequest may differ when they come from two
// backends (CPU and CUDA) running the same per-pixel code, and the measurement itself.
#pragma once

#include "pbvr/Renderer.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace pbvr::test
{

/// The vocabulary of DESIGN.md: mismatch % (hit/miss class differs), depth error
/// |t - t_ref| in voxels over the pixels both hit, and the colour.
struct Agreement
{
  int64_t pixels = 0, mismatched = 0, bothHit = 0;
  int64_t colourOff = 0;     ///< both-hit pixels with a channel more than 2 levels apart
  int64_t traversalDiffer = 0; ///< pixels that took another traversal kind (prediction state)
  double depthRmse = 0.0, depthP99 = 0.0, depthMax = 0.0;
  double windowDepthMax = 0.0; ///< largest |z - z_ref| of window depth over both-hit pixels
  int colourMax = 0;           ///< largest channel difference over both-hit pixels

  double mismatchPercent() const { return pixels ? 100.0 * double(mismatched) / double(pixels) : 0.0; }
  double colourOffPercent() const { return bothHit ? 100.0 * double(colourOff) / double(bothHit) : 0.0; }
  double traversalPercent() const { return pixels ? 100.0 * double(traversalDiffer) / double(pixels) : 0.0; }
};

/// Compares the last frames of two views (the prediction half each just wrote holds the
/// hit t). Images must have the same size.
inline Agreement compareViews(const View& ref, const View& test)
{
  Agreement a;
  const size_t n = ref.depth.size();
  if (test.depth.size() != n || ref.prediction.width() * size_t(ref.prediction.height()) != n)
    return a;
  const float* tr = ref.prediction.read();
  const float* tt = test.prediction.read();
  std::vector<double> err;
  double sq = 0.0;
  a.pixels = int64_t(n);
  const bool kinds = ref.traversal.size() == n && test.traversal.size() == n;
  for (size_t i = 0; i < n; ++i)
  {
    a.traversalDiffer += kinds && ref.traversal[i] != test.traversal[i];
    const bool hr = ref.rgba[4 * i + 3] != 0, ht = test.rgba[4 * i + 3] != 0;
    if (hr != ht)
    {
      ++a.mismatched;
      continue;
    }
    if (!hr)
      continue;
    ++a.bothHit;
    const double e = std::fabs(double(tr[i]) - double(tt[i]));
    err.push_back(e);
    sq += e * e;
    a.windowDepthMax = std::max(a.windowDepthMax, std::fabs(double(ref.depth[i]) - double(test.depth[i])));
    int c = 0;
    for (int k = 0; k < 3; ++k)
      c = std::max(c, std::abs(int(ref.rgba[4 * i + k]) - int(test.rgba[4 * i + k])));
    a.colourMax = std::max(a.colourMax, c);
    a.colourOff += c > 2;
  }
  if (!err.empty())
  {
    a.depthRmse = std::sqrt(sq / double(err.size()));
    const size_t k = std::min(err.size() - 1, size_t(0.99 * double(err.size())));
    std::nth_element(err.begin(), err.begin() + k, err.end());
    a.depthP99 = err[k];
    a.depthMax = *std::max_element(err.begin(), err.end());
  }
  return a;
}

/// The limits CPU and CUDA frames must meet. The two backends run the same code, but
/// nvcc contracts a*b+c into fused multiply-adds (one rounding instead of two) in every
/// matrix-vector product, trilinear weight and step, and the device's powf differs from
/// glibc's by an ulp or two. Rays then differ by ~1e-7 relative: hit depths agree to
/// ~1e-4 voxels, and only rays that graze the surface within that (silhouettes, a
/// bracket end exactly on the isovalue) can flip class. Predicted frames inherit the
/// previous frame's t, so a flipped pixel may take a different traversal next frame:
/// the limits for orbits with prediction are looser than for a single full frame.
/// A proxy measured on the CPU (the same build with and without -mfma
/// -ffp-contract=fast, 20-30 frame orbits of 1 degree with prediction): mismatch at most
/// 0.0015 %, depth error p99 5e-5 voxels, no colour difference above 2 levels on the
/// sphere, the torus and headsq. The limits leave 20x or more of margin over that for what
/// the proxy does not model (nvcc's own contraction choices, device powf), and still
/// fail on any real fault: a stale prediction half changes the traversal kinds of every
/// predicted pixel, stale bricks or a stale volume move whole surfaces.
struct AgreementLimits
{
  double mismatchPercent;
  double depthP99;          ///< voxels
  double colourOffPercent;  ///< of both-hit pixels
  double traversalPercent;  ///< pixels whose traversal kind differs
};
constexpr AgreementLimits kFullFrameLimits{ 0.05, 0.005, 0.5, 0.05 };
constexpr AgreementLimits kOrbitLimits{ 0.2, 0.01, 1.0, 0.5 };

inline std::string toString(const Agreement& a)
{
  char b[256];
  std::snprintf(b, sizeof b,
    "mismatch %.4f %%, depth error rmse %.2e p99 %.2e max %.3g voxels, colour off %.3f %% (max %d), "
    "traversal differs %.4f %%, window depth max %.2e",
    a.mismatchPercent(), a.depthRmse, a.depthP99, a.depthMax, a.colourOffPercent(), a.colourMax,
    a.traversalPercent(), a.windowDepthMax);
  return b;
}

inline bool within(const Agreement& a, const AgreementLimits& l)
{
  return a.pixels > 0 && a.mismatchPercent() <= l.mismatchPercent && a.depthP99 <= l.depthP99 &&
    a.colourOffPercent() <= l.colourOffPercent && a.traversalPercent() <= l.traversalPercent;
}

} // namespace pbvr::test
