// The laser stripe: the rendered stripe lies on the intersection of the light plane with the scene,
// it is missing where the laser is shadowed, and the true stripe points are exact.
#include "presight/sim/laser_stripe.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "presight/model/mesh.h"
#include "presight/sim/renderer.h"
#include "presight/sim/sim_test_scenes.h"
#include "presight/testing/testing.h"

namespace presight::sim {
namespace {

using test::LookAt;
using test::Share;
using test::SimpleCamera;
using test::SnapshotBuilder;

constexpr double kPi = std::numbers::pi;
constexpr double kWallY = 2.0;
// The occluder: a box of 0.2 m centred here, cut by the light sheet (the plane x = 0).
const Eigen::Vector3d kBoxCentre(0.0, 1.4, -0.25);
constexpr double kBoxHalf = 0.1;

// A wall at y = 2 facing the laser at the origin; the laser's sheet is the vertical plane x = 0
// (laser x = world z, laser z = world y); a box in the lower part of the fan shadows the wall.
// A camera 0.3 m to the side sees the stripe as a near-vertical line.
model::SceneSnapshot StripeScene() {
  SnapshotBuilder b;
  const int wall = b.AddMaterial(Eigen::Vector3f(0.7f, 0.6f, 0.5f));
  const int box = b.AddMaterial(Eigen::Vector3f(0.5f, 0.5f, 0.5f));
  b.AddPart(Share(model::MakePlane(3.0, 3.0)), wall,
            Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitX())), {0, kWallY, 0}), 1, 1,
            "wall");
  b.AddPart(Share(model::MakeBox(Eigen::Vector3d::Constant(2 * kBoxHalf))), box, Rigid3::Translation(kBoxCentre), 2, 2,
            "box");
  Eigen::Matrix3d laser_axes;
  laser_axes.col(0) = Eigen::Vector3d::UnitZ();
  laser_axes.col(1) = Eigen::Vector3d::UnitX();
  laser_axes.col(2) = Eigen::Vector3d::UnitY();
  b.AddLaser("laser", Rigid3(laser_axes, Eigen::Vector3d::Zero()), 40.0 * kPi / 180.0, 0.002, 0.01);
  model::CameraEffects effects;
  effects.narrow_band_690nm = true;
  effects.gamma = 1.0;
  effects.exposure = 1.0;
  Distortion lens;
  lens.k1 = -0.1;
  b.AddCamera("cam", SimpleCamera(160, 200, 300.0, lens), LookAt({0.5, 0.0, 0.05}, {0.0, kWallY, 0.0}));
  return b.Build();
}

// The centroid of the laser light in row `row` within +-radius px of `around`; nullopt when dark.
std::optional<double> RowPeak(const Image& laser, int row, double around, int radius) {
  double sum = 0.0, weighted = 0.0, peak = 0.0;
  const int c = static_cast<int>(std::lround(around));
  for (int x = std::max(0, c - radius); x <= std::min(laser.width() - 1, c + radius); ++x) {
    peak = std::max(peak, static_cast<double>(laser.At<float>(x, row)));
  }
  if (peak <= 0.0) return std::nullopt;
  for (int x = std::max(0, c - radius); x <= std::min(laser.width() - 1, c + radius); ++x) {
    const double v = laser.At<float>(x, row);
    if (v < 0.05 * peak) continue;
    sum += v;
    weighted += v * x;
  }
  return weighted / sum;
}

