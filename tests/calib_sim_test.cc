// Calibration end to end through the simulated work cell: the ray tracer renders a chessboard and a
// laser stripe at known poses, and the calibration module, working on the rendered images only (corner
// detection, stripe peak detection), must recover the simulator's exact truth: the camera intrinsics,
// the stereo baseline, the laser's light plane, the hand-eye transform, and the stripe correspondences
// of the bilinear constraint.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "presight/calib/bilinear.h"
#include "presight/calib/chessboard.h"
#include "presight/calib/hand_eye.h"
#include "presight/calib/laser_plane.h"
#include "presight/geometry/camera_model.h"
#include "presight/geometry/plane.h"
#include "presight/geometry/projection_matrix.h"
#include "presight/geometry/rigid3.h"
#include "presight/geometry/rotation.h"
#include "presight/image/image.h"
#include "presight/model/scene.h"
#include "presight/model/workcell.h"
#include "presight/robot/puma560.h"
#include "presight/sim/renderer.h"
#include "presight/testing/testing.h"

namespace presight {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

// Render settings shared by the tests: direct lighting only (the scenes are lit evenly by panels, and
// the indirect term does not move edges or the stripe), 4 jittered samples per pixel for clean edges,
// camera noise on.
sim::RenderOptions BoardRenderOptions(uint64_t seed) {
  sim::RenderOptions options;
  options.samples_per_pixel = 4;
  options.seed = seed;
  options.noise = true;
  options.lighting.indirect_samples = 0;
  options.lighting.direct_samples = 4;
  options.lighting.texel_size = 0.05;
  return options;
}

model::Scene ChessboardScene() {
  Result<model::Scene> scene = model::LoadBuiltinScene("chessboard");
  PRESIGHT_CHECK(scene.ok(), "the chessboard scene is built in");
  return *std::move(scene);
}

calib::BoardSpec BoardOf(const model::Scene& scene) {
  const model::SceneObject& board = scene.objects[scene.FindObject("chessboard")];
  calib::BoardSpec spec;
  spec.columns = static_cast<int>(board.properties.at("chessboard.corners_x"));
  spec.rows = static_cast<int>(board.properties.at("chessboard.corners_y"));
  spec.square_m = board.properties.at("chessboard.square_size");
  return spec;
}

// The angle of a rotation [deg].
double AngleDeg(const Eigen::Quaterniond& rotation) {
  return RadToDeg(Eigen::AngleAxisd(rotation.normalized()).angle());
}

// A camera rotation (x right, y down, z forward) looking from `eye` at `target` in a world with z up,
// rolled by `roll` [rad] about its optical axis.
Eigen::Matrix3d LookAtRotation(const Vector3d& eye, const Vector3d& target, double roll) {
  const Vector3d z = (target - eye).normalized();
  const Vector3d down = -Vector3d::UnitZ();
  const Vector3d x = down.cross(z).normalized();
  const Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = z;
  return r * Eigen::AngleAxisd(roll, Vector3d::UnitZ()).toRotationMatrix();
}

// Detects the board and puts its corners in the board's own order. OpenCV may number a 9x6 board from
// either end (a 180-degree turn of the pattern); a real rig resolves this with a marker, here the
// simulator's true pose of corner 0 does: the order is reversed when the last detected corner lies
// nearer the true corner 0 than the first.
std::optional<std::vector<Vector2d>> DetectInBoardOrder(const sim::CameraFrame& frame, const calib::BoardSpec& board,
                                                        const Rigid3& world_from_board) {
  std::optional<std::vector<Vector2d>> corners = calib::DetectChessboard(frame.image, board);
  if (!corners.has_value()) return std::nullopt;
  const std::optional<Vector2d> first =
      frame.model.Project(frame.world_from_camera.Inverse() * (world_from_board * Vector3d::Zero()));
  if (!first.has_value()) return std::nullopt;
  if ((corners->back() - *first).norm() < (corners->front() - *first).norm()) {
    std::reverse(corners->begin(), corners->end());
  }
  return corners;
}

// ---------------------------------------------------------------------------------------------------
// Tests 1 and 2: the board at 12 poses seen by both cameras of the chessboard scene.

struct BoardPose {
  double x, y, z;     // board centre in the left camera frame [m]
  double rx, ry, rz;  // tilt about the left camera's x, y, z [deg]
};

// Tilted by 30-42 degrees about different axes, spread over the field both cameras share.
const std::vector<BoardPose>& StereoBoardPoses() {
  static const std::vector<BoardPose> poses = {
      {0.00, -0.05, 0.95, 35, 0, 5},  {0.12, -0.05, 0.95, -35, 0, -5},  {0.00, 0.05, 0.95, 0, 35, 0},
      {0.12, 0.05, 0.95, 0, -35, 0},  {0.06, 0.00, 0.90, 30, 30, 10},   {0.06, 0.00, 0.90, -30, 30, -10},
      {0.06, 0.00, 0.90, 30, -30, 0}, {0.06, 0.00, 0.90, -30, -30, 15}, {0.01, 0.04, 1.00, 0, 40, 0},
      {0.11, -0.04, 1.00, 0, -40, 0}, {0.01, -0.04, 1.00, 40, 0, 0},    {0.11, 0.04, 1.00, -40, 0, 0},
  };
  return poses;
}

// Three more for the left camera alone, in the left third and the top and bottom of its image, where
// the right camera does not see the whole board.
const std::vector<BoardPose>& LeftOnlyBoardPoses() {
  static const std::vector<BoardPose> poses = {
      {-0.10, -0.09, 0.90, 35, 0, 0}, {-0.10, 0.09, 0.90, -35, 0, 0}, {-0.11, 0.00, 0.90, 0, 35, 10}};
  return poses;
}

struct StereoViews {
  calib::BoardSpec board;
  CameraModel left_model, right_model;
  Rigid3 right_from_left_true;
  std::vector<calib::BoardView> left, right;                // pairs in which both boards were found
  std::vector<calib::BoardView> left_true;                  // the true corners of the left views (simulator truth)
  std::vector<calib::BoardView> left_only, left_only_true;  // LeftOnlyBoardPoses: detected, true
  int width = 0, height = 0;
};

// Renders the board at every pose with both cameras once (tests 1 and 2 share the images).
const StereoViews& RenderedStereoViews() {
  static const StereoViews views = [] {
    StereoViews v;
    model::Scene scene = ChessboardScene();
    v.board = BoardOf(scene);
    const int board_index = scene.FindObject("chessboard");
    const model::SceneState state = scene.InitialState();
    Result<model::SceneSnapshot> initial = scene.Snapshot(state);
    PRESIGHT_CHECK(initial.ok(), "the chessboard scene snapshots");
    const model::PosedCamera& left = *initial->FindCamera("left");
    const model::PosedCamera& right = *initial->FindCamera("right");
    v.left_model = left.spec.model;
    v.right_model = right.spec.model;
    v.right_from_left_true = right.world_from_camera.Inverse() * left.world_from_camera;
    v.width = left.spec.model.width;
    v.height = left.spec.model.height;
    const double s = v.board.square_m;
    const Vector3d centre_in_board(0.5 * (v.board.columns - 1) * s, 0.5 * (v.board.rows - 1) * s, 0.0);
    sim::Renderer renderer(BoardRenderOptions(testing::kTestSeed));
    int index = 0;
    std::vector<std::pair<BoardPose, bool>> poses;  // (pose, seen by both cameras)
    for (const BoardPose& p : StereoBoardPoses()) poses.emplace_back(p, true);
    for (const BoardPose& p : LeftOnlyBoardPoses()) poses.emplace_back(p, false);
    for (const auto& [p, stereo] : poses) {
      const Eigen::Matrix3d r =
          (Eigen::AngleAxisd(DegToRad(p.rz), Vector3d::UnitZ()) * Eigen::AngleAxisd(DegToRad(p.ry), Vector3d::UnitY()) *
           Eigen::AngleAxisd(DegToRad(p.rx), Vector3d::UnitX()))
              .toRotationMatrix();
      const Rigid3 left_from_board = Rigid3(r, Vector3d(p.x, p.y, p.z)) * Rigid3::Translation(-centre_in_board);
      const Rigid3 world_from_board = left.world_from_camera * left_from_board;
      scene.objects[board_index].parent_from_object = world_from_board;
      Result<model::SceneSnapshot> snapshot = scene.Snapshot(state);
      PRESIGHT_CHECK(snapshot.ok(), "the moved board snapshots");
      Result<sim::CameraFrame> l = renderer.RenderCamera(*snapshot, "left");
      PRESIGHT_CHECK(l.ok(), "the board renders");
      const auto lc = DetectInBoardOrder(*l, v.board, world_from_board);
      std::optional<std::vector<Vector2d>> rc;
      if (stereo) {
        Result<sim::CameraFrame> rr = renderer.RenderCamera(*snapshot, "right");
        PRESIGHT_CHECK(rr.ok(), "the board renders");
        rc = DetectInBoardOrder(*rr, v.board, world_from_board);
      }
      const std::string name = "pose_" + std::to_string(index++);
      if (!lc.has_value() || (stereo && !rc.has_value())) {
        std::printf("%s: board not found (left %d, right %d)\n", name.c_str(), lc.has_value(), rc.has_value());
        continue;
      }
      calib::BoardView truth{name, {}};
      for (const Vector3d& corner : v.board.CornersInBoard()) {
        truth.corners_px.push_back(*left.spec.model.Project(left_from_board * corner));
      }
      if (stereo) {
        v.left.push_back({name, *lc});
        v.left_true.push_back(std::move(truth));
        v.right.push_back({name, *rc});
      } else {
        v.left_only.push_back({name, *lc});
        v.left_only_true.push_back(std::move(truth));
      }
    }
    return v;
  }();
  return views;
}

TEST(CalibSim, CameraIntrinsicsFromRenderedBoard) {
  const StereoViews& views = RenderedStereoViews();
  ASSERT_EQ(views.left.size(), StereoBoardPoses().size()) << "every pose's board is detected";
  ASSERT_EQ(views.left_only.size(), LeftOnlyBoardPoses().size()) << "every pose's board is detected";
  std::vector<calib::BoardView> detected = views.left, exact_corners = views.left_true;
  detected.insert(detected.end(), views.left_only.begin(), views.left_only.end());
  exact_corners.insert(exact_corners.end(), views.left_only_true.begin(), views.left_only_true.end());
  const Result<calib::CameraCalibration> calibration =
      calib::CalibrateCamera(detected, views.board, views.width, views.height);
  ASSERT_TRUE(calibration.ok()) << calibration.error().message();
  const CameraModel& truth = views.left_model;
  const CameraModel& fit = calibration->camera;
  std::printf(
      "intrinsics: fx %.3f (true %.3f), fy %.3f (true %.3f), cx %.3f (%.3f), cy %.3f (%.3f), "
      "k1 %.4f (%.4f), k2 %.4f (%.4f), rms %.4f px, tilts %.1f..%.1f deg\n",
      fit.fx, truth.fx, fit.fy, truth.fy, fit.cx, truth.cx, fit.cy, truth.cy, fit.distortion.k1, truth.distortion.k1,
      fit.distortion.k2, truth.distortion.k2, calibration->rms_px, calibration->coverage.min_tilt_deg,
      calibration->coverage.max_tilt_deg);
  // The corner detector on the rendered images against the simulator's exact corners.
  Vector2d bias = Vector2d::Zero();
  double sum_sq = 0.0;
  int count = 0;
  for (std::size_t i = 0; i < detected.size(); ++i) {
    for (std::size_t k = 0; k < detected[i].corners_px.size(); ++k) {
      const Vector2d e = detected[i].corners_px[k] - exact_corners[i].corners_px[k];
      bias += e;
      sum_sq += e.squaredNorm();
      ++count;
    }
  }
  bias /= count;
  const double detection_rms = std::sqrt(sum_sq / count);
  std::printf("corner detection: rms %.4f px, mean (%.4f, %.4f) px over %d corners; k3 %.4f (true %.4f)\n",
              detection_rms, bias.x(), bias.y(), count, fit.distortion.k3, truth.distortion.k3);
  EXPECT_LT(detection_rms, 0.2);
  const std::array<int, 9>& cells = calibration->coverage.corners_per_cell;
  std::printf("corners per image cell (3x3, row-major): %d %d %d / %d %d %d / %d %d %d; %zu empty\n", cells[0],
              cells[1], cells[2], cells[3], cells[4], cells[5], cells[6], cells[7], cells[8],
              calibration->coverage.empty_cells.size());
  // The same calibration on the exact corners: what the views determine without detection error.
  const Result<calib::CameraCalibration> exact =
      calib::CalibrateCamera(exact_corners, views.board, views.width, views.height);
  ASSERT_TRUE(exact.ok()) << exact.error().message();
  std::printf("on exact corners: fx %.4f fy %.4f cx %.4f cy %.4f k1 %.5f k2 %.5f k3 %.5f rms %.5f px\n",
              exact->camera.fx, exact->camera.fy, exact->camera.cx, exact->camera.cy, exact->camera.distortion.k1,
              exact->camera.distortion.k2, exact->camera.distortion.k3, exact->rms_px);
  EXPECT_NEAR(exact->camera.fx, truth.fx, 1e-4 * truth.fx);
  // With k3 held at 0 (the lens has none), k2 and the principal point are no longer traded against k3.
  calib::CameraCalibrationOptions no_k3;
  no_k3.fix_k3 = true;
  const Result<calib::CameraCalibration> fixed =
      calib::CalibrateCamera(detected, views.board, views.width, views.height, no_k3);
  ASSERT_TRUE(fixed.ok()) << fixed.error().message();
  std::printf("k3 fixed: fx %.3f fy %.3f cx %.3f cy %.3f k1 %.4f k2 %.4f rms %.4f px\n", fixed->camera.fx,
              fixed->camera.fy, fixed->camera.cx, fixed->camera.cy, fixed->camera.distortion.k1,
              fixed->camera.distortion.k2, fixed->rms_px);
  EXPECT_NEAR(fixed->camera.fx, truth.fx, 1e-3 * truth.fx);
  EXPECT_NEAR(fit.fx, truth.fx, 1e-3 * truth.fx);
  EXPECT_NEAR(fit.fy, truth.fy, 1e-3 * truth.fy);
  EXPECT_LT(calibration->rms_px, 0.3);
  EXPECT_GE(calibration->coverage.max_tilt_deg, 30.0);
}

TEST(CalibSim, StereoBaselineFromRenderedBoard) {
  const StereoViews& views = RenderedStereoViews();
  ASSERT_EQ(views.left.size(), StereoBoardPoses().size());
  const Result<calib::StereoCalibration> stereo =
      calib::CalibrateStereo(views.left, views.right, views.board, views.width, views.height);
  ASSERT_TRUE(stereo.ok()) << stereo.error().message();
  const double true_baseline = views.right_from_left_true.translation().norm();
  const double rotation_error_deg =
      AngleDeg(stereo->right_from_left.rotation().inverse() * views.right_from_left_true.rotation());
  std::printf(
      "stereo: baseline %.6f m (true %.6f m, error %.4f %%), rotation error %.4f deg, rms %.4f px, "
      "rectified row error %.4f px\n",
      stereo->baseline_m, true_baseline, 100.0 * (stereo->baseline_m / true_baseline - 1.0), rotation_error_deg,
      stereo->rms_px, stereo->rectified_row_error_px);
  EXPECT_NEAR(stereo->baseline_m, true_baseline, 1e-3 * true_baseline);
  EXPECT_LT(stereo->rectified_row_error_px, 0.5);
  EXPECT_LT(rotation_error_deg, 0.1);
}

// ---------------------------------------------------------------------------------------------------
// Stripe detection on the narrow-band image.

// The stripe's sub-pixel centre in every row of a narrow-band frame: the grey values are linearised
// with the camera's gamma, the ambient light is subtracted (the same camera's laser-off frame when
// `laser_off` is given, as a real scanner takes one; otherwise the row's median), and the centroid of
// the values above a fifth of the peak within +-4 px of the brightest pixel is taken. Rows whose peak is
// below `min_peak` (linear, 0..1) above the ambient have no stripe. One point per row, top to bottom.
std::vector<Vector2d> DetectStripe(const sim::CameraFrame& frame, double min_peak,
                                   const sim::CameraFrame* laser_off = nullptr) {
  const Image& image = frame.image;
  PRESIGHT_CHECK(image.format() == PixelFormat::kGrey8, "a narrow-band frame is grey");
  const double gamma = frame.effects.gamma;
  std::vector<double> lut(256);
  for (int g = 0; g < 256; ++g) lut[g] = std::pow(g / 255.0, gamma);
  std::vector<Vector2d> points;
  std::vector<double> row(image.width()), sorted;
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) row[x] = lut[image.At<uint8_t>(x, y)];
    if (laser_off != nullptr) {
      for (int x = 0; x < image.width(); ++x) row[x] -= lut[laser_off->image.At<uint8_t>(x, y)];
    } else {
      sorted = row;
      std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
      const double ambient = sorted[sorted.size() / 2];
      for (double& v : row) v -= ambient;
    }
    const int peak_x = static_cast<int>(std::max_element(row.begin(), row.end()) - row.begin());
    const double peak = row[peak_x];
    if (peak < min_peak || peak_x < 4 || peak_x >= image.width() - 4) continue;
    double sum = 0.0, weighted = 0.0;
    for (int x = peak_x - 4; x <= peak_x + 4; ++x) {
      if (row[x] < 0.2 * peak) continue;
      sum += row[x];
      weighted += row[x] * x;
    }
    points.emplace_back(weighted / sum, y);
  }
  return points;
}

