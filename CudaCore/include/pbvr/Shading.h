// Phong shading (paper Appendix A) with VTK's meaning of the coefficients: the surface
// colour scaled by Ambient, plus per light Diffuse * max(0, n.l) * light diffuse colour,
// plus Specular * max(0, r.v)^SpecularPower * light specular colour, r the reflection
// of l about n. Everything here is in world space.
#pragma once

#include "pbvr/Config.h"

namespace pbvr
{

constexpr int kMaxLights = 8;

/// A directional light: `direction` points from the surface toward the light. A VTK
/// headlight is a directional light along the view direction, resolved by the caller.
struct Light
{
  glm::vec3 direction{ 0.0f, 0.0f, 1.0f };
  glm::vec3 diffuseColor{ 1.0f }; ///< colour times intensity
  glm::vec3 specularColor{ 1.0f };
};

struct ShadingParams
{
  glm::vec3 color{ 1.0f };
  float ambient = 0.1f;
  float diffuse = 0.7f;
  float specular = 0.2f;
  float specularPower = 10.0f;
  int lightCount = 0;
  Light lights[kMaxLights];
};

/// x^p for x in (0, 1]: by repeated squaring where p is a whole number up to 256 (VTK's
/// SpecularPower is 1 by default, and usually a whole number), within about p float
/// epsilons of the power and without powf's library call per lit pixel; powf otherwise.
PBVR_HOSTDEV inline float specularPow(float x, float p)
{
  if (!(p >= 0.0f && p <= 256.0f && p == float(int(p))))
    return powf(x, p);
  float r = 1.0f;
  for (int n = int(p); n > 0; n >>= 1, x *= x)
    if (n & 1)
      r *= x;
  return r;
}

/// Shaded colour for unit normal n and unit direction toward the eye v. The surface is
/// lit on the side the eye sees (two-sided lighting): an isosurface has no inside.
PBVR_HOSTDEV inline glm::vec3 phongShade(const ShadingParams& p, glm::vec3 n, glm::vec3 v)
{
  if (glm::dot(n, v) < 0.0f)
    n = -n;
  glm::vec3 c = p.ambient * p.color;
  const int count = p.lightCount < kMaxLights ? p.lightCount : kMaxLights;
  for (int i = 0; i < count; ++i)
  {
    const Light& L = p.lights[i];
    const float nl = glm::dot(n, L.direction);
    if (nl <= 0.0f)
      continue;
    c += p.diffuse * nl * L.diffuseColor * p.color;
    const glm::vec3 r = 2.0f * nl * n - L.direction;
    const float rv = glm::dot(r, v);
    if (rv > 0.0f && p.specular > 0.0f)
      c += p.specular * specularPow(rv, p.specularPower) * L.specularColor;
  }
  return glm::clamp(c, 0.0f, 1.0f);
}

} // namespace pbvr
