// The predictive display on a small scene: a textured wall behind the PUMA, a camera looking at both.
// The "real" images are the model's own exact rendering (the display is tested here, not the
// simulator): what matters is where texture may and may not go.
#include "presight/predict/predictive_display.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "presight/image/quality.h"
#include "presight/model/mesh.h"
#include "presight/render/egl_context.h"
#include "presight/robot/puma560_parameters.h"
#include "presight/testing/testing.h"

namespace presight::predict {
namespace {

constexpr int kWidth = 160;
constexpr int kHeight = 120;

// The arm swung to the side (out of the camera's view) and in front of the wall.
robot::JointVector ArmAway() {
  robot::JointVector q = robot::QNominal();
  q[0] = 2.4;
  return q;
}
robot::JointVector ArmInView() {
  return robot::QNominal();
}

model::Scene WallAndArm() {
  model::Scene scene;
  scene.name = "wall_and_arm";
  model::Texture checker;
  checker.name = "checker";
  checker.image = Image(64, 64, PixelFormat::kRgb8);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const bool dark = ((x / 8) + (y / 8)) % 2 == 0;
      checker.image.mat().at<cv::Vec3b>(y, x) = dark ? cv::Vec3b(40, 90, 200) : cv::Vec3b(230, 220, 120);
    }
  scene.textures.push_back(checker);
  model::Material wall;
  wall.name = "wall";
  wall.albedo = Eigen::Vector3f::Constant(1.0f);
  wall.texture = 0;
  wall.uv_scale = 1.0f;
  model::Material paint;
  paint.name = "paint";
  paint.albedo = Eigen::Vector3f(0.8f, 0.05f, 0.05f);
  scene.materials = {wall, paint};
  model::SceneObject back;
  back.name = "wall";
  back.object_id = 1;
  // A 4 m x 3 m wall 2.5 m in front of the robot base (x forward), facing it.
  back.parent_from_object = Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitY())),
                                   Eigen::Vector3d(2.5, 0.0, 0.5));
  model::Part part;
  part.name = "surface";
  part.part_id = 1;
  part.mesh = std::make_shared<const model::TriangleMesh>(model::MakePlane(4.0, 3.0, 8, 6));
  part.material = 0;
  back.parts.push_back(part);
  scene.objects.push_back(back);
  scene.robot.present = true;
  scene.robot.object_id = 2;
  scene.robot.part_id_base = 10;
  scene.robot.material = 1;
  scene.robot.initial_q = ArmAway();
  return scene;
}

// The camera behind the arm looking at the wall (x forward in the world: camera z along world x).
render::RenderCamera Camera() {
  render::RenderCamera camera;
  camera.model.width = kWidth;
  camera.model.height = kHeight;
  camera.model.fx = camera.model.fy = 110.0;
  camera.model.cx = (kWidth - 1) / 2.0;
  camera.model.cy = (kHeight - 1) / 2.0;
  Eigen::Matrix3d world_from_camera;
  world_from_camera.col(0) = -Eigen::Vector3d::UnitY();  // image right = world -y
  world_from_camera.col(1) = -Eigen::Vector3d::UnitZ();  // image down = world -z
  world_from_camera.col(2) = Eigen::Vector3d::UnitX();   // forward = world x
  camera.world_from_camera = Rigid3(world_from_camera, Eigen::Vector3d(-1.0, 0.0, 0.3));
  return camera;
}

// Every test runs with both texturings: the texture-space memory and projective texture mapping.
class PredictiveDisplayTest : public ::testing::TestWithParam<Texturing> {
 protected:
  void SetUp() override {
    auto context = render::EglContext::CreateHeadless();
    ASSERT_TRUE(context.ok()) << context.error().message();
    context_ = std::move(*context);
    ASSERT_TRUE(context_->MakeCurrent().ok());
    scene_ = WallAndArm();
    ASSERT_TRUE(scene_.Validate().ok()) << scene_.Validate().error().message();
    auto renderer = render::SceneRenderer::Create();
    ASSERT_TRUE(renderer.ok());
    truth_renderer_ = std::move(*renderer);
    auto target = render::RenderTarget::Create(kWidth, kHeight);
    ASSERT_TRUE(target.ok());
    target_ = std::move(*target);
  }

