#include "presight/photometry/irradiance_model.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace presight::photometry {

IrradianceModel IrradianceModel::FromSnapshot(const model::SceneSnapshot& snapshot) {
  IrradianceModel m;
  for (const model::PosedLight& posed : snapshot.lights) {
    const model::Light& light = posed.light;
    if (!light.on) continue;
    ModelLamp lamp;
    lamp.position = posed.world_from_light.translation().cast<float>();
    lamp.axis = (posed.world_from_light.rotation() * Eigen::Vector3d::UnitZ()).normalized().cast<float>();
    switch (light.kind) {
      case model::Light::Kind::kArea:
        lamp.kind = ModelLamp::Kind::kArea;
        lamp.power = light.radiance * static_cast<float>(light.size.x() * light.size.y());
        break;
      case model::Light::Kind::kSpot:
        lamp.kind = ModelLamp::Kind::kSpot;
        lamp.power = light.intensity;
        lamp.spot_inner = static_cast<float>(light.spot_inner);
        lamp.spot_outer = static_cast<float>(light.spot_outer);
        break;
      case model::Light::Kind::kPoint:
        lamp.kind = ModelLamp::Kind::kPoint;
        lamp.power = light.intensity;
        break;
    }
    if (lamp.power.maxCoeff() > 0.0f) m.lamps_.push_back(lamp);
  }
  if (static_cast<int>(m.lamps_.size()) > kMaxLamps) {
    std::stable_sort(m.lamps_.begin(), m.lamps_.end(),
                     [](const ModelLamp& a, const ModelLamp& b) { return a.power.sum() > b.power.sum(); });
    m.lamps_.resize(kMaxLamps);
  }

  // The ambient term: rho / (1 - rho) times the mean direct irradiance, both area-weighted over every
  // triangle's front side (at its centroid).
  const std::vector<model::Material>* materials = snapshot.materials.get();
  const std::vector<model::Texture>* textures = snapshot.textures.get();
  Eigen::Vector3d direct_sum = Eigen::Vector3d::Zero(), albedo_sum = Eigen::Vector3d::Zero();
  double area_sum = 0.0;
  for (const model::PosedPart& part : snapshot.parts) {
    if (part.mesh == nullptr) continue;
    Eigen::Vector3f albedo = Eigen::Vector3f::Constant(0.5f);
    if (materials != nullptr && part.material >= 0 && part.material < static_cast<int>(materials->size())) {
      const model::Material& material = (*materials)[part.material];
      albedo = material.albedo;
      if (textures != nullptr && material.texture >= 0 && material.texture < static_cast<int>(textures->size())) {
        albedo = albedo.cwiseProduct((*textures)[material.texture].mean_linear);
      }
    }
    const model::TriangleMesh& mesh = *part.mesh;
    for (const Eigen::Vector3i& t : mesh.triangles) {
      const Eigen::Vector3d a = part.world_from_part * mesh.positions[t[0]].cast<double>();
      const Eigen::Vector3d b = part.world_from_part * mesh.positions[t[1]].cast<double>();
      const Eigen::Vector3d c = part.world_from_part * mesh.positions[t[2]].cast<double>();
      const Eigen::Vector3d cross = (b - a).cross(c - a);
      const double area = 0.5 * cross.norm();
      if (!(area > 0.0)) continue;
      // The front side: the side the vertex normals point to.
      Eigen::Vector3d normal = cross / (2.0 * area);
      if (!mesh.normals.empty()) {
        const Eigen::Vector3d vertex_normals =
            part.world_from_part.rotation() *
            (mesh.normals[t[0]] + mesh.normals[t[1]] + mesh.normals[t[2]]).cast<double>();
        if (vertex_normals.dot(normal) < 0.0) normal = -normal;
      }
      direct_sum += area * m.Direct((a + b + c) / 3.0, normal).cast<double>();
      albedo_sum += area * albedo.cast<double>();
      area_sum += area;
    }
  }
  if (area_sum > 0.0) {
    const Eigen::Vector3d rho = (albedo_sum / area_sum).cwiseMin(0.95);
    const Eigen::Vector3d mean_direct = direct_sum / area_sum;
    m.ambient_ = rho.cwiseQuotient(Eigen::Vector3d::Ones() - rho).cwiseProduct(mean_direct).cast<float>();
  }
  return m;
}

Eigen::Vector3f IrradianceModel::Direct(const Eigen::Vector3d& point, const Eigen::Vector3d& normal) const {
  Eigen::Vector3f h = Eigen::Vector3f::Zero();
  const Eigen::Vector3f x = point.cast<float>(), n = normal.cast<float>();
  for (const ModelLamp& lamp : lamps_) {
    const Eigen::Vector3f d = lamp.position - x;
    const float r2 = std::max(d.squaredNorm(), 1e-4f);
    const Eigen::Vector3f to_lamp = d / std::sqrt(r2);
    const float cos_surface = std::max(n.dot(to_lamp), 0.0f);
    const float cos_lamp = -lamp.axis.dot(to_lamp);
    float f = 1.0f;
    if (lamp.kind == ModelLamp::Kind::kArea) {
      f = std::max(cos_lamp, 0.0f);
    } else if (lamp.kind == ModelLamp::Kind::kSpot) {
      const float angle = std::acos(std::clamp(cos_lamp, -1.0f, 1.0f));
      if (angle >= lamp.spot_outer) {
        f = 0.0f;
      } else if (angle > lamp.spot_inner && lamp.spot_outer > lamp.spot_inner) {
        const float t = (lamp.spot_outer - angle) / (lamp.spot_outer - lamp.spot_inner);
        f = t * t * (3.0f - 2.0f * t);
      }
    }
    h += lamp.power * (f * cos_surface / r2);
  }
  return h;
}

Eigen::Vector3f IrradianceModel::Irradiance(const Eigen::Vector3d& point, const Eigen::Vector3d& normal) const {
  return ambient_ + Direct(point, normal);
}

}  // namespace presight::photometry
