#include "presight/model/scene.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <set>
#include <unordered_map>
#include <utility>

#include "presight/robot/urdf.h"
#include "presight/util/text.h"

namespace presight::model {
namespace {

constexpr int kRobotLinkParts = robot::kNumJoints + 1;  // pedestal (base link) and links 1..6
constexpr double kMarkWidth = 0.004;                    // [m] across the scorch line
constexpr double kMarkThickness = 0.0006;               // [m] above the surface
constexpr const char* kMarkMaterial = "torch_mark";

// Robot frames by name: 0 base, 1..6 DH frames, 7 flange, 8 tool; -1 for other names.
int RobotFrameIndex(std::string_view name) {
  if (!name.starts_with("robot.")) return -1;
  const std::string_view rest = name.substr(6);
  if (rest == "base") return 0;
  if (rest == "flange") return 7;
  if (rest == "tool") return 8;
  if (rest.size() == 5 && rest.starts_with("link") && rest[4] >= '1' && rest[4] <= '6') return rest[4] - '0';
  return -1;
}

// FNV-1a over the bytes of values.
class Hasher {
 public:
  void Bytes(const void* data, std::size_t size) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) {
      hash_ ^= p[i];
      hash_ *= 1099511628211ull;
    }
  }
  void Int(std::int64_t v) { Bytes(&v, sizeof v); }
  void Double(double v) {
    if (v == 0.0) v = 0.0;  // -0 and +0 alike
    Bytes(&v, sizeof v);
  }
  void Pose(const Rigid3& pose) {
    for (int i = 0; i < 3; ++i) Double(pose.translation()[i]);
    Eigen::Quaterniond q = pose.rotation();
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // q and -q are one rotation
    for (int i = 0; i < 4; ++i) Double(q.coeffs()[i]);
  }
  void Vector(const Eigen::Vector3d& v) {
    for (int i = 0; i < 3; ++i) Double(v[i]);
  }
  std::uint64_t value() const { return hash_; }

 private:
  std::uint64_t hash_ = 14695981039346656037ull;
};

TriangleMesh ShapeMesh(const robot::VisualShape& shape) {
  if (shape.kind == robot::VisualShape::Kind::kBox) return MakeBox(shape.size);
  return MakeCylinder(shape.size[0], shape.size[1], 32);
}

using RobotMeshes = std::array<std::shared_ptr<const TriangleMesh>, kRobotLinkParts>;

// The arm's meshes, made once per set of parameters and shared by every scene and snapshot.
std::shared_ptr<const RobotMeshes> RobotMeshesFor(const RobotInstance& robot) {
  std::vector<double> key;
  for (const robot::DhLink& dh : robot.parameters.dh) key.insert(key.end(), {dh.a, dh.alpha, dh.d});
  key.push_back(robot.pedestal ? robot.pedestal_height : -1.0);
  static std::mutex mutex;
  static std::map<std::vector<double>, std::shared_ptr<const RobotMeshes>> cache;
  std::lock_guard lock(mutex);
  auto& entry = cache[key];
  if (!entry) {
    robot::UrdfOptions options;
    options.pedestal = robot.pedestal;
    options.pedestal_height = robot.pedestal_height;
    auto meshes = std::make_shared<RobotMeshes>();
    for (int link = 0; link < kRobotLinkParts; ++link) {
      TriangleMesh mesh;
      for (const robot::VisualShape& shape : robot::Puma560LinkShapes(robot.parameters, link, options)) {
        mesh.Append(ShapeMesh(shape), shape.frame_from_shape);
      }
      (*meshes)[link] = std::make_shared<const TriangleMesh>(std::move(mesh));
    }
    entry = std::move(meshes);
  }
  return entry;
}

// A mark's box, shared between snapshots for marks of the same length (to 0.1 mm).
std::shared_ptr<const TriangleMesh> MarkMesh(double length) {
  const long long key = std::llround(std::max(length, 1e-4) * 1e4);
  static std::mutex mutex;
  static std::map<long long, std::shared_ptr<const TriangleMesh>> cache;
  std::lock_guard lock(mutex);
  auto& entry = cache[key];
  if (!entry) {
    entry = std::make_shared<const TriangleMesh>(
        MakeBox(Eigen::Vector3d(static_cast<double>(key) * 1e-4 + kMarkWidth, kMarkWidth, kMarkThickness)));
  }
  return entry;
}