  // The exact image of the scene with the arm at q, and its part ids.
  std::pair<Image, Image> Shoot(const robot::JointVector& q) {
    model::SceneState state = scene_.InitialState();
    state.robot_q = q;
    auto snapshot = scene_.Snapshot(state);
    EXPECT_TRUE(snapshot.ok());
    render::DrawOptions unlit;
    unlit.shading = render::Shading::kUnlit;
    EXPECT_TRUE(truth_renderer_->DrawModel(*snapshot, Camera(), unlit, *target_).ok());
    return {*target_->ReadColour(), *target_->ReadPartIds()};
  }

  ReceivedImage Received(double time, const robot::JointVector& q) {
    ReceivedImage image;
    image.time = time;
    image.image = Shoot(q).first;
    image.camera = Camera().model;
    image.world_from_camera = Camera().world_from_camera;
    image.joints = q;
    return image;
  }

  DisplayOptions Options() const {
    DisplayOptions options;
    options.texturing = GetParam();
    options.projective.draw.shading = render::Shading::kUnlit;
    options.projective.fill_untextured_with_model = false;
    options.projective.draw.write_ids = true;  // the tests look at the parts drawn
    return options;
  }

  // Two displays with the arm commanded away from 0 to 5 s, to compare two ways of using one.
  std::pair<std::unique_ptr<PredictiveDisplay>, std::unique_ptr<PredictiveDisplay>> TwinsWithTheArmAway() {
    auto first = PredictiveDisplay::Create(scene_, Options());
    auto second = PredictiveDisplay::Create(scene_, Options());
    EXPECT_TRUE(first.ok() && second.ok());
    if (!first.ok() || !second.ok()) return {};
    for (PredictiveDisplay* display : {first->get(), second->get()}) {
      EXPECT_TRUE(display->AddCommandedJoints(0.0, ArmAway()).ok());
      EXPECT_TRUE(display->AddCommandedJoints(5.0, ArmAway()).ok());
    }
    return {std::move(*first), std::move(*second)};
  }

  std::unique_ptr<render::EglContext> context_;
  model::Scene scene_;
  std::unique_ptr<render::SceneRenderer> truth_renderer_;
  std::unique_ptr<render::RenderTarget> target_;
};

// Pixels within `band` pixels of the arm in any of `ids` images (part ids >= 10 are the arm): a
// bilinear lookup next to an occluder's silhouette in the source may take a little of its colour.
Mask NearTheArm(const std::vector<const Image*>& ids, int band) {
  cv::Mat arm = cv::Mat::zeros(kHeight, kWidth, CV_8UC1);
  for (const Image* image : ids)
    for (int y = 0; y < kHeight; ++y)
      for (int x = 0; x < kWidth; ++x)
        if (image->mat().at<int32_t>(y, x) >= 10) arm.at<uint8_t>(y, x) = 255;
  cv::Mat near;
  cv::dilate(arm, near, cv::Mat::ones(2 * band + 1, 2 * band + 1, CV_8UC1));
  return Mask(near);
}

// Counts textured pixels of the wall, away from the arm's silhouettes, that show the arm's red.
int RedOnTheWall(const Image& colour, const Mask& textured, const Image& part_ids, const Mask& near_arm) {
  int red = 0;
  for (int y = 0; y < colour.height(); ++y)
    for (int x = 0; x < colour.width(); ++x) {
      if (!textured.mat().at<uint8_t>(y, x) || part_ids.mat().at<int32_t>(y, x) != 1) continue;
      if (near_arm.mat().at<uint8_t>(y, x)) continue;
      const cv::Vec3b c = colour.mat().at<cv::Vec3b>(y, x);
      red += c[0] > 150 && c[1] < 80 && c[2] < 80;
    }
  return red;
}

