#include "presight/model/mesh.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "presight/util/text.h"

namespace presight::model {
namespace {

constexpr double kPi = std::numbers::pi;

std::string VectorText(const Eigen::Vector3f& v) {
  return StringPrintf("(%g, %g, %g)", v.x(), v.y(), v.z());
}

// Adds two triangles per cell of a grid of vertices already in `mesh`: cell (a, b) has the corners
// index(a, b), index(a + 1, b), index(a + 1, b + 1), index(a, b + 1), counter-clockwise seen from the side
// that (direction of a) x (direction of b) points to.
template <typename Index>
void AddQuads(TriangleMesh& mesh, int count_a, int count_b, Index index) {
  for (int a = 0; a < count_a; ++a) {
    for (int b = 0; b < count_b; ++b) {
      const int v00 = index(a, b);
      const int v10 = index(a + 1, b);
      const int v11 = index(a + 1, b + 1);
      const int v01 = index(a, b + 1);
      mesh.triangles.emplace_back(v00, v10, v11);
      mesh.triangles.emplace_back(v00, v11, v01);
    }
  }
}

void AddVertex(TriangleMesh& mesh, const Eigen::Vector3d& position, const Eigen::Vector3d& normal,
               const Eigen::Vector2d& uv) {
  mesh.positions.push_back(position.cast<float>());
  mesh.normals.push_back(normal.normalized().cast<float>());
  mesh.uvs.push_back(uv.cast<float>());
}

}  // namespace

Status TriangleMesh::Validate() const {
  if (normals.size() != positions.size()) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("mesh has %zu normals for %zu positions", normals.size(), positions.size()));
  }
  if (uvs.size() != positions.size()) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("mesh has %zu texture coordinates for %zu positions", uvs.size(), positions.size()));
  }
  for (std::size_t i = 0; i < positions.size(); ++i) {
    if (!positions[i].allFinite()) {
      return Error(ErrorCode::kInvalidArgument,
                   StringPrintf("mesh vertex %zu: position %s is not finite", i, VectorText(positions[i]).c_str()));
    }
    if (!normals[i].allFinite() || std::abs(normals[i].norm() - 1.0f) > 1e-3f) {
      return Error(ErrorCode::kInvalidArgument,
                   StringPrintf("mesh vertex %zu: normal %s is not a unit vector", i, VectorText(normals[i]).c_str()));
    }
    if (!uvs[i].allFinite()) {
      return Error(
          ErrorCode::kInvalidArgument,
          StringPrintf("mesh vertex %zu: texture coordinates (%g, %g) are not finite", i, uvs[i].x(), uvs[i].y()));
    }
  }
  const int n = vertex_count();
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const Eigen::Vector3i& tri = triangles[t];
    for (int k = 0; k < 3; ++k) {
      if (tri[k] < 0 || tri[k] >= n) {
        return Error(ErrorCode::kInvalidArgument,
                     StringPrintf("mesh triangle %zu: vertex index %d outside [0, %d)", t, tri[k], n));
      }
    }
  }
  return OkStatus();
}

