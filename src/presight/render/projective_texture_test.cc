// Projective texture mapping of SceneRenderer (SetSource, DrawProjective), headless.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "presight/image/quality.h"
#include "presight/model/mesh.h"
#include "presight/render/egl_context.h"
#include "presight/render/render_test_scenes.h"
#include "presight/render/scene_renderer.h"
#include "presight/testing/testing.h"

namespace presight::render {
namespace {

using test_scenes::kHeight;
namespace ts = test_scenes;
using test_scenes::kWidth;
constexpr int kWallId = 1;
constexpr int kBoxId = 2;

// A smooth colour pattern on a plane, sRGB 0..255, of the plane-frame point (x, y) [m].
cv::Vec3d Pattern(double x, double y) {
  const double two_pi = 2.0 * std::numbers::pi;
  return cv::Vec3d(128.0 + 70.0 * std::sin(two_pi * x / 0.4), 128.0 + 70.0 * std::cos(two_pi * y / 0.35),
                   128.0 + 50.0 * std::sin(two_pi * (x + y) / 0.5));
}

// The pixels of `labels` equal to `label`, shrunk by `border` pixels.
Mask RegionOf(const Image& labels, int label, int border) {
  cv::Mat region = labels.mat() == label;
  if (border > 0) cv::erode(region, region, cv::Mat(), cv::Point(-1, -1), border);
  return Mask(region);
}

int CountWhere(const Mask& mask, const Image& weight, bool textured) {
  int count = 0;
  for (int v = 0; v < mask.height(); ++v) {
    for (int u = 0; u < mask.width(); ++u) {
      if (mask.IsValid(u, v) && (weight.At<float>(u, v) > 0.0f) == textured) ++count;
    }
  }
  return count;
}

class ProjectiveTextureTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto context = EglContext::CreateHeadless();
    ASSERT_TRUE(context.ok()) << context.error().message();
    context_ = std::move(*context).release();
  }
  static void TearDownTestSuite() {
    delete context_;
    context_ = nullptr;
  }
  void SetUp() override {
    ASSERT_NE(context_, nullptr);
    auto renderer = SceneRenderer::Create();
    ASSERT_TRUE(renderer.ok()) << renderer.error().message();
    renderer_ = std::move(*renderer);
    auto target = RenderTarget::Create(kWidth, kHeight);
    ASSERT_TRUE(target.ok()) << target.error().message();
    target_ = std::move(*target);
    camera_.model = ts::SmallCamera();
    camera_.world_from_camera = ts::WorldFromCamera();
    camera_.near_plane = 0.1;
    camera_.far_plane = 20.0;
  }
  void TearDown() override {
    renderer_.reset();
    target_.reset();
  }

  // The model view of `snapshot` from the camera, unlit: the image a real camera would take of a scene
  // whose appearance is its albedo.
  Image Photograph(const model::SceneSnapshot& snapshot, Image* part_ids = nullptr) {
    DrawOptions options;
    options.shading = Shading::kUnlit;
    EXPECT_TRUE(renderer_->DrawModel(snapshot, camera_, options, *target_).ok());
    if (part_ids != nullptr) *part_ids = *target_->ReadPartIds();
    return *target_->ReadColour();
  }

  SourceImage SourceFrom(const Image& image) {
    SourceImage source;
    source.image = image;
    source.camera = camera_.model;
    source.world_from_camera = camera_.world_from_camera;
    return source;
  }

