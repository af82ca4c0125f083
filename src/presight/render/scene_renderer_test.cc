#include "presight/render/scene_renderer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>

#include "presight/model/mesh.h"
#include "presight/render/egl_context.h"
#include "presight/render/render_test_scenes.h"
#include "presight/testing/testing.h"

namespace presight::render {
namespace {

using test_scenes::kHeight;
namespace ts = test_scenes;
using test_scenes::kWidth;

double SrgbToLinear(double encoded) {
  return encoded <= 0.04045 ? encoded / 12.92 : std::pow((encoded + 0.055) / 1.055, 2.4);
}
double LinearToSrgb(double linear) {
  return linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055;
}

class SceneRendererTest : public ::testing::Test {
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

  static EglContext* context_;
  std::unique_ptr<SceneRenderer> renderer_;
  std::unique_ptr<RenderTarget> target_;
  RenderCamera camera_;
};
EglContext* SceneRendererTest::context_ = nullptr;

TEST_F(SceneRendererTest, DepthReadBackEqualsThePlanesTrueDepth) {
  const double size = 1.5;
  auto plane = std::make_shared<const model::TriangleMesh>(model::MakePlane(size, size));
  const Eigen::Vector3d centre_in_camera(0.05, -0.02, 2.0);
  const double tilt = 0.6;
  const Rigid3 world_from_plane = ts::FacingCamera(centre_in_camera, tilt);
  const auto snapshot = ts::MakeSnapshot({ts::MakePart(4, plane, 0, world_from_plane)}, {ts::Flat({0.5f, 0.5f, 0.5f})});
  ASSERT_TRUE(renderer_->DrawModel(snapshot, camera_, DrawOptions(), *target_).ok());
  auto depth = target_->ReadDepth();
  ASSERT_TRUE(depth.ok()) << depth.error().message();

  const Rigid3 camera_from_plane = camera_.world_from_camera.Inverse() * world_from_plane;
  const Eigen::Vector3d normal = camera_from_plane.RotateVector(Eigen::Vector3d::UnitZ());
  const Eigen::Vector3d origin = camera_from_plane.translation();
  const Rigid3 plane_from_camera = camera_from_plane.Inverse();
  int checked = 0;
  int empty = 0;
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) {
      const Eigen::Vector3d ray((u - camera_.model.cx) / camera_.model.fx, (v - camera_.model.cy) / camera_.model.fy,
                                1.0);
      const double z = normal.dot(origin) / normal.dot(ray);
      const Eigen::Vector3d in_plane = plane_from_camera * (z * ray);
      const double margin = 0.03;  // about two pixels away from the plane's edges
      const float rendered = depth->At<float>(u, v);
      if (std::abs(in_plane.x()) < 0.5 * size - margin && std::abs(in_plane.y()) < 0.5 * size - margin) {
        EXPECT_NEAR(rendered, z, 2e-5 * z) << "pixel " << u << ", " << v;
        ++checked;
      } else if (std::abs(in_plane.x()) > 0.5 * size + margin || std::abs(in_plane.y()) > 0.5 * size + margin) {
        EXPECT_TRUE(std::isinf(rendered)) << "pixel " << u << ", " << v << ": " << rendered;
        ++empty;
      }
    }
  }
  EXPECT_GT(checked, 3000);
  EXPECT_GT(empty, 1000);
}

