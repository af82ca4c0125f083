#include "presight/render/occluder_cut.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <utility>

namespace presight::render {
namespace {

using Vertex = CutScratch::Vertex;

double Cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// The convex hull of `points`, counter-clockwise with x right and y up (Andrew's monotone chain), as indices
// into `points`; collinear points left out.
std::vector<int> ConvexHull(const std::vector<Eigen::Vector2d>& points) {
  std::vector<int> order(points.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(), [&points](int a, int b) {
    return points[a].x() < points[b].x() || (points[a].x() == points[b].x() && points[a].y() < points[b].y());
  });
  if (order.size() < 3) return order;
  std::vector<int> hull;
  for (int pass = 0; pass < 2; ++pass) {
    const std::size_t start = hull.size();
    for (const int i : order) {
      while (hull.size() >= start + 2 && Cross2(points[hull[hull.size() - 1]] - points[hull[hull.size() - 2]],
                                                points[i] - points[hull[hull.size() - 2]]) <= 0.0) {
        hull.pop_back();
      }
      hull.push_back(i);
    }
    hull.pop_back();  // the last point of each chain is the first of the other
    std::reverse(order.begin(), order.end());
  }
  return hull;
}

double SignedArea(const std::vector<Eigen::Vector2d>& polygon) {
  double twice = 0.0;
  for (std::size_t i = 0; i < polygon.size(); ++i) twice += Cross2(polygon[i], polygon[(i + 1) % polygon.size()]);
  return 0.5 * twice;
}

// Keeps the part of a convex polygon where distance(q) >= 0 (Sutherland-Hodgman, one half-plane).
template <typename Distance>
std::vector<Eigen::Vector2d> ClipHalfPlane(const std::vector<Eigen::Vector2d>& polygon, Distance distance) {
  std::vector<Eigen::Vector2d> kept;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const Eigen::Vector2d& a = polygon[i];
    const Eigen::Vector2d& b = polygon[(i + 1) % polygon.size()];
    const double da = distance(a), db = distance(b);
    if (da >= 0.0) kept.push_back(a);
    if ((da > 0.0 && db < 0.0) || (da < 0.0 && db > 0.0)) kept.push_back(a + (da / (da - db)) * (b - a));
  }
  return kept;
}

double Evaluate(const Eigen::Vector4d& plane, const Eigen::Vector3d& p) {
  return plane.head<3>().dot(p) + plane[3];
}

bool LexicographicallyLess(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  if (a.x() != b.x()) return a.x() < b.x();
  if (a.y() != b.y()) return a.y() < b.y();
  return a.z() < b.z();
}

// Where the plane crosses the edge (a, b), da and db of opposite signs: interpolated from the endpoint that
// comes first in lexicographic order, so that the two triangles sharing an edge get the same bits.
Vertex Crossing(const Vertex& a, double da, const Vertex& b, double db) {
  const bool swap = LexicographicallyLess(b.position, a.position);
  const Vertex& from = swap ? b : a;
  const Vertex& to = swap ? a : b;
  const double d_from = swap ? db : da;
  const double d_to = swap ? da : db;
  const double t = d_from / (d_from - d_to);
  return {from.position + t * (to.position - from.position), from.normal + t * (to.normal - from.normal),
          from.uv + t * (to.uv - from.uv)};
}

Vertex FromCut(const CutVertex& v) {
  return {v.position.cast<double>(), v.normal.cast<double>(), v.uv.cast<double>()};
}

CutVertex ToCut(const Vertex& v) {
  CutVertex out;
  out.position = v.position.cast<float>();
  const double length = v.normal.norm();
  out.normal = (length > 0.0 ? Eigen::Vector3d(v.normal / length) : Eigen::Vector3d::UnitZ()).cast<float>();
  out.uv = v.uv.cast<float>();
  return out;
}

double PolygonArea(const std::vector<Vertex>& vertices, int begin, int end) {
  Eigen::Vector3d twice = Eigen::Vector3d::Zero();
  for (int i = begin + 1; i + 1 < end; ++i) {
    twice +=
        (vertices[i].position - vertices[begin].position).cross(vertices[i + 1].position - vertices[begin].position);
  }
  return 0.5 * twice.norm();
}

}  // namespace

