// Geometry of the sim renderer: corners land where the camera model projects them (with distortion),
// depth is exact, id images name the right parts; renders are deterministic per seed; the Embree
// structure builds each mesh once and follows moving parts.
#include "presight/sim/renderer.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "presight/model/mesh.h"
#include "presight/sim/sample_random.h"
#include "presight/sim/sim_test_scenes.h"
#include "presight/testing/testing.h"

namespace presight::sim {
namespace {

using test::LookAt;
using test::Share;
using test::SimpleCamera;
using test::SnapshotBuilder;

constexpr double kSquare = 0.03;
constexpr int kSquaresX = 6, kSquaresY = 5;
constexpr int kBackingPartId = 100;

// A chessboard in the world z = 0 plane: black emissive squares on a white emissive backing 2 mm behind,
// seen by a distorted camera. Black squares are parts 1.. (object 1), the backing part 100 (object 2).
// The saddle point of an X-junction near `guess`: a weighted quadratic fit to a window resampled
// around the current estimate, iterated until the window is centred on the saddle. (cv::cornerSubPix
// is biased by about 0.08 px on these perspective corners; the saddle of a centred fit is not, as the
// antialiased junction is point-symmetric about the corner.)
std::optional<Eigen::Vector2d> SaddlePoint(const cv::Mat& grey, Eigen::Vector2d guess, int radius) {
  const int size = 2 * radius + 1;
  const double sigma = 0.6 * radius;
  for (int iteration = 0; iteration < 50; ++iteration) {
    cv::Mat patch;
    cv::getRectSubPix(grey, cv::Size(size, size),
                      cv::Point2f(static_cast<float>(guess.x()), static_cast<float>(guess.y())), patch, CV_32F);
    Eigen::Matrix<double, 6, 6> normal = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> rhs = Eigen::Matrix<double, 6, 1>::Zero();
    for (int y = 0; y < size; ++y) {
      for (int x = 0; x < size; ++x) {
        const double dx = x - radius, dy = y - radius;
        const double w = std::exp(-(dx * dx + dy * dy) / (2 * sigma * sigma));
        Eigen::Matrix<double, 6, 1> row;
        row << dx * dx, dx * dy, dy * dy, dx, dy, 1.0;
        normal += w * row * row.transpose();
        rhs += w * row * patch.at<float>(y, x);
      }
    }
    const Eigen::Matrix<double, 6, 1> q = normal.ldlt().solve(rhs);
    Eigen::Matrix2d hessian;
    hessian << 2 * q(0), q(1), q(1), 2 * q(2);
    if (hessian.determinant() >= 0) return std::nullopt;  // not a saddle
    const Eigen::Vector2d step = hessian.lu().solve(-Eigen::Vector2d(q(3), q(4)));
    if (step.norm() > radius) return std::nullopt;
    guess += step;
    if (step.norm() < 1e-5) return guess;
  }
  return guess;
}

model::SceneSnapshot Chessboard(const Distortion& distortion) {
  SnapshotBuilder b;
  const int black = b.AddMaterial(Eigen::Vector3f::Zero(), Eigen::Vector3f::Constant(0.05f));
  const int white = b.AddMaterial(Eigen::Vector3f::Zero(), Eigen::Vector3f::Constant(0.8f));
  const auto square = Share(model::MakePlane(kSquare, kSquare));
  int id = 1;
  for (int j = 0; j < kSquaresY; ++j) {
    for (int i = 0; i < kSquaresX; ++i) {
      if ((i + j) % 2 != 0) continue;
      b.AddPart(square, black, Rigid3::Translation({(i + 0.5) * kSquare, (j + 0.5) * kSquare, 0.0}), 1, id++);
    }
  }
  b.AddPart(Share(model::MakePlane(0.3, 0.3)), white, Rigid3::Translation({0.09, 0.075, -0.002}), 2, kBackingPartId);
  const Eigen::Vector3d centre(0.09, 0.075, 0.0);
  model::CameraEffects linear;
  linear.gamma = 1.0;
  b.AddCamera("cam", SimpleCamera(320, 240, 300.0, distortion),
              LookAt(centre + Eigen::Vector3d(0.04, -0.07, 0.42), centre, Eigen::Vector3d::UnitY()), linear);
  return b.Build();
}

Distortion Lens() {
  Distortion d;
  d.k1 = -0.4;
  d.k2 = 0.12;
  d.p1 = 0.0008;
  d.p2 = -0.0005;
  return d;
}

RenderOptions Fast() {
  RenderOptions o;
  o.lighting.indirect_samples = 0;
  o.lighting.direct_samples = 1;
  o.lighting.texel_size = 0.05;
  return o;
}

TEST(Renderer, ChessboardCornersLandWhereTheCameraModelProjectsThem) {
  const model::SceneSnapshot snapshot = Chessboard(Lens());
  RenderOptions options = Fast();
  options.samples_per_pixel = 36;
  Renderer renderer(options);
  const Result<CameraFrame> frame = renderer.RenderCamera(snapshot, "cam");
  ASSERT_TRUE(frame.ok()) << frame.error().message();
  std::vector<cv::Mat> channels;
  cv::split(frame->radiance.mat(), channels);
  const cv::Mat grey = channels[0];
  const model::PosedCamera& camera = snapshot.cameras[0];
  const Rigid3 camera_from_world = camera.world_from_camera.Inverse();
  std::vector<cv::Point2f> corners, expected;
  for (int j = 1; j < kSquaresY; ++j) {
    for (int i = 1; i < kSquaresX; ++i) {
      const std::optional<Eigen::Vector2d> pixel =
          camera.spec.model.Project(camera_from_world * Eigen::Vector3d(i * kSquare, j * kSquare, 0.0));
      ASSERT_TRUE(pixel.has_value());
      expected.emplace_back(static_cast<float>(pixel->x()), static_cast<float>(pixel->y()));
      corners.emplace_back(static_cast<float>(pixel->x() + 0.7), static_cast<float>(pixel->y() - 0.6));
    }
  }
  double worst = 0.0;
  for (std::size_t k = 0; k < corners.size(); ++k) {
    const std::optional<Eigen::Vector2d> found = SaddlePoint(grey, Eigen::Vector2d(corners[k].x, corners[k].y), 3);
    ASSERT_TRUE(found.has_value()) << "corner " << k;
    const double error = std::hypot(found->x() - expected[k].x, found->y() - expected[k].y);
    worst = std::max(worst, error);
    EXPECT_LT(error, 0.05) << "corner " << k << " found at " << found->transpose() << ", projected at " << expected[k];
  }
  RecordProperty("worst_corner_error_px", std::to_string(worst));
  // The image covers the distortion: corners near the edge are far from their pinhole positions.
  double largest_shift = 0.0;
  for (const cv::Point2f& e : expected) {
    const std::optional<Eigen::Vector2d> ideal = camera.spec.model.UndistortPixel(Eigen::Vector2d(e.x, e.y));
    ASSERT_TRUE(ideal.has_value());
    largest_shift = std::max(largest_shift, (*ideal - Eigen::Vector2d(e.x, e.y)).norm());
  }
  EXPECT_GT(largest_shift, 0.5);
}

TEST(Renderer, DepthOfAKnownPlaneIsExactAndIdsNameTheParts) {
  const model::SceneSnapshot snapshot = Chessboard(Lens());
  Renderer renderer(Fast());
  const Result<CameraFrame> frame = renderer.RenderCamera(snapshot, "cam");
  ASSERT_TRUE(frame.ok()) << frame.error().message();
  const model::PosedCamera& camera = snapshot.cameras[0];
  const Rigid3 camera_from_world = camera.world_from_camera.Inverse();
  const Eigen::Vector3d eye = camera.world_from_camera.translation();
  int checked_black = 0, checked_white = 0, checked_none = 0;
  double worst_relative = 0.0;
  for (int y = 0; y < frame->depth.height(); ++y) {
    for (int x = 0; x < frame->depth.width(); ++x) {
      const std::optional<Eigen::Vector3d> ray_in_camera = camera.spec.model.UnprojectToRay(Eigen::Vector2d(x, y));
      ASSERT_TRUE(ray_in_camera.has_value());
      const Eigen::Vector3d direction = camera.world_from_camera.RotateVector(*ray_in_camera);
      const int part_id = frame->part_ids.At<int32_t>(x, y);
      const int object_id = frame->object_ids.At<int32_t>(x, y);
      const float depth = frame->depth.At<float>(x, y);
      // Where the ray meets the board plane z = 0 and the backing z = -0.002.
      const Eigen::Vector3d on_board = eye + (-eye.z() / direction.z()) * direction;
      const Eigen::Vector3d on_backing = eye + ((-0.002 - eye.z()) / direction.z()) * direction;
      const double u = on_board.x() / kSquare, v = on_board.y() / kSquare;
      const bool on_the_board = u > 0 && v > 0 && u < kSquaresX && v < kSquaresY;
      const bool near_edge = std::abs(u - std::round(u)) < 0.02 || std::abs(v - std::round(v)) < 0.02;
      const bool black = on_the_board && (static_cast<int>(u) + static_cast<int>(v)) % 2 == 0;
      const bool inside_backing = std::abs(on_backing.x() - 0.09) < 0.15 && std::abs(on_backing.y() - 0.075) < 0.15;
      if (near_edge || std::abs(std::abs(on_backing.x() - 0.09) - 0.15) < 1e-3 ||
          std::abs(std::abs(on_backing.y() - 0.075) - 0.15) < 1e-3) {
        continue;
      }
      if (black) {
        ASSERT_EQ(object_id, 1) << x << "," << y;
        ASSERT_GE(part_id, 1);
        ASSERT_LT(part_id, kBackingPartId);
        const double z = (camera_from_world * on_board).z();
        worst_relative = std::max(worst_relative, std::abs(depth - z) / z);
        ++checked_black;
      } else if (inside_backing) {
        ASSERT_EQ(part_id, kBackingPartId) << x << "," << y;
        ASSERT_EQ(object_id, 2);
        const double z = (camera_from_world * on_backing).z();
        worst_relative = std::max(worst_relative, std::abs(depth - z) / z);
        ++checked_white;
      } else {
        ASSERT_EQ(part_id, 0) << x << "," << y;
        ASSERT_EQ(object_id, 0);
        ASSERT_TRUE(std::isnan(depth));
        EXPECT_EQ(frame->normals.At<cv::Vec3f>(x, y), cv::Vec3f(0, 0, 0));
        ++checked_none;
      }
    }
  }
  EXPECT_GT(checked_black, 3000);
  EXPECT_GT(checked_white, 3000);
  EXPECT_GT(checked_none, 100);
  // Float precision: the depth image is float32.
  EXPECT_LT(worst_relative, 2e-7);
  // Normals of the board point to +z in the world.
  const cv::Vec3f n = frame->normals.At<cv::Vec3f>(160, 120);
  EXPECT_NEAR(n[2], 1.0f, 1e-6f);
  EXPECT_EQ(frame->camera, "cam");
  EXPECT_EQ(frame->model, camera.spec.model);
}

// A small lit room-corner with a specular sphere, for the determinism tests.
model::SceneSnapshot LitScene(double noise_sigma) {
  SnapshotBuilder b;
  const int grey = b.AddMaterial(Eigen::Vector3f(0.6f, 0.5f, 0.4f));
  const int shiny = b.AddMaterial(Eigen::Vector3f(0.3f, 0.3f, 0.6f), Eigen::Vector3f::Zero(), 0.5f, 20.0f);
  b.AddPart(Share(model::MakePlane(2.0, 2.0)), grey, Rigid3(), 1, 1, "floor");
  b.AddPart(Share(model::MakeSphere(0.2, 16)), shiny, Rigid3::Translation({0.0, 0.0, 0.2}), 2, 2, "ball");
  b.AddAreaLight(Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())), {0.3, 0.2, 1.2}),
                 {0.3, 0.3}, Eigen::Vector3f::Constant(20.0f));
  model::CameraEffects effects;
  effects.noise_sigma = noise_sigma;
  b.AddCamera("cam", SimpleCamera(96, 72, 90.0), LookAt({1.2, -1.0, 0.9}, {0.0, 0.0, 0.2}), effects);
  return b.Build();
}

