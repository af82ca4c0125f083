#include "presight/model/workcell.h"

#include <gtest/gtest.h>

#include <fstream>
#include <set>

#include "presight/geometry/rotation.h"
#include "presight/model/procedural_texture.h"
#include "presight/robot/puma560.h"
#include "presight/robot/taught_positions.h"
#include "presight/robot/tool.h"
#include "presight/testing/testing.h"

namespace presight::model {
namespace {

Scene Workcell() {
  Result<Scene> scene = LoadBuiltinScene("workcell");
  EXPECT_TRUE(scene.ok()) << scene.error().message();
  return std::move(scene).value();
}

robot::TaughtPositions Vias(const robot::Puma560& puma) {
  const Result<robot::TaughtPositions> vias =
      robot::LoadPositionsFile(std::string(PRESIGHT_SOURCE_DIR) + "/data/robot/disassembly_vias.txt", puma);
  EXPECT_TRUE(vias.ok()) << vias.error().message();
  return *vias;
}

// The world pose of `tool`'s TCP at the taught position `name`, from the robot's forward kinematics.
Rigid3 TaughtToolPose(const Scene& scene, const robot::TaughtPositions& vias, const std::string& name,
                      const robot::Tool& tool) {
  robot::Puma560 puma(scene.robot.parameters);
  puma.set_world_from_base(scene.robot.parent_from_base);
  EXPECT_TRUE(puma.SetTool(tool).ok());
  const robot::TaughtPosition* p = vias.Find(name);
  EXPECT_NE(p, nullptr) << name;
  return puma.WorldFromTool(*p->q);
}

TEST(WorkcellTest, BuiltinScenesValidateWithUniqueIds) {
  ASSERT_EQ(BuiltinScenes().size(), 3u);
  for (const BuiltinSceneInfo& info : BuiltinScenes()) {
    const Result<Scene> scene = LoadBuiltinScene(info.name);
    ASSERT_TRUE(scene.ok()) << info.name << ": " << scene.error().message();
    EXPECT_EQ(scene->name, info.name);
    EXPECT_TRUE(scene->Validate().ok()) << info.name;
    std::set<int> object_ids, part_ids;
    for (const SceneObject& object : scene->objects) {
      EXPECT_TRUE(object_ids.insert(object.object_id).second) << object.name;
      for (const Part& part : object.parts) EXPECT_TRUE(part_ids.insert(part.part_id).second) << object.name;
    }
    const Result<SceneSnapshot> snapshot = scene->Snapshot(scene->InitialState());
    ASSERT_TRUE(snapshot.ok()) << snapshot.error().message();
    std::set<int> posed_ids;
    for (const PosedPart& part : snapshot->parts) {
      EXPECT_TRUE(posed_ids.insert(part.part_id).second) << part.name;
      EXPECT_GE(part.object_id, 1);
    }
    EXPECT_GE(scene->cameras.size(), 1u);
    EXPECT_GE(scene->lights.size(), 1u);
  }
  const Result<Scene> unknown = LoadBuiltinScene("garage");
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.error().code(), ErrorCode::kNotFound);
  EXPECT_NE(unknown.error().message().find("workcell, test_box, chessboard"), std::string::npos);
}

TEST(WorkcellTest, HasTheObjectsOfTheDisassemblyTask) {
  const Scene scene = Workcell();
  for (const char* name : {"bolt_1", "bolt_2", "cap", "motor", "gripper", "gator_grip", "torch", "container", "table",
                           "tool_rack", "valve_1", "sphere", "panel"}) {
    EXPECT_GE(scene.FindObject(name), 0) << name;
  }
  EXPECT_TRUE(scene.robot.present);
  EXPECT_NE(scene.FindObject("sphere"), -1);
  EXPECT_FALSE(scene.objects[scene.FindObject("sphere")].known);
  // Variables of the pan-tilt units and the valve.
  const SceneState state = scene.InitialState();
  for (const char* variable : {"head.pan", "head.tilt", "laser.pan", "laser.tilt", "valve_1.angle"}) {
    EXPECT_TRUE(state.variables.contains(variable)) << variable;
  }
  // Lamps: area lights on the ceiling and a spot lamp.
  int area = 0, spot = 0;
  for (const Light& light : scene.lights) {
    area += light.kind == Light::Kind::kArea;
    spot += light.kind == Light::Kind::kSpot;
  }
  EXPECT_GE(area, 2);
  EXPECT_EQ(spot, 1);
  // Several textures: concrete, brick, tiles, signage, metal, wood.
  EXPECT_GE(scene.textures.size(), 6u);
}

TEST(WorkcellTest, BoltsCapAndRackAgreeWithTheTaughtPositions) {
  const Scene scene = Workcell();
  const robot::Puma560 puma(scene.robot.parameters);
  const robot::TaughtPositions vias = Vias(puma);
  const SceneState state = scene.InitialState();
  for (const int k : {1, 2}) {
    const std::string bolt = "bolt_" + std::to_string(k);
    const Rigid3 world_from_head = *scene.WorldFrom(bolt, state);
    const Rigid3 tcp = TaughtToolPose(scene, vias, "bolt" + std::to_string(k), robot::GatorGripTool());
    EXPECT_LT((tcp.translation() - world_from_head.translation()).norm(), 0.005) << bolt;
    // The socket points down onto the head, along the bolt's axis.
    EXPECT_MATRIX_NEAR(tcp.RotateVector(Eigen::Vector3d::UnitZ()),
                       -world_from_head.RotateVector(Eigen::Vector3d::UnitZ()), 1e-6);
    // The gripper grasps the loose bolt at its head.
    const Rigid3 grasp = TaughtToolPose(scene, vias, "bolt" + std::to_string(k) + "_grasp", robot::GripperTool());
    EXPECT_LT((grasp.translation() - world_from_head.translation()).norm(), 0.01) << bolt;
  }
  // The cap: the gripper's TCP at cap_grasp lies within the cap, 10 mm under its top, on its axis.
  const Rigid3 world_from_cap = *scene.WorldFrom("cap", state);
  const Eigen::Vector3d grasp_in_cap =
      world_from_cap.Inverse() * TaughtToolPose(scene, vias, "cap_grasp", robot::GripperTool()).translation();
  EXPECT_LT(std::hypot(grasp_in_cap.x(), grasp_in_cap.y()), 0.002);
  EXPECT_NEAR(grasp_in_cap.z(), -0.01, 0.002);
  // The torch cut runs 20 mm above the cap's top, over the cap.
  for (const char* cut : {"cut_start", "cut_end"}) {
    const Eigen::Vector3d p =
        world_from_cap.Inverse() * TaughtToolPose(scene, vias, cut, robot::TorchTool()).translation();
    EXPECT_NEAR(p.z(), 0.02, 0.002) << cut;
    EXPECT_LT(std::hypot(p.x(), p.y()), 0.065) << cut;
  }
  // Each tool sits in its slot: its TCP where the rack position puts it, pointing down.
  for (const robot::Tool& tool : robot::StandardTools()) {
    const Rigid3 world_from_tool_object = *scene.WorldFrom(tool.name, state);
    const Rigid3 in_slot = world_from_tool_object * tool.flange_from_tool;
    const Rigid3 taught = TaughtToolPose(scene, vias, "rack_" + tool.name, tool);
    EXPECT_LT(TranslationDistance(in_slot, taught), 0.005) << tool.name;
    EXPECT_LT(RotationDistance(in_slot, taught), 1e-3) << tool.name;
  }
  // The container is under the drop point; the cap's place on the table under table_place, the cap's
  // bottom 20 mm under the gripper's TCP.
  const Eigen::Vector3d drop = TaughtToolPose(scene, vias, "container_above", robot::GripperTool()).translation();
  const Eigen::Vector3d container = scene.WorldFrom("container", state)->translation();
  EXPECT_LT(std::hypot(drop.x() - container.x(), drop.y() - container.y()), 0.005);
  EXPECT_GT(drop.z(), container.z() + 0.07);
  const Eigen::Vector3d place = TaughtToolPose(scene, vias, "table_place", robot::GripperTool()).translation();
  const Eigen::Vector3d table_top = scene.WorldFrom("cap_place", state)->translation();
  EXPECT_LT(std::hypot(place.x() - table_top.x(), place.y() - table_top.y()), 0.005);
  EXPECT_NEAR(place.z() - table_top.z(), 0.02, 0.001);
  const Eigen::AlignedBox3d table = scene.objects[scene.FindObject("table")].parts[0].mesh->Bounds();
  EXPECT_NEAR(scene.WorldFrom("table", state)->translation().z() + table.max().z() +
                  scene.objects[scene.FindObject("table")].parts[0].object_from_part.translation().z(),
              table_top.z(), 1e-6);
}

TEST(WorkcellTest, StereoHeadSeesTheMotorAndTheWorkingArea) {
  const Scene scene = Workcell();
  const SceneState state = scene.InitialState();
  const Result<SceneSnapshot> snapshot = scene.Snapshot(state);
  ASSERT_TRUE(snapshot.ok());
  const PosedCamera* left = snapshot->FindCamera("left");
  const PosedCamera* right = snapshot->FindCamera("right");
  ASSERT_NE(left, nullptr);
  ASSERT_NE(right, nullptr);
  EXPECT_NEAR(TranslationDistance(left->world_from_camera, right->world_from_camera), 0.12, 1e-9);
  EXPECT_EQ(left->spec.model.width, 640);
  EXPECT_EQ(left->spec.model.height, 480);
  EXPECT_DOUBLE_EQ(left->spec.model.fx, 1200.0);
  EXPECT_NEAR(left->spec.model.distortion.k1, -0.1, 1e-12);
  // About 2 m from the table, 1.6 m high.
  const Eigen::Vector3d motor = scene.WorldFrom("motor", state)->translation();
  EXPECT_NEAR(left->world_from_camera.translation().z(), 1.6, 0.05);
  const double range = (left->world_from_camera.translation() - motor).norm();
  EXPECT_GT(range, 1.8);
  EXPECT_LT(range, 2.4);
  // The right camera is to the right of the left one (along the left camera's +x).
  const Eigen::Vector3d right_in_left = left->world_from_camera.Inverse() * right->world_from_camera.translation();
  EXPECT_NEAR(right_in_left.x(), 0.12, 1e-9);
  // The motor, the bolts, the rack slots and the container are in both images.
  std::vector<Eigen::Vector3d> points = {motor + Eigen::Vector3d(0, 0, 0.1)};
  for (const char* name : {"bolt_1", "bolt_2", "gripper", "torch", "container", "cap_place"}) {
    points.push_back(scene.WorldFrom(name, state)->translation());
  }
  for (const PosedCamera* camera : {left, right}) {
    for (const Eigen::Vector3d& p : points) {
      const std::optional<Eigen::Vector2d> pixel = camera->spec.model.Project(camera->world_from_camera.Inverse() * p);
      ASSERT_TRUE(pixel.has_value());
      EXPECT_TRUE(camera->spec.model.IsInImage(*pixel))
          << camera->spec.name << " " << p.transpose() << " at " << pixel->transpose();
    }
  }
  // The motor is near the image centre at the default pan and tilt.
  const Eigen::Vector2d centre = *left->spec.model.Project(left->world_from_camera.Inverse() * points[0]);
  EXPECT_LT((centre - Eigen::Vector2d(320, 240)).norm(), 60.0);
  // The laser: 0.4 m beside the cameras, its light plane through the motor.
  const PosedLaser* laser = snapshot->FindLaser("laser");
  ASSERT_NE(laser, nullptr);
  EXPECT_NEAR(TranslationDistance(laser->world_from_laser, *scene.WorldFrom("head_tilt", state)), 0.4, 0.01);
  const Eigen::Vector3d motor_in_laser = laser->world_from_laser.Inverse() * points[0];
  EXPECT_NEAR(motor_in_laser.y(), 0.0, 0.01);
  EXPECT_GT(motor_in_laser.z(), 1.5);
  EXPECT_NEAR(laser->spec.fan_angle, DegToRad(30), 1e-12);
  // Panning the head moves the cameras about the vertical axis.
  SceneState panned = state;
  panned.variables["head.pan"] = 0.3;
  const Rigid3 left_panned = scene.Snapshot(panned)->FindCamera("left")->world_from_camera;
  EXPECT_NEAR(RotationDistance(left_panned, left->world_from_camera), 0.3, 1e-9);
}

TEST(WorkcellTest, ChessboardCornersAreInBothCameras) {
  const Result<Scene> scene = LoadBuiltinScene("chessboard");
  ASSERT_TRUE(scene.ok());
  const SceneObject& board = scene->objects[scene->FindObject("chessboard")];
  const double square = board.properties.at("chessboard.square_size");
  const int nx = static_cast<int>(board.properties.at("chessboard.corners_x"));
  const int ny = static_cast<int>(board.properties.at("chessboard.corners_y"));
  EXPECT_DOUBLE_EQ(square, 0.025);
  EXPECT_EQ(nx, 9);
  EXPECT_EQ(ny, 6);
  const Result<SceneSnapshot> snapshot = scene->Snapshot(scene->InitialState());
  const Rigid3 world_from_board = *scene->WorldFrom("chessboard", scene->InitialState());
  for (const char* name : {"left", "right"}) {
    const PosedCamera* camera = snapshot->FindCamera(name);
    ASSERT_NE(camera, nullptr);
    const Rigid3 camera_from_board = camera->world_from_camera.Inverse() * world_from_board;
    // Seen as OpenCV's pattern: corner (i+1, j) to the right of (i, j), (i, j+1) below it.
    const Eigen::Vector2d c00 = *camera->spec.model.Project(camera_from_board * Eigen::Vector3d(0, 0, 0));
    const Eigen::Vector2d c10 = *camera->spec.model.Project(camera_from_board * Eigen::Vector3d(square, 0, 0));
    const Eigen::Vector2d c01 = *camera->spec.model.Project(camera_from_board * Eigen::Vector3d(0, square, 0));
    EXPECT_GT(c10.x() - c00.x(), 20.0);
    EXPECT_GT(c01.y() - c00.y(), 20.0);
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        const std::optional<Eigen::Vector2d> pixel =
            camera->spec.model.Project(camera_from_board * Eigen::Vector3d(i * square, j * square, 0));
        ASSERT_TRUE(pixel.has_value());
        EXPECT_TRUE(camera->spec.model.IsInImage(*pixel));
      }
    }
    // The printed face points at the camera: the board's -z towards it.
    EXPECT_GT((camera_from_board.RotateVector(Eigen::Vector3d::UnitZ())).z(), 0.9);
  }
  // The face's texture: the pattern's top-left square (black) lies up and left of inner corner (0, 0),
  // its neighbour along x is white, and the margin is white.
  const Part& face = board.parts[0];
  const Texture& texture = scene->textures[scene->materials[face.material].texture];
  EXPECT_EQ(texture.image.width(), 960);
  EXPECT_EQ(texture.image.height(), 720);
  auto grey_at = [&](const Eigen::Vector3d& point_in_board) {
    const Eigen::Vector3d p = face.object_from_part.Inverse() * point_in_board;
    const TriangleMesh& mesh = *face.mesh;
    for (const Eigen::Vector3i& t : mesh.triangles) {
      const Eigen::Vector2d a = mesh.positions[t[0]].head<2>().cast<double>();
      const Eigen::Vector2d b = mesh.positions[t[1]].head<2>().cast<double>();
      const Eigen::Vector2d c = mesh.positions[t[2]].head<2>().cast<double>();
      Eigen::Matrix2d m;
      m << b - a, c - a;
      const Eigen::Vector2d w = m.inverse() * (p.head<2>() - a);
      if (w.minCoeff() < -1e-9 || w.sum() > 1 + 1e-9) continue;
      const Eigen::Vector2f uv = (1 - w.sum()) * mesh.uvs[t[0]] + w.x() * mesh.uvs[t[1]] + w.y() * mesh.uvs[t[2]];
      return static_cast<int>(texture.image.At<cv::Vec3b>(static_cast<int>(uv.x() * texture.image.width()),
                                                          static_cast<int>(uv.y() * texture.image.height()))[0]);
    }
    ADD_FAILURE() << "outside the face: " << point_in_board.transpose();
    return -1;
  };
  EXPECT_LT(grey_at(Eigen::Vector3d(-0.5 * square, -0.5 * square, 0)), 50);
  EXPECT_GT(grey_at(Eigen::Vector3d(0.5 * square, -0.5 * square, 0)), 200);
  EXPECT_LT(grey_at(Eigen::Vector3d(0.5 * square, 0.5 * square, 0)), 50);
  EXPECT_GT(grey_at(Eigen::Vector3d(8.5 * square, 5.5 * square, 0)), 200);  // the bottom-right square (9, 6)
  EXPECT_GT(grey_at(Eigen::Vector3d(-1.5 * square, 2 * square, 0)), 200);   // the margin
  const PosedCamera* left = snapshot->FindCamera("left");
  const Rigid3 camera_from_board = left->world_from_camera.Inverse() * world_from_board;
  const Eigen::Vector2d square00 =
      *left->spec.model.Project(camera_from_board * Eigen::Vector3d(-0.5 * square, -0.5 * square, 0));
  const Eigen::Vector2d corner00 = *left->spec.model.Project(camera_from_board * Eigen::Vector3d::Zero());
  EXPECT_LT(square00.x(), corner00.x());  // seen up and to the left
  EXPECT_LT(square00.y(), corner00.y());
}

