// Scene: the description of a work cell, shared by the simulated site and the operator's local model.
//
// A scene is read from a YAML file (the format is documented in docs/scene-format.md) or built in
// (`workcell`, see workcell.h). It holds
//   - materials after seed 001 eq. 4, c = B/pi + k_s (H.N)^m: a diffuse albedo (constant, or a texture
//     image multiplied by the constant), the specular coefficient k_s and exponent m, and an emission;
//   - textures (8-bit sRGB images; renderers convert to linear reflectance);
//   - objects in a frame tree: each object has a parent ("" for the world, another object, or a frame of
//     the robot: "robot.base" (DH frame 0), "robot.link1".."robot.link6" (DH frames 1..6),
//     "robot.flange" (DH frame 6), "robot.tool" (the mounted tool's TCP)), a pose in
//     it, an optional articulation driven by a state variable, and parts (a mesh with a material);
//     objects with no parts are pure frames (a pan-tilt unit's axes, a mount);
//   - lights (area rectangles, point and spot lights), cameras and laser line projectors, each attached
//     to a parent like an object;
//   - the robot: a PUMA 560 at world_from_base, drawn from the visual shapes of its URDF;
//   - scripted changes at given times (a lamp switched, an object moved, a state set).
//
// Time enters through SceneState: the robot's joint angles, the values of the state variables, the
// lights, and the attachments made by tasks (a bolt held by the gator grip, a tool on the flange).
// Scene::Snapshot(state) resolves all frames into world poses: a SceneSnapshot is what a renderer draws
// for one instant. WorldTimeline (world_timeline.h) turns robot states and task events into the
// SceneState at any time t.
//
// Conventions: SI units; lights, cameras and lasers look along their +z axis; cameras are OpenCV's
// (x right, y down, z forward); a laser's light plane is its x-z plane (y = 0), the fan spread along x,
// centred on +z. Every part has a scene-wide unique part_id >= 1 and belongs to an object with a unique
// object_id >= 1 (id images use 0 for "nothing").
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "presight/geometry/camera_model.h"
#include "presight/geometry/rigid3.h"
#include "presight/image/image.h"
#include "presight/model/mesh.h"
#include "presight/robot/puma560_parameters.h"
#include "presight/robot/tool.h"
#include "presight/util/status.h"