// The transform of a mark's box in its object's frame: x along the line, z along the normal, resting on
// the surface.
Rigid3 ObjectFromMark(const TorchMark& mark) {
  Eigen::Vector3d x = mark.end_in_object - mark.start_in_object;
  Eigen::Vector3d z =
      mark.normal_in_object.norm() > 1e-12 ? mark.normal_in_object.normalized() : Eigen::Vector3d::UnitZ();
  x -= x.dot(z) * z;
  if (x.norm() < 1e-9) x = z.unitOrthogonal();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r << x, y, z;
  const Eigen::Vector3d centre = 0.5 * (mark.start_in_object + mark.end_in_object) + 0.5 * kMarkThickness * z;
  return Rigid3(r, centre);
}

Error Invalid(std::string message) {
  return Error(ErrorCode::kInvalidArgument, std::move(message));
}

// Resolves the frames of one scene state. Every world pose is computed at most once.
class FrameResolver {
 public:
  FrameResolver(const Scene& scene, const SceneState& state) : scene_(scene), state_(state) {}

  // Indexes the scene and checks that the state names only what exists.
  Status Init() {
    const int n = static_cast<int>(scene_.objects.size());
    index_.reserve(n * 2);
    for (int i = 0; i < n; ++i) index_.emplace(scene_.objects[i].name, i);
    for (const SceneObject& object : scene_.objects) {
      const Articulation& a = object.articulation;
      if (a.kind == Articulation::Kind::kRevolute || a.kind == Articulation::Kind::kPrismatic) {
        continuous_.emplace(a.variable, &a);
      } else if (a.kind == Articulation::Kind::kDiscrete) {
        discrete_.emplace(a.variable, &a);
      }
    }
    for (const auto& [name, value] : state_.variables) {
      if (!continuous_.contains(name)) return Invalid("state sets unknown variable '" + name + "'");
      if (!std::isfinite(value))
        return Invalid(StringPrintf("state variable '%s' = %g is not finite", name.c_str(), value));
    }
    for (const auto& [name, value] : state_.discrete) {
      const auto it = discrete_.find(name);
      if (it == discrete_.end()) return Invalid("state sets unknown discrete variable '" + name + "'");
      const auto& states = it->second->states;
      if (std::none_of(states.begin(), states.end(), [&](const DiscreteState& s) { return s.name == value; })) {
        return Invalid("discrete variable '" + name + "' has no state '" + value + "'");
      }
    }
    attachment_.assign(n, nullptr);
    for (const auto& [name, attachment] : state_.attachments) {
      const auto it = index_.find(name);
      if (it == index_.end()) return Invalid("attachment of unknown object '" + name + "'");
      if (!FrameExists(attachment.parent)) {
        return Invalid("object '" + name + "' is attached to unknown frame '" + attachment.parent + "'");
      }
      if (attachment.parent == name) return Invalid("object '" + name + "' is attached to itself");
      attachment_[it->second] = &attachment;
    }
    for (const auto& [name, on] : state_.lights_on) {
      const bool light =
          std::any_of(scene_.lights.begin(), scene_.lights.end(), [&](const Light& l) { return l.name == name; });
      const bool laser =
          std::any_of(scene_.lasers.begin(), scene_.lasers.end(), [&](const LaserSpec& l) { return l.name == name; });
      if (!light && !laser) return Invalid("state switches unknown light '" + name + "'");
    }
    for (const TorchMark& mark : state_.marks) {
      if (!index_.contains(mark.object)) return Invalid("torch mark on unknown object '" + mark.object + "'");
    }
    if (!state_.robot_q.allFinite()) return Invalid("robot joint angles are not finite");
    world_.resize(n);
    visible_.assign(n, true);
    visit_.assign(n, 0);
    for (int link = 0; link <= robot::kNumJoints; ++link) {
      base_from_dh_[link] = robot::BaseFromDhFrame(scene_.robot.parameters, state_.robot_q, link);
    }
    return OkStatus();
  }

  bool FrameExists(std::string_view frame) const {
    if (frame.empty()) return true;
    if (index_.contains(frame)) return true;
    return scene_.robot.present && RobotFrameIndex(frame) >= 0;
  }

