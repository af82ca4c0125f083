#include "presight/model/workcell.h"

#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>
#include <numbers>
#include <set>
#include <utility>

#include "presight/geometry/rotation.h"
#include "presight/image/colour.h"
#include "presight/model/procedural_texture.h"
#include "presight/robot/disassembly.h"
#include "presight/robot/tool.h"

namespace presight::model {
namespace {

constexpr double kPi = std::numbers::pi;

using Eigen::Vector3d;
using Eigen::Vector3f;

Rigid3 At(double x, double y, double z) {
  return Rigid3::Translation(Vector3d(x, y, z));
}

// A frame whose +z is `forward` and whose +y is as close to `up` as possible.
Eigen::Quaterniond LookRotation(const Vector3d& forward, const Vector3d& up) {
  const Vector3d z = forward.normalized();
  Vector3d y = up - up.dot(z) * z;
  if (y.norm() < 1e-9) y = z.unitOrthogonal();
  y.normalize();
  const Vector3d x = y.cross(z);
  Eigen::Matrix3d r;
  r << x, y, z;
  return Eigen::Quaterniond(r);
}

// A plane (normal +z in its frame) facing `normal`, its y axis (texture t) up.
Rigid3 Facing(const Vector3d& centre, const Vector3d& normal, const Vector3d& up = Vector3d::UnitZ()) {
  return Rigid3(LookRotation(normal, up), centre);
}

Vector3f Linear(const Vector3f& srgb) {
  return Vector3f(SrgbToLinear(srgb.x()), SrgbToLinear(srgb.y()), SrgbToLinear(srgb.z()));
}

// Builds a scene: materials, textures, objects and parts with ids in order.
class Builder {
 public:
  explicit Builder(std::string name, std::string description) {
    scene_.name = std::move(name);
    scene_.description = std::move(description);
  }

  int Texture(const std::string& name, const ProceduralTextureOptions& options) {
    Result<Image> image = MakeProceduralTexture(options);
    PRESIGHT_CHECK(image.ok(), image.ok() ? std::string() : image.error().message());
    model::Texture texture;
    texture.name = name;
    texture.image = *image;
    texture.mean_linear = MeanLinearColour(texture.image);
    scene_.textures.push_back(std::move(texture));
    return static_cast<int>(scene_.textures.size()) - 1;
  }

  // A material with a linear albedo.
  int Material(const std::string& name, const Vector3f& albedo, int texture = -1, float uv_scale = 1.0f,
               float specular = 0.0f, float shininess = 1.0f, const Vector3f& emission = Vector3f::Zero()) {
    model::Material m;
    m.name = name;
    m.albedo = albedo;
    m.texture = texture;
    m.uv_scale = uv_scale;
    m.specular = specular;
    m.shininess = shininess;
    m.emission = emission;
    scene_.materials.push_back(std::move(m));
    return static_cast<int>(scene_.materials.size()) - 1;
  }

  // The material for a display colour (sRGB), one per colour.
  int ColourMaterial(const Vector3d& srgb, float specular = 0.2f) {
    const auto key = std::make_tuple(srgb.x(), srgb.y(), srgb.z());
    if (const auto it = colour_materials_.find(key); it != colour_materials_.end()) return it->second;
    const int index = Material("paint_" + std::to_string(colour_materials_.size()), Linear(srgb.cast<float>()), -1,
                               1.0f, specular, 20.0f);
    colour_materials_.emplace(key, index);
    return index;
  }

  SceneObject& Object(const std::string& name, const std::string& parent, const Rigid3& parent_from_object) {
    SceneObject object;
    object.name = name;
    object.object_id = static_cast<int>(scene_.objects.size()) + 1;
    object.parent = parent;
    object.parent_from_object = parent_from_object;
    scene_.objects.push_back(std::move(object));
    return scene_.objects.back();
  }

  void Part(SceneObject& object, const std::string& name, TriangleMesh mesh, int material,
            const Rigid3& object_from_part = Rigid3()) {
    model::Part part;
    part.name = name;
    part.part_id = next_part_id_++;
    part.mesh = std::make_shared<const TriangleMesh>(std::move(mesh));
    part.material = material;
    part.object_from_part = object_from_part;
    object.parts.push_back(std::move(part));
  }

  // The visual shapes of a tool (in its flange frame) as parts.
  void ToolParts(SceneObject& object, const robot::Tool& tool) {
    int k = 0;
    for (const robot::VisualShape& shape : tool.shapes) {
      TriangleMesh mesh = shape.kind == robot::VisualShape::Kind::kBox ? MakeBox(shape.size)
                                                                       : MakeCylinder(shape.size[0], shape.size[1], 32);
      Part(object, "shape" + std::to_string(k++), std::move(mesh), ColourMaterial(shape.rgb, 0.3f),
           shape.frame_from_shape);
    }
  }

  void Light(model::Light light) { scene_.lights.push_back(std::move(light)); }
  void Camera(CameraSpec camera) { scene_.cameras.push_back(std::move(camera)); }
  void Laser(LaserSpec laser) { scene_.lasers.push_back(std::move(laser)); }
  Scene& scene() { return scene_; }
  int next_part_id() const { return next_part_id_; }

  Scene Finish() {
    if (scene_.robot.present) {
      scene_.robot.object_id = static_cast<int>(scene_.objects.size()) + 1;
      scene_.robot.part_id_base = next_part_id_;
      next_part_id_ += robot::kNumJoints + 1;
    }
    const Status valid = scene_.Validate();
    PRESIGHT_CHECK(valid.ok(), valid.ok() ? std::string() : valid.error().message());
    return std::move(scene_);
  }