TEST(WorkcellTest, LoadSceneArgumentTakesNamesAndFiles) {
  EXPECT_TRUE(LoadSceneArgument("test_box").ok());
  const std::string path = testing::TempDir() + "/one.yaml";
  std::ofstream(path) << "name: one\nobjects: [{name: a}]\n";
  const Result<Scene> file = LoadSceneArgument(path);
  ASSERT_TRUE(file.ok()) << file.error().message();
  EXPECT_EQ(file->name, "one");
  const Result<Scene> neither = LoadSceneArgument("nonesuch");
  ASSERT_FALSE(neither.ok());
  EXPECT_NE(neither.error().message().find("workcell"), std::string::npos);
  EXPECT_FALSE(LoadSceneArgument("missing/cell.yaml").ok());
}

TEST(ProceduralTextureTest, DeterministicSizedAndDistinct) {
  for (const char* name : {"concrete", "brick", "tiles", "signage", "metal", "wood", "checker"}) {
    ProceduralTextureOptions options;
    options.pattern = *ParseProceduralPattern(name);
    options.width = 64;
    options.height = 48;
    options.seed = 7;
    const Result<Image> a = MakeProceduralTexture(options);
    const Result<Image> b = MakeProceduralTexture(options);
    ASSERT_TRUE(a.ok() && b.ok()) << name;
    EXPECT_EQ(a->width(), 64);
    EXPECT_EQ(a->height(), 48);
    EXPECT_EQ(a->format(), PixelFormat::kRgb8);
    EXPECT_EQ(cv::norm(a->mat(), b->mat(), cv::NORM_INF), 0.0) << name;
    cv::Scalar mean, stddev;
    cv::meanStdDev(a->mat(), mean, stddev);
    EXPECT_GT(stddev[0], 2.0) << name << ": a texture has structure";
    if (options.pattern != ProceduralPattern::kChecker) {
      options.seed = 8;
      const Result<Image> c = MakeProceduralTexture(options);
      EXPECT_GT(cv::norm(a->mat(), c->mat(), cv::NORM_L1), 0.0) << name << ": the seed matters";
    }
  }
  EXPECT_FALSE(ParseProceduralPattern("marble").ok());
  ProceduralTextureOptions bad;
  bad.width = 4;
  EXPECT_FALSE(MakeProceduralTexture(bad).ok());
}