  int ObjectIndex(std::string_view name) const {
    const auto it = index_.find(name);
    return it == index_.end() ? -1 : it->second;
  }

  // The parent an object hangs from in this state.
  const std::string& ParentOf(int index) const {
    return attachment_[index] ? attachment_[index]->parent : scene_.objects[index].parent;
  }

  Result<Rigid3> WorldFrom(std::string_view frame) {
    if (frame.empty()) return Rigid3();
    if (const int index = ObjectIndex(frame); index >= 0) return WorldFromObject(index);
    const int robot_frame = RobotFrameIndex(frame);
    if (!scene_.robot.present || robot_frame < 0)
      return Error(ErrorCode::kNotFound, "unknown frame '" + std::string(frame) + "'");
    PRESIGHT_ASSIGN_OR_RETURN(const Rigid3 world_from_base, WorldFromRobotBase());
    if (robot_frame <= robot::kNumJoints) return world_from_base * base_from_dh_[robot_frame];
    if (robot_frame == 7) return world_from_base * base_from_dh_[robot::kNumJoints];
    // The tool: the TCP of a tool object hanging from the flange.
    for (const robot::Tool& tool : scene_.robot.tools) {
      const int index = ObjectIndex(tool.name);
      if (index < 0 || ParentOf(index) != "robot.flange") continue;
      PRESIGHT_ASSIGN_OR_RETURN(const Rigid3 world_from_object, WorldFromObject(index));
      return world_from_object * tool.flange_from_tool;
    }
    return world_from_base * base_from_dh_[robot::kNumJoints];
  }

  Result<Rigid3> WorldFromRobotBase() {
    if (robot_base_) return *robot_base_;
    if (in_robot_base_) return Invalid("the robot's parent frame '" + scene_.robot.parent + "' depends on the robot");
    in_robot_base_ = true;
    Result<Rigid3> world_from_parent = WorldFrom(scene_.robot.parent);
    in_robot_base_ = false;
    if (!world_from_parent.ok()) return world_from_parent.error();
    robot_base_ = *world_from_parent * scene_.robot.parent_from_base;
    return *robot_base_;
  }

  Result<Rigid3> WorldFromObject(int index) {
    if (visit_[index] == 2) return world_[index];
    const SceneObject& object = scene_.objects[index];
    if (visit_[index] == 1) return Invalid("the frames of object '" + object.name + "' form a cycle");
    visit_[index] = 1;
    const Attachment* attachment = attachment_[index];
    Result<Rigid3> world_from_parent = WorldFrom(attachment ? attachment->parent : object.parent);
    if (!world_from_parent.ok()) {
      visit_[index] = 0;
      return world_from_parent.error();
    }
    Rigid3 parent_from_object = attachment ? attachment->parent_from_object : object.parent_from_object;
    bool visible = true;
    if (!attachment) {
      PRESIGHT_ASSIGN_OR_RETURN(const Rigid3 joint, Joint(object.articulation, visible));
      parent_from_object = parent_from_object * joint;
    } else if (object.articulation.kind == Articulation::Kind::kDiscrete) {
      // An attached object keeps its discrete visibility.
      PRESIGHT_ASSIGN_OR_RETURN(const Rigid3 unused, Joint(object.articulation, visible));
      (void)unused;
    }
    world_[index] = *world_from_parent * parent_from_object;
    visible_[index] = visible;
    visit_[index] = 2;
    return world_[index];
  }

  bool Visible(int index) const { return visible_[index]; }

 private:
  Result<Rigid3> Joint(const Articulation& a, bool& visible) const {
    switch (a.kind) {
      case Articulation::Kind::kFixed: return Rigid3();
      case Articulation::Kind::kRevolute:
      case Articulation::Kind::kPrismatic: {
        const auto it = state_.variables.find(a.variable);
        const double value = std::clamp(it == state_.variables.end() ? a.initial : it->second, a.min, a.max);
        if (a.kind == Articulation::Kind::kRevolute) {
          return Rigid3::Rotation(Eigen::Quaterniond(Eigen::AngleAxisd(value, a.axis.normalized())));
        }
        return Rigid3::Translation(value * a.axis);
      }
      case Articulation::Kind::kDiscrete: {
        if (a.states.empty()) return Invalid("discrete variable '" + a.variable + "' has no states");
        const auto it = state_.discrete.find(a.variable);
        const std::string& name = it == state_.discrete.end() ? a.states.front().name : it->second;
        for (const DiscreteState& s : a.states) {
          if (s.name == name) {
            visible = s.visible;
            return s.offset;
          }
        }
        return Invalid("discrete variable '" + a.variable + "' has no state '" + name + "'");
      }
    }
    return Rigid3();
  }

