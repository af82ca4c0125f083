#include "presight/calib/bilinear.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <random>
#include <vector>

#include "presight/geometry/plane.h"
#include "presight/geometry/rotation.h"
#include "presight/testing/testing.h"

namespace presight::calib {
namespace {

constexpr int kWidth = 640;
constexpr int kHeight = 480;

// A 640x480 pair with a 12 mm lens (1200 px): the left camera at the world origin, the right one
// 0.12 m to its right, turned 2 degrees towards it and rolled a little, so that epipolar lines slant.
struct Rig {
  Eigen::Matrix3d k;
  Rigid3 left_from_world;
  Rigid3 right_from_world;
  ProjectionMatrix left;
  ProjectionMatrix right;
};

Rig MakeRig() {
  Rig rig;
  rig.k << 1200.0, 0.0, 319.5, 0.0, 1200.0, 239.5, 0.0, 0.0, 1.0;
  rig.left_from_world = Rigid3::Identity();
  const Eigen::Matrix3d rotation = RotationFromRollPitchYaw(0.01, DegToRad(-2.0), 0.005).toRotationMatrix();
  const Eigen::Vector3d centre(0.12, 0.0, 0.0);
  rig.right_from_world = Rigid3(rotation, -rotation * centre);
  rig.left = ProjectionMatrix::FromCamera(rig.k, rig.left_from_world);
  rig.right = ProjectionMatrix::FromCamera(rig.k, rig.right_from_world);
  return rig;
}

Eigen::Vector3d RandomPoint(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const double z = 1.5 + 0.7 * unit(rng);
  return {0.2 * z * unit(rng), 0.15 * z * unit(rng), z};
}

// Aligns the sign of b to a and compares up to scale (both unit norm).
double UpToScaleDifference(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const Eigen::Matrix3d na = a / a.norm();
  Eigen::Matrix3d nb = b / b.norm();
  if ((na - nb).norm() > (na + nb).norm()) nb = -nb;
  return (na - nb).norm();
}

TEST(BilinearConstraint, IsTheFundamentalMatrixUpToScale) {
  const Rig rig = MakeRig();
  const Result<BilinearConstraint> constraint = BilinearConstraint::FromProjections(rig.left, rig.right);
  ASSERT_TRUE(constraint.ok()) << constraint.error().message();
  EXPECT_NEAR(constraint->coefficients().norm(), 1.0, 1e-12);
  const Result<Eigen::Matrix3d> f = FundamentalFromProjections(rig.left, rig.right);
  ASSERT_TRUE(f.ok()) << f.error().message();
  EXPECT_LT(UpToScaleDifference(f.value(), constraint->FundamentalMatrix()), 1e-9);
  // Rank 2, as every fundamental matrix.
  EXPECT_LT(std::abs(constraint->FundamentalMatrix().determinant()), 1e-12);
}

TEST(BilinearConstraint, ExpandsTheDeterminantOfTheStackedEquations) {
  // For any two pixels, corresponding or not, the bilinear form is |C| up to one constant factor.
  const Rig rig = MakeRig();
  const BilinearConstraint constraint = *BilinearConstraint::FromProjections(rig.left, rig.right);
  const ProjectionMatrix p1(rig.left.matrix() / rig.left.matrix().norm());
  const ProjectionMatrix p2(rig.right.matrix() / rig.right.matrix().norm());
  std::mt19937_64 rng(testing::kTestSeed);
  std::uniform_real_distribution<double> u(0.0, kWidth), v(0.0, kHeight);
  double ratio = 0.0;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector2d x1(u(rng), v(rng)), x2(u(rng), v(rng));
    Eigen::Matrix4d c;
    c.topRows<2>() = p1.LinearConstraints(x1);
    c.bottomRows<2>() = p2.LinearConstraints(x2);
    const double this_ratio = c.determinant() / constraint.Evaluate(x1, x2);
    if (i == 0) ratio = this_ratio;
    EXPECT_NEAR(this_ratio, ratio, 1e-9 * std::abs(ratio)) << i;
  }
}

TEST(BilinearConstraint, EpipolarLinesPassThroughCorrespondingPoints) {
  const Rig rig = MakeRig();
  const BilinearConstraint constraint = *BilinearConstraint::FromProjections(rig.left, rig.right);
  std::mt19937_64 rng(testing::kTestSeed);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d point = RandomPoint(rng);
    const Eigen::Vector2d x1 = *rig.left.Project(point);
    const Eigen::Vector2d x2 = *rig.right.Project(point);
    EXPECT_LT(constraint.EpipolarDistanceInImage2(x1, x2), 1e-9);
    const std::optional<Line2> line_1 = constraint.EpipolarLineInImage1(x2);
    ASSERT_TRUE(line_1.has_value());
    EXPECT_LT(std::abs(line_1->SignedDistance(x1)), 1e-9);
    // A point moved off the line by 2 px across it is 2 px away.
    const Line2 line_2 = *constraint.EpipolarLineInImage2(x1);
    EXPECT_NEAR(constraint.EpipolarDistanceInImage2(x1, x2 + 2.0 * line_2.normal()), 2.0, 1e-9);
  }
}

