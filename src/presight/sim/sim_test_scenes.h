// Hand-built snapshots for the sim tests: materials, parts, lights and cameras put together directly,
// so the tests depend only on the SceneSnapshot structure.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "presight/geometry/camera_model.h"
#include "presight/geometry/rigid3.h"
#include "presight/model/mesh.h"
#include "presight/model/scene.h"

namespace presight::sim::test {

class SnapshotBuilder {
 public:
  // A material; returns its index.
  int AddMaterial(const Eigen::Vector3f& albedo, const Eigen::Vector3f& emission = Eigen::Vector3f::Zero(),
                  float specular = 0.0f, float shininess = 1.0f);
  // A part of `mesh` at world_from_part; returns its index in the snapshot.
  int AddPart(std::shared_ptr<const model::TriangleMesh> mesh, int material, const Rigid3& world_from_part,
              int object_id, int part_id, const std::string& name = "part");
  void AddAreaLight(const Rigid3& world_from_light, const Eigen::Vector2d& size, const Eigen::Vector3f& radiance);
  void AddCamera(const std::string& name, const CameraModel& model, const Rigid3& world_from_camera,
                 const model::CameraEffects& effects = {});
  void AddLaser(const std::string& name, const Rigid3& world_from_laser, double fan_angle, double line_width,
                double power);

  model::SceneSnapshot Build(uint64_t lighting_key = 1) const;

 private:
  model::SceneSnapshot snapshot_;
  std::vector<model::Material> materials_;
};

std::shared_ptr<const model::TriangleMesh> Share(model::TriangleMesh mesh);

// world_from_camera for an OpenCV camera at `eye` looking at `target` (x right, y down, z forward);
// `up` is the world direction that should appear up in the image.
Rigid3 LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
              const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ());

// A pinhole camera width x height with focal length f [px], principal point at the centre.
CameraModel SimpleCamera(int width, int height, double f, const Distortion& distortion = {});

}  // namespace presight::sim::test
