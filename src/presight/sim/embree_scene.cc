#include "presight/sim/embree_scene.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <vector>

#include "presight/util/status.h"

namespace presight::sim {
namespace {

struct MeshGeometry {
  std::shared_ptr<const model::TriangleMesh> mesh;  // keeps the mesh alive while Embree uses it
  RTCScene scene = nullptr;
};

struct PartEntry {
  const model::TriangleMesh* mesh = nullptr;
  Rigid3 world_from_part;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> world_positions;  // the mesh's vertices in the world frame, for the pose
  std::vector<Eigen::Vector3d> world_normals;    // each triangle's unit normal from its winding, world frame
};

// Places the part's vertices in the world (once per pose, so hit refinement only reads them).
void PlaceVertices(PartEntry& part) {
  const std::vector<Eigen::Vector3f>& positions = part.mesh->positions;
  part.world_positions.resize(positions.size());
  for (std::size_t i = 0; i < positions.size(); ++i) {
    part.world_positions[i] = part.rotation * positions[i].cast<double>() + part.translation;
  }
  const std::vector<Eigen::Vector3i>& triangles = part.mesh->triangles;
  part.world_normals.resize(triangles.size());
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const Eigen::Vector3d& v0 = part.world_positions[triangles[t][0]];
    const Eigen::Vector3d ng =
        (part.world_positions[triangles[t][1]] - v0).cross(part.world_positions[triangles[t][2]] - v0);
    const double ng_norm = ng.norm();
    part.world_normals[t] = ng_norm > 0.0 ? Eigen::Vector3d(ng / ng_norm) : Eigen::Vector3d::UnitZ();
  }
}

void SetTransform(RTCGeometry instance, const Rigid3& world_from_part) {
  const Eigen::Matrix3d r = world_from_part.RotationMatrix();
  const Eigen::Vector3d& t = world_from_part.translation();
  float xfm[12];
  for (int c = 0; c < 3; ++c) {
    for (int row = 0; row < 3; ++row) xfm[c * 3 + row] = static_cast<float>(r(row, c));
  }
  for (int row = 0; row < 3; ++row) xfm[9 + row] = static_cast<float>(t(row));
  rtcSetGeometryTransform(instance, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
  rtcCommitGeometry(instance);
}

bool SamePose(const Rigid3& a, const Rigid3& b) {
  return a.translation() == b.translation() && a.rotation().coeffs() == b.rotation().coeffs();
}

}  // namespace

struct EmbreeScene::Impl {
  RTCDevice device = nullptr;
  RTCScene top = nullptr;
  std::unordered_map<const model::TriangleMesh*, MeshGeometry> meshes;
  std::vector<PartEntry> parts;
  std::vector<RTCGeometry> instances;
  int64_t mesh_builds = 0;

  ~Impl() {
    ReleaseTop();
    for (auto& [key, geometry] : meshes) rtcReleaseScene(geometry.scene);
    if (device != nullptr) rtcReleaseDevice(device);
  }

  void ReleaseTop() {
    for (RTCGeometry g : instances) rtcReleaseGeometry(g);
    instances.clear();
    if (top != nullptr) rtcReleaseScene(top);
    top = nullptr;
  }

  RTCScene MeshScene(const std::shared_ptr<const model::TriangleMesh>& mesh) {
    auto it = meshes.find(mesh.get());
    if (it != meshes.end()) return it->second.scene;
    RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    const int nv = mesh->vertex_count();
    const int nt = mesh->triangle_count();
    auto* vertices = static_cast<float*>(
        rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), nv));
    for (int i = 0; i < nv; ++i) {
      for (int k = 0; k < 3; ++k) vertices[3 * i + k] = mesh->positions[i][k];
    }
    auto* indices = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), nt));
    for (int i = 0; i < nt; ++i) {
      for (int k = 0; k < 3; ++k) indices[3 * i + k] = static_cast<unsigned>(mesh->triangles[i][k]);
    }
    rtcCommitGeometry(geometry);
    RTCScene scene = rtcNewScene(device);
    rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
    rtcAttachGeometry(scene, geometry);
    rtcReleaseGeometry(geometry);
    rtcCommitScene(scene);
    ++mesh_builds;
    meshes.emplace(mesh.get(), MeshGeometry{mesh, scene});
    return scene;
  }
};

EmbreeScene::EmbreeScene() : impl_(std::make_unique<Impl>()) {
  impl_->device = rtcNewDevice(nullptr);
  PRESIGHT_CHECK(impl_->device != nullptr, "Embree could not create a device");
  impl_->top = rtcNewScene(impl_->device);
  rtcCommitScene(impl_->top);
}

EmbreeScene::~EmbreeScene() = default;

