#include "presight/photometry/texture_atlas.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <set>
#include <tuple>

#include "presight/util/text.h"

namespace presight::photometry {
namespace {

struct SubTriangle {
  Eigen::Vector3f p[3];
  Eigen::Vector3f n[3];
  Eigen::Vector2f uv[3];  // the source mesh's texture coordinates
  int source = 0;
};

// Splits a triangle at its edge midpoints until no edge is longer than max_edge (depth-limited).
void Subdivide(const SubTriangle& t, double max_edge, int depth, std::vector<SubTriangle>& out) {
  const double longest = std::max({(t.p[1] - t.p[0]).norm(), (t.p[2] - t.p[1]).norm(), (t.p[0] - t.p[2]).norm()});
  if (longest <= max_edge || depth >= 10) {
    out.push_back(t);
    return;
  }
  // The midpoint of an edge: position, normal and texture coordinates.
  auto mid = [&](int a, int b) {
    return std::make_tuple(Eigen::Vector3f(0.5f * (t.p[a] + t.p[b])), Eigen::Vector3f((t.n[a] + t.n[b]).normalized()),
                           Eigen::Vector2f(0.5f * (t.uv[a] + t.uv[b])));
  };
  const auto [p01, n01, t01] = mid(0, 1);
  const auto [p12, n12, t12] = mid(1, 2);
  const auto [p20, n20, t20] = mid(2, 0);
  const SubTriangle children[4] = {
      {{t.p[0], p01, p20}, {t.n[0], n01, n20}, {t.uv[0], t01, t20}, t.source},
      {{p01, t.p[1], p12}, {n01, t.n[1], n12}, {t01, t.uv[1], t12}, t.source},
      {{p20, p12, t.p[2]}, {n20, n12, t.n[2]}, {t20, t12, t.uv[2]}, t.source},
      {{p01, p12, p20}, {n01, n12, n20}, {t01, t12, t20}, t.source},
  };
  for (const SubTriangle& c : children) Subdivide(c, max_edge, depth + 1, out);
}

struct Chart {
  int part = 0;               // index into the input parts
  int triangle = 0;           // index into that part's subtriangles
  double texel_size = 0.0;    // [m], before scaling
  Eigen::Vector2d q[3];       // flat coordinates in texels, minimum at (0, 0)
  int width = 0, height = 0;  // with gutters
  int x = 0, y = 0;           // placement
};

// The triangle laid flat: v0 at the origin, v0-v1 along +x, v2 at positive y; in texels.
void LayFlat(const SubTriangle& t, double texel_size, Chart& chart, int gutter) {
  const Eigen::Vector3d p0 = t.p[0].cast<double>(), p1 = t.p[1].cast<double>(), p2 = t.p[2].cast<double>();
  const Eigen::Vector3d e0 = p1 - p0, e1 = p2 - p0;
  const double a = e0.norm();
  Eigen::Vector3d x_axis = a > 0.0 ? Eigen::Vector3d(e0 / a) : Eigen::Vector3d::UnitX();
  Eigen::Vector3d normal = e0.cross(e1);
  Eigen::Vector3d y_axis =
      normal.norm() > 0.0 ? Eigen::Vector3d(normal.normalized().cross(x_axis)) : Eigen::Vector3d::UnitY();
  Eigen::Vector2d q[3] = {Eigen::Vector2d::Zero(), Eigen::Vector2d(a, 0.0),
                          Eigen::Vector2d(e1.dot(x_axis), e1.dot(y_axis))};
  const double min_x = std::min(0.0, q[2].x());
  const double max_x = std::max(a, q[2].x());
  const double max_y = std::max(0.0, q[2].y());
  for (int i = 0; i < 3; ++i) {
    chart.q[i] = Eigen::Vector2d((q[i].x() - min_x) / texel_size + gutter, q[i].y() / texel_size + gutter);
  }
  chart.width = static_cast<int>(std::ceil((max_x - min_x) / texel_size)) + 2 * gutter + 1;
  chart.height = static_cast<int>(std::ceil(max_y / texel_size)) + 2 * gutter + 1;
}

// Shelf packing into a strip of `width`; returns the height used.
int PackShelves(std::vector<Chart>& charts, const std::vector<int>& order, int width) {
  int x = 0, y = 0, shelf_height = 0;
  for (int i : order) {
    Chart& c = charts[i];
    if (x + c.width > width) {
      y += shelf_height;
      x = 0;
      shelf_height = 0;
    }
    c.x = x;
    c.y = y;
    x += c.width;
    shelf_height = std::max(shelf_height, c.height);
  }
  return y + shelf_height;
}

}  // namespace

const AtlasPartLayout* TextureAtlas::Find(int part_id) const {
  const auto it = index_of_part.find(part_id);
  return it == index_of_part.end() ? nullptr : &parts[it->second];
}

double TexelSizeForDistance(double distance, double focal_px) {
  return distance / focal_px;
}

Result<TextureAtlas> BuildTextureAtlas(const std::vector<AtlasPart>& parts, const AtlasOptions& options) {
  if (options.max_size < 16 || options.gutter < 0 || !(options.max_edge > 0.0)) {
    return Error(ErrorCode::kInvalidArgument, "texture atlas: max_size >= 16, gutter >= 0 and max_edge > 0 required");
  }
  std::set<int> ids;
  std::vector<std::vector<SubTriangle>> subtriangles(parts.size());
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const AtlasPart& part = parts[i];
    if (!part.mesh) {
      return Error(ErrorCode::kInvalidArgument, StringPrintf("texture atlas: part %d has no mesh", part.part_id));
    }
    if (!std::isfinite(part.texel_size) || part.texel_size <= 0.0) {
      return Error(ErrorCode::kInvalidArgument, StringPrintf("texture atlas: part %d: texel size must be > 0, got %s",
                                                             part.part_id, FormatShortest(part.texel_size).c_str()));
    }
    if (!ids.insert(part.part_id).second) {
      return Error(ErrorCode::kInvalidArgument, StringPrintf("texture atlas: part id %d appears twice", part.part_id));
    }
    if (Status s = part.mesh->Validate(); !s.ok()) {
      return Error(ErrorCode::kInvalidArgument,
                   StringPrintf("texture atlas: part %d: %s", part.part_id, s.error().message().c_str()));
    }
    const model::TriangleMesh& mesh = *part.mesh;
    for (int t = 0; t < mesh.triangle_count(); ++t) {
      const Eigen::Vector3i& tri = mesh.triangles[t];
      SubTriangle s;
      for (int k = 0; k < 3; ++k) {
        s.p[k] = mesh.positions[tri[k]];
        s.n[k] = mesh.normals[tri[k]];
        s.uv[k] = mesh.uvs[tri[k]];
      }
      s.source = t;
      Subdivide(s, options.max_edge, 0, subtriangles[i]);
    }
  }