// The narrow-band frame of `camera` with every laser off (the ambient light through the filter), with
// camera noise drawn from `seed`.
sim::CameraFrame RenderLaserOff(sim::Renderer& renderer, const model::SceneSnapshot& snapshot, std::string_view camera,
                                uint64_t seed) {
  model::SceneSnapshot dark = snapshot;
  for (model::PosedLaser& laser : dark.lasers) laser.spec.on = false;
  model::PosedCamera narrow = *snapshot.FindCamera(camera);
  narrow.spec.effects.narrow_band_690nm = true;
  const sim::RenderOptions saved = renderer.options();
  sim::RenderOptions options = saved;
  options.seed = seed;
  renderer.SetOptions(options);
  Result<sim::CameraFrame> frame = renderer.RenderCamera(dark, narrow);
  renderer.SetOptions(saved);
  PRESIGHT_CHECK(frame.ok(), "the laser-off frame renders");
  return *std::move(frame);
}

// ---------------------------------------------------------------------------------------------------
// Test 3: the laser plane from the stripe on a plain plane at known poses.

TEST(CalibSim, LaserPlaneFromStripeOnKnownPlanes) {
  model::Scene scene = ChessboardScene();
  // The chessboard scene has no laser: a projector 0.25 m to the right of the stereo mount, its light
  // plane vertical, turned 14 degrees towards the cameras' line of sight. Its power is chosen so that
  // the stripe on the grey backdrop stays below saturation.
  model::LaserSpec laser;
  laser.name = "laser";
  laser.parent = "stereo_mount";  // x forward, y left, z up
  const double yaw = DegToRad(14.0);
  Eigen::Matrix3d axes;
  axes.col(0) = Vector3d::UnitZ();                             // laser x: up (the fan)
  axes.col(1) = Vector3d(std::sin(yaw), -std::cos(yaw), 0.0);  // laser y: the plane's normal
  axes.col(2) = Vector3d(std::cos(yaw), std::sin(yaw), 0.0);   // laser z: forward
  laser.parent_from_laser = Rigid3(axes, Vector3d(0.0, -0.25, 0.0));
  laser.fan_angle = DegToRad(30.0);
  laser.line_width = 0.001;
  laser.power = 0.008;
  scene.lasers.push_back(laser);
  // The board leaves the view; the backdrop (a large grey plane) is the target, moved to three poses.
  scene.objects[scene.FindObject("chessboard")].parent_from_object = Rigid3::Translation(Vector3d(8.0, 0.0, 1.2));
  const int backdrop = scene.FindObject("backdrop");
  const Rigid3 object_from_wall = scene.objects[backdrop].parts[0].object_from_part;
  struct TargetPose {
    double distance_m, yaw_deg, pitch_deg;
  };
  const std::vector<TargetPose> targets = {{0.8, 20.0, 0.0}, {1.1, -15.0, 10.0}, {1.4, 5.0, -15.0}};

  sim::RenderOptions options = BoardRenderOptions(testing::kTestSeed + 3);
  options.samples_per_pixel = 1;  // the laser is supersampled on its own; the ambient needs no edges
  sim::Renderer renderer(options);
  const model::SceneState state = scene.InitialState();
  std::vector<calib::StripeObservation> observations;
  CameraModel camera;
  Rigid3 camera_from_world;
  std::optional<Plane> light_plane_in_camera;
  for (const TargetPose& t : targets) {
    // The wall faces the cameras (its +z towards -x), turned about the world's z and y.
    const Eigen::Matrix3d turn = (Eigen::AngleAxisd(DegToRad(t.yaw_deg), Vector3d::UnitZ()) *
                                  Eigen::AngleAxisd(DegToRad(t.pitch_deg), Vector3d::UnitY()))
                                     .toRotationMatrix();
    const Rigid3 world_from_wall_at_rest = Rigid3(object_from_wall.rotation(), Vector3d(t.distance_m, 0.0, 1.2));
    const Rigid3 world_from_wall(turn * world_from_wall_at_rest.RotationMatrix(),
                                 world_from_wall_at_rest.translation());
    scene.objects[backdrop].parent_from_object = world_from_wall * object_from_wall.Inverse();
    Result<model::SceneSnapshot> snapshot = scene.Snapshot(state);
    ASSERT_TRUE(snapshot.ok()) << snapshot.error().message();
    Result<sim::StripeFrame> stripe = renderer.RenderStripe(*snapshot, "laser", "left");
    ASSERT_TRUE(stripe.ok()) << stripe.error().message();
    camera = stripe->frame.model;
    camera_from_world = stripe->frame.world_from_camera.Inverse();
    // The target plane from the scene (the posed part), and the true light plane: the laser's x-z plane.
    Rigid3 world_from_part;
    for (const model::PosedPart& part : snapshot->parts) {
      if (part.name == "backdrop/wall") world_from_part = part.world_from_part;
    }
    const std::optional<Plane> wall_in_world =
        Plane::FromPointAndNormal(world_from_part.translation(), world_from_part.RotateVector(Vector3d::UnitZ()));
    ASSERT_TRUE(wall_in_world.has_value());
    const model::PosedLaser& posed_laser = *snapshot->FindLaser("laser");
    const std::optional<Plane> light_in_world = Plane::FromPointAndNormal(
        posed_laser.world_from_laser.translation(), posed_laser.world_from_laser.RotateVector(Vector3d::UnitY()));
    ASSERT_TRUE(light_in_world.has_value());
    light_plane_in_camera = TransformPlane(camera_from_world, *light_in_world);

    calib::StripeObservation observation;
    observation.pixels = DetectStripe(stripe->frame, 0.05);
    observation.target_plane_in_camera = TransformPlane(camera_from_world, *wall_in_world);
    // The detected stripe against the true one, row by row.
    double worst_px = 0.0, sum_sq = 0.0;
    int compared = 0;
    for (const Vector2d& p : observation.pixels) {
      for (const sim::StripePoint& truth : stripe->points) {
        if (truth.row != p.y()) continue;
        const double e = std::abs(truth.column - p.x());
        if (e > 3.0) continue;
        worst_px = std::max(worst_px, e);
        sum_sq += e * e;
        ++compared;
      }
    }
    std::printf("laser target %.1f m: %zu stripe rows detected (%zu true), centre error rms %.4f px, worst %.4f px\n",
                t.distance_m, observation.pixels.size(), stripe->points.size(),
                compared > 0 ? std::sqrt(sum_sq / compared) : 0.0, worst_px);
    ASSERT_GT(observation.pixels.size(), 150u);
    observations.push_back(std::move(observation));
  }
  const Result<calib::LaserPlaneFit> fit = calib::FitLaserPlaneToObservations(camera, observations);
  ASSERT_TRUE(fit.ok()) << fit.error().message();
  const double cos_angle = std::min(1.0, std::abs(fit->plane.normal().dot(light_plane_in_camera->normal())));
  const double angle_deg = RadToDeg(std::acos(cos_angle));
  // The fitted plane's offset, compared at the point of the true plane nearest the camera's axis at 1 m.
  const Vector3d on_true = light_plane_in_camera->Project(Vector3d(0.0, 0.0, 1.0));
  const double offset_m = std::abs(fit->plane.SignedDistance(on_true));
  std::printf(
      "laser plane: normal error %.5f deg, offset error %.4f mm at the image centre, fit rms %.4f mm over %zu "
      "points\n",
      angle_deg, 1e3 * offset_m, 1e3 * fit->rms_m, fit->points.size());
  EXPECT_LT(angle_deg, 0.05);
  EXPECT_LT(offset_m, 1e-3);
}