  const Scene& scene_;
  const SceneState& state_;
  std::unordered_map<std::string_view, int> index_;
  std::unordered_map<std::string_view, const Articulation*> continuous_;
  std::unordered_map<std::string_view, const Articulation*> discrete_;
  std::vector<const Attachment*> attachment_;
  std::vector<Rigid3> world_;
  std::vector<bool> visible_;
  std::vector<std::uint8_t> visit_;  // 0 not yet, 1 in progress, 2 done
  std::array<Rigid3, robot::kNumJoints + 1> base_from_dh_;
  std::optional<Rigid3> robot_base_;
  bool in_robot_base_ = false;
};

std::shared_ptr<const std::vector<Material>> MakeSharedMaterials(const std::vector<Material>& materials) {
  auto shared = std::make_shared<std::vector<Material>>(materials);
  if (std::none_of(materials.begin(), materials.end(), [](const Material& m) { return m.name == kMarkMaterial; })) {
    Material scorch;
    scorch.name = kMarkMaterial;
    scorch.albedo = Eigen::Vector3f(0.025f, 0.022f, 0.02f);
    shared->push_back(scorch);
  }
  return shared;
}

int MarkMaterialIndex(const std::vector<Material>& materials) {
  for (std::size_t i = 0; i < materials.size(); ++i) {
    if (materials[i].name == kMarkMaterial) return static_cast<int>(i);
  }
  return -1;
}

bool IsUnit(const Eigen::Vector3d& v) {
  return v.allFinite() && std::abs(v.norm() - 1.0) < 1e-6;
}

bool Finite(const Rigid3& pose) {
  return pose.translation().allFinite() && pose.rotation().coeffs().allFinite();
}

}  // namespace

const PosedCamera* SceneSnapshot::FindCamera(std::string_view name) const {
  for (const PosedCamera& camera : cameras) {
    if (camera.spec.name == name) return &camera;
  }
  return nullptr;
}

const PosedLaser* SceneSnapshot::FindLaser(std::string_view name) const {
  for (const PosedLaser& laser : lasers) {
    if (laser.spec.name == name) return &laser;
  }
  return nullptr;
}

int Scene::FindObject(std::string_view object_name) const {
  for (std::size_t i = 0; i < objects.size(); ++i) {
    if (objects[i].name == object_name) return static_cast<int>(i);
  }
  return -1;
}

int Scene::FindMaterial(std::string_view material_name) const {
  for (std::size_t i = 0; i < materials.size(); ++i) {
    if (materials[i].name == material_name) return static_cast<int>(i);
  }
  return -1;
}