TEST_F(SceneRendererTest, IdBuffersGivePartsAndFaces) {
  auto box = std::make_shared<const model::TriangleMesh>(model::MakeBox(Eigen::Vector3d(0.3, 0.3, 0.3)));
  const double size = 5.0;
  auto wall = std::make_shared<const model::TriangleMesh>(model::MakePlane(size, size));
  const Rigid3 world_from_left = camera_.world_from_camera * Rigid3::Translation(Eigen::Vector3d(-0.35, 0.1, 2.0));
  const Rigid3 world_from_right = camera_.world_from_camera * Rigid3::Translation(Eigen::Vector3d(0.35, -0.1, 2.2));
  const Rigid3 world_from_wall = ts::FacingCamera(Eigen::Vector3d(0.0, 0.0, 3.0), 0.2);
  const auto snapshot =
      ts::MakeSnapshot({ts::MakePart(3, box, 0, world_from_left), ts::MakePart(9, box, 0, world_from_right),
                        ts::MakePart(5, wall, 0, world_from_wall)},
                       {ts::Flat({0.5f, 0.5f, 0.5f})});
  ASSERT_TRUE(renderer_->DrawModel(snapshot, camera_, DrawOptions(), *target_).ok());
  auto parts = target_->ReadPartIds();
  auto faces = target_->ReadFaceIds();
  ASSERT_TRUE(parts.ok() && faces.ok());

  const Rigid3 camera_from_world = camera_.world_from_camera.Inverse();
  for (const auto& [id, world_from_box] : {std::pair{3, world_from_left}, std::pair{9, world_from_right}}) {
    const auto pixel = camera_.model.Project(camera_from_world * world_from_box.translation());
    ASSERT_TRUE(pixel.has_value());
    const int u = static_cast<int>(std::lround(pixel->x()));
    const int v = static_cast<int>(std::lround(pixel->y()));
    EXPECT_EQ(parts->At<int32_t>(u, v), id);
    const auto face = DecodeFaceId(faces->At<int32_t>(u, v));
    ASSERT_TRUE(face.has_value());
    EXPECT_EQ(face->part_id, id);
    // The box face towards the camera is its -z face (triangles 10 and 11 of MakeBox).
    EXPECT_TRUE(face->triangle == 10 || face->triangle == 11) << face->triangle;
  }
  EXPECT_EQ(parts->At<int32_t>(0, 0), 5);

  // Every wall pixel's triangle is the one its ray hits.
  const Rigid3 wall_from_camera = world_from_wall.Inverse() * camera_.world_from_camera;
  const Eigen::Vector3d normal = wall_from_camera.Inverse().RotateVector(Eigen::Vector3d::UnitZ());
  const Eigen::Vector3d origin = wall_from_camera.Inverse().translation();
  int checked = 0;
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) {
      if (parts->At<int32_t>(u, v) != 5) continue;
      const Eigen::Vector3d ray((u - camera_.model.cx) / camera_.model.fx, (v - camera_.model.cy) / camera_.model.fy,
                                1.0);
      const Eigen::Vector3d hit = wall_from_camera * ((normal.dot(origin) / normal.dot(ray)) * ray);
      int expected = -1;
      for (int t = 0; t < wall->triangle_count(); ++t) {
        const Eigen::Vector3i& tri = wall->triangles[t];
        const Eigen::Vector2d a = wall->positions[tri[0]].head<2>().cast<double>();
        const Eigen::Vector2d b = wall->positions[tri[1]].head<2>().cast<double>();
        const Eigen::Vector2d c = wall->positions[tri[2]].head<2>().cast<double>();
        Eigen::Matrix2d m;
        m << b - a, c - a;
        const Eigen::Vector2d bc = m.inverse() * (hit.head<2>() - a);
        if (bc.minCoeff() > 0.02 && bc.sum() < 0.98) expected = t;
      }
      if (expected < 0) continue;  // near an edge
      const auto face = DecodeFaceId(faces->At<int32_t>(u, v));
      ASSERT_TRUE(face.has_value());
      EXPECT_EQ(face->part_id, 5);
      EXPECT_EQ(face->triangle, expected) << "pixel " << u << ", " << v;
      ++checked;
    }
  }
  EXPECT_GT(checked, 5000);
}