// ---------------------------------------------------------------------------------------------------
// Test 4: hand-eye, the camera carried by the robot, the board fixed.

TEST(CalibSim, HandEyeWithCameraOnTheFlange) {
  model::Scene scene = ChessboardScene();
  const calib::BoardSpec board = BoardOf(scene);
  const Rigid3 world_from_board = scene.objects[scene.FindObject("chessboard")].parent_from_object;
  Result<model::SceneSnapshot> snapshot = scene.Snapshot(scene.InitialState());
  ASSERT_TRUE(snapshot.ok()) << snapshot.error().message();
  // The chessboard scene has no robot, and the frame "robot.flange" exists only in a scene that draws the
  // arm: the arm is simulated here with robot::Puma560 (not drawn), its base 0.35 m behind the stereo
  // mount, and the camera (the left camera's model and effects) is rendered where the flange carries it.
  // The wanted camera poses look at the board; inverse kinematics gives the joints, forward kinematics
  // the true flange pose.
  robot::Puma560 arm;
  const Rigid3 world_from_base = Rigid3::Translation(Vector3d(-0.35, 0.0, 1.0));
  const Rigid3 flange_from_camera(
      Eigen::Quaterniond(Eigen::AngleAxisd(DegToRad(12.0), Vector3d(1.0, -0.5, 0.3).normalized())),
      Vector3d(0.03, -0.02, 0.08));
  const model::PosedCamera& left = *snapshot->FindCamera("left");
  const double s = board.square_m;
  const Vector3d board_centre =
      world_from_board * Vector3d(0.5 * (board.columns - 1) * s, 0.5 * (board.rows - 1) * s, 0);

  struct View {
    double azimuth_deg, elevation_deg, roll_deg;
  };
  const std::vector<View> views = {{-25, 0, 0},   {25, 0, 10},    {0, -20, -10}, {0, 20, 20}, {-20, 15, -20},
                                   {20, -15, 15}, {-15, -15, 30}, {15, 15, -30}, {0, 0, 30},  {10, 5, -25}};
  std::mt19937_64 rng(testing::kTestSeed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const double sigma_t = 0.2e-3, sigma_r = DegToRad(0.02);
  sim::Renderer renderer(BoardRenderOptions(testing::kTestSeed + 4));
  std::vector<Rigid3> base_from_flange_measured, base_from_flange_exact, camera_from_target;
  calib::HandEyeBoardObservations observations;
  observations.camera = left.spec.model;
  observations.corners_in_target = board.CornersInBoard();
  int index = 0;
  for (const View& v : views) {
    const double az = DegToRad(v.azimuth_deg), el = DegToRad(v.elevation_deg);
    // The board faces -x: the camera 0.7 m in front of it, seen from the given direction.
    const Vector3d eye =
        board_centre - 0.7 * Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), -std::sin(el));
    const Rigid3 world_from_camera_wanted(LookAtRotation(eye, board_centre, DegToRad(v.roll_deg)), eye);
    const Rigid3 base_from_flange_wanted =
        world_from_base.Inverse() * world_from_camera_wanted * flange_from_camera.Inverse();
    Result<std::vector<robot::IkSolution>> ik = arm.InverseKinematicsAll(base_from_flange_wanted);
    ASSERT_TRUE(ik.ok()) << "view " << index << ": " << ik.error().message();
    const robot::JointVector q = ik->front().q;
    const Rigid3 base_from_flange = arm.BaseFromFlange(q);  // the robot's true pose from its joints
    model::PosedCamera camera = left;
    camera.spec.name = "hand";
    camera.world_from_camera = world_from_base * base_from_flange * flange_from_camera;
    Result<sim::CameraFrame> frame = renderer.RenderCamera(*snapshot, camera);
    ASSERT_TRUE(frame.ok()) << frame.error().message();
    const auto corners = DetectInBoardOrder(*frame, board, world_from_board);
    ASSERT_TRUE(corners.has_value()) << "view " << index << ": board not found";
    Result<Rigid3> pose = calib::EstimateBoardPose(*corners, board, camera.spec.model);
    ASSERT_TRUE(pose.ok()) << pose.error().message();
    camera_from_target.push_back(*pose);
    observations.corners_px.push_back(*corners);
    // What the controller reports: the pose with 0.2 mm and 0.02 degree noise (per axis, sigma).
    const Vector3d dr(normal(rng), normal(rng), normal(rng));
    const Vector3d dt(normal(rng), normal(rng), normal(rng));
    base_from_flange_exact.push_back(base_from_flange);
    base_from_flange_measured.push_back(base_from_flange * Rigid3(RotationExp(sigma_r * dr), sigma_t * dt));
    ++index;
  }
  const Rigid3 base_from_target_true = world_from_base.Inverse() * world_from_board;
  const auto check = [&](const char* name, const Result<calib::HandEyeResult>& result) {
    ASSERT_TRUE(result.ok()) << name << ": " << result.error().message();
    const double rot_deg = AngleDeg(result->gripper_from_camera.rotation().inverse() * flange_from_camera.rotation());
    const double trans_m = (result->gripper_from_camera.translation() - flange_from_camera.translation()).norm();
    const double target_rot_deg =
        AngleDeg(result->base_from_target.rotation().inverse() * base_from_target_true.rotation());
    const double target_trans_m = (result->base_from_target.translation() - base_from_target_true.translation()).norm();
    std::printf(
        "%s (%s): gripper_from_camera error %.4f deg, %.4f mm; base_from_target error %.4f deg, %.4f mm; "
        "residual rms %.4f deg, %.4f mm; rejected %zu\n",
        name, calib::HandEyeMethodName(result->method).c_str(), rot_deg, 1e3 * trans_m, target_rot_deg,
        1e3 * target_trans_m, result->rotation_residual_deg, 1e3 * result->translation_residual_m,
        result->rejected.size());
    EXPECT_LT(rot_deg, 0.1) << name;
    EXPECT_LT(trans_m, 1e-3) << name;
    EXPECT_LT(target_rot_deg, 0.1) << name;
    EXPECT_LT(target_trans_m, 1e-3) << name;
  };
  check("AX=XB", calib::CalibrateHandEye(base_from_flange_measured, camera_from_target));
  check("AX=ZB", calib::CalibrateRobotWorldHandEye(base_from_flange_measured, camera_from_target));
  // The reprojection cost trusts the robot poses: with the noisy ones its solution fits the corners
  // better than the truth does (0.680 px against 0.767 px) but is 0.55 degrees off, the robot's 0.02
  // degree noise being amplified along the direction the views barely observe (a turn of the camera
  // about the board centre, which every view looks at from 0.7 m). With exact robot poses it is the
  // most accurate of the costs, which checks the corner path end to end.
  check("AX=XB, corners, exact robot poses",
        calib::CalibrateHandEye(base_from_flange_exact, camera_from_target, {}, {}, &observations));
}