Status Scene::Validate() const {
  const std::string where = "scene '" + name + "': ";
  auto fail = [&](const std::string& message) -> Status { return Invalid(where + message); };

  // Materials and textures.
  std::set<std::string, std::less<>> names;
  for (const Texture& texture : textures) {
    if (texture.image.empty() || texture.image.format() != PixelFormat::kRgb8) {
      return fail("texture '" + texture.name + "' must be a non-empty rgb8 image");
    }
  }
  for (const Material& m : materials) {
    if (m.name.empty()) return fail("a material has no name");
    if (!names.insert(m.name).second) return fail("two materials are named '" + m.name + "'");
    if (m.texture < -1 || m.texture >= static_cast<int>(textures.size())) {
      return fail(StringPrintf("material '%s': texture index %d out of range", m.name.c_str(), m.texture));
    }
    if (!m.albedo.allFinite() || (m.albedo.array() < 0.0f).any() || (m.albedo.array() > 1.0f).any()) {
      return fail("material '" + m.name + "': albedo must lie in [0, 1]");
    }
    if (!m.emission.allFinite() || (m.emission.array() < 0.0f).any()) {
      return fail("material '" + m.name + "': emission must be finite and >= 0");
    }
    if (!std::isfinite(m.uv_scale) || !(m.specular >= 0.0f) || !(m.shininess > 0.0f) || !std::isfinite(m.specular) ||
        !std::isfinite(m.shininess)) {
      return fail("material '" + m.name + "': uv_scale, specular >= 0 and shininess > 0 must be finite");
    }
  }
  const int material_count = static_cast<int>(materials.size());

  // Objects: names, ids, parts.
  std::set<std::string, std::less<>> object_names;
  std::set<int> object_ids;
  std::set<int> part_ids;
  for (const SceneObject& object : objects) {
    if (object.name.empty()) return fail("an object has no name");
    if (object.name == "robot" || RobotFrameIndex(object.name) >= 0 || object.name.starts_with("marks/")) {
      return fail("object name '" + object.name + "' is reserved");
    }
    if (!object_names.insert(object.name).second) return fail("two objects are named '" + object.name + "'");
    if (object.object_id < 1)
      return fail(StringPrintf("object '%s': id %d must be >= 1", object.name.c_str(), object.object_id));
    if (!object_ids.insert(object.object_id).second) {
      return fail(StringPrintf("object '%s': id %d is used twice", object.name.c_str(), object.object_id));
    }
    if (!Finite(object.parent_from_object)) return fail("object '" + object.name + "': pose is not finite");
    std::set<std::string, std::less<>> part_names;
    for (const Part& part : object.parts) {
      const std::string part_where = "object '" + object.name + "', part '" + part.name + "': ";
      if (!part_names.insert(part.name).second) return fail(part_where + "two parts have this name");
      if (part.part_id < 1) return fail(part_where + StringPrintf("id %d must be >= 1", part.part_id));
      if (!part_ids.insert(part.part_id).second)
        return fail(part_where + StringPrintf("id %d is used twice", part.part_id));
      if (part.material < 0 || part.material >= material_count) {
        return fail(part_where + StringPrintf("material index %d out of range", part.material));
      }
      if (!part.mesh) return fail(part_where + "no mesh");
      if (const Status mesh = part.mesh->Validate(); !mesh.ok()) return fail(part_where + mesh.error().message());
      if (!Finite(part.object_from_part)) return fail(part_where + "pose is not finite");
    }
    const Articulation& a = object.articulation;
    const std::string art = "object '" + object.name + "': articulation: ";
    switch (a.kind) {
      case Articulation::Kind::kFixed: break;
      case Articulation::Kind::kRevolute:
      case Articulation::Kind::kPrismatic:
        if (a.variable.empty()) return fail(art + "no variable");
        if (!IsUnit(a.axis)) return fail(art + "axis must be a unit vector");
        if (!(a.min <= a.initial && a.initial <= a.max)) return fail(art + "initial value outside [min, max]");
        break;
      case Articulation::Kind::kDiscrete: {
        if (a.variable.empty()) return fail(art + "no variable");
        if (a.states.empty()) return fail(art + "no states");
        std::set<std::string, std::less<>> state_names;
        for (const DiscreteState& s : a.states) {
          if (!state_names.insert(s.name).second) return fail(art + "two states are named '" + s.name + "'");
        }
        break;
      }
    }
  }
  // A variable drives articulations of one kind only.
  std::map<std::string, Articulation::Kind, std::less<>> variable_kinds;
  for (const SceneObject& object : objects) {
    const Articulation& a = object.articulation;
    if (a.kind == Articulation::Kind::kFixed) continue;
    const auto [it, inserted] = variable_kinds.emplace(a.variable, a.kind);
    if (!inserted && it->second != a.kind)
      return fail("variable '" + a.variable + "' drives articulations of different kinds");
  }

  // The robot.
  if (robot.present) {
    if (const Status p = robot.parameters.Validate(); !p.ok()) return fail("robot: " + p.error().message());
    if (robot.object_id < 1 || !object_ids.insert(robot.object_id).second) {
      return fail(StringPrintf("robot: object id %d must be >= 1 and unused", robot.object_id));
    }
    for (int link = 0; link < kRobotLinkParts; ++link) {
      if (robot.part_id_base + link < 1 || !part_ids.insert(robot.part_id_base + link).second) {
        return fail(StringPrintf("robot: part id %d must be >= 1 and unused", robot.part_id_base + link));
      }
    }
    if (robot.material < 0 || robot.material >= material_count) {
      return fail(StringPrintf("robot: material index %d out of range", robot.material));
    }
    if (!robot.initial_q.allFinite()) return fail("robot: initial joint angles are not finite");
    if (!(robot.pedestal_height > 0.0)) return fail("robot: pedestal_height must be positive");
    for (const robot::Tool& tool : robot.tools) {
      if (const Status t = tool.Validate(); !t.ok()) return fail("robot: " + t.error().message());
    }
  }

  // Lights, cameras and lasers.
  std::set<std::string, std::less<>> light_names;
  for (const Light& light : lights) {
    if (light.name.empty() || !light_names.insert(light.name).second)
      return fail("light names must be unique and non-empty: '" + light.name + "'");
    if (!light.radiance.allFinite() || !light.intensity.allFinite() || !light.size.allFinite() ||
        !(light.spot_inner >= 0.0 && light.spot_inner <= light.spot_outer)) {
      return fail("light '" + light.name + "': values must be finite and 0 <= spot_inner <= spot_outer");
    }
  }
  std::set<std::string, std::less<>> camera_names;
  for (const CameraSpec& camera : cameras) {
    if (camera.name.empty() || !camera_names.insert(camera.name).second)
      return fail("camera names must be unique and non-empty: '" + camera.name + "'");
    if (const Status m = camera.model.Validate(); !m.ok())
      return fail("camera '" + camera.name + "': " + m.error().message());
  }
  std::set<std::string, std::less<>> laser_names;
  for (const LaserSpec& laser : lasers) {
    if (laser.name.empty() || !laser_names.insert(laser.name).second)
      return fail("laser names must be unique and non-empty: '" + laser.name + "'");
    if (light_names.contains(laser.name)) return fail("laser '" + laser.name + "' has the name of a light");
    if (!(laser.fan_angle > 0.0) || !(laser.line_width > 0.0) || !(laser.power >= 0.0)) {
      return fail("laser '" + laser.name + "': fan_angle and line_width must be positive, power >= 0");
    }
  }

  // Every frame resolves in the initial state (parents exist, no cycles).
  const SceneState initial = InitialState();
  FrameResolver resolver(*this, initial);
  PRESIGHT_TRY(resolver.Init());
  for (const SceneObject& object : objects) {
    if (!resolver.FrameExists(object.parent))
      return fail("object '" + object.name + "': unknown parent '" + object.parent + "'");
  }
  auto check_parent = [&](const std::string& what, const std::string& parent) -> Status {
    if (!resolver.FrameExists(parent)) return fail(what + ": unknown parent '" + parent + "'");
    return OkStatus();
  };
  for (const Light& light : lights) PRESIGHT_TRY(check_parent("light '" + light.name + "'", light.parent));
  for (const CameraSpec& camera : cameras) PRESIGHT_TRY(check_parent("camera '" + camera.name + "'", camera.parent));
  for (const LaserSpec& laser : lasers) PRESIGHT_TRY(check_parent("laser '" + laser.name + "'", laser.parent));
  if (robot.present) {
    PRESIGHT_TRY(check_parent("robot", robot.parent));
    if (const Result<Rigid3> base = resolver.WorldFromRobotBase(); !base.ok()) return fail(base.error().message());
  }
  for (std::size_t i = 0; i < objects.size(); ++i) {
    if (const Result<Rigid3> pose = resolver.WorldFromObject(static_cast<int>(i)); !pose.ok()) {
      return fail(pose.error().message());
    }
  }

  // The script.
  for (std::size_t i = 0; i < script.size(); ++i) {
    const ScriptedChange& c = script[i];
    const std::string what = StringPrintf("script entry %zu (t = %g s): ", i + 1, c.time);
    if (!std::isfinite(c.time)) return fail(what + "time is not finite");
    if (i > 0 && c.time < script[i - 1].time) return fail(what + "entries must be sorted by time");
    switch (c.kind) {
      case ScriptedChange::Kind::kSetVariable: {
        const auto it = variable_kinds.find(c.target);
        if (it == variable_kinds.end() || it->second == Articulation::Kind::kDiscrete) {
          return fail(what + "unknown variable '" + c.target + "'");
        }
        break;
      }
      case ScriptedChange::Kind::kSetDiscrete: {
        bool found = false;
        for (const SceneObject& object : objects) {
          const Articulation& a = object.articulation;
          if (a.kind != Articulation::Kind::kDiscrete || a.variable != c.target) continue;
          found =
              std::any_of(a.states.begin(), a.states.end(), [&](const DiscreteState& s) { return s.name == c.state; });
          if (!found) return fail(what + "discrete variable '" + c.target + "' has no state '" + c.state + "'");
        }
        if (!found) return fail(what + "unknown discrete variable '" + c.target + "'");
        break;
      }
      case ScriptedChange::Kind::kLight:
        if (!light_names.contains(c.target) && !laser_names.contains(c.target)) {
          return fail(what + "unknown light '" + c.target + "'");
        }
        break;
      case ScriptedChange::Kind::kMoveObject:
        if (FindObject(c.target) < 0) return fail(what + "unknown object '" + c.target + "'");
        if (!Finite(c.pose)) return fail(what + "pose is not finite");
        break;
    }
  }

  shared_materials_ = MakeSharedMaterials(materials);
  shared_textures_ = std::make_shared<const std::vector<Texture>>(textures);
  return OkStatus();
}

