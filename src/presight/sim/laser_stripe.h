// The laser line projector: its light sheet, what it lights, and the exact stripe for ground truth.
//
// A laser (scene.h) emits a sheet of light in its x-z plane, spread over `fan_angle` about +z. Across
// the sheet the light has a Gaussian profile whose 1/e^2 full width grows linearly with distance,
// line_width metres at 1 m; along the fan it carries `power` watts per radian (690 nm). At a point at
// distance r from the laser, with y its offset from the sheet and w = line_width r / 2 the 1/e^2 half
// width, the flux density across the beam is
//     F = power / rho_xz * sqrt(2 / pi) / w * exp(-2 y^2 / w^2)      [W/m^2], rho_xz = sqrt(x^2 + z^2),
// and a surface with unit normal n receives E = F max(0, -n . d), d the beam direction, where the shadow
// ray to the laser is free. Its reflected radiance is rho_red E / pi (the red channel of the albedo).
//
// The true stripe is the intersection of the sheet's centre plane (y = 0) with the first surfaces the
// laser reaches: TrueStripePoints casts the fan densely, keeps the points the camera sees, and finds
// for every image row the exact fan angle whose surface point projects onto that row.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "presight/model/scene.h"
#include "presight/sim/embree_scene.h"

namespace presight::sim {

// The laser irradiance E [W/m^2] at `point` (world) on a surface with unit front normal `normal`,
// shadowed by `scene`. Zero when the laser is off, the point is outside the fan or behind the laser, or
// more than four half widths off the sheet.
double LaserIrradiance(const EmbreeScene& scene, const model::PosedLaser& laser, const Eigen::Vector3d& point,
                       const Eigen::Vector3d& normal);
// The same with laser_from_world = laser.world_from_laser.Inverse() given (computed once per frame).
double LaserIrradiance(const EmbreeScene& scene, const model::PosedLaser& laser, const Rigid3& laser_from_world,
                       const Eigen::Vector3d& point, const Eigen::Vector3d& normal);

// One point of the true stripe as a camera sees it.
struct StripePoint {
  double row = 0.0;        // v [px]: an integer image row
  double column = 0.0;     // u [px] where the stripe's centre crosses that row (distortion included)
  double fan_angle = 0.0;  // [rad] in the laser's x-z plane, from +z towards +x
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Zero();
  int part_index = -1;  // into SceneSnapshot::parts
  int part_id = 0;
};

struct TrueStripeOptions {
  int fan_samples = 4096;  // rays across the fan before refinement
  // Neighbouring samples farther apart than this factor times the expected spacing are a jump (an
  // edge), not one surface.
  double continuity_factor = 8.0;
};

// The exact stripe of `laser` in the image of `camera` (world_from_camera and model from the snapshot):
// for each integer row, every crossing of the stripe centre with that row on surfaces that both the laser
// and the camera reach. Sorted by row, then column.
std::vector<StripePoint> TrueStripePoints(const model::SceneSnapshot& snapshot, const EmbreeScene& scene,
                                          const model::PosedLaser& laser, const model::PosedCamera& camera,
                                          const TrueStripeOptions& options = {});

}  // namespace presight::sim