TEST(BilinearConstraint, RefusesCamerasWithOneCentre) {
  const Rig rig = MakeRig();
  const Rigid3 turned(RotationFromRollPitchYaw(0.0, 0.2, 0.0), Eigen::Vector3d::Zero());
  const ProjectionMatrix same_centre = ProjectionMatrix::FromCamera(rig.k, turned);
  const Result<BilinearConstraint> constraint = BilinearConstraint::FromProjections(rig.left, same_centre);
  ASSERT_FALSE(constraint.ok());
  EXPECT_EQ(constraint.error().code(), ErrorCode::kNoSolution);
  EXPECT_NE(constraint.error().message().find("share their centre"), std::string::npos);
  EXPECT_FALSE(FundamentalFromProjections(rig.left, same_centre).ok());
}

// ---- A synthetic laser scan: a plane behind a horizontal cylinder, lit by a laser plane. ----

struct StripePoint {
  Eigen::Vector2d pixel;
  Eigen::Vector3d point;  // the true world point
};

const Eigen::Vector3d kCylinderPoint(0.0, 0.04, 1.2);  // on the axis, which runs along x
constexpr double kCylinderRadius = 0.12;

// The smallest t > 1e-9 where origin + t direction meets the cylinder, or +inf.
double HitCylinder(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction) {
  const Eigen::Vector2d o(origin.y() - kCylinderPoint.y(), origin.z() - kCylinderPoint.z());
  const Eigen::Vector2d d(direction.y(), direction.z());
  const double a = d.squaredNorm(), b = 2.0 * o.dot(d), c = o.squaredNorm() - kCylinderRadius * kCylinderRadius;
  const double disc = b * b - 4.0 * a * c;
  if (disc < 0.0 || a == 0.0) return INFINITY;
  const double t0 = (-b - std::sqrt(disc)) / (2.0 * a), t1 = (-b + std::sqrt(disc)) / (2.0 * a);
  if (t0 > 1e-9) return t0;
  if (t1 > 1e-9) return t1;
  return INFINITY;
}

const Plane& BackPlane() {
  static const Plane plane = *Plane::FromPointAndNormal({0.0, 0.0, 1.7}, {0.0, 0.25, -1.0});
  return plane;
}

