#include "presight/model/mesh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>

#include "presight/geometry/quadric.h"
#include "presight/geometry/rotation.h"
#include "presight/testing/testing.h"

namespace presight::model {
namespace {

constexpr double kPi = std::numbers::pi;

// Sum over triangles of the area-weighted normal (zero for a closed surface), and the signed volume by
// the divergence theorem (positive when the triangles face outwards).
struct ClosedSurface {
  Eigen::Vector3d area_vector = Eigen::Vector3d::Zero();
  double volume = 0.0;
};

ClosedSurface Integrate(const TriangleMesh& mesh) {
  ClosedSurface s;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.positions[t[0]].cast<double>();
    const Eigen::Vector3d b = mesh.positions[t[1]].cast<double>();
    const Eigen::Vector3d c = mesh.positions[t[2]].cast<double>();
    s.area_vector += 0.5 * (b - a).cross(c - a);
    s.volume += a.dot(b.cross(c)) / 6.0;
  }
  return s;
}

// Every triangle's geometric normal agrees with its vertex normals (the winding matches the normals).
void ExpectWindingMatchesNormals(const TriangleMesh& mesh) {
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3f a = mesh.positions[t[0]];
    const Eigen::Vector3f face = (mesh.positions[t[1]] - a).cross(mesh.positions[t[2]] - a);
    if (face.norm() < 1e-12f) continue;
    const Eigen::Vector3f mean = mesh.normals[t[0]] + mesh.normals[t[1]] + mesh.normals[t[2]];
    ASSERT_GT(face.dot(mean), 0.0f) << "triangle " << t.transpose();
  }
}

TEST(MeshTest, BoxAreaNormalsAndVolume) {
  const TriangleMesh box = MakeBox(Eigen::Vector3d(0.2, 0.3, 0.5));
  ASSERT_TRUE(box.Validate().ok());
  EXPECT_EQ(box.vertex_count(), 24);
  EXPECT_EQ(box.triangle_count(), 12);
  EXPECT_NEAR(box.Area(), 2.0 * (0.2 * 0.3 + 0.3 * 0.5 + 0.5 * 0.2), 1e-6);
  const ClosedSurface s = Integrate(box);
  EXPECT_MATRIX_NEAR(s.area_vector, Eigen::Vector3d::Zero(), 1e-6);
  EXPECT_NEAR(s.volume, 0.2 * 0.3 * 0.5, 1e-6);
  ExpectWindingMatchesNormals(box);
  const Eigen::AlignedBox3d bounds = box.Bounds();
  EXPECT_MATRIX_NEAR(bounds.min(), Eigen::Vector3d(-0.1, -0.15, -0.25), 1e-6);
  EXPECT_MATRIX_NEAR(bounds.max(), Eigen::Vector3d(0.1, 0.15, 0.25), 1e-6);
  // Texture coordinates are metres along each face: the +x face spans 0.3 by 0.5.
  float max_u = 0, max_v = 0;
  for (int i = 0; i < 4; ++i) {
    max_u = std::max(max_u, box.uvs[i].x());
    max_v = std::max(max_v, box.uvs[i].y());
  }
  EXPECT_NEAR(max_u, 0.3, 1e-6);
  EXPECT_NEAR(max_v, 0.5, 1e-6);
}

TEST(MeshTest, CylinderAreaAndOutwardNormals) {
  const double r = 0.05, length = 0.4;
  const int segments = 64;
  const TriangleMesh cylinder = MakeCylinder(r, length, segments);
  ASSERT_TRUE(cylinder.Validate().ok());
  // The inscribed polygon: perimeter 2 n r sin(pi/n), cap area n/2 r^2 sin(2 pi/n).
  const double side = 2.0 * segments * r * std::sin(kPi / segments) * length;
  const double cap = 0.5 * segments * r * r * std::sin(2.0 * kPi / segments);
  EXPECT_NEAR(cylinder.Area(), side + 2.0 * cap, 1e-6);
  EXPECT_NEAR(cylinder.Area(), 2.0 * kPi * r * length + 2.0 * kPi * r * r, 0.005 * cylinder.Area());
  const ClosedSurface s = Integrate(cylinder);
  EXPECT_MATRIX_NEAR(s.area_vector, Eigen::Vector3d::Zero(), 1e-6);
  EXPECT_NEAR(s.volume, cap * length, 1e-7);
  ExpectWindingMatchesNormals(cylinder);
  // Side normals are radial.
  for (int i = 0; i < 2 * (segments + 1); ++i) {
    const Eigen::Vector3f radial(cylinder.positions[i].x(), cylinder.positions[i].y(), 0.0f);
    EXPECT_MATRIX_NEAR(cylinder.normals[i], radial.normalized(), 1e-5);
  }
  const TriangleMesh open = MakeCylinder(r, length, segments, /*caps=*/false);
  EXPECT_NEAR(open.Area(), side, 1e-6);
}