std::vector<PlanarFace> FindPlanarFaces(const model::TriangleMesh& mesh, double min_area) {
  struct Group {
    Eigen::Vector3d normal;
    double offset = 0.0;
    double area = 0.0;
    std::vector<int> triangles;
  };
  const double size = std::max(1.0, mesh.Bounds().diagonal().norm());
  std::vector<Group> groups;
  for (int t = 0; t < mesh.triangle_count(); ++t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    const Eigen::Vector3d p0 = mesh.positions[tri[0]].cast<double>();
    const Eigen::Vector3d cross =
        (mesh.positions[tri[1]].cast<double>() - p0).cross(mesh.positions[tri[2]].cast<double>() - p0);
    const double twice_area = cross.norm();
    if (!(twice_area > 0.0)) continue;
    const Eigen::Vector3d normal = cross / twice_area;
    const double offset = normal.dot(p0);
    auto group = std::find_if(groups.begin(), groups.end(), [&](const Group& g) {
      return g.normal.dot(normal) > 1.0 - 1e-6 && std::abs(g.offset - offset) < 1e-7 * size;
    });
    if (group == groups.end()) {
      groups.push_back({normal, offset, 0.0, {}});
      group = groups.end() - 1;
    }
    group->area += 0.5 * twice_area;
    group->triangles.push_back(t);
  }
  std::vector<PlanarFace> faces;
  for (const Group& g : groups) {
    if (g.area < min_area) continue;
    // The group's vertices in a frame of its plane.
    const Eigen::Vector3d u = g.normal.unitOrthogonal();
    const Eigen::Vector3d v = g.normal.cross(u);
    std::vector<Eigen::Vector3d> points;
    std::vector<Eigen::Vector2d> in_plane;
    for (const int t : g.triangles) {
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d p = mesh.positions[mesh.triangles[t][k]].cast<double>();
        points.push_back(p);
        in_plane.emplace_back(u.dot(p), v.dot(p));
      }
    }
    const std::vector<int> hull = ConvexHull(in_plane);
    std::vector<Eigen::Vector2d> hull_points;
    for (const int i : hull) hull_points.push_back(in_plane[i]);
    if (hull.size() < 3 || std::abs(SignedArea(hull_points) - g.area) > 1e-5 * g.area) continue;
    PlanarFace face;
    for (const int i : hull) face.outline.push_back(points[i]);
    face.normal = g.normal;
    face.area = g.area;
    faces.push_back(std::move(face));
  }
  return faces;
}