  // A wall behind everything, and a textured box.
  struct BoxScene {
    std::shared_ptr<const model::TriangleMesh> wall;
    std::shared_ptr<const model::TriangleMesh> box;
    std::vector<model::Material> materials;
    std::vector<model::Texture> textures;
    model::SceneSnapshot At(const Rigid3& world_from_box) const {
      return ts::MakeSnapshot({ts::MakePart(kWallId, wall, 0, ts::FacingCamera(Eigen::Vector3d(0.0, 0.0, 3.0))),
                               ts::MakePart(kBoxId, box, 1, world_from_box)},
                              materials, textures);
    }
  };
  static BoxScene MakeBoxScene() {
    BoxScene scene;
    scene.wall = std::make_shared<const model::TriangleMesh>(model::MakePlane(6.0, 6.0));
    const double size = 0.5;
    scene.box = std::make_shared<const model::TriangleMesh>(model::MakeBox(Eigen::Vector3d(size, size, size)));
    model::Texture texture;
    texture.image = Image(64, 64, PixelFormat::kRgb8);
    for (int y = 0; y < 64; ++y) {
      for (int x = 0; x < 64; ++x) {
        const cv::Vec3d p = Pattern(x / 128.0, y / 128.0);
        texture.image.At<cv::Vec3b>(x, y) = cv::Vec3b(
            cv::saturate_cast<uint8_t>(p[0]), cv::saturate_cast<uint8_t>(p[1]), cv::saturate_cast<uint8_t>(p[2]));
      }
    }
    scene.textures = {texture};
    scene.materials = {ts::Flat({0.1f, 0.6f, 0.1f}), ts::Flat({1.0f, 1.0f, 1.0f}, 0, static_cast<float>(1.0 / size))};
    return scene;
  }

  static EglContext* context_;
  std::unique_ptr<SceneRenderer> renderer_;
  std::unique_ptr<RenderTarget> target_;
  RenderCamera camera_;
};
EglContext* ProjectiveTextureTest::context_ = nullptr;

TEST_F(ProjectiveTextureTest, ReproducesTheSourceImageSeenFromTheSourceCamera) {
  // A distorted source camera photographs a plane with a smooth pattern; drawn from the same pose with
  // the undistorted camera, the prediction is the undistorted photograph.
  CameraModel source_camera = ts::SmallCamera();
  source_camera.distortion.k1 = -0.18;
  source_camera.distortion.k2 = 0.04;
  source_camera.distortion.p1 = 0.0008;
  source_camera.distortion.p2 = -0.0006;
  source_camera.distortion.k3 = 0.01;
  const double size = 8.0;
  auto plane = std::make_shared<const model::TriangleMesh>(model::MakePlane(size, size, 4, 4));
  const Rigid3 world_from_plane = ts::FacingCamera(Eigen::Vector3d(0.1, 0.0, 2.5), 0.4);
  const auto snapshot =
      ts::MakeSnapshot({ts::MakePart(kWallId, plane, 0, world_from_plane)}, {ts::Flat({0.5f, 0.5f, 0.5f})});
  const Rigid3 camera_from_plane = camera_.world_from_camera.Inverse() * world_from_plane;
  const Rigid3 plane_from_camera = camera_from_plane.Inverse();
  const Eigen::Vector3d normal = camera_from_plane.RotateVector(Eigen::Vector3d::UnitZ());
  const Eigen::Vector3d origin = camera_from_plane.translation();
  auto hit = [&](const Eigen::Vector3d& ray) { return Eigen::Vector3d((normal.dot(origin) / normal.dot(ray)) * ray); };

  Image photo(kWidth, kHeight, PixelFormat::kRgb8);
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) {
      const auto ray = source_camera.UnprojectToRay(Eigen::Vector2d(u, v));
      ASSERT_TRUE(ray.has_value());
      const Eigen::Vector3d in_plane = plane_from_camera * hit(*ray);
      const cv::Vec3d p = Pattern(in_plane.x(), in_plane.y());
      photo.At<cv::Vec3b>(u, v) = cv::Vec3b(cv::saturate_cast<uint8_t>(p[0]), cv::saturate_cast<uint8_t>(p[1]),
                                            cv::saturate_cast<uint8_t>(p[2]));
    }
  }
  Image expected(kWidth, kHeight, PixelFormat::kRgb8);
  Mask inside(kWidth, kHeight, false);  // pixels whose surface point the photograph shows, 1 px inside
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) {
      const Eigen::Vector3d point = hit(
          Eigen::Vector3d((u - source_camera.cx) / source_camera.fx, (v - source_camera.cy) / source_camera.fy, 1.0));
      const Eigen::Vector3d in_plane = plane_from_camera * point;
      const cv::Vec3d p = Pattern(in_plane.x(), in_plane.y());
      expected.At<cv::Vec3b>(u, v) = cv::Vec3b(cv::saturate_cast<uint8_t>(p[0]), cv::saturate_cast<uint8_t>(p[1]),
                                               cv::saturate_cast<uint8_t>(p[2]));
      const auto pixel = source_camera.Project(point);
      inside.Set(
          u, v,
          pixel && pixel->x() > 0.5 && pixel->y() > 0.5 && pixel->x() < kWidth - 1.5 && pixel->y() < kHeight - 1.5);
    }
  }
  ASSERT_GT(inside.CountValid(), kWidth * kHeight / 2);

  camera_.model = UndistortedCamera(source_camera);
  SourceImage source = SourceFrom(photo);
  source.camera = source_camera;
  ASSERT_TRUE(renderer_->SetSource(0, source, snapshot).ok());
  ProjectiveOptions options;
  ASSERT_TRUE(renderer_->DrawProjective(snapshot, camera_, options, *target_).ok());
  const Image predicted = *target_->ReadColour();
  const Image weight = *target_->ReadTextureWeight();
  EXPECT_EQ(CountWhere(inside, weight, false), 0);  // everything the photograph shows is textured
  const auto psnr = Psnr(predicted, expected, &inside);
  ASSERT_TRUE(psnr.ok()) << psnr.error().message();
  EXPECT_GT(*psnr, 40.0);
  RecordProperty("psnr_db", std::to_string(*psnr));

  // Ignoring the lens distortion would be visibly wrong.
  source.camera = UndistortedCamera(source_camera);
  ASSERT_TRUE(renderer_->SetSource(0, source, snapshot).ok());
  ASSERT_TRUE(renderer_->DrawProjective(snapshot, camera_, options, *target_).ok());
  const auto wrong = Psnr(*target_->ReadColour(), expected, &inside);
  ASSERT_TRUE(wrong.ok());
  EXPECT_LT(*wrong, 30.0);
  RecordProperty("psnr_without_distortion_db", std::to_string(*wrong));
}