TEST(MeshTest, SphereAreaWithinTessellationError) {
  const double r = 0.3;
  const TriangleMesh sphere = MakeSphere(r, 96);
  ASSERT_TRUE(sphere.Validate().ok());
  EXPECT_NEAR(sphere.Area(), 4.0 * kPi * r * r, 0.002 * 4.0 * kPi * r * r);
  EXPECT_LT(sphere.Area(), 4.0 * kPi * r * r);  // inscribed
  const ClosedSurface s = Integrate(sphere);
  EXPECT_MATRIX_NEAR(s.area_vector, Eigen::Vector3d::Zero(), 1e-6);
  EXPECT_NEAR(s.volume, 4.0 / 3.0 * kPi * r * r * r, 0.005 * 4.0 / 3.0 * kPi * r * r * r);
  EXPECT_GT(s.volume, 0.0);
  ExpectWindingMatchesNormals(sphere);
  for (int i = 0; i < sphere.vertex_count(); ++i) {
    EXPECT_NEAR(sphere.positions[i].norm(), r, 1e-6);
    EXPECT_MATRIX_NEAR(sphere.normals[i], sphere.positions[i].normalized(), 1e-5);
  }
  // A coarse sphere is still closed.
  const TriangleMesh coarse = MakeSphere(1.0, 3);
  ASSERT_TRUE(coarse.Validate().ok());
  EXPECT_MATRIX_NEAR(Integrate(coarse).area_vector, Eigen::Vector3d::Zero(), 1e-6);
  EXPECT_GT(Integrate(coarse).volume, 0.0);
}

TEST(MeshTest, PlaneFacesUp) {
  const TriangleMesh plane = MakePlane(2.0, 3.0, 4, 5);
  ASSERT_TRUE(plane.Validate().ok());
  EXPECT_EQ(plane.vertex_count(), 5 * 6);
  EXPECT_EQ(plane.triangle_count(), 2 * 4 * 5);
  EXPECT_NEAR(plane.Area(), 6.0, 1e-6);
  EXPECT_MATRIX_NEAR(Integrate(plane).area_vector, Eigen::Vector3d(0, 0, 6.0), 1e-6);
  ExpectWindingMatchesNormals(plane);
  EXPECT_MATRIX_NEAR(plane.uvs.back(), Eigen::Vector2f(2.0f, 3.0f), 1e-6);
}

TEST(MeshTest, TorusSectionArea) {
  const double bend = 0.3, pipe = 0.05, angle = kPi / 2;
  const TriangleMesh elbow = MakeTorusSection(bend, pipe, angle, 64, 48);
  ASSERT_TRUE(elbow.Validate().ok());
  // Pappus: (2 pi r)(R angle).
  const double exact = 2.0 * kPi * pipe * bend * angle;
  EXPECT_NEAR(elbow.Area(), exact, 0.003 * exact);
  ExpectWindingMatchesNormals(elbow);
  // Every vertex is at the pipe radius from the bend circle, normals point away from it.
  for (int i = 0; i < elbow.vertex_count(); ++i) {
    const Eigen::Vector3d p = elbow.positions[i].cast<double>();
    const Eigen::Vector3d centre = bend * Eigen::Vector3d(p.x(), p.y(), 0.0).normalized();
    EXPECT_NEAR((p - centre).norm(), pipe, 1e-6);
    EXPECT_MATRIX_NEAR(elbow.normals[i].cast<double>(), (p - centre).normalized(), 1e-5);
  }
  // The open ends: the area vector of the surface equals minus that of the two end discs. A full torus
  // is closed.
  const TriangleMesh torus = MakeTorusSection(bend, pipe, 2.0 * kPi, 64, 32);
  const ClosedSurface s = Integrate(torus);
  EXPECT_MATRIX_NEAR(s.area_vector, Eigen::Vector3d::Zero(), 1e-6);
  EXPECT_GT(s.volume, 0.0);
}

