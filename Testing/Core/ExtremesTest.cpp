// The core at the extremes (issue 6): spacings of 1e-6 and 1e6, 1:1000 anisotropy,
// flipping and rotating direction matrices, data far from the origin, degenerate
// dimensions, isovalues at and beyond the data's range, plateaus, constant volumes,
// NaN and +-Inf voxels, rays along axes, faces and edges, cameras inside and on the box,
// clipping planes through the volume, huge and zero camera turns, resizing, 1x1 and
// 4096x4096 images, volumes of more than 2^31 voxels, allocation failure, and the type
// extremes (uint8 at 255.5, negative int16 isovalues, double values near 1e300).
// Each test states its expected result against an analytic answer or a reference render.
#include "FrameChecks.h"
#include "TestFields.h"

#include <gtest/gtest.h>

#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

using namespace pbvr;
using pbvr::test::Frame;
using pbvr::test::frameViolations;
using pbvr::test::renderOnce;
using pbvr::test::refinedBracket;
using pbvr::test::renderWith;

namespace
{

struct HitDiff
{
  int mismatch = 0, both = 0;
  double maxDt = 0.0;
};

HitDiff compareHits(const Frame& a, const Frame& b)
{
  HitDiff d;
  for (size_t i = 0; i < a.t.size(); ++i)
  {
    if (a.hit(i) != b.hit(i))
      ++d.mismatch;
    else if (a.hit(i))
    {
      ++d.both;
      d.maxDt = std::max(d.maxDt, std::abs(double(a.t[i]) - double(b.t[i])));
    }
  }
  return d;
}

/// A pixel's ray in double, formed from the request as the core forms it (index space,
/// from the eye or the camera plane), with its visible span clipped to the box: the
/// reference for the analytic checks.
struct RefRay
{
  glm::dvec3 o, d;
  double t0 = 0.0, t1 = -1.0; ///< visible span in the box; empty when t0 > t1
};

RefRay refRay(const FrameRequest& r, glm::ivec3 dims, int x, int y)
{
  const glm::dmat4 toIndex = glm::inverse(r.worldToClip * r.indexToWorld);
  auto unproject = [&](double nx, double ny, double nz) {
    const glm::dvec4 h = toIndex * glm::dvec4(nx, ny, nz, 1.0);
    return glm::dvec3(h) / h.w;
  };
  const double nx = 2.0 * (x + 0.5) / r.width - 1.0, ny = 2.0 * (y + 0.5) / r.height - 1.0;
  const glm::dvec3 pn = unproject(nx, ny, -1.0), pf = unproject(nx, ny, 1.0);
  RefRay q;
  q.d = glm::normalize(pf - pn);
  const glm::dvec3 eye = glm::dvec3(glm::inverse(r.indexToWorld) * glm::dvec4(r.eyeWorld, 1.0));
  // A parallel ray starts on the camera plane: through the eye, parallel to the near plane
  // (whose normal is clip row w + z).
  const glm::dmat4 rows = glm::transpose(r.worldToClip * r.indexToWorld);
  const glm::dvec3 nearNormal(rows[3] + rows[2]);
  q.o = r.parallel ? pn - glm::dot(pn - eye, nearNormal) / glm::dot(q.d, nearNormal) * q.d : eye;
  q.t0 = std::max(0.0, glm::dot(pn - q.o, q.d));
  q.t1 = glm::dot(pf - q.o, q.d);
  for (int a = 0; a < 3; ++a)
  {
    const double hi = double(dims[a] - 1);
    if (q.d[a] == 0.0)
    {
      if (q.o[a] < 0.0 || q.o[a] > hi)
        q.t1 = -1.0, q.t0 = 0.0;
      continue;
    }
    double ta = (0.0 - q.o[a]) / q.d[a], tb = (hi - q.o[a]) / q.d[a];
    if (ta > tb)
      std::swap(ta, tb);
    q.t0 = std::max(q.t0, ta);
    q.t1 = std::min(q.t1, tb);
  }
  return q;
}

/// Pixels of `f` against the sphere |p - c| = R in index space: the first root in the
/// visible span. Disagreements of hit/miss are counted; depth errors are taken where the
/// ray meets the surface at a cosine above 0.3 and the root is not at a span end.
struct SphereCheck
{
  int expectedHits = 0, disagree = 0, compared = 0;
  double maxErr = 0.0;
};

SphereCheck checkSphere(const FrameRequest& r, const Frame& f, glm::ivec3 dims, glm::dvec3 c, double R)
{
  SphereCheck s;
  for (int y = 0; y < r.height; ++y)
    for (int x = 0; x < r.width; ++x)
    {
      const RefRay q = refRay(r, dims, x, y);
      const size_t i = size_t(y) * r.width + x;
      double root = -1.0;
      if (q.t0 <= q.t1)
      {
        const glm::dvec3 oc = q.o - c;
        const double b = glm::dot(oc, q.d), cc = glm::dot(oc, oc) - R * R, disc = b * b - cc;
        if (disc >= 0.0)
        {
          const double r0 = -b - std::sqrt(disc), r1 = -b + std::sqrt(disc);
          if (r0 >= q.t0 && r0 <= q.t1)
            root = r0;
          else if (r1 >= q.t0 && r1 <= q.t1)
            root = r1;
        }
      }
      const bool expected = root >= 0.0;
      s.expectedHits += expected;
      if (expected != f.hit(i))
      {
        ++s.disagree;
        continue;
      }
      if (!expected)
        continue;
      const glm::dvec3 p = q.o + root * q.d;
      const double cosine = std::abs(glm::dot(glm::normalize(p - c), q.d));
      if (cosine > 0.3 && root - q.t0 > 0.5 && q.t1 - root > 0.5)
      {
        ++s.compared;
        s.maxErr = std::max(s.maxErr, std::abs(double(f.t[i]) - root));
      }
    }
  return s;
}

/// The distance field of a sphere of radius R about the centre of an n^3 volume.
struct SphereScene
{
  int n;
  double radius;
  glm::ivec3 dims;
  glm::dvec3 centre;
  std::vector<float> data;
  VolumeDesc vol;

  explicit SphereScene(int n_ = 40, double R = 14.0)
    : n(n_)
    , radius(R)
    , dims(n_)
    , centre(0.5 * (n_ - 1))
    , data(test::sampleGrid<float>(dims, test::SphereField{ centre }))
    , vol(test::describe(data, dims))
  {
  }

  FrameRequest request(double degrees, int size = 48, double dist = 120.0) const
  {
    return test::lookAtRequest(vol, test::orbitEye(centre, dist, degrees), centre, size, size, radius);
  }
};

/// Unlit white surface lit by one headlight: the colour is 255 |n . l| (Lambert), so the
/// image shows the normal.
void lambertOnly(FrameRequest& r)
{
  r.shading.ambient = 0.0f;
  r.shading.diffuse = 1.0f;
  r.shading.specular = 0.0f;
  r.shading.color = glm::vec3(1.0f);
}

} // namespace

// ---------------------------------------------------------------------------------------
// Spacing, anisotropy, direction matrices, origin

TEST(Extremes, Spacing1eMinus6And1e6GiveTheSameHitsInVoxelsAsSpacing1)
{
  // Expected: index-space t, hit mask and shading do not depend on a uniform spacing:
  // the camera scaled with the data sees the same picture (t within 1e-3 voxel, at most
  // 2 silhouette pixels and 2 colour levels apart), over a full and 4 predicted frames.
  SphereScene ref;
  for (double s : { 1e-6, 1e6 })
  {
    SphereScene scaled;
    scaled.vol.spacing = glm::vec3(float(s));
    CpuRenderer cpuA, cpuB;
    VolumeBricks bricksA, bricksB;
    View viewA, viewB;
    for (int f = 0; f < 5; ++f)
    {
      const double deg = 20.0 + f;
      const FrameRequest ra = ref.request(deg);
      FrameRequest rb = test::lookAtRequest(scaled.vol, test::orbitEye(ref.centre, 120.0, deg) * s, ref.centre * s,
        48, 48, ref.radius);
      rb.isovalue = ref.radius; // the field is in voxels in both
      const Frame a = renderWith(cpuA, bricksA, viewA, ra), b = renderWith(cpuB, bricksB, viewB, rb);
      ASSERT_EQ(b.status, Status::Ok) << "spacing " << s;
      EXPECT_EQ(frameViolations(b), 0) << "spacing " << s;
      EXPECT_EQ(a.stats.kind, b.stats.kind) << "spacing " << s << " frame " << f;
      const HitDiff d = compareHits(a, b);
      int colour = 0;
      for (size_t i = 0; i < a.rgba.size(); ++i)
        colour = std::max(colour, std::abs(int(a.rgba[i]) - int(b.rgba[i])));
      if (f == 0 || f == 4)
        std::printf("spacing %g frame %d (%s): %d hits in both, %d mismatched, max |dt| %.2e voxel, colour %d\n", s,
          f, toString(b.stats.kind), d.both, d.mismatch, d.maxDt, colour);
      EXPECT_GT(d.both, 300);
      EXPECT_LE(d.mismatch, 2);
      EXPECT_LT(d.maxDt, 1e-3);
      EXPECT_LE(colour, 2);
    }
  }
}

