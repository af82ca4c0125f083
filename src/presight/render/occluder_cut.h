// Cutting away, before the rasterizer, what a large planar face hides of the surfaces behind it.
//
// A rasterizer without a hierarchical depth buffer (llvmpipe) pays for every 4x4 block of a triangle that a
// nearer surface hides: the depth test rejects the block's fragments one block at a time. In the work cell the
// floor under the table is such a surface: seen from the sensor head the table top fills a third of the image,
// and the floor's blocks behind it are 0.38 image's worth of the 2.32 the frame's fragment shader runs on at
// 1280x720 (docs/benchmarks.md). The cut removes them from the geometry instead.
//
// The hidden region of a convex planar face F seen from a pinhole camera is the set of points
//   - beyond F's plane, on the side away from the camera, by at least `depth_margin`, and
//   - whose image lies inside F's image shrunk by `margin_px` pixels:
// a convex region bounded by F's plane (moved by depth_margin) and one plane through the camera centre per
// edge of the shrunk image. Wherever F is drawn whole (it lies between the near and far planes and faces the
// camera), the ray to such a point meets F first, more than margin_px pixels inside F's outline: the point
// is hidden, and with it every pixel the rasterizer would give it. A point hidden behind a part of F that is
// itself cut away is hidden behind whatever hides that part (the chain of surfaces along the ray gets nearer
// at each step, by at least depth_margin), so faces that are themselves cut remain valid occluders.
//
// CutAway splits a mesh's triangles by the region's planes and keeps the pieces outside it. Every triangle a
// plane crosses is split by it, whether or not it meets the region, and a vertex where a plane crosses an
// edge is computed from the edge's endpoints in a fixed order: two triangles that share an edge get the same
// vertices on it, so the pieces meet edge to edge (no T-junction, where rounding could open a one-pixel crack).
//
// Conventions: world coordinates [m]; image coordinates in pixels with OpenCV's convention (the centre of the
// top-left pixel is (0, 0), u right, v down), as CameraModel::Project without distortion.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "presight/model/mesh.h"
#include "presight/render/render_camera.h"

namespace presight::render {

// A vertex of the cut: what the display's draw reads (render/gpu_resource_cache.h's interleaved layout).
struct CutVertex {
  Eigen::Vector3f position = Eigen::Vector3f::Zero();
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();
  Eigen::Vector2f uv = Eigen::Vector2f::Zero();
};

// A convex planar face of a mesh: its outline in order and its outward normal (the side it is seen from),
// in the mesh's frame.
struct PlanarFace {
  std::vector<Eigen::Vector3d> outline;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double area = 0.0;  // [m^2]
};

// The mesh's convex planar faces of at least `min_area`: its triangles grouped by plane (normals within
// 1e-6 and offsets within 1e-7 of the mesh's size), a group taken when its triangles cover their convex hull
// (the areas agree to 1e-6): a box's six sides, a cylinder's caps, a plane. O(triangles x groups).
std::vector<PlanarFace> FindPlanarFaces(const model::TriangleMesh& mesh, double min_area);

class HiddenRegion {
 public:
  // The region hidden behind `outline` (world, convex and planar, at least three vertices, either order) whose
  // outward normal is `normal`. nullopt when the face turns away from the camera (or is seen edge-on), when a
  // vertex lies in front of the camera's near plane or beyond its far plane, or when the image shrunk by
  // margin_px (>= 0) is empty.
  static std::optional<HiddenRegion> Behind(const std::vector<Eigen::Vector3d>& outline, const Eigen::Vector3d& normal,
                                            const RenderCamera& camera, double margin_px = 2.0,
                                            double depth_margin = 1e-3);

  // Whether `point` lies inside (strictly inside every plane).
  bool Contains(const Eigen::Vector3d& point) const;
  // Whether every point lies inside: their convex hull (a box's corners: the box) is hidden.
  bool ContainsAll(const Eigen::Vector3d* points, int count) const;
  // Whether every point lies on the outer side of one of the planes: their convex hull does not meet the region.
  bool MissesAll(const Eigen::Vector3d* points, int count) const;
  // Whether every point lies beyond the face's plane (by more than depth_margin).
  bool BeyondFace(const Eigen::Vector3d* points, int count) const;

  // [px^2] The area of the shrunk image.
  double image_area() const { return image_area_; }
  // The bounding planes (n, w): n . p + w > 0 inside, n unit; F's plane first, then the camera's.
  const std::vector<Eigen::Vector4d>& planes() const { return planes_; }

 private:
  std::vector<Eigen::Vector4d> planes_;
  double image_area_ = 0.0;
};

// The working memory of CutAway, kept between calls so that a frame's cut allocates nothing once warm.
struct CutScratch {
  struct Vertex {
    Eigen::Vector3d position;
    Eigen::Vector3d normal;
    Eigen::Vector2d uv;
  };
  std::vector<Vertex> pieces, next;          // the pieces of one triangle, their vertices one after another
  std::vector<int> piece_start, next_start;  // where each piece begins in `pieces` / `next` (and one past)
};

struct CutResult {
  int triangles_cut = 0;      // input triangles a plane split
  int triangles_removed = 0;  // input triangles wholly inside the region
  double removed_area = 0.0;  // [m^2] of the pieces left out
};

// Appends to `out` the triangles (three vertices each, in the input's winding) that cover what of `triangles`
// (three vertices each, world coordinates) lies outside `region`: the input's own triangles where no plane
// crosses them, the pieces of the others (their attributes interpolated linearly); all of them as they are
// when each lies outside one of the region's planes. Precondition:
// triangles.size() is a multiple of 3.
CutResult CutAway(const std::vector<CutVertex>& triangles, const HiddenRegion& region, std::vector<CutVertex>& out,
                  CutScratch& scratch);

}  // namespace presight::render