TEST(MeshTest, QuadricPatchOfASphere) {
  const double r = 1.0;
  // Sphere of radius 1 centred at (0, 0, -1): the cap near z = 0 is its top.
  const Quadric sphere = Quadric::Sphere(Eigen::Vector3d(0, 0, -1), r);
  const Result<TriangleMesh> patch = MakeQuadricPatch(sphere.matrix(), 0.6, 0.4, 16);
  ASSERT_TRUE(patch.ok()) << patch.error().message();
  ASSERT_TRUE(patch->Validate().ok());
  EXPECT_EQ(patch->vertex_count(), 17 * 17);
  ExpectWindingMatchesNormals(*patch);
  for (int i = 0; i < patch->vertex_count(); ++i) {
    const Eigen::Vector3d p = patch->positions[i].cast<double>();
    EXPECT_NEAR(sphere.Evaluate(p), 0.0, 1e-6);
    EXPECT_GT(p.z(), -0.2);  // the upper root, nearest z = 0
    EXPECT_MATRIX_NEAR(patch->normals[i].cast<double>(), (p - Eigen::Vector3d(0, 0, -1)).normalized(), 1e-5);
  }
  // Too wide: points with no real root.
  const Result<TriangleMesh> too_wide = MakeQuadricPatch(sphere.matrix(), 3.0, 3.0, 8);
  ASSERT_FALSE(too_wide.ok());
  EXPECT_EQ(too_wide.error().code(), ErrorCode::kNoSolution);
  // A plane z = 0.1 (linear in z).
  Eigen::Matrix4d plane = Eigen::Matrix4d::Zero();
  plane(2, 3) = plane(3, 2) = 0.5;
  plane(3, 3) = -0.1;
  const Result<TriangleMesh> flat = MakeQuadricPatch(plane, 1.0, 1.0, 2);
  ASSERT_TRUE(flat.ok());
  for (const Eigen::Vector3f& p : flat->positions) EXPECT_NEAR(p.z(), 0.1, 1e-6);
}

TEST(MeshTest, ValidateNamesTheProblem) {
  TriangleMesh mesh = MakeBox(Eigen::Vector3d(1, 1, 1));
  mesh.triangles[3] = Eigen::Vector3i(0, 1, 99);
  Status s = mesh.Validate();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message().find("triangle 3"), std::string::npos) << s.error().message();
  mesh = MakeBox(Eigen::Vector3d(1, 1, 1));
  mesh.normals[5] *= 2.0f;
  s = mesh.Validate();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message().find("vertex 5"), std::string::npos) << s.error().message();
  mesh = MakeBox(Eigen::Vector3d(1, 1, 1));
  mesh.uvs.pop_back();
  EXPECT_FALSE(mesh.Validate().ok());
  mesh = MakeBox(Eigen::Vector3d(1, 1, 1));
  mesh.positions[2].x() = std::nanf("");
  s = mesh.Validate();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message().find("vertex 2"), std::string::npos);
}

TEST(MeshTest, AppendMovesTheOtherMesh) {
  TriangleMesh mesh = MakeBox(Eigen::Vector3d(1, 1, 1));
  const Rigid3 this_from_other(RotationFromRollPitchYaw(0, 0, kPi / 2), Eigen::Vector3d(5, 0, 0));
  mesh.Append(MakeBox(Eigen::Vector3d(2, 1, 1)), this_from_other);
  ASSERT_TRUE(mesh.Validate().ok());
  EXPECT_EQ(mesh.vertex_count(), 48);
  EXPECT_EQ(mesh.triangle_count(), 24);
  EXPECT_NEAR(mesh.Area(), 6.0 + 10.0, 1e-5);
  const Eigen::AlignedBox3d bounds = mesh.Bounds();
  // The 2 m edge now lies along y.
  EXPECT_MATRIX_NEAR(bounds.max(), Eigen::Vector3d(5.5, 1.0, 0.5), 1e-5);
  EXPECT_NEAR(Integrate(mesh).volume, 1.0 + 2.0, 1e-5);
}

