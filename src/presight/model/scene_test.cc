#include "presight/model/scene.h"

#include <gtest/gtest.h>

#include <fstream>
#include <numbers>
#include <set>

#include "presight/geometry/rotation.h"
#include "presight/robot/puma560.h"
#include "presight/testing/testing.h"

namespace presight::model {
namespace {

constexpr double kPi = std::numbers::pi;

// A small scene in the YAML format: a floor, a pan-tilt unit with a camera, a valve, a door with
// discrete states, a lamp, the robot and a script.
constexpr const char* kSceneYaml = R"(name: small
description: a floor, a pan-tilt head, a valve and the robot
materials:
  - name: floor
    albedo_srgb: [0.5, 0.5, 0.5]
    texture: {procedural: concrete, seed: 3, size: 64}
    uv_scale: 0.5
  - name: steel
    albedo: [0.6, 0.6, 0.62]
    specular: 0.3
    shininess: 40
  - name: lamp
    albedo: [0.8, 0.8, 0.8]
    emission: [5, 5, 5]
objects:
  - name: floor
    parts:
      - {name: slab, shape: plane, size: [4, 3], material: floor}
  - name: head_mount
    pose: {xyz: [2, 0, 1.6]}
  - name: head_pan
    parent: head_mount
    articulation: {type: revolute, variable: head.pan, axis: [0, 0, 1], initial: 10, min: -90, max: 90}
    parts:
      - {name: body, shape: cylinder, radius: 0.05, length: 0.1, material: steel}
  - name: head_tilt
    parent: head_pan
    pose: {xyz: [0, 0, 0.1]}
    articulation: {type: revolute, variable: head.tilt, axis: [0, 1, 0], initial: -20}
  - name: valve
    pose: {xyz: [0, 1.5, 1.0], rpy: [90, 0, 0]}
    articulation: {type: revolute, variable: valve.angle}
    parts:
      - {name: wheel, shape: torus_section, bend_radius: 0.1, pipe_radius: 0.01, angle: 360, material: steel}
      - {name: hub, id: 40, shape: sphere, radius: 0.02, material: steel}
  - name: door
    articulation:
      type: discrete
      states:
        - {name: closed}
        - {name: open, pose: {xyz: [0.5, 0, 0]}}
        - {name: gone, visible: false}
    parts:
      - {name: panel, shape: box, size: [0.8, 0.04, 2.0], material: steel, pose: {xyz: [0, 0, 1]}}
  - name: panel
    parts:
      - name: curve
        shape: quadric
        coefficients: [1, 0, 0, 0, 1, 0, 0, 0, -0.5, 0]
        size: [0.5, 0.5]
        divisions: 8
        material: steel
  - name: held
    parent: robot.tool
    parts:
      - {name: ball, shape: sphere, radius: 0.01, material: steel}
lights:
  - {name: ceiling, type: area, pose: {xyz: [0, 0, 3], rpy: [180, 0, 0]}, size: [1, 0.5], radiance: [10, 10, 10]}
  - {name: spot, type: spot, parent: head_tilt, intensity: [3, 3, 3], spot_inner: 20, spot_outer: 30, on: false}
cameras:
  - name: left
    parent: head_tilt
    pose: {xyz: [0, 0.06, 0], rpy: [-90, 0, -90]}
    intrinsics: {fx: 1200, fy: 1200, cx: 319.5, cy: 239.5, width: 640, height: 480}
    distortion: [-0.1, 0.01, 0, 0]
    effects: {noise_sigma: 1.5}
lasers:
  - {name: stripe, parent: head_tilt, pose: {xyz: [0, -0.4, 0]}, fan_angle: 30, power: 0.5}
robot:
  pose: {xyz: [0, 0, 0.66]}
  initial_q: [0, 45, -180, 0, -45, 0]
  material: steel
script:
  - {time: 2.0, light: spot, on: true}
  - {time: 1.0, set: head.pan, value: 30}
  - {time: 3.0, set: door.state, state: open}
  - {time: 4.0, move: panel, pose: {xyz: [1, 1, 0]}}
)";

Scene LoadSmall() {
  Result<Scene> scene = Scene::LoadString(kSceneYaml, "small.yaml");
  EXPECT_TRUE(scene.ok()) << scene.error().message();
  return std::move(scene).value();
}

Rigid3 RotZ(double angle) {
  return Rigid3::Rotation(Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ())));
}
Rigid3 RotY(double angle) {
  return Rigid3::Rotation(Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY())));
}