TEST(ProceduralTextureTest, PatternsLookTheirPart) {
  ProceduralTextureOptions options;
  options.width = 128;
  // Concrete tiles: its left and right columns continue each other about as well as neighbours do.
  options.pattern = ProceduralPattern::kConcrete;
  const Image concrete = *MakeProceduralTexture(options);
  cv::Mat grey;
  concrete.ToGrey()->mat().convertTo(grey, CV_32F);
  const double seam = cv::norm(grey.col(0), grey.col(127), cv::NORM_L1);
  const double neighbours = cv::norm(grey.col(0), grey.col(1), cv::NORM_L1);
  EXPECT_LT(seam, 3.0 * neighbours + 128.0);
  // Signage: mostly yellow (red and green high, blue low), with black.
  options.pattern = ProceduralPattern::kSignage;
  const Image sign = *MakeProceduralTexture(options);
  const cv::Scalar mean = cv::mean(sign.mat());
  EXPECT_GT(mean[0], 120);
  EXPECT_GT(mean[1], 90);
  EXPECT_LT(mean[2], 40);
  // The trefoil's centre is black, a point between blades (straight up) yellow.
  EXPECT_LT(sign.At<cv::Vec3b>(64, static_cast<int>(0.38 * 128))[0], 40);
  EXPECT_GT(sign.At<cv::Vec3b>(64, static_cast<int>((0.38 - 0.15) * 128))[0], 150);
  // Brick: reddish.
  options.pattern = ProceduralPattern::kBrick;
  const cv::Scalar brick = cv::mean(MakeProceduralTexture(options)->mat());
  EXPECT_GT(brick[0], brick[2] + 30);
  // Checker: exact squares with a white margin.
  options.pattern = ProceduralPattern::kChecker;
  options.width = 120;
  options.height = 90;
  options.squares_x = 10;
  options.squares_y = 7;
  options.border = 1.0;
  const Image checker = *MakeProceduralTexture(options);
  EXPECT_GT(checker.At<cv::Vec3b>(5, 5)[0], 200);    // margin
  EXPECT_LT(checker.At<cv::Vec3b>(15, 15)[0], 50);   // the first square is black
  EXPECT_GT(checker.At<cv::Vec3b>(25, 15)[0], 200);  // its neighbour white
  EXPECT_LT(checker.At<cv::Vec3b>(25, 25)[0], 50);
  // The mean linear colour of a half-black, half-white image.
  const Eigen::Vector3f mean_linear = MeanLinearColour(checker);
  EXPECT_GT(mean_linear.x(), 0.4f);
  EXPECT_LT(mean_linear.x(), 0.7f);
}

}  // namespace
}  // namespace presight::model
