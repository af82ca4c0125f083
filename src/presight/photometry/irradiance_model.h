// IrradianceModel: the station's estimate of how the irradiance of a surface point changes when the
// surface moves, from the lamps of the local model.
//
// A texel of a moving part (a robot link, a carried tool) was seen at t_r under the lighting of where
// it was then; drawn at t_p where the part is now, its colour is that of the old place. The texel's
// colour is (exposure rho H)^(1/gamma) (seed 001 eq. 4 without highlights, through the camera's
// encoding), so with H known up to a factor the texel can be carried to the new place:
//     c_p = c_r (H(x_p, n_p) / H(x_r, n_r))^(1/gamma),
// and an error common to H at both places cancels. H here is
//   - each lamp that is on as a point source at its centre, unshadowed: a point or spot lamp's
//     intensity I cos(theta) / d^2 (a spot's smooth cone as sim/shading.h has it), an area lamp's
//     radiance L times its area, A L cos(theta_lamp) cos(theta) / d^2 (a Lambertian emitter);
//   - plus the ambient term of progressive radiosity for the light the room reflects (Cohen, Chen,
//     Wallace and Greenberg 1988): rho_mean / (1 - rho_mean) times the area-weighted mean direct
//     irradiance over every surface of the scene, rho_mean the area-weighted mean albedo.
// Shadows and interreflections between particular surfaces are not modelled: a texel keeps what its
// image showed of them. render/atlas_renderer.h evaluates the same model in its shaders.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "presight/model/scene.h"

namespace presight::photometry {

struct ModelLamp {
  enum class Kind { kPoint = 0, kSpot = 1, kArea = 2 };
  Kind kind = Kind::kPoint;
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  // world
  Eigen::Vector3f axis = Eigen::Vector3f::UnitZ();     // world, the direction it emits along
  Eigen::Vector3f power = Eigen::Vector3f::Zero();     // [W/sr]: intensity, or radiance x area
  float spot_inner = 0.0f, spot_outer = 0.0f;          // [rad] half angles (spot)
};

class IrradianceModel {
 public:
  // The most lamps a model holds (the brightest that are on are kept).
  static constexpr int kMaxLamps = 8;

  IrradianceModel() = default;
  // From the lamps of `snapshot` that are on, and the ambient term over its parts.
  static IrradianceModel FromSnapshot(const model::SceneSnapshot& snapshot);

  // H [W/m^2] at a world point on a surface with unit world normal `normal`.
  Eigen::Vector3f Irradiance(const Eigen::Vector3d& point, const Eigen::Vector3d& normal) const;
  // The direct part alone (without the ambient term).
  Eigen::Vector3f Direct(const Eigen::Vector3d& point, const Eigen::Vector3d& normal) const;

  const std::vector<ModelLamp>& lamps() const { return lamps_; }
  const Eigen::Vector3f& ambient() const { return ambient_; }

 private:
  std::vector<ModelLamp> lamps_;
  Eigen::Vector3f ambient_ = Eigen::Vector3f::Zero();
};

}  // namespace presight::photometry