namespace
{

/// A plane field f = n . x in world space sampled on a grid whose index -> world is
/// `indexToWorld`: f is linear in index space, so its trilinear interpolant and every
/// hit are exact, and the world normal is n everywhere.
struct PlaneScene
{
  glm::ivec3 dims{ 24 };
  glm::dmat4 indexToWorld;
  glm::dvec3 normal;
  std::vector<float> data;
  VolumeDesc vol;
  glm::dvec3 centreWorld;
  double iso;

  PlaneScene(const glm::dmat4& m, glm::vec3 spacing, glm::dvec3 n)
    : indexToWorld(m)
    , normal(glm::normalize(n))
  {
    // Sampled relative to the world centre: values stay small however far the data is.
    centreWorld = glm::dvec3(m * glm::dvec4(glm::dvec3(dims - 1) * 0.5, 1.0));
    data = test::sampleGrid<float>(
      dims, [&](glm::dvec3 p) { return glm::dot(normal, glm::dvec3(m * glm::dvec4(p, 1.0)) - centreWorld); });
    vol = test::describe(data, dims, spacing);
    iso = 0.37; // near, not on, the centre
  }

  FrameRequest request(glm::dvec3 viewDir, int size = 48) const
  {
    // Framed by the box's shortest world extent: a 1:1000 box is a needle whose middle
    // fills the image (its ends are cut by the near and far planes).
    double shortest = 1e300;
    for (int a = 0; a < 3; ++a)
      shortest = std::min(shortest, (dims[a] - 1) * glm::length(glm::dvec3(indexToWorld[a])));
    const double dist = 3.0 * std::sqrt(3.0) * shortest;
    FrameRequest r = test::lookAtRequest(vol, centreWorld + dist * glm::normalize(viewDir), centreWorld, size, size, iso);
    r.indexToWorld = indexToWorld;
    lambertOnly(r);
    return r;
  }
};

glm::dmat4 rotation(double degrees, glm::dvec3 axis)
{
  return glm::rotate(glm::dmat4(1.0), glm::radians(degrees), glm::normalize(axis));
}

} // namespace

TEST(Extremes, AnisotropyFlipsRotationsAndNegativeSpacingHitAndShadeTheWorldPlane)
{
  // Expected, for each index -> world (1:1000 anisotropy both ways, direction matrices
  // that flip one or two axes, an oblique rotation with mixed spacing, negative spacing,
  // and the rotation at origin 1e7): every pixel whose ray meets the world plane inside
  // the box hits it at the analytic t (relative error 1e-4), no other pixel hits, and
  // away from the box faces (clamped differences) the Lambert colour is 255 |n . l| to
  // within 3 levels: the normal is mapped to world space correctly.
  struct Case
  {
    const char* what;
    glm::dmat4 m;
    glm::vec3 spacing;
  };
  const glm::dmat4 I(1.0);
  const Case cases[] = {
    { "identity", I, glm::vec3(1.0f) },
    { "anisotropic 1:1:1000", glm::scale(I, glm::dvec3(1, 1, 1000)), glm::vec3(1, 1, 1000) },
    { "anisotropic 1000:1:1", glm::scale(I, glm::dvec3(1000, 1, 1)), glm::vec3(1000, 1, 1) },
    { "direction flips x", glm::scale(I, glm::dvec3(-1, 1, 1)), glm::vec3(1.0f) },
    { "direction flips x and z", glm::scale(I, glm::dvec3(-1, 1, -1)), glm::vec3(1.0f) },
    { "oblique rotation, spacing 0.5 2 1", rotation(37.0, { 1, 2, 3 }) * glm::scale(I, glm::dvec3(0.5, 2, 1)),
      glm::vec3(0.5f, 2.0f, 1.0f) },
    { "negative spacing -1 1 1", glm::scale(I, glm::dvec3(-1, 1, 1)), glm::vec3(-1.0f, 1.0f, 1.0f) },
    { "rotation at origin 1e7", glm::translate(I, glm::dvec3(1e7, -1e7, 1e7)) * rotation(-50.0, { 0, 1, 1 }),
      glm::vec3(1.0f) },
  };
  const glm::dvec3 normals[] = { { 1, 2, 3 }, { 0.3, -1, 0.2 } };
  const glm::dvec3 views[] = { { 0.4, 0.5, 1.0 }, { -1.0, 0.2, -0.3 } };
  for (const Case& c : cases)
    for (const glm::dvec3& n : normals)
      for (const glm::dvec3& v : views)
      {
        const PlaneScene s(c.m, c.spacing, n);
        const FrameRequest r = s.request(v);
        const Frame f = renderOnce(r);
        ASSERT_EQ(f.status, Status::Ok) << c.what;
        EXPECT_EQ(frameViolations(f), 0) << c.what;
        // World plane along the pixel ray: f(index p) = n . (M p) - n . centre is linear in p.
        const glm::dvec3 gIndex = glm::transpose(glm::dmat3(c.m)) * s.normal;
        const double f0 = glm::dot(s.normal, glm::dvec3(c.m[3]) - s.centreWorld);
        int expected = 0, disagree = 0, shadeChecked = 0, hits = 0;
        double maxRel = 0.0;
        int maxColour = 0;
        for (int y = 0; y < r.height; ++y)
          for (int x = 0; x < r.width; ++x)
          {
            const size_t i = size_t(y) * r.width + x;
            const RefRay q = refRay(r, s.dims, x, y);
            const double denom = glm::dot(gIndex, q.d);
            const double root = denom != 0.0 ? (s.iso - f0 - glm::dot(gIndex, q.o)) / denom : -1.0;
            // A root within rounding of a span end may fall either way.
            const double tol = 1e-4 * (1.0 + std::abs(root));
            const bool inside = q.t0 <= q.t1 && root >= q.t0 - tol && root <= q.t1 + tol;
            const bool clear = q.t0 <= q.t1 && root > q.t0 + tol && root < q.t1 - tol;
            hits += f.hit(i);
            if (!inside || !clear)
            {
              if (!inside && f.hit(i))
                ++disagree;
              continue;
            }
            ++expected;
            if (!f.hit(i))
            {
              ++disagree;
              continue;
            }
            maxRel = std::max(maxRel, std::abs(double(f.t[i]) - root) / (1.0 + root));
            const glm::dvec3 p = q.o + root * q.d;
            bool interior = true;
            for (int a = 0; a < 3; ++a)
              interior = interior && p[a] > 1.01 && p[a] < s.dims[a] - 2.01;
            if (!interior)
              continue;
            // Lambert with the light l on the side the eye sees: the normal turned toward
            // this pixel's eye direction v, then 255 max(0, n . l).
            const glm::dvec3 v = -glm::normalize(glm::dmat3(c.m) * q.d);
            const glm::dvec3 nSeen = glm::dot(s.normal, v) < 0.0 ? -s.normal : s.normal;
            const double lambert = std::max(0.0, glm::dot(nSeen, glm::dvec3(r.shading.lights[0].direction)));
            ++shadeChecked;
            maxColour = std::max(maxColour, std::abs(int(f.rgba[4 * i]) - int(255.0 * lambert + 0.5)));
          }
        std::printf("%-34s n=(%g,%g,%g) view=(%g,%g,%g): %d hits, %d expected, %d disagree, max rel dt %.1e, "
                    "%d shaded, max colour error %d\n",
          c.what, n.x, n.y, n.z, v.x, v.y, v.z, hits, expected, disagree, maxRel, shadeChecked, maxColour);
        EXPECT_GT(expected, 40) << c.what;
        EXPECT_EQ(disagree, 0) << c.what;
        EXPECT_LT(maxRel, 1e-4) << c.what;
        EXPECT_GT(shadeChecked, 20) << c.what;
        EXPECT_LE(maxColour, 3) << c.what;
      }
}

TEST(Extremes, DataAtOrigin1e7MatchesTheSameDataAtOrigin0OverAnOrbit)
{
  // Expected: with the camera moved with the data, a 12-frame orbit (full, predicted and
  // periodic frames) at origin (1e7, 1e7, -1e7) gives each frame's t within 1e-3 voxel of
  // the same orbit at origin 0 and at most 2 silhouette pixels apart: no shimmer, no shift.
  const SphereScene s;
  const glm::dvec3 origin(1e7, 1e7, -1e7);
  CpuRenderer cpuA, cpuB;
  VolumeBricks bricksA, bricksB;
  View viewA, viewB;
  double worst = 0.0;
  int worstMismatch = 0, predicted = 0;
  for (int f = 0; f < 12; ++f)
  {
    const glm::dvec3 eye = test::orbitEye(s.centre, 120.0, 10.0 + 1.5 * f);
    const FrameRequest ra = test::lookAtRequest(s.vol, eye, s.centre, 48, 48, s.radius);
    const FrameRequest rb =
      test::lookAtRequest(s.vol, eye + origin, s.centre + origin, 48, 48, s.radius, false, origin);
    const Frame a = renderWith(cpuA, bricksA, viewA, ra), b = renderWith(cpuB, bricksB, viewB, rb);
    ASSERT_EQ(b.status, Status::Ok);
    EXPECT_EQ(frameViolations(b), 0);
    EXPECT_EQ(a.stats.kind, b.stats.kind) << "frame " << f;
    predicted += b.stats.kind == FrameKind::Predicted;
    const HitDiff d = compareHits(a, b);
    worst = std::max(worst, d.maxDt);
    worstMismatch = std::max(worstMismatch, d.mismatch);
    float dz = 0.0f;
    for (size_t i = 0; i < a.depth.size(); ++i)
      dz = std::max(dz, std::abs(a.depth[i] - b.depth[i]));
    EXPECT_LT(dz, 1e-5f) << "frame " << f;
  }
  std::printf("origin 1e7 vs 0, 12 frames (%d predicted): worst max |dt| %.2e voxel, worst mismatch %d pixels\n",
    predicted, worst, worstMismatch);
  EXPECT_GE(predicted, 8);
  EXPECT_LT(worst, 1e-3);
  EXPECT_LE(worstMismatch, 2);
}

