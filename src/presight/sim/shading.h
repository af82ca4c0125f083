// Shading: what the sim renderer knows about surfaces and lights, in radiometric units.
//
// Conventions (docs/sim.md):
//   - albedo (diffuse reflectance rho) is linear RGB; texture images are sRGB-encoded 8-bit and are
//     decoded to linear reflectance (IEC 61966-2-1), then multiplied by the material's albedo;
//   - emission and area-light radiance are in W/(m^2 sr), point and spot intensity in W/sr, irradiance
//     in W/m^2; the outgoing radiance of a surface point is seed 001's eq. 4 made radiometric:
//         L = Le + rho(uv) H / pi + sum over lights of (k_s / pi) (H_l . N)^m E_l
//     with H the irradiance (direct + indirect, cached), E_l the irradiance a light delivers (with its
//     shadow), H_l the half vector between the directions to the light and to the eye;
//   - surfaces reflect and emit from their front side only (the side their normals point to).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "presight/image/colour.h"
#include "presight/model/scene.h"
#include "presight/sim/embree_scene.h"
#include "presight/sim/sample_random.h"

namespace presight::sim {

// The scene's textures decoded to linear reflectance, sampled bilinearly with wrap-around.
class LinearTextures {
 public:
  LinearTextures() = default;
  explicit LinearTextures(std::shared_ptr<const std::vector<model::Texture>> textures);

  // Whether this holds the decoded copy of `textures` (the same shared vector).
  bool Holds(const std::shared_ptr<const std::vector<model::Texture>>& textures) const { return source_ == textures; }
  // Linear RGB of texture `index` at texture coordinates `uv` (u to the right, v down the image, one
  // period per unit). An index out of range gives white.
  Eigen::Vector3f Sample(int index, const Eigen::Vector2f& uv) const;

 private:
  // A texture keeps its 8-bit codes (3 bytes a texel, so a texture stays in cache) and decodes them
  // through linear_ when sampled: the same values as decoding every texel up front.
  struct Decoded {
    int width = 0, height = 0;
    std::vector<std::array<uint8_t, 3>> codes;  // sRGB codes, indices into linear_
    bool white = false;                         // an image of another format samples as white
  };
  float linear_[256] = {};                                     // sRGB code -> linear reflectance
  std::shared_ptr<const std::vector<model::Texture>> source_;  // held, so the identity stays unique
  std::vector<Decoded> decoded_;
};

// The material of a hit and its diffuse reflectance at the hit's texture coordinates (linear RGB).
const model::Material& MaterialOf(const model::SceneSnapshot& snapshot, const SurfaceHit& hit);
Eigen::Vector3f AlbedoAt(const model::SceneSnapshot& snapshot, const LinearTextures& textures, const SurfaceHit& hit);

// A direction sampled with density cos(theta) / pi about the unit normal `normal`.
Eigen::Vector3d SampleCosineHemisphere(const Eigen::Vector3d& normal, double u1, double u2);

// Direct light from one light at `point` (world, on a surface with unit front normal `normal`).
struct DirectLight {
  Eigen::Vector3f irradiance = Eigen::Vector3f::Zero();  // E [W/m^2], shadowed
  Eigen::Vector3f specular = Eigen::Vector3f::Zero();    // (k_s/pi) sum (H.N)^m dE [W/(m^2 sr)]
  // The fraction of the light's unshadowed contribution that reaches the point, in [0, 1] (1 where
  // the light does not reach the point at all, so that it multiplies harmlessly).
  float visibility = 1.0f;
};

// Computes the irradiance that `light` delivers at `point` with shadow rays through `scene`: an area
// light with `area_samples` stratified jittered points on its rectangle (one sample when 1, at a random
// point), a point or spot light with one ray. When `to_eye` is non-null (unit, world) and k_s > 0, also
// the specular radiance toward the eye. Lights that are off give zero.
DirectLight ComputeDirectLight(const EmbreeScene& scene, const model::PosedLight& light, const Eigen::Vector3d& point,
                               const Eigen::Vector3d& normal, int area_samples, SampleStream& random,
                               const Eigen::Vector3d* to_eye = nullptr, float k_s = 0.0f, float shininess = 1.0f);

// The specular radiance (k_s/pi) (H.N)^m E toward the eye (`to_eye` unit, world) from `light` treated
// as a point at its centre with its unshadowed irradiance E (no rays); multiply by the light's
// visibility. Zero for lights that are off, behind the surface or outside a spot's cone.
Eigen::Vector3f SpecularFromLight(const model::PosedLight& light, const Eigen::Vector3d& point,
                                  const Eigen::Vector3d& normal, const Eigen::Vector3d& to_eye, float k_s,
                                  float shininess);

// SpecularFromLight's per-light constants (the light's axis and centre in the world), computed once
// per frame so that the per-pixel evaluation rotates nothing.
struct SpecularLight {
  explicit SpecularLight(const model::PosedLight& posed);
  const model::PosedLight* posed;
  Eigen::Vector3d axis;         // the light's +z in the world
  Eigen::Vector3d centre;       // the light's origin in the world
  double cos_inner, cos_outer;  // cosines of a spot's cone angles
};

// SpecularFromLight(*light.posed, point, normal, to_eye, k_s, shininess), the same value.
Eigen::Vector3f SpecularFromLight(const SpecularLight& light, const Eigen::Vector3d& point,
                                  const Eigen::Vector3d& normal, const Eigen::Vector3d& to_eye, float k_s,
                                  float shininess);

// A ray offset [m] that keeps secondary rays from hitting their own surface, for a point at `point`.
double RayEpsilon(const Eigen::Vector3d& point);

}  // namespace presight::sim