TEST(LaserStripe, RenderedStripeLiesOnTheLightPlaneIntersection) {
  const model::SceneSnapshot snapshot = StripeScene();
  RenderOptions options;
  options.lighting.indirect_samples = 0;
  options.lighting.texel_size = 0.2;
  Renderer renderer(options);
  const Result<StripeFrame> stripe = renderer.RenderStripe(snapshot, "laser", "cam");
  ASSERT_TRUE(stripe.ok()) << stripe.error().message();
  ASSERT_GT(stripe->points.size(), 100u);
  const model::PosedCamera& camera = snapshot.cameras[0];
  const Rigid3 camera_from_world = camera.world_from_camera.Inverse();
  int compared = 0;
  double worst = 0.0;
  for (const StripePoint& p : stripe->points) {
    // The true point is on the light plane x = 0 and on the surface that the laser reaches first.
    EXPECT_NEAR(p.point_in_world.x(), 0.0, 1e-9);
    if (p.part_id == 1) {
      EXPECT_NEAR(p.point_in_world.y(), kWallY, 1e-7);
    } else {
      // The box's front face or its top (the laser is above the box). Mesh vertices are float.
      ASSERT_EQ(p.part_id, 2);
      const bool front = std::abs(p.point_in_world.y() - (kBoxCentre.y() - kBoxHalf)) < 1e-7;
      const bool top = std::abs(p.point_in_world.z() - (kBoxCentre.z() + kBoxHalf)) < 1e-7;
      EXPECT_TRUE(front || top) << p.point_in_world.transpose();
    }
    // And it projects where StripePoint says.
    const std::optional<Eigen::Vector2d> pixel = camera.spec.model.Project(camera_from_world * p.point_in_world);
    ASSERT_TRUE(pixel.has_value());
    EXPECT_NEAR(pixel->x(), p.column, 1e-6);
    EXPECT_NEAR(pixel->y(), p.row, 1e-6);
    // Rows near a jump of the stripe (the box's top and bottom edges) have two nearby peaks; skip them.
    const int row = static_cast<int>(p.row);
    bool isolated = true;
    for (const StripePoint& q : stripe->points) {
      if (&q != &p && std::abs(q.row - p.row) <= 4 && (q.part_id != p.part_id || std::abs(q.column - p.column) > 3)) {
        isolated = false;
      }
    }
    if (!isolated || row < 3 || row > 196) continue;
    const std::optional<double> peak = RowPeak(stripe->frame.laser_radiance, row, p.column, 5);
    ASSERT_TRUE(peak.has_value()) << "no stripe in row " << row;
    worst = std::max(worst, std::abs(*peak - p.column));
    EXPECT_NEAR(*peak, p.column, 0.5) << "row " << row;
    ++compared;
  }
  EXPECT_GT(compared, 100);
  RecordProperty("worst_peak_error_px", std::to_string(worst));
  // The stripe is a few pixels wide (the lens's point spread), and bright in the 8-bit narrow-band image
  // while the unlit scene stays dark.
  const StripePoint& mid = stripe->points[stripe->points.size() / 2];
  const int row = static_cast<int>(mid.row);
  int lit = 0;
  for (int x = 0; x < 160; ++x) lit += stripe->frame.laser_radiance.At<float>(x, row) > 0.05f * 0.3f ? 1 : 0;
  EXPECT_GE(lit, 3);
  EXPECT_LE(lit, 10);
  EXPECT_EQ(stripe->frame.image.format(), PixelFormat::kGrey8);
  EXPECT_GT(stripe->frame.image.At<uint8_t>(static_cast<int>(std::lround(mid.column)), row), 30);
  EXPECT_EQ(stripe->frame.image.At<uint8_t>(5, row), 0);
}

