// Hit refinement (paper 4.3 bisectionFind, Appendix A.1 linear solve) and the in-cell
// cubic solve of Exact mode, against independent answers: roots of the trilinear
// interpolant found in double from the voxels (not through VolumeView), closed forms on
// a ramp, and cubics built from chosen roots.
#include "TestFields.h"

#include "pbvr/Traversal.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <random>

namespace pbvr::test
{
namespace
{

/// The trilinear interpolant of packed float voxels (the shared reference).
struct Interpolant
{
  const std::vector<float>& v;
  glm::ivec3 dims;
  double operator()(glm::dvec3 p) const { return referenceTrilinear(v, dims, p); }
};

glm::dvec3 at(const Ray& r, double t)
{
  return glm::dvec3(r.origin) + t * glm::dvec3(r.dir);
}

glm::dvec3 randomUnit(std::mt19937& rng)
{
  std::normal_distribution<double> n;
  const glm::dvec3 v(n(rng), n(rng), n(rng));
  return glm::normalize(v);
}

/// g(u) = k (u - r1)(u - r2)(u - r3) at u = 0, 1/3, 2/3, 1: the input of firstCubicRoot.
template <class Real>
void cubicValues(double k, double r1, double r2, double r3, Real g[4], double shift = 0.0)
{
  for (int i = 0; i < 4; ++i)
  {
    const double u = i / 3.0;
    g[i] = Real(k * (u - r1) * (u - r2) * (u - r3) + shift);
  }
}

/// The first of the given roots in [0, 1], or -1.
double firstInUnit(std::initializer_list<double> roots)
{
  double best = -1.0;
  for (double r : roots)
    if (r >= 0.0 && r <= 1.0 && (best < 0.0 || r < best))
      best = r;
  return best;
}

} // namespace

// Bisection converges to the root of the trilinear interpolant along the ray: after n
// iterations the result lies in a sub-bracket of width (tb - ta) / 2^n holding the root,
// so |t - t*| <= (tb - ta) / 2^n, plus float resolution (positions are float: t < 120
// has an ulp of 7.6e-6; 2e-5 allows a few). Brackets come from random rays through a
// smooth field, of widths 0.5 to 4 voxels, each holding exactly one root (checked at
// 1/512 voxel); t* is found in double by dense sampling + 60 bisections. Each iteration
// takes one sample. Given the step of the walk that made a bracket, bisection stops at the
// bound a full step's bracket would have.
TEST(Refinement, BisectionConvergesWithinHalvedBracket)
{
  const glm::ivec3 dims(48, 40, 44);
  auto field = [](glm::dvec3 p) {
    return std::sin(0.21 * p.x + 0.3) * std::cos(0.17 * p.y - 0.2) + 0.5 * std::sin(0.13 * p.z + 0.1 * p.x);
  };
  const std::vector<float> values = sampleGrid<float>(dims, field);
  const VolumeView<float> view(describe(values, dims));
  const Interpolant f{ values, dims };
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double eps = 2e-5;
  double worstRatio = 0.0, worstErr[13] = {};
  int brackets = 0;
  for (int ray_i = 0; ray_i < 400 && brackets < 1000; ++ray_i)
  {
    const glm::dvec3 target(U(rng) * 47, U(rng) * 39, U(rng) * 43);
    const glm::dvec3 d = randomUnit(rng);
    Ray ray;
    ray.origin = glm::vec3(target - 60.0 * d);
    ray.dir = glm::vec3(d);
    const Interval span = intersectBox(ray, glm::vec3(0.0f), glm::vec3(dims - 1), 0.0f, kFar);
    const float iso = float(0.6 * U(rng) - 0.3);
    const float w = float(0.5 + 3.5 * U(rng));
    for (float ta = span.t0; ta + w <= span.t1; ta += w)
    {
      const float tb = ta + w;
      const float fa = view.sample(ray.at(ta)) - iso, fb = view.sample(ray.at(tb)) - iso;
      if (!containsIso(fa, fb, 0.0f) || std::fabs(fa) < 1e-4f || std::fabs(fb) < 1e-4f)
        continue;
      // Exactly one root of the interpolant in [ta, tb], then t* by bisection.
      auto g = [&](double t) { return f(at(ray, t)) - iso; };
      int changes = 0;
      double a = ta, ga = g(ta), lo = ta, hi = tb;
      for (int s = 1; s <= 512 * 4; ++s)
      {
        const double t = ta + (tb - ta) * s / (512.0 * 4), gt = g(t);
        if ((gt < 0.0) != (ga < 0.0))
        {
          ++changes;
          lo = a;
          hi = t;
        }
        a = t;
        ga = gt;
      }
      if (changes != 1)
        continue;
      const bool loNegative = g(lo) < 0.0;
      for (int s = 0; s < 60; ++s)
      {
        const double m = 0.5 * (lo + hi);
        ((g(m) < 0.0) == loNegative ? lo : hi) = m;
      }
      const double tStar = 0.5 * (lo + hi);
      ++brackets;
      for (int n = 0; n <= 12; ++n)
      {
        TraversalCounters counters;
        const float t = refineBisection(view, ray, Bracket<float>{ ta, tb, fa, fb }, iso, n, counters);
        EXPECT_EQ(counters.samples, uint32_t(n));
        const double bound = double(w) / double(1 << n);
        const double err = std::fabs(t - tStar);
        ASSERT_LE(err, bound + eps) << "n " << n << " bracket [" << ta << ", " << tb << "] t* " << tStar;
        worstRatio = std::fmax(worstRatio, err / bound);
        worstErr[n] = std::fmax(worstErr[n], err);
        // Cut short from a walk's step 2^j w: the bracket is refined to the step's bound,
        // step / 2^n, in n - j samples (one more where rounding leaves its width a hair
        // above the bound), and no further.
        for (int j = 1; j <= 3; ++j)
        {
          const float step = w * float(1 << j);
          TraversalCounters cut;
          const float tc = refineBisection(view, ray, Bracket<float>{ ta, tb, fa, fb }, iso, n, cut, step);
          const uint32_t least = uint32_t(std::max(0, n - j));
          EXPECT_GE(cut.samples, least) << "n " << n << " j " << j;
          EXPECT_LE(cut.samples, least + 1) << "n " << n << " j " << j;
          ASSERT_LE(std::fabs(tc - tStar), double(step) / double(1 << n) + eps) << "n " << n << " j " << j;
        }
      }
    }
  }
  ASSERT_GT(brackets, 500);
  std::printf("[ figures  ] bisection on %d brackets (0.5 to 4 voxels): max |t - t*| / bound %.3f\n", brackets,
    worstRatio);
  for (int n = 0; n <= 12; ++n)
    std::printf("[ figures  ]   n = %2d: max |t - t*| %.3e voxel (bound for a 4-voxel bracket %.3e)\n", n,
      worstErr[n], 4.0 / (1 << n));
}

// On a ramp the field along the ray is linear, so the final linear solve is exact at
// every n: t = (iso - c - g.o) / (g.d) up to float rounding, in either direction.
TEST(Refinement, BisectionOnRampIsExact)
{
  const glm::ivec3 dims(32);
  const RampField ramp{ glm::normalize(glm::dvec3(0.3, 0.8, -0.5)), 2.0 };
  const std::vector<float> values = sampleGrid<float>(dims, ramp);
  const VolumeView<float> view(describe(values, dims));
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  double worst = 0.0;
  int brackets = 0;
  for (int i = 0; i < 300; ++i)
  {
    const glm::dvec3 d = randomUnit(rng);
    Ray ray;
    ray.origin = glm::vec3(glm::dvec3(15.5) + glm::dvec3(U(rng), U(rng), U(rng)) * 4.0 - 40.0 * d);
    ray.dir = glm::vec3(d);
    const double gd = glm::dot(ramp.g, glm::dvec3(ray.dir));
    if (std::fabs(gd) < 0.2)
      continue;
    const double iso = ramp(glm::dvec3(ray.at(40.0f))) + 4.0 * (U(rng) - 0.5) * gd;
    const double tStar = (iso - ramp.c - glm::dot(ramp.g, glm::dvec3(ray.origin))) / gd;
    const float ta = float(tStar - 3.0 * U(rng)), tb = float(tStar + 3.0 * U(rng));
    const float fa = view.sample(ray.at(ta)) - float(iso), fb = view.sample(ray.at(tb)) - float(iso);
    ASSERT_TRUE(containsIso(fa, fb, 0.0f));
    ++brackets;
    for (int n = 0; n <= 12; ++n)
    {
      TraversalCounters counters;
      const float t = refineBisection(view, ray, Bracket<float>{ ta, tb, fa, fb }, float(iso), n, counters);
      worst = std::fmax(worst, std::fabs(t - tStar));
    }
  }
  std::printf("[ figures  ] bisection on a ramp, %d brackets x n = 0..12: max |t - t*| %.3e voxel\n", brackets, worst);
  ASSERT_GT(brackets, 100);
  EXPECT_LT(worst, 1e-4);
}

// Appendix A.1: the root of the line through (ta, fa) and (tb, fb). Exact on a linear
// field whichever way it runs; an end that is a root is returned; the plateau fa == fb
// (== 0 inside a bracket; PAPER.md note 5) is defined to be hit at its entry, ta.
TEST(Refinement, LinearRoot)
{
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  double worst = 0.0;
  for (int i = 0; i < 1000; ++i)
  {
    const double ta = 100.0 * U(rng), tb = ta + 0.01 + 10.0 * U(rng), r = ta + (tb - ta) * U(rng);
    const double slope = (i % 2 ? 1.0 : -1.0) * (0.01 + 10.0 * U(rng));
    const float a = float(ta), b = float(tb);
    const float t = linearRoot(a, b, float(slope * (a - r)), float(slope * (b - r)));
    const double td = linearRoot(a, b, slope * (a - r), slope * (b - r));
    // Float inputs: the root is known to a few ulps of t (ulp(110) = 7.6e-6).
    EXPECT_NEAR(t, r, 4e-5) << ta << " " << tb << " " << r;
    EXPECT_NEAR(td, r, 2e-5);
    worst = std::fmax(worst, std::fabs(t - r));
  }
  std::printf("[ figures  ] linearRoot on linear fields: max error %.2e\n", worst);
  EXPECT_EQ(linearRoot(2.0f, 5.0f, 0.0f, 3.0f), 2.0f);
  EXPECT_EQ(linearRoot(2.0f, 5.0f, -3.0f, 0.0f), 5.0f);
  EXPECT_EQ(linearRoot(2.0f, 5.0f, 0.0f, 0.0f), 2.0f);
  EXPECT_EQ(linearRoot(2.0f, 5.0f, 0.0, 0.0), 2.0f);
  EXPECT_EQ(linearRoot(2.0f, 5.0f, -1.0f, 1.0f), 3.5f);
  EXPECT_EQ(linearRoot(2.0f, 5.0f, 1.0f, -1.0f), 3.5f);
}

// firstCubicRoot against cubics k (u - r1)(u - r2)(u - r3) with chosen roots, in float
// and double: the smallest root in [0, 1], or -1 when none is there. Roots are at least
// 0.1 apart and 0.01 from the ends, so each is simple and on one side of an end. The
// result is a float from a bisection to 2^-24 in u, so double input gives ~1e-7; float
// input rounds the values and the monomial coefficients formed from them (4.5 x 8 x
// max|g| at worst, max|g| <= sum |coeff|) by tens of FLT_EPSILON of sum |coeff|, moving a
// root by that over the slope |g'(r)|: the float tolerance is
// 1e-6 + 16 FLT_EPSILON sum |coeff| / |g'(r)| (measured: at most 3.1).
TEST(Refinement, FirstCubicRootOfKnownCubics)
{
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  int withRoot = 0, without = 0;
  double worstF = 0.0, worstD = 0.0, worstScaled = 0.0;
  for (int i = 0; i < 20000; ++i)
  {
    double r[3];
    for (;;)
    {
      for (double& x : r)
        x = -0.6 + 2.2 * U(rng);
      std::sort(r, r + 3);
      bool ok = r[1] - r[0] >= 0.1 && r[2] - r[1] >= 0.1;
      for (double x : r)
        ok = ok && std::fabs(x) >= 0.01 && std::fabs(x - 1.0) >= 0.01;
      if (ok)
        break;
    }
    const double k = (U(rng) < 0.5 ? -1.0 : 1.0) * (0.5 + 1.5 * U(rng));
    const double expected = firstInUnit({ r[0], r[1], r[2] });
    float gf[4];
    double gd[4];
    cubicValues(k, r[0], r[1], r[2], gf);
    cubicValues(k, r[0], r[1], r[2], gd);
    const float uf = firstCubicRoot(gf), ud = firstCubicRoot(gd);
    if (expected < 0.0)
    {
      ++without;
      EXPECT_EQ(uf, -1.0f);
      EXPECT_EQ(ud, -1.0f);
      continue;
    }
    ++withRoot;
    double slope = k, gmax = 0.0;
    for (double x : r)
      if (x != expected)
        slope *= expected - x;
    for (double g : gd)
      gmax = std::fmax(gmax, std::fabs(g));
    // |coefficients| of k (u^3 - (r1+r2+r3) u^2 + (r1r2+r2r3+r3r1) u - r1r2r3).
    const double coeffs = std::fabs(k) * (1.0 + std::fabs(r[0] + r[1] + r[2]) +
                                           std::fabs(r[0] * r[1] + r[1] * r[2] + r[2] * r[0]) +
                                           std::fabs(r[0] * r[1] * r[2]));
    const double tolF = 1e-6 + 16.0 * FLT_EPSILON * coeffs / std::fabs(slope);
    worstScaled = std::fmax(worstScaled, std::fabs(uf - expected) * std::fabs(slope) / (FLT_EPSILON * coeffs));
    ASSERT_NEAR(uf, expected, tolF) << "roots " << r[0] << " " << r[1] << " " << r[2] << " k " << k;
    ASSERT_NEAR(ud, expected, 1e-6) << "roots " << r[0] << " " << r[1] << " " << r[2] << " k " << k;
    worstF = std::fmax(worstF, std::fabs(uf - expected));
    worstD = std::fmax(worstD, std::fabs(ud - expected));
  }
  std::printf("[ figures  ] firstCubicRoot: %d cubics with a root in [0,1] (max error float %.2e, double %.2e), %d "
              "without\n",
    withRoot, worstF, worstD, without);
  std::printf("[ figures  ]   float: max |u - r| |g'(r)| / (FLT_EPSILON sum |coeff|) = %.1f (tolerance 16)\n",
    worstScaled);
  EXPECT_GT(withRoot, 5000);
  EXPECT_GT(without, 1000);
}

// The cases that defeat a sign test at the ends: two close roots inside (equal signs at
// u = 0 and 1), a near-tangency, an exact tangency, a triple root, a root at an end,
// complex roots, and lower-degree data.
TEST(Refinement, FirstCubicRootSpecialCases)
{
  auto both = [](auto&& check) {
    check(float{});
    check(double{});
  };
  both([](auto zero) {
    using Real = decltype(zero);
    const bool isFloat = sizeof(Real) == 4;
    Real g[4];
    // Two roots 0.02 apart inside the interval, the third outside: g(0), g(1) < 0.
    cubicValues(1.0, 0.40, 0.42, 3.0, g);
    EXPECT_NEAR(firstCubicRoot(g), 0.40, 1e-5);
    // A near-tangency: (u - 0.4)^2 (u - 2) <= 0 touches 0 at 0.4; shifted up by 1e-4 it
    // crosses first at u = 0.4 - s, s^2 (1.6 + s) = 1e-4 (s ~ 0.0079); shifted down, never.
    cubicValues(1.0, 0.4, 0.4, 2.0, g, 1e-4);
    double s = 0.0;
    for (int i = 0; i < 50; ++i)
      s = std::sqrt(1e-4 / (1.6 + s)); // a contraction: converges to double precision
    EXPECT_NEAR(firstCubicRoot(g), 0.4 - s, isFloat ? 1e-4 : 1e-6); // |g'| = 0.025 there
    cubicValues(1.0, 0.4, 0.4, 2.0, g, -1e-4);
    EXPECT_EQ(firstCubicRoot(g), -1.0f);
    // An exact tangency is a root of measure zero: rounding decides whether the extremum
    // is seen as touching. Either answer is acceptable; a root, if reported, is at 0.4.
    cubicValues(1.0, 0.4, 0.4, 2.0, g);
    const float tangent = firstCubicRoot(g);
    EXPECT_TRUE(tangent == -1.0f || std::fabs(tangent - 0.4) < 1e-3) << tangent;
    std::printf("[ figures  ] exact tangency at 0.4 (%s): %s %.6f\n", isFloat ? "float" : "double",
      tangent < 0.0f ? "missed," : "found at", tangent);
    // A triple root: the cubic is flat there, so float data locate it only to about
    // (1e-7)^(1/3) = 5e-3.
    cubicValues(1.0, 0.5, 0.5, 0.5, g);
    EXPECT_NEAR(firstCubicRoot(g), 0.5, isFloat ? 1e-2 : 1e-4);
    // A root at u = 0 is returned as 0; u = 1 as 1.
    cubicValues(2.0, 0.0, 1.7, -0.5, g);
    EXPECT_EQ(firstCubicRoot(g), 0.0f);
    cubicValues(2.0, 1.0, 1.7, -0.5, g);
    EXPECT_NEAR(firstCubicRoot(g), 1.0, 1e-6);
    // Roots outside [0, 1], and complex roots: none.
    cubicValues(1.0, -0.5, 1.5, 2.0, g);
    EXPECT_EQ(firstCubicRoot(g), -1.0f);
    for (int i = 0; i < 4; ++i)
    {
      const double u = i / 3.0;
      g[i] = Real((u * u - u + 0.5) * (u - 3.0)); // u^2 - u + 0.5 > 0
    }
    EXPECT_EQ(firstCubicRoot(g), -1.0f);
    // Lower degree: a quadratic with roots 0.3, 0.8; a line with root 0.625; constants.
    for (int i = 0; i < 4; ++i)
    {
      const double u = i / 3.0;
      g[i] = Real((u - 0.3) * (u - 0.8));
    }
    EXPECT_NEAR(firstCubicRoot(g), 0.3, 1e-6);
    for (int i = 0; i < 4; ++i)
      g[i] = Real(-5.0 + 8.0 * i / 3.0);
    EXPECT_NEAR(firstCubicRoot(g), 0.625, 1e-6);
    for (Real& x : g)
      x = Real(0.25);
    EXPECT_EQ(firstCubicRoot(g), -1.0f);
    // All zero: a plateau at the iso, hit where it is entered.
    for (Real& x : g)
      x = Real(0);
    EXPECT_EQ(firstCubicRoot(g), 0.0f);
  });
}

// cubicCannotReachZero, Exact mode's test that skips a cell's cubic: over random cells
// and segments whose ends lie on one side of the isovalue, the field sampled densely in
// double along the segment never reaches the isovalue where the test says it cannot; and
// the test does say so for most of the segments that stay on one side (what it saves).
TEST(Refinement, CubicRejectionNeverSkipsACrossing)
{
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  int sameSide = 0, bent = 0, rejected = 0, stayed = 0;
  for (int i = 0; i < 40000; ++i)
  {
    float c[8];
    double e[8];
    const double scale = i % 2 ? 1.0 : 1000.0; // magnitudes of float and int16 data
    for (int j = 0; j < 8; ++j)
      e[j] = c[j] = float(scale * (2.0 * U(rng) - 1.0));
    const float iso = float(scale * (U(rng) - 0.5));
    const glm::vec3 a(U(rng), U(rng), U(rng)), b(U(rng), U(rng), U(rng));
    const float g0 = trilinear(c, a) - iso, g3 = trilinear(c, a + (b - a)) - iso;
    if (!(g0 * g3 > 0.0f))
      continue;
    ++sameSide;
    bool crosses = false;
    for (int k = 1; k < 2000 && !crosses; ++k)
    {
      const glm::dvec3 p = glm::dvec3(a) + (k / 2000.0) * (glm::dvec3(b) - glm::dvec3(a));
      // The interpolant in double, from its corners (trilinear's float weights are fine).
      crosses = (trilinear(e, glm::vec3(p)) - double(iso)) * double(g0) <= 0.0;
    }
    const bool skip = cubicCannotReachZero(c, b - a, g0, g3, iso);
    bent += crosses;
    stayed += !crosses;
    rejected += skip;
    ASSERT_FALSE(skip && crosses) << "case " << i;
  }
  std::printf("[ figures  ] %d segments with both ends on one side: %d cross the isovalue inside, %d do not, "
              "%d of those skipped (%.0f %%)\n",
    sameSide, bent, stayed, rejected, 100.0 * rejected / std::max(stayed, 1));
  EXPECT_GT(bent, 100);
  EXPECT_GT(rejected, stayed / 2);
}

} // namespace pbvr::test