// ---------------------------------------------------------------------------------------
// Degenerate dimensions

TEST(Extremes, DegenerateDimensionsRenderValidFrames)
{
  // Expected: a single voxel, N x 1 x 1 and 1 x N x N volumes render valid frames over
  // full and predicted frames without crashing. A volume of no thickness has no surface
  // of positive area unless its plane lies exactly at the isovalue: a ramp on the plane
  // gives (almost) no hits (<= 2 % of the pixels, an isoline), while a plane of voxels equal
  // to the isovalue is hit at its entry, every pixel whose ray crosses the plane's
  // rectangle. 2 x 2 x 2 (one cell) with a ramp in x hits the plane x = 0.5 exactly.
  struct Case
  {
    const char* what;
    glm::ivec3 dims;
    bool plateau; // every voxel equals the isovalue
  };
  const Case cases[] = {
    { "1x1x1", { 1, 1, 1 }, false },
    { "1x1x1 at iso", { 1, 1, 1 }, true },
    { "16x1x1", { 16, 1, 1 }, false },
    { "1x16x16 ramp", { 1, 16, 16 }, false },
    { "1x16x16 at iso", { 1, 16, 16 }, true },
    { "2x2x2", { 2, 2, 2 }, false },
  };
  for (const Case& c : cases)
  {
    const std::vector<float> data =
      test::sampleGrid<float>(c.dims, [&](glm::dvec3 p) { return c.plateau ? 0.5 : (p.x + p.y) / 16.0 + 0.03; });
    const VolumeDesc vol = test::describe(data, c.dims);
    const glm::dvec3 centre = 0.5 * glm::dvec3(c.dims - 1);
    CpuRenderer cpu;
    VolumeBricks bricks;
    View view;
    for (int f = 0; f < 4; ++f)
    {
      // Looking along -x (the 1 x N x N plane face on), then turning a little.
      const double a = glm::radians(3.0 * f);
      const glm::dvec3 eye = centre + 40.0 * glm::dvec3(std::cos(a), 0.1 * std::sin(a), std::sin(a));
      const FrameRequest r = test::lookAtRequest(vol, eye, centre, 40, 40, 0.5);
      const Frame fr = renderWith(cpu, bricks, view, r);
      ASSERT_EQ(fr.status, Status::Ok) << c.what;
      EXPECT_EQ(frameViolations(fr), 0) << c.what << " frame " << f;
      int expected = 0, disagree = 0;
      double maxErr = 0.0;
      for (int y = 0; y < r.height; ++y)
        for (int x = 0; x < r.width; ++x)
        {
          const size_t i = size_t(y) * r.width + x;
          const RefRay q = refRay(r, c.dims, x, y);
          if (std::string(c.what) == "2x2x2")
          {
            // Field (x + y)/16 + 0.03 = 0.5 on the plane x + y = 7.52: outside the one cell.
            disagree += fr.hit(i);
            continue;
          }
          if (c.plateau && c.dims.y > 1)
          {
            // A ray that crosses the rectangle clearly inside it is hit where it meets it.
            const bool clearly = q.t0 <= q.t1 && std::abs(q.o.y + q.t0 * q.d.y - centre.y) < 7.0 &&
              std::abs(q.o.z + q.t0 * q.d.z - centre.z) < 7.0;
            if (clearly)
            {
              ++expected;
              if (!fr.hit(i))
                ++disagree;
              else
                maxErr = std::max(maxErr, std::abs(double(fr.t[i]) - q.t0));
            }
            continue;
          }
        }
      if (c.plateau && c.dims.y > 1)
      {
        EXPECT_GT(expected, 100) << c.what;
        EXPECT_EQ(disagree, 0) << c.what << " frame " << f;
        EXPECT_LT(maxErr, 1e-3) << c.what;
      }
      else if (!c.plateau)
        EXPECT_LE(fr.hits(), 40 * 40 / 50) << c.what << " frame " << f;
      else
        EXPECT_LE(fr.hits(), 1) << c.what; // a point: at most the one ray through it
      if (std::string(c.what) == "2x2x2")
        EXPECT_EQ(disagree, 0);
    }
  }
  // One cell with a surface: f = x on 2 x 2 x 2, iso 0.5, seen along -x: hit at x = 0.5.
  const glm::ivec3 d2(2);
  const std::vector<float> ramp = test::sampleGrid<float>(d2, [](glm::dvec3 p) { return p.x; });
  const VolumeDesc v2 = test::describe(ramp, d2);
  const FrameRequest r = test::lookAtRequest(v2, { 4.0, 0.6, 0.7 }, { 0.5, 0.5, 0.5 }, 32, 32, 0.5);
  const Frame f = renderOnce(r);
  ASSERT_EQ(f.status, Status::Ok);
  int expected = 0, disagree = 0;
  double maxErr = 0.0;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x)
    {
      const RefRay q = refRay(r, d2, x, y);
      const double root = (0.5 - q.o.x) / q.d.x;
      const bool clear = q.t0 + 1e-4 < root && root < q.t1 - 1e-4;
      if (!clear)
        continue;
      ++expected;
      const size_t i = size_t(y) * 32 + x;
      if (!f.hit(i))
        ++disagree;
      else
        maxErr = std::max(maxErr, std::abs(double(f.t[i]) - root));
    }
  std::printf("2x2x2 ramp: %d rays cross the plane, %d disagree, max |dt| %.2e\n", expected, disagree, maxErr);
  EXPECT_GT(expected, 10);
  EXPECT_EQ(disagree, 0);
  EXPECT_LT(maxErr, 1e-4);
}

// ---------------------------------------------------------------------------------------
// Isovalues at the range, plateaus, constant volumes

TEST(Extremes, IsovalueAtTheMinimumTheMaximumAndOnAPlateau)
{
  // f = clamp(x, 10, 50) on 64 x 24 x 24: plateaus at the minimum (x <= 10) and the
  // maximum (x >= 50). Seen along the x axis from either side, by full and by predicted
  // frames. Expected (t within refinedBracket, the sparse bracket's refinement bound, for
  // predicted frames and 1e-3 for full ones):
  //  - iso = min (10), seen from +x: the surface is the plateau's face x = 10;
  //    from -x the ray enters the volume on the plateau: hit at the box entry x = 0;
  //  - iso = max (50): from -x, x = 50; from +x, the box entry x = 63;
  //  - iso 30 (inside the ramp): x = 30 from both sides.
  const glm::ivec3 dims(64, 24, 24);
  const std::vector<float> data =
    test::sampleGrid<float>(dims, [](glm::dvec3 p) { return std::min(std::max(p.x, 10.0), 50.0); });
  const VolumeDesc vol = test::describe(data, dims);
  const glm::dvec3 centre(31.5, 11.5, 11.5);
  struct Case
  {
    double iso, side, expectedX;
  };
  const Case cases[] = { { 10, +1, 10 }, { 10, -1, 0 }, { 50, -1, 50 }, { 50, +1, 63 }, { 30, +1, 30 }, { 30, -1, 30 } };
  for (const Case& c : cases)
  {
    CpuRenderer cpu;
    VolumeBricks bricks;
    View view;
    for (int f = 0; f < 4; ++f)
    {
      const double a = glm::radians(1.0 * f);
      const glm::dvec3 eye = centre + 150.0 * glm::dvec3(c.side * std::cos(a), 0.05, std::sin(a));
      const FrameRequest r = test::lookAtRequest(vol, eye, centre, 40, 40, c.iso);
      const Frame fr = renderWith(cpu, bricks, view, r);
      ASSERT_EQ(fr.status, Status::Ok);
      EXPECT_EQ(frameViolations(fr), 0);
      const double tol = fr.stats.kind == FrameKind::Predicted ? refinedBracket(r.settings) : 1e-3;
      int expected = 0, disagree = 0;
      double maxErr = 0.0;
      for (int y = 0; y < 40; ++y)
        for (int x = 0; x < 40; ++x)
        {
          const RefRay q = refRay(r, dims, x, y);
          if (!(q.t0 + 0.5 < q.t1))
            continue;
          const double root = (c.expectedX - q.o.x) / q.d.x;
          // The expected point must lie inside the box's cross-section, clear of its edges.
          const glm::dvec3 p = q.o + root * q.d;
          if (!(p.y > 0.5 && p.y < dims.y - 1.5 && p.z > 0.5 && p.z < dims.z - 1.5))
            continue;
          ++expected;
          const size_t i = size_t(y) * 40 + x;
          if (!fr.hit(i))
            ++disagree;
          else
            maxErr = std::max(maxErr, std::abs(double(fr.t[i]) - root));
        }
      if (f == 0 || f == 3)
        std::printf("iso %g from %s (%s): %d expected hits, %d disagree, max |dt| %.3f voxel\n", c.iso,
          c.side > 0 ? "+x" : "-x", toString(fr.stats.kind), expected, disagree, maxErr);
      EXPECT_GT(expected, 60);
      EXPECT_EQ(disagree, 0) << "iso " << c.iso << " side " << c.side << " frame " << f;
      EXPECT_LT(maxErr, tol) << "iso " << c.iso << " side " << c.side << " frame " << f;
    }
  }
}