const PosedPart* FindPart(const SceneSnapshot& snapshot, const std::string& name) {
  for (const PosedPart& part : snapshot.parts) {
    if (part.name == name) return &part;
  }
  return nullptr;
}

TEST(SceneTest, LoadsTheExampleWithIds) {
  const Scene scene = LoadSmall();
  EXPECT_EQ(scene.name, "small");
  EXPECT_EQ(scene.materials.size(), 3u);
  ASSERT_EQ(scene.textures.size(), 1u);
  EXPECT_EQ(scene.textures[0].image.width(), 64);
  EXPECT_GT(scene.textures[0].mean_linear.x(), 0.05f);
  EXPECT_NEAR(scene.materials[0].albedo.x(), 0.2140, 1e-3);  // sRGB 0.5 in linear
  EXPECT_EQ(scene.materials[0].texture, 0);
  ASSERT_EQ(scene.objects.size(), 8u);
  // Object ids in order from 1, part ids unique from 1 (40 given), the robot after them.
  std::set<int> part_ids;
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    EXPECT_EQ(scene.objects[i].object_id, static_cast<int>(i) + 1);
    for (const Part& part : scene.objects[i].parts) EXPECT_TRUE(part_ids.insert(part.part_id).second);
  }
  EXPECT_EQ(scene.objects[scene.FindObject("valve")].parts[1].part_id, 40);
  EXPECT_EQ(*part_ids.begin(), 1);
  EXPECT_TRUE(scene.robot.present);
  EXPECT_EQ(scene.robot.object_id, 9);
  EXPECT_GT(scene.robot.part_id_base, 40);
  EXPECT_EQ(scene.FindMaterial("steel"), scene.robot.material);
  // Angles in degrees in the file, radians in the scene; the script sorted by time.
  const Articulation& pan = scene.objects[scene.FindObject("head_pan")].articulation;
  EXPECT_NEAR(pan.initial, DegToRad(10), 1e-12);
  EXPECT_NEAR(pan.max, DegToRad(90), 1e-12);
  EXPECT_NEAR(scene.robot.initial_q[1], kPi / 4, 1e-12);
  ASSERT_EQ(scene.script.size(), 4u);
  EXPECT_EQ(scene.script[0].target, "head.pan");
  EXPECT_NEAR(scene.script[0].value, DegToRad(30), 1e-12);
  EXPECT_EQ(scene.objects[scene.FindObject("door")].articulation.variable, "door.state");
  EXPECT_NEAR(scene.cameras[0].model.distortion.k1, -0.1, 1e-12);
  EXPECT_NEAR(scene.cameras[0].effects.noise_sigma, 1.5, 1e-12);
  EXPECT_NEAR(scene.lasers[0].fan_angle, kPi / 6, 1e-12);
  EXPECT_NEAR(scene.lights[1].spot_outer, kPi / 6, 1e-12);
  EXPECT_TRUE(scene.Validate().ok());
  EXPECT_EQ(scene.FindObject("nothing"), -1);
  EXPECT_EQ(scene.FindMaterial("nothing"), -1);
}