// Stripe points, one per image row crossing, in stripe order, as seen by `camera` with centre
// `centre`.
std::vector<StripePoint> ScanStripe(const ProjectionMatrix& camera, const Eigen::Vector3d& centre) {
  const Eigen::Vector3d laser(-0.2, 0.0, 0.0);
  const Eigen::Vector3d normal = Eigen::Vector3d(1.4, 0.05, -0.25).normalized();
  const Eigen::Vector3d e_a = (Eigen::Vector3d::UnitZ() - normal.z() * normal).normalized();
  const Eigen::Vector3d e_b = normal.cross(e_a);
  struct Sample {
    bool visible;
    Eigen::Vector2d pixel;
    Eigen::Vector3d point;
  };
  std::vector<Sample> samples;
  constexpr int kSamples = 20000;
  for (int i = 0; i < kSamples; ++i) {
    const double theta = -0.22 + 0.44 * i / (kSamples - 1);
    const Eigen::Vector3d direction = std::cos(theta) * e_a + std::sin(theta) * e_b;
    const double t_cylinder = HitCylinder(laser, direction);
    const std::optional<RayPlaneHit> plane_hit = IntersectRayPlane(Ray3{laser, direction}, BackPlane());
    const double t_plane = plane_hit ? plane_hit->t : INFINITY;
    const double t = std::min(t_cylinder, t_plane);
    Sample s{false, Eigen::Vector2d::Zero(), laser + t * direction};
    if (std::isfinite(t)) {
      // Visible when the line of sight does not enter the cylinder before the point.
      const double t_block = HitCylinder(centre, s.point - centre);
      const std::optional<Eigen::Vector2d> pixel = camera.Project(s.point);
      s.visible = t_block >= 1.0 - 1e-7 && pixel && pixel->x() >= 0 && pixel->x() <= kWidth - 1 && pixel->y() >= 0 &&
                  pixel->y() <= kHeight - 1;
      if (pixel) s.pixel = *pixel;
    }
    samples.push_back(s);
  }
  std::vector<StripePoint> stripe;
  for (int i = 0; i + 1 < kSamples; ++i) {
    const Sample& a = samples[i];
    const Sample& b = samples[i + 1];
    if (!a.visible || !b.visible || (a.pixel - b.pixel).norm() > 2.0) continue;
    // Rows crossed between the two samples: v in (min, max].
    const double lo = std::min(a.pixel.y(), b.pixel.y()), hi = std::max(a.pixel.y(), b.pixel.y());
    for (int row = static_cast<int>(std::floor(lo)) + 1; row <= hi; ++row) {
      const double s = (row - a.pixel.y()) / (b.pixel.y() - a.pixel.y());
      stripe.push_back({a.pixel + s * (b.pixel - a.pixel), a.point + s * (b.point - a.point)});
    }
  }
  return stripe;
}

struct ScanCheck {
  int wrong = 0;
  int accurate = 0;
  double max_error_m = 0.0;
};

ScanCheck CheckMatches(const StripeMatchResult& result, const std::vector<StripePoint>& left) {
  ScanCheck check;
  for (const StripeMatch& m : result.matches) {
    const double error = (m.point_in_world - left[m.left_index].point).norm();
    check.max_error_m = std::max(check.max_error_m, error);
    // Pairing with another branch of the stripe is off by centimetres at least; within a branch the
    // interpolation between per-row samples leaves a few millimetres where the stripe curves sharply.
    if (error > 0.01) ++check.wrong;
    if (error <= 0.002) ++check.accurate;
  }
  return check;
}