namespace presight::model {

// Texture coordinates: a material's texture is sampled at (s, t) = mesh uv * uv_scale and repeats with
// period 1 in both; s runs across the image from the left column (0) to the right (1), t down the
// image from the top row (0) to the bottom row (1): pixel (s * width - 0.5, t * height - 0.5), the
// order in which images are stored and uploaded to OpenGL.
struct Texture {
  std::string name;
  Image image;  // kRgb8, sRGB-encoded
  // The mean linear reflectance of the image (seed 001: the radiosity pass uses the texture's mean).
  Eigen::Vector3f mean_linear = Eigen::Vector3f::Constant(0.5f);
};

struct Material {
  std::string name;
  // Diffuse reflectance rho, linear RGB in [0, 1); multiplied by the texture's linear value when
  // `texture` >= 0.
  Eigen::Vector3f albedo = Eigen::Vector3f::Constant(0.5f);
  int texture = -1;        // index into Scene::textures, -1 for none
  float uv_scale = 1.0f;   // texture coordinate = mesh uv * uv_scale (texture repeats per metre on primitives)
  float specular = 0.0f;   // k_s of eq. 4
  float shininess = 1.0f;  // m of eq. 4
  Eigen::Vector3f emission = Eigen::Vector3f::Zero();  // emitted radiance [W/(m^2 sr)], linear RGB
};

// How an object moves relative to its parent:
//   parent_from_object(state) = parent_from_object * joint(value of `variable`)
// Revolute: rotation by the value [rad] about `axis`; prismatic: translation by the value [m] along
// `axis`; discrete: the offset of the named state (an object whose state is not `visible` is not drawn).
struct DiscreteState {
  std::string name;
  Rigid3 offset;  // joint transform in this state
  bool visible = true;
};

struct Articulation {
  enum class Kind { kFixed, kRevolute, kPrismatic, kDiscrete };
  Kind kind = Kind::kFixed;
  std::string variable;                             // state variable name ("valve_1.angle", "head.pan")
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit, object frame (revolute, prismatic)
  double initial = 0.0;                             // initial value (revolute, prismatic)
  double min = -1e300, max = 1e300;                 // limits of the value (revolute, prismatic)
  std::vector<DiscreteState> states;                // discrete: the first is the initial state
};

struct Part {
  std::string name;
  int part_id = 0;
  std::shared_ptr<const TriangleMesh> mesh;
  int material = 0;  // index into Scene::materials
  Rigid3 object_from_part;
};

struct SceneObject {
  std::string name;  // unique
  int object_id = 0;
  std::string parent;  // "" = world
  Rigid3 parent_from_object;
  Articulation articulation;
  std::vector<Part> parts;
  // False for objects that the operator's local model does not know a priori (they must be sensed).
  bool known = true;
  // Named numbers describing the object for tests and tools (a chessboard's square size and corner
  // counts: see workcell.h). Not used by the scene itself.
  std::map<std::string, double> properties;
};

struct Light {
  enum class Kind { kArea, kPoint, kSpot };
  std::string name;
  Kind kind = Kind::kArea;
  std::string parent;  // "" = world
  Rigid3 parent_from_light;
  // Area: a size.x() by size.y() rectangle centred on the light's origin in its x-y plane, emitting
  // `radiance` [W/(m^2 sr)] from its +z side only.
  Eigen::Vector2d size = Eigen::Vector2d(0.5, 0.5);
  Eigen::Vector3f radiance = Eigen::Vector3f::Zero();
  // Point and spot: radiant intensity [W/sr] along +z; a spot's intensity falls off smoothly from
  // `spot_inner` to zero at `spot_outer` (half angles from +z, radians).
  Eigen::Vector3f intensity = Eigen::Vector3f::Zero();
  double spot_inner = 0.4, spot_outer = 0.6;
  bool on = true;  // initial state
};

// What a real camera does to the light it receives (sim applies these; a GL renderer ignores them).
struct CameraEffects {
  double exposure = 1.0;           // image value = exposure * radiance, before gamma
  double gamma = 2.2;              // encoding exponent 1/gamma; 1 = linear
  double noise_sigma = 0.0;        // additive Gaussian noise, standard deviation in 8-bit grey levels
  bool narrow_band_690nm = false;  // monochrome through a 690 nm interference filter (laser camera)
};

struct CameraSpec {
  std::string name;  // unique among cameras ("left", "right")
  std::string parent;
  Rigid3 parent_from_camera;
  CameraModel model;
  CameraEffects effects;
};

struct LaserSpec {
  std::string name;
  std::string parent;
  Rigid3 parent_from_laser;
  double fan_angle = 0.5235987755982988;  // full fan angle [rad] (30 degrees)
  double line_width = 0.001;              // 1/e^2 width of the light sheet [m] at 1 m
  double power = 1.0;                     // radiant intensity in the plane [W/rad], at 690 nm
  bool on = true;
};

struct RobotInstance {
  bool present = false;
  robot::Puma560Parameters parameters = robot::Puma560Parameters::CorkeArmstrong();
  std::string parent;  // "" = world
  Rigid3 parent_from_base;
  robot::JointVector initial_q = robot::JointVector::Zero();
  int object_id = 0;  // the arm's links get part ids part_id_base + link (0 pedestal .. 6)
  int part_id_base = 0;
  int material = 0;  // the arm's paint
  // The pedestal below frame 0 (part part_id_base + 0), from the floor up to pedestal_height [m] below
  // the shoulder, as in robot/urdf.h.
  bool pedestal = true;
  double pedestal_height = 0.66;
  // The tools the arm can carry: an object of the same name hanging from "robot.flange" is the mounted
  // tool, and "robot.tool" is its TCP (the object frame is the tool's flange frame, so that the object
  // sits at the identity pose on the flange). With none mounted, "robot.tool" is the flange.
  std::vector<robot::Tool> tools = robot::StandardTools();
};

struct ScriptedChange {
  enum class Kind { kSetVariable, kSetDiscrete, kLight, kMoveObject };
  double time = 0.0;  // [s] scene time
  Kind kind = Kind::kSetVariable;
  std::string target;  // variable, object or light name
  double value = 0.0;  // kSetVariable
  std::string state;   // kSetDiscrete
  bool on = true;      // kLight
  Rigid3 pose;         // kMoveObject: the new parent_from_object
};

// A run-time re-parenting: the object hangs from `parent` at parent_from_object (a grasped bolt on
// "robot.tool", a tool on "robot.flange", a cap put on the table at a new pose in the world).
struct Attachment {
  std::string parent;
  Rigid3 parent_from_object;
};

// A scorch line left by the torch on an object, in that object's frame [m].
struct TorchMark {
  std::string object;
  Eigen::Vector3d start_in_object = Eigen::Vector3d::Zero();
  Eigen::Vector3d end_in_object = Eigen::Vector3d::Zero();
  // The surface normal at the mark, object frame (the mark is drawn as a thin dark box on the surface).
  Eigen::Vector3d normal_in_object = Eigen::Vector3d::UnitZ();
};

// Everything that changes with time.
struct SceneState {
  double time = 0.0;  // [s]
  robot::JointVector robot_q = robot::JointVector::Zero();
  std::map<std::string, double> variables;      // continuous articulations
  std::map<std::string, std::string> discrete;  // discrete articulations
  std::map<std::string, bool> lights_on;
  std::map<std::string, Attachment> attachments;  // object name -> attachment
  std::vector<TorchMark> marks;
};

// One part resolved into the world.
struct PosedPart {
  int object_index = 0;  // into Scene::objects, or -1 for the robot and torch marks
  int object_id = 0;
  int part_id = 0;
  std::string name;  // "object/part"
  std::shared_ptr<const TriangleMesh> mesh;
  int material = 0;
  Rigid3 world_from_part;
};

struct PosedLight {
  Light light;  // `on` holds the current state
  Rigid3 world_from_light;
};

struct PosedCamera {
  CameraSpec spec;
  Rigid3 world_from_camera;
};

struct PosedLaser {
  LaserSpec spec;  // `on` holds the current state
  Rigid3 world_from_laser;
};

// The scene at one instant: what a renderer draws. Shares meshes and textures with the scene.
struct SceneSnapshot {
  double time = 0.0;
  std::vector<PosedPart> parts;  // only visible parts
  std::vector<PosedLight> lights;
  std::vector<PosedCamera> cameras;
  std::vector<PosedLaser> lasers;
  std::shared_ptr<const std::vector<Material>> materials;
  std::shared_ptr<const std::vector<Texture>> textures;
  // Changes whenever anything that affects view-independent lighting changes (a pose, a visibility,
  // a light, a mark); equal for snapshots of identical geometry and lighting. Renderers key caches on it.
  std::uint64_t lighting_key = 0;