std::optional<HiddenRegion> HiddenRegion::Behind(const std::vector<Eigen::Vector3d>& outline,
                                                 const Eigen::Vector3d& normal, const RenderCamera& camera,
                                                 double margin_px, double depth_margin) {
  if (outline.size() < 3 || !(normal.norm() > 0.0)) return std::nullopt;
  const Eigen::Vector3d n = normal.normalized();
  const Eigen::Vector3d centre = camera.world_from_camera.translation();
  // Facing the camera, by more than a grazing millionth of the distance.
  if (!(n.dot(centre - outline[0]) > 1e-6 * (centre - outline[0]).norm())) return std::nullopt;
  const Rigid3 camera_from_world = camera.world_from_camera.Inverse();
  const CameraModel& model = camera.model;
  std::vector<Eigen::Vector2d> image;
  for (const Eigen::Vector3d& p : outline) {
    const Eigen::Vector3d q = camera_from_world * p;
    if (!(q.z() > camera.near_plane) || !(q.z() < camera.far_plane)) return std::nullopt;
    image.push_back(model.NormalizedToPixel(q.head<2>() / q.z()));
  }
  const std::vector<int> hull = ConvexHull(image);
  if (hull.size() < 3) return std::nullopt;
  std::vector<Eigen::Vector2d> outline_image;
  for (const int i : hull) outline_image.push_back(image[i]);
  // Shrunk: inside every edge's line by margin_px (counter-clockwise: the inside is to the left).
  std::vector<Eigen::Vector2d> shrunk = outline_image;
  for (std::size_t i = 0; i < outline_image.size() && shrunk.size() >= 3; ++i) {
    const Eigen::Vector2d a = outline_image[i];
    const Eigen::Vector2d edge = outline_image[(i + 1) % outline_image.size()] - a;
    const double length = edge.norm();
    if (!(length > 0.0)) continue;
    shrunk = ClipHalfPlane(shrunk, [&](const Eigen::Vector2d& q) { return Cross2(edge, q - a) / length - margin_px; });
  }
  if (shrunk.size() < 3) return std::nullopt;
  HiddenRegion region;
  region.image_area_ = SignedArea(shrunk);
  if (!(region.image_area_ > 1.0)) return std::nullopt;
  // Beyond the face's plane by depth_margin: n . (o - p) > depth_margin.
  region.planes_.emplace_back(-n.x(), -n.y(), -n.z(), n.dot(outline[0]) - depth_margin);
  // One plane through the camera centre per edge of the shrunk image: a u + b v + c > 0 inside the edge's
  // line is, for a camera point q with q.z > 0, (a fx, b fy, a cx + b cy + c) . q > 0.
  const Eigen::Matrix3d world_from_camera = camera.world_from_camera.RotationMatrix();
  for (std::size_t i = 0; i < shrunk.size(); ++i) {
    const Eigen::Vector2d& s = shrunk[i];
    const Eigen::Vector2d edge = shrunk[(i + 1) % shrunk.size()] - s;
    if (!(edge.norm() > 1e-9)) continue;
    const double a = -edge.y(), b = edge.x();
    const double c = -(a * s.x() + b * s.y());
    const Eigen::Vector3d in_camera(a * model.fx, b * model.fy, a * model.cx + b * model.cy + c);
    const Eigen::Vector3d in_world = (world_from_camera * in_camera).normalized();
    region.planes_.emplace_back(in_world.x(), in_world.y(), in_world.z(), -in_world.dot(centre));
  }
  return region;
}

bool HiddenRegion::Contains(const Eigen::Vector3d& point) const {
  for (const Eigen::Vector4d& plane : planes_) {
    if (!(Evaluate(plane, point) > 0.0)) return false;
  }
  return true;
}

bool HiddenRegion::ContainsAll(const Eigen::Vector3d* points, int count) const {
  for (int i = 0; i < count; ++i) {
    if (!Contains(points[i])) return false;
  }
  return true;
}

bool HiddenRegion::BeyondFace(const Eigen::Vector3d* points, int count) const {
  for (int i = 0; i < count; ++i) {
    if (!(Evaluate(planes_[0], points[i]) > 0.0)) return false;
  }
  return true;
}

bool HiddenRegion::MissesAll(const Eigen::Vector3d* points, int count) const {
  for (const Eigen::Vector4d& plane : planes_) {
    bool all_outside = true;
    for (int i = 0; i < count && all_outside; ++i) all_outside = Evaluate(plane, points[i]) < 0.0;
    if (all_outside) return true;
  }
  return false;
}

