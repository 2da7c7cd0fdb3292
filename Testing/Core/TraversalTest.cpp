// Full, sparse and local traversal (paper 4.2-4.4, Appendix A.1) against independent
// answers: closed forms (ramp, sphere), dense sampling of the analytic field (torus), and
// dense sampling + bisection in double of the trilinear interpolant written here from
// the voxels, not through VolumeView. Depth errors are |t - t_ref| in voxels.
#include "TestFields.h"

#include "pbvr/Traversal.h"
#include "pbvr/VolumeBricks.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>

namespace pbvr::test
{
namespace
{

/// A float volume sampled from a field, with its bricks. Not copyable: the description
/// and the view point into `values`.
struct TestVolume
{
  glm::ivec3 dims;
  std::vector<float> values;
  VolumeDesc desc;
  VolumeView<float> view;
  VolumeBricks bricks;
  BrickGrid grid;

  template <class F>
  TestVolume(glm::ivec3 d, F&& f, float kappaMin = 0.1f, float kappaMax = 0.3f, int brickSize = 8)
    : dims(d)
    , values(sampleGrid<float>(d, f))
  {
    finish(kappaMin, kappaMax, brickSize);
  }
  TestVolume(glm::ivec3 d, std::vector<float> v, float kappaMin = 0.1f, float kappaMax = 0.3f, int brickSize = 8)
    : dims(d)
    , values(std::move(v))
  {
    finish(kappaMin, kappaMax, brickSize);
  }
  TestVolume(const TestVolume&) = delete;
  TestVolume& operator=(const TestVolume&) = delete;

  void finish(float kappaMin, float kappaMax, int brickSize)
  {
    desc = describe(values, dims);
    view = VolumeView<float>(desc);
    EXPECT_EQ(bricks.build(desc, brickSize), Status::Ok);
    bricks.assignSteps(kappaMin, kappaMax);
    grid = bricks.grid();
  }

  Interval span(const Ray& r) const { return intersectBox(r, glm::vec3(0.0f), glm::vec3(dims - 1), 0.0f, kFar); }