TEST_P(PredictiveDisplayTest, TheArmMaskKeepsTheArmOffTheBackground) {
  auto display = PredictiveDisplay::Create(scene_, Options());
  ASSERT_TRUE(display.ok()) << display.error().message();
  // The operator commanded the arm into view at t = 1 and away again at t = 3.
  ASSERT_TRUE((*display)->AddCommandedJoints(0.0, ArmInView()).ok());
  ASSERT_TRUE((*display)->AddCommandedJoints(1.0, ArmInView()).ok());
  ASSERT_TRUE((*display)->AddCommandedJoints(3.0, ArmAway()).ok());
  const auto [with_arm, ids_with_arm] = Shoot(ArmInView());
  int arm_pixels = 0;
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) arm_pixels += ids_with_arm.mat().at<int32_t>(y, x) >= 10;
  ASSERT_GT(arm_pixels, 300) << "the arm must be in view at t_r";
  ASSERT_TRUE((*display)->Receive(Received(1.0, ArmInView())).ok());

  ASSERT_TRUE((*display)->Render(3.0, Camera(), *target_).ok());
  const Image colour = *target_->ReadColour();
  const render::TextureMasks masks = *target_->ReadTextureMasks();
  const Image ids = *target_->ReadPartIds();
  const Mask near_arm = NearTheArm({&ids_with_arm, &ids}, 2);
  // No image saw the wall the arm hid at t_r: it shows the model's colour or, near the wall an image
  // saw, a colour inferred from that, but never the arm's.
  int revealed = 0, revealed_seen = 0;
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      if (ids_with_arm.mat().at<int32_t>(y, x) < 10 || ids.mat().at<int32_t>(y, x) != 1) continue;
      // Inside the region the arm covered at t_r (not on its silhouette), away from where it is now.
      bool near_now = false, on_silhouette = false;
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) {
          const int yy = std::clamp(y + dy, 0, kHeight - 1), xx = std::clamp(x + dx, 0, kWidth - 1);
          near_now = near_now || ids.mat().at<int32_t>(yy, xx) >= 10;
          on_silhouette = on_silhouette || ids_with_arm.mat().at<int32_t>(yy, xx) < 10;
        }
      if (on_silhouette) continue;
      if (near_now) continue;
      ++revealed;
      revealed_seen += masks.seen.mat().at<uint8_t>(y, x) != 0;
    }
  EXPECT_GT(revealed, 100);
  EXPECT_EQ(revealed_seen, 0);
  EXPECT_EQ(RedOnTheWall(colour, masks.textured, ids, near_arm), 0);

  // Depth reprojection (D2) freezes the world at t_r: the arm stays where it was.
  ASSERT_TRUE((*display)->RenderDepthReprojection(Camera(), *target_).ok());
  const Image d2_ids = *target_->ReadPartIds();
  int stale_arm = 0;
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) stale_arm += d2_ids.mat().at<int32_t>(y, x) >= 10;
  EXPECT_EQ(stale_arm, arm_pixels);
}

// Receiving in steps (BeginReceive, then ContinueReceive until done) shows what Receive shows.
TEST_P(PredictiveDisplayTest, ReceivingInStepsShowsWhatReceivingAtOnceShows) {
  auto [at_once, in_steps] = TwinsWithTheArmAway();
  ASSERT_TRUE(at_once && in_steps);
  int steps = 0;
  for (const double t_r : {0.5, 1.5}) {
    auto whole = at_once->Receive(Received(t_r, ArmAway()));
    ASSERT_TRUE(whole.ok()) << whole.error().message();
    auto begun = in_steps->BeginReceive(Received(t_r, ArmAway()));
    ASSERT_TRUE(begun.ok()) << begun.error().message();
    EXPECT_EQ(begun->keyframes, whole->keyframes);
    EXPECT_EQ(begun->accuracy.has_value(), whole->accuracy.has_value());
    while (in_steps->receiving()) {
      in_steps->ContinueReceive(4096);
      ++steps;
    }
    EXPECT_FALSE(at_once->receiving());
  }
  // Only the texture-space memory bakes, and so only it has steps.
  EXPECT_EQ(steps > 2, GetParam() == Texturing::kAtlas);
  ASSERT_TRUE(at_once->Render(3.0, Camera(), *target_).ok());
  const Image expected = *target_->ReadColour();
  ASSERT_TRUE(in_steps->Render(3.0, Camera(), *target_).ok());
  EXPECT_EQ(cv::norm(expected.mat(), target_->ReadColour()->mat(), cv::NORM_INF), 0.0);
}