TEST(Renderer, RendersAreDeterministicPerSeedWhateverTheThreadCount) {
  const model::SceneSnapshot snapshot = LitScene(3.0);
  RenderOptions options;
  options.lighting.texel_size = 0.1;
  options.lighting.indirect_samples = 4;
  options.samples_per_pixel = 4;
  options.seed = 7;
  options.threads = 1;
  Renderer one(options);
  options.threads = 3;
  Renderer three(options);
  options.seed = 8;
  Renderer other(options);
  const Result<CameraFrame> a = one.RenderCamera(snapshot, "cam");
  const Result<CameraFrame> b = three.RenderCamera(snapshot, "cam");
  const Result<CameraFrame> c = other.RenderCamera(snapshot, "cam");
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_EQ(cv::norm(a->image.mat(), b->image.mat(), cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a->radiance.mat(), b->radiance.mat(), cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a->image.mat(), c->image.mat(), cv::NORM_L1), 0.0);
  // The sphere's highlight and the light make a bright, non-trivial image.
  double max_value = 0.0;
  cv::minMaxLoc(a->image.mat().reshape(1), nullptr, &max_value);
  EXPECT_GT(max_value, 100.0);
  // Ground truth does not depend on the seed.
  EXPECT_EQ(cv::norm(a->part_ids.mat(), c->part_ids.mat(), cv::NORM_INF), 0.0);
  cv::Mat depth_a = a->depth.mat().clone(), depth_c = c->depth.mat().clone();
  cv::patchNaNs(depth_a, -1.0);
  cv::patchNaNs(depth_c, -1.0);
  EXPECT_EQ(cv::norm(depth_a, depth_c, cv::NORM_INF), 0.0);
}

