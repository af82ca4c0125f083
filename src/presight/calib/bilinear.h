// The bilinear constraint of two calibrated cameras, and laser-stripe matching through it.
//
// A pixel (x1, y1) of camera 1 and (x2, y2) of camera 2 put four linear equations (eqs. 1-2) on the
// world point they both see, stacked as C X~ = 0 with the 4x4 matrix
//
//   C = ( a1 - x1 c1 ;  b1 - y1 c1 ;  a2 - x2 c2 ;  b2 - y2 c2 ),
//
// where a_k, b_k, c_k are the rows of camera k's 3x4 matrix. A common point exists only when |C| = 0.
// The determinant is linear in each row, and the terms with x1 y1 (or x2 y2) contain c1 (or c2) twice,
// so it expands to the bilinear form of the report:
//
//   x1 x2 m1 + y1 y2 m2 + x1 y2 m3 + x2 y1 m4 + x1 m5 + x2 m6 + y1 m7 + y2 m8 + m9 = 0,
//
//   m1 = |c1 b1 c2 b2|   m2 = |a1 c1 a2 c2|   m3 = |c1 b1 a2 c2|   m4 = |a1 c1 c2 b2|
//   m5 = -|c1 b1 a2 b2|  m6 = -|a1 b1 c2 b2|  m7 = -|a1 c1 a2 b2|  m8 = -|a1 b1 a2 c2|  m9 = |a1 b1 a2 b2|
//
// (|r1 r2 r3 r4| the determinant of the rows). It is the epipolar constraint x2~^T F x1~ = 0 with
//
//   F = ( m1 m4 m6 ; m3 m2 m8 ; m5 m7 m9 ),
//
// which equals F = [e2]x P2 P1^+ (e2 = P2 C1, the epipole; Hartley and Zisserman eq. 9.1) up to scale
// (tested). Fixing a point in one image puts its partner on a line in the other: the epipolar line.
//
// Its use here (seed 001 §4.1.3): the two passive cameras give the geometry, the laser stripe gives the
// correspondence (the right stripe point on the epipolar line of a left stripe point), so the laser
// plane needs no calibration. MatchStripe does this and triangulates the pairs.
//
// Pixels follow camera_model.h; the cameras are ideal pinholes (undistort pixels first when the lenses
// distort).
#pragma once

#include <Eigen/Core>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include "presight/geometry/line2.h"
#include "presight/geometry/projection_matrix.h"
#include "presight/util/status.h"

namespace presight::calib {

class BilinearConstraint {
 public:
  using Coefficients = Eigen::Matrix<double, 9, 1>;

  // m1..m9 by expanding |C| = 0 for the two cameras, each scaled to unit Frobenius norm first, then
  // the m's scaled to unit norm. Errors: kInvalidArgument when a matrix has a non-finite entry;
  // kNoSolution when every m vanishes (the cameras share their centre: no epipolar geometry).
  static Result<BilinearConstraint> FromProjections(const ProjectionMatrix& camera_1, const ProjectionMatrix& camera_2);

  // (m1, ..., m9) in the report's order: x1x2, y1y2, x1y2, x2y1, x1, x2, y1, y2, 1. Unit norm.
  const Coefficients& coefficients() const { return m_; }
  // The m's arranged as the fundamental matrix: pixel_2~^T F pixel_1~ = Evaluate(pixel_1, pixel_2).
  Eigen::Matrix3d FundamentalMatrix() const;

  // The left-hand side of the constraint for pixel_1 in image 1 and pixel_2 in image 2 (zero for a
  // corresponding pair; the unit is that of the m's, pixels^2 times their scale).
  double Evaluate(const Eigen::Vector2d& pixel_1, const Eigen::Vector2d& pixel_2) const;

  // The epipolar line in image 2 on which the partner of pixel_1 lies (F pixel_1~), and the line in
  // image 1 of pixel_2 (F^T pixel_2~). nullopt at the epipole, where the line is undefined.
  std::optional<Line2> EpipolarLineInImage2(const Eigen::Vector2d& pixel_1) const;
  std::optional<Line2> EpipolarLineInImage1(const Eigen::Vector2d& pixel_2) const;