// ---------------------------------------------------------------------------------------------------
// Test 5: stripe correspondences through the bilinear constraint on the work cell.

TEST(CalibSim, BilinearStripeMatchingOnTheWorkcell) {
  Result<model::Scene> loaded = model::LoadBuiltinScene("workcell");
  ASSERT_TRUE(loaded.ok()) << loaded.error().message();
  model::Scene scene = *std::move(loaded);
  // The work cell's laser (1 W/rad) saturates the stripe at 8 bits on every surface; at 0.05 W/rad the
  // stripe on the light parts peaks below saturation and the one on the dark motor housing still stands
  // about 60 grey levels above the ambient (the geometry is unchanged).
  for (model::LaserSpec& laser : scene.lasers) laser.power = 0.05;
  Result<model::SceneSnapshot> snapshot = scene.Snapshot(scene.InitialState());
  ASSERT_TRUE(snapshot.ok()) << snapshot.error().message();
  sim::RenderOptions options = BoardRenderOptions(testing::kTestSeed + 5);
  options.samples_per_pixel = 1;
  options.lighting.texel_size = 0.1;
  sim::Renderer renderer(options);
  Result<sim::StripeFrame> left = renderer.RenderStripe(*snapshot, "laser", "left");
  ASSERT_TRUE(left.ok()) << left.error().message();
  Result<sim::StripeFrame> right = renderer.RenderStripe(*snapshot, "laser", "right");
  ASSERT_TRUE(right.ok()) << right.error().message();

  // Stripe pixels per row, undistorted to the ideal pinhole of the same K (the bilinear constraint
  // holds for pinholes).
  const auto ideal = [](const sim::CameraFrame& frame, const std::vector<Vector2d>& pixels) {
    std::vector<Vector2d> out;
    for (const Vector2d& p : pixels) {
      const std::optional<Vector3d> n = frame.model.UnprojectToNormalized(p);
      PRESIGHT_CHECK(n.has_value(), "a stripe pixel undistorts");
      out.emplace_back(frame.model.fx * n->x() + frame.model.cx, frame.model.fy * n->y() + frame.model.cy);
    }
    return out;
  };
  const sim::CameraFrame left_off = RenderLaserOff(renderer, *snapshot, "left", testing::kTestSeed + 51);
  const sim::CameraFrame right_off = RenderLaserOff(renderer, *snapshot, "right", testing::kTestSeed + 52);
  const std::vector<Vector2d> left_detected = DetectStripe(left->frame, 0.02, &left_off);
  const std::vector<Vector2d> right_detected = DetectStripe(right->frame, 0.02, &right_off);
  const std::vector<Vector2d> left_ideal = ideal(left->frame, left_detected);
  const std::vector<Vector2d> right_ideal = ideal(right->frame, right_detected);
  const ProjectionMatrix p_left =
      ProjectionMatrix::FromCamera(left->frame.model.IntrinsicMatrix(), left->frame.world_from_camera.Inverse());
  const ProjectionMatrix p_right =
      ProjectionMatrix::FromCamera(right->frame.model.IntrinsicMatrix(), right->frame.world_from_camera.Inverse());
  calib::StripeMatchOptions match_options;
  // A right stripe point with no crossing counts as on the epipolar line within this distance (a stripe
  // end). The default 1 px pairs the last right point with a left row whose partner lies 0.84 px beyond
  // the right stripe's end (below the image): with the stripe at 0.3 px per row to the epipolar lines
  // and 66 mm of depth per pixel of disparity at 3 m, that pair is 17 mm off. Half a pixel bounds this
  // error at the stripe's ends to about 1 cm here.
  match_options.max_epipolar_distance_px = 0.5;
  match_options.min_depth_m = 0.5;
  match_options.max_depth_m = 6.0;
  const Result<calib::StripeMatchResult> matched =
      calib::MatchStripe(p_left, p_right, left_ideal, right_ideal, match_options);
  ASSERT_TRUE(matched.ok()) << matched.error().message();

  // Each triangulated point against the simulator's true stripe: its distance from the true stripe as
  // a polyline (segments between true points of neighbouring rows on one part) near its left row. The
  // true stripe is sampled on the rows' centre lines, so at an object's edge a pixel row can show stripe
  // light that its centre line misses; the segments of the rows within +-3 rows cover that.
  std::vector<std::pair<Vector3d, Vector3d>> segments;  // with the row of their upper end
  std::vector<int> segment_rows;
  for (std::size_t i = 0; i < left->points.size(); ++i) {
    const sim::StripePoint& a = left->points[i];
    segments.emplace_back(a.point_in_world, a.point_in_world);
    segment_rows.push_back(static_cast<int>(a.row));
    for (std::size_t j = i + 1; j < left->points.size() && left->points[j].row <= a.row + 1; ++j) {
      const sim::StripePoint& b = left->points[j];
      if (b.row == a.row + 1 && b.part_id == a.part_id) {
        segments.emplace_back(a.point_in_world, b.point_in_world);
        segment_rows.push_back(static_cast<int>(a.row));
      }
    }
  }
  const auto distance_to_segment = [](const Vector3d& p, const Vector3d& a, const Vector3d& b) {
    const Vector3d d = b - a;
    const double len_sq = d.squaredNorm();
    const double t = len_sq > 0.0 ? std::clamp((p - a).dot(d) / len_sq, 0.0, 1.0) : 0.0;
    return (p - (a + t * d)).norm();
  };
  int wrong = 0, compared = 0;
  double worst_m = 0.0, sum_sq = 0.0;
  for (const calib::StripeMatch& m : matched->matches) {
    const int row = static_cast<int>(left_detected[m.left_index].y());
    double best = 1e300;
    for (std::size_t k = 0; k < segments.size(); ++k) {
      if (std::abs(segment_rows[k] - row) > 3) continue;
      best = std::min(best, distance_to_segment(m.point_in_world, segments[k].first, segments[k].second));
    }
    ++compared;
    worst_m = std::max(worst_m, best);
    sum_sq += best * best;
    if (best > 0.01) ++wrong;
  }
  std::printf(
      "bilinear: %zu left and %zu right stripe rows detected (%zu true left points), %zu matched "
      "(no crossing %d, out of range %d, ambiguous %d); 3-D error rms %.3f mm, worst %.3f mm, %d pairs > 1 cm\n",
      left_detected.size(), right_detected.size(), left->points.size(), matched->matches.size(),
      matched->num_no_crossing, matched->num_out_of_range, matched->num_ambiguous,
      compared > 0 ? 1e3 * std::sqrt(sum_sq / compared) : 0.0, 1e3 * worst_m, wrong);
  ASSERT_GT(left_detected.size(), 100u);
  EXPECT_EQ(wrong, 0);
  // The depth resolution sets "a few mm": at 3 m, 0.1 px of disparity is 6.6 mm, and the stripe centres
  // are found to about 0.06 px rms (test 3).
  EXPECT_LT(1e3 * std::sqrt(sum_sq / std::max(compared, 1)), 3.0);
  // Most rows on which the simulator sees the stripe are matched.
  std::map<int, int> true_rows;
  for (const sim::StripePoint& p : left->points) true_rows[static_cast<int>(p.row)] = 1;
  EXPECT_GT(matched->matches.size(), 0.9 * true_rows.size()) << true_rows.size() << " rows show the stripe";
}

}  // namespace
}  // namespace presight