 private:
  Scene scene_;
  int next_part_id_ = 1;
  std::map<std::tuple<double, double, double>, int> colour_materials_;
};

// A closed room of size x size_y x height with its floor at z = 0, centred on the origin: planes facing
// inwards (floor, ceiling and four walls) as parts of one object each.
void Room(Builder& b, double size_x, double size_y, double height, int floor, int ceiling, int wall_back,
          int wall_front, int wall_left, int wall_right) {
  const double hx = 0.5 * size_x, hy = 0.5 * size_y, hz = 0.5 * height;
  SceneObject& room_floor = b.Object("floor", "", Rigid3());
  b.Part(room_floor, "slab", MakePlane(size_x, size_y, 6, 5), floor);
  SceneObject& room_ceiling = b.Object("ceiling", "", Rigid3());
  b.Part(room_ceiling, "slab", MakePlane(size_x, size_y, 6, 5), ceiling,
         Facing(Vector3d(0, 0, height), -Vector3d::UnitZ(), Vector3d::UnitX()));
  SceneObject& walls = b.Object("walls", "", Rigid3());
  b.Part(walls, "back", MakePlane(size_y, height, 5, 3), wall_back, Facing(Vector3d(-hx, 0, hz), Vector3d::UnitX()));
  b.Part(walls, "front", MakePlane(size_y, height, 5, 3), wall_front, Facing(Vector3d(hx, 0, hz), -Vector3d::UnitX()));
  b.Part(walls, "left", MakePlane(size_x, height, 6, 3), wall_left, Facing(Vector3d(0, hy, hz), -Vector3d::UnitY()));
  b.Part(walls, "right", MakePlane(size_x, height, 6, 3), wall_right, Facing(Vector3d(0, -hy, hz), Vector3d::UnitY()));
}

// Texture coordinates stretched over [0, 1]: a sign or a board shows its image once, upright on a plane
// whose +y is up (t = 0, the image's top row, at the largest v).
TriangleMesh FitUv(TriangleMesh mesh) {
  Eigen::Vector2f lo = mesh.uvs.front(), hi = mesh.uvs.front();
  for (const Eigen::Vector2f& uv : mesh.uvs) {
    lo = lo.cwiseMin(uv);
    hi = hi.cwiseMax(uv);
  }
  for (Eigen::Vector2f& uv : mesh.uvs) {
    uv = Eigen::Vector2f((uv.x() - lo.x()) / (hi.x() - lo.x()), (hi.y() - uv.y()) / (hi.y() - lo.y()));
  }
  return mesh;
}

// The stereo head's camera model: 12 mm lenses on a 1/2-inch sensor with 10 um pixels, 640 x 480.
CameraModel StereoCameraModel(bool left) {
  CameraModel model;
  model.width = 640;
  model.height = 480;
  model.fx = 1200.0;
  model.fy = 1200.0;
  model.cx = left ? 321.3 : 318.6;
  model.cy = left ? 238.2 : 241.1;
  model.distortion.k1 = -0.10;
  model.distortion.k2 = 0.02;
  return model;
}

// Camera axes (x right, y down, z forward) in a frame with x forward, y left, z up.
Eigen::Quaterniond CameraInForwardLeftUp() {
  Eigen::Matrix3d r;
  r << 0, 0, 1,  //
      -1, 0, 0,  //
      0, -1, 0;
  return Eigen::Quaterniond(r);
}

// A pan-tilt unit at `world_from_mount` (x forward, z up): objects <prefix>_pan (revolute about z,
// variable <prefix>.pan) and <prefix>_tilt (about y, positive looks down, variable <prefix>.tilt),
// drawn as a base, a yoke and a head plate. Returns the tilt object's name.
std::string PanTiltUnit(Builder& b, const std::string& prefix, const Rigid3& world_from_mount, double initial_tilt,
                        int body, int dark) {
  SceneObject& mount = b.Object(prefix + "_mount", "", world_from_mount);
  b.Part(mount, "column", MakeCylinder(0.03, world_from_mount.translation().z() - 0.12, 24), dark,
         At(0, 0, -0.5 * (world_from_mount.translation().z() + 0.12)));
  b.Part(mount, "foot", MakeCylinder(0.2, 0.02, 32), dark, At(0, 0, -world_from_mount.translation().z() + 0.01));
  b.Part(mount, "base", MakeCylinder(0.06, 0.05, 32), body, At(0, 0, -0.095));
  SceneObject& pan = b.Object(prefix + "_pan", prefix + "_mount", Rigid3());
  pan.articulation.kind = Articulation::Kind::kRevolute;
  pan.articulation.variable = prefix + ".pan";
  pan.articulation.axis = Vector3d::UnitZ();
  pan.articulation.min = -kPi;
  pan.articulation.max = kPi;
  b.Part(pan, "yoke", MakeBox(Vector3d(0.06, 0.20, 0.02)), body, At(0, 0, -0.06));
  b.Part(pan, "arm_l", MakeBox(Vector3d(0.04, 0.015, 0.08)), body, At(0, 0.0925, -0.02));
  b.Part(pan, "arm_r", MakeBox(Vector3d(0.04, 0.015, 0.08)), body, At(0, -0.0925, -0.02));
  SceneObject& tilt = b.Object(prefix + "_tilt", prefix + "_pan", Rigid3());
  tilt.articulation.kind = Articulation::Kind::kRevolute;
  tilt.articulation.variable = prefix + ".tilt";
  tilt.articulation.axis = Vector3d::UnitY();
  tilt.articulation.initial = initial_tilt;
  tilt.articulation.min = -kPi / 2;
  tilt.articulation.max = kPi / 2;
  b.Part(tilt, "plate", MakeBox(Vector3d(0.12, 0.16, 0.012)), dark, At(-0.04, 0, -0.03));
  return prefix + "_tilt";
}

// The pose of a pan-tilt mount at `position` whose unit, at pan 0, faces `target` horizontally; the
// tilt that makes it look at the target.
std::pair<Rigid3, double> AimMount(const Vector3d& position, const Vector3d& target) {
  const Vector3d d = target - position;
  const double yaw = std::atan2(d.y(), d.x());
  const double tilt = std::atan2(-d.z(), std::hypot(d.x(), d.y()));
  return {Rigid3(RotationFromRollPitchYaw(0, 0, yaw), position), tilt};
}

// The stereo pair on the tilt frame `tilt` (x forward, y left, z up), 0.12 m baseline.
void StereoPair(Builder& b, const std::string& tilt, int dark, int glass) {
  SceneObject& bodies = b.Object("stereo_cameras", tilt, Rigid3());
  for (const bool left : {true, false}) {
    const double y = left ? 0.06 : -0.06;
    CameraSpec camera;
    camera.name = left ? "left" : "right";
    camera.parent = tilt;
    camera.parent_from_camera = Rigid3(CameraInForwardLeftUp(), Vector3d(0.0, y, 0.0));
    camera.model = StereoCameraModel(left);
    camera.effects.noise_sigma = 1.0;
    b.Camera(camera);
    // The body behind the optical centre and the lens rim around it, both behind the image plane.
    b.Part(bodies, std::string(left ? "left" : "right") + "_body", MakeBox(Vector3d(0.09, 0.05, 0.05)), dark,
           At(-0.05, y, 0));
    b.Part(bodies, std::string(left ? "left" : "right") + "_lens", MakeCylinder(0.018, 0.02, 24), glass,
           Rigid3(RotationFromRollPitchYaw(0, kPi / 2, 0), Vector3d(-0.0105, y, 0)));
  }
}

// The laser line projector on the tilt frame `tilt`: its light plane vertical (x up), pointing forward.
void LaserProjector(Builder& b, const std::string& tilt, int dark, int red) {
  SceneObject& body = b.Object("laser_projector", tilt, Rigid3());
  b.Part(body, "housing", MakeCylinder(0.02, 0.10, 24), dark,
         Rigid3(RotationFromRollPitchYaw(0, kPi / 2, 0), Vector3d(-0.0505, 0, 0)));
  b.Part(body, "window", MakeCylinder(0.012, 0.002, 16), red,
         Rigid3(RotationFromRollPitchYaw(0, kPi / 2, 0), Vector3d(-0.0015, 0, 0)));
  LaserSpec laser;
  laser.name = "laser";
  laser.parent = tilt;
  Eigen::Matrix3d r;
  r << 0, 0, 1,  // laser x = up, y = right, z = forward, in (forward, left, up)
      0, -1, 0,  //
      1, 0, 0;
  laser.parent_from_laser = Rigid3(Eigen::Quaterniond(r), Vector3d::Zero());
  laser.fan_angle = DegToRad(30.0);
  laser.line_width = 0.001;
  laser.power = 1.0;
  b.Laser(laser);
}

model::Light AreaLight(const std::string& name, const Vector3d& centre, const Eigen::Vector2d& size, float radiance) {
  model::Light light;
  light.name = name;
  light.kind = model::Light::Kind::kArea;
  light.parent_from_light = Facing(centre, -Vector3d::UnitZ(), Vector3d::UnitX());
  light.size = size;
  light.radiance = Vector3f(radiance, radiance * 0.97f, radiance * 0.92f);
  return light;
}

Scene BuildWorkcell() {
  Builder b("workcell",
            "decommissioning work cell: motor disassembly table, PUMA 560, tool rack, pipes and valve, stereo head and "
            "laser");
  Scene& scene = b.scene();

  // --- Materials.
  ProceduralTextureOptions t;
  t.width = 512;
  t.pattern = ProceduralPattern::kConcrete;
  t.seed = 101;
  const int concrete = b.Texture("concrete", t);
  t.seed = 102;
  t.colour = Vector3f(0.72f, 0.71f, 0.68f);
  const int concrete_light = b.Texture("concrete_light", t);
  t = {};
  t.pattern = ProceduralPattern::kBrick;
  t.seed = 103;
  const int brick = b.Texture("brick", t);
  t.pattern = ProceduralPattern::kTiles;
  t.seed = 104;
  const int tiles = b.Texture("tiles", t);
  t.pattern = ProceduralPattern::kSignage;
  t.seed = 105;
  const int signage = b.Texture("signage", t);
  t.pattern = ProceduralPattern::kMetal;
  t.seed = 106;
  const int metal = b.Texture("metal", t);
  t.pattern = ProceduralPattern::kWood;
  t.seed = 107;
  const int wood = b.Texture("wood", t);

  const Vector3f white = Vector3f::Ones();
  const int m_floor = b.Material("concrete_floor", white, concrete, 1.0f / 1.5f, 0.02f, 8.0f);
  const int m_ceiling = b.Material("concrete_ceiling", white, concrete_light, 1.0f / 2.0f);
  const int m_brick = b.Material("brick", white, brick, 1.0f / 0.9f);
  const int m_tiles = b.Material("tiles", white, tiles, 1.0f / 1.2f, 0.15f, 40.0f);
  const int m_concrete_wall = b.Material("concrete_wall", white, concrete_light, 1.0f / 1.5f);
  const int m_sign = b.Material("signage", white, signage, 1.0f, 0.05f, 10.0f);
  const int m_steel = b.Material("steel", white, metal, 1.0f / 0.5f, 0.35f, 60.0f);
  const int m_wood = b.Material("wood", Vector3f::Constant(0.9f), wood, 1.0f / 0.6f, 0.05f, 10.0f);
  const int m_pipe = b.Material("pipe_paint", Linear(Vector3f(0.80f, 0.62f, 0.12f)), -1, 1.0f, 0.15f, 25.0f);
  const int m_valve = b.Material("valve_paint", Linear(Vector3f(0.70f, 0.12f, 0.10f)), -1, 1.0f, 0.2f, 30.0f);
  const int m_motor = b.Material("motor_paint", Linear(Vector3f(0.20f, 0.34f, 0.55f)), -1, 1.0f, 0.25f, 30.0f);
  const int m_cap = b.Material("cap_metal", Linear(Vector3f(0.66f, 0.67f, 0.70f)), metal, 1.0f / 0.2f, 0.4f, 50.0f);
  const int m_bolt = b.Material("bolt_steel", Linear(Vector3f(0.55f, 0.55f, 0.58f)), -1, 1.0f, 0.5f, 80.0f);
  const int m_dark = b.Material("dark_metal", Linear(Vector3f(0.16f, 0.16f, 0.17f)), -1, 1.0f, 0.2f, 20.0f);
  const int m_grey = b.Material("grey_plastic", Linear(Vector3f(0.45f, 0.46f, 0.47f)), -1, 1.0f, 0.1f, 15.0f);
  const int m_glass = b.Material("lens_glass", Linear(Vector3f(0.03f, 0.03f, 0.04f)), -1, 1.0f, 0.8f, 200.0f);
  const int m_red = b.Material("laser_window", Linear(Vector3f(0.6f, 0.05f, 0.04f)), -1, 1.0f, 0.6f, 100.0f);
  const int m_lamp =
      b.Material("lamp_diffuser", Vector3f::Constant(0.8f), -1, 1.0f, 0.0f, 1.0f, Vector3f(12.0f, 11.6f, 11.0f));
  const int m_robot = b.Material("robot_paint", Linear(Vector3f(0.86f, 0.85f, 0.80f)), -1, 1.0f, 0.2f, 30.0f);
  const int m_panel = b.Material("panel_paint", Linear(Vector3f(0.35f, 0.55f, 0.40f)), -1, 1.0f, 0.3f, 40.0f);
  const int m_container = b.Material("container_paint", Linear(Vector3f(0.75f, 0.45f, 0.10f)), -1, 1.0f, 0.1f, 15.0f);

  // --- Room: 6 m x 5 m x 3 m.
  Room(b, 6.0, 5.0, 3.0, m_floor, m_ceiling, m_brick, m_concrete_wall, m_brick, m_tiles);
  SceneObject& signs = b.Object("signs", "", Rigid3());
  b.Part(signs, "left_wall", FitUv(MakePlane(0.5, 0.5)), m_sign,
         Facing(Vector3d(-1.2, 2.495, 1.6), -Vector3d::UnitY()));
  b.Part(signs, "back_wall", FitUv(MakePlane(0.4, 0.4)), m_sign,
         Facing(Vector3d(-2.995, -1.0, 1.7), Vector3d::UnitX()));

  // --- The robot: frame 0 (the shoulder) 1.10 m above the floor on its pedestal.
  RobotInstance& arm = scene.robot;
  arm.present = true;
  arm.parent_from_base = At(-0.8, 0.0, 1.10);
  arm.pedestal = true;
  arm.pedestal_height = 1.10;
  arm.initial_q = robot::DisassemblyCellLayout().home;
  arm.material = m_robot;
  const Rigid3 world_from_base = arm.parent_from_base;
  const robot::DisassemblyCellLayout layout;
  auto in_world = [&](const Vector3d& p_in_base) { return world_from_base * p_in_base; };

  // --- The table: top 0.75 m above the floor (z = -0.35 in frame 0), 0.6 m x 1.2 m.
  const double table_z = world_from_base.translation().z() - 0.35;
  SceneObject& table = b.Object("table", "", At(in_world(Vector3d(0.55, 0, 0)).x() - 0.0, 0.0, 0.0));
  b.Part(table, "top", MakeBox(Vector3d(0.6, 1.2, 0.04)), m_wood, At(0, 0, table_z - 0.02));
  for (const double sx : {-1.0, 1.0}) {
    for (const double sy : {-1.0, 1.0}) {
      b.Part(table, sx < 0 ? (sy < 0 ? "leg_rr" : "leg_rl") : (sy < 0 ? "leg_fr" : "leg_fl"),
             MakeBox(Vector3d(0.05, 0.05, table_z - 0.04)), m_steel, At(sx * 0.26, sy * 0.56, 0.5 * (table_z - 0.04)));
    }
  }

  // --- The motor: housing from the table top to the cap at z = -0.26 (frame 0), cap 30 mm thick, the
  // bolt heads 5 mm above the cap's top at the layout's positions.
  const Vector3d motor_centre(layout.cap_grasp.x(), layout.cap_grasp.y(), -0.35);
  SceneObject& motor = b.Object("motor", "", Rigid3::Translation(in_world(motor_centre)));
  b.Part(motor, "housing", MakeCylinder(0.07, 0.09, 48), m_motor, At(0, 0, 0.045));
  b.Part(motor, "foot", MakeBox(Vector3d(0.20, 0.16, 0.01)), m_motor, At(0, 0, 0.005));
  b.Part(motor, "terminal_box", MakeBox(Vector3d(0.05, 0.04, 0.04)), m_motor, At(0, -0.085, 0.05));
  for (int k = 0; k < 3; ++k) {
    b.Part(motor, "fin" + std::to_string(k), MakeTorusSection(0.07, 0.004, 2 * kPi, 48, 8), m_motor,
           At(0, 0, 0.02 + 0.025 * k));
  }
  const double cap_top = layout.bolt_head[0].z() - 0.005;  // -0.23
  SceneObject& cap = b.Object("cap", "motor", At(0, 0, cap_top - motor_centre.z()));
  b.Part(cap, "disc", MakeCylinder(0.065, 0.03, 64), m_cap, At(0, 0, -0.015));
  b.Part(cap, "boss", MakeCylinder(0.02, 0.004, 32), m_cap, At(0, 0, 0.002));
  for (int k = 0; k < 2; ++k) {
    const Vector3d head = layout.bolt_head[static_cast<std::size_t>(k)];
    // The bolt's frame is the top centre of its head, z up (the gator grip's TCP when it is on the head).
    SceneObject& bolt = b.Object("bolt_" + std::to_string(k + 1), "cap",
                                 At(head.x() - motor_centre.x(), head.y() - motor_centre.y(), head.z() - cap_top));
    b.Part(bolt, "head", MakeCylinder(0.0085, 0.005, 6), m_bolt, At(0, 0, -0.0025));
    b.Part(bolt, "washer", MakeCylinder(0.011, 0.0015, 24), m_bolt, At(0, 0, -0.00575));
    b.Part(bolt, "shank", MakeCylinder(0.004, 0.045, 16), m_bolt, At(0, 0, -0.005 - 0.0225));
  }

  // --- The tool rack: a slot per tool; each tool hangs with its TCP at the slot's taught position,
  // pointing down. A tool object's frame is its flange frame (identity on the robot's flange).
  const Vector3d rack_origin(layout.rack[1].x(), layout.rack[1].y(), -0.35);
  SceneObject& rack = b.Object("tool_rack", "", Rigid3::Translation(in_world(rack_origin)));
  b.Part(rack, "plate", MakeBox(Vector3d(0.46, 0.14, 0.012)), m_dark, At(0, -0.03, 0.006));
  b.Part(rack, "post_l", MakeBox(Vector3d(0.03, 0.03, 0.30)), m_dark, At(-0.215, -0.085, 0.162));
  b.Part(rack, "post_r", MakeBox(Vector3d(0.03, 0.03, 0.30)), m_dark, At(0.215, -0.085, 0.162));
  b.Part(rack, "shelf", MakeBox(Vector3d(0.46, 0.06, 0.012)), m_steel, At(0, -0.07, 0.222));
  const std::vector<robot::Tool> tools = {robot::GripperTool(), robot::GatorGripTool(), robot::TorchTool()};
  for (std::size_t k = 0; k < tools.size(); ++k) {
    const Rigid3 base_from_tool(RotationFromRollPitchYaw(kPi, 0.0, kPi), layout.rack[k]);
    const Rigid3 world_from_flange = world_from_base * base_from_tool * tools[k].flange_from_tool.Inverse();
    SceneObject& tool = b.Object(tools[k].name, "", world_from_flange);
    b.ToolParts(tool, tools[k]);
    const double slot_x = layout.rack[k].x() - rack_origin.x();
    b.Part(rack, "hook" + std::to_string(k), MakeBox(Vector3d(0.02, 0.02, 0.02)), m_dark, At(slot_x, -0.035, 0.205));
    b.Part(rack, "label" + std::to_string(k), MakeBox(Vector3d(0.05, 0.002, 0.02)),
           b.ColourMaterial(tools[k].shapes.back().rgb), At(slot_x, -0.101, 0.215));
  }

  // --- The bolt container under the drop point, and the place for the cap (marked on the table).
  SceneObject& container = b.Object(
      "container", "", Rigid3::Translation(in_world(Vector3d(layout.container.x(), layout.container.y(), -0.35))));
  b.Part(container, "bottom", MakeBox(Vector3d(0.12, 0.12, 0.006)), m_container, At(0, 0, 0.003));
  b.Part(container, "wall_px", MakeBox(Vector3d(0.004, 0.12, 0.07)), m_container, At(0.058, 0, 0.035));
  b.Part(container, "wall_nx", MakeBox(Vector3d(0.004, 0.12, 0.07)), m_container, At(-0.058, 0, 0.035));
  b.Part(container, "wall_py", MakeBox(Vector3d(0.112, 0.004, 0.07)), m_container, At(0, 0.058, 0.035));
  b.Part(container, "wall_ny", MakeBox(Vector3d(0.112, 0.004, 0.07)), m_container, At(0, -0.058, 0.035));
  SceneObject& place = b.Object(
      "cap_place", "", Rigid3::Translation(in_world(Vector3d(layout.table_place.x(), layout.table_place.y(), -0.35))));
  b.Part(place, "marking", MakeTorusSection(0.075, 0.002, 2 * kPi, 48, 6), m_pipe, At(0, 0, 0.0));

  // --- Pipes along the left wall (y = 2.5): a horizontal run, a 90 degree elbow, a vertical run with
  // a valve whose handwheel turns (variable valve_1.angle).
  SceneObject& pipes = b.Object("pipes", "", Rigid3());
  const double pipe_r = 0.05, bend_r = 0.2, pipe_y = 2.38, run_z = 2.3, elbow_x = 0.6;
  b.Part(pipes, "run", MakeCylinder(pipe_r, 2.6, 48, false), m_pipe,
         Rigid3(RotationFromRollPitchYaw(0, kPi / 2, 0), Vector3d(elbow_x - 1.3, pipe_y, run_z)));
  Eigen::Matrix3d elbow_axes;
  elbow_axes << 0, 1, 0,  //
      0, 0, 1,            //
      1, 0, 0;
  b.Part(pipes, "elbow", MakeTorusSection(bend_r, pipe_r, kPi / 2, 24, 32), m_pipe,
         Rigid3(elbow_axes, Vector3d(elbow_x, pipe_y, run_z - bend_r)));
  const double drop_x = elbow_x + bend_r;
  const double drop_top = run_z - bend_r, drop_bottom = 0.05;
  b.Part(pipes, "drop", MakeCylinder(pipe_r, drop_top - drop_bottom, 48, false), m_pipe,
         At(drop_x, pipe_y, 0.5 * (drop_top + drop_bottom)));
  b.Part(pipes, "floor_flange", MakeCylinder(0.09, 0.05, 32), m_steel, At(drop_x, pipe_y, 0.025));
  for (const double x : {-0.5, -1.6}) {
    b.Part(pipes, "bracket" + std::to_string(static_cast<int>(-x * 10)), MakeBox(Vector3d(0.04, 0.12, 0.02)), m_steel,
           At(x, 2.44, run_z - pipe_r - 0.01));
  }
  const double valve_z = 1.2;
  b.Part(pipes, "valve_body", MakeCylinder(0.075, 0.16, 48), m_valve, At(drop_x, pipe_y, valve_z));
  b.Part(pipes, "valve_bonnet", MakeCylinder(0.025, 0.14, 24), m_valve,
         Rigid3(RotationFromRollPitchYaw(kPi / 2, 0, 0), Vector3d(drop_x, pipe_y - 0.07 - 0.05, valve_z)));
  // The handwheel: its frame at the wheel's centre, z out of the wall (-y); it turns about z.
  SceneObject& wheel =
      b.Object("valve_1", "",
               Rigid3(LookRotation(-Vector3d::UnitY(), Vector3d::UnitZ()), Vector3d(drop_x, pipe_y - 0.2, valve_z)));
  wheel.articulation.kind = Articulation::Kind::kRevolute;
  wheel.articulation.variable = "valve_1.angle";
  wheel.articulation.axis = Vector3d::UnitZ();
  wheel.articulation.min = -4.0 * kPi;
  wheel.articulation.max = 4.0 * kPi;
  b.Part(wheel, "rim", MakeTorusSection(0.11, 0.012, 2 * kPi, 48, 16), m_valve);
  b.Part(wheel, "spoke_a", MakeBox(Vector3d(0.22, 0.014, 0.012)), m_valve);
  b.Part(wheel, "spoke_b", MakeBox(Vector3d(0.014, 0.22, 0.012)), m_valve);
  b.Part(wheel, "hub", MakeCylinder(0.022, 0.03, 24), m_steel);

  // --- Unknown objects the sensors must find: a sphere on a stand and a curved (quadric) panel.
  SceneObject& sphere = b.Object("sphere", "", At(0.9, 1.5, 0.0));
  sphere.known = false;
  b.Part(sphere, "ball", MakeSphere(0.2, 64), m_steel, At(0, 0, 0.62));
  b.Part(sphere, "stand", MakeCylinder(0.03, 0.42, 24), m_dark, At(0, 0, 0.21));
  b.Part(sphere, "foot", MakeCylinder(0.15, 0.02, 32), m_dark, At(0, 0, 0.01));
  SceneObject& panel = b.Object("panel", "", Facing(Vector3d(-2.88, 1.1, 1.3), Vector3d::UnitX()));
  panel.known = false;
  Eigen::Matrix4d bowl = Eigen::Matrix4d::Zero();  // 0.8 x^2 + 0.5 y^2 - z = 0: a shallow bowl towards +z
  bowl(0, 0) = 0.8;
  bowl(1, 1) = 0.5;
  bowl(2, 3) = bowl(3, 2) = -0.5;
  Result<TriangleMesh> patch = MakeQuadricPatch(bowl, 0.8, 0.6, 32);
  PRESIGHT_CHECK(patch.ok(), "the panel's quadric has a patch");
  b.Part(panel, "surface", std::move(*patch), m_panel);
  b.Part(panel, "mount", MakeBox(Vector3d(0.1, 0.1, 0.11)), m_dark, At(0, 0, -0.055));

  // --- Lights: three ceiling lamps (area lights below emitting diffusers) and a spot lamp on the
  // right wall aimed at the table.
  SceneObject& lamps = b.Object("ceiling_lamps", "", Rigid3());
  const std::vector<std::pair<std::string, Vector3d>> lamp_positions = {{"lamp_table_r", Vector3d(-0.3, -0.7, 2.94)},
                                                                        {"lamp_table_l", Vector3d(-0.3, 0.7, 2.94)},
                                                                        {"lamp_head", Vector3d(1.4, 0.0, 2.94)}};
  for (const auto& [name, centre] : lamp_positions) {
    b.Part(lamps, name + "_housing", MakeBox(Vector3d(1.24, 0.34, 0.05)), m_steel, At(centre.x(), centre.y(), 2.975));
    b.Part(lamps, name + "_diffuser", MakePlane(1.2, 0.3), m_lamp,
           Facing(centre + Vector3d(0, 0, 0.0045), -Vector3d::UnitZ(), Vector3d::UnitX()));
    b.Light(AreaLight(name, centre, Eigen::Vector2d(1.2, 0.3), 12.0f));
  }
  const Vector3d spot_position(-0.6, -2.42, 2.3);
  const Vector3d table_centre = in_world(Vector3d(0.55, 0, -0.35));
  SceneObject& spot_lamp =
      b.Object("spot_lamp", "", Rigid3(LookRotation(table_centre - spot_position, Vector3d::UnitZ()), spot_position));
  b.Part(spot_lamp, "can", MakeCylinder(0.07, 0.16, 32), m_dark, At(0, 0, -0.09));
  b.Part(spot_lamp, "bracket", MakeBox(Vector3d(0.03, 0.03, 0.12)), m_dark, At(0, 0.0, -0.2));
  model::Light spot;
  spot.name = "spot";
  spot.kind = model::Light::Kind::kSpot;
  spot.parent = "spot_lamp";
  spot.intensity = Vector3f(8.0f, 7.6f, 6.8f);
  spot.spot_inner = DegToRad(15.0);
  spot.spot_outer = DegToRad(25.0);
  b.Light(spot);

  // --- The sensor head: the stereo pair on a pan-tilt unit about 2 m from the table, 1.6 m high,
  // looking at the motor; the laser projector on its own unit 0.4 m beside it.
  const Vector3d motor_in_world = in_world(motor_centre + Vector3d(0, 0, 0.1));
  const auto [world_from_head, head_tilt] = AimMount(Vector3d(1.5, -0.9, 1.6), motor_in_world);
  const std::string head = PanTiltUnit(b, "head", world_from_head, head_tilt, m_grey, m_dark);
  StereoPair(b, head, m_dark, m_glass);
  const Vector3d laser_position = world_from_head * Vector3d(0, -0.4, 0);
  const auto [world_from_laser_mount, laser_tilt] = AimMount(laser_position, motor_in_world);
  const std::string laser_tilt_frame = PanTiltUnit(b, "laser", world_from_laser_mount, laser_tilt, m_grey, m_dark);
  LaserProjector(b, laser_tilt_frame, m_dark, m_red);
  return b.Finish();
}

Scene BuildTestBox() {
  Builder b("test_box", "a closed 3 m room with one area light, a box and a sphere, and one camera");
  ProceduralTextureOptions t;
  t.pattern = ProceduralPattern::kChecker;
  t.width = 256;
  t.squares_x = 8;
  t.squares_y = 8;
  const int checker = b.Texture("checker", t);
  const int m_wall = b.Material("wall", Vector3f(0.6f, 0.6f, 0.6f));
  const int m_floor = b.Material("floor", Vector3f::Constant(0.9f), checker, 0.5f);
  const int m_red = b.Material("red", Vector3f(0.6f, 0.1f, 0.08f));
  const int m_green = b.Material("green", Vector3f(0.1f, 0.5f, 0.12f));
  const int m_box = b.Material("box", Vector3f(0.7f, 0.7f, 0.6f), -1, 1.0f, 0.1f, 20.0f);
  const int m_sphere = b.Material("sphere", Vector3f(0.5f, 0.55f, 0.7f), -1, 1.0f, 0.5f, 60.0f);
  const int m_lamp = b.Material("lamp", Vector3f::Constant(0.8f), -1, 1.0f, 0.0f, 1.0f, Vector3f::Constant(10.0f));
  Room(b, 3.0, 3.0, 2.5, m_floor, m_wall, m_wall, m_wall, m_red, m_green);
  SceneObject& box =
      b.Object("box", "", Rigid3(RotationFromRollPitchYaw(0, 0, DegToRad(25)), Vector3d(-0.3, -0.3, 0.25)));
  b.Part(box, "body", MakeBox(Vector3d(0.5, 0.5, 0.5)), m_box);
  SceneObject& sphere = b.Object("sphere", "", At(0.4, 0.4, 0.3));
  b.Part(sphere, "ball", MakeSphere(0.3, 64), m_sphere);
  SceneObject& lamp = b.Object("lamp", "", Rigid3());
  b.Part(lamp, "diffuser", MakePlane(0.6, 0.6), m_lamp,
         Facing(Vector3d(0, 0, 2.4955), -Vector3d::UnitZ(), Vector3d::UnitX()));
  b.Light(AreaLight("ceiling", Vector3d(0, 0, 2.495), Eigen::Vector2d(0.6, 0.6), 10.0f));
  CameraSpec camera;
  camera.name = "camera";
  const Vector3d eye(1.3, -1.1, 1.4);
  camera.parent_from_camera =
      Rigid3(LookRotation(Vector3d(0, 0, 0.3) - eye, -Vector3d::UnitZ()), eye);  // y down: up hint -z
  camera.model.width = 320;
  camera.model.height = 240;
  camera.model.fx = camera.model.fy = 260.0;
  camera.model.cx = 159.5;
  camera.model.cy = 119.5;
  b.Camera(camera);
  return b.Finish();
}

Scene BuildChessboard() {
  Builder b("chessboard",
            "a 9 x 6 inner-corner chessboard with 25 mm squares 1 m in front of the stereo pair, lit evenly");
  ProceduralTextureOptions t;
  t.pattern = ProceduralPattern::kChecker;
  t.squares_x = 10;
  t.squares_y = 7;
  t.border = 1.0;
  t.width = 12 * 80;
  t.height = 9 * 80;
  const int checker = b.Texture("chessboard", t);
  const int m_board = b.Material("board", Vector3f::Constant(1.0f), checker);
  const int m_backing = b.Material("backing", Vector3f::Constant(0.3f));
  const int m_backdrop = b.Material("backdrop", Vector3f::Constant(0.45f));
  const int m_dark = b.Material("dark_metal", Vector3f::Constant(0.03f), -1, 1.0f, 0.2f, 20.0f);
  const int m_glass = b.Material("lens_glass", Vector3f::Constant(0.002f), -1, 1.0f, 0.8f, 200.0f);
  const double square = 0.025;
  // The board frame, as OpenCV's calibration pattern frame: origin at inner corner (0, 0), x along the
  // 9 corners (to the cameras' right), y along the 6 (down), z into the board; the printed face is its
  // -z side. Corner (i, j) is at (i s, j s, 0). The cameras look along world +x from (0, 0, 1.2); the
  // board's centre is 1 m ahead of them.
  const Vector3d centre_in_world(1.0, 0.0, 1.2);
  Eigen::Matrix3d axes;
  axes.col(0) = Vector3d(0, -1, 0);
  axes.col(1) = Vector3d(0, 0, -1);
  axes.col(2) = Vector3d(1, 0, 0);
  const Vector3d centre_in_board(4 * square, 2.5 * square, 0.0);
  const Rigid3 world_from_board(axes, centre_in_world - axes * centre_in_board);
  SceneObject& board = b.Object("chessboard", "", world_from_board);
  board.properties["chessboard.square_size"] = square;
  board.properties["chessboard.corners_x"] = 9;
  board.properties["chessboard.corners_y"] = 6;
  // The printed face: 12 x 9 squares (one square of white margin), the image shown once and upright (the
  // plane turned about x so that its normal is the board's -z and its +y is the board's -y, up).
  const Rigid3 board_from_face(Eigen::Quaterniond(Eigen::AngleAxisd(kPi, Vector3d::UnitX())), centre_in_board);
  b.Part(board, "face", FitUv(MakePlane(12 * square, 9 * square)), m_board, board_from_face);
  b.Part(board, "backing", MakeBox(Vector3d(12 * square, 9 * square, 0.01)), m_backing,
         Rigid3::Translation(centre_in_board + Vector3d(0, 0, 0.0051)));
  SceneObject& backdrop = b.Object("backdrop", "", Rigid3());
  b.Part(backdrop, "wall", MakePlane(4.0, 3.0), m_backdrop, Facing(Vector3d(2.5, 0, 1.2), -Vector3d::UnitX()));
  // Even light from a large panel behind the cameras and one above.
  model::Light front;
  front.name = "front_panel";
  front.parent_from_light = Facing(Vector3d(-0.6, 0, 1.2), Vector3d::UnitX());
  front.size = Eigen::Vector2d(3.0, 3.0);
  front.radiance = Vector3f::Constant(2.0f);
  b.Light(front);
  model::Light top = AreaLight("top_panel", Vector3d(1.0, 0, 2.6), Eigen::Vector2d(2.0, 2.0), 2.0f);
  b.Light(top);
  // The stereo pair at the origin looking along +x (no pan-tilt unit: a fixed mount).
  SceneObject& mount = b.Object("stereo_mount", "", At(0, 0, 1.2));
  (void)mount;
  StereoPair(b, "stereo_mount", m_dark, m_glass);
  return b.Finish();
}

struct Builtin {
  BuiltinSceneInfo info;
  Scene (*build)();
};

const std::vector<Builtin>& Builtins() {
  static const std::vector<Builtin> builtins = {
      {{"workcell", "the decommissioning work cell of the motor disassembly (robot, tools, stereo head, laser)"},
       BuildWorkcell},
      {{"test_box", "a closed room with one area light, a box and a sphere (renderer tests)"}, BuildTestBox},
      {{"chessboard", "a 9x6 inner-corner chessboard, 25 mm squares, in front of the stereo pair (calibration)"},
       BuildChessboard},
  };
  return builtins;
}

}  // namespace

std::vector<BuiltinSceneInfo> BuiltinScenes() {
  std::vector<BuiltinSceneInfo> infos;
  for (const Builtin& b : Builtins()) infos.push_back(b.info);
  return infos;
}

Result<Scene> LoadBuiltinScene(std::string_view name) {
  // Built once per process; copies share meshes and texture pixels.
  static std::mutex mutex;
  static std::map<std::string, Scene, std::less<>> cache;
  for (const Builtin& b : Builtins()) {
    if (b.info.name != name) continue;
    std::lock_guard lock(mutex);
    auto it = cache.find(name);
    if (it == cache.end()) it = cache.emplace(std::string(name), b.build()).first;
    return it->second;
  }
  std::string names;
  for (const Builtin& b : Builtins()) names += (names.empty() ? "" : ", ") + b.info.name;
  return Error(ErrorCode::kNotFound, "no built-in scene '" + std::string(name) + "' (built-in scenes: " + names + ")");
}

Result<Scene> LoadSceneArgument(std::string_view name_or_path) {
  for (const Builtin& b : Builtins()) {
    if (b.info.name == name_or_path) return LoadBuiltinScene(name_or_path);
  }
  const std::filesystem::path path(name_or_path);
  std::error_code ec;
  if (std::filesystem::exists(path, ec) || path.extension() == ".yaml" || path.extension() == ".yml" ||
      name_or_path.find('/') != std::string_view::npos) {
    return Scene::LoadFile(path);
  }
  std::string names;
  for (const Builtin& b : Builtins()) names += (names.empty() ? "" : ", ") + b.info.name;
  return Error(ErrorCode::kNotFound,
               "no built-in scene or scene file '" + std::string(name_or_path) + "' (built-in scenes: " + names + ")");
}

}  // namespace presight::model
