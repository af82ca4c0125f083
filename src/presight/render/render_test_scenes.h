// Small scenes for the render tests (scene_renderer_test, projective_texture_test, atlas_renderer_test): a 160x120
// camera somewhere in the world, part poses given in its frame, and snapshots of posed parts. Test support only, not
// installed.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "presight/geometry/camera_model.h"
#include "presight/geometry/rigid3.h"
#include "presight/model/scene.h"

namespace presight::render::test_scenes {

inline constexpr int kWidth = 160;
inline constexpr int kHeight = 120;

// A kWidth x kHeight pinhole camera.
inline CameraModel TestCamera(double fx, double fy, double cx, double cy) {
  CameraModel model;
  model.width = kWidth;
  model.height = kHeight;
  model.fx = fx;
  model.fy = fy;
  model.cx = cx;
  model.cy = cy;
  return model;
}

// Slightly anisotropic, its principal point off the centre.
inline CameraModel SmallCamera() {
  return TestCamera(150.0, 152.0, 79.3, 60.8);
}

// A camera somewhere in the world, not aligned with its axes.
inline Rigid3 WorldFromCamera() {
  return Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1.0, 0.1).normalized())),
                Eigen::Vector3d(0.5, -0.3, 0.2));
}

// A part pose given in the camera frame, its +z turned towards the camera (whose z looks forward).
inline Rigid3 FacingCamera(const Eigen::Vector3d& position_in_camera, double tilt = 0.0) {
  const Eigen::Quaterniond rotation(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()) *
                                    Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitY()));
  return WorldFromCamera() * Rigid3(rotation, position_in_camera);
}

// A part pose given in the camera frame, turned by `yaw` about the camera's y axis.
inline Rigid3 InCamera(const Eigen::Vector3d& position_in_camera, double yaw = 0.0) {
  return WorldFromCamera() *
         Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY())), position_in_camera);
}

inline model::PosedPart MakePart(int part_id, std::shared_ptr<const model::TriangleMesh> mesh, int material,
                                 const Rigid3& world_from_part) {
  model::PosedPart part;
  part.part_id = part_id;
  part.object_id = part_id;
  part.name = "part_" + std::to_string(part_id);
  part.mesh = std::move(mesh);
  part.material = material;
  part.world_from_part = world_from_part;
  return part;
}

inline model::SceneSnapshot MakeSnapshot(std::vector<model::PosedPart> parts, std::vector<model::Material> materials,
                                         std::vector<model::Texture> textures = {}) {
  model::SceneSnapshot snapshot;
  snapshot.parts = std::move(parts);
  snapshot.materials = std::make_shared<const std::vector<model::Material>>(std::move(materials));
  snapshot.textures = std::make_shared<const std::vector<model::Texture>>(std::move(textures));
  return snapshot;
}

inline model::Material Flat(const Eigen::Vector3f& albedo, int texture = -1, float uv_scale = 1.0f) {
  model::Material material;
  material.albedo = albedo;
  material.texture = texture;
  material.uv_scale = uv_scale;
  return material;
}

}  // namespace presight::render::test_scenes