TEST(SceneTest, PanTiltCameraPoseIsTheProductOfTheChain) {
  const Scene scene = LoadSmall();
  SceneState state = scene.InitialState();
  state.variables["head.pan"] = 0.4;
  state.variables["head.tilt"] = -0.3;
  const Result<SceneSnapshot> snapshot = scene.Snapshot(state);
  ASSERT_TRUE(snapshot.ok()) << snapshot.error().message();
  const PosedCamera* left = snapshot->FindCamera("left");
  ASSERT_NE(left, nullptr);
  EXPECT_EQ(snapshot->FindCamera("right"), nullptr);
  const Rigid3 expected =
      Rigid3::Translation(Eigen::Vector3d(2, 0, 1.6)) * RotZ(0.4) * Rigid3::Translation(Eigen::Vector3d(0, 0, 0.1)) *
      RotY(-0.3) * Rigid3(RotationFromRollPitchYaw(DegToRad(-90), 0, DegToRad(-90)), Eigen::Vector3d(0, 0.06, 0));
  EXPECT_MATRIX_NEAR(left->world_from_camera.ToMatrix(), expected.ToMatrix(), 1e-12);
  // The camera looks along the head's x axis (+z of the camera = x of the tilt frame).
  const Rigid3 world_from_tilt = *scene.WorldFrom("head_tilt", state);
  EXPECT_MATRIX_NEAR(left->world_from_camera.RotateVector(Eigen::Vector3d::UnitZ()),
                     world_from_tilt.RotateVector(Eigen::Vector3d::UnitX()), 1e-12);
  const PosedLaser* stripe = snapshot->FindLaser("stripe");
  ASSERT_NE(stripe, nullptr);
  EXPECT_MATRIX_NEAR(stripe->world_from_laser.translation(), world_from_tilt * Eigen::Vector3d(0, -0.4, 0), 1e-12);
  // A value beyond the limits is clamped to them.
  state.variables["head.pan"] = 3.0;
  const Rigid3 clamped = *scene.WorldFrom("head_pan", state);
  EXPECT_MATRIX_NEAR(clamped.ToMatrix(), (Rigid3::Translation(Eigen::Vector3d(2, 0, 1.6)) * RotZ(kPi / 2)).ToMatrix(),
                     1e-12);
}

TEST(SceneTest, RobotLinksFollowTheKinematics) {
  const Scene scene = LoadSmall();
  robot::Puma560 puma;
  const Rigid3 world_from_base = Rigid3::Translation(Eigen::Vector3d(0, 0, 0.66));
  SceneState state = scene.InitialState();
  state.robot_q << 0.3, 0.7, -2.9, 0.4, -0.6, 1.1;
  const Result<SceneSnapshot> snapshot = scene.Snapshot(state);
  ASSERT_TRUE(snapshot.ok()) << snapshot.error().message();
  for (int link = 1; link <= robot::kNumJoints; ++link) {
    const PosedPart* part = FindPart(*snapshot, "robot/link" + std::to_string(link));
    ASSERT_NE(part, nullptr) << link;
    EXPECT_EQ(part->object_id, scene.robot.object_id);
    EXPECT_EQ(part->part_id, scene.robot.part_id_base + link);
    EXPECT_EQ(part->object_index, -1);
    const Rigid3 expected =
        world_from_base * puma.BaseFromLink(state.robot_q, link - 1) * RotZ(state.robot_q[link - 1]);
    EXPECT_MATRIX_NEAR(part->world_from_part.ToMatrix(), expected.ToMatrix(), 1e-9) << link;
  }
  const PosedPart* pedestal = FindPart(*snapshot, "robot/pedestal");
  ASSERT_NE(pedestal, nullptr);
  EXPECT_MATRIX_NEAR(pedestal->world_from_part.ToMatrix(), world_from_base.ToMatrix(), 1e-12);
  // The pedestal reaches the floor.
  EXPECT_NEAR((pedestal->world_from_part * pedestal->mesh->Bounds().min()).z(), 0.0, 1e-6);
  // Robot frames.
  for (int link = 0; link <= 6; ++link) {
    const std::string name = link == 0 ? "robot.base" : "robot.link" + std::to_string(link);
    EXPECT_MATRIX_NEAR(scene.WorldFrom(name, state)->ToMatrix(),
                       (world_from_base * puma.BaseFromLink(state.robot_q, link)).ToMatrix(), 1e-9)
        << name;
  }
  EXPECT_MATRIX_NEAR(scene.WorldFrom("robot.flange", state)->ToMatrix(),
                     (world_from_base * puma.BaseFromFlange(state.robot_q)).ToMatrix(), 1e-9);
  // No tool on the flange: robot.tool is the flange; the object on robot.tool follows it.
  EXPECT_MATRIX_NEAR(scene.WorldFrom("robot.tool", state)->ToMatrix(),
                     scene.WorldFrom("robot.flange", state)->ToMatrix(), 1e-12);
  EXPECT_MATRIX_NEAR(FindPart(*snapshot, "held/ball")->world_from_part.ToMatrix(),
                     scene.WorldFrom("robot.flange", state)->ToMatrix(), 1e-12);
  // The arm's meshes are made once and shared.
  const Result<SceneSnapshot> again = scene.Snapshot(scene.InitialState());
  EXPECT_EQ(FindPart(*again, "robot/link2")->mesh, FindPart(*snapshot, "robot/link2")->mesh);
}