TEST(MatchStripe, PairsALaserScanWithoutWrongPairs) {
  const Rig rig = MakeRig();
  const std::vector<StripePoint> left = ScanStripe(rig.left, Eigen::Vector3d::Zero());
  const std::vector<StripePoint> right = ScanStripe(rig.right, Eigen::Vector3d(0.12, 0.0, 0.0));
  ASSERT_GT(left.size(), 300u);
  ASSERT_GT(right.size(), 300u);
  std::vector<Eigen::Vector2d> left_pixels, right_pixels;
  for (const StripePoint& p : left) left_pixels.push_back(p.pixel);
  for (const StripePoint& p : right) right_pixels.push_back(p.pixel);

  StripeMatchOptions options;
  options.min_depth_m = 0.5;
  options.max_depth_m = 3.0;
  const Result<StripeMatchResult> result = MatchStripe(rig.left, rig.right, left_pixels, right_pixels, options);
  ASSERT_TRUE(result.ok()) << result.error().message();
  const ScanCheck check = CheckMatches(*result, left);
  EXPECT_EQ(check.wrong, 0) << "max error " << check.max_error_m << " m";
  EXPECT_GE(check.accurate, 0.99 * result->matches.size());
  RecordProperty("left_points", std::to_string(left.size()));
  RecordProperty("matches", std::to_string(result->matches.size()));
  RecordProperty("ambiguous", std::to_string(result->num_ambiguous));
  RecordProperty("no_crossing", std::to_string(result->num_no_crossing));
  RecordProperty("out_of_range", std::to_string(result->num_out_of_range));
  RecordProperty("max_error_m", std::to_string(check.max_error_m));
  RecordProperty("accurate_2mm", std::to_string(check.accurate));
  // Most of the stripe is seen by both cameras; the rest is occluded in the right image.
  EXPECT_GT(result->matches.size(), 0.8 * left.size());
  EXPECT_EQ(result->matches.size() + result->num_no_crossing + result->num_out_of_range + result->num_ambiguous,
            left.size());
  for (const StripeMatch& m : result->matches) {
    EXPECT_GE(m.depth_m, 0.5);
    EXPECT_LE(m.depth_m, 3.0);
  }

  // Choosing by continuity matches at least as many, still without a wrong pair.
  options.ambiguity = StripeAmbiguity::kContinuity;
  const Result<StripeMatchResult> continuous = MatchStripe(rig.left, rig.right, left_pixels, right_pixels, options);
  ASSERT_TRUE(continuous.ok());
  EXPECT_GE(continuous->matches.size(), result->matches.size());
  EXPECT_EQ(continuous->num_ambiguous + static_cast<int>(continuous->matches.size()),
            result->num_ambiguous + static_cast<int>(result->matches.size()));
  EXPECT_EQ(CheckMatches(*continuous, left).wrong, 0);
}

TEST(MatchStripe, DepthRangeDropsCrossingsOutsideIt) {
  const Rig rig = MakeRig();
  const std::vector<StripePoint> left = ScanStripe(rig.left, Eigen::Vector3d::Zero());
  const std::vector<StripePoint> right = ScanStripe(rig.right, Eigen::Vector3d(0.12, 0.0, 0.0));
  std::vector<Eigen::Vector2d> left_pixels, right_pixels;
  for (const StripePoint& p : left) left_pixels.push_back(p.pixel);
  for (const StripePoint& p : right) right_pixels.push_back(p.pixel);
  // The back plane lies 1.6-1.8 m away, the cylinder nearer: a window around the back plane.
  StripeMatchOptions options;
  options.min_depth_m = 1.5;
  options.max_depth_m = 2.0;
  const Result<StripeMatchResult> result = MatchStripe(rig.left, rig.right, left_pixels, right_pixels, options);
  ASSERT_TRUE(result.ok());
  EXPECT_GT(result->num_out_of_range, 50);
  int on_back_plane = 0;
  for (const StripeMatch& m : result->matches) {
    EXPECT_GE(m.depth_m, 1.5);
    EXPECT_LE(m.depth_m, 2.0);
    // Where the window holds the true depth, the true pair is kept.
    const StripePoint& truth = left[m.left_index];
    if (truth.point.z() >= 1.5) {
      EXPECT_LT((m.point_in_world - truth.point).norm(), 0.002);
      EXPECT_LT(std::abs(BackPlane().SignedDistance(m.point_in_world)), 0.002);
      ++on_back_plane;
    }
  }
  EXPECT_GT(on_back_plane, 100);
}

TEST(MatchStripe, RejectsBadInput) {
  const Rig rig = MakeRig();
  const std::vector<Eigen::Vector2d> left = {{100.0, 100.0}, {NAN, 3.0}};
  const std::vector<Eigen::Vector2d> right = {{90.0, 100.0}};
  const Result<StripeMatchResult> result = MatchStripe(rig.left, rig.right, left, right);
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.error().message().find("left point 1"), std::string::npos);
  StripeMatchOptions options;
  options.max_depth_m = -1.0;
  const Result<StripeMatchResult> bad = MatchStripe(rig.left, rig.right, std::span(left).first(1), right, options);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message().find("max_depth_m"), std::string::npos);
}

}  // namespace
}  // namespace presight::calib