TEST(Extremes, IsovalueOutsideTheRangeAndConstantVolumes)
{
  // Expected: an isovalue below the minimum or above the maximum gives no hit in any
  // frame kind, and sparse and local traversal take no sample (every brick is skipped);
  // a constant volume gives no hit at another value, and at its own value is hit where
  // each ray enters the box (the plateau rule), to 1e-3 voxel in full frames and
  // refinedBracket in predicted ones.
  const SphereScene s(32, 10.0);
  float lo = s.data[0], hi = s.data[0];
  for (float v : s.data)
    lo = std::min(lo, v), hi = std::max(hi, v);
  for (double iso : { double(lo) - 1.0, double(lo) - 1e-3, double(hi) + 1e-3, 1e30, -1e30 })
  {
    CpuRenderer cpu;
    VolumeBricks bricks;
    View view;
    for (int f = 0; f < 4; ++f)
    {
      FrameRequest r = s.request(3.0 * f, 40);
      r.isovalue = iso;
      const Frame fr = renderWith(cpu, bricks, view, r);
      ASSERT_EQ(fr.status, Status::Ok);
      EXPECT_EQ(frameViolations(fr), 0);
      EXPECT_EQ(fr.hits(), 0) << "iso " << iso;
      if (fr.stats.kind == FrameKind::Predicted)
        EXPECT_EQ(fr.stats.samples, 0u) << "iso " << iso;
    }
  }
  const glm::ivec3 dims(20, 16, 12);
  for (double value : { 0.0, 7.25, -3e5 })
  {
    const std::vector<float> data(size_t(dims.x) * dims.y * dims.z, float(value));
    const VolumeDesc vol = test::describe(data, dims);
    const glm::dvec3 centre = 0.5 * glm::dvec3(dims - 1);
    for (double iso : { value, value + 0.5 })
    {
      CpuRenderer cpu;
      VolumeBricks bricks;
      View view;
      for (int f = 0; f < 4; ++f)
      {
        const FrameRequest r = test::lookAtRequest(vol, test::orbitEye(centre, 60.0, 25.0 + f), centre, 40, 40, iso);
        const Frame fr = renderWith(cpu, bricks, view, r);
        ASSERT_EQ(fr.status, Status::Ok);
        EXPECT_EQ(frameViolations(fr), 0);
        const double tol = fr.stats.kind == FrameKind::Predicted ? refinedBracket(r.settings) : 1e-3;
        int inBox = 0, disagree = 0;
        double maxErr = 0.0;
        for (int y = 0; y < 40; ++y)
          for (int x = 0; x < 40; ++x)
          {
            const RefRay q = refRay(r, dims, x, y);
            const size_t i = size_t(y) * 40 + x;
            const bool clear = q.t0 + 1e-3 < q.t1;
            if (iso != value)
            {
              disagree += fr.hit(i);
              continue;
            }
            if (!clear)
              continue;
            ++inBox;
            if (!fr.hit(i))
              ++disagree;
            else
              maxErr = std::max(maxErr, std::abs(double(fr.t[i]) - q.t0));
          }
        EXPECT_EQ(disagree, 0) << "constant " << value << " iso " << iso << " frame " << f;
        EXPECT_LT(maxErr, tol) << "constant " << value << " iso " << iso;
        if (iso == value)
          EXPECT_GT(inBox, 200);
      }
    }
  }
}

TEST(Extremes, PlateauOfManyVoxelsExactlyAtTheIsovalueIsHitOnItsFace)
{
  // A cube of voxels [12, 28]^3 valued exactly 5 in a volume of 0: the surface at iso 5
  // is the cube's face (the ramp reaches 5 at x = 12). Expected: every ray that meets
  // the cube's face clearly inside it hits the face, at t within 1e-3 voxel in full frames
  // and refinedBracket in predicted ones.
  const glm::ivec3 dims(41);
  const std::vector<float> data = test::sampleGrid<float>(dims, [](glm::dvec3 p) {
    const bool in = p.x >= 12 && p.x <= 28 && p.y >= 12 && p.y <= 28 && p.z >= 12 && p.z <= 28;
    return in ? 5.0 : 0.0;
  });
  const VolumeDesc vol = test::describe(data, dims);
  const glm::dvec3 centre(20.0);
  CpuRenderer cpu;
  VolumeBricks bricks;
  View view;
  for (int f = 0; f < 5; ++f)
  {
    // From the -z side, turning about y: the first face met is z = 12.
    const double a = glm::radians(1.0 * f);
    const glm::dvec3 eye = centre + 100.0 * glm::dvec3(std::sin(a), 0.02, -std::cos(a));
    const FrameRequest r = test::lookAtRequest(vol, eye, centre, 40, 40, 5.0);
    const Frame fr = renderWith(cpu, bricks, view, r);
    ASSERT_EQ(fr.status, Status::Ok);
    EXPECT_EQ(frameViolations(fr), 0);
    const double tol = fr.stats.kind == FrameKind::Predicted ? refinedBracket(r.settings) : 1e-3;
    int expected = 0, disagree = 0;
    double maxErr = 0.0;
    for (int y = 0; y < 40; ++y)
      for (int x = 0; x < 40; ++x)
      {
        const RefRay q = refRay(r, dims, x, y);
        const double root = (12.0 - q.o.z) / q.d.z;
        const glm::dvec3 p = q.o + root * q.d;
        if (!(p.x > 12.5 && p.x < 27.5 && p.y > 12.5 && p.y < 27.5))
          continue;
        ++expected;
        const size_t i = size_t(y) * 40 + x;
        if (!fr.hit(i))
          ++disagree;
        else
          maxErr = std::max(maxErr, std::abs(double(fr.t[i]) - root));
      }
    std::printf("plateau at iso, frame %d (%s): %d expected, %d disagree, max |dt| %.3f\n", f, toString(fr.stats.kind),
      expected, disagree, maxErr);
    EXPECT_GT(expected, 100);
    EXPECT_EQ(disagree, 0);
    EXPECT_LT(maxErr, tol);
  }
}

// ---------------------------------------------------------------------------------------
// NaN and infinite voxels

TEST(Extremes, NaNAndInfiniteVoxelsNeverCross)
{
  // The sphere field with a slab of NaN voxels (x in [4, 8]), a slab of +Inf (x in
  // [13, 15]) and a slab of -Inf (x in [22, 24]); all three slabs cut through the sphere,
  // which is seen along z.
  // Defined behaviour (Documentation/algorithm.md): a non-finite value never makes a
  // crossing, and a cell or bracket that touches one is not hit. Expected, in full and
  // predicted frames: valid frames (finite t and depth); no hit lies inside a cell
  // touching a non-finite voxel (a finite value next to +-Inf is no crossing); and
  // pixels whose all-finite hit lies clear of those cells hit where the all-finite field
  // does (t within 1e-3 voxel, full frames).
  const SphereScene clean(32, 11.0);
  std::vector<float> data = clean.data;
  auto slab = [](int x) {
    if (x >= 4 && x <= 8)
      return std::numeric_limits<float>::quiet_NaN();
    if (x >= 13 && x <= 15)
      return std::numeric_limits<float>::infinity();
    if (x >= 22 && x <= 24)
      return -std::numeric_limits<float>::infinity();
    return 0.0f;
  };
  for (int k = 0; k < 32; ++k)
    for (int j = 0; j < 32; ++j)
      for (int i = 0; i < 32; ++i)
        if (slab(i) != 0.0f || std::isnan(slab(i)))
          data[size_t(i) + 32 * (size_t(j) + 32 * size_t(k))] = slab(i);
  VolumeDesc vol = clean.vol;
  vol.data = data.data();
  // The cells that touch a non-finite voxel span x in [3, 9], [12, 16] and [21, 25].
  auto touchesNonFinite = [](double x) { return (x > 3 && x < 9) || (x > 12 && x < 16) || (x > 21 && x < 25); };
  CpuRenderer cpu, cpuRef;
  VolumeBricks bricks, bricksRef;
  View view, viewRef;
  for (int f = 0; f < 6; ++f)
  {
    // Looking along z (through every slab) and turning.
    const glm::dvec3 eye = clean.centre + 90.0 * glm::dvec3(std::sin(glm::radians(5.0 + f)), 0.1, -1.0);
    FrameRequest r = test::lookAtRequest(vol, eye, clean.centre, 40, 40, clean.radius);
    FrameRequest rr = r;
    rr.volume = clean.vol;
    const Frame fr = renderWith(cpu, bricks, view, r), ref = renderWith(cpuRef, bricksRef, viewRef, rr);
    ASSERT_EQ(fr.status, Status::Ok);
    EXPECT_EQ(frameViolations(fr), 0) << "frame " << f;
    int inSlab = 0, compared = 0, disagree = 0;
    double maxErr = 0.0;
    for (int y = 0; y < 40; ++y)
      for (int x = 0; x < 40; ++x)
      {
        const size_t i = size_t(y) * 40 + x;
        const RefRay q = refRay(r, clean.dims, x, y);
        if (fr.hit(i))
        {
          const double x = q.o.x + double(fr.t[i]) * q.d.x;
          // Bracket ends are finite samples, outside these cells; 0.01 voxel for rounding.
          inSlab += touchesNonFinite(x - 0.01) && touchesNonFinite(x + 0.01);
        }
        // Where the all-finite field's hit lies clear of the cells that touch a slab,
        // full traversal finds the same hit.
        if (ref.hit(i) && fr.stats.kind != FrameKind::Predicted)
        {
          const double x = q.o.x + double(ref.t[i]) * q.d.x;
          if (!touchesNonFinite(x - 0.5) && !touchesNonFinite(x + 0.5))
          {
            ++compared;
            if (!fr.hit(i))
              ++disagree;
            else
              maxErr = std::max(maxErr, std::abs(double(fr.t[i]) - double(ref.t[i])));
          }
        }
      }
    std::printf("NaN/Inf frame %d (%s): %d hits, %d in non-finite cells, %d compared, %d disagree, max |dt| %.1e\n", f,
      toString(fr.stats.kind), fr.hits(), inSlab, compared, disagree, maxErr);
    EXPECT_EQ(inSlab, 0) << "frame " << f;
    EXPECT_EQ(disagree, 0) << "frame " << f;
    EXPECT_LT(maxErr, 1e-3);
    EXPECT_GT(fr.hits(), 100);
  }
  // A volume of nothing but NaN and infinities: no hit at all, any isovalue.
  std::vector<float> junk(32 * 32 * 32);
  for (size_t i = 0; i < junk.size(); ++i)
    junk[i] = i % 3 == 0 ? std::numeric_limits<float>::quiet_NaN()
                         : (i % 3 == 1 ? std::numeric_limits<float>::infinity() : -std::numeric_limits<float>::infinity());
  vol.data = junk.data();
  CpuRenderer cpu2;
  VolumeBricks bricks2;
  View view2;
  for (int f = 0; f < 4; ++f)
  {
    const Frame fr = renderWith(cpu2, bricks2, view2, test::lookAtRequest(vol, test::orbitEye(clean.centre, 90.0, f),
                                                        clean.centre, 40, 40, 0.0));
    ASSERT_EQ(fr.status, Status::Ok);
    EXPECT_EQ(frameViolations(fr), 0);
    EXPECT_EQ(fr.hits(), 0) << "frame " << f;
  }
}