TEST(Renderer, PacketTracedFramesEqualFramesTracedOneRayAtATime) {
  const model::SceneSnapshot snapshot = LitScene(3.0);
  RenderOptions options;
  options.lighting.texel_size = 0.1;
  options.lighting.indirect_samples = 4;
  options.seed = 5;
  Renderer packets(options);
  options.packets = false;
  Renderer single(options);
  const Result<CameraFrame> a = packets.RenderCamera(snapshot, "cam");
  const Result<CameraFrame> b = single.RenderCamera(snapshot, "cam");
  ASSERT_TRUE(a.ok() && b.ok());
  // The same hits (refined in double either way), so the same ids, depth, shading and noise.
  EXPECT_EQ(cv::norm(a->part_ids.mat(), b->part_ids.mat(), cv::NORM_INF), 0.0);
  cv::Mat depth_a = a->depth.mat().clone(), depth_b = b->depth.mat().clone();
  cv::patchNaNs(depth_a, -1.0);
  cv::patchNaNs(depth_b, -1.0);
  EXPECT_LE(cv::norm(depth_a, depth_b, cv::NORM_INF), 1e-6);
  EXPECT_LE(cv::norm(a->radiance.mat(), b->radiance.mat(), cv::NORM_INF), 1e-5);
  EXPECT_LE(cv::norm(a->image.mat(), b->image.mat(), cv::NORM_INF), 1.0);
  EXPECT_LE(cv::norm(a->image.mat(), b->image.mat(), cv::NORM_L1), 10.0);
  // Something was drawn.
  EXPECT_GT(cv::countNonZero(a->part_ids.mat()), a->part_ids.width() * a->part_ids.height() / 2);
}

