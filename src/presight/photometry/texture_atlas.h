// TextureAtlas: one texture that holds a texel for every point of every surface of a model.
//
// The texture memory of the predictive display keeps what the cameras have seen of each surface, also
// when a surface is hidden in the latest image. It needs a parameterization in which no two surface
// points share a texel: the meshes' own texture coordinates tile and repeat, so the atlas lays every
// triangle out flat on its own chart (an isometric copy of the triangle, edge v0-v1 along u), packs the
// charts in shelves into one width x height atlas, and keeps `gutter` texels around each chart so that
// bilinear and mipmapped lookups never bleed between charts. Triangles with an edge longer than
// `max_edge` are first split into four at their midpoints (recursively), so that charts stay small and
// a renderer can skip triangles outside a camera's view.
//
// Each part has its own texel size [m per texel], typically matched to the resolution at which the
// cameras see it (TexelSizeForDistance), or a texel size per chart (AtlasPart::texel_size_at, taken at
// the chart's centroid: a large part such as a floor gets fine texels near the cameras and coarse ones
// far away); when the charts do not fit in max_size x max_size, every
// texel size is scaled up by the same factor until they do, and `scale` reports it.
//
// The result is a mesh per part with unshared vertices (three per triangle, positions and normals in the
// part frame as in the source mesh) whose texture coordinates are atlas coordinates in [0, 1]
// (u to the right, v down: texel (x, y) covers u in [x, x+1)/width, v in [y, y+1)/height).
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <vector>

#include "presight/model/mesh.h"
#include "presight/util/status.h"

namespace presight::photometry {

struct AtlasPart {
  int part_id = 0;
  std::shared_ptr<const model::TriangleMesh> mesh;
  double texel_size = 0.005;  // [m] along the surface, before scaling to fit
  // When set, the texel size [m] of each chart before scaling: this function at the chart's centroid
  // (part frame); texel_size is then unused.
  std::function<double(const Eigen::Vector3d& point_in_part)> texel_size_at;
};

struct AtlasOptions {
  int max_size = 4096;    // the atlas is at most max_size x max_size texels
  int gutter = 2;         // free texels around each chart
  double max_edge = 0.5;  // [m] triangles are split until no edge is longer
};

struct AtlasPartLayout {
  int part_id = 0;
  double texel_size = 0.0;                          // [m], after scaling (the finest chart's)
  std::shared_ptr<const model::TriangleMesh> mesh;  // atlas coordinates in uvs
  // For each triangle of `mesh`, the triangle of the source mesh it comes from.
  std::vector<int> source_triangle;
  // For each vertex of `mesh`, the source mesh's own texture coordinates there (interpolated where a
  // triangle was split), for looking up the part's material texture.
  std::vector<Eigen::Vector2f> source_uvs;
};

struct TextureAtlas {
  int width = 0;
  int height = 0;
  double scale = 1.0;  // texel sizes were multiplied by this to fit
  int gutter = 0;      // AtlasOptions::gutter: at least 2 gutter + 1 free texels lie between two charts
  std::vector<AtlasPartLayout> parts;
  std::map<int, int> index_of_part;  // part_id -> index into parts

  const AtlasPartLayout* Find(int part_id) const;
  // Texels covered by charts (without gutters) over width * height.
  double occupancy = 0.0;
};

// Lays out the atlas. Errors (kInvalidArgument): a part without a mesh, an invalid mesh, a texel size
// that is not finite and > 0 (also from texel_size_at), duplicate part ids; (kOutOfRange) when even a single chart
// cannot fit.
Result<TextureAtlas> BuildTextureAtlas(const std::vector<AtlasPart>& parts, const AtlasOptions& options = {});

// The texel size [m] that matches a camera of focal length `focal_px` [px] seeing a surface at
// `distance` [m] head on: one texel per pixel.
double TexelSizeForDistance(double distance, double focal_px);

}  // namespace presight::photometry