TEST(Extremes, AFiniteValueNextToAnInfiniteOneIsNoCrossing)
{
  // A row of 0 then +Inf (or -Inf, or NaN) voxels along x, isovalue 5 (and -5). The field
  // "goes from 0 to infinity", but an infinite value is not a crossing (defined
  // behaviour). Expected: full, sparse and local traversal along the row all miss; with
  // the infinite voxels replaced by 10 (and -10) all three hit between x = 3 and 4.
  const glm::ivec3 dims(10, 2, 2);
  for (double bad : { std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
         std::numeric_limits<double>::quiet_NaN(), 10.0, -10.0 })
  {
    const std::vector<float> data = test::sampleGrid<float>(dims, [&](glm::dvec3 p) { return p.x >= 4 ? bad : 0.0; });
    const VolumeDesc d = test::describe(data, dims);
    const VolumeView<float> vol(d);
    VolumeBricks bricks;
    ASSERT_EQ(bricks.update(d, 1, 2, 0.5f, 0.5f), Status::Ok);
    const BrickGrid grid = bricks.grid();
    const bool finite = std::isfinite(bad);
    for (double iso : { 5.0, -5.0 })
    {
      const bool crossing = finite && (bad > 0) == (iso > 0);
      Ray ray;
      ray.origin = { -1.0f, 0.5f, 0.5f };
      ray.dir = { 1.0f, 0.0f, 0.0f };
      const Interval span = intersectBox(ray, glm::vec3(0.0f), glm::vec3(dims - 1), 0.0f, kFar);
      TraversalCounters n;
      const TraversalResult full = fullTraversal(vol, ray, span, float(iso), IntersectionMode::Linear, n);
      const TraversalResult exact = fullTraversal(vol, ray, span, float(iso), IntersectionMode::Exact, n);
      const TraversalResult sparse = sparseTraversal(vol, grid, ray, span, float(iso), 5, n);
      const TraversalResult local = localTraversal(vol, grid, ray, span, 2.0f, float(iso), 5, n);
      for (const TraversalResult* r : { &full, &exact, &sparse, &local })
      {
        EXPECT_EQ(r->hit, crossing) << "voxels " << bad << " iso " << iso;
        if (r->hit)
        {
          EXPECT_GE(r->t, 4.0f - 1e-4f); // x = 3 at t = 4
          EXPECT_LE(r->t, 5.0f + 1e-4f);
        }
      }
    }
  }
}

// ---------------------------------------------------------------------------------------
// Rays along axes, faces and edges; cameras inside and on the box; clipping planes

TEST(Extremes, RaysAlongAxesCellFacesAndEdgesAndBoxFaces)
{
  // A parallel camera looking exactly along -z (and then along +x) whose pixel centres
  // fall on integer x and y: every ray runs along a cell edge, the outermost along the
  // box's faces and edges. Expected: the ramp plane z = 9.3 (and x = 9.3) is hit by every
  // ray inside the box, t exact to 1e-4 voxel; the sphere is hit by every ray through
  // its disk shrunk by 0.2 voxel (no pinholes on cell edges) and missed outside it grown
  // by 0.2.
  const glm::ivec3 dims(24);
  const std::vector<float> rampZ = test::sampleGrid<float>(dims, [](glm::dvec3 p) { return p.z; });
  const std::vector<float> rampX = test::sampleGrid<float>(dims, [](glm::dvec3 p) { return p.x; });
  const glm::dvec3 c(11.5, 11.5, 11.5);
  const std::vector<float> sphere = test::sampleGrid<float>(dims, test::SphereField{ c });
  auto axisRequest = [&](const VolumeDesc& vol, bool alongX, double iso) {
    FrameRequest r = test::lookAtRequest(vol, alongX ? glm::dvec3(100, 11.5, 11.5) : glm::dvec3(0, 0, 100),
      alongX ? c : glm::dvec3(0, 0, 0), 24, 24, iso, true);
    // Pixel (x, y) centre at world (x, y) [along -z] or (z, y) [along -x]: ortho
    // [-0.5, 23.5] on both image axes.
    const glm::dmat4 view = alongX ? glm::lookAt(glm::dvec3(100, 11.5, 11.5), c, glm::dvec3(0, 1, 0))
                                   : glm::lookAt(glm::dvec3(0, 0, 100), glm::dvec3(0, 0, 0), glm::dvec3(0, 1, 0));
    const double l = alongX ? -12.0 : -0.5, rr = alongX ? 12.0 : 23.5, b = alongX ? -12.0 : -0.5,
                 t = alongX ? 12.0 : 23.5;
    r.worldToClip = glm::ortho(l, rr, b, t, 1.0, 300.0) * view;
    return r;
  };
  for (bool alongX : { false, true })
  {
    const VolumeDesc vol = test::describe(alongX ? rampX : rampZ, dims);
    const FrameRequest r = axisRequest(vol, alongX, 9.3);
    const Frame f = renderOnce(r);
    ASSERT_EQ(f.status, Status::Ok);
    EXPECT_EQ(frameViolations(f), 0);
    int inBox = 0, disagree = 0;
    double maxErr = 0.0;
    for (int y = 0; y < 24; ++y)
      for (int x = 0; x < 24; ++x)
      {
        const RefRay q = refRay(r, dims, x, y);
        const size_t i = size_t(y) * 24 + x;
        const double root = alongX ? (9.3 - q.o.x) / q.d.x : (9.3 - q.o.z) / q.d.z;
        const bool in = q.t0 <= q.t1 && root >= q.t0 && root <= q.t1;
        // Rays in the box's own faces graze it: hit or miss within rounding, but a hit is
        // at the right t. Rays on interior cell edges must hit.
        const bool onBoxFace = x == 0 || x == 23 || y == 0 || y == 23;
        inBox += in;
        if (f.hit(i))
          maxErr = std::max(maxErr, std::abs(double(f.t[i]) - root));
        if (!onBoxFace && in != f.hit(i))
          ++disagree;
      }
    std::printf("ramp seen along %s: %d rays in the box (on cell edges), %d disagree, max |dt| %.1e\n",
      alongX ? "-x" : "-z", inBox, disagree, maxErr);
    EXPECT_GE(inBox, 24 * 24 - 2 * 24); // rays on the box's own faces included
    EXPECT_EQ(disagree, 0);
    EXPECT_LT(maxErr, 1e-4);
  }
  for (IntersectionMode mode : { IntersectionMode::Linear, IntersectionMode::Exact })
  {
    FrameRequest r = axisRequest(test::describe(sphere, dims), false, 8.0);
    r.settings.intersectionMode = mode;
    CpuRenderer cpu;
    VolumeBricks bricks;
    View view;
    for (int f = 0; f < 2; ++f) // a full frame, then the same camera again (still)
    {
      const Frame fr = renderWith(cpu, bricks, view, r);
      ASSERT_EQ(fr.status, Status::Ok);
      int holes = 0, extra = 0;
      for (int y = 0; y < 24; ++y)
        for (int x = 0; x < 24; ++x)
        {
          const double rho = std::hypot(x - 11.5, y - 11.5);
          const size_t i = size_t(y) * 24 + x;
          holes += rho < 8.0 - 0.2 && !fr.hit(i);
          extra += rho > 8.0 + 0.2 && fr.hit(i);
        }
      EXPECT_EQ(holes, 0) << (mode == IntersectionMode::Exact ? "exact" : "linear");
      EXPECT_EQ(extra, 0);
    }
  }
}

