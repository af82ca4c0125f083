// The occlusion cut's geometry (occluder_cut.h): planar faces of meshes, the region a face hides from a
// camera, and cutting a mesh away inside it without T-junctions.
#include "presight/render/occluder_cut.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <map>
#include <numbers>
#include <tuple>
#include <vector>

#include "presight/model/mesh.h"

namespace presight::render {
namespace {

// A pinhole camera at `eye` looking at `target`, world z up (image down is towards -z).
RenderCamera LookingAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  RenderCamera camera;
  camera.model.width = 640;
  camera.model.height = 480;
  camera.model.fx = camera.model.fy = 500.0;
  camera.model.cx = 319.5;
  camera.model.cy = 239.5;
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  camera.world_from_camera = Rigid3(r, eye);
  camera.near_plane = 0.05;
  camera.far_plane = 30.0;
  return camera;
}

// A table top 1 m x 0.6 m at 0.75 m, seen from above, and the floor under it.
const std::vector<Eigen::Vector3d> kTableTop = {
    {-0.5, -0.3, 0.75}, {0.5, -0.3, 0.75}, {0.5, 0.3, 0.75}, {-0.5, 0.3, 0.75}};
const RenderCamera kCamera = LookingAt({0.4, -1.6, 1.9}, {0.0, 0.0, 0.4});

Eigen::Vector2d ImageOf(const RenderCamera& camera, const Eigen::Vector3d& world) {
  const Eigen::Vector3d q = camera.world_from_camera.Inverse() * world;
  return {camera.model.fx * q.x() / q.z() + camera.model.cx, camera.model.fy * q.y() / q.z() + camera.model.cy};
}

// Where the ray through image point `pixel` meets the plane z = height.
Eigen::Vector3d OnPlane(const RenderCamera& camera, const Eigen::Vector2d& pixel, double height) {
  const Eigen::Vector3d in_camera((pixel.x() - camera.model.cx) / camera.model.fx,
                                  (pixel.y() - camera.model.cy) / camera.model.fy, 1.0);
  const Eigen::Vector3d direction = camera.world_from_camera.RotationMatrix() * in_camera;
  const Eigen::Vector3d eye = camera.world_from_camera.translation();
  return eye + ((height - eye.z()) / direction.z()) * direction;
}

// The floor: 4 m x 4 m in 8 x 8 squares at z = 0, its uv an affine function of the position.
Eigen::Vector2f FloorUv(const Eigen::Vector3f& p) {
  return {0.1f * p.x() + 0.5f, 0.2f * p.y() + 0.3f};
}

std::vector<CutVertex> Floor() {
  const model::TriangleMesh plane = model::MakePlane(4.0, 4.0, 8, 8);
  std::vector<CutVertex> triangles;
  for (const Eigen::Vector3i& t : plane.triangles) {
    for (int k = 0; k < 3; ++k) {
      CutVertex v;
      v.position = plane.positions[t[k]];
      v.normal = plane.normals[t[k]];
      v.uv = FloorUv(v.position);
      triangles.push_back(v);
    }
  }
  return triangles;
}

double Area(const CutVertex* t) {
  return 0.5 * (t[1].position - t[0].position).cross(t[2].position - t[0].position).cast<double>().norm();
}

TEST(FindPlanarFaces, FindsTheSidesOfABoxAndTheCapsOfACylinder) {
  const std::vector<PlanarFace> box = FindPlanarFaces(model::MakeBox({0.6, 1.2, 0.04}), 0.0);
  EXPECT_EQ(box.size(), 6u);
  const std::vector<PlanarFace> large = FindPlanarFaces(model::MakeBox({0.6, 1.2, 0.04}), 0.1);
  ASSERT_EQ(large.size(), 2u);
  for (const PlanarFace& face : large) {
    EXPECT_NEAR(face.area, 0.72, 1e-6);
    EXPECT_EQ(face.outline.size(), 4u);
    EXPECT_NEAR(std::abs(face.normal.z()), 1.0, 1e-9);
    // Outward: the top face's normal points up.
    EXPECT_GT(face.normal.z() * face.outline[0].z(), 0.0);
  }
  const std::vector<PlanarFace> caps = FindPlanarFaces(model::MakeCylinder(0.2, 0.5, 32), 0.05);
  ASSERT_EQ(caps.size(), 2u);
  for (const PlanarFace& cap : caps) {
    EXPECT_EQ(cap.outline.size(), 32u);
    EXPECT_NEAR(cap.area, 16 * 0.04 * std::sin(2 * std::numbers::pi / 32), 1e-6);
  }
  // The floor's 128 triangles are one face.
  const std::vector<PlanarFace> floor = FindPlanarFaces(model::MakePlane(4.0, 4.0, 8, 8), 1.0);
  ASSERT_EQ(floor.size(), 1u);
  EXPECT_NEAR(floor[0].area, 16.0, 1e-6);
}

TEST(HiddenRegion, HoldsWhatLiesBehindTheFaceMoreThanTheMarginInside) {
  const std::optional<HiddenRegion> region = HiddenRegion::Behind(kTableTop, Eigen::Vector3d::UnitZ(), kCamera);
  ASSERT_TRUE(region.has_value());
  EXPECT_GT(region->image_area(), 0.05 * 640 * 480);
  // On the floor, straight behind the face's centre; not the centre itself, nor a point in front of it.
  const Eigen::Vector3d eye = kCamera.world_from_camera.translation();
  const Eigen::Vector3d centre(0.0, 0.0, 0.75);
  EXPECT_TRUE(region->Contains(eye + (eye.z() / (eye.z() - 0.75)) * (centre - eye)));
  EXPECT_FALSE(region->Contains(centre));
  EXPECT_FALSE(region->Contains(centre + Eigen::Vector3d(0.0, 0.0, 0.1)));
  // Beside the table on the floor.
  EXPECT_FALSE(region->Contains({2.0, 0.0, 0.0}));
  // Behind the face's front edge, 1 pixel inside its image: outside the region (margin 2 pixels); 3 pixels
  // inside: in it.
  const Eigen::Vector2d a = ImageOf(kCamera, kTableTop[0]), b = ImageOf(kCamera, kTableTop[1]);
  const Eigen::Vector2d inward = Eigen::Vector2d(-(b - a).y(), (b - a).x()).normalized();
  const Eigen::Vector2d middle = 0.5 * (a + b);
  const Eigen::Vector2d towards_centre = ImageOf(kCamera, centre) - middle;
  const Eigen::Vector2d in = inward.dot(towards_centre) > 0.0 ? inward : Eigen::Vector2d(-inward);
  EXPECT_FALSE(region->Contains(OnPlane(kCamera, middle + 1.0 * in, 0.0)));
  EXPECT_TRUE(region->Contains(OnPlane(kCamera, middle + 3.0 * in, 0.0)));
  // Right under the face by less than the depth margin (1 mm): not hidden.
  EXPECT_FALSE(region->Contains(OnPlane(kCamera, ImageOf(kCamera, centre), 0.7495)));
  EXPECT_TRUE(region->Contains(OnPlane(kCamera, ImageOf(kCamera, centre), 0.748)));
  // A box's corners: just under the table's far half, hidden; reaching out beside it, not.
  std::array<Eigen::Vector3d, 8> corners;
  for (int c = 0; c < 8; ++c)
    corners[c] = Eigen::Vector3d((c & 1) ? 0.1 : -0.1, (c & 2) ? 0.2 : 0.0, (c & 4) ? 0.7 : 0.6);
  EXPECT_TRUE(region->ContainsAll(corners.data(), 8));
  EXPECT_TRUE(region->BeyondFace(corners.data(), 8));
  corners[7].x() = 3.0;
  EXPECT_FALSE(region->ContainsAll(corners.data(), 8));
  EXPECT_FALSE(region->MissesAll(corners.data(), 8));
  for (Eigen::Vector3d& c : corners) c.x() += 5.0;
  EXPECT_TRUE(region->MissesAll(corners.data(), 8));
}

TEST(HiddenRegion, NoneForAFaceTurnedAwayCutByTheNearPlaneOrTooSmall) {
  EXPECT_FALSE(HiddenRegion::Behind(kTableTop, -Eigen::Vector3d::UnitZ(), kCamera).has_value());
  // The camera just above the face's edge: a vertex in front of the near plane.
  const RenderCamera close = LookingAt({0.5, -0.3, 0.77}, {0.0, 0.0, 0.0});
  EXPECT_FALSE(HiddenRegion::Behind(kTableTop, Eigen::Vector3d::UnitZ(), close).has_value());
  // 2 mm across at 2 m: about half a pixel, nothing left inside a 2-pixel margin.
  const std::vector<Eigen::Vector3d> tiny = {{0.0, 0.0, 0.75}, {0.002, 0.0, 0.75}, {0.002, 0.002, 0.75}};
  EXPECT_FALSE(HiddenRegion::Behind(tiny, Eigen::Vector3d::UnitZ(), kCamera).has_value());
  EXPECT_FALSE(HiddenRegion::Behind({kTableTop[0], kTableTop[1]}, Eigen::Vector3d::UnitZ(), kCamera).has_value());
}

TEST(CutAway, KeepsWhatLiesOutsideTheRegionAsPiecesThatMeetEdgeToEdge) {
  // The scene moved off the axes (positions no longer round numbers, so that rounding shows).
  const Rigid3 moved(Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.3, -0.2, 1.0).normalized())),
                     Eigen::Vector3d(1.234, -0.567, 0.089));
  std::vector<Eigen::Vector3d> top;
  for (const Eigen::Vector3d& p : kTableTop) top.push_back(moved * p);
  RenderCamera camera = kCamera;
  camera.world_from_camera = moved * kCamera.world_from_camera;
  const std::optional<HiddenRegion> region =
      HiddenRegion::Behind(top, moved.RotationMatrix() * Eigen::Vector3d::UnitZ(), camera);
  ASSERT_TRUE(region.has_value());
  const Rigid3 back = moved.Inverse();
  std::vector<CutVertex> floor = Floor();
  for (CutVertex& v : floor) {
    v.position = (moved * v.position.cast<double>()).cast<float>();
    v.normal = (moved.RotationMatrix() * v.normal.cast<double>()).cast<float>();
  }
  // The floor's own frame, for the checks below.
  auto local = [&back](const Eigen::Vector3f& p) -> Eigen::Vector3f { return (back * p.cast<double>()).cast<float>(); };
  std::vector<CutVertex> out;
  CutScratch scratch;
  const CutResult result = CutAway(floor, *region, out, scratch);
  ASSERT_EQ(out.size() % 3, 0u);
  EXPECT_GT(result.triangles_cut, 0);
  EXPECT_GT(result.triangles_removed, 0);
  // The table's shadow from the camera: the top's 0.6 m^2 scaled by (1.9 / (1.9 - 0.75))^2, less the margins.
  EXPECT_GT(result.removed_area, 1.2);
  EXPECT_LT(result.removed_area, 0.6 * std::pow(1.9 / 1.15, 2));
  double kept = 0.0;
  for (std::size_t t = 0; t < out.size(); t += 3) {
    kept += Area(&out[t]);
    const Eigen::Vector3f n = (local(out[t + 1].position) - local(out[t].position))
                                  .cross(local(out[t + 2].position) - local(out[t].position));
    EXPECT_GE(n.z(), 0.0f) << "triangle " << t / 3 << " turned over";
    const Eigen::Vector3f centroid = (out[t].position + out[t + 1].position + out[t + 2].position) / 3.0f;
    if (Area(&out[t]) > 1e-9) {
      EXPECT_FALSE(region->Contains(centroid.cast<double>()));
    }
    for (int k = 0; k < 3; ++k) {
      EXPECT_LT((out[t + k].uv - FloorUv(local(out[t + k].position))).norm(), 1e-5f);
      EXPECT_NEAR(local(out[t + k].normal + out[t + k].position).z() - local(out[t + k].position).z(), 1.0f, 1e-5f);
    }
  }
  EXPECT_NEAR(kept + result.removed_area, 16.0, 1e-4);
  // Edge to edge: every directed edge inside the kept surface has its reverse in a neighbouring triangle, with
  // the same vertices to the bit; the edges without one lie on the floor's border or on a plane of the region.
  using Key = std::tuple<float, float, float, float, float, float>;
  std::map<Key, int> edges;
  auto key = [](const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
    return Key(a.x(), a.y(), a.z(), b.x(), b.y(), b.z());
  };
  for (std::size_t t = 0; t < out.size(); t += 3) {
    for (int k = 0; k < 3; ++k) ++edges[key(out[t + k].position, out[t + (k + 1) % 3].position)];
  }
  auto on_region_plane = [&](const Eigen::Vector3f& p) {
    for (const Eigen::Vector4d& plane : region->planes()) {
      if (std::abs(plane.head<3>().dot(p.cast<double>()) + plane[3]) < 1e-5) return true;
    }
    return false;
  };
  int open_edges = 0;
  for (const auto& [edge, count] : edges) {
    EXPECT_EQ(count, 1);
    const Eigen::Vector3f a(std::get<0>(edge), std::get<1>(edge), std::get<2>(edge));
    const Eigen::Vector3f b(std::get<3>(edge), std::get<4>(edge), std::get<5>(edge));
    if (edges.count(key(b, a)) != 0) continue;
    ++open_edges;
    const Eigen::Vector3f la = local(a), lb = local(b);
    const bool border = (std::abs(std::abs(la.x()) - 2.0f) < 1e-5f && std::abs(la.x() - lb.x()) < 1e-5f) ||
                        (std::abs(std::abs(la.y()) - 2.0f) < 1e-5f && std::abs(la.y() - lb.y()) < 1e-5f);
    EXPECT_TRUE(border || (on_region_plane(a) && on_region_plane(b)))
        << "an open edge inside the floor from (" << a.transpose() << ") to (" << b.transpose() << ")";
  }
  EXPECT_GT(open_edges, 32);  // the border's and the hole's
}