TEST_F(ProjectiveTextureTest, SurfaceHiddenAtCaptureGetsNoTextureFromItsOccluder) {
  auto wall = std::make_shared<const model::TriangleMesh>(model::MakePlane(6.0, 6.0));
  auto box = std::make_shared<const model::TriangleMesh>(model::MakeBox(Eigen::Vector3d(0.5, 0.5, 0.5)));
  const std::vector<model::Material> materials = {ts::Flat({0.1f, 0.6f, 0.1f}), ts::Flat({0.8f, 0.05f, 0.05f})};
  const Rigid3 world_from_wall = ts::FacingCamera(Eigen::Vector3d(0.0, 0.0, 3.0));
  const auto then = ts::MakeSnapshot(
      {ts::MakePart(kWallId, wall, 0, world_from_wall), ts::MakePart(kBoxId, box, 1, ts::InCamera({0.0, 0.0, 2.0}))},
      materials);
  // By t_p the box has gone out of view, revealing the wall behind it.
  const auto now = ts::MakeSnapshot(
      {ts::MakePart(kWallId, wall, 0, world_from_wall), ts::MakePart(kBoxId, box, 1, ts::InCamera({5.0, 0.0, 2.0}))},
      materials);
  Image ids_then;
  const Image photo = Photograph(then, &ids_then);
  ASSERT_TRUE(renderer_->SetSource(0, SourceFrom(photo), then).ok());
  ProjectiveOptions options;
  options.fill_untextured_with_model = false;
  options.draw.clear_srgb = Eigen::Vector3f(0.0f, 0.0f, 1.0f);
  ASSERT_TRUE(renderer_->DrawProjective(now, camera_, options, *target_).ok());
  const Image colour = *target_->ReadColour();
  const Image weight = *target_->ReadTextureWeight();
  const Image ids_now = *target_->ReadPartIds();

  const Mask revealed = RegionOf(ids_then, kBoxId, 2);
  ASSERT_GT(revealed.CountValid(), 500);
  EXPECT_EQ(CountWhere(revealed, weight, true), 0);
  const Mask wall_then = RegionOf(ids_then, kWallId, 2);
  EXPECT_EQ(CountWhere(wall_then, weight, false), 0);
  int red = 0;
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) {
      EXPECT_EQ(ids_now.At<int32_t>(u, v), kWallId);
      const cv::Vec3b& p = colour.At<cv::Vec3b>(u, v);
      if (p[0] > 100 && p[0] > p[1]) ++red;
      if (revealed.IsValid(u, v)) {
        EXPECT_EQ(p, cv::Vec3b(0, 0, 255)) << u << ", " << v;
      }
    }
  }
  EXPECT_EQ(red, 0);
  // A colour-only draw tells the same textured pixels (the colour's alpha) and draws the same colour.
  ProjectiveOptions colour_only = options;
  colour_only.draw.write_depth = false;
  colour_only.draw.write_ids = false;
  ASSERT_TRUE(renderer_->DrawProjective(now, camera_, colour_only, *target_).ok());
  const Mask textured = *target_->ReadTexturedMask();
  EXPECT_EQ(cv::countNonZero(textured.mat() != (weight.mat() > 0.0f)), 0);
  EXPECT_GT(textured.CountValid(), 0);
  EXPECT_EQ(cv::norm(target_->ReadColour()->mat(), colour.mat(), cv::NORM_INF), 0.0);
}