TEST(SceneTest, ToolOnTheFlangeDefinesTheToolFrame) {
  Scene scene = LoadSmall();
  // An object named like a standard tool, hanging from the flange, is the mounted tool.
  SceneObject torch;
  torch.name = "torch";
  torch.object_id = 50;
  torch.parent = "";
  scene.objects.push_back(torch);
  ASSERT_TRUE(scene.Validate().ok());
  SceneState state = scene.InitialState();
  state.attachments["torch"] = Attachment{"robot.flange", Rigid3()};
  const Rigid3 world_from_flange = *scene.WorldFrom("robot.flange", state);
  const Rigid3 expected = world_from_flange * robot::TorchTool().flange_from_tool;
  EXPECT_MATRIX_NEAR(scene.WorldFrom("robot.tool", state)->ToMatrix(), expected.ToMatrix(), 1e-12);
  EXPECT_MATRIX_NEAR(scene.WorldFrom("held", state)->ToMatrix(), expected.ToMatrix(), 1e-12);
}

TEST(SceneTest, SnapshotSharesMeshesAndTextures) {
  const Scene scene = LoadSmall();
  const Result<SceneSnapshot> a = scene.Snapshot(scene.InitialState());
  const Result<SceneSnapshot> b = scene.Snapshot(scene.InitialState());
  ASSERT_TRUE(a.ok() && b.ok());
  const PosedPart* slab = FindPart(*a, "floor/slab");
  ASSERT_NE(slab, nullptr);
  EXPECT_EQ(slab->mesh, scene.objects[0].parts[0].mesh);
  EXPECT_EQ(a->materials, b->materials);
  EXPECT_EQ(a->textures, b->textures);
  EXPECT_TRUE((*a->textures)[0].image.SharesPixelsWith(scene.textures[0].image));
  EXPECT_EQ(a->lighting_key, b->lighting_key);
  // Every visible part has a unique part id.
  std::set<int> ids;
  for (const PosedPart& part : a->parts) EXPECT_TRUE(ids.insert(part.part_id).second) << part.name;
}