// Warming the shaders up changes nothing the display shows, holds or reports.
TEST_P(PredictiveDisplayTest, WarmingUpChangesNothingTheDisplayShows) {
  auto [warmed, plain] = TwinsWithTheArmAway();
  ASSERT_TRUE(warmed && plain);
  ASSERT_TRUE(warmed->Receive(Received(0.5, ArmAway())).ok());
  ASSERT_TRUE(plain->Receive(Received(0.5, ArmAway())).ok());
  const render::RenderCamera camera = Camera();
  ASSERT_TRUE(warmed->WarmUp(camera.model, camera.world_from_camera).ok());
  if (GetParam() == Texturing::kAtlas) {
    const auto [warmed_atlas, warmed_seen] = *warmed->atlas()->ReadAtlas();
    const auto [plain_atlas, plain_seen] = *plain->atlas()->ReadAtlas();
    EXPECT_GT(plain_seen.CountValid(), 0);
    EXPECT_EQ(cv::norm(warmed_atlas.mat(), plain_atlas.mat(), cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::countNonZero(warmed_seen.mat() != plain_seen.mat()), 0);
  }
  auto warmed_next = warmed->Receive(Received(1.5, ArmAway()));
  auto plain_next = plain->Receive(Received(1.5, ArmAway()));
  ASSERT_TRUE(warmed_next.ok() && plain_next.ok());
  EXPECT_EQ(warmed_next->keyframes, plain_next->keyframes);
  ASSERT_TRUE(warmed_next->accuracy.has_value() && plain_next->accuracy.has_value());
  EXPECT_EQ(warmed_next->accuracy->psnr_db, plain_next->accuracy->psnr_db);
  ASSERT_TRUE(plain->Render(3.0, camera, *target_).ok());
  const Image expected = *target_->ReadColour();
  ASSERT_TRUE(warmed->Render(3.0, camera, *target_).ok());
  EXPECT_EQ(cv::norm(expected.mat(), target_->ReadColour()->mat(), cv::NORM_INF), 0.0);

  CameraModel bad = camera.model;
  bad.fx = -1.0;
  EXPECT_FALSE(warmed->WarmUp(bad, camera.world_from_camera).ok());
}

TEST_P(PredictiveDisplayTest, TextureMemoryKeepsWhatTheNewestImageDoesNotSee) {
  auto display = PredictiveDisplay::Create(scene_, Options());
  ASSERT_TRUE(display.ok()) << display.error().message();
  ASSERT_TRUE((*display)->AddCommandedJoints(0.0, ArmAway()).ok());
  ASSERT_TRUE((*display)->AddCommandedJoints(1.0, ArmAway()).ok());
  ASSERT_TRUE((*display)->AddCommandedJoints(2.0, ArmInView()).ok());
  ASSERT_TRUE((*display)->AddCommandedJoints(3.0, ArmInView()).ok());
  ASSERT_TRUE((*display)->AddCommandedJoints(5.0, ArmAway()).ok());
  // An image with the wall in full, then one with the arm in front of it.
  auto first = (*display)->Receive(Received(0.5, ArmAway()));
  ASSERT_TRUE(first.ok()) << first.error().message();
  EXPECT_FALSE(first->accuracy.has_value());  // nothing to predict it from
  auto second = (*display)->Receive(Received(2.5, ArmInView()));
  ASSERT_TRUE(second.ok()) << second.error().message();
  EXPECT_EQ(second->keyframes, 2);  // the older image still shows wall the newer one does not
  // The monitor predicted the second image from the first: the wall matched (up to the pixels next to
  // the arm's silhouette, where a bilinear lookup mixes in a little of the occluder).
  ASSERT_TRUE(second->accuracy.has_value());
  EXPECT_GT(second->accuracy->psnr_db, 25.0);

  // At t = 5 the arm is away: the whole wall is textured again, from both images.
  ASSERT_TRUE((*display)->Render(5.0, Camera(), *target_).ok());
  const Image colour = *target_->ReadColour();
  const Mask textured = *target_->ReadTexturedMask();
  const Image ids = *target_->ReadPartIds();
  const auto [truth, truth_ids] = Shoot(ArmAway());
  const Image arm_ids_at_t_r = Shoot(ArmInView()).second;
  EXPECT_EQ(RedOnTheWall(colour, textured, ids, NearTheArm({&arm_ids_at_t_r, &ids}, 2)), 0);
  int wall = 0, wall_textured = 0;
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      if (ids.mat().at<int32_t>(y, x) != 1) continue;
      ++wall;
      wall_textured += textured.mat().at<uint8_t>(y, x) != 0;
    }
  EXPECT_GT(wall, kWidth * kHeight / 3);
  EXPECT_GE(wall_textured, wall - wall / 100);  // hidden-surface texture kept: no black faces
  auto psnr = Psnr(colour, truth, &textured);
  ASSERT_TRUE(psnr.ok());
  EXPECT_GT(*psnr, 30.0);
}