TEST(Renderer, FramesReuseBuffersOnlyOnceTheCallerHasDroppedThem) {
  const model::SceneSnapshot snapshot = LitScene(0.0);
  Renderer renderer(Fast());
  Result<CameraFrame> kept = renderer.RenderCamera(snapshot, "cam");
  ASSERT_TRUE(kept.ok());
  const cv::Mat kept_image = kept->image.mat().clone();
  const cv::Mat kept_depth = kept->depth.mat().clone();
  const uchar* kept_pixels = kept->image.mat().data;
  // A second frame while the first is held gets other pixels, and leaves the first intact.
  Result<CameraFrame> second = renderer.RenderCamera(snapshot, "cam");
  ASSERT_TRUE(second.ok());
  EXPECT_NE(second->image.mat().data, kept_pixels);
  EXPECT_EQ(cv::norm(kept->image.mat(), kept_image, cv::NORM_INF), 0.0);
  cv::Mat depth = kept->depth.mat().clone(), expected = kept_depth;
  cv::patchNaNs(depth, -1.0);
  cv::patchNaNs(expected, -1.0);
  EXPECT_EQ(cv::norm(depth, expected, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(second->image.mat(), kept_image, cv::NORM_INF), 0.0);
  // Once the first frame is dropped, its pixels are reused.
  kept = Error(ErrorCode::kNotFound, "dropped");
  Result<CameraFrame> third = renderer.RenderCamera(snapshot, "cam");
  ASSERT_TRUE(third.ok());
  EXPECT_EQ(third->image.mat().data, kept_pixels);
  EXPECT_EQ(cv::norm(third->image.mat(), kept_image, cv::NORM_INF), 0.0);
}

TEST(SampleStream, SinglePrecisionGaussianIsTheSameDraw) {
  SampleStream a(3, kDomainNoise, 17), b(3, kDomainNoise, 17);
  double sum = 0.0, sum2 = 0.0;
  constexpr int kDraws = 20000;
  for (int i = 0; i < kDraws; ++i) {
    const double exact = a.Gaussian();
    const float fast = b.GaussianFloat();
    ASSERT_NEAR(fast, exact, 2e-5 * (1.0 + std::abs(exact))) << "draw " << i;
    sum += fast;
    sum2 += static_cast<double>(fast) * fast;
  }
  EXPECT_NEAR(sum / kDraws, 0.0, 0.03);
  EXPECT_NEAR(sum2 / kDraws, 1.0, 0.03);
}

TEST(Renderer, UnknownCameraAndBadSnapshotsAreErrors) {
  model::SceneSnapshot snapshot = LitScene(0.0);
  Renderer renderer(Fast());
  const Result<CameraFrame> missing = renderer.RenderCamera(snapshot, "left");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code(), ErrorCode::kNotFound);
  EXPECT_NE(missing.error().message().find("'cam'"), std::string::npos) << missing.error().message();
  snapshot.parts[0].material = 9;
  const Result<CameraFrame> bad = renderer.RenderCamera(snapshot, "cam");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message().find("material 9"), std::string::npos) << bad.error().message();
}

