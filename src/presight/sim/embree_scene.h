// EmbreeScene: the ray-tracing acceleration structure of one SceneSnapshot, on Embree 3.
//
// Every distinct mesh (by its shared_ptr) becomes one Embree triangle geometry in its own scene, built
// once with RTC_BUILD_QUALITY_HIGH; every posed part is an instance of its mesh's scene with the part's
// world_from_part. Updating to a later snapshot in which only poses changed (a moving robot) rewrites
// instance transforms and recommits the small top-level scene; meshes that leave the snapshot are
// released. Embree stays out of this header.
//
// Hits are reported in double precision: Embree finds the triangle, and the hit distance is then
// recomputed exactly (in double) as the intersection of the ray with that triangle's plane, so depth
// and surface points are exact to rounding error rather than to Embree's float arithmetic.
//
// Coherent rays (a camera's primary rays) can be traced in packets of 16 (IntersectCoherent, Embree's
// rtcIntersect16); each hit is refined exactly as Intersect refines it, so both give the same hits.
//
// Const member functions (Intersect, IntersectCoherent, Occluded) may be called from several threads
// at once.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>

#include "presight/model/scene.h"

namespace presight::sim {

// A ray's first hit. Frames: world; barycentric weights as Embree gives them: the point is
// (1 - b1 - b2) v0 + b1 v1 + b2 v2 of triangle `triangle` of the part's mesh.
struct SurfaceHit {
  int part_index = -1;  // into SceneSnapshot::parts
  int triangle = -1;
  double distance = 0.0;  // [m] along the unit ray direction
  double b1 = 0.0, b2 = 0.0;
  Eigen::Vector3d point_in_world = Eigen::Vector3d::Zero();
  // The triangle's unit normal from its winding (counter-clockwise = front), and the interpolated
  // vertex normal (unit), both in the world frame and both on the mesh's outside (not flipped to the ray).
  Eigen::Vector3d geometric_normal_in_world = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d shading_normal_in_world = Eigen::Vector3d::UnitZ();
  Eigen::Vector2f uv = Eigen::Vector2f::Zero();  // interpolated mesh texture coordinates
  // True when the ray arrived at the front (outside) of the surface.
  bool front_face = true;
};

class EmbreeScene {
 public:
  EmbreeScene();
  ~EmbreeScene();
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  // Makes the structure match snapshot.parts (meshes, poses). Cheap when nothing changed; when only
  // poses changed, only instance transforms are updated.
  void Update(const model::SceneSnapshot& snapshot);

  // The first hit of the ray origin + s direction, s in (s_min, s_max); `direction` is unit, world
  // frame. nullopt when the ray hits nothing.
  std::optional<SurfaceHit> Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double s_min,
                                      double s_max) const;
  // The first hits of `count` rays origin + s directions[i], s in (0, inf), traced as packets of 16
  // (neighbouring pixels should be neighbours in `directions` for speed). hits[i] is as
  // Intersect(origin, directions[i], 0, inf) would give it; a direction with a NaN component is no ray
  // (nullopt, not counted in rays_traced).
  void IntersectCoherent(const Eigen::Vector3d& origin, const Eigen::Vector3d* directions, int count,
                         std::optional<SurfaceHit>* hits) const;
  // Whether anything lies on the ray for s in (s_min, s_max) (a shadow ray).
  bool Occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double s_min, double s_max) const;

  // The triangle's three vertices in the world frame (for texel placement); part_index and triangle as in
  // SurfaceHit.
  void TriangleInWorld(int part_index, int triangle, Eigen::Vector3d vertices[3]) const;
  // Fills a SurfaceHit (point, normals, uv) for a point given by barycentric weights on a triangle.
  SurfaceHit SurfaceAt(int part_index, int triangle, double b1, double b2) const;

  int part_count() const;
  // Number of distinct meshes that have Embree geometry now.
  int mesh_geometry_count() const;
  // Number of mesh geometries built since construction (a mesh shared by parts or kept across updates
  // is built once).
  int64_t mesh_builds() const;
  // Rays traced (Intersect and Occluded calls) since construction.
  int64_t rays_traced() const { return rays_.load(std::memory_order_relaxed); }

 private:
  // The hit of a ray on `triangle` of part `part_index` as Embree reported it (distance t, barycentric
  // u, v), refined in double.
  SurfaceHit Refine(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, int part_index, int triangle,
                    float t, float u, float v) const;

  struct Impl;
  std::unique_ptr<Impl> impl_;
  mutable std::atomic<int64_t> rays_{0};
};

}  // namespace presight::sim