bool TriangleMesh::IsClosed() const {
  if (triangles.empty()) return false;
  // Welds positions that agree to a micrometre (a seam's cos(2 pi) and sin(2 pi) are not exactly 1 and
  // 0): the first vertex of each. A pair split by the rounding only makes the mesh count as open.
  using Key = std::array<int64_t, 3>;
  std::vector<std::pair<Key, int>> keyed(positions.size());
  for (int i = 0; i < vertex_count(); ++i) {
    for (int k = 0; k < 3; ++k) keyed[i].first[k] = std::llround(static_cast<double>(positions[i][k]) * 1e6);
    keyed[i].second = i;
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<int> weld(positions.size());
  for (std::size_t k = 0; k < keyed.size(); ++k) {
    const bool same = k > 0 && keyed[k].first == keyed[k - 1].first;
    weld[keyed[k].second] = same ? weld[keyed[k - 1].second] : keyed[k].second;
  }
  // Each directed edge once, and its reverse once.
  std::vector<std::pair<int, int>> edges;
  edges.reserve(3 * triangles.size());
  for (const Eigen::Vector3i& t : triangles) {
    for (int k = 0; k < 3; ++k) {
      const int a = weld[t[k]], b = weld[t[(k + 1) % 3]];
      if (a == b) return false;  // a degenerate triangle
      edges.emplace_back(a, b);
    }
  }
  std::sort(edges.begin(), edges.end());
  for (std::size_t k = 0; k < edges.size(); ++k) {
    if (k + 1 < edges.size() && edges[k + 1] == edges[k]) return false;  // two triangles the same way
    if (!std::binary_search(edges.begin(), edges.end(), std::make_pair(edges[k].second, edges[k].first))) {
      return false;
    }
  }
  return true;
}

double TriangleMesh::Area() const {
  double area = 0.0;
  for (const Eigen::Vector3i& tri : triangles) {
    const Eigen::Vector3d a = positions[tri[0]].cast<double>();
    const Eigen::Vector3d b = positions[tri[1]].cast<double>();
    const Eigen::Vector3d c = positions[tri[2]].cast<double>();
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

Eigen::AlignedBox3d TriangleMesh::Bounds() const {
  Eigen::AlignedBox3d box;  // empty
  for (const Eigen::Vector3f& p : positions) box.extend(p.cast<double>());
  return box;
}

void TriangleMesh::Append(const TriangleMesh& other, const Rigid3& this_from_other) {
  const int offset = vertex_count();
  const Eigen::Matrix3f rotation = this_from_other.RotationMatrix().cast<float>();
  const Eigen::Vector3f translation = this_from_other.translation().cast<float>();
  positions.reserve(positions.size() + other.positions.size());
  normals.reserve(normals.size() + other.normals.size());
  for (const Eigen::Vector3f& p : other.positions) positions.push_back(rotation * p + translation);
  for (const Eigen::Vector3f& n : other.normals) normals.push_back((rotation * n).normalized());
  uvs.insert(uvs.end(), other.uvs.begin(), other.uvs.end());
  triangles.reserve(triangles.size() + other.triangles.size());
  for (const Eigen::Vector3i& t : other.triangles) triangles.push_back(t + Eigen::Vector3i::Constant(offset));
}

TriangleMesh MakeBox(const Eigen::Vector3d& size) {
  TriangleMesh mesh;
  const Eigen::Vector3d half = 0.5 * size;
  // Each face: its outward normal axis and two in-plane axes u, v with u x v = normal.
  struct Face {
    int normal_axis;
    double sign;
    int u_axis;
    int v_axis;
  };
  const Face faces[6] = {{0, +1, 1, 2}, {0, -1, 2, 1}, {1, +1, 2, 0}, {1, -1, 0, 2}, {2, +1, 0, 1}, {2, -1, 1, 0}};
  for (const Face& f : faces) {
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    normal[f.normal_axis] = f.sign;
    const int first = mesh.vertex_count();
    for (int corner = 0; corner < 4; ++corner) {
      const double su = (corner == 1 || corner == 2) ? 1.0 : -1.0;
      const double sv = (corner >= 2) ? 1.0 : -1.0;
      Eigen::Vector3d p = Eigen::Vector3d::Zero();
      p[f.normal_axis] = f.sign * half[f.normal_axis];
      p[f.u_axis] = su * half[f.u_axis];
      p[f.v_axis] = sv * half[f.v_axis];
      const Eigen::Vector2d uv((su + 1.0) * half[f.u_axis], (sv + 1.0) * half[f.v_axis]);
      AddVertex(mesh, p, normal, uv);
    }
    mesh.triangles.emplace_back(first, first + 1, first + 2);
    mesh.triangles.emplace_back(first, first + 2, first + 3);
  }
  return mesh;
}

TriangleMesh MakeCylinder(double radius, double length, int segments, bool caps) {
  PRESIGHT_CHECK(segments >= 3, "a cylinder needs at least 3 segments");
  TriangleMesh mesh;
  const double half = 0.5 * length;
  for (int row = 0; row < 2; ++row) {
    const double z = row == 0 ? -half : half;
    for (int i = 0; i <= segments; ++i) {
      const double theta = 2.0 * kPi * i / segments;
      const Eigen::Vector3d normal(std::cos(theta), std::sin(theta), 0.0);
      AddVertex(mesh, Eigen::Vector3d(radius * normal.x(), radius * normal.y(), z), normal,
                Eigen::Vector2d(radius * theta, z + half));
    }
  }
  const int stride = segments + 1;
  // a: around (theta), b: along z; theta x z points outwards.
  AddQuads(mesh, segments, 1, [stride](int a, int b) { return b * stride + a; });
  if (caps) {
    for (int side = 0; side < 2; ++side) {
      const double sign = side == 0 ? -1.0 : 1.0;
      const Eigen::Vector3d normal(0.0, 0.0, sign);
      const int centre = mesh.vertex_count();
      AddVertex(mesh, Eigen::Vector3d(0.0, 0.0, sign * half), normal, Eigen::Vector2d(radius, radius));
      for (int i = 0; i < segments; ++i) {
        const double theta = 2.0 * kPi * i / segments;
        const Eigen::Vector3d p(radius * std::cos(theta), radius * std::sin(theta), sign * half);
        AddVertex(mesh, p, normal, Eigen::Vector2d(p.x() + radius, p.y() + radius));
      }
      for (int i = 0; i < segments; ++i) {
        const int a = centre + 1 + i;
        const int b = centre + 1 + (i + 1) % segments;
        if (side == 1) {
          mesh.triangles.emplace_back(centre, a, b);
        } else {
          mesh.triangles.emplace_back(centre, b, a);
        }
      }
    }
  }
  return mesh;
}

TriangleMesh MakeSphere(double radius, int segments) {
  PRESIGHT_CHECK(segments >= 3, "a sphere needs at least 3 segments");
  const int rings = std::max(2, segments / 2);
  TriangleMesh mesh;
  for (int j = 0; j <= rings; ++j) {
    const double phi = kPi * j / rings;  // from the north pole (+z)
    for (int i = 0; i <= segments; ++i) {
      const double theta = 2.0 * kPi * i / segments;
      const Eigen::Vector3d normal(std::sin(phi) * std::cos(theta), std::sin(phi) * std::sin(theta), std::cos(phi));
      AddVertex(mesh, radius * normal, normal, Eigen::Vector2d(radius * theta, radius * (kPi - phi)));
    }
  }
  const int stride = segments + 1;
  for (int j = 0; j < rings; ++j) {
    for (int i = 0; i < segments; ++i) {
      const int a = j * stride + i;
      const int b = (j + 1) * stride + i;
      const int c = (j + 1) * stride + i + 1;
      const int d = j * stride + i + 1;
      // Polar direction x azimuthal direction is the outward normal; skip the triangles that collapse at
      // the poles.
      if (j != rings - 1) mesh.triangles.emplace_back(a, b, c);
      if (j != 0) mesh.triangles.emplace_back(a, c, d);
    }
  }
  return mesh;
}

TriangleMesh MakePlane(double size_x, double size_y, int nx, int ny) {
  PRESIGHT_CHECK(nx >= 1 && ny >= 1, "a plane needs at least one quad each way");
  TriangleMesh mesh;
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) {
      const double u = size_x * i / nx;
      const double v = size_y * j / ny;
      AddVertex(mesh, Eigen::Vector3d(u - 0.5 * size_x, v - 0.5 * size_y, 0.0), Eigen::Vector3d::UnitZ(),
                Eigen::Vector2d(u, v));
    }
  }
  AddQuads(mesh, nx, ny, [nx](int i, int j) { return j * (nx + 1) + i; });
  return mesh;
}

TriangleMesh MakeTorusSection(double bend_radius, double pipe_radius, double angle, int bend_segments,
                              int pipe_segments) {
  PRESIGHT_CHECK(bend_segments >= 1 && pipe_segments >= 3, "a torus section needs segments");
  TriangleMesh mesh;
  for (int i = 0; i <= bend_segments; ++i) {
    const double phi = angle * i / bend_segments;
    const Eigen::Vector3d radial(std::cos(phi), std::sin(phi), 0.0);
    for (int j = 0; j <= pipe_segments; ++j) {
      const double theta = 2.0 * kPi * j / pipe_segments;
      const Eigen::Vector3d normal = std::cos(theta) * radial + std::sin(theta) * Eigen::Vector3d::UnitZ();
      AddVertex(mesh, bend_radius * radial + pipe_radius * normal, normal,
                Eigen::Vector2d(pipe_radius * theta, bend_radius * phi));
    }
  }
  const int stride = pipe_segments + 1;
  // a: along the bend, b: around the pipe; d/dphi x d/dtheta points outwards.
  AddQuads(mesh, bend_segments, pipe_segments, [stride](int a, int b) { return a * stride + b; });
  return mesh;
}

Result<TriangleMesh> MakeQuadricPatch(const Eigen::Matrix4d& quadric, double size_x, double size_y, int n) {
  if (n < 1) return Error(ErrorCode::kInvalidArgument, StringPrintf("quadric patch: grid size %d must be >= 1", n));
  const Eigen::Matrix4d q = 0.5 * (quadric + quadric.transpose());
  TriangleMesh mesh;
  for (int j = 0; j <= n; ++j) {
    for (int i = 0; i <= n; ++i) {
      const double u = size_x * i / n;
      const double v = size_y * j / n;
      const double x = u - 0.5 * size_x;
      const double y = v - 0.5 * size_y;
      // x~^T Q x~ as a polynomial in z: A z^2 + 2 B z + C.
      const Eigen::Vector4d p0(x, y, 0.0, 1.0);
      const double A = q(2, 2);
      const double B = q.row(2).dot(p0);
      const double C = p0.dot(q * p0);
      double z = 0.0;
      const double scale = q.cwiseAbs().maxCoeff();
      if (std::abs(A) <= 1e-12 * scale) {
        if (std::abs(B) <= 1e-12 * scale) {
          return Error(ErrorCode::kNoSolution,
                       StringPrintf("quadric patch: no surface point above (x, y) = (%g, %g)", x, y));
        }
        z = -C / (2.0 * B);
      } else {
        const double discriminant = B * B - A * C;
        if (discriminant < 0.0) {
          return Error(ErrorCode::kNoSolution,
                       StringPrintf("quadric patch: no surface point above (x, y) = (%g, %g)", x, y));
        }
        const double root = std::sqrt(discriminant);
        const double z1 = (-B + root) / A;
        const double z2 = (-B - root) / A;
        z = std::abs(z1) < std::abs(z2) ? z1 : z2;
      }
      const Eigen::Vector4d point(x, y, z, 1.0);
      Eigen::Vector3d gradient = (q * point).head<3>();
      if (gradient.norm() < 1e-300 || !gradient.allFinite()) gradient = Eigen::Vector3d::UnitZ();
      if (gradient.z() < 0.0) gradient = -gradient;
      AddVertex(mesh, point.head<3>(), gradient, Eigen::Vector2d(u, v));
    }
  }
  AddQuads(mesh, n, n, [n](int i, int j) { return j * (n + 1) + i; });
  return mesh;
}

Result<TriangleMesh> LoadMesh(const std::filesystem::path& path, double scale) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return Error(ErrorCode::kNotFound, "cannot read mesh '" + path.string() + "': no such file");
  }
  if (!(scale > 0.0) || !std::isfinite(scale)) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("mesh '%s': scale %g must be positive and finite", path.string().c_str(), scale));
  }
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(path.string(), aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                                              aiProcess_GenSmoothNormals |
                                                              aiProcess_PreTransformVertices | aiProcess_SortByPType);
  if (scene == nullptr) {
    return Error(ErrorCode::kParse, "cannot read mesh '" + path.string() + "': " + importer.GetErrorString());
  }
  TriangleMesh mesh;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* in = scene->mMeshes[m];
    if ((in->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) == 0) continue;
    const int offset = mesh.vertex_count();
    for (unsigned v = 0; v < in->mNumVertices; ++v) {
      const aiVector3D& p = in->mVertices[v];
      mesh.positions.emplace_back(static_cast<float>(p.x * scale), static_cast<float>(p.y * scale),
                                  static_cast<float>(p.z * scale));
      Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();
      if (in->HasNormals()) {
        const aiVector3D& n = in->mNormals[v];
        const Eigen::Vector3f candidate(n.x, n.y, n.z);
        if (candidate.allFinite() && candidate.norm() > 1e-12f) normal = candidate.normalized();
      }
      mesh.normals.push_back(normal);
      if (in->HasTextureCoords(0)) {
        const aiVector3D& t = in->mTextureCoords[0][v];
        mesh.uvs.emplace_back(t.x, t.y);
      } else {
        mesh.uvs.emplace_back(0.0f, 0.0f);
      }
    }
    for (unsigned f = 0; f < in->mNumFaces; ++f) {
      const aiFace& face = in->mFaces[f];
      if (face.mNumIndices != 3) continue;
      mesh.triangles.emplace_back(offset + static_cast<int>(face.mIndices[0]),
                                  offset + static_cast<int>(face.mIndices[1]),
                                  offset + static_cast<int>(face.mIndices[2]));
    }
  }
  if (mesh.triangles.empty()) {
    return Error(ErrorCode::kParse, "mesh '" + path.string() + "' has no triangles");
  }
  const Status valid = mesh.Validate();
  if (!valid.ok()) return valid.error().WithContext("mesh '" + path.string() + "'");
  return mesh;
}

}  // namespace presight::model