TEST(EmbreeScene, BuildsEachMeshOnceAndFollowsMovingParts) {
  SnapshotBuilder b;
  const int m = b.AddMaterial(Eigen::Vector3f::Constant(0.5f));
  const auto box = Share(model::MakeBox({0.2, 0.2, 0.2}));
  b.AddPart(box, m, Rigid3::Translation({0.0, 0.0, 1.0}), 1, 1);
  b.AddPart(box, m, Rigid3::Translation({1.0, 0.0, 1.0}), 2, 2);
  model::SceneSnapshot snapshot = b.Build();
  EmbreeScene scene;
  scene.Update(snapshot);
  EXPECT_EQ(scene.mesh_geometry_count(), 1);
  EXPECT_EQ(scene.mesh_builds(), 1);
  const Eigen::Vector3d down = -Eigen::Vector3d::UnitZ();
  std::optional<SurfaceHit> hit = scene.Intersect({1.0, 0.0, 3.0}, down, 0.0, 10.0);
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->part_index, 1);
  EXPECT_NEAR(hit->distance, 1.9, 1e-7);  // float mesh vertices
  EXPECT_TRUE(hit->front_face);
  EXPECT_MATRIX_NEAR(hit->geometric_normal_in_world, Eigen::Vector3d::UnitZ(), 1e-12);
  // Move the second box down by 0.5 m: only its transform changes.
  snapshot.parts[1].world_from_part = Rigid3::Translation({1.0, 0.0, 0.5});
  scene.Update(snapshot);
  EXPECT_EQ(scene.mesh_builds(), 1);
  hit = scene.Intersect({1.0, 0.0, 3.0}, down, 0.0, 10.0);
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->distance, 2.4, 1e-7);
  EXPECT_TRUE(scene.Occluded({0.0, 0.0, 3.0}, down, 0.0, 10.0));
  EXPECT_FALSE(scene.Occluded({0.0, 0.0, 3.0}, down, 0.0, 1.5));
  EXPECT_FALSE(scene.Intersect({3.0, 0.0, 3.0}, down, 0.0, 10.0).has_value());
  // A new mesh joins, the old one stays built.
  snapshot.parts[0].mesh = Share(model::MakeSphere(0.1, 8));
  scene.Update(snapshot);
  EXPECT_EQ(scene.mesh_geometry_count(), 2);
  EXPECT_EQ(scene.mesh_builds(), 2);
}

TEST(LightingCacheReuse, RebuildsOnlyWhenTheLightingKeyChanges) {
  model::SceneSnapshot snapshot = LitScene(0.0);
  RenderOptions options = Fast();
  Renderer renderer(options);
  ASSERT_TRUE(renderer.Prepare(snapshot).ok());
  EXPECT_EQ(renderer.lighting().builds(), 1);
  EXPECT_GT(renderer.lighting().texel_count(), 100);
  // Same key (a camera-only change): reused.
  snapshot.cameras[0].world_from_camera = LookAt({1.0, -1.2, 0.8}, {0.0, 0.0, 0.2});
  ASSERT_TRUE(renderer.RenderCamera(snapshot, "cam").ok());
  EXPECT_EQ(renderer.lighting().builds(), 1);
  snapshot.lights[0].light.on = false;
  snapshot.lighting_key = 2;
  const Result<CameraFrame> dark = renderer.RenderCamera(snapshot, "cam");
  ASSERT_TRUE(dark.ok());
  EXPECT_EQ(renderer.lighting().builds(), 2);
  EXPECT_EQ(cv::norm(dark->radiance.mat(), cv::NORM_INF), 0.0);
}

}  // namespace
}  // namespace presight::sim