TEST_F(ProjectiveTextureTest, TextureFollowsAPartThatMoved) {
  const BoxScene scene = MakeBoxScene();
  const auto then = scene.At(ts::InCamera({-0.25, 0.05, 2.0}, 0.5));
  const auto now = scene.At(ts::InCamera({0.2, -0.05, 2.1}, 0.35));
  const Image photo = Photograph(then);
  Image ids_now;
  const Image truth = Photograph(now, &ids_now);

  ASSERT_TRUE(renderer_->SetSource(0, SourceFrom(photo), then).ok());
  ASSERT_TRUE(renderer_->DrawProjective(now, camera_, ProjectiveOptions(), *target_).ok());
  const Image predicted = *target_->ReadColour();
  const Image weight = *target_->ReadTextureWeight();
  const Mask box_now = RegionOf(ids_now, kBoxId, 2);
  cv::Mat compared = box_now.mat() & (weight.mat() > 0.0f);
  const Mask textured_box(compared);
  ASSERT_GT(textured_box.CountValid(), box_now.CountValid() / 2);
  const auto psnr = Psnr(predicted, truth, &textured_box);
  ASSERT_TRUE(psnr.ok()) << psnr.error().message();
  EXPECT_GT(*psnr, 30.0);
  RecordProperty("psnr_db", std::to_string(*psnr));

  // Textured as if the box had not moved (the pose at t_p used for t_r), the same pixels are wrong.
  ASSERT_TRUE(renderer_->SetSource(0, SourceFrom(photo), now).ok());
  ASSERT_TRUE(renderer_->DrawProjective(now, camera_, ProjectiveOptions(), *target_).ok());
  const auto static_psnr = Psnr(*target_->ReadColour(), truth, &textured_box);
  ASSERT_TRUE(static_psnr.ok());
  EXPECT_LT(*static_psnr, 20.0);
  RecordProperty("psnr_static_db", std::to_string(*static_psnr));
}

