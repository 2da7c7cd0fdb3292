// Phong shading with VTK's coefficients, and world normals from index-space gradients.
#include "TestFields.h"

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <random>

using namespace pbvr;

namespace
{

ShadingParams oneLight(glm::vec3 toLight)
{
  ShadingParams p;
  p.color = glm::vec3(0.5f, 0.25f, 1.0f);
  p.ambient = 0.1f;
  p.diffuse = 0.6f;
  p.specular = 0.3f;
  p.specularPower = 8.0f;
  p.lightCount = 1;
  p.lights[0].direction = glm::normalize(toLight);
  return p;
}

void expectColour(glm::vec3 got, glm::vec3 want)
{
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(got[k], want[k], 1e-6f) << "channel " << k;
}

} // namespace

TEST(Shading, AmbientOnlyWhenTheLightIsBehind)
{
  const ShadingParams p = oneLight({ 0, 0, -1 });
  // Normal faces the eye (+z); the light is behind the surface: only ambient remains.
  expectColour(phongShade(p, { 0, 0, 1 }, { 0, 0, 1 }), 0.1f * p.color);
}

TEST(Shading, DiffuseFollowsLambertsCosine)
{
  // Light at 60 degrees from the normal, eye along the normal: the reflection of the
  // light leaves at 60 degrees on the other side, so r.v = cos 60 as well.
  const float c60 = 0.5f, s60 = std::sqrt(3.0f) / 2.0f;
  const ShadingParams p = oneLight({ s60, 0, c60 });
  const glm::vec3 want = 0.1f * p.color + 0.6f * c60 * p.color + glm::vec3(0.3f * std::pow(c60, 8.0f));
  expectColour(phongShade(p, { 0, 0, 1 }, { 0, 0, 1 }), glm::min(want, glm::vec3(1.0f)));
}

TEST(Shading, SpecularPeaksInTheMirrorDirection)
{
  ShadingParams p = oneLight({ 1, 0, 1 });
  p.ambient = 0.0f;
  p.diffuse = 0.0f;
  const glm::vec3 mirror = glm::normalize(glm::vec3(-1, 0, 1));
  expectColour(phongShade(p, { 0, 0, 1 }, mirror), glm::vec3(0.3f));
  const glm::vec3 off = glm::normalize(glm::vec3(-1, 0.3f, 1));
  EXPECT_LT(phongShade(p, { 0, 0, 1 }, off).x, 0.3f);
}

// The specular power by repeated squaring for whole exponents p up to 256: each squaring
// doubles the relative error of what it squares, so the result lies within about p
// float epsilons of the true power (1.5e-5 at 256: a thousandth of an 8-bit level of a
// full highlight). Any other exponent is powf's own.
TEST(Shading, SpecularPowIsThePowerForWholeExponents)
{
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(1e-3f, 1.0f);
  double worst = 0.0;
  for (int k = 0; k < 20000; ++k)
  {
    const float x = k == 0 ? 1.0f : u(rng);
    const float p = float(k % 257);
    const double ref = std::pow(double(x), double(p));
    const float got = specularPow(x, p);
    if (ref < 1e-30)
      continue; // denormal range: both round to (nearly) nothing
    const double rel = std::fabs(double(got) - ref) / ref;
    worst = std::max(worst, rel);
    ASSERT_LE(rel, double(FLT_EPSILON) * (double(p) + 2.0)) << "x " << x << " p " << p;
  }
  EXPECT_EQ(specularPow(0.7f, 0.0f), 1.0f);
  EXPECT_EQ(specularPow(0.7f, 1.0f), 0.7f);
  for (const float p : { 0.5f, 2.25f, 300.0f, -1.0f })
    EXPECT_EQ(specularPow(0.7f, p), powf(0.7f, p)) << p;
  std::printf("[ specular ] whole exponents 0..256: max relative error against double pow %.3g\n", worst);
}

TEST(Shading, TwoSidedNormalFacesTheEye)
{
  const ShadingParams p = oneLight({ 0, 0, 1 });
  expectColour(phongShade(p, { 0, 0, -1 }, { 0, 0, 1 }), phongShade(p, { 0, 0, 1 }, { 0, 0, 1 }));
}

TEST(Shading, LightColoursAddAndAtMostEightLightsCount)
{
  ShadingParams p = oneLight({ 0, 0, 1 });
  p.ambient = 0.0f;
  p.specular = 0.0f;
  p.diffuse = 0.01f;
  p.color = glm::vec3(1.0f);
  p.lightCount = 12; // more than kMaxLights: the extra ones are ignored, never read
  for (int i = 0; i < kMaxLights; ++i)
  {
    p.lights[i].direction = { 0, 0, 1 };
    p.lights[i].diffuseColor = glm::vec3(1.0f, 0.5f, 0.0f);
  }
  expectColour(phongShade(p, { 0, 0, 1 }, { 0, 0, 1 }), float(kMaxLights) * 0.01f * glm::vec3(1.0f, 0.5f, 0.0f));
}

TEST(Shading, WorldNormalOfAnAnisotropicRotatedGridIsThePlaneNormal)
{
  // A field linear in *world* coordinates, f = nWorld . x, sampled on a grid with
  // spacing 2 x 1 x 0.5 that is rotated and translated: the shading normal built from
  // the index-space gradient must be nWorld, whatever the grid's shape.
  const glm::vec3 spacing(2.0f, 1.0f, 0.5f);
  glm::dmat4 indexToWorld = glm::translate(glm::dmat4(1.0), glm::dvec3(5, -3, 100));
  indexToWorld = glm::rotate(indexToWorld, 0.7, glm::normalize(glm::dvec3(1, 2, 3)));
  indexToWorld = glm::scale(indexToWorld, glm::dvec3(spacing));
  const glm::dvec3 nWorld = glm::normalize(glm::dvec3(0.3, -0.8, 0.5));
  const glm::ivec3 dims(9, 9, 9);
  const auto data = test::sampleGrid<float>(dims, [&](glm::dvec3 p) {
    return glm::dot(nWorld, glm::dvec3(indexToWorld * glm::dvec4(p, 1.0)) - glm::dvec3(5, -3, 100));
  });
  const VolumeView<float> vol(test::describe(data, dims, spacing));
  const Camera cam = makeCamera(indexToWorld, glm::dmat4(1.0), glm::dvec3(0, 0, 50), false, spacing);
  for (int order : { 2, 4 })
  {
    const glm::vec3 n = glm::normalize(cam.normalToWorld * vol.gradient(glm::vec3(4.3f, 3.7f, 4.1f), order));
    EXPECT_GT(glm::dot(glm::dvec3(n), nWorld), 1.0 - 1e-5) << "order " << order;
  }
}