TEST(Extremes, CameraInsideTheVolumeAndOnTheBoxFace)
{
  // Expected: the eye at the sphere's centre sees the sphere from inside: every pixel
  // hits at t = R (within 0.02 voxel in full frames, refinedBracket in predicted ones)
  // while the camera turns in place; an eye inside the box but outside the sphere, and an
  // eye on the box's face z = 0 looking in, match the analytic sphere (<= 2 % of the hits
  // disagree at the silhouette, depth within 0.08 voxel); an eye on the face looking out
  // sees nothing.
  const SphereScene s;
  {
    CpuRenderer cpu;
    VolumeBricks bricks;
    View view;
    for (int f = 0; f < 6; ++f)
    {
      const double a = glm::radians(40.0 + 2.0 * f);
      const glm::dvec3 target = s.centre + glm::dvec3(std::sin(a), 0.2, std::cos(a));
      FrameRequest r = test::lookAtRequest(s.vol, s.centre, target, 32, 32, s.radius);
      r.worldToClip = glm::perspective(glm::radians(60.0), 1.0, 0.1, 200.0) * glm::lookAt(s.centre, target, glm::dvec3(0, 1, 0));
      const Frame fr = renderWith(cpu, bricks, view, r);
      ASSERT_EQ(fr.status, Status::Ok);
      EXPECT_EQ(frameViolations(fr), 0);
      EXPECT_EQ(fr.hits(), 32 * 32) << "frame " << f;
      double maxErr = 0.0;
      for (float t : fr.t)
        maxErr = std::max(maxErr, std::abs(double(t) - s.radius));
      EXPECT_LT(maxErr, fr.stats.kind == FrameKind::Predicted ? refinedBracket(r.settings) : 0.02)
        << toString(fr.stats.kind);
    }
  }
  struct Case
  {
    const char* what;
    glm::dvec3 eye, target;
    bool expectNone;
  };
  const Case cases[] = {
    { "inside the box, outside the sphere", { 3.0, 4.0, 2.5 }, s.centre, false },
    { "on the face z = 0 looking in", { 19.5, 17.0, 0.0 }, { 19.5, 19.5, 19.5 }, false },
    { "on the face z = 0 looking out", { 19.5, 19.5, 0.0 }, { 19.5, 19.5, -10.0 }, true },
    { "on the box corner looking in", { 0.0, 0.0, 0.0 }, s.centre, false },
  };
  for (const Case& c : cases)
  {
    CpuRenderer cpu;
    VolumeBricks bricks;
    View view;
    for (int f = 0; f < 4; ++f)
    {
      const glm::dvec3 target = c.target + glm::dvec3(0.3 * f, 0.0, 0.0);
      const FrameRequest r = test::lookAtRequest(s.vol, c.eye, target, 48, 48, s.radius);
      const Frame fr = renderWith(cpu, bricks, view, r);
      ASSERT_EQ(fr.status, Status::Ok) << c.what;
      EXPECT_EQ(frameViolations(fr), 0) << c.what;
      const SphereCheck k = checkSphere(r, fr, s.dims, s.centre, s.radius);
      if (f == 0)
        std::printf("eye %s: %d expected hits, %d hits, %d disagree, max err %.3f voxel\n", c.what, k.expectedHits,
          fr.hits(), k.disagree, k.maxErr);
      if (c.expectNone)
      {
        EXPECT_EQ(fr.hits(), 0) << c.what;
        continue;
      }
      EXPECT_GT(k.expectedHits, 200) << c.what;
      EXPECT_LE(k.disagree, k.expectedHits / 50) << c.what << " frame " << f;
      EXPECT_LT(k.maxErr, fr.stats.kind == FrameKind::Predicted ? refinedBracket(r.settings) : 0.08) << c.what;
    }
  }
}

TEST(Extremes, ObliqueParallelViewFromInsideTheBoxStartsEveryRayAtTheNearPlane)
{
  // A parallel view sheared 45 degrees (x += z in view space), the eye inside the box 4
  // voxels in front of the sphere, the near plane 0.1 from it. The plane through the eye
  // square to the rays is then 45 degrees from the near plane, and for about half of the
  // pixels the sphere's near cap lies behind it. Expected, against the analytic sphere
  // seen from the near plane: <= 2 % of the hits disagree, and each hit point (from the
  // window depth, which no convention for t enters) lies within 0.08 voxel of the
  // sphere's first point on its pixel's ray in full frames, within the refined bracket
  // in predicted ones.
  const SphereScene s;
  glm::dmat4 shear(1.0);
  shear[2][0] = 1.0;
  CpuRenderer cpu;
  VolumeBricks bricks;
  View view;
  for (int f = 0; f < 4; ++f)
  {
    const glm::dvec3 eye = s.centre + 18.0 * glm::normalize(glm::dvec3(-1.0, -0.8 + 0.05 * f, -0.9));
    FrameRequest r = test::lookAtRequest(s.vol, eye, s.centre, 48, 48, s.radius, true);
    r.worldToClip = glm::ortho(-16.0, 16.0, -16.0, 16.0, 0.1, 100.0) * shear * glm::lookAt(eye, s.centre, glm::dvec3(0, 1, 0));
    const Frame fr = renderWith(cpu, bricks, view, r);
    ASSERT_EQ(fr.status, Status::Ok);
    EXPECT_EQ(frameViolations(fr), 0);
    const SphereCheck k = checkSphere(r, fr, s.dims, s.centre, s.radius);
    const glm::dmat4 toIndex = glm::inverse(r.worldToClip * r.indexToWorld);
    double maxPointErr = 0.0;
    for (int y = 0; y < r.height; ++y)
      for (int x = 0; x < r.width; ++x)
      {
        const size_t i = size_t(y) * r.width + x;
        const RefRay q = refRay(r, s.dims, x, y);
        const glm::dvec3 oc = q.o - s.centre;
        const double b = glm::dot(oc, q.d), disc = b * b - glm::dot(oc, oc) + s.radius * s.radius;
        const double root = -b - std::sqrt(std::max(disc, 0.0));
        if (!fr.hit(i) || !(disc > 0.0) || !(root > q.t0 + 0.5) || !(root < q.t1 - 0.5))
          continue;
        const glm::dvec3 p = q.o + root * q.d;
        if (!(std::abs(glm::dot(glm::normalize(p - s.centre), q.d)) > 0.3))
          continue; // grazing: a small depth error moves the point far along the ray
        const glm::dvec4 h = toIndex * glm::dvec4((2.0 * x + 1.0) / r.width - 1.0, (2.0 * y + 1.0) / r.height - 1.0,
                                         2.0 * double(fr.depth[i]) - 1.0, 1.0);
        maxPointErr = std::max(maxPointErr, glm::length(glm::dvec3(h) / h.w - p));
      }
    if (f == 0)
      std::printf("oblique parallel view from inside the box: %d expected hits, %d hits, %d disagree, "
                  "hit points within %.3f voxel\n", k.expectedHits, fr.hits(), k.disagree, maxPointErr);
    EXPECT_GT(k.expectedHits, 500);
    EXPECT_LE(k.disagree, k.expectedHits / 50) << "frame " << f;
    EXPECT_LT(maxPointErr, fr.stats.kind == FrameKind::Predicted ? refinedBracket(r.settings) : 0.08) << "frame " << f;
  }
}

TEST(Extremes, NearAndFarPlanesCuttingTheVolume)
{
  // Expected, against the analytic first root inside [near, far] of each ray: a near
  // plane through the sphere shows its back where the front is cut away; a far plane
  // through it keeps only the front cap; a far plane in front of it shows nothing.
  const SphereScene s;
  const glm::dvec3 eye = test::orbitEye(s.centre, 60.0, 30.0);
  const double dist = glm::length(eye - s.centre);
  struct Case
  {
    const char* what;
    double nearPlane, farPlane;
  };
  const Case cases[] = {
    { "near through the sphere", dist - 5.0, dist + 100.0 },
    { "far through the sphere", 1.0, dist - 8.0 },
    { "far in front of the sphere", 1.0, dist - s.radius - 1.0 },
  };
  for (const Case& c : cases)
  {
    CpuRenderer cpu;
    VolumeBricks bricks;
    View view;
    for (int f = 0; f < 4; ++f)
    {
      const glm::dvec3 e = test::orbitEye(s.centre, 60.0, 30.0 + f);
      FrameRequest r = test::lookAtRequest(s.vol, e, s.centre, 48, 48, s.radius);
      r.worldToClip = glm::perspective(glm::radians(30.0), 1.0, c.nearPlane, c.farPlane) *
        glm::lookAt(e, s.centre, glm::dvec3(0, 1, 0));
      const Frame fr = renderWith(cpu, bricks, view, r);
      ASSERT_EQ(fr.status, Status::Ok);
      EXPECT_EQ(frameViolations(fr), 0);
      const SphereCheck k = checkSphere(r, fr, s.dims, s.centre, s.radius);
      if (f == 0)
        std::printf("%s: %d expected hits, %d disagree, max err %.3f voxel\n", c.what, k.expectedHits, k.disagree,
          k.maxErr);
      if (std::string(c.what) == "far in front of the sphere")
      {
        EXPECT_EQ(k.expectedHits, 0);
        EXPECT_EQ(fr.hits(), 0);
        continue;
      }
      EXPECT_GT(k.expectedHits, 200) << c.what;
      EXPECT_LE(k.disagree, std::max(4, k.expectedHits / 40)) << c.what << " frame " << f;
      EXPECT_LT(k.maxErr, fr.stats.kind == FrameKind::Predicted ? refinedBracket(r.settings) : 0.08) << c.what;
    }
  }
}

