// Central-difference gradients (Appendix A.2): the measured convergence order on an
// analytic field is ~2 for O(h^2) and ~4 for O(h^4). The field is sampled on three grids
// of spacing h, h/2, h/4 over the same physical box, and the gradient error is taken at
// the coarse grid's interior voxels, which are voxels of every grid: there the samples
// are voxel values, so only the difference formula errs (no trilinear error). The order
// is the least-squares slope of log(error) against log(h).
#include "TestFields.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

namespace pbvr::test
{
namespace
{

// A smooth field with different frequencies per axis and mixed terms, and its gradient.
struct Waves
{
  static constexpr double kx = 2.0, ky = 1.5, kz = 1.75;
  double operator()(glm::dvec3 p) const
  {
    return std::sin(kx * p.x + 0.3) * std::cos(ky * p.y - 0.2) + std::sin(kz * p.z + 0.5 * p.x);
  }
  glm::dvec3 gradient(glm::dvec3 p) const
  {
    const double c = std::cos(kz * p.z + 0.5 * p.x);
    return { kx * std::cos(kx * p.x + 0.3) * std::cos(ky * p.y - 0.2) + 0.5 * c,
      -ky * std::sin(kx * p.x + 0.3) * std::sin(ky * p.y - 0.2), kz * c };
  }
};

struct Convergence
{
  double h[3], maxErr[3], rmsErr[3];
};

/// Least-squares slope of log(e) against log(h).
double fittedOrder(const double h[3], const double e[3])
{
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int i = 0; i < 3; ++i)
  {
    const double x = std::log(h[i]), y = std::log(e[i]);
    sx += x;
    sy += y;
    sxx += x * x;
    sxy += x * y;
  }
  return (3 * sxy - sx * sy) / (3 * sxx - sx * sx);
}

/// Gradient error of `order` on the box [0, L]^3 (L = cells * h per axis, physical),
/// with spacing `spacing0` / 2^level on the three levels. Data are double so that
/// rounding (~1e-16 / h) stays far below the O(h^4) error; the spacings are powers of 2,
/// exact in the float VolumeDesc::spacing.
Convergence measure(int order, glm::ivec3 coarseCells, glm::dvec3 spacing0)
{
  const Waves f;
  Convergence c{};
  for (int level = 0; level < 3; ++level)
  {
    const int scale = 1 << level;
    const glm::ivec3 dims = coarseCells * scale + 1;
    const glm::dvec3 h = spacing0 / double(scale);
    const std::vector<double> values = sampleGrid<double>(dims, [&](glm::dvec3 i) { return f(i * h); });
    const VolumeView<double> view(describe(values, dims, glm::vec3(h)));
    double maxErr = 0.0, sumSq = 0.0;
    int n = 0;
    // Coarse voxels at least 2 coarse cells from every face: the O(h^4) stencil reaches
    // 2 voxels, so clamp addressing never enters.
    for (int k = 2; k <= coarseCells.z - 2; ++k)
      for (int j = 2; j <= coarseCells.y - 2; ++j)
        for (int i = 2; i <= coarseCells.x - 2; ++i)
        {
          const glm::ivec3 voxel = glm::ivec3(i, j, k) * scale;
          const glm::dvec3 g(view.gradient(glm::vec3(voxel), order));
          const double e = glm::length(g - f.gradient(glm::dvec3(voxel) * h));
          maxErr = std::fmax(maxErr, e);
          sumSq += e * e;
          ++n;
        }
    c.h[level] = h.x;
    c.maxErr[level] = maxErr;
    c.rmsErr[level] = std::sqrt(sumSq / n);
  }
  return c;
}

void report(const char* name, int order, const Convergence& c, double maxOrder, double rmsOrder)
{
  std::printf("[ figures  ] %s, O(h^%d):\n", name, order);
  for (int i = 0; i < 3; ++i)
    std::printf("[ figures  ]   h %.5f: max |grad error| %.4e, RMS %.4e\n", c.h[i], c.maxErr[i], c.rmsErr[i]);
  std::printf("[ figures  ]   fitted order: max %.3f, RMS %.3f\n", maxOrder, rmsOrder);
  const std::string key = std::string(name) + "_order" + std::to_string(order);
  ::testing::Test::RecordProperty(key + "_fitted_max", std::to_string(maxOrder));
  ::testing::Test::RecordProperty(key + "_fitted_rms", std::to_string(rmsOrder));
}

// The fitted orders of the max and RMS errors lie in [1.8, 2.2] for O(h^2) and [3.6, 4.4]
// for O(h^4).
void expectOrder(const char* what, int order, const Convergence& c)
{
  const double pMax = fittedOrder(c.h, c.maxErr), pRms = fittedOrder(c.h, c.rmsErr);
  report(what, order, c, pMax, pRms);
  const double lo = order == 2 ? 1.8 : 3.6, hi = order == 2 ? 2.2 : 4.4;
  EXPECT_GE(pMax, lo) << what << " order " << order;
  EXPECT_LE(pMax, hi) << what << " order " << order;
  EXPECT_GE(pRms, lo) << what << " order " << order;
  EXPECT_LE(pRms, hi) << what << " order " << order;
}

} // namespace

// Isotropic spacing h = 0.25, 0.125, 0.0625 over [0, 4]^3 (k h <= 0.5 for k = 2). The
// ranges [1.8, 2.2] and [3.6, 4.4]: for sin(kx) the errors are 1 - sin(kh)/(kh) and
// 1 - (8 sin(kh) - sin(2kh)) / (6kh), which give slopes 1.99 and 3.98 on these grids.
TEST(Normals, ConvergenceOrderIsotropic)
{
  for (int order : { 2, 4 })
  {
    expectOrder("isotropic", order, measure(order, glm::ivec3(16), glm::dvec3(0.25)));
  }
}

// Anisotropic spacing (h, 2h, h/2 per axis, halved together): the gradient must be in
// physical units, the index difference divided by each axis's own spacing. A wrong axis
// scale would leave an error that does not shrink with h (order ~0).
TEST(Normals, ConvergenceOrderAnisotropic)
{
  for (int order : { 2, 4 })
  {
    // Physical box [0, 4] x [0, 4] x [0, 4]: 16, 8 and 32 coarse cells.
    expectOrder("anisotropic", order, measure(order, glm::ivec3(16, 8, 32), glm::dvec3(0.25, 0.5, 0.125)));
  }
}

} // namespace pbvr::test
