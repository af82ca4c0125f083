#include "presight/predict/local_model.h"

#include <gtest/gtest.h>

#include <memory>

#include "presight/model/mesh.h"
#include "presight/testing/testing.h"

namespace presight::predict {
namespace {

model::SceneObject Object(const std::string& name, const std::string& parent, const Eigen::Vector3d& at, int id) {
  model::SceneObject object;
  object.name = name;
  object.object_id = id;
  object.parent = parent;
  object.parent_from_object = Rigid3::Translation(at);
  model::Part part;
  part.name = "body";
  part.part_id = id;
  part.mesh = std::make_shared<const model::TriangleMesh>(model::MakeBox(Eigen::Vector3d(0.1, 0.1, 0.1)));
  object.parts.push_back(part);
  return object;
}

model::Scene SmallScene() {
  model::Scene scene;
  scene.name = "small";
  model::Material paint;
  paint.name = "paint";
  scene.materials.push_back(paint);
  scene.objects.push_back(Object("floor", "", Eigen::Vector3d(0, 0, 0), 1));
  scene.objects.back().properties["background"] = 1.0;
  scene.objects.push_back(Object("motor", "", Eigen::Vector3d(1, 0, 0.8), 2));
  scene.objects.push_back(Object("cap", "motor", Eigen::Vector3d(0, 0, 0.1), 3));
  scene.objects.push_back(Object("mystery", "", Eigen::Vector3d(0, 1, 0.8), 4));
  scene.objects.back().known = false;
  return scene;
}

TEST(LocalModelTest, PerturbsLocatedObjectsWithinTheRangesAndLeavesOutUnknownOnes) {
  const model::Scene truth = SmallScene();
  ASSERT_TRUE(truth.Validate().ok()) << truth.Validate().error().message();
  auto local = MakeLocalModel(truth, PoseErrorOptions{});
  ASSERT_TRUE(local.ok()) << local.error().message();
  EXPECT_EQ(local->removed, std::vector<std::string>{"mystery"});
  EXPECT_EQ(local->scene.FindObject("mystery"), -1);
  ASSERT_EQ(local->errors.size(), 1u);  // the floor is background, the cap hangs from the motor
  EXPECT_EQ(local->errors[0].object, "motor");

  const model::SceneState state = truth.InitialState();
  auto true_motor = truth.WorldFrom("motor", state);
  auto model_motor = local->scene.WorldFrom("motor", state);
  ASSERT_TRUE(true_motor.ok() && model_motor.ok());
  const double shift = TranslationDistance(*true_motor, *model_motor);
  const double turn = RotationDistance(*true_motor, *model_motor);
  EXPECT_GE(shift, 0.01 - 1e-12);
  EXPECT_LE(shift, 0.03 + 1e-12);
  EXPECT_NEAR(shift, local->errors[0].translation, 1e-12);
  EXPECT_GE(turn, 0.0174);
  EXPECT_LE(turn, 0.0350);
  // The cap keeps its pose on the motor.
  auto true_cap = truth.WorldFrom("cap", state);
  auto model_cap = local->scene.WorldFrom("cap", state);
  ASSERT_TRUE(true_cap.ok() && model_cap.ok());
  EXPECT_NEAR(TranslationDistance(true_motor->Inverse() * *true_cap, model_motor->Inverse() * *model_cap), 0.0, 1e-12);
}

TEST(LocalModelTest, IsDeterministicPerSeedAndNamedObjectsCanBeChosen) {
  const model::Scene truth = SmallScene();
  PoseErrorOptions options;
  options.objects = {"cap", "floor"};
  options.seed = 5;
  auto a = MakeLocalModel(truth, options);
  auto b = MakeLocalModel(truth, options);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->errors.size(), 2u);
  EXPECT_EQ(a->errors[0].object, "cap");
  EXPECT_EQ(a->errors[0].translation, b->errors[0].translation);
  options.seed = 6;
  auto c = MakeLocalModel(truth, options);
  ASSERT_TRUE(c.ok());
  EXPECT_NE(a->errors[0].translation, c->errors[0].translation);
}

TEST(LocalModelTest, RefusesUnknownObjectsAndBadRanges) {
  const model::Scene truth = SmallScene();
  PoseErrorOptions options;
  options.objects = {"mystery"};
  auto unknown = MakeLocalModel(truth, options);
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.error().code(), ErrorCode::kNotFound);
  EXPECT_NE(unknown.error().message().find("'mystery'"), std::string::npos);
  options = {};
  options.translation_min = 0.05;
  options.translation_max = 0.01;
  auto inverted = MakeLocalModel(truth, options);
  ASSERT_FALSE(inverted.ok());
  EXPECT_NE(inverted.error().message().find("translation range"), std::string::npos);
}

}  // namespace
}  // namespace presight::predict