  // The distance in pixels of pixel_2 from the epipolar line of pixel_1 in image 2; +infinity when
  // pixel_1 is the epipole.
  double EpipolarDistanceInImage2(const Eigen::Vector2d& pixel_1, const Eigen::Vector2d& pixel_2) const;

 private:
  explicit BilinearConstraint(const Coefficients& m) : m_(m) {}
  Coefficients m_;
};

// The fundamental matrix computed the textbook way, independently of the determinant expansion:
// F = [P2 C1]x P2 P1^+ with C1 the centre of camera 1 and P1^+ the pseudo-inverse; scaled to unit
// Frobenius norm. Errors: kInvalidArgument for a non-finite matrix; kNoSolution when camera 1 has no
// finite centre or the cameras share their centre.
Result<Eigen::Matrix3d> FundamentalFromProjections(const ProjectionMatrix& camera_1, const ProjectionMatrix& camera_2);

// What to do when the epipolar line of a left stripe point crosses the right stripe more than once
// (after the depth-range filter).
enum class StripeAmbiguity {
  kReject,      // leave the left point unmatched
  kContinuity,  // take the crossing whose depth is nearest that of the previous match (reject if none)
};

// How MatchStripe pairs stripe points. Validate() names the bad field.
struct StripeMatchOptions {
  // A right stripe point at most this far (pixels) from the epipolar line counts as on it when the
  // stripe does not cross the line between two neighbouring points.
  double max_epipolar_distance_px = 1.0;
  // Consecutive right stripe points further apart than this (pixels) are not joined: the stripe has a
  // gap there (a shadow, an occlusion or a depth jump) and no crossing is interpolated across it.
  double max_gap_px = 3.0;
  // Depth range (metres, along camera 1's optical axis, that is w of its Normalized() matrix) of
  // plausible points; crossings that triangulate outside it are dropped. This plays the role of a
  // disparity range for a general (not rectified) pair.
  double min_depth_m = 0.0;
  double max_depth_m = std::numeric_limits<double>::infinity();
  StripeAmbiguity ambiguity = StripeAmbiguity::kReject;

  Status Validate() const;
};

// One pair of stripe points and the point they see.
struct StripeMatch {
  int left_index = 0;                                     // index into the left stripe points
  Eigen::Vector2d left_pixel = Eigen::Vector2d::Zero();   // image 1
  Eigen::Vector2d right_pixel = Eigen::Vector2d::Zero();  // image 2: on the stripe and the epipolar line
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Zero();
  double depth_m = 0.0;  // depth in camera 1
};

struct StripeMatchResult {
  std::vector<StripeMatch> matches;  // in the order of the left points
  int num_no_crossing = 0;           // left points whose epipolar line meets no right stripe point
  int num_out_of_range = 0;          // left points whose crossings all fall outside the depth range
  int num_ambiguous = 0;             // left points left unmatched because of several crossings
};

// Pairs laser-stripe points of two passive cameras through their bilinear constraint. `left_pixels`
// are the stripe's sub-pixel points in image 1 (any order, e.g. one per row); `right_pixels` those in
// image 2 in stripe order (consecutive points neighbours along the stripe, as a per-row scan gives
// them). For each left point the epipolar line in image 2 is intersected with the right stripe taken
// as a polyline (crossings interpolated between neighbours, or a point within
// max_epipolar_distance_px of the line), crossings outside the depth range are dropped, several remaining
// crossings are resolved by `options.ambiguity`, and the pair is triangulated (Triangulate). Errors:
// kInvalidArgument for invalid options or a non-finite pixel; those of BilinearConstraint.
Result<StripeMatchResult> MatchStripe(const ProjectionMatrix& camera_1, const ProjectionMatrix& camera_2,
                                      std::span<const Eigen::Vector2d> left_pixels,
                                      std::span<const Eigen::Vector2d> right_pixels,
                                      const StripeMatchOptions& options = {});

}  // namespace presight::calib