TEST(MeshTest, ClosedMeshesAreTold) {
  // Closed: with their vertices split at creases (flat normals, caps apart from the side) and unions.
  EXPECT_TRUE(MakeBox(Eigen::Vector3d(1, 2, 3)).IsClosed());
  EXPECT_TRUE(MakeCylinder(0.1, 0.5, 16, true).IsClosed());
  EXPECT_TRUE(MakeSphere(0.3, 12).IsClosed());
  TriangleMesh two = MakeBox(Eigen::Vector3d(1, 1, 1));
  two.Append(MakeBox(Eigen::Vector3d(1, 1, 1)), Rigid3::Translation(Eigen::Vector3d(0.5, 0.0, 0.0)));
  EXPECT_TRUE(two.IsClosed());
  // Not closed: a sheet, a tube without caps, a box with a hole, a flipped triangle, nothing.
  EXPECT_FALSE(MakePlane(1.0, 1.0, 2, 2).IsClosed());
  EXPECT_FALSE(MakeCylinder(0.1, 0.5, 16, false).IsClosed());
  TriangleMesh holed = MakeBox(Eigen::Vector3d(1, 1, 1));
  holed.triangles.pop_back();
  EXPECT_FALSE(holed.IsClosed());
  TriangleMesh flipped = MakeBox(Eigen::Vector3d(1, 1, 1));
  std::swap(flipped.triangles[3][0], flipped.triangles[3][1]);
  EXPECT_FALSE(flipped.IsClosed());
  EXPECT_FALSE(TriangleMesh().IsClosed());
}

TEST(MeshTest, LoadObjAndStl) {
  const std::string dir = testing::TempDir();
  const std::string obj = dir + "/tetra.obj";
  {
    std::ofstream out(obj);
    out << "# a tetrahedron in millimetres\n"
           "v 0 0 0\nv 100 0 0\nv 0 100 0\nv 0 0 100\n"
           "vt 0 0\nvt 1 0\nvt 0 1\n"
           "f 1/1 3/3 2/2\nf 1/1 2/2 4/3\nf 1/1 4/3 3/3\nf 2/2 3/3 4/3\n";
  }
  const Result<TriangleMesh> tetra = LoadMesh(obj, 0.001);
  ASSERT_TRUE(tetra.ok()) << tetra.error().message();
  ASSERT_TRUE(tetra->Validate().ok());
  EXPECT_EQ(tetra->triangle_count(), 4);
  const double expected_area = 3 * 0.5 * 0.1 * 0.1 + 0.5 * std::sqrt(3.0) * std::pow(0.1 * std::sqrt(2.0), 2) / 2.0;
  EXPECT_NEAR(tetra->Area(), expected_area, 1e-6);
  EXPECT_NEAR(Integrate(*tetra).volume, 0.1 * 0.1 * 0.1 / 6.0, 1e-8);
  EXPECT_MATRIX_NEAR(tetra->Bounds().max(), Eigen::Vector3d(0.1, 0.1, 0.1), 1e-6);

  const std::string stl = dir + "/square.stl";
  {
    std::ofstream out(stl);
    out << "solid square\n"
           " facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 2 0 0\n   vertex 2 2 0\n  endloop\n "
           "endfacet\n"
           " facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 2 2 0\n   vertex 0 2 0\n  endloop\n "
           "endfacet\n"
           "endsolid square\n";
  }
  const Result<TriangleMesh> square = LoadMesh(stl);
  ASSERT_TRUE(square.ok()) << square.error().message();
  EXPECT_EQ(square->triangle_count(), 2);
  EXPECT_NEAR(square->Area(), 4.0, 1e-6);
  for (const Eigen::Vector3f& n : square->normals) EXPECT_MATRIX_NEAR(n, Eigen::Vector3f::UnitZ(), 1e-5);
  for (const Eigen::Vector2f& uv : square->uvs) EXPECT_EQ(uv, Eigen::Vector2f::Zero());

  const Result<TriangleMesh> missing = LoadMesh(dir + "/nothing.obj");
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.error().code(), ErrorCode::kNotFound);
  EXPECT_NE(missing.error().message().find("nothing.obj"), std::string::npos);

  const std::string bad = dir + "/bad.stl";
  std::ofstream(bad) << "this is not a mesh\n";
  const Result<TriangleMesh> garbage = LoadMesh(bad);
  ASSERT_FALSE(garbage.ok());
  EXPECT_NE(garbage.error().message().find("bad.stl"), std::string::npos);
}

}  // namespace
}  // namespace presight::model