SceneState Scene::InitialState() const {
  SceneState state;
  state.robot_q = robot.initial_q;
  for (const SceneObject& object : objects) {
    const Articulation& a = object.articulation;
    if (a.kind == Articulation::Kind::kRevolute || a.kind == Articulation::Kind::kPrismatic) {
      state.variables.emplace(a.variable, a.initial);
    } else if (a.kind == Articulation::Kind::kDiscrete && !a.states.empty()) {
      state.discrete.emplace(a.variable, a.states.front().name);
    }
  }
  for (const Light& light : lights) state.lights_on[light.name] = light.on;
  for (const LaserSpec& laser : lasers) state.lights_on[laser.name] = laser.on;
  return state;
}

void Scene::ApplyScript(double from_time, double to_time, SceneState& state) const {
  for (const ScriptedChange& c : script) {
    if (!(c.time > from_time && c.time <= to_time)) continue;
    switch (c.kind) {
      case ScriptedChange::Kind::kSetVariable: state.variables[c.target] = c.value; break;
      case ScriptedChange::Kind::kSetDiscrete: state.discrete[c.target] = c.state; break;
      case ScriptedChange::Kind::kLight: state.lights_on[c.target] = c.on; break;
      case ScriptedChange::Kind::kMoveObject: {
        const int index = FindObject(c.target);
        if (index < 0) break;  // Validate refuses such scripts
        state.attachments[c.target] = Attachment{objects[index].parent, c.pose};
        break;
      }
    }
  }
}