CutResult CutAway(const std::vector<CutVertex>& triangles, const HiddenRegion& region, std::vector<CutVertex>& out,
                  CutScratch& scratch) {
  CutResult result;
  const std::vector<Eigen::Vector4d>& planes = region.planes();
  // A mesh no triangle of which can meet the region (each lies outside one of the planes) is left as it is; any
  // other is cut wherever a plane crosses it.
  bool may_meet = false;
  for (std::size_t t = 0; t + 2 < triangles.size() && !may_meet; t += 3) {
    bool outside = false;
    for (std::size_t p = 0; p < planes.size() && !outside; ++p) {
      outside = true;
      for (int k = 0; k < 3 && outside; ++k)
        outside = Evaluate(planes[p], triangles[t + k].position.cast<double>()) < 0.0;
    }
    may_meet = !outside;
  }
  if (!may_meet) {
    out.insert(out.end(), triangles.begin(), triangles.end());
    return result;
  }
  for (std::size_t t = 0; t + 2 < triangles.size(); t += 3) {
    // Untouched: no plane crosses the triangle (it lies wholly inside the region, or outside it).
    bool crossed = false;
    bool inside = true;
    for (const Eigen::Vector4d& plane : planes) {
      double low = 0.0, high = 0.0;
      for (int k = 0; k < 3; ++k) {
        const double d = Evaluate(plane, triangles[t + k].position.cast<double>());
        low = k == 0 ? d : std::min(low, d);
        high = k == 0 ? d : std::max(high, d);
      }
      crossed |= low < 0.0 && high > 0.0;
      inside &= low >= 0.0 && high > 0.0;
    }
    if (!crossed) {
      if (inside) {
        ++result.triangles_removed;
        const Eigen::Vector3f& p0 = triangles[t].position;
        result.removed_area +=
            0.5 * (triangles[t + 1].position - p0).cross(triangles[t + 2].position - p0).cast<double>().norm();
      } else {
        out.insert(out.end(), triangles.begin() + static_cast<std::ptrdiff_t>(t),
                   triangles.begin() + static_cast<std::ptrdiff_t>(t) + 3);
      }
      continue;
    }
    ++result.triangles_cut;
    // Split by every plane that crosses a piece: the pieces never straddle a plane afterwards.
    scratch.pieces.clear();
    scratch.piece_start.assign({0, 3});
    for (int k = 0; k < 3; ++k) scratch.pieces.push_back(FromCut(triangles[t + k]));
    for (const Eigen::Vector4d& plane : planes) {
      scratch.next.clear();
      scratch.next_start.assign({0});
      for (std::size_t piece = 0; piece + 1 < scratch.piece_start.size(); ++piece) {
        const int begin = scratch.piece_start[piece], end = scratch.piece_start[piece + 1];
        bool above = false, below = false;
        for (int i = begin; i < end; ++i) {
          const double d = Evaluate(plane, scratch.pieces[i].position);
          above |= d > 0.0;
          below |= d < 0.0;
        }
        if (!(above && below)) {
          scratch.next.insert(scratch.next.end(), scratch.pieces.begin() + begin, scratch.pieces.begin() + end);
          scratch.next_start.push_back(static_cast<int>(scratch.next.size()));
          continue;
        }
        // Two pieces: d >= 0 (vertices on the plane go to both), then d <= 0.
        for (const double side : {1.0, -1.0}) {
          for (int i = begin; i < end; ++i) {
            const Vertex& a = scratch.pieces[i];
            const Vertex& b = scratch.pieces[i + 1 < end ? i + 1 : begin];
            const double da = side * Evaluate(plane, a.position);
            const double db = side * Evaluate(plane, b.position);
            if (da >= 0.0) scratch.next.push_back(a);
            if ((da > 0.0 && db < 0.0) || (da < 0.0 && db > 0.0)) scratch.next.push_back(Crossing(a, da, b, db));
          }
          scratch.next_start.push_back(static_cast<int>(scratch.next.size()));
        }
      }
      std::swap(scratch.pieces, scratch.next);
      std::swap(scratch.piece_start, scratch.next_start);
    }
    // Each piece lies on one side of every plane: inside the region when its centroid does.
    for (std::size_t piece = 0; piece + 1 < scratch.piece_start.size(); ++piece) {
      const int begin = scratch.piece_start[piece], end = scratch.piece_start[piece + 1];
      if (end - begin < 3) continue;
      Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
      for (int i = begin; i < end; ++i) centroid += scratch.pieces[i].position;
      centroid /= end - begin;
      if (region.Contains(centroid)) {
        result.removed_area += PolygonArea(scratch.pieces, begin, end);
        continue;
      }
      for (int i = begin + 1; i + 1 < end; ++i) {
        out.push_back(ToCut(scratch.pieces[begin]));
        out.push_back(ToCut(scratch.pieces[i]));
        out.push_back(ToCut(scratch.pieces[i + 1]));
      }
    }
  }
  return result;
}

}  // namespace presight::render