  /// The trilinear interpolant of the voxels in double (independent of VolumeView::sample).
  double interpolant(glm::dvec3 p) const { return referenceTrilinear(values, dims, p); }
};

/// First root in [t0, t1] of g(t), by dense sampling (step h) and 60 bisections in
/// double; NaN when g keeps one strict sign at every sample. A crossing pair closer
/// than h can be missed, so callers use it only away from tangency.
template <class G>
double firstRootDense(G&& g, double t0, double t1, double h = 1.0 / 64.0)
{
  double ta = t0, fa = g(t0);
  if (fa == 0.0)
    return t0;
  for (double tb = std::fmin(t0 + h, t1);; tb = std::fmin(tb + h, t1))
  {
    const double fb = g(tb);
    if ((fa < 0.0) != (fb < 0.0) || fb == 0.0)
    {
      double a = ta, b = tb, ga = fa;
      for (int i = 0; i < 60; ++i)
      {
        const double m = 0.5 * (a + b), gm = g(m);
        if ((ga < 0.0) != (gm < 0.0) || gm == 0.0)
          b = m;
        else
        {
          a = m;
          ga = gm;
        }
      }
      return 0.5 * (a + b);
    }
    if (tb >= t1)
      return std::numeric_limits<double>::quiet_NaN();
    ta = tb;
    fa = fb;
  }
}

glm::dvec3 at(const Ray& r, double t)
{
  return glm::dvec3(r.origin) + t * glm::dvec3(r.dir);
}

/// Depth-error statistics over rays both hit: RMSE, max of |t - t_ref|, and the mean of
/// t - t_ref (positive: the hit lies behind the reference).
struct DepthError
{
  double sum = 0.0, sumSq = 0.0, max = 0.0;
  int count = 0;
  void add(double e)
  {
    sum += e;
    sumSq += e * e;
    max = std::fmax(max, std::fabs(e));
    ++count;
  }
  double rmse() const { return count ? std::sqrt(sumSq / count) : 0.0; }
  double mean() const { return count ? sum / count : 0.0; }
  void print(const char* what) const
  {
    std::printf("[ figures  ] %-44s rays %5d  RMSE %.3e  max %.3e  mean %+.2e voxel\n", what, count, rmse(), max,
      mean());
  }
  void record(const std::string& key) const
  {
    ::testing::Test::RecordProperty(key + "_rmse", std::to_string(rmse()));
    ::testing::Test::RecordProperty(key + "_max", std::to_string(max));
  }
};

glm::dvec3 randomUnit(std::mt19937& rng)
{
  std::normal_distribution<double> n;
  for (;;)
  {
    const glm::dvec3 v(n(rng), n(rng), n(rng));
    const double l = glm::length(v);
    if (l > 1e-6)
      return v / l;
  }
}

/// A ray from `dist` before the plane through c normal to its direction, offset from c by
/// b (bMin <= |b| <= bMax, uniform over the annulus): it meets the sphere of radius R > bMax.
Ray rayAtSphere(std::mt19937& rng, glm::dvec3 c, double bMax, double dist, double bMin = 0.0)
{
  const glm::dvec3 d = randomUnit(rng);
  const glm::dvec3 u = glm::normalize(glm::cross(d, std::fabs(d.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0)));
  const glm::dvec3 v = glm::cross(d, u);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double r = std::sqrt(bMin * bMin + U(rng) * (bMax * bMax - bMin * bMin)), phi = 2.0 * M_PI * U(rng);
  Ray ray;
  ray.origin = glm::vec3(c + r * (std::cos(phi) * u + std::sin(phi) * v) - dist * d);
  ray.dir = glm::vec3(d);
  return ray;
}

// The sphere of the accuracy tests: radius 20 in a 64^3 grid, centre off the lattice.
const glm::ivec3 kSphereDims(64);
const glm::dvec3 kSphereCentre(31.5 + 0.173, 31.5 - 0.231, 31.5 + 0.117);
constexpr double kSphereRadius = 20.0;
constexpr int kRays = 2000;
// Impact parameter at most 0.95 R: the ray meets the sphere at cos(theta) >= 0.31, away
// from grazing where any depth error is amplified by 1 / cos(theta).
constexpr double kImpactMax = 0.95;

TraversalResult full(const TestVolume& v, const Ray& r, float iso, IntersectionMode mode)
{
  TraversalCounters n;
  return fullTraversal(v.view, r, v.span(r), iso, mode, n);
}

TraversalResult sparse(const TestVolume& v, const Ray& r, float iso, int iterations)
{
  TraversalCounters n;
  return sparseTraversal(v.view, v.grid, r, v.span(r), iso, iterations, n);
}

TraversalResult local(const TestVolume& v, const Ray& r, float tPredicted, float iso, int iterations)
{
  TraversalCounters n;
  return localTraversal(v.view, v.grid, r, v.span(r), tPredicted, iso, iterations, n);
}

const char* modeName(IntersectionMode m)
{
  return m == IntersectionMode::Exact ? "Exact" : "Linear";
}

/// The two step settings of the sparse and local tests: the paper's kappa range (4.5;
/// dt = 1/kappa from 3.3 to 10 voxels by brick variance) and a constant 0.5 voxel.
struct StepSetting
{
  const char* name;
  float kappaMin, kappaMax;
};
const StepSetting kStepSettings[2] = { { "kappa 0.1..0.3", 0.1f, 0.3f }, { "kappa 2 (dt 0.5)", 2.0f, 2.0f } };

/// Parameter where the ray leaves the sphere |p - c| = R (the back crossing), or -1.
double raySphereExit(const Ray& r, glm::dvec3 c, double R)
{
  const glm::dvec3 o = glm::dvec3(r.origin) - c, d = glm::dvec3(r.dir);
  const double b = glm::dot(o, d), disc = b * b - glm::dot(o, o) + R * R;
  return disc < 0.0 ? -1.0 : -b + std::sqrt(disc);
}

/// The rays of the ramp test: random directions through random points of the box.
Ray rayThroughBox(std::mt19937& rng, glm::dvec3 hi, double dist)
{
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const glm::dvec3 target(U(rng) * hi.x, U(rng) * hi.y, U(rng) * hi.z);
  const glm::dvec3 d = randomUnit(rng);
  Ray ray;
  ray.origin = glm::vec3(target - dist * d);
  ray.dir = glm::vec3(d);
  return ray;
}

/// A field that depends on x only, given per voxel column: values[i] at every (i, j, k).
std::vector<float> columnsOf(glm::ivec3 dims, const std::vector<float>& perX)
{
  return sampleGrid<float>(dims, [&](glm::dvec3 p) { return perX[size_t(p.x)]; });
}

} // namespace

// (a) A linear ramp: its interpolant is the field itself, so both modes must give the
// closed form t = (iso - c - g.o) / (g.d), and hit exactly when that t is in the span.
// The rays meet the plane with the field rising and falling along them (PAPER.md note 4).
TEST(Traversal, RampHitsMatchClosedForm)
{
  const glm::ivec3 dims(40, 36, 44);
  const RampField ramp{ glm::normalize(glm::dvec3(0.6, -0.3, 0.74)), -20.0 };
  const TestVolume vol(dims, ramp);
  for (IntersectionMode mode : { IntersectionMode::Linear, IntersectionMode::Exact })
  {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> U(-1.0, 1.0);
    DepthError err;
    int rising = 0, falling = 0, misses = 0;
    for (int i = 0; i < kRays; ++i)
    {
      const double iso = 8.0 * U(rng);
      const Ray ray = rayThroughBox(rng, glm::dvec3(dims - 1), 80.0);
      const Interval span = vol.span(ray);
      const double gd = glm::dot(ramp.g, glm::dvec3(ray.dir));
      const double tStar = (iso - ramp.c - glm::dot(ramp.g, glm::dvec3(ray.origin))) / gd;
      // A crossing within float resolution of the span's ends may fall either side.
      if (std::fabs(tStar - span.t0) < 1e-3 || std::fabs(tStar - span.t1) < 1e-3)
        continue;
      const bool expectHit = tStar > span.t0 && tStar < span.t1;
      const TraversalResult r = full(vol, ray, float(iso), mode);
      ASSERT_EQ(r.hit, expectHit) << modeName(mode) << " ray " << i << " t* " << tStar;
      if (!expectHit)
      {
        ++misses;
        continue;
      }
      (gd > 0.0 ? rising : falling)++;
      err.add(r.t - tStar);
    }
    err.print((std::string("ramp, full ") + modeName(mode)).c_str());
    err.record(std::string("ramp_") + modeName(mode));
    std::printf("[ figures  ]   rising %d, falling %d, correct misses %d\n", rising, falling, misses);
    EXPECT_GT(rising, 200);
    EXPECT_GT(falling, 200);
    EXPECT_GT(misses, 200);
    // Exact in closed form: what is left is float rounding of positions with t ~ 100.
    EXPECT_LT(err.max, 1e-3);
  }
}

// (a) The sphere |p - c| = 20 as a distance field: depth error of both modes against the
// closed form. The trilinear interpolant of a convex field lies above it, so the
// rendered sphere sits inside the true one: a bias of about h^2/8 * (2/R) = 0.0125
// voxel along the normal, divided by cos(theta) along the ray.
TEST(Traversal, SphereDepthErrorBothModes)
{
  const TestVolume vol(kSphereDims, SphereField{ kSphereCentre });
  for (IntersectionMode mode : { IntersectionMode::Linear, IntersectionMode::Exact })
  {
    std::mt19937 rng(11);
    DepthError err;
    for (int i = 0; i < kRays; ++i)
    {
      const Ray ray = rayAtSphere(rng, kSphereCentre, kImpactMax * kSphereRadius, 60.0);
      const double tStar = raySphere(ray, kSphereCentre, kSphereRadius);
      const TraversalResult r = full(vol, ray, float(kSphereRadius), mode);
      ASSERT_TRUE(r.hit) << modeName(mode) << " ray " << i;
      err.add(r.t - tStar);
    }
    err.print((std::string("sphere R=20, full ") + modeName(mode)).c_str());
    err.record(std::string("sphere_") + modeName(mode));
    EXPECT_LT(err.max, 0.05);
  }
}

// (a) A torus (ring radius 16, tube radius 6) against its analytic first crossing (dense
// sampling of the analytic field + bisection, in double). Bound: linear interpolation
// errs by at most h^2/8 |f''| per axis, so the trilinear value error is at most
// (1/8) sum |f_aa| <= (1/8)(1/6 + 1/10) = 0.033 (the tube curvature 1/r and the ring's
// 1/(R - r) on the inner equator; |grad f| = 1). Along the ray that is divided by
// cos(theta). Exact mode solves the interpolant, so its |e| cos(theta) is that bound (to
// first order); Linear mode adds its in-cell error, of the same order: 2 x 0.033.
// Rays meeting the surface at cos(theta) < 0.3, or passing within 0.25 voxel of it
// before the hit (near-grazes that the interpolant may turn into hits), are left out.
TEST(Traversal, TorusDepthErrorBothModes)
{
  const glm::dvec3 centre(31.5 + 0.173, 31.5 - 0.231, 31.5 + 0.117);
  const double major = 16.0, minor = 6.0;
  const TorusField torus{ centre, major };
  const TestVolume vol(kSphereDims, torus);
  const double interpolantBound = (1.0 / 6.0 + 1.0 / 10.0) / 8.0;
  struct Case
  {
    Ray ray;
    double tStar, cosTheta;
  };
  std::vector<Case> cases;
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> U(0.0, 2.0 * M_PI);
  int leftOut = 0;
  for (int i = 0; i < kRays; ++i)
  {
    // Aimed at a random point of the torus, from 100 voxels away.
    const double a = U(rng), b = U(rng);
    const double rho = major + minor * std::cos(b);
    const glm::dvec3 onSurface = centre + glm::dvec3(rho * std::cos(a), rho * std::sin(a), minor * std::sin(b));
    const glm::dvec3 d = randomUnit(rng);
    Ray ray;
    ray.origin = glm::vec3(onSurface - 100.0 * d);
    ray.dir = glm::vec3(d);
    const Interval span = vol.span(ray);
    const double tStar = firstRootDense([&](double t) { return torus(at(ray, t)) - minor; }, span.t0, span.t1);
    if (std::isnan(tStar)) // a ray tangent at its aim point
    {
      ++leftOut;
      continue;
    }
    // cos(theta) from the analytic normal.
    const glm::dvec3 q = at(ray, tStar) - centre;
    const glm::dvec3 ringPoint = major * glm::normalize(glm::dvec3(q.x, q.y, 0.0));
    const double cosTheta = std::fabs(glm::dot(glm::normalize(q - ringPoint), glm::dvec3(ray.dir)));
    // The field's closest approach to the iso before the hit, up to 1 voxel before it
    // (where it necessarily approaches the iso).
    double nearGraze = 1e9;
    for (double t = span.t0; t < tStar - 1.0; t += 1.0 / 64.0)
      nearGraze = std::fmin(nearGraze, torus(at(ray, t)) - minor);
    if (cosTheta < 0.3 || nearGraze < 0.25)
      ++leftOut;
    else
      cases.push_back({ ray, tStar, cosTheta });
  }
  ASSERT_GT(cases.size(), size_t(kRays / 2));
  std::printf("[ figures  ] torus: %zu rays, %d left out as grazing\n", cases.size(), leftOut);
  for (IntersectionMode mode : { IntersectionMode::Linear, IntersectionMode::Exact })
  {
    DepthError err;
    double worstScaled = 0.0;
    for (const Case& c : cases)
    {
      const TraversalResult r = full(vol, c.ray, float(minor), mode);
      ASSERT_TRUE(r.hit) << modeName(mode) << " t* " << c.tStar;
      err.add(r.t - c.tStar);
      worstScaled = std::fmax(worstScaled, std::fabs(r.t - c.tStar) * c.cosTheta);
    }
    const double bound = (mode == IntersectionMode::Exact ? 1.0 : 2.0) * interpolantBound;
    err.print((std::string("torus 16/6, full ") + modeName(mode)).c_str());
    err.record(std::string("torus_") + modeName(mode));
    std::printf("[ figures  ]   max |e| cos(theta) %.5f (bound %.4f)\n", worstScaled, bound);
    EXPECT_LT(worstScaled, bound);
  }
}

// (b) Exact mode solves the trilinear interpolant itself: on the sphere it agrees with an
// independent root of that interpolant (dense sampling + bisection in double, from the
// voxels) to 1e-4 voxel, where Linear mode is off by its in-cell error. Against the
// analytic sphere (SphereDepthErrorBothModes) the two modes tie, and that is expected:
// the interpolant's own error (from f_xx, f_yy, f_zz; it biases the surface inward by
// ~0.013 voxel) is an order of magnitude above Linear's in-cell error, which is of both
// signs and partly cancels the bias. For |p - c|^2 the interpolant is linear along every
// segment inside a cell (linear interpolation of x^2 is i^2 + (2i + 1) fx), so there
// the two modes coincide.
TEST(Traversal, ExactMatchesRootOfInterpolant)
{
  const TestVolume vol(kSphereDims, SphereField{ kSphereCentre });
  const float iso = float(kSphereRadius);
  DepthError exact, linear;
  std::mt19937 rng(17);
  for (int i = 0; i < kRays / 2; ++i)
  {
    const Ray ray = rayAtSphere(rng, kSphereCentre, kImpactMax * kSphereRadius, 60.0);
    const Interval span = vol.span(ray);
    const double tRef = firstRootDense([&](double t) { return vol.interpolant(at(ray, t)) - iso; }, span.t0, span.t1);
    ASSERT_FALSE(std::isnan(tRef));
    const TraversalResult e = full(vol, ray, iso, IntersectionMode::Exact);
    const TraversalResult l = full(vol, ray, iso, IntersectionMode::Linear);
    ASSERT_TRUE(e.hit && l.hit);
    exact.add(e.t - tRef);
    linear.add(l.t - tRef);
  }
  exact.print("sphere R=20, Exact vs interpolant root");
  linear.print("sphere R=20, Linear vs interpolant root");
  exact.record("sphere_exact_vs_interpolant");
  linear.record("sphere_linear_vs_interpolant");
  EXPECT_LT(exact.max, 1e-4);
  EXPECT_GT(linear.max, 10.0 * exact.max);

  const glm::dvec3 c = kSphereCentre;
  const TestVolume squared(kSphereDims, [&](glm::dvec3 p) { return glm::dot(p - c, p - c); });
  DepthError modes;
  for (int i = 0; i < kRays / 2; ++i)
  {
    const Ray ray = rayAtSphere(rng, c, kImpactMax * kSphereRadius, 60.0);
    const float iso2 = float(kSphereRadius * kSphereRadius);
    const TraversalResult e = full(squared, ray, iso2, IntersectionMode::Exact);
    const TraversalResult l = full(squared, ray, iso2, IntersectionMode::Linear);
    ASSERT_TRUE(e.hit && l.hit);
    modes.add(l.t - e.t);
  }
  modes.print("sphere |p-c|^2 = 400, Linear vs Exact");
  EXPECT_LT(modes.max, 1e-4);
}

// (b) Where the interpolant *is* the analytic field, Exact beats Linear against the
// analytic surface. f = qx qy + qy qz + qz qx (q = p - c) is reproduced exactly by
// trilinear interpolation, yet is not linear along a ray inside a cell (f'' = 2 (dx dy +
// dy dz + dz dx)); f = 60 is a hyperboloid of two sheets about the (1,1,1) axis, and a
// ray meets it where a quadratic in t vanishes.
TEST(Traversal, ExactBeatsLinearWhereInterpolantIsExact)
{
  const glm::ivec3 dims(48);
  const glm::dvec3 c(23.5 + 0.173, 23.5 - 0.231, 23.5 + 0.117);
  auto field = [&](glm::dvec3 p) {
    const glm::dvec3 q = p - c;
    return q.x * q.y + q.y * q.z + q.z * q.x;
  };
  const double iso = 60.0;
  const TestVolume vol(dims, field);
  std::mt19937 rng(19);
  DepthError exact, linear;
  for (int i = 0; i < 4 * kRays && exact.count < kRays; ++i)
  {
    const Ray ray = rayThroughBox(rng, glm::dvec3(dims - 1), 80.0);
    const Interval span = vol.span(ray);
    const glm::dvec3 q0 = glm::dvec3(ray.origin) - c, d(ray.dir);
    const double A = d.x * d.y + d.y * d.z + d.z * d.x;
    const double B = q0.x * d.y + q0.y * d.x + q0.y * d.z + q0.z * d.y + q0.z * d.x + q0.x * d.z;
    const double C = field(glm::dvec3(ray.origin)) - iso;
    const double disc = B * B - 4.0 * A * C;
    if (disc < 0.0 || std::fabs(A) < 1e-3)
      continue;
    const double r0 = (-B - std::sqrt(disc)) / (2.0 * A), r1 = (-B + std::sqrt(disc)) / (2.0 * A);
    double tStar = -1.0;
    for (double r : { std::fmin(r0, r1), std::fmax(r0, r1) })
      if (tStar < 0.0 && r > span.t0 + 1e-3 && r < span.t1 - 1e-3)
        tStar = r;
    if (tStar < 0.0)
      continue;
    const glm::dvec3 q = at(ray, tStar) - c;
    const glm::dvec3 grad(q.y + q.z, q.x + q.z, q.x + q.y);
    if (std::fabs(glm::dot(glm::normalize(grad), d)) < 0.3) // away from grazing
      continue;
    const TraversalResult e = full(vol, ray, float(iso), IntersectionMode::Exact);
    const TraversalResult l = full(vol, ray, float(iso), IntersectionMode::Linear);
    ASSERT_TRUE(e.hit && l.hit) << "t* " << tStar;
    exact.add(e.t - tStar);
    linear.add(l.t - tStar);
  }
  exact.print("trilinear quadric, full Exact vs analytic");
  linear.print("trilinear quadric, full Linear vs analytic");
  exact.record("quadric_Exact");
  linear.record("quadric_Linear");
  ASSERT_GT(exact.count, kRays / 2);
  EXPECT_LT(exact.rmse(), linear.rmse());
  EXPECT_LT(exact.max, linear.max);
  // Only float rounding is left for Exact (values up to ~1700, |grad f| >= 15).
  EXPECT_LT(exact.max, 1e-3);
}

// (b) A ray that enters and leaves a cell on the same side of the iso but dips through
// it inside: the one cell of a 2^3 volume with corners 0 and 7 at +1 and the others at
// -1, crossed along its main diagonal. There the interpolant is 1 - 6u + 6u^2 (u from
// corner 0 to corner 7), with roots u = (3 -+ sqrt 3) / 6. Linear mode sees +1 at both
// ends and misses (the limitation of Appendix A.1); Exact solves the cubic.
TEST(Traversal, DoubleCrossingInsideOneCell)
{
  const glm::ivec3 dims(2);
  std::vector<float> v(8, -1.0f);
  v[0] = v[7] = 1.0f;
  const TestVolume vol(dims, v);
  Ray ray;
  ray.origin = glm::vec3(-0.5f);
  ray.dir = glm::normalize(glm::vec3(1.0f));
  const double u1 = (3.0 - std::sqrt(3.0)) / 6.0;
  const double tStar = (0.5 + u1) * std::sqrt(3.0); // t = 0.5 sqrt 3 at corner 0
  const TraversalResult e = full(vol, ray, 0.0f, IntersectionMode::Exact);
  const TraversalResult l = full(vol, ray, 0.0f, IntersectionMode::Linear);
  ASSERT_TRUE(e.hit);
  EXPECT_NEAR(e.t, tStar, 1e-5);
  EXPECT_FALSE(l.hit);
  std::printf("[ figures  ] double crossing in one cell: Exact t %.6f (closed form %.6f), Linear %s\n", e.t, tStar,
    l.hit ? "hit" : "miss");
}

// (c) Crossings in either direction (PAPER.md note 4): rays from the sphere's centre
// outward see the field rise through the iso, at t = R exactly; rays from outside see it
// fall. Negating the field and the iso gives the same hits in every traversal.
TEST(Traversal, EitherCrossingDirectionAndNegatedField)
{
  const glm::dvec3 c = kSphereCentre;
  const TestVolume vol(kSphereDims, SphereField{ c }, 2.0f, 2.0f);
  const TestVolume neg(kSphereDims, [&](glm::dvec3 p) { return -glm::length(p - c); }, 2.0f, 2.0f);
  const float iso = float(kSphereRadius);
  std::mt19937 rng(29);
  DepthError rising, falling;
  for (int i = 0; i < kRays / 2; ++i)
  {
    Ray out;
    out.origin = glm::vec3(c);
    out.dir = glm::vec3(randomUnit(rng));
    const Ray in = rayAtSphere(rng, c, kImpactMax * kSphereRadius, 60.0);
    for (int outward = 0; outward < 2; ++outward)
    {
      const Ray& ray = outward ? out : in;
      const double tStar = outward ? kSphereRadius : raySphere(ray, c, kSphereRadius);
      DepthError& err = outward ? rising : falling;
      for (IntersectionMode mode : { IntersectionMode::Linear, IntersectionMode::Exact })
      {
        const TraversalResult a = full(vol, ray, iso, mode), b = full(neg, ray, -iso, mode);
        ASSERT_TRUE(a.hit && b.hit);
        EXPECT_NEAR(a.t, b.t, 1e-5);
        err.add(a.t - tStar);
      }
      const TraversalResult a = sparse(vol, ray, iso, 10), b = sparse(neg, ray, -iso, 10);
      ASSERT_TRUE(a.hit && b.hit);
      EXPECT_NEAR(a.t, b.t, 1e-5);
      err.add(a.t - tStar);
    }
  }
  rising.print("sphere, field rising (full x2, sparse)");
  falling.print("sphere, field falling (full x2, sparse)");
  EXPECT_LT(rising.max, 0.05);
  EXPECT_LT(falling.max, 0.05);
}

// (d) A plateau exactly at the iso (PAPER.md note 5): the hit is where the ray enters
// it. The field depends on x: 1 for x <= 20, 0.5 (= iso) for 21 <= x <= 30, 1 beyond,
// so the plateau is entered at x = 21 going +x and at x = 30 going -x. A volume that is
// the iso everywhere is entered where the ray enters the box.
TEST(Traversal, PlateauAtIsoIsHitWhereEntered)
{
  const glm::ivec3 dims(48, 20, 20);
  std::vector<float> perX(48, 1.0f);
  for (int i = 21; i <= 30; ++i)
    perX[size_t(i)] = 0.5f;
  const TestVolume vol(dims, columnsOf(dims, perX), 2.0f, 2.0f);
  const TestVolume coarse(dims, columnsOf(dims, perX)); // the paper's kappa: steps 3.3 to 10
  const TestVolume flat(dims, std::vector<float>(size_t(48 * 20 * 20), 0.5f));
  const int iterations = 10;
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> U(-0.3, 0.3);
  double worstFull = 0.0, worstSparse = 0.0;
  int rays = 0;
  for (int i = 0; i < 200; ++i)
  {
    const double sx = i % 2 ? 1.0 : -1.0; // both directions along x
    const glm::dvec3 d = glm::normalize(glm::dvec3(sx, U(rng), U(rng)));
    Ray ray;
    ray.origin = glm::vec3(glm::dvec3(sx > 0 ? -10.0 : 57.0, 9.5 + 10 * U(rng), 9.5 + 10 * U(rng)));
    ray.dir = glm::vec3(d);
    const double xEntry = sx > 0 ? 21.0 : 30.0;
    const double tStar = (xEntry - ray.origin.x) / ray.dir.x;
    if (!(vol.span(ray).t1 > tStar + 1.0)) // must reach the plateau inside the box
      continue;
    ++rays;
    for (IntersectionMode mode : { IntersectionMode::Linear, IntersectionMode::Exact })
    {
      const TraversalResult r = full(vol, ray, 0.5f, mode);
      ASSERT_TRUE(r.hit);
      worstFull = std::fmax(worstFull, std::fabs(r.t - tStar));
    }
    for (const TestVolume* v : { &vol, &coarse })
    {
      const TraversalResult r = sparse(*v, ray, 0.5f, iterations);
      ASSERT_TRUE(r.hit);
      // Bisection keeps a bracket holding the entry; the result lies in one of width
      // dt / 2^n (dt <= 10 voxels).
      const float dtMax = v == &vol ? 0.5f : 10.0f;
      EXPECT_LE(std::fabs(r.t - tStar), dtMax / (1 << iterations) + 1e-4);
      worstSparse = std::fmax(worstSparse, std::fabs(r.t - tStar) / dtMax);
    }
    const Interval span = flat.span(ray);
    for (IntersectionMode mode : { IntersectionMode::Linear, IntersectionMode::Exact })
    {
      const TraversalResult r = full(flat, ray, 0.5f, mode);
      ASSERT_TRUE(r.hit);
      EXPECT_NEAR(r.t, span.t0, 1e-5);
    }
    const TraversalResult r = sparse(flat, ray, 0.5f, iterations);
    ASSERT_TRUE(r.hit);
    EXPECT_NEAR(r.t, span.t0, 1e-5);
  }
  std::printf("[ figures  ] plateau entry, %d rays: full max error %.2e voxel, sparse max error %.2e x dt\n", rays,
    worstFull, worstSparse);
  EXPECT_GT(rays, 100);
  EXPECT_LT(worstFull, 1e-4);

  // Local traversal (dt = 0.5) along +x: a prediction less than dt inside the plateau
  // gives a first bracket toward the eye that straddles the entry, which is found. A
  // deeper prediction finds f = iso at both ends of its first bracket [p - dt, p], p the
  // pivot kLocalPivotOffset beyond the prediction, and returns p - dt: a point of the
  // plateau, not its entry (like Fig. 5, a surface nearer the eye is not seen; full
  // traversal repairs it).
  Ray ray;
  ray.origin = glm::vec3(-10.0f, 9.3f, 10.2f);
  ray.dir = glm::normalize(glm::vec3(1.0f, 0.02f, -0.01f));
  const double tEntry = (21.0 - ray.origin.x) / ray.dir.x;
  for (double depth : { 0.1, 0.25, 0.4 })
  {
    const TraversalResult r = local(vol, ray, float(tEntry + depth), 0.5f, iterations);
    ASSERT_TRUE(r.hit);
    EXPECT_NEAR(r.t, tEntry, 0.5 / (1 << iterations) + 1e-4) << "depth " << depth;
  }
  const float tp = float(tEntry + 4.0);
  const TraversalResult deep = local(vol, ray, tp, 0.5f, iterations);
  ASSERT_TRUE(deep.hit);
  EXPECT_NEAR(deep.t, tp + kLocalPivotOffset - 0.5f, 1e-5);
  std::printf("[ figures  ] plateau, local from 4 voxels inside: t %.4f (entry %.4f, prediction %.4f)\n", deep.t,
    tEntry, tp);
}

// (e) Sparse traversal with dt = 0.5 voxel (kappaMin = kappaMax = 2) against Exact full
// traversal, on rays at the sphere plus a quarter grazing it (impact parameter 0.995 R
// to R: chords of 0 to 4 voxels). Samples inside the bricks that may hold the surface
// are at most dt apart and a skipped brick has one sign throughout, so sparse must
// bracket every crossing whose inside run (first to second root of the interpolant,
// from the independent dense reference) is longer than dt; it may miss shorter runs. It
// can never hit where Exact misses: a bracket is a sign change of the same interpolant.
// After n bisections the hit lies in a sub-bracket of width dt / 2^n that holds the
// root: tolerance dt / 2^n + 1e-4 (float positions).
// Full traversal with the brick grid passes the cells of bricks that cannot hold the
// isovalue without reading them; every hit must be the one found without the grid, to
// the bit, for both intersection modes and any brick size, while fewer cells are read.
TEST(Traversal, FullTraversalBrickSkippingIsExact)
{
  const glm::dvec3 centre(31.5 + 0.173, 31.5 - 0.231, 31.5 + 0.117);
  const TorusField torus{ centre, 16.0 };
  for (const int brickSize : { 4, 8, 16 })
  {
    const TestVolume sphere(kSphereDims, SphereField{ kSphereCentre }, 0.1f, 0.3f, brickSize);
    const TestVolume ring(kSphereDims, torus, 0.1f, 0.3f, brickSize);
    for (const TestVolume* vol : { &sphere, &ring })
    {
      const float iso = vol == &sphere ? float(kSphereRadius) : 6.0f;
      std::mt19937 rng(41 + brickSize);
      std::uniform_real_distribution<float> U(-1.0f, 1.0f);
      uint64_t cellsPlain = 0, cellsSkipping = 0, skipped = 0;
      int hits = 0;
      for (int i = 0; i < kRays; ++i)
      {
        // From random points around the volume toward random points inside it; every
        // fourth ray along an axis, through lattice planes.
        Ray ray;
        const glm::vec3 target = glm::vec3(31.5f) + 30.0f * glm::vec3(U(rng), U(rng), U(rng));
        ray.origin = glm::vec3(31.5f) + 90.0f * glm::normalize(glm::vec3(U(rng), U(rng), U(rng)));
        if (i % 4 == 3)
          ray.origin = glm::vec3(target.x, target.y, -40.0f);
        ray.dir = glm::normalize(target - ray.origin);
        for (const IntersectionMode mode : { IntersectionMode::Linear, IntersectionMode::Exact })
        {
          TraversalCounters a, b;
          const TraversalResult plain = fullTraversal(vol->view, ray, vol->span(ray), iso, mode, a);
          const TraversalResult skipping = fullTraversal(vol->view, ray, vol->span(ray), iso, mode, b, &vol->grid);
          ASSERT_EQ(plain.hit, skipping.hit) << "ray " << i << " brick " << brickSize;
          ASSERT_EQ(plain.t, skipping.t) << "ray " << i << " brick " << brickSize;
          hits += plain.hit;
          cellsPlain += a.cells;
          cellsSkipping += b.cells;
          skipped += b.bricksSkipped;
        }
      }
      std::printf("[ figures  ] brick %2d %s: %d hits; cells read %llu -> %llu (%.1f %%), %llu brick crossings skipped\n",
        brickSize, vol == &sphere ? "sphere" : "torus ", hits, (unsigned long long)cellsPlain,
        (unsigned long long)cellsSkipping, 100.0 * double(cellsSkipping) / double(cellsPlain), (unsigned long long)skipped);
      EXPECT_GT(hits, kRays / 4);
      EXPECT_GT(skipped, 0u);
      EXPECT_LT(cellsSkipping, cellsPlain);
    }
  }
}

// Boxes of bricks that cannot hold the isovalue are left in one move by full, sparse and
// local traversal: regions (BrickGrid::regionEmpty) and the clearance map's cubes
// (BrickGrid::emptyBox). That may change only the work: every hit, its t (to the bit) and
// the samples and cells read must be those of the brick-by-brick walks, for rays from
// around and from inside the volume, every traversal, certified or not, while fewer
// brick crossings are walked with regions and fewer still with the clearance map too.
TEST(Traversal, EmptySpaceSkippingChangesOnlyTheWork)
{
  const glm::dvec3 centre(47.5 + 0.173, 47.5 - 0.231, 47.5 + 0.117);
  for (const int brickSize : { 2, 4, 8 })
  {
    TestVolume vol(glm::ivec3(96), SphereField{ centre }, 0.1f, 0.3f, brickSize);
    const float iso = 12.0f;
    BrickGrid bricksOnly = vol.grid;
    bricksOnly.regions = nullptr;
    ASSERT_NE(vol.grid.regions, nullptr);
    ASSERT_EQ(vol.grid.clearance, nullptr);
    vol.bricks.updateClearance(iso);
    const BrickGrid cleared = vol.bricks.grid();
    ASSERT_NE(cleared.clearance, nullptr);
    const BrickGrid* grids[3] = { &bricksOnly, &vol.grid, &cleared };
    std::mt19937 rng(43 + brickSize);
    std::uniform_real_distribution<float> U(-1.0f, 1.0f), unit(0.0f, 1.0f);
    uint64_t crossings[3] = {};
    int hits = 0;
    for (int i = 0; i < kRays; ++i)
    {
      Ray ray;
      const glm::vec3 target = glm::vec3(centre) + 20.0f * glm::vec3(U(rng), U(rng), U(rng));
      ray.origin = i % 3 == 0 ? glm::vec3(47.5f) + 45.0f * glm::vec3(U(rng), U(rng), U(rng))
                              : glm::vec3(47.5f) + 120.0f * glm::normalize(glm::vec3(U(rng), U(rng), U(rng)));
      ray.dir = glm::normalize(target - ray.origin);
      const Interval span = vol.span(ray);
      const float predicted = span.empty() ? 0.0f : span.t0 + unit(rng) * (span.t1 - span.t0);
      for (int kind = 0; kind < 4; ++kind)
      {
        auto run = [&](const BrickGrid& g, TraversalCounters& n) {
          switch (kind)
          {
            case 0: return fullTraversal(vol.view, ray, span, iso, IntersectionMode::Linear, n, &g);
            case 1: return sparseTraversal(vol.view, g, ray, span, iso, 5, n);
            case 2: return localTraversal(vol.view, g, ray, span, predicted, iso, 5, n, false);
            default: return localTraversal(vol.view, g, ray, span, predicted, iso, 5, n, true);
          }
        };
        TraversalCounters n[3];
        TraversalResult r[3];
        for (int g = 0; g < 3; ++g)
          r[g] = run(*grids[g], n[g]);
        for (int g = 1; g < 3; ++g)
        {
          ASSERT_EQ(r[g].hit, r[0].hit) << "ray " << i << " kind " << kind << " brick " << brickSize << " grid " << g;
          ASSERT_EQ(r[g].t, r[0].t) << "ray " << i << " kind " << kind << " brick " << brickSize << " grid " << g;
          ASSERT_EQ(n[g].samples, n[0].samples) << "ray " << i << " kind " << kind << " grid " << g;
          ASSERT_EQ(n[g].cells, n[0].cells) << "ray " << i << " kind " << kind << " grid " << g;
        }
        hits += r[0].hit;
        for (int g = 0; g < 3; ++g)
          crossings[g] += n[g].bricksSkipped;
      }
    }
    std::printf("[ figures  ] brick %d: %d hits; empty crossings walked %llu brick by brick -> %llu with regions "
                "-> %llu with the clearance map\n",
      brickSize, hits, (unsigned long long)crossings[0], (unsigned long long)crossings[1],
      (unsigned long long)crossings[2]);
    EXPECT_GT(hits, kRays);
    EXPECT_LT(crossings[1], crossings[0]);
    EXPECT_LT(crossings[2], crossings[1]);
  }
}

TEST(Traversal, SparseFindsEveryFullHit)
{
  const TestVolume vol(kSphereDims, SphereField{ kSphereCentre }, 2.0f, 2.0f);
  const float iso = float(kSphereRadius), dt = 0.5f;
  for (const auto& s : vol.bricks.statistics())
    ASSERT_EQ(s.dt, dt);
  const int iterationCounts[2] = { 5, 10 };
  DepthError vsExact[2], vsLinear[2], vsAnalytic[2];
  int fullHits = 0, sparseHits[2] = {}, shortRuns = 0, shortRunsMissed[2] = {};
  std::mt19937 rng(37);
  for (int i = 0; i < kRays; ++i)
  {
    const bool grazing = i % 4 == 3;
    const Ray ray = grazing ? rayAtSphere(rng, kSphereCentre, kSphereRadius, 60.0, 0.995 * kSphereRadius)
                            : rayAtSphere(rng, kSphereCentre, kImpactMax * kSphereRadius, 60.0);
    const TraversalResult e = full(vol, ray, iso, IntersectionMode::Exact);
    const TraversalResult l = full(vol, ray, iso, IntersectionMode::Linear);
    const Interval span = vol.span(ray);
    auto g = [&](double t) { return vol.interpolant(at(ray, t)) - iso; };
    const double t1 = firstRootDense(g, span.t0, span.t1);
    const double t2 = std::isnan(t1) ? t1 : firstRootDense(g, t1 + 1e-6, span.t1);
    const bool longRun = !std::isnan(t2) && t2 - t1 > dt + 1e-3;
    fullHits += e.hit;
    shortRuns += e.hit && !longRun;
    for (int k = 0; k < 2; ++k)
    {
      const int n = iterationCounts[k];
      const TraversalResult s = sparse(vol, ray, iso, n);
      if (!e.hit)
      {
        EXPECT_FALSE(s.hit) << "ray " << i;
        continue;
      }
      sparseHits[k] += s.hit;
      if (!longRun)
      {
        shortRunsMissed[k] += !s.hit;
        continue;
      }
      ASSERT_TRUE(s.hit) << "ray " << i << " run " << t2 - t1;
      EXPECT_LE(std::fabs(s.t - e.t), dt / float(1 << n) + 1e-4) << "ray " << i;
      vsExact[k].add(s.t - e.t);
      if (l.hit)
        vsLinear[k].add(s.t - l.t);
      if (!grazing)
        vsAnalytic[k].add(s.t - raySphere(ray, kSphereCentre, kSphereRadius));
    }
  }
  for (int k = 0; k < 2; ++k)
  {
    const std::string n = std::to_string(iterationCounts[k]);
    vsExact[k].print(("sparse dt=0.5, n=" + n + " vs full Exact").c_str());
    vsLinear[k].print(("sparse dt=0.5, n=" + n + " vs full Linear").c_str());
    vsAnalytic[k].print(("sparse dt=0.5, n=" + n + " vs analytic (b <= 0.95 R)").c_str());
    vsExact[k].record("sparse_n" + n + "_vs_exact");
    std::printf("[ figures  ]   full hits %d, sparse hits %d; runs <= dt %d, of which sparse missed %d\n", fullHits,
      sparseHits[k], shortRuns, shortRunsMissed[k]);
  }
  EXPECT_GT(vsExact[0].count, kRays * 2 / 3);
  EXPECT_GT(shortRuns, 10); // the grazing rays did test the limit
}

// (f) Local traversal from predictions t* + delta (t* the analytic front hit), delta in
// {-10, -3, -1, +1, +3, +10}, with the paper's kappa (0.1..0.3: dt 3.3 to 10 voxels) and
// with dt = 0.5. Every result must be a hit on the sphere's front or back crossing. The
// front must be found (a) whenever delta < 0: the walk toward the eye sees only the
// outside, the forward walk meets the front first; (b) whenever the front crossing is
// nearer the prediction than the back one: the walks advance in lockstep. When the back
// crossing is nearer (delta = +10 on rays whose chord is under 20 voxels) the back one
// may be returned: the Fig. 5 failure that periodic full traversal repairs.
TEST(Traversal, LocalFindsHitFromOffsetPredictions)
{
  const float iso = float(kSphereRadius);
  const int iterations = 8;
  for (const StepSetting& step : kStepSettings)
  {
    const TestVolume vol(kSphereDims, SphereField{ kSphereCentre }, step.kappaMin, step.kappaMax);
    float dtMin = 1e9f, dtMax = 0.0f;
    for (const auto& s : vol.bricks.statistics())
    {
      dtMin = std::fmin(dtMin, s.dt);
      dtMax = std::fmax(dtMax, s.dt);
    }
    std::printf("[ figures  ] local traversal, %s: dt %.2f..%.2f voxel\n", step.name, dtMin, dtMax);
    for (double delta : { -10.0, -3.0, -1.0, 1.0, 3.0, 10.0 })
    {
      std::mt19937 rng(41);
      int front = 0, back = 0, backNearer = 0;
      DepthError err;
      for (int i = 0; i < kRays; ++i)
      {
        const Ray ray = rayAtSphere(rng, kSphereCentre, kImpactMax * kSphereRadius, 60.0);
        const double t1 = raySphere(ray, kSphereCentre, kSphereRadius);
        const double t2 = raySphereExit(ray, kSphereCentre, kSphereRadius);
        const double tp = t1 + delta;
        const bool frontNearer = delta < 0.0 || tp - t1 < t2 - tp;
        backNearer += !frontNearer;
        const TraversalResult r = local(vol, ray, float(tp), iso, iterations);
        ASSERT_TRUE(r.hit) << "delta " << delta << " ray " << i;
        // The sphere's depth error (<= 0.05, see SphereDepthErrorBothModes) plus the
        // bisection's dt / 2^n.
        const double tol = 0.05 + dtMax / (1 << iterations);
        const bool isFront = std::fabs(r.t - t1) < tol, isBack = std::fabs(r.t - t2) < tol;
        ASSERT_TRUE(isFront || isBack) << "delta " << delta << " ray " << i << " t " << r.t;
        if (frontNearer)
        {
          ASSERT_TRUE(isFront) << "delta " << delta << " ray " << i << " t " << r.t << " t1 " << t1;
        }
        front += isFront;
        back += isBack;
        if (isFront)
          err.add(r.t - t1);
      }
      std::printf("[ figures  ]   delta %+5.0f: front %4d / %d (%.1f%%), back %4d; back nearer the prediction on %d"
                  " rays; depth RMSE %.2e max %.2e\n",
        delta, front, kRays, 100.0 * front / kRays, back, backNearer, err.rmse(), err.max);
      ::testing::Test::RecordProperty(std::string("local_") + (step.kappaMin < 1.0f ? "paper" : "fine") + "_delta" +
          std::to_string(int(delta)) + "_front_percent",
        std::to_string(100.0 * front / kRays));
    }
  }
}

/// The two-slab field of the Fig. 5 and nearest-to-eye tests, per voxel column x.
std::vector<float> slabs(int nx, std::initializer_list<std::pair<int, int>> ranges)
{
  std::vector<float> perX(size_t(nx), 0.0f);
  for (auto [lo, hi] : ranges)
    for (int i = lo; i <= hi; ++i)
      perX[size_t(i)] = 1.0f;
  return perX;
}

// (g) Fig. 5: a nearer surface in front of the predicted one. Two slabs (voxels x in
// [15, 20] and [40, 45] at 1, else 0; iso 0.5) give crossings at x = 14.5, 20.5, 39.5,
// 45.5, exactly (the field is linear in x inside each cell). Predicting just behind
// x = 39.5 makes local traversal return that crossing, while full traversal returns
// x = 14.5: the known limitation, repaired by the full traversal every alpha frames.
TEST(Traversal, LocalMissesNearerSurfaceFig5)
{
  const glm::ivec3 dims(64, 24, 24);
  const std::vector<float> values = columnsOf(dims, slabs(64, { { 15, 20 }, { 40, 45 } }));
  Ray ray;
  ray.origin = glm::vec3(-5.0f, 10.3f, 9.7f);
  ray.dir = glm::normalize(glm::vec3(1.0f, 0.05f, -0.03f));
  auto tOfX = [&](double x) { return (x - ray.origin.x) / ray.dir.x; };
  for (const StepSetting& step : kStepSettings)
  {
    const TestVolume vol(dims, values, step.kappaMin, step.kappaMax);
    for (IntersectionMode mode : { IntersectionMode::Linear, IntersectionMode::Exact })
    {
      const TraversalResult f = full(vol, ray, 0.5f, mode);
      ASSERT_TRUE(f.hit);
      EXPECT_NEAR(f.t, tOfX(14.5), 1e-4);
    }
    const TraversalResult l = local(vol, ray, float(tOfX(39.5) + 0.3), 0.5f, 10);
    ASSERT_TRUE(l.hit);
    EXPECT_NEAR(l.t, tOfX(39.5), 0.01);
    std::printf("[ figures  ] Fig. 5, %s: full t %.4f (x 14.5 at %.4f), local t %.4f (x 39.5 at %.4f)\n", step.name,
      full(vol, ray, 0.5f, IntersectionMode::Linear).t, tOfX(14.5), l.t, tOfX(39.5));
  }
}

// (h) The nearest-to-eye rule: crossings at equal distance in front of and behind the
// prediction, bracketed in the same round. Voxels x <= 26 and x >= 38 are 1, the rest
// -0.5, iso 0.5: crossings at x = 26 + 1/3 and 38 - 1/3, mirror images about x = 32,
// which is a brick face (brick size 8). Predicting x = 32 makes the two walks mirror
// images, steps and brick ends alike, so they bracket their crossings in the same
// round: the one toward the eye must win, whichever side the eye is on. Moving the
// prediction to x = 33 lets the forward walk bracket first (4 rounds earlier at dt =
// 0.5), and then it wins: the first round decides.
TEST(Traversal, LocalNearestToEyeRule)
{
  const glm::ivec3 dims(64, 24, 24);
  std::vector<float> perX(64, -0.5f);
  for (int i = 0; i < 64; ++i)
    if (i <= 26 || i >= 38)
      perX[size_t(i)] = 1.0f;
  const std::vector<float> values = columnsOf(dims, perX);
  const double xNear = 26.0 + 1.0 / 3.0, xFar = 38.0 - 1.0 / 3.0;
  for (const StepSetting& step : kStepSettings)
  {
    const TestVolume vol(dims, values, step.kappaMin, step.kappaMax);
    for (float sx : { 1.0f, -1.0f })
    {
      Ray ray;
      ray.origin = glm::vec3(sx > 0.0f ? 0.0f : 64.0f, 10.3f, 9.7f);
      ray.dir = glm::vec3(sx, 0.0f, 0.0f);
      auto tOfX = [&](double x) { return (x - ray.origin.x) / ray.dir.x; };
      const double tEyeSide = std::fmin(tOfX(xNear), tOfX(xFar)), tOther = std::fmax(tOfX(xNear), tOfX(xFar));
      const TraversalResult r = local(vol, ray, float(tOfX(32.0)), 0.5f, 12);
      ASSERT_TRUE(r.hit);
      EXPECT_NEAR(r.t, tEyeSide, 1e-3) << step.name << " direction " << sx;
      std::printf("[ figures  ] nearest-to-eye, %s, dir %+.0f: local t %.4f (eye side %.4f, other %.4f)\n", step.name,
        sx, r.t, tEyeSide, tOther);
    }
  }
  const TestVolume fine(dims, values, 2.0f, 2.0f);
  Ray ray;
  ray.origin = glm::vec3(0.0f, 10.3f, 9.7f);
  ray.dir = glm::vec3(1.0f, 0.0f, 0.0f);
  const TraversalResult r = local(fine, ray, 33.0f, 0.5f, 12);
  ASSERT_TRUE(r.hit);
  EXPECT_NEAR(r.t, xFar, 1e-3);
}

// (i) NaN voxels never cross (containsIso is false for NaN, a cell or brick with NaN
// reads as not holding the iso): no crash, and no hit that NaN alone would create. A
// field at 0 with NaN slabs, iso 0.5 (or -0.5), has no surface at all; a sphere with
// NaN at its centre and in the far corners keeps every front hit of the clean volume;
// NaN sprinkled on the surface may remove hits, and any hit left is on a true crossing.
TEST(Traversal, NanVoxelsNeverCross)
{
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const glm::ivec3 dims(32);
  std::vector<float> v(size_t(32 * 32 * 32), 0.0f);
  for (size_t i = 0; i < v.size(); ++i)
    if ((i % 32) % 7 == 3 || i % 13 == 0)
      v[i] = nan;
  const TestVolume holes(dims, v);
  const TestVolume allNan(dims, std::vector<float>(v.size(), nan));
  std::mt19937 rng(43);
  for (int i = 0; i < 500; ++i)
  {
    const Ray ray = rayThroughBox(rng, glm::dvec3(31.0), 60.0);
    for (const TestVolume* vol : { &holes, &allNan })
      for (float iso : { 0.5f, -0.5f })
      {
        EXPECT_FALSE(full(*vol, ray, iso, IntersectionMode::Linear).hit);
        EXPECT_FALSE(full(*vol, ray, iso, IntersectionMode::Exact).hit);
        EXPECT_FALSE(sparse(*vol, ray, iso, 5).hit);
        EXPECT_FALSE(local(*vol, ray, 40.0f, iso, 5).hit);
      }
  }

  const glm::dvec3 c = kSphereCentre;
  const SphereField sphere{ c };
  // A constant step: NaN voxels leave the brick variances, which would change dt.
  const TestVolume clean(kSphereDims, sphere, 2.0f, 2.0f);
  auto withNan = [&](double lo, double hi) {
    return sampleGrid<float>(kSphereDims, [&](glm::dvec3 p) {
      const double r = sphere(p);
      return r >= lo && r <= hi ? double(nan) : r;
    });
  };
  const TestVolume inner(kSphereDims, withNan(0.0, 12.0), 2.0f, 2.0f);
  std::vector<float> cornersAndCentre = withNan(0.0, 12.0);
  for (size_t i = 0; i < cornersAndCentre.size(); ++i)
    if (clean.values[i] > 36.0f)
      cornersAndCentre[i] = nan;
  const TestVolume far(kSphereDims, std::move(cornersAndCentre));
  std::vector<float> sprinkled = clean.values;
  for (size_t i = 0; i < sprinkled.size(); i += 5)
    if (std::fabs(sprinkled[i] - 20.0f) < 1.5f)
      sprinkled[i] = nan;
  const TestVolume onSurface(kSphereDims, std::move(sprinkled));
  int kept = 0, lost = 0;
  for (int i = 0; i < 500; ++i)
  {
    const Ray ray = rayAtSphere(rng, c, kImpactMax * kSphereRadius, 60.0);
    const float iso = float(kSphereRadius);
    for (IntersectionMode mode : { IntersectionMode::Linear, IntersectionMode::Exact })
    {
      const TraversalResult ref = full(clean, ray, iso, mode);
      ASSERT_TRUE(ref.hit);
      const TraversalResult a = full(far, ray, iso, mode);
      ASSERT_TRUE(a.hit);
      EXPECT_EQ(a.t, ref.t);
      const TraversalResult b = full(onSurface, ray, iso, mode);
      if (b.hit)
      {
        // A true crossing of the NaN-free interpolant: the front or the back of the sphere.
        const double t1 = raySphere(ray, c, kSphereRadius), t2 = raySphereExit(ray, c, kSphereRadius);
        EXPECT_TRUE(std::fabs(b.t - t1) < 0.05 || std::fabs(b.t - t2) < 0.05) << "t " << b.t;
        EXPECT_TRUE(std::isfinite(onSurface.interpolant(at(ray, b.t))));
      }
      (b.hit ? kept : lost)++;
    }
    const TraversalResult s = sparse(inner, ray, iso, 10), sref = sparse(clean, ray, iso, 10);
    ASSERT_TRUE(s.hit && sref.hit);
    ASSERT_EQ(s.t, sref.t);
  }
  std::printf("[ figures  ] NaN on the surface: %d hits kept, %d lost (rays x modes)\n", kept, lost);
}
} // namespace pbvr::test
