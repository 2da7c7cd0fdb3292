// Ray/box intersection: the slab test's special cases by construction, and random rays
// against a brute-force answer (dense sampling of the ray with a point-in-box test).
#include "pbvr/Ray.h"
#include "pbvr/Renderer.h"

#include "TestFields.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

namespace pbvr
{
namespace
{

const glm::vec3 kLo(1.0f), kHi(3.0f);

Ray ray(glm::vec3 o, glm::vec3 d)
{
  Ray r;
  r.origin = o;
  r.dir = glm::normalize(d);
  return r;
}

void expectInterval(const Interval& in, float t0, float t1)
{
  ASSERT_FALSE(in.empty());
  EXPECT_FLOAT_EQ(in.t0, t0);
  EXPECT_FLOAT_EQ(in.t1, t1);
}

TEST(Ray, AxisParallelInsideAndOutsideTheSlabs)
{
  for (int a = 0; a < 3; ++a)
  {
    glm::vec3 o(2.0f), d(0.0f);
    o[a] = 0.0f;
    d[a] = 1.0f;
    expectInterval(intersectBox(ray(o, d), kLo, kHi, 0.0f, kFar), 1.0f, 3.0f);
    expectInterval(intersectBox(ray(o + 4.0f * d, -d), kLo, kHi, 0.0f, kFar), 1.0f, 3.0f);
    // Outside another axis' slab, on either side: a miss for every t.
    for (int b = 0; b < 3; ++b)
      if (b != a)
        for (float off : { 0.5f, 3.5f })
        {
          glm::vec3 q = o;
          q[b] = off;
          EXPECT_TRUE(intersectBox(ray(q, d), kLo, kHi, -kFar, kFar).empty());
        }
  }
}

TEST(Ray, RayInAFacePlaneHits)
{
  // Origin on the plane y = lo or y = hi, moving along x: the face is part of the box.
  for (float y : { 1.0f, 3.0f })
  {
    expectInterval(intersectBox(ray({ 0.0f, y, 2.0f }, { 1, 0, 0 }), kLo, kHi, 0.0f, kFar), 1.0f, 3.0f);
    // Along an edge (two coordinates on faces).
    expectInterval(intersectBox(ray({ 0.0f, y, 1.0f }, { 1, 0, 0 }), kLo, kHi, 0.0f, kFar), 1.0f, 3.0f);
  }
  // Just outside the face plane misses.
  EXPECT_TRUE(intersectBox(ray({ 0.0f, std::nextafter(1.0f, 0.0f), 2.0f }, { 1, 0, 0 }), kLo, kHi, 0.0f, kFar).empty());
  EXPECT_TRUE(intersectBox(ray({ 0.0f, std::nextafter(3.0f, 4.0f), 2.0f }, { 1, 0, 0 }), kLo, kHi, 0.0f, kFar).empty());
}

TEST(Ray, GrazingAnEdgeOrACornerIsAZeroLengthHit)
{
  // In the plane y = 2, through the edge x = 3, z = 1 at 45 degrees: outside before and after.
  const Ray e = ray({ 2.0f, 2.0f, 0.0f }, { 1, 0, 1 });
  const Interval ie = intersectBox(e, kLo, kHi, 0.0f, kFar);
  ASSERT_FALSE(ie.empty());
  EXPECT_EQ(ie.t0, ie.t1);
  EXPECT_NEAR(ie.t0, std::sqrt(2.0), 1e-6);
  // Through the corner (3, 3, 1) along the diagonal.
  const Ray c = ray({ 2.0f, 2.0f, 0.0f }, { 1, 1, 1 });
  const Interval ic = intersectBox(c, kLo, kHi, 0.0f, kFar);
  ASSERT_FALSE(ic.empty());
  EXPECT_EQ(ic.t0, ic.t1);
  EXPECT_NEAR(ic.t0, std::sqrt(3.0), 1e-6);
  // Shifted a little off the edge, away from the box: a miss.
  EXPECT_TRUE(intersectBox(ray({ 2.01f, 2.0f, 0.0f }, { 1, 0, 1 }), kLo, kHi, 0.0f, kFar).empty());
}

TEST(Ray, StartingInsideAndPointingAway)
{
  const Ray in = ray({ 2.0f, 2.0f, 2.0f }, { 1, 0, 0 });
  expectInterval(intersectBox(in, kLo, kHi, 0.0f, kFar), 0.0f, 1.0f);
  expectInterval(intersectBox(in, kLo, kHi, -kFar, kFar), -1.0f, 1.0f);
  // Behind the origin: missed for t >= 0, found when negative t is allowed.
  const Ray away = ray({ 4.0f, 2.0f, 2.0f }, { 1, 0, 0 });
  EXPECT_TRUE(intersectBox(away, kLo, kHi, 0.0f, kFar).empty());
  expectInterval(intersectBox(away, kLo, kHi, -10.0f, kFar), -3.0f, -1.0f);
}

TEST(Ray, TMinTMaxClipTheInterval)
{
  const Ray r = ray({ 0.0f, 2.0f, 2.0f }, { 1, 0, 0 });
  expectInterval(intersectBox(r, kLo, kHi, 1.5f, 2.5f), 1.5f, 2.5f);
  expectInterval(intersectBox(r, kLo, kHi, 0.0f, 2.0f), 1.0f, 2.0f);
  expectInterval(intersectBox(r, kLo, kHi, 2.0f, kFar), 2.0f, 3.0f);
  expectInterval(intersectBox(r, kLo, kHi, 0.0f, 1.0f), 1.0f, 1.0f); // touching the entry
  EXPECT_TRUE(intersectBox(r, kLo, kHi, 0.0f, 0.5f).empty());
  EXPECT_TRUE(intersectBox(r, kLo, kHi, 3.5f, kFar).empty());
  EXPECT_TRUE(intersectBox(r, kLo, kHi, 2.5f, 1.5f).empty()); // an empty request stays empty
  EXPECT_TRUE(Interval{}.empty());
  EXPECT_TRUE((Interval{ std::nanf(""), 1.0f }).empty());
}

// Brute force: first and last sample of [tMin, tMax] whose point lies in the box (in
// double, closed box). Returns false when no sample is inside.
bool sampledInterval(const Ray& r, glm::dvec3 lo, glm::dvec3 hi, double tMin, double tMax, int n, double& first,
  double& last)
{
  const glm::dvec3 o(r.origin), d(r.dir);
  bool any = false;
  for (int i = 0; i <= n; ++i)
  {
    const double t = tMin + (tMax - tMin) * double(i) / double(n);
    const glm::dvec3 p = o + t * d;
    if (p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z && p.z <= hi.z)
    {
      if (!any)
        first = t;
      last = t;
      any = true;
    }
  }
  return any;
}

TEST(Ray, RandomRaysMatchDenseSampling)
{
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f), pos(-4.0f, 8.0f), size(0.2f, 4.0f);
  std::uniform_int_distribution<int> pick(0, 7);
  const int kSamples = 20000;
  const double tMin = -15.0, tMax = 15.0, h = (tMax - tMin) / kSamples;
  int rays = 0, hits = 0, zeroComponents = 0, onFace = 0;
  double maxDev = 0.0;
  for (; rays < 3000; ++rays)
  {
    const glm::vec3 lo(pos(rng), pos(rng), pos(rng));
    const glm::vec3 hi = lo + glm::vec3(size(rng), size(rng), size(rng));
    glm::vec3 d(u(rng), u(rng), u(rng)), o(pos(rng), pos(rng), pos(rng));
    // Exactly zero direction components (one or two), and origins on a face plane of a
    // zero-component axis, so the "inside the slab for all t or for none" branch and its
    // boundary are exercised.
    const int mode = pick(rng);
    for (int a = 0; a < 3; ++a)
      if (mode & (1 << a) && mode != 7)
      {
        d[a] = 0.0f;
        ++zeroComponents;
        if (u(rng) > 0.0f)
        {
          o[a] = u(rng) > 0.0f ? lo[a] : hi[a];
          ++onFace;
        }
      }
    if (glm::length(d) < 1e-3f)
      d = glm::vec3(0.0f, 0.0f, 1.0f);
    const Ray r = ray(o, d);
    const Interval in = intersectBox(r, lo, hi, float(tMin), float(tMax));
    double first = 0.0, last = 0.0;
    if (sampledInterval(r, lo, hi, tMin, tMax, kSamples, first, last))
    {
      ++hits;
      ASSERT_FALSE(in.empty()) << "ray " << rays << " misses a box it was sampled inside";
      // The exact interval [a, b] satisfies a <= first < a + h and b - h < last <= b.
      const double tol = h + 1e-4;
      ASSERT_LE(in.t0, first + 1e-4) << "ray " << rays;
      ASSERT_GE(in.t0, first - tol) << "ray " << rays;
      ASSERT_GE(in.t1, last - 1e-4) << "ray " << rays;
      ASSERT_LE(in.t1, last + tol) << "ray " << rays;
      maxDev = std::max({ maxDev, first - in.t0, in.t1 - last });
    }
    else if (!in.empty())
    {
      // No sample inside: only an interval shorter than the sample spacing is possible,
      // and it must really touch the box.
      ASSERT_LE(in.t1 - in.t0, h + 1e-4) << "ray " << rays;
      const glm::dvec3 p = glm::dvec3(r.origin) + 0.5 * double(in.t0 + in.t1) * glm::dvec3(r.dir);
      for (int a = 0; a < 3; ++a)
      {
        ASSERT_GE(p[a], lo[a] - 1e-4) << "ray " << rays;
        ASSERT_LE(p[a], hi[a] + 1e-4) << "ray " << rays;
      }
    }
  }
  EXPECT_GT(hits, 300); // enough rays actually cross their box
  std::printf("[ ray/box ] %d random rays (%d hit, %d zero direction components, %d on a face plane), "
              "max gap to sampled interval %.3g (sample spacing %.3g)\n",
    rays, hits, zeroComponents, onFace, maxDev, h);
}

// A pixel's ray is made from makeCamera's linear forms, not by unprojecting its centre:
// it must still pass through the points of the near and far planes that project to the
// pixel's centre (unprojected here in double), at its span's ends. Perspective and
// parallel, a view off its axis (an asymmetric frustum), a sheared parallel view, and
// data far from the origin with anisotropic spacing.
TEST(Ray, PixelRaysPassThroughTheirPixelCentresOnTheNearAndFarPlanes)
{
  VolumeDesc vol;
  vol.dims = { 40, 30, 20 };
  vol.spacing = { 0.5f, 2.0f, 1.0f };
  struct Case
  {
    const char* name;
    bool parallel;
    glm::dvec3 origin;
    glm::dmat4 projection; // identity: lookAtRequest's own
  };
  glm::dmat4 shear(1.0);
  shear[2][0] = 0.3; // x += 0.3 z: an oblique parallel projection
  const Case cases[] = {
    { "perspective", false, glm::dvec3(0.0), glm::dmat4(1.0) },
    { "parallel", true, glm::dvec3(0.0), glm::dmat4(1.0) },
    { "perspective far from the origin", false, glm::dvec3(1e7, -3e6, 2e5), glm::dmat4(1.0) },
    { "off-axis frustum", false, glm::dvec3(0.0), glm::frustum(-0.02, 0.09, -0.05, 0.03, 0.1, 200.0) },
    { "sheared parallel", true, glm::dvec3(0.0), glm::ortho(-30.0, 30.0, -25.0, 25.0, 1.0, 300.0) * shear },
  };
  for (const Case& k : cases)
  {
    const glm::dvec3 target = k.origin + 0.5 * glm::dvec3(vol.dims - 1) * glm::dvec3(vol.spacing);
    FrameRequest r = test::lookAtRequest(vol, target + glm::dvec3(30.0, 20.0, 90.0), target, 37, 23, 0.0, k.parallel, k.origin);
    if (k.projection != glm::dmat4(1.0))
      r.worldToClip = k.projection * glm::lookAt(r.eyeWorld, target, glm::dvec3(0, 1, 0));
    FrameParams p;
    p.width = r.width;
    p.height = r.height;
    p.camera = cameraOf(r);
    const glm::dmat4 clipToIndex = glm::inverse(r.worldToClip * r.indexToWorld);
    double worst = 0.0;
    double tNearLo = 1e30, tNearHi = -1e30, depthRange = 0.0; // parallel views
    for (int y = 0; y < p.height; y += 2)
      for (int x = 0; x < p.width; x += 3)
      {
        const glm::dvec2 n((2.0 * x + 1.0) / p.width - 1.0, (2.0 * y + 1.0) / p.height - 1.0);
        auto onPlane = [&](double z) {
          const glm::dvec4 h = clipToIndex * glm::dvec4(n, z, 1.0);
          return glm::dvec3(h) / h.w;
        };
        const glm::dvec3 pn = onPlane(-1.0), pf = onPlane(1.0);
        const PixelRay pr = viewRay(p, x, y);
        ASSERT_NEAR(glm::length(glm::dvec3(pr.ray.dir)), 1.0, 1e-6) << k.name;
        ASSERT_FALSE(pr.span.empty()) << k.name;
        const double scale = glm::length(pf - pn);
        const glm::dvec3 o(pr.ray.origin), d(pr.ray.dir);
        // The ray's line passes pn (pf is checked at the span's end below)...
        const double offLine = glm::length(glm::cross(pn - o, d)) / scale;
        // ...and its span starts at pn, in front of the ray's origin: every near plane here
        // lies in front of the eye, and a parallel ray starts on the camera plane, which
        // is parallel to the near plane even where anisotropic spacing or a shear turns
        // both away from square to the rays. So no pixel loses the depth between them.
        const double errNear = glm::length(glm::dvec3(pr.ray.at(pr.span.t0)) - pn) / scale;
        const double errFar = glm::length(glm::dvec3(pr.ray.at(pr.span.t1)) - pf) / scale;
        worst = std::max({ worst, offLine, errNear, errFar });
        EXPECT_LT(offLine, 1e-5) << k.name << " pixel " << x << "," << y;
        EXPECT_LT(errNear, 1e-5) << k.name << " pixel " << x << "," << y;
        EXPECT_LT(errFar, 1e-5) << k.name << " pixel " << x << "," << y;
        EXPECT_GT(pr.span.t0, 0.0f) << k.name << " pixel " << x << "," << y;
        // A parallel ray's t is its depth from the camera plane (the fronts and the
        // reprojection take it so): the same near-plane depth over the whole screen.
        if (k.parallel)
        {
          EXPECT_NEAR(depthAlongRays(p.camera, pr.ray.at(pr.span.t0)), pr.span.t0, 1e-5 * scale) << k.name;
          tNearLo = std::min(tNearLo, double(pr.span.t0));
          tNearHi = std::max(tNearHi, double(pr.span.t0));
          depthRange = scale;
        }
      }
    // Within the float rounding of origins some hundred voxels out.
    if (k.parallel)
      EXPECT_NEAR(tNearLo, tNearHi, 1e-6 * depthRange) << k.name;
    std::printf("[ rays ] %s: the span's ends within %.2g of the depth range from the planes' points\n", k.name, worst);
  }
}

} // namespace
} // namespace pbvr
