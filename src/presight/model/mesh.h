// TriangleMesh: the one surface representation that every renderer of presight draws.
//
// Positions are in the frame of the part that owns the mesh, in metres; triangles wind
// counter-clockwise seen from the side the normals point to (the outside of a solid). Every vertex has
// a unit normal and texture coordinates. The primitive generators below give texture coordinates in
// metres along the surface (u across, v along), so that a material's texture tiles at the same scale
// on every primitive; meshes read from files keep their own coordinates.
//
// Both the simulated work cell (Embree, `sim`) and the operator's rasterizer (OpenGL, `render`) build
// their geometry from these meshes; a mesh is shared between the scene and its snapshots through
// std::shared_ptr<const TriangleMesh>, so a renderer may cache per-mesh data keyed by the pointer.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <vector>

#include "presight/geometry/rigid3.h"
#include "presight/util/status.h"

namespace presight::model {

struct TriangleMesh {
  std::vector<Eigen::Vector3f> positions;  // [m], part frame
  std::vector<Eigen::Vector3f> normals;    // unit, one per position
  std::vector<Eigen::Vector2f> uvs;        // one per position
  std::vector<Eigen::Vector3i> triangles;  // vertex indices, counter-clockwise seen from outside

  int vertex_count() const { return static_cast<int>(positions.size()); }
  int triangle_count() const { return static_cast<int>(triangles.size()); }

  // Checks sizes (normals and uvs match positions), indices in range, finite values and unit normals
  // (within 1e-3). The error names the first bad vertex or triangle.
  Status Validate() const;

  // Sum of triangle areas [m^2] and the axis-aligned bounds in the part frame.
  double Area() const;
  Eigen::AlignedBox3d Bounds() const;

  // Appends `other`, whose positions are in another frame, moved by this_from_other.
  void Append(const TriangleMesh& other, const Rigid3& this_from_other = Rigid3());

  // Whether the surface is closed and consistently wound: with vertices at equal positions taken as
  // one, every edge bounds exactly two triangles, which run along it in opposite directions. Seen from
  // outside, a back face of such a mesh is always hidden behind one of its front faces, so a
  // rasterizer may skip back faces without changing the image. A mesh with a hole, a single sheet
  // (plane) or a flipped triangle is not closed. O(triangles log triangles).
  bool IsClosed() const;
};

// Primitives, centred on the origin of their frame unless said otherwise.
// A box with edge lengths size.x(), size.y(), size.z(); flat normals (24 vertices).
TriangleMesh MakeBox(const Eigen::Vector3d& size);
// A cylinder of `radius` and `length` along z, from z = -length/2 to +length/2, with `segments`
// (>= 3) around; smooth side normals; flat caps when `caps`.
TriangleMesh MakeCylinder(double radius, double length, int segments = 48, bool caps = true);
// A UV sphere with `segments` (>= 3) around and segments/2 from pole to pole.
TriangleMesh MakeSphere(double radius, int segments = 48);
// A rectangle size_x by size_y in the z = 0 plane, normal +z, split into nx by ny quads.
TriangleMesh MakePlane(double size_x, double size_y, int nx = 1, int ny = 1);
// A section of a torus: a pipe elbow of pipe radius `pipe_radius` bent with `bend_radius` about the z
// axis through `angle` radians, starting in the x-z plane at x = bend_radius; open ends.
TriangleMesh MakeTorusSection(double bend_radius, double pipe_radius, double angle, int bend_segments = 32,
                              int pipe_segments = 24);
// A height-field patch of a quadric surface x^T Q x = 0 (x homogeneous, Q symmetric 4x4): over the
// rectangle |x| <= size_x/2, |y| <= size_y/2 the surface point whose z is the root nearest z = 0, on an
// n by n grid of quads ((n + 1)^2 vertices); normals from the gradient Q x, turned towards +z. Fails
// (kNoSolution) when a grid point has no real root, (kInvalidArgument) for n < 1.
Result<TriangleMesh> MakeQuadricPatch(const Eigen::Matrix4d& quadric, double size_x, double size_y, int n = 32);

// Reads OBJ, PLY, STL or glTF 2.0 through Assimp, all meshes of the file merged into one, in the
// file's units scaled by `scale` (metres per file unit). Missing normals are computed (smooth);
// missing texture coordinates are zero. Errors name the file and what Assimp said.
Result<TriangleMesh> LoadMesh(const std::filesystem::path& path, double scale = 1.0);

}  // namespace presight::model