TEST_P(PredictiveDisplayTest, StereoGivesTwoEyesAndBadImagesAreRefused) {
  auto display = PredictiveDisplay::Create(scene_, Options());
  ASSERT_TRUE(display.ok());
  ASSERT_TRUE((*display)->AddCommandedJoints(0.0, ArmAway()).ok());
  ASSERT_TRUE((*display)->Receive(Received(0.0, ArmAway())).ok());
  auto right = render::RenderTarget::Create(kWidth, kHeight);
  ASSERT_TRUE(right.ok());
  ASSERT_TRUE((*display)->RenderStereo(1.0, Camera().world_from_camera, Camera().model, 0.064, *target_, **right).ok());
  const Image left_image = *target_->ReadColour();
  const Image right_image = *(*right)->ReadColour();
  auto psnr = Psnr(left_image, right_image);
  ASSERT_TRUE(psnr.ok());
  EXPECT_LT(*psnr, 40.0);  // the eyes differ by the parallax of 64 mm

  ReceivedImage bad = Received(2.0, ArmAway());
  bad.image = Image(10, 10, PixelFormat::kRgb8);
  auto refused = (*display)->Receive(bad);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message().find("160x120"), std::string::npos) << refused.error().message();
  EXPECT_EQ((*display)->memory().keyframes().size(), 1u);  // nothing stored is lost
}