void EmbreeScene::Update(const model::SceneSnapshot& snapshot) {
  Impl& m = *impl_;
  bool same_meshes = snapshot.parts.size() == m.parts.size();
  for (std::size_t i = 0; same_meshes && i < snapshot.parts.size(); ++i) {
    same_meshes = snapshot.parts[i].mesh.get() == m.parts[i].mesh;
  }
  if (same_meshes) {
    bool changed = false;
    for (std::size_t i = 0; i < snapshot.parts.size(); ++i) {
      const Rigid3& pose = snapshot.parts[i].world_from_part;
      if (SamePose(pose, m.parts[i].world_from_part)) continue;
      m.parts[i].world_from_part = pose;
      m.parts[i].rotation = pose.RotationMatrix();
      m.parts[i].translation = pose.translation();
      PlaceVertices(m.parts[i]);
      SetTransform(m.instances[i], pose);
      changed = true;
    }
    if (changed) rtcCommitScene(m.top);
    return;
  }
  // The set of meshes changed: rebuild the top level, reusing mesh geometry that is still in use.
  m.ReleaseTop();
  m.top = rtcNewScene(m.device);
  rtcSetSceneFlags(m.top, RTC_SCENE_FLAG_DYNAMIC);
  rtcSetSceneBuildQuality(m.top, RTC_BUILD_QUALITY_LOW);
  m.parts.assign(snapshot.parts.size(), PartEntry{});
  std::unordered_map<const model::TriangleMesh*, bool> used;
  for (std::size_t i = 0; i < snapshot.parts.size(); ++i) {
    const model::PosedPart& part = snapshot.parts[i];
    PRESIGHT_CHECK(part.mesh != nullptr, "posed part '" + part.name + "' has no mesh");
    used[part.mesh.get()] = true;
    RTCScene mesh_scene = m.MeshScene(part.mesh);
    RTCGeometry instance = rtcNewGeometry(m.device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(instance, mesh_scene);
    SetTransform(instance, part.world_from_part);
    rtcAttachGeometryByID(m.top, instance, static_cast<unsigned>(i));
    m.instances.push_back(instance);
    m.parts[i] = PartEntry{part.mesh.get(),
                           part.world_from_part,
                           part.world_from_part.RotationMatrix(),
                           part.world_from_part.translation(),
                           {},
                           {}};
    PlaceVertices(m.parts[i]);
  }
  for (auto it = m.meshes.begin(); it != m.meshes.end();) {
    if (used.count(it->first) == 0) {
      rtcReleaseScene(it->second.scene);
      it = m.meshes.erase(it);
    } else {
      ++it;
    }
  }
  rtcCommitScene(m.top);
}

void EmbreeScene::TriangleInWorld(int part_index, int triangle, Eigen::Vector3d vertices[3]) const {
  const PartEntry& part = impl_->parts[part_index];
  const Eigen::Vector3i& tri = part.mesh->triangles[triangle];
  for (int k = 0; k < 3; ++k) vertices[k] = part.world_positions[tri[k]];
}

SurfaceHit EmbreeScene::SurfaceAt(int part_index, int triangle, double b1, double b2) const {
  const PartEntry& part = impl_->parts[part_index];
  const model::TriangleMesh& mesh = *part.mesh;
  const Eigen::Vector3i& tri = mesh.triangles[triangle];
  Eigen::Vector3d v[3];
  TriangleInWorld(part_index, triangle, v);
  const double b0 = 1.0 - b1 - b2;
  SurfaceHit hit;
  hit.part_index = part_index;
  hit.triangle = triangle;
  hit.b1 = b1;
  hit.b2 = b2;
  hit.point_in_world = b0 * v[0] + b1 * v[1] + b2 * v[2];
  hit.geometric_normal_in_world = part.world_normals[triangle];
  const Eigen::Vector3d ns = b0 * mesh.normals[tri[0]].cast<double>() + b1 * mesh.normals[tri[1]].cast<double>() +
                             b2 * mesh.normals[tri[2]].cast<double>();
  const double ns_norm = ns.norm();
  hit.shading_normal_in_world =
      ns_norm > 1e-12 ? Eigen::Vector3d(part.rotation * (ns / ns_norm)) : hit.geometric_normal_in_world;
  hit.uv = static_cast<float>(b0) * mesh.uvs[tri[0]] + static_cast<float>(b1) * mesh.uvs[tri[1]] +
           static_cast<float>(b2) * mesh.uvs[tri[2]];
  return hit;
}

std::optional<SurfaceHit> EmbreeScene::Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                                 double s_min, double s_max) const {
  rays_.fetch_add(1, std::memory_order_relaxed);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray.org_x = static_cast<float>(origin.x());
  rh.ray.org_y = static_cast<float>(origin.y());
  rh.ray.org_z = static_cast<float>(origin.z());
  rh.ray.dir_x = static_cast<float>(direction.x());
  rh.ray.dir_y = static_cast<float>(direction.y());
  rh.ray.dir_z = static_cast<float>(direction.z());
  rh.ray.tnear = static_cast<float>(s_min);
  rh.ray.tfar = s_max >= static_cast<double>(std::numeric_limits<float>::max()) ? std::numeric_limits<float>::infinity()
                                                                                : static_cast<float>(s_max);
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xffffffffu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->top, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID || rh.hit.instID[0] == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  return Refine(origin, direction, static_cast<int>(rh.hit.instID[0]), static_cast<int>(rh.hit.primID), rh.ray.tfar,
                rh.hit.u, rh.hit.v);
}