TEST_F(ProjectiveTextureTest, ExcludedPartsGetNoTexture) {
  const BoxScene scene = MakeBoxScene();
  const auto snapshot = scene.At(ts::InCamera({0.0, 0.0, 2.0}, 0.4));
  const Image photo = Photograph(snapshot);
  ASSERT_TRUE(renderer_->SetSource(0, SourceFrom(photo), snapshot).ok());
  ProjectiveOptions options;
  options.untextured_part_ids = {kBoxId};
  ASSERT_TRUE(renderer_->DrawProjective(snapshot, camera_, options, *target_).ok());
  const Image ids = *target_->ReadPartIds();
  const Image weight = *target_->ReadTextureWeight();
  const Mask box = RegionOf(ids, kBoxId, 0);
  const Mask wall = RegionOf(ids, kWallId, 1);
  ASSERT_GT(box.CountValid(), 500);
  EXPECT_EQ(CountWhere(box, weight, true), 0);
  EXPECT_EQ(CountWhere(wall, weight, false), 0);
}

TEST_F(ProjectiveTextureTest, MaskedSourcePixelsAreIgnored) {
  auto wall = std::make_shared<const model::TriangleMesh>(model::MakePlane(6.0, 6.0));
  const auto snapshot =
      ts::MakeSnapshot({ts::MakePart(kWallId, wall, 0, ts::FacingCamera(Eigen::Vector3d(0.0, 0.0, 3.0)))},
                       {ts::Flat({0.3f, 0.3f, 0.3f})});
  SourceImage source = SourceFrom(Photograph(snapshot));
  source.valid = Mask(kWidth, kHeight, true);
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth / 2; ++u) source.valid.Set(u, v, false);
  }
  ASSERT_TRUE(renderer_->SetSource(0, source, snapshot).ok());
  ASSERT_TRUE(renderer_->DrawProjective(snapshot, camera_, ProjectiveOptions(), *target_).ok());
  const Image weight = *target_->ReadTextureWeight();
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) {
      if (u < kWidth / 2 - 1) {
        EXPECT_EQ(weight.At<float>(u, v), 0.0f) << u << ", " << v;
      } else if (u > kWidth / 2 + 1) {
        EXPECT_GT(weight.At<float>(u, v), 0.0f) << u << ", " << v;
      }
    }
  }
}

TEST_F(ProjectiveTextureTest, SourcesBlendByWeight) {
  auto wall = std::make_shared<const model::TriangleMesh>(model::MakePlane(6.0, 6.0));
  const auto snapshot =
      ts::MakeSnapshot({ts::MakePart(kWallId, wall, 0, ts::FacingCamera(Eigen::Vector3d(0.0, 0.0, 3.0), 0.3))},
                       {ts::Flat({0.3f, 0.3f, 0.3f})});
  Image first(kWidth, kHeight, PixelFormat::kRgb8);
  first.mat().setTo(cv::Scalar(200, 50, 50));
  Image second(kWidth, kHeight, PixelFormat::kRgb8);
  second.mat().setTo(cv::Scalar(50, 60, 220));
  ASSERT_TRUE(renderer_->SetSource(0, SourceFrom(first), snapshot).ok());
  ASSERT_TRUE(renderer_->DrawProjective(snapshot, camera_, ProjectiveOptions(), *target_).ok());
  const float single = target_->ReadTextureWeight()->At<float>(kWidth / 2, kHeight / 2);
  ASSERT_GT(single, 0.0f);
  EXPECT_EQ(target_->ReadColour()->At<cv::Vec3b>(kWidth / 2, kHeight / 2), cv::Vec3b(200, 50, 50));

  ASSERT_TRUE(renderer_->SetSource(2, SourceFrom(second), snapshot).ok());
  ASSERT_TRUE(renderer_->DrawProjective(snapshot, camera_, ProjectiveOptions(), *target_).ok());
  EXPECT_NEAR(target_->ReadTextureWeight()->At<float>(kWidth / 2, kHeight / 2), 2.0f * single, 1e-4f * single);
  const cv::Vec3b blended = target_->ReadColour()->At<cv::Vec3b>(kWidth / 2, kHeight / 2);
  const cv::Vec3b a(200, 50, 50);
  const cv::Vec3b b(50, 60, 220);
  // Equal weights: the mean of the two images' (sRGB-encoded) values.
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(blended[c], 0.5 * (a[c] + b[c]), 1.0) << "channel " << c;
  // A source's own weight factor scales its share.
  renderer_->SetSourceWeight(2, 3.0);
  ASSERT_TRUE(renderer_->DrawProjective(snapshot, camera_, ProjectiveOptions(), *target_).ok());
  EXPECT_NEAR(target_->ReadTextureWeight()->At<float>(kWidth / 2, kHeight / 2), 4.0f * single, 1e-4f * single);
  const cv::Vec3b weighted = target_->ReadColour()->At<cv::Vec3b>(kWidth / 2, kHeight / 2);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(weighted[c], 0.25 * a[c] + 0.75 * b[c], 1.0) << "channel " << c;
  renderer_->ClearSource(0);
  EXPECT_FALSE(renderer_->HasSource(0));
  EXPECT_TRUE(renderer_->HasSource(2));
  ASSERT_TRUE(renderer_->DrawProjective(snapshot, camera_, ProjectiveOptions(), *target_).ok());
  EXPECT_EQ(target_->ReadColour()->At<cv::Vec3b>(kWidth / 2, kHeight / 2), b);
}