// The model's own colours are calibrated against the real images: the real wall is half as bright as the
// model says; after an image shows part of it for the first time, the part never seen is drawn at about
// the real brightness instead of the model's.
TEST_P(PredictiveDisplayTest, UnseenTexelsTakeTheBrightnessTheImagesShowedOfTheirSurface) {
  if (GetParam() != Texturing::kAtlas) GTEST_SKIP() << "the calibration is the texture-space memory's";
  auto yawed = [](double degrees) {
    render::RenderCamera camera = Camera();
    camera.world_from_camera =
        camera.world_from_camera *
        Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(degrees * M_PI / 180.0, Eigen::Vector3d::UnitY())),
               Eigen::Vector3d::Zero());
    return camera;
  };
  auto darker = [&](double time, const render::RenderCamera& camera) {
    model::SceneState state = scene_.InitialState();
    auto snapshot = scene_.Snapshot(state);
    EXPECT_TRUE(snapshot.ok());
    render::DrawOptions unlit;
    unlit.shading = render::Shading::kUnlit;
    EXPECT_TRUE(truth_renderer_->DrawModel(*snapshot, camera, unlit, *target_).ok());
    ReceivedImage image;
    image.time = time;
    image.image = *target_->ReadColour();
    cv::Mat pixels = image.image.mat();
    pixels *= 0.5;
    image.camera = camera.model;
    image.world_from_camera = camera.world_from_camera;
    image.joints = ArmAway();
    return std::make_pair(image, *target_->ReadPartIds());
  };
  double error[2] = {0.0, 0.0};
  for (const bool calibrate : {false, true}) {
    DisplayOptions options = Options();
    options.projective.fill_untextured_with_model = true;
    options.calibrate_model_colours = calibrate;
    options.atlas.infer_radius = 0;  // the model's colour on every texel no image saw
    auto display = PredictiveDisplay::Create(scene_, options);
    ASSERT_TRUE(display.ok()) << display.error().message();
    ASSERT_TRUE((*display)->AddCommandedJoints(0.0, ArmAway()).ok());
    ASSERT_TRUE((*display)->AddCommandedJoints(5.0, ArmAway()).ok());
    ASSERT_TRUE((*display)->Receive(darker(0.5, yawed(25.0)).first).ok());
    ASSERT_TRUE((*display)->Receive(darker(1.0, yawed(10.0)).first).ok());
    // The other side of the wall, which no image saw.
    const render::RenderCamera view = yawed(-35.0);
    const auto [truth, truth_ids] = darker(2.0, view);
    ASSERT_TRUE((*display)->Render(2.0, view, *target_).ok());
    const Image colour = *target_->ReadColour();
    const Mask textured = *target_->ReadTexturedMask();
    double sum = 0.0;
    int n = 0;
    for (int y = 0; y < kHeight; ++y)
      for (int x = 0; x < kWidth; ++x) {
        if (truth_ids.mat().at<int32_t>(y, x) != 1 || textured.IsValid(x, y)) continue;
        const cv::Vec3b a = colour.mat().at<cv::Vec3b>(y, x), b = truth.image.mat().at<cv::Vec3b>(y, x);
        for (int c = 0; c < 3; ++c) sum += std::abs(static_cast<double>(a[c]) - b[c]);
        n += 3;
      }
    ASSERT_GT(n, 3 * 300) << "the view must show wall that no image saw";
    error[calibrate ? 1 : 0] = sum / n;
  }
  EXPECT_GT(error[0], 20.0);  // the model's colour is twice the real one
  EXPECT_LT(error[1], 0.25 * error[0]) << error[0] << " grey levels without the calibration";
}

INSTANTIATE_TEST_SUITE_P(Texturings, PredictiveDisplayTest,
                         ::testing::Values(Texturing::kAtlas, Texturing::kProjective),
                         [](const ::testing::TestParamInfo<Texturing>& param_info) {
                           return param_info.param == Texturing::kAtlas ? std::string("Atlas")
                                                                        : std::string("Projective");
                         });

TEST(TextureMemoryTest, KeepsTheNewestAndOlderFramesThatAddCoverage) {
  TextureMemory memory;
  auto frame = [](double t, std::map<int, int64_t> pixels) {
    Keyframe k;
    k.time = t;
    k.part_pixels = std::move(pixels);
    return k;
  };
  ASSERT_TRUE(memory.Add(frame(0.0, {{1, 1000}, {2, 500}})).ok());
  ASSERT_TRUE(memory.Add(frame(1.0, {{1, 1000}, {2, 500}})).ok());  // adds nothing over the newer one
  ASSERT_EQ(memory.keyframes().size(), 1u);
  ASSERT_TRUE(memory.Add(frame(2.0, {{1, 1000}})).ok());  // part 2 hidden now: keep the older frame
  ASSERT_EQ(memory.keyframes().size(), 2u);
  EXPECT_EQ(memory.keyframes()[0].time, 2.0);
  EXPECT_EQ(memory.keyframes()[1].time, 1.0);
  EXPECT_DOUBLE_EQ(memory.RecencyWeight(0), 1.0);
  EXPECT_LT(memory.RecencyWeight(1), 0.1);
  memory.Invalidate({2});  // part 2 changed: its old texture goes
  EXPECT_EQ(memory.keyframes().size(), 1u);
  EXPECT_FALSE(memory.Add(frame(1.5, {{1, 10}})).ok());  // older than the newest
}

}  // namespace
}  // namespace presight::predict