TEST_F(SceneRendererTest, ImageCentroidOfAQuadAgreesWithCameraModelProject) {
  // A quad textured with a smooth blob centred on it: the centroid of the rendered blob is the
  // quad's centre to a small fraction of a pixel whatever its sub-pixel position.
  constexpr int kTexture = 64;
  constexpr double kSigma = 7.0;  // texels
  Image blob(kTexture, kTexture, PixelFormat::kRgb8);
  for (int y = 0; y < kTexture; ++y) {
    for (int x = 0; x < kTexture; ++x) {
      const double r2 = std::pow(x - 31.5, 2) + std::pow(y - 31.5, 2);
      const auto value =
          static_cast<uint8_t>(std::lround(255.0 * LinearToSrgb(std::exp(-0.5 * r2 / (kSigma * kSigma)))));
      blob.At<cv::Vec3b>(x, y) = cv::Vec3b(value, value, value);
    }
  }
  model::Texture texture;
  texture.image = blob;
  const double size = 0.3;  // about 22 pixels at 2 m
  auto quad = std::make_shared<const model::TriangleMesh>(model::MakePlane(size, size));
  DrawOptions options;
  options.shading = Shading::kUnlit;
  double max_error = 0.0;
  for (const Eigen::Vector3d& centre : {Eigen::Vector3d(0.0123, -0.0371, 2.0), Eigen::Vector3d(-0.4031, 0.2577, 2.1),
                                        Eigen::Vector3d(0.3345, 0.1151, 1.9)}) {
    const auto snapshot =
        ts::MakeSnapshot({ts::MakePart(1, quad, 0, ts::FacingCamera(centre, 0.0))},
                         {ts::Flat({1.0f, 1.0f, 1.0f}, 0, static_cast<float>(1.0 / size))}, {texture});
    ASSERT_TRUE(renderer_->DrawModel(snapshot, camera_, options, *target_).ok());
    auto colour = target_->ReadColour();
    ASSERT_TRUE(colour.ok());
    double sum = 0.0;
    Eigen::Vector2d moment = Eigen::Vector2d::Zero();
    for (int v = 0; v < kHeight; ++v) {
      for (int u = 0; u < kWidth; ++u) {
        const double w = SrgbToLinear(colour->At<cv::Vec3b>(u, v)[1] / 255.0);
        sum += w;
        moment += w * Eigen::Vector2d(u, v);
      }
    }
    ASSERT_GT(sum, 10.0);
    const auto expected = camera_.model.Project(centre);
    ASSERT_TRUE(expected.has_value());
    max_error = std::max(max_error, (moment / sum - *expected).norm());
    EXPECT_LT((moment / sum - *expected).norm(), 0.05) << (moment / sum).transpose() << " vs " << expected->transpose();
  }
  RecordProperty("max_centroid_error_px", std::to_string(max_error));
}

TEST_F(SceneRendererTest, ShadingIsSrgbCorrect) {
  auto plane = std::make_shared<const model::TriangleMesh>(model::MakePlane(3.0, 3.0));
  // The plane's normal is the world's up: the hemisphere term is `sky`.
  const Rigid3 world_from_plane = ts::FacingCamera(Eigen::Vector3d(0.0, 0.0, 2.0));
  DrawOptions options;
  options.up_in_world = world_from_plane.RotateVector(Eigen::Vector3d::UnitZ());
  options.sky = 0.8f;
  options.ground = 0.1f;
  const Eigen::Vector3f albedo(0.5f, 0.2f, 0.05f);
  const auto snapshot = ts::MakeSnapshot({ts::MakePart(1, plane, 0, world_from_plane)}, {ts::Flat(albedo)});
  for (const Shading shading : {Shading::kUnlit, Shading::kHemisphere}) {
    options.shading = shading;
    ASSERT_TRUE(renderer_->DrawModel(snapshot, camera_, options, *target_).ok());
    auto colour = target_->ReadColour();
    ASSERT_TRUE(colour.ok());
    const cv::Vec3b& p = colour->At<cv::Vec3b>(kWidth / 2, kHeight / 2);
    const double light = shading == Shading::kUnlit ? 1.0 : 0.8;
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(p[c], 255.0 * LinearToSrgb(light * albedo[c]), 1.0) << "channel " << c;
    }
  }
  // Seen against the up direction, the term is `ground`.
  options.shading = Shading::kHemisphere;
  options.up_in_world = -options.up_in_world;
  ASSERT_TRUE(renderer_->DrawModel(snapshot, camera_, options, *target_).ok());
  auto colour = target_->ReadColour();
  ASSERT_TRUE(colour.ok());
  EXPECT_NEAR(colour->At<cv::Vec3b>(kWidth / 2, kHeight / 2)[0], 255.0 * LinearToSrgb(0.1 * albedo[0]), 1.0);
}

TEST_F(SceneRendererTest, BackFaceCullingKeepsFrontFaces) {
  auto plane = std::make_shared<const model::TriangleMesh>(model::MakePlane(3.0, 3.0));
  const Rigid3 facing = ts::FacingCamera(Eigen::Vector3d(0.0, 0.0, 2.0));
  const Rigid3 away = camera_.world_from_camera * Rigid3::Translation(Eigen::Vector3d(0.0, 0.0, 2.0));
  DrawOptions options;
  options.cull_back_faces = true;
  for (const auto& [pose, drawn] : {std::pair{facing, true}, std::pair{away, false}}) {
    const auto snapshot = ts::MakeSnapshot({ts::MakePart(2, plane, 0, pose)}, {ts::Flat({0.5f, 0.5f, 0.5f})});
    ASSERT_TRUE(renderer_->DrawModel(snapshot, camera_, options, *target_).ok());
    auto parts = target_->ReadPartIds();
    ASSERT_TRUE(parts.ok());
    EXPECT_EQ(parts->At<int32_t>(kWidth / 2, kHeight / 2), drawn ? 2 : 0);
  }
}