TEST(CutAway, LeavesWhatTheRegionMissesAsItIsAndDropsWhatItHolds) {
  const std::optional<HiddenRegion> region = HiddenRegion::Behind(kTableTop, Eigen::Vector3d::UnitZ(), kCamera);
  ASSERT_TRUE(region.has_value());
  std::vector<CutVertex> far_away = Floor();
  for (CutVertex& v : far_away) v.position.x() += 10.0f;
  std::vector<CutVertex> out;
  CutScratch scratch;
  const CutResult missed = CutAway(far_away, *region, out, scratch);
  EXPECT_EQ(missed.triangles_cut, 0);
  EXPECT_EQ(missed.removed_area, 0.0);
  ASSERT_EQ(out.size(), far_away.size());
  for (std::size_t i = 0; i < out.size(); ++i) {
    EXPECT_EQ(out[i].position, far_away[i].position);
    EXPECT_EQ(out[i].uv, far_away[i].uv);
  }
  // A small triangle on the floor in the table's shadow (beyond the table from the camera).
  std::vector<CutVertex> under(3);
  under[0].position = Eigen::Vector3f(-0.05f, 0.75f, 0.0f);
  under[1].position = Eigen::Vector3f(0.05f, 0.75f, 0.0f);
  under[2].position = Eigen::Vector3f(0.0f, 0.85f, 0.0f);
  out.clear();
  const CutResult held = CutAway(under, *region, out, scratch);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(held.triangles_removed, 1);
  EXPECT_NEAR(held.removed_area, 0.005, 1e-6);
}

}  // namespace
}  // namespace presight::render