  std::vector<Chart> charts;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    for (std::size_t t = 0; t < subtriangles[i].size(); ++t) {
      Chart c;
      c.part = static_cast<int>(i);
      c.triangle = static_cast<int>(t);
      c.texel_size = parts[i].texel_size;
      if (parts[i].texel_size_at) {
        const SubTriangle& s = subtriangles[i][t];
        const Eigen::Vector3d centroid = ((s.p[0] + s.p[1] + s.p[2]) / 3.0f).cast<double>();
        c.texel_size = parts[i].texel_size_at(centroid);
        if (!std::isfinite(c.texel_size) || c.texel_size <= 0.0) {
          return Error(ErrorCode::kInvalidArgument,
                       StringPrintf("texture atlas: part %d: texel size at a chart must be > 0, got %s",
                                    parts[i].part_id, FormatShortest(c.texel_size).c_str()));
        }
      }
      charts.push_back(c);
    }
  }

  TextureAtlas atlas;
  double scale = 1.0;
  for (int attempt = 0;; ++attempt) {
    std::int64_t area = 0;
    int widest = 1;
    for (Chart& c : charts) {
      LayFlat(subtriangles[c.part][c.triangle], c.texel_size * scale, c, options.gutter);
      area += static_cast<std::int64_t>(c.width) * c.height;
      widest = std::max(widest, c.width);
    }
    if (widest > options.max_size) {
      if (attempt > 60) {
        return Error(ErrorCode::kOutOfRange, "texture atlas: a chart does not fit in the atlas at any scale");
      }
      scale *= 1.25;
      continue;
    }
    std::vector<int> order(charts.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return charts[a].height > charts[b].height; });
    int width =
        std::clamp(static_cast<int>(std::ceil(std::sqrt(1.15 * static_cast<double>(area)))), widest, options.max_size);
    int height = PackShelves(charts, order, width);
    if (height > options.max_size && width < options.max_size) {
      width = options.max_size;
      height = PackShelves(charts, order, width);
    }
    if (height <= options.max_size) {
      atlas.width = width;
      atlas.gutter = options.gutter;
      atlas.height = std::max(height, 1);
      atlas.occupancy = static_cast<double>(area) / (static_cast<double>(atlas.width) * atlas.height);
      break;
    }
    if (attempt > 60) return Error(ErrorCode::kOutOfRange, "texture atlas: the charts do not fit at any scale");
    scale *= 1.25;
  }
  atlas.scale = scale;

  // One mesh per part with three vertices per (sub)triangle.
  std::vector<model::TriangleMesh> meshes(parts.size());
  std::vector<std::vector<int>> sources(parts.size());
  std::vector<std::vector<Eigen::Vector2f>> source_uvs(parts.size());
  std::vector<double> finest(parts.size(), std::numeric_limits<double>::infinity());
  for (const Chart& c : charts) {
    finest[c.part] = std::min(finest[c.part], c.texel_size);
    const SubTriangle& s = subtriangles[c.part][c.triangle];
    model::TriangleMesh& mesh = meshes[c.part];
    const int base = mesh.vertex_count();
    for (int k = 0; k < 3; ++k) {
      mesh.positions.push_back(s.p[k]);
      mesh.normals.push_back(s.n[k]);
      source_uvs[c.part].push_back(s.uv[k]);
      mesh.uvs.emplace_back(static_cast<float>((c.x + c.q[k].x()) / atlas.width),
                            static_cast<float>((c.y + c.q[k].y()) / atlas.height));
    }
    mesh.triangles.emplace_back(base, base + 1, base + 2);
    sources[c.part].push_back(s.source);
  }
  for (std::size_t i = 0; i < parts.size(); ++i) {
    AtlasPartLayout layout;
    layout.part_id = parts[i].part_id;
    layout.texel_size = (std::isfinite(finest[i]) ? finest[i] : parts[i].texel_size) * scale;
    layout.mesh = std::make_shared<const model::TriangleMesh>(std::move(meshes[i]));
    layout.source_triangle = std::move(sources[i]);
    layout.source_uvs = std::move(source_uvs[i]);
    atlas.index_of_part[layout.part_id] = static_cast<int>(atlas.parts.size());
    atlas.parts.push_back(std::move(layout));
  }
  return atlas;
}

}  // namespace presight::photometry