TEST_F(SceneRendererTest, GpuResourcesAreUploadedOnceAndReused) {
  auto box = std::make_shared<const model::TriangleMesh>(model::MakeBox(Eigen::Vector3d(0.2, 0.2, 0.2)));
  auto plane = std::make_shared<const model::TriangleMesh>(model::MakePlane(3.0, 3.0));
  model::Texture texture;
  texture.image = Image(8, 8, PixelFormat::kRgb8);
  texture.image.mat().setTo(cv::Scalar(200, 100, 50));
  std::vector<model::PosedPart> parts = {
      ts::MakePart(1, box, 0, camera_.world_from_camera * Rigid3::Translation(Eigen::Vector3d(-0.3, 0.0, 2.0))),
      ts::MakePart(2, box, 0, camera_.world_from_camera * Rigid3::Translation(Eigen::Vector3d(0.3, 0.0, 2.0))),
      ts::MakePart(3, plane, 1, ts::FacingCamera(Eigen::Vector3d(0.0, 0.0, 3.0)))};
  auto snapshot = ts::MakeSnapshot(parts, {ts::Flat({0.5f, 0.5f, 0.5f}), ts::Flat({1.0f, 1.0f, 1.0f}, 0)}, {texture});
  ASSERT_TRUE(renderer_->DrawModel(snapshot, camera_, DrawOptions(), *target_).ok());
  const RendererStats first = renderer_->stats();
  EXPECT_EQ(first.resources.mesh_uploads, 2);  // the two boxes share one mesh
  EXPECT_EQ(first.resources.texture_uploads, 1);
  for (int frame = 0; frame < 5; ++frame) {
    // The parts move; the meshes and textures stay.
    snapshot.parts[0].world_from_part = snapshot.parts[0].world_from_part * Rigid3::Translation({0.01, 0.0, 0.0});
    ASSERT_TRUE(renderer_->DrawModel(snapshot, camera_, DrawOptions(), *target_).ok());
  }
  const RendererStats later = renderer_->stats();
  EXPECT_EQ(later.resources.mesh_uploads, 2);
  EXPECT_EQ(later.resources.texture_uploads, 1);
  EXPECT_EQ(later.frames, 6);
  // Dropping the snapshot's references frees the entries.
  snapshot = model::SceneSnapshot();
  parts.clear();
  box.reset();
  renderer_->resources().ReleaseUnused();
  EXPECT_EQ(renderer_->stats().resources.cached_meshes, 1);    // `plane` is still held here
  EXPECT_EQ(renderer_->stats().resources.cached_textures, 1);  // `texture` is still held here
}

TEST_F(SceneRendererTest, DrawsAnImageOverTheWholeTarget) {
  Image image(kWidth, kHeight, PixelFormat::kRgb8);
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) image.At<cv::Vec3b>(u, v) = cv::Vec3b(u, v, (u * v) % 256);
  }
  ASSERT_FALSE(renderer_->DrawImage(*target_).ok());
  ASSERT_TRUE(renderer_->SetImage(image).ok());
  ASSERT_TRUE(renderer_->DrawImage(*target_).ok());
  auto colour = target_->ReadColour();
  ASSERT_TRUE(colour.ok());
  EXPECT_EQ(cv::norm(colour->mat(), image.mat(), cv::NORM_INF), 0.0);
}

TEST_F(SceneRendererTest, RejectsACameraOfAnotherSize) {
  const auto snapshot = ts::MakeSnapshot({}, {});
  RenderCamera camera = camera_;
  camera.model.width = 100;
  const Status status = renderer_->DrawModel(snapshot, camera, DrawOptions(), *target_);
  ASSERT_FALSE(status.ok());
  EXPECT_EQ(status.error().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(status.error().message().find("100x120"), std::string::npos) << status.error().message();
}

}  // namespace
}  // namespace presight::render