// ---------------------------------------------------------------------------------------
// Camera motion and image sizes

TEST(Extremes, HugeTurnsAreRejectedZeroTurnIsStillAndResizingEveryFrameWorks)
{
  // Expected: turning 90 degrees per frame, every frame after the first is invalidated
  // (CameraJump) and bitwise equal to a fresh full render of its camera; an unchanged
  // camera gives still (full) frames bitwise equal to the first; a window whose size
  // changes every frame is invalidated (Viewport) and equal to a fresh full render.
  const SphereScene s;
  CpuRenderer cpu;
  VolumeBricks bricks;
  View view;
  for (int f = 0; f < 6; ++f)
  {
    const FrameRequest r = s.request(90.0 * f, 40);
    const Frame fr = renderWith(cpu, bricks, view, r);
    ASSERT_EQ(fr.status, Status::Ok);
    if (f > 0)
    {
      EXPECT_EQ(fr.stats.invalidation, InvalidationReason::CameraJump) << "frame " << f;
      EXPECT_EQ(fr.stats.kind, FrameKind::FullInvalidated);
    }
    const Frame fresh = renderOnce(r);
    EXPECT_EQ(fr.rgba, fresh.rgba);
    EXPECT_EQ(fr.depth, fresh.depth);
  }
  {
    CpuRenderer c2;
    VolumeBricks b2;
    View v2;
    const FrameRequest r = s.request(33.0, 40);
    const Frame first = renderWith(c2, b2, v2, r);
    for (int f = 1; f < 5; ++f)
    {
      const Frame fr = renderWith(c2, b2, v2, r);
      EXPECT_EQ(fr.stats.kind, FrameKind::FullStill) << "frame " << f;
      EXPECT_EQ(fr.rgba, first.rgba);
      EXPECT_EQ(fr.t, first.t);
    }
  }
  CpuRenderer c3;
  VolumeBricks b3;
  View v3;
  for (int f = 0; f < 8; ++f)
  {
    const int w = 20 + 7 * f, h = 50 - 3 * f;
    FrameRequest r = test::lookAtRequest(s.vol, test::orbitEye(s.centre, 120.0, 10.0 + 0.5 * f), s.centre, w, h, s.radius);
    const Frame fr = renderWith(c3, b3, v3, r);
    ASSERT_EQ(fr.status, Status::Ok);
    EXPECT_EQ(frameViolations(fr), 0);
    if (f > 0)
      EXPECT_EQ(fr.stats.invalidation, InvalidationReason::Viewport) << "frame " << f;
    const Frame fresh = renderOnce(r);
    EXPECT_EQ(fr.rgba, fresh.rgba) << "frame " << f;
    EXPECT_GT(fr.hits(), 10);
  }
}

TEST(Extremes, OneByOneImage)
{
  // Expected: a 1 x 1 image through the sphere's centre hits it at the analytic t = d - R
  // (0.02 voxel) in full and predicted frames.
  const SphereScene s;
  CpuRenderer cpu;
  VolumeBricks bricks;
  View view;
  for (int f = 0; f < 4; ++f)
  {
    const glm::dvec3 eye = test::orbitEye(s.centre, 80.0, 0.5 * f);
    const FrameRequest r = test::lookAtRequest(s.vol, eye, s.centre, 1, 1, s.radius);
    const Frame fr = renderWith(cpu, bricks, view, r);
    ASSERT_EQ(fr.status, Status::Ok);
    EXPECT_EQ(frameViolations(fr), 0);
    ASSERT_TRUE(fr.hit(0)) << "frame " << f;
    EXPECT_NEAR(fr.t[0], glm::length(eye - s.centre) - s.radius,
      fr.stats.kind == FrameKind::Predicted ? refinedBracket(r.settings) : 0.02);
  }
}

TEST(Extremes, Image4096By4096)
{
  // Expected: a 4096 x 4096 image of a plane z = 3.3 in an 8^3 ramp volume hits exactly
  // the rays whose span contains the analytic root (all but rays within rounding of the
  // box edges: <= 0.1 % mismatch), t to 1e-3 voxel.

  const glm::ivec3 dims(8);
  const std::vector<float> ramp = test::sampleGrid<float>(dims, [](glm::dvec3 p) { return p.z; });
  const VolumeDesc vol = test::describe(ramp, dims);
  const int N = 4096;
  const FrameRequest r = test::lookAtRequest(vol, { 30.0, 40.0, 80.0 }, { 3.5, 3.5, 3.5 }, N, N, 3.3);
  const Frame fr = renderOnce(r);
  ASSERT_EQ(fr.status, Status::Ok);
  EXPECT_EQ(frameViolations(fr), 0);
  int64_t expected = 0, mismatch = 0;
  double maxErr = 0.0;
  const glm::dmat4 toIndex = glm::inverse(r.worldToClip * r.indexToWorld);
  const glm::dvec3 eye = glm::dvec3(glm::inverse(r.indexToWorld) * glm::dvec4(r.eyeWorld, 1.0));
  for (int y = 0; y < N; ++y)
    for (int x = 0; x < N; ++x)
    {
      const size_t i = size_t(y) * N + x;
      // The plane z = 3.3 inside [0, 7]^2: analytic, from the pixel ray in double.
      const glm::dvec4 h = toIndex * glm::dvec4(2.0 * (x + 0.5) / N - 1.0, 2.0 * (y + 0.5) / N - 1.0, 1.0, 1.0);
      const glm::dvec3 d = glm::normalize(glm::dvec3(h) / h.w - eye);
      const double root = (3.3 - eye.z) / d.z;
      const glm::dvec3 p = eye + root * d;
      const bool in = p.x >= 0.0 && p.x <= 7.0 && p.y >= 0.0 && p.y <= 7.0;
      expected += in;
      if (in != fr.hit(i))
        ++mismatch;
      else if (in)
        maxErr = std::max(maxErr, std::abs(double(fr.t[i]) - root));
    }
  std::printf("4096^2: %lld expected hits, %lld hits, %lld mismatched, max |dt| %.1e voxel\n", (long long)expected,
    (long long)fr.hits(), (long long)mismatch, maxErr);
  EXPECT_GT(expected, 100000);
  EXPECT_LE(mismatch, expected / 1000);
  EXPECT_LT(maxErr, 1e-3);
}

// ---------------------------------------------------------------------------------------
// Volumes beyond 2^31 voxels, allocation failure

TEST(Extremes, VolumeOfMoreThan2To32VoxelsIsAddressedWith64BitOffsets)
{
  // A 2048 x 2048 x 1100 uint8 volume (4.6e9 voxels) is reserved, not allocated: an
  // anonymous mapping whose untouched pages read as zero. A 3^3 blob of 200 sits at
  // voxels (1000..1002, 1500..1502, 1050..1052), beyond byte 2^32. Expected: the view
  // reads the blob and its zero neighbours at their 64-bit offsets; a ray along +x
  // through the blob (along a cell edge) is hit by full traversal at x = 999.5 (1e-3)
  // and by sparse traversal over a brick grid of 256-cell bricks within 0.2 voxel.
  const glm::ivec3 dims(2048, 2048, 1100);
  const size_t bytes = size_t(dims.x) * size_t(dims.y) * size_t(dims.z);
  void* p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
  ASSERT_NE(p, MAP_FAILED) << "cannot reserve " << bytes << " bytes of address space";
  auto* v = static_cast<uint8_t*>(p);
  for (int k = 1050; k <= 1052; ++k)
    for (int j = 1500; j <= 1502; ++j)
      for (int i = 1000; i <= 1002; ++i)
        v[size_t(i) + size_t(dims.x) * (size_t(j) + size_t(dims.y) * size_t(k))] = 200;
  VolumeDesc d;
  d.type = ScalarType::UInt8;
  d.data = p;
  d.dims = dims;
  EXPECT_EQ(d.voxelCount(), int64_t(2048) * 2048 * 1100);
  EXPECT_GT(d.voxelCount(), int64_t(1) << 32);
  const VolumeView<uint8_t> view(d);
  EXPECT_EQ(view.at(1001, 1501, 1051), 200.0f);
  EXPECT_EQ(view.at(1001, 1501, 1053), 0.0f);
  EXPECT_EQ(view.at(1003, 1501, 1051), 0.0f);
  float corners[8];
  view.cellCorners({ 1000, 1500, 1050 }, corners);
  EXPECT_TRUE(std::all_of(corners, corners + 8, [](float c) { return c == 200.0f; }));
  EXPECT_FLOAT_EQ(view.sample({ 999.5f, 1501.0f, 1051.0f }), 100.0f);

  Ray ray;
  ray.origin = { -5.0f, 1501.0f, 1051.0f };
  ray.dir = { 1.0f, 0.0f, 0.0f };
  const Interval span = intersectBox(ray, glm::vec3(0.0f), glm::vec3(dims - 1), 0.0f, kFar);
  TraversalCounters n;
  const TraversalResult full = fullTraversal(view, ray, span, 100.0f, IntersectionMode::Linear, n);
  ASSERT_TRUE(full.hit);
  EXPECT_NEAR(full.t, 1004.5f, 1e-3f);
  EXPECT_EQ(n.cells, 1000u);

  const int size = 256;
  const glm::ivec3 cells = dims - 1, count = (cells + size - 1) / size;
  std::vector<BrickStatistics> stats(size_t(count.x) * count.y * count.z, BrickStatistics{ 0.0f, 0.0f, 0.0f, 3.0f });
  BrickGrid grid;
  grid.bricks = stats.data();
  grid.count = count;
  grid.size = size;
  grid.cells = cells;
  stats[size_t(grid.indexOf(glm::ivec3(1000, 1500, 1050) / size))].max = 200.0f;
  TraversalCounters ns;
  const TraversalResult sparse = sparseTraversal(view, grid, ray, span, 100.0f, 5, ns);
  ASSERT_TRUE(sparse.hit);
  EXPECT_NEAR(sparse.t, 1004.5f, 0.2f);
  std::printf("4.6e9-voxel view: full hit t %.4f (%u cells), sparse hit t %.4f (%u samples, %u bricks skipped)\n",
    full.t, n.cells, sparse.t, ns.samples, ns.bricksSkipped);
  munmap(p, bytes);
}