TEST(SceneTest, LightingKeyFollowsGeometryAndLights) {
  const Scene scene = LoadSmall();
  const SceneState initial = scene.InitialState();
  const std::uint64_t key = scene.Snapshot(initial)->lighting_key;
  SceneState lamp = initial;
  lamp.lights_on["spot"] = true;
  EXPECT_NE(scene.Snapshot(lamp)->lighting_key, key);
  SceneState moved = initial;
  moved.variables["valve.angle"] = 0.5;
  EXPECT_NE(scene.Snapshot(moved)->lighting_key, key);
  SceneState arm = initial;
  arm.robot_q[0] += 0.01;
  EXPECT_NE(scene.Snapshot(arm)->lighting_key, key);
  SceneState marked = initial;
  marked.marks.push_back(
      {"door", Eigen::Vector3d(0, -0.02, 1), Eigen::Vector3d(0.2, -0.02, 1), -Eigen::Vector3d::UnitY()});
  const Result<SceneSnapshot> with_mark = scene.Snapshot(marked);
  EXPECT_NE(with_mark->lighting_key, key);
  // Time alone and the camera's view do not change it.
  SceneState later = initial;
  later.time = 5.0;
  EXPECT_EQ(scene.Snapshot(later)->lighting_key, key);
  SceneState head = initial;
  head.variables["head.tilt"] = 0.1;  // moves the spot (a light) and the laser
  EXPECT_NE(scene.Snapshot(head)->lighting_key, key);
  // The mark: a thin dark box on the door's surface, on the side of the normal.
  const PosedPart* mark = FindPart(*with_mark, "marks/0");
  ASSERT_NE(mark, nullptr);
  EXPECT_EQ(mark->object_id, scene.objects[scene.FindObject("door")].object_id);
  EXPECT_EQ((*with_mark->materials)[mark->material].name, "torch_mark");
  const Eigen::AlignedBox3d box = mark->mesh->Bounds();
  EXPECT_NEAR(box.sizes().x(), 0.2 + 0.004, 1e-4);
  EXPECT_LT(box.sizes().z(), 0.001);
  const Eigen::Vector3d centre = mark->world_from_part.translation();
  EXPECT_NEAR(centre.x(), 0.1, 1e-9);
  EXPECT_LT(centre.y(), -0.02);
  EXPECT_MATRIX_NEAR(mark->world_from_part.RotateVector(Eigen::Vector3d::UnitZ()), -Eigen::Vector3d::UnitY(), 1e-12);
}

TEST(SceneTest, DiscreteStatesAndScript) {
  const Scene scene = LoadSmall();
  SceneState state = scene.InitialState();
  EXPECT_EQ(state.discrete.at("door.state"), "closed");
  EXPECT_NEAR(state.variables.at("head.pan"), DegToRad(10), 1e-12);
  EXPECT_FALSE(state.lights_on.at("spot"));
  EXPECT_TRUE(state.lights_on.at("stripe"));
  scene.ApplyScript(-1.0, 1.5, state);
  EXPECT_NEAR(state.variables.at("head.pan"), DegToRad(30), 1e-12);
  EXPECT_FALSE(state.lights_on.at("spot"));
  scene.ApplyScript(1.5, 2.0, state);  // (from, to]
  EXPECT_TRUE(state.lights_on.at("spot"));
  scene.ApplyScript(2.0, 10.0, state);
  EXPECT_EQ(state.discrete.at("door.state"), "open");
  ASSERT_TRUE(state.attachments.contains("panel"));
  EXPECT_MATRIX_NEAR(scene.WorldFrom("panel", state)->translation(), Eigen::Vector3d(1, 1, 0), 1e-12);
  const Result<SceneSnapshot> open = scene.Snapshot(state);
  ASSERT_TRUE(open.ok());
  EXPECT_MATRIX_NEAR(FindPart(*open, "door/panel")->world_from_part.translation(), Eigen::Vector3d(0.5, 0, 1), 1e-12);
  EXPECT_TRUE(open->lights[1].light.on);
  state.discrete["door.state"] = "gone";
  const Result<SceneSnapshot> gone = scene.Snapshot(state);
  EXPECT_EQ(FindPart(*gone, "door/panel"), nullptr);
  EXPECT_EQ(gone->parts.size() + 1, open->parts.size());
}