TEST_F(ProjectiveTextureTest, SourceImagesAreUploadedOncePerSetSource) {
  const BoxScene scene = MakeBoxScene();
  const auto snapshot = scene.At(ts::InCamera({0.0, 0.0, 2.0}, 0.4));
  ASSERT_TRUE(renderer_->SetSource(0, SourceFrom(Photograph(snapshot)), snapshot).ok());
  const RendererStats before = renderer_->stats();
  for (int frame = 0; frame < 4; ++frame) {
    ASSERT_TRUE(renderer_->DrawProjective(snapshot, camera_, ProjectiveOptions(), *target_).ok());
  }
  const RendererStats after = renderer_->stats();
  EXPECT_EQ(after.source_uploads, before.source_uploads);
  EXPECT_EQ(after.resources.mesh_uploads, before.resources.mesh_uploads);
  EXPECT_EQ(after.resources.texture_uploads, before.resources.texture_uploads);
  EXPECT_EQ(after.frames, before.frames + 4);
}

TEST_F(ProjectiveTextureTest, RejectsBadSourcesAndOptions) {
  const auto snapshot = ts::MakeSnapshot({}, {});
  SourceImage source = SourceFrom(Image(kWidth, kHeight, PixelFormat::kRgb8));
  auto status = renderer_->SetSource(kMaxSources, source, snapshot);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.error().message().find("slot 4"), std::string::npos) << status.error().message();
  source.image = Image(kWidth, kHeight - 1, PixelFormat::kRgb8);
  status = renderer_->SetSource(0, source, snapshot);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.error().message().find("160x119"), std::string::npos) << status.error().message();
  source.image = Image(kWidth, kHeight, PixelFormat::kGrey8);
  status = renderer_->SetSource(0, source, snapshot);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.error().message().find("grey8"), std::string::npos) << status.error().message();
  source.image = Image(kWidth, kHeight, PixelFormat::kRgb8);
  source.weight = 0.0;
  status = renderer_->SetSource(0, source, snapshot);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.error().message().find("weight = 0"), std::string::npos) << status.error().message();
  source.weight = 1.0;
  source.valid = Mask(10, 10, true);
  status = renderer_->SetSource(0, source, snapshot);
  ASSERT_FALSE(status.ok());
  EXPECT_NE(status.error().message().find("10x10"), std::string::npos) << status.error().message();

  ProjectiveOptions options;
  options.min_cos_angle = 1.5;
  status = renderer_->DrawProjective(snapshot, camera_, options, *target_);
  ASSERT_FALSE(status.ok());
  EXPECT_EQ(status.error().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(status.error().message().find("min_cos_angle = 1.5"), std::string::npos) << status.error().message();
  options = ProjectiveOptions();
  options.depth_tolerance = -1.0;
  EXPECT_FALSE(options.Validate().ok());
}

}  // namespace
}  // namespace presight::render