Result<Rigid3> Scene::WorldFrom(std::string_view frame, const SceneState& state) const {
  FrameResolver resolver(*this, state);
  PRESIGHT_TRY(resolver.Init());
  Result<Rigid3> pose = resolver.WorldFrom(frame);
  if (!pose.ok() && pose.error().code() == ErrorCode::kNotFound) return Invalid(pose.error().message());
  return pose;
}

Result<SceneSnapshot> Scene::Snapshot(const SceneState& state) const {
  FrameResolver resolver(*this, state);
  PRESIGHT_TRY(resolver.Init());
  SceneSnapshot snapshot;
  snapshot.time = state.time;
  snapshot.materials = shared_materials_ ? shared_materials_ : MakeSharedMaterials(materials);
  snapshot.textures = shared_textures_ ? shared_textures_ : std::make_shared<const std::vector<Texture>>(textures);
  Hasher hash;

  std::size_t part_count = robot.present ? kRobotLinkParts : 0;
  for (const SceneObject& object : objects) part_count += object.parts.size();
  snapshot.parts.reserve(part_count + state.marks.size());
  int max_part_id = 0;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    const SceneObject& object = objects[i];
    PRESIGHT_ASSIGN_OR_RETURN(const Rigid3 world_from_object, resolver.WorldFromObject(static_cast<int>(i)));
    for (const Part& part : object.parts) max_part_id = std::max(max_part_id, part.part_id);
    if (!resolver.Visible(static_cast<int>(i))) continue;
    for (const Part& part : object.parts) {
      PosedPart& posed = snapshot.parts.emplace_back();
      posed.object_index = static_cast<int>(i);
      posed.object_id = object.object_id;
      posed.part_id = part.part_id;
      posed.name = object.name + "/" + part.name;
      posed.mesh = part.mesh;
      posed.material = part.material;
      posed.world_from_part = world_from_object * part.object_from_part;
    }
  }
  if (robot.present) {
    PRESIGHT_ASSIGN_OR_RETURN(const Rigid3 world_from_base, resolver.WorldFromRobotBase());
    const std::shared_ptr<const RobotMeshes> meshes = RobotMeshesFor(robot);
    static const std::array<const char*, kRobotLinkParts> kLinkNames = {
        "robot/pedestal", "robot/link1", "robot/link2", "robot/link3", "robot/link4", "robot/link5", "robot/link6"};
    for (int link = 0; link < kRobotLinkParts; ++link) {
      if ((*meshes)[link]->triangles.empty()) continue;
      PosedPart& posed = snapshot.parts.emplace_back();
      posed.object_index = -1;
      posed.object_id = robot.object_id;
      posed.part_id = robot.part_id_base + link;
      posed.name = kLinkNames[link];
      posed.mesh = (*meshes)[link];
      posed.material = robot.material;
      posed.world_from_part = world_from_base * robot::BaseFromUrdfLink(robot.parameters, state.robot_q, link);
    }
    max_part_id = std::max(max_part_id, robot.part_id_base + kRobotLinkParts - 1);
  }
  const int mark_material = MarkMaterialIndex(*snapshot.materials);
  for (std::size_t m = 0; m < state.marks.size(); ++m) {
    const TorchMark& mark = state.marks[m];
    const int index = resolver.ObjectIndex(mark.object);
    PRESIGHT_ASSIGN_OR_RETURN(const Rigid3 world_from_object, resolver.WorldFromObject(index));
    if (!resolver.Visible(index)) continue;
    PosedPart& posed = snapshot.parts.emplace_back();
    posed.object_index = -1;
    posed.object_id = objects[index].object_id;
    posed.part_id = max_part_id + 1 + static_cast<int>(m);
    posed.name = "marks/" + std::to_string(m);
    posed.mesh = MarkMesh((mark.end_in_object - mark.start_in_object).norm());
    posed.material = std::max(mark_material, 0);
    posed.world_from_part = world_from_object * ObjectFromMark(mark);
    hash.Vector(mark.start_in_object);
    hash.Vector(mark.end_in_object);
    hash.Vector(mark.normal_in_object);
  }
  for (const PosedPart& part : snapshot.parts) {
    hash.Int(part.part_id);
    hash.Pose(part.world_from_part);
  }

  snapshot.lights.reserve(lights.size());
  for (const Light& light : lights) {
    PRESIGHT_ASSIGN_OR_RETURN(const Rigid3 world_from_parent, resolver.WorldFrom(light.parent));
    PosedLight& posed = snapshot.lights.emplace_back();
    posed.light = light;
    if (const auto it = state.lights_on.find(light.name); it != state.lights_on.end()) posed.light.on = it->second;
    posed.world_from_light = world_from_parent * light.parent_from_light;
    hash.Int(posed.light.on ? 1 : 0);
    hash.Pose(posed.world_from_light);
  }
  snapshot.cameras.reserve(cameras.size());
  for (const CameraSpec& camera : cameras) {
    PRESIGHT_ASSIGN_OR_RETURN(const Rigid3 world_from_parent, resolver.WorldFrom(camera.parent));
    snapshot.cameras.push_back({camera, world_from_parent * camera.parent_from_camera});
  }
  snapshot.lasers.reserve(lasers.size());
  for (const LaserSpec& laser : lasers) {
    PRESIGHT_ASSIGN_OR_RETURN(const Rigid3 world_from_parent, resolver.WorldFrom(laser.parent));
    PosedLaser& posed = snapshot.lasers.emplace_back();
    posed.spec = laser;
    if (const auto it = state.lights_on.find(laser.name); it != state.lights_on.end()) posed.spec.on = it->second;
    posed.world_from_laser = world_from_parent * laser.parent_from_laser;
  }
  snapshot.lighting_key = hash.value();
  return snapshot;
}

}  // namespace presight::model