TEST(Extremes, AllocationFailureGivesOutOfMemoryAndABlankFrame)
{
  // A 65536 x 65536 image needs 16 GiB per float buffer. In a child process whose
  // address space is limited to 1 GiB more than it uses, the frame must fail with
  // Status::OutOfMemory, leave a blank (empty or all-missed) view, and the next frame of
  // a normal size must render. The child reports through its exit code.
  const SphereScene s(16, 5.0);
  FrameRequest big = s.request(20.0, 32);
  big.width = big.height = 65536;
  const FrameRequest small = s.request(20.0, 32);
  CpuRenderer cpu(1);
  VolumeBricks bricks;
  // Bricks are built here, before the fork: the child then runs no parallel code.
  ASSERT_EQ(bricks.update(big.volume, big.dataVersion, big.settings.brickSize, big.settings.kappaMin,
              big.settings.kappaMax),
    Status::Ok);
  std::fflush(stdout);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0)
  {
    alarm(60);
    long pages = 0;
    if (FILE* f = std::fopen("/proc/self/statm", "r"))
    {
      if (std::fscanf(f, "%ld", &pages) != 1)
        pages = 0;
      std::fclose(f);
    }
    rlimit lim;
    lim.rlim_cur = lim.rlim_max = rlim_t(pages) * rlim_t(sysconf(_SC_PAGESIZE)) + (rlim_t(1) << 30);
    if (setrlimit(RLIMIT_AS, &lim) != 0)
      _exit(10);
    View view;
    FrameStatistics st;
    const Status status = cpu.render(big, bricks, view, st);
    if (status != Status::OutOfMemory)
      _exit(11);
    const bool blank = std::all_of(view.rgba.begin(), view.rgba.end(), [](uint8_t c) { return c == 0; }) &&
      std::all_of(view.depth.begin(), view.depth.end(), [](float z) { return z == 1.0f; });
    if (!blank)
      _exit(12);
    if (cpu.render(small, bricks, view, st) != Status::Ok || st.hits == 0)
      _exit(13);
    _exit(0);
  }
  int wstatus = 0;
  ASSERT_EQ(waitpid(pid, &wstatus, 0), pid);
  ASSERT_TRUE(WIFEXITED(wstatus)) << "child killed by signal " << (WIFSIGNALED(wstatus) ? WTERMSIG(wstatus) : 0);
  EXPECT_EQ(WEXITSTATUS(wstatus), 0) << "10: setrlimit failed, 11: not OutOfMemory, 12: view not blank, "
                                        "13: the next frame did not render";
  EXPECT_STREQ(statusMessage(Status::OutOfMemory), "out of memory");
}

// ---------------------------------------------------------------------------------------
// Type extremes

TEST(Extremes, Uint8At255Point5Int16NegativeIsovaluesAndDoubleNear1e300)
{
  // Expected:
  //  - uint8 data reaching 255 at isovalue 255.5: no hit in any frame kind (no voxel
  //    reaches it), and every brick is skipped in predicted frames; at 254.5 it is hit;
  //  - int16 data -100 x distance, isovalue -1400 (and -1400.5): the sphere of radius 14,
  //    matching the analytic sphere (<= 2 % silhouette disagreement, 0.08 voxel);
  //  - double data 6e298 x (distance - R) (values up to 1.2e300, down to -8.4e299),
  //    isovalue 0: the same hits (t within 1e-4 voxel) and colours (1 level) as the
  //    unscaled double field, over full and predicted frames.
  const SphereScene s;
  {
    const std::vector<uint8_t> u8 = test::sampleGrid<uint8_t>(
      s.dims, [&](glm::dvec3 p) { return std::min(255.0, std::max(0.0, 255.0 - 10.0 * (glm::length(p - s.centre) - 10.0))); });
    const VolumeDesc vol = test::describe(u8, s.dims);
    for (double iso : { 255.5, 254.5 })
    {
      CpuRenderer cpu;
      VolumeBricks bricks;
      View view;
      for (int f = 0; f < 4; ++f)
      {
        const Frame fr = renderWith(cpu, bricks, view,
          test::lookAtRequest(vol, test::orbitEye(s.centre, 120.0, 2.0 * f), s.centre, 40, 40, iso));
        ASSERT_EQ(fr.status, Status::Ok);
        EXPECT_EQ(frameViolations(fr), 0);
        if (iso > 255.0)
        {
          EXPECT_EQ(fr.hits(), 0) << "frame " << f;
          if (fr.stats.kind == FrameKind::Predicted)
            EXPECT_EQ(fr.stats.samples, 0u);
        }
        else
          EXPECT_GT(fr.hits(), 50) << "frame " << f;
      }
    }
  }
  {
    const std::vector<int16_t> i16 =
      test::sampleGrid<int16_t>(s.dims, [&](glm::dvec3 p) { return std::lround(-100.0 * glm::length(p - s.centre)); });
    const VolumeDesc vol = test::describe(i16, s.dims);
    for (double iso : { -1400.0, -1400.5 })
    {
      CpuRenderer cpu;
      VolumeBricks bricks;
      View view;
      for (int f = 0; f < 4; ++f)
      {
        const FrameRequest r = test::lookAtRequest(vol, test::orbitEye(s.centre, 120.0, 2.0 * f), s.centre, 48, 48, iso);
        const Frame fr = renderWith(cpu, bricks, view, r);
        ASSERT_EQ(fr.status, Status::Ok);
        EXPECT_EQ(frameViolations(fr), 0);
        const SphereCheck k = checkSphere(r, fr, s.dims, s.centre, -iso / 100.0);
        EXPECT_GT(k.expectedHits, 200);
        EXPECT_LE(k.disagree, k.expectedHits / 50) << "iso " << iso << " frame " << f;
        EXPECT_LT(k.maxErr, fr.stats.kind == FrameKind::Predicted ? refinedBracket(r.settings) : 0.08) << "iso " << iso;
      }
    }
  }
  {
    const std::vector<double> unit =
      test::sampleGrid<double>(s.dims, [&](glm::dvec3 p) { return glm::length(p - s.centre) - s.radius; });
    std::vector<double> huge(unit);
    for (double& v : huge)
      v *= 6e298;
    const VolumeDesc vu = test::describe(unit, s.dims), vh = test::describe(huge, s.dims);
    EXPECT_GT(*std::max_element(huge.begin(), huge.end()), 1e300);
    CpuRenderer ca, cb;
    VolumeBricks ba, bb;
    View va, vb;
    for (int f = 0; f < 6; ++f)
    {
      const glm::dvec3 eye = test::orbitEye(s.centre, 120.0, 2.0 * f);
      const Frame a = renderWith(ca, ba, va, test::lookAtRequest(vu, eye, s.centre, 48, 48, 0.0));
      const Frame b = renderWith(cb, bb, vb, test::lookAtRequest(vh, eye, s.centre, 48, 48, 0.0));
      ASSERT_EQ(b.status, Status::Ok);
      EXPECT_EQ(frameViolations(b), 0);
      EXPECT_EQ(a.stats.kind, b.stats.kind);
      const HitDiff d = compareHits(a, b);
      int colour = 0;
      for (size_t i = 0; i < a.rgba.size(); ++i)
        colour = std::max(colour, std::abs(int(a.rgba[i]) - int(b.rgba[i])));
      if (f == 0 || f == 5)
        std::printf("double 1e300 frame %d (%s): %d hits in both, %d mismatched, max |dt| %.1e, colour %d\n", f,
          toString(b.stats.kind), d.both, d.mismatch, d.maxDt, colour);
      EXPECT_GT(d.both, 300);
      EXPECT_EQ(d.mismatch, 0) << "frame " << f;
      EXPECT_LT(d.maxDt, 1e-4);
      EXPECT_LE(colour, 1);
      // The same steps: kappa depends on ratios of brick variances, not on their scale.
      ASSERT_EQ(ba.statistics().size(), bb.statistics().size());
      int steps = 0;
      for (size_t i = 0; i < ba.statistics().size(); ++i)
        steps += std::abs(ba.statistics()[i].dt - bb.statistics()[i].dt) > 1e-5f * ba.statistics()[i].dt;
      EXPECT_EQ(steps, 0) << "bricks whose step differs from the unscaled field's";
    }
  }
}