SurfaceHit EmbreeScene::Refine(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, int part_index,
                               int triangle, float t, float u, float v_bary) const {
  // Exact distance: the ray against the plane of the hit triangle, in double.
  Eigen::Vector3d v[3];
  TriangleInWorld(part_index, triangle, v);
  const Eigen::Vector3d e1 = v[1] - v[0];
  const Eigen::Vector3d e2 = v[2] - v[0];
  const Eigen::Vector3d pvec = direction.cross(e2);
  const double det = e1.dot(pvec);
  double s = t;
  double b1 = u, b2 = v_bary;
  if (std::abs(det) > 1e-300) {
    const Eigen::Vector3d tvec = origin - v[0];
    const Eigen::Vector3d qvec = tvec.cross(e1);
    const double s_exact = e2.dot(qvec) / det;
    const double u_exact = tvec.dot(pvec) / det;
    const double v_exact = direction.dot(qvec) / det;
    // Keep Embree's answer if the refinement disagrees beyond float rounding (a grazing ray).
    if (std::isfinite(s_exact) && std::abs(s_exact - s) <= 1e-4 * (1.0 + std::abs(s))) {
      s = s_exact;
      b1 = std::clamp(u_exact, 0.0, 1.0);
      b2 = std::clamp(v_exact, 0.0, 1.0 - b1);
    }
  }
  SurfaceHit hit = SurfaceAt(part_index, triangle, b1, b2);
  hit.distance = s;
  hit.point_in_world = origin + s * direction;
  hit.front_face = hit.geometric_normal_in_world.dot(direction) < 0.0;
  return hit;
}

void EmbreeScene::IntersectCoherent(const Eigen::Vector3d& origin, const Eigen::Vector3d* directions, int count,
                                    std::optional<SurfaceHit>* hits) const {
  constexpr int kLanes = 16;
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[kLanes];
  const float ox = static_cast<float>(origin.x()), oy = static_cast<float>(origin.y()),
              oz = static_cast<float>(origin.z());
  int64_t traced = 0;
  for (int begin = 0; begin < count; begin += kLanes) {
    const int n = std::min(kLanes, count - begin);
    bool any = false;
    for (int i = 0; i < kLanes; ++i) {
      const bool live = i < n && directions[begin + i].allFinite();
      valid[i] = live ? -1 : 0;
      any = any || live;
      const Eigen::Vector3d d = live ? directions[begin + i] : Eigen::Vector3d::UnitZ();
      rh.ray.org_x[i] = ox;
      rh.ray.org_y[i] = oy;
      rh.ray.org_z[i] = oz;
      rh.ray.dir_x[i] = static_cast<float>(d.x());
      rh.ray.dir_y[i] = static_cast<float>(d.y());
      rh.ray.dir_z[i] = static_cast<float>(d.z());
      rh.ray.tnear[i] = 0.0f;
      rh.ray.tfar[i] = std::numeric_limits<float>::infinity();
      rh.ray.time[i] = 0.0f;
      rh.ray.mask[i] = 0xffffffffu;
      rh.ray.id[i] = static_cast<unsigned>(i);
      rh.ray.flags[i] = 0;
      rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
      rh.hit.primID[i] = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
      traced += live ? 1 : 0;
    }
    for (int i = 0; i < n; ++i) hits[begin + i].reset();
    if (!any) continue;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    rtcIntersect16(valid, impl_->top, &context, &rh);
    for (int i = 0; i < n; ++i) {
      if (valid[i] == 0 || rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID ||
          rh.hit.instID[0][i] == RTC_INVALID_GEOMETRY_ID) {
        continue;
      }
      hits[begin + i] = Refine(origin, directions[begin + i], static_cast<int>(rh.hit.instID[0][i]),
                               static_cast<int>(rh.hit.primID[i]), rh.ray.tfar[i], rh.hit.u[i], rh.hit.v[i]);
    }
  }
  rays_.fetch_add(traced, std::memory_order_relaxed);
}

bool EmbreeScene::Occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double s_min,
                           double s_max) const {
  rays_.fetch_add(1, std::memory_order_relaxed);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray;
  ray.org_x = static_cast<float>(origin.x());
  ray.org_y = static_cast<float>(origin.y());
  ray.org_z = static_cast<float>(origin.z());
  ray.dir_x = static_cast<float>(direction.x());
  ray.dir_y = static_cast<float>(direction.y());
  ray.dir_z = static_cast<float>(direction.z());
  ray.tnear = static_cast<float>(s_min);
  ray.tfar = static_cast<float>(s_max);
  ray.time = 0.0f;
  ray.mask = 0xffffffffu;
  ray.id = 0;
  ray.flags = 0;
  rtcOccluded1(impl_->top, &context, &ray);
  return ray.tfar == -std::numeric_limits<float>::infinity();
}

int EmbreeScene::part_count() const {
  return static_cast<int>(impl_->parts.size());
}
int EmbreeScene::mesh_geometry_count() const {
  return static_cast<int>(impl_->meshes.size());
}
int64_t EmbreeScene::mesh_builds() const {
  return impl_->mesh_builds;
}

}  // namespace presight::sim