TEST(SceneTest, SnapshotRefusesUnknownNames) {
  const Scene scene = LoadSmall();
  auto expect_invalid = [&](const SceneState& state, const std::string& fragment) {
    const Result<SceneSnapshot> snapshot = scene.Snapshot(state);
    ASSERT_FALSE(snapshot.ok()) << fragment;
    EXPECT_EQ(snapshot.error().code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(snapshot.error().message().find(fragment), std::string::npos) << snapshot.error().message();
  };
  SceneState s = scene.InitialState();
  s.variables["nope"] = 1.0;
  expect_invalid(s, "nope");
  s = scene.InitialState();
  s.discrete["door.state"] = "ajar";
  expect_invalid(s, "ajar");
  s = scene.InitialState();
  s.discrete["window.state"] = "open";
  expect_invalid(s, "window.state");
  s = scene.InitialState();
  s.attachments["ghost"] = Attachment{"", Rigid3()};
  expect_invalid(s, "ghost");
  s = scene.InitialState();
  s.attachments["valve"] = Attachment{"robot.elbow", Rigid3()};
  expect_invalid(s, "robot.elbow");
  s = scene.InitialState();
  s.attachments["head_mount"] = Attachment{"head_tilt", Rigid3()};  // a cycle
  expect_invalid(s, "cycle");
  s = scene.InitialState();
  s.lights_on["sun"] = true;
  expect_invalid(s, "sun");
  s = scene.InitialState();
  s.marks.push_back({"ghost", {}, {}, Eigen::Vector3d::UnitZ()});
  expect_invalid(s, "ghost");
  EXPECT_FALSE(scene.WorldFrom("nowhere", scene.InitialState()).ok());
}

TEST(SceneTest, ValidateFindsMistakes) {
  const Scene good = LoadSmall();
  auto expect_error = [](const Scene& scene, const std::string& fragment) {
    const Status status = scene.Validate();
    ASSERT_FALSE(status.ok()) << fragment;
    EXPECT_NE(status.error().message().find(fragment), std::string::npos) << status.error().message();
  };
  Scene s = good;
  s.objects[2].name = "floor";
  expect_error(s, "two objects are named 'floor'");
  s = good;
  s.objects[1].parent = "ceiling";
  expect_error(s, "unknown parent 'ceiling'");
  s = good;
  s.objects[1].parent = "head_tilt";  // head_mount -> head_tilt -> head_pan -> head_mount
  expect_error(s, "cycle");
  s = good;
  s.objects[0].parts[0].material = 99;
  expect_error(s, "material index 99");
  s = good;
  s.objects[3].object_id = s.objects[2].object_id;
  expect_error(s, "used twice");
  s = good;
  s.objects[4].parts[0].part_id = s.objects[0].parts[0].part_id;
  expect_error(s, "used twice");
  s = good;
  s.robot.part_id_base = s.objects[0].parts[0].part_id;
  expect_error(s, "robot: part id");
  s = good;
  auto mesh = std::make_shared<TriangleMesh>(*s.objects[0].parts[0].mesh);
  mesh->triangles[0][0] = 1000;
  s.objects[0].parts[0].mesh = mesh;
  expect_error(s, "triangle 0");
  s = good;
  s.objects[0].parts[0].mesh = nullptr;
  expect_error(s, "no mesh");
  s = good;
  s.materials[1].texture = 3;
  expect_error(s, "texture index 3");
  s = good;
  s.cameras[0].model.fx = -1;
  expect_error(s, "fx");
  s = good;
  s.script[0].target = "head.roll";
  expect_error(s, "unknown variable 'head.roll'");
  s = good;
  std::swap(s.script[0], s.script[1]);
  expect_error(s, "sorted");
  s = good;
  s.lights[1].parent = "attic";
  expect_error(s, "unknown parent 'attic'");
  s = good;
  s.robot.present = false;  // "held" hangs from robot.tool
  expect_error(s, "unknown parent 'robot.tool'");
  s = good;
  s.objects[2].articulation.axis = Eigen::Vector3d(0, 0, 2);
  expect_error(s, "unit vector");
}

// Loads `yaml` and expects an error whose message contains every fragment.
void ExpectLoadError(const std::string& yaml, const std::vector<std::string>& fragments,
                     const std::filesystem::path& base_dir = {}) {
  const Result<Scene> scene = Scene::LoadString(yaml, "cell.yaml", base_dir);
  ASSERT_FALSE(scene.ok()) << yaml;
  for (const std::string& fragment : fragments) {
    EXPECT_NE(scene.error().message().find(fragment), std::string::npos)
        << "'" << fragment << "' not in: " << scene.error().message();
  }
}

TEST(SceneYamlTest, ErrorsNameFileLineAndKey) {
  const std::string materials = "materials:\n  - {name: grey, albedo: [0.5, 0.5, 0.5]}\n";
  // A misspelt key.
  ExpectLoadError(materials + "objects:\n  - name: box\n    poze: {xyz: [0, 0, 0]}\n",
                  {"cell.yaml:5", "objects[0].poze"});
  // A wrong type.
  ExpectLoadError(materials +
                      "objects:\n  - name: box\n    pose: {xyz: [0, 0, 0], rpy: [0, zero, 0]}\n"
                      "    parts: [{shape: box, size: [1, 1, 1], material: grey}]\n",
                  {"cell.yaml:5", "objects[0].pose.rpy", "zero"});
  ExpectLoadError(materials + "objects:\n  - name: box\n    pose: {xyz: [0, 0]}\n",
                  {"cell.yaml:5", "xyz", "3 numbers"});
  // An unknown material.
  ExpectLoadError(
      materials + "objects:\n  - name: box\n    parts:\n      - {shape: box, size: [1, 1, 1], material: gold}\n",
      {"cell.yaml:6", "objects[0].parts[0].material", "unknown material 'gold'", "grey"});
  // A missing mesh file.
  const std::string dir = testing::TempDir();
  ExpectLoadError(
      materials + "objects:\n  - name: thing\n    parts:\n      - {shape: mesh, file: thing.stl, material: grey}\n",
      {"cell.yaml:6", "objects[0].parts[0].file", "thing.stl"}, dir);
  // A parent cycle.
  ExpectLoadError("objects:\n  - {name: a, parent: b}\n  - {name: b, parent: c}\n  - {name: c, parent: a}\n",
                  {"cell.yaml:2", "objects[0].parent", "cycle", "a -> b -> c -> a"});
  // An unknown parent, a robot frame without a robot, duplicate names, unknown shapes and script targets.
  ExpectLoadError("objects:\n  - {name: a, parent: attic}\n", {"cell.yaml:2", "unknown parent 'attic'"});
  ExpectLoadError("objects:\n  - {name: a, parent: robot.tool}\n", {"no robot"});
  ExpectLoadError("objects:\n  - {name: a}\n  - {name: a}\n", {"cell.yaml:3", "objects[1].name", "two objects"});
  ExpectLoadError(materials + "objects:\n  - name: a\n    parts: [{shape: cone, material: grey}]\n",
                  {"cell.yaml:5", "unknown shape 'cone'"});
  ExpectLoadError(materials + "objects:\n  - name: a\n    parts: [{shape: sphere, material: grey}]\n",
                  {"cell.yaml:5", "radius"});
  ExpectLoadError("objects:\n  - {name: a}\nscript:\n  - {time: 1, set: a.angle, value: 3}\n",
                  {"cell.yaml:4", "unknown variable 'a.angle'"});
  ExpectLoadError("lights:\n  - {name: l, type: laser}\n", {"cell.yaml:2", "lights[0].type", "area, point, spot"});
  ExpectLoadError("cameras:\n  - name: c\n    intrinsics: {fx: 100, fy: 100, width: 0, height: 10}\n",
                  {"cell.yaml:3", "width"});
  ExpectLoadError("materials:\n  - {name: m, texture: {procedural: marble}}\n", {"cell.yaml:2", "marble", "concrete"});
  ExpectLoadError("materials:\n  - {name: m, texture: {file: nothing.png}}\n", {"cell.yaml:2", "nothing.png"}, dir);
  ExpectLoadError("nmae: x\n", {"cell.yaml:1", "nmae"});
  ExpectLoadError("objects: [{name: a}]\nscript: [{time: 1, move: b, pose: {}}]\n", {"unknown object 'b'"});
  // Syntax.
  ExpectLoadError("objects: [\n", {"cell.yaml"});
  // A missing file.
  const Result<Scene> missing = Scene::LoadFile(dir + "/none.yaml");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code(), ErrorCode::kNotFound);
}

