#include "presight/sim/sim_test_scenes.h"

namespace presight::sim::test {

int SnapshotBuilder::AddMaterial(const Eigen::Vector3f& albedo, const Eigen::Vector3f& emission, float specular,
                                 float shininess) {
  model::Material m;
  m.name = "m" + std::to_string(materials_.size());
  m.albedo = albedo;
  m.emission = emission;
  m.specular = specular;
  m.shininess = shininess;
  materials_.push_back(m);
  return static_cast<int>(materials_.size()) - 1;
}

int SnapshotBuilder::AddPart(std::shared_ptr<const model::TriangleMesh> mesh, int material,
                             const Rigid3& world_from_part, int object_id, int part_id, const std::string& name) {
  model::PosedPart part;
  part.object_index = object_id - 1;
  part.object_id = object_id;
  part.part_id = part_id;
  part.name = name;
  part.mesh = std::move(mesh);
  part.material = material;
  part.world_from_part = world_from_part;
  snapshot_.parts.push_back(part);
  return static_cast<int>(snapshot_.parts.size()) - 1;
}

void SnapshotBuilder::AddAreaLight(const Rigid3& world_from_light, const Eigen::Vector2d& size,
                                   const Eigen::Vector3f& radiance) {
  model::PosedLight light;
  light.light.name = "light" + std::to_string(snapshot_.lights.size());
  light.light.kind = model::Light::Kind::kArea;
  light.light.size = size;
  light.light.radiance = radiance;
  light.world_from_light = world_from_light;
  snapshot_.lights.push_back(light);
}

void SnapshotBuilder::AddCamera(const std::string& name, const CameraModel& model, const Rigid3& world_from_camera,
                                const model::CameraEffects& effects) {
  model::PosedCamera camera;
  camera.spec.name = name;
  camera.spec.model = model;
  camera.spec.effects = effects;
  camera.world_from_camera = world_from_camera;
  snapshot_.cameras.push_back(camera);
}

void SnapshotBuilder::AddLaser(const std::string& name, const Rigid3& world_from_laser, double fan_angle,
                               double line_width, double power) {
  model::PosedLaser laser;
  laser.spec.name = name;
  laser.spec.fan_angle = fan_angle;
  laser.spec.line_width = line_width;
  laser.spec.power = power;
  laser.world_from_laser = world_from_laser;
  snapshot_.lasers.push_back(laser);
}

model::SceneSnapshot SnapshotBuilder::Build(uint64_t lighting_key) const {
  model::SceneSnapshot snapshot = snapshot_;
  snapshot.materials = std::make_shared<const std::vector<model::Material>>(materials_);
  snapshot.textures = std::make_shared<const std::vector<model::Texture>>();
  snapshot.lighting_key = lighting_key;
  return snapshot;
}

std::shared_ptr<const model::TriangleMesh> Share(model::TriangleMesh mesh) {
  return std::make_shared<const model::TriangleMesh>(std::move(mesh));
}

Rigid3 LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(up).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = z;
  return Rigid3(r, eye);
}

CameraModel SimpleCamera(int width, int height, double f, const Distortion& distortion) {
  CameraModel model;
  model.width = width;
  model.height = height;
  model.fx = f;
  model.fy = f;
  model.cx = 0.5 * (width - 1);
  model.cy = 0.5 * (height - 1);
  model.distortion = distortion;
  return model;
}

}  // namespace presight::sim::test
