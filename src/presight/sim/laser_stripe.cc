#include "presight/sim/laser_stripe.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "presight/sim/shading.h"

namespace presight::sim {
namespace {

struct FanSample {
  double angle = 0.0;
  std::optional<SurfaceHit> hit;
  std::optional<Eigen::Vector2d> pixel;  // when the camera sees the point
};

// The laser's centre-plane ray at `angle` and what it hits, with the camera's view of that point.
FanSample CastFan(const EmbreeScene& scene, const model::PosedLaser& laser, const model::PosedCamera& camera,
                  const Rigid3& camera_from_world, double angle) {
  FanSample s;
  s.angle = angle;
  const Eigen::Vector3d origin = laser.world_from_laser.translation();
  const Eigen::Vector3d direction =
      laser.world_from_laser.RotateVector(Eigen::Vector3d(std::sin(angle), 0.0, std::cos(angle)));
  s.hit = scene.Intersect(origin, direction, 1e-6, std::numeric_limits<double>::infinity());
  if (!s.hit || !s.hit->front_face) return s;
  const Eigen::Vector3d p = s.hit->point_in_world;
  const std::optional<Eigen::Vector2d> pixel = camera.spec.model.Project(camera_from_world * p);
  if (!pixel || !camera.spec.model.IsInImage(*pixel)) return s;
  const Eigen::Vector3d eye = camera.world_from_camera.translation();
  const Eigen::Vector3d to_point = p - eye;
  const double dist = to_point.norm();
  if (dist <= 0.0) return s;
  // Visible when nothing lies between the camera and the point, and the camera sees the front.
  if (s.hit->geometric_normal_in_world.dot(to_point) >= 0.0) return s;
  if (scene.Occluded(eye, to_point / dist, 0.0, dist - RayEpsilon(p) * 10.0)) return s;
  s.pixel = pixel;
  return s;
}

}  // namespace

double LaserIrradiance(const EmbreeScene& scene, const model::PosedLaser& laser, const Eigen::Vector3d& point,
                       const Eigen::Vector3d& normal) {
  if (!laser.spec.on || laser.spec.power <= 0.0) return 0.0;
  return LaserIrradiance(scene, laser, laser.world_from_laser.Inverse(), point, normal);
}

double LaserIrradiance(const EmbreeScene& scene, const model::PosedLaser& laser, const Rigid3& laser_from_world,
                       const Eigen::Vector3d& point, const Eigen::Vector3d& normal) {
  const model::LaserSpec& spec = laser.spec;
  if (!spec.on || spec.power <= 0.0) return 0.0;
  const Eigen::Vector3d q = laser_from_world * point;
  if (q.z() <= 0.0) return 0.0;
  // The cheap test across the sheet first (most points are far from it), then the fan's edges.
  const double r = q.norm();
  const double half_width = 0.5 * spec.line_width * r;
  if (half_width <= 0.0 || std::abs(q.y()) > 4.0 * half_width) return 0.0;
  if (std::abs(std::atan2(q.x(), q.z())) > 0.5 * spec.fan_angle) return 0.0;
  const Eigen::Vector3d origin = laser.world_from_laser.translation();
  const Eigen::Vector3d to_laser = (origin - point) / r;
  const double cosine = normal.dot(to_laser);
  if (cosine <= 0.0) return 0.0;
  const double rho_xz = std::hypot(q.x(), q.z());
  const double flux = spec.power / rho_xz * std::sqrt(2.0 / std::numbers::pi) / half_width *
                      std::exp(-2.0 * q.y() * q.y() / (half_width * half_width));
  const double eps = RayEpsilon(point);
  if (scene.Occluded(point + eps * normal, to_laser, 0.0, r - 2.0 * eps)) return 0.0;
  return flux * cosine;
}

std::vector<StripePoint> TrueStripePoints(const model::SceneSnapshot& snapshot, const EmbreeScene& scene,
                                          const model::PosedLaser& laser, const model::PosedCamera& camera,
                                          const TrueStripeOptions& options) {
  std::vector<StripePoint> points;
  const int n = std::max(2, options.fan_samples);
  const double half_fan = 0.5 * laser.spec.fan_angle;
  const double step = laser.spec.fan_angle / (n - 1);
  const Rigid3 camera_from_world = camera.world_from_camera.Inverse();
  const Eigen::Vector3d origin = laser.world_from_laser.translation();
  std::vector<FanSample> samples(n);
  for (int i = 0; i < n; ++i) samples[i] = CastFan(scene, laser, camera, camera_from_world, -half_fan + i * step);
  for (int i = 0; i + 1 < n; ++i) {
    const FanSample& s0 = samples[i];
    const FanSample& s1 = samples[i + 1];
    if (!s0.pixel || !s1.pixel || s0.hit->part_index != s1.hit->part_index) continue;
    const double r = (s0.hit->point_in_world - origin).norm();
    const double gap = (s0.hit->point_in_world - s1.hit->point_in_world).norm();
    // A jump between surfaces (or along a grazing surface) is not followed.
    const double grazing =
        std::max(0.05, std::abs(s0.hit->geometric_normal_in_world.dot((s0.hit->point_in_world - origin).normalized())));
    if (gap > options.continuity_factor * r * step / grazing) continue;
    const double v0 = s0.pixel->y(), v1 = s1.pixel->y();
    const double lo = std::min(v0, v1), hi = std::max(v0, v1);
    for (int row = static_cast<int>(std::ceil(lo)); row <= static_cast<int>(std::floor(hi)); ++row) {
      // A row exactly at the end sample belongs to the next interval.
      if (row == v1 && i + 2 < n) continue;
      double a0 = s0.angle, a1 = s1.angle, f0 = v0 - row;
      const bool first_closer = std::abs(v0 - row) < std::abs(v1 - row);
      double best_angle = first_closer ? s0.angle : s1.angle;
      Eigen::Vector2d best_pixel = first_closer ? *s0.pixel : *s1.pixel;
      Eigen::Vector3d best_point = first_closer ? s0.hit->point_in_world : s1.hit->point_in_world;
      bool ok = true;
      for (int iter = 0; iter < 60 && std::abs(best_pixel.y() - row) > 1e-9; ++iter) {
        const double mid = 0.5 * (a0 + a1);
        const FanSample m = CastFan(scene, laser, camera, camera_from_world, mid);
        if (!m.pixel || m.hit->part_index != s0.hit->part_index) {
          ok = false;
          break;
        }
        best_angle = mid;
        best_pixel = *m.pixel;
        best_point = m.hit->point_in_world;
        const double fm = m.pixel->y() - row;
        if ((fm < 0) == (f0 < 0)) {
          a0 = mid;
          f0 = fm;
        } else {
          a1 = mid;
        }
      }
      if (!ok || std::abs(best_pixel.y() - row) > 1e-3) continue;
      StripePoint point;
      point.row = row;
      point.column = best_pixel.x();
      point.fan_angle = best_angle;
      point.point_in_world = best_point;
      point.part_index = s0.hit->part_index;
      point.part_id = snapshot.parts[s0.hit->part_index].part_id;
      points.push_back(point);
    }
  }
  std::sort(points.begin(), points.end(), [](const StripePoint& a, const StripePoint& b) {
    return a.row != b.row ? a.row < b.row : a.column < b.column;
  });
  return points;
}

}  // namespace presight::sim