TEST(SceneYamlTest, LoadFileResolvesMeshesAndTexturesBesideIt) {
  const std::string dir = testing::TempDir();
  {
    std::ofstream out(dir + "/wedge.obj");
    out << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  }
  {
    std::ofstream out(dir + "/cell.yaml");
    out << "materials:\n  - {name: grey, albedo: [0.5, 0.5, 0.5], texture: {procedural: checker, squares: [4, 2], "
           "size: 64, height: 32}}\n"
           "objects:\n  - name: wedge\n    parts:\n"
           "      - {shape: mesh, file: wedge.obj, scale: 0.01, material: grey}\n"
           "      - {name: again, shape: mesh, file: wedge.obj, scale: 0.01, material: grey}\n"
           "      - {name: sign, shape: plane, size: [0.4, 0.2], material: grey, uv_fit: true}\n";
  }
  const Result<Scene> scene = Scene::LoadFile(dir + "/cell.yaml");
  ASSERT_TRUE(scene.ok()) << scene.error().message();
  EXPECT_EQ(scene->name, "cell");
  const SceneObject& wedge = scene->objects[0];
  EXPECT_NEAR(wedge.parts[0].mesh->Bounds().max().x(), 0.01, 1e-7);
  EXPECT_EQ(wedge.parts[0].mesh, wedge.parts[1].mesh);  // read once
  // uv_fit: s across, the image's top row (t = 0) at the plane's +y edge.
  EXPECT_MATRIX_NEAR(wedge.parts[2].mesh->uvs.back(), Eigen::Vector2f(1, 0), 1e-6);
  EXPECT_MATRIX_NEAR(wedge.parts[2].mesh->uvs.front(), Eigen::Vector2f(0, 1), 1e-6);
  ASSERT_EQ(scene->textures.size(), 1u);
  EXPECT_EQ(scene->textures[0].image.width(), 64);
  EXPECT_EQ(scene->textures[0].image.height(), 32);
  EXPECT_NEAR(scene->textures[0].mean_linear.x(), 0.5 * (0.0052 + 0.8714), 0.01);  // half black, half white
}

