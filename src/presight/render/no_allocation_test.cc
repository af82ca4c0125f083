// The per-frame path of the rasterizer (DrawModel, DrawProjective, DrawImage) must not allocate once the
// meshes, textures and sources are resident. This test binary replaces the global C++ allocation
// functions with counting ones (testing/allocation_counter.h; the driver's own C allocations are not counted: they are
// the driver's).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <memory>
#include <numbers>

#include "presight/model/mesh.h"
#include "presight/render/egl_context.h"
#include "presight/render/scene_renderer.h"
#include "presight/testing/allocation_counter.h"

namespace presight::render {
namespace {

TEST(SceneRenderer, FramesAllocateNothingAfterWarmUp) {
  auto context = EglContext::CreateHeadless();
  ASSERT_TRUE(context.ok()) << context.error().message();
  auto renderer_or = SceneRenderer::Create();
  ASSERT_TRUE(renderer_or.ok()) << renderer_or.error().message();
  SceneRenderer& renderer = **renderer_or;
  auto target_or = RenderTarget::Create(64, 48);
  ASSERT_TRUE(target_or.ok());
  RenderTarget& target = **target_or;

  RenderCamera camera;
  camera.model.width = 64;
  camera.model.height = 48;
  camera.model.fx = camera.model.fy = 60.0;
  camera.model.cx = 31.5;
  camera.model.cy = 23.5;
  model::Texture texture;
  texture.image = Image(16, 16, PixelFormat::kRgb8);
  texture.image.mat().setTo(cv::Scalar(90, 160, 30));
  model::SceneSnapshot snapshot;
  snapshot.materials = std::make_shared<const std::vector<model::Material>>(std::vector<model::Material>(2));
  snapshot.textures = std::make_shared<const std::vector<model::Texture>>(std::vector<model::Texture>{texture});
  auto box = std::make_shared<const model::TriangleMesh>(model::MakeBox(Eigen::Vector3d(0.4, 0.4, 0.4)));
  auto wall = std::make_shared<const model::TriangleMesh>(model::MakePlane(5.0, 5.0));
  for (int i = 0; i < 3; ++i) {
    model::PosedPart part;
    part.part_id = i + 1;
    part.mesh = i == 0 ? wall : box;
    part.material = i == 0 ? 1 : 0;
    part.world_from_part =
        i == 0 ? Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX())),
                        Eigen::Vector3d(0.0, 0.0, 3.0))
               : Rigid3::Translation(Eigen::Vector3d(-0.4 + 0.8 * (i - 1), 0.0, 2.0));
    snapshot.parts.push_back(part);
  }
  SourceImage source;
  source.image = Image(64, 48, PixelFormat::kRgb8);
  source.camera = camera.model;
  source.camera.distortion.k1 = -0.1;
  ASSERT_TRUE(renderer.SetSource(0, source, snapshot).ok());
  ASSERT_TRUE(renderer.SetImage(source.image).ok());
  ProjectiveOptions options;
  options.untextured_part_ids = {2};
  auto frame = [&] {
    snapshot.parts[1].world_from_part = snapshot.parts[1].world_from_part * Rigid3::Translation({0.001, 0.0, 0.0});
    EXPECT_TRUE(renderer.DrawModel(snapshot, camera, DrawOptions(), target).ok());
    EXPECT_TRUE(renderer.DrawProjective(snapshot, camera, options, target).ok());
    EXPECT_TRUE(renderer.DrawImage(target).ok());
  };
  for (int i = 0; i < 3; ++i) frame();  // warm-up: uploads and reserved storage
  EXPECT_EQ(testing::AllocationsDuring([&] {
              for (int i = 0; i < 20; ++i) frame();
            }),
            0);
}

}  // namespace
}  // namespace presight::render