TEST(LaserStripe, StripeIsHiddenWhereTheLaserIsOccluded) {
  const model::SceneSnapshot snapshot = StripeScene();
  RenderOptions options;
  options.lighting.indirect_samples = 0;
  options.lighting.texel_size = 0.2;
  Renderer renderer(options);
  const Result<StripeFrame> stripe = renderer.RenderStripe(snapshot, "laser", "cam");
  ASSERT_TRUE(stripe.ok()) << stripe.error().message();
  const model::PosedCamera& camera = snapshot.cameras[0];
  const Rigid3 camera_from_world = camera.world_from_camera.Inverse();
  int shadowed = 0, lit = 0;
  // Walk the plane x = 0 on the wall: z from -0.6 to 0.6.
  for (double z = -0.6; z <= 0.6; z += 0.005) {
    const Eigen::Vector3d on_wall(0.0, kWallY, z);
    // The laser's ray to this point passes the box when its height at the box's front face is inside it.
    const double z_front = z * (kBoxCentre.y() - kBoxHalf) / kWallY;
    const double z_back = z * (kBoxCentre.y() + kBoxHalf) / kWallY;
    // Stay clear of the shadow's edge by more than the point spread's reach (about 4 px here).
    const double margin = 0.04;
    const bool blocked = std::min(z_front, z_back) > kBoxCentre.z() - kBoxHalf + margin &&
                         std::max(z_front, z_back) < kBoxCentre.z() + kBoxHalf - margin;
    const bool clear = std::min(z_front, z_back) > kBoxCentre.z() + kBoxHalf + margin ||
                       std::max(z_front, z_back) < kBoxCentre.z() - kBoxHalf - margin;
    const std::optional<Eigen::Vector2d> pixel = camera.spec.model.Project(camera_from_world * on_wall);
    if (!pixel || !camera.spec.model.IsInImage(*pixel)) continue;
    const int x = static_cast<int>(std::lround(pixel->x())), y = static_cast<int>(std::lround(pixel->y()));
    if (x < 1 || y < 1 || x > 158 || y > 198) continue;
    // Only where the camera sees the wall itself at that pixel and its neighbours.
    bool wall_seen = true;
    float brightest = 0.0f;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        wall_seen = wall_seen && stripe->frame.part_ids.At<int32_t>(x + dx, y + dy) == 1;
        brightest = std::max(brightest, stripe->frame.laser_radiance.At<float>(x + dx, y + dy));
      }
    }
    if (!wall_seen) continue;
    if (blocked) {
      EXPECT_LT(brightest, 1e-4f) << "laser light in the shadow at z = " << z;
      ++shadowed;
    } else if (clear) {
      EXPECT_GT(brightest, 0.02f) << "no laser light at z = " << z;
      ++lit;
    }
  }
  EXPECT_GT(shadowed, 10);
  EXPECT_GT(lit, 50);
  // No true stripe point lies on the wall in the shadow.
  for (const StripePoint& p : stripe->points) {
    if (p.part_id != 1) continue;
    const double z_front = p.point_in_world.z() * (kBoxCentre.y() - kBoxHalf) / kWallY;
    EXPECT_FALSE(z_front > kBoxCentre.z() - kBoxHalf + 1e-6 && z_front < kBoxCentre.z() + kBoxHalf - 1e-6)
        << p.point_in_world.transpose();
  }
}

TEST(LaserStripe, IrradianceFollowsTheSheetProfile) {
  const model::SceneSnapshot snapshot = StripeScene();
  EmbreeScene scene;
  scene.Update(snapshot);
  const model::PosedLaser& laser = snapshot.lasers[0];
  const Eigen::Vector3d normal = -Eigen::Vector3d::UnitY();
  // On the wall at height 0.3 m (unshadowed), centre of the sheet and one half width off it.
  const Eigen::Vector3d centre(0.0, kWallY, 0.3);
  const double r = centre.norm();
  const double half_width = 0.5 * 0.002 * r;
  const double e0 = LaserIrradiance(scene, laser, centre, normal);
  const double expected = 0.01 / std::hypot(centre.y(), centre.z()) * std::sqrt(2.0 / kPi) / half_width *
                          (kWallY / r);  // cosine of incidence
  EXPECT_NEAR(e0, expected, 1e-9 * expected);
  // The 1/e^2 point of the Gaussian lies one half width off the plane (measured along the laser's y).
  const double e1 = LaserIrradiance(scene, laser, centre + Eigen::Vector3d(half_width, 0.0, 0.0), normal);
  EXPECT_NEAR(e1 / e0, std::exp(-2.0), 0.01);
  // Outside the fan or switched off: nothing.
  EXPECT_EQ(LaserIrradiance(scene, laser, Eigen::Vector3d(0.0, kWallY, 1.2), normal), 0.0);
  model::PosedLaser off = laser;
  off.spec.on = false;
  EXPECT_EQ(LaserIrradiance(scene, off, centre, normal), 0.0);
  // Behind the box: shadowed.
  EXPECT_EQ(LaserIrradiance(scene, laser, Eigen::Vector3d(0.0, kWallY, -0.35), normal), 0.0);
}

}  // namespace
}  // namespace presight::sim