TEST(SceneYamlTest, TheDocumentedExampleLoads) {
  const Result<Scene> scene = Scene::LoadFile(std::string(PRESIGHT_SOURCE_DIR) + "/data/scenes/example.yaml");
  ASSERT_TRUE(scene.ok()) << scene.error().message();
  EXPECT_EQ(scene->name, "example");
  EXPECT_EQ(scene->objects.size(), 9u);
  EXPECT_FALSE(scene->objects[scene->FindObject("panel")].known);
  const Result<SceneSnapshot> snapshot = scene->Snapshot(scene->InitialState());
  ASSERT_TRUE(snapshot.ok()) << snapshot.error().message();
  // The camera looks along the tilted head's x axis: down by 20 degrees, towards -x (the mount's yaw).
  const Eigen::Vector3d view = snapshot->FindCamera("left")->world_from_camera.RotateVector(Eigen::Vector3d::UnitZ());
  EXPECT_NEAR(view.z(), -std::sin(DegToRad(20)), 1e-9);
  EXPECT_LT(view.x(), -0.9);
  // The sign faces +x with its texture's t axis up.
  const SceneObject& sign = scene->objects[scene->FindObject("sign")];
  EXPECT_MATRIX_NEAR(sign.parent_from_object.RotateVector(Eigen::Vector3d::UnitZ()), Eigen::Vector3d::UnitX(), 1e-12);
  EXPECT_MATRIX_NEAR(sign.parent_from_object.RotateVector(Eigen::Vector3d::UnitY()), Eigen::Vector3d::UnitZ(), 1e-12);
  // The laser's fan spreads vertically (its x axis up) and points along the head's x.
  const PosedLaser* laser = snapshot->FindLaser("stripe");
  EXPECT_NEAR(std::abs(laser->world_from_laser.RotateVector(Eigen::Vector3d::UnitX()).z()), std::cos(DegToRad(20)),
              1e-9);
}

}  // namespace
}  // namespace presight::model