  const PosedCamera* FindCamera(std::string_view name) const;
  const PosedLaser* FindLaser(std::string_view name) const;
};

class Scene {
 public:
  // Reads a scene file. Mesh and texture paths are relative to the file's folder. Errors name the file,
  // line and key ("cell.yaml:14: key 'objects[3].pose.rpy': expected 3 numbers").
  static Result<Scene> LoadFile(const std::filesystem::path& path);
  // The same from text; `origin` names it in errors, `base_dir` resolves relative paths.
  static Result<Scene> LoadString(std::string_view yaml, std::string_view origin,
                                  const std::filesystem::path& base_dir = {});

  std::string name;
  std::string description;
  std::vector<Material> materials;
  std::vector<Texture> textures;
  std::vector<SceneObject> objects;
  std::vector<Light> lights;
  std::vector<CameraSpec> cameras;
  std::vector<LaserSpec> lasers;
  RobotInstance robot;
  std::vector<ScriptedChange> script;  // sorted by time

  // Checks names unique, parents resolvable without cycles, indices in range, ids unique, meshes valid.
  Status Validate() const;

  int FindObject(std::string_view name) const;  // index or -1
  int FindMaterial(std::string_view name) const;

  // The state at time 0: initial articulation values, lights as declared, the robot at initial_q.
  SceneState InitialState() const;
  // Applies the scripted changes with from_time < time <= to_time, in order, to `state`.
  void ApplyScript(double from_time, double to_time, SceneState& state) const;

  // Resolves every frame for `state`. Errors (kInvalidArgument) for a state naming unknown objects,
  // variables or discrete states, or an attachment to an unknown parent.
  Result<SceneSnapshot> Snapshot(const SceneState& state) const;

  // The world pose of a named frame (an object, "robot.flange", ...) in `state`.
  Result<Rigid3> WorldFrom(std::string_view frame, const SceneState& state) const;

 private:
  // Shared copies of materials and textures for snapshots (made by Validate and the loaders).
  mutable std::shared_ptr<const std::vector<Material>> shared_materials_;
  mutable std::shared_ptr<const std::vector<Texture>> shared_textures_;
};

}  // namespace presight::model
