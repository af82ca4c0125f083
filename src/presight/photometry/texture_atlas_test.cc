#include "presight/photometry/texture_atlas.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace presight::photometry {
namespace {

std::shared_ptr<const model::TriangleMesh> Shared(model::TriangleMesh mesh) {
  return std::make_shared<const model::TriangleMesh>(std::move(mesh));
}

double TriangleArea2(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return 0.5 * std::abs((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
}

bool Inside(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  auto edge = [](const Eigen::Vector2d& u, const Eigen::Vector2d& v, const Eigen::Vector2d& q) {
    return (v - u).x() * (q - u).y() - (v - u).y() * (q - u).x();
  };
  const double d0 = edge(a, b, p), d1 = edge(b, c, p), d2 = edge(c, a, p);
  return (d0 >= 0 && d1 >= 0 && d2 >= 0) || (d0 <= 0 && d1 <= 0 && d2 <= 0);
}

std::vector<AtlasPart> BoxAndSphere() {
  return {{1, Shared(model::MakeBox(Eigen::Vector3d(0.4, 0.3, 0.2))), 0.004, nullptr},
          {2, Shared(model::MakeSphere(0.15, 16)), 0.002, nullptr}};
}

TEST(TextureAtlasTest, ChartsAreIsometricAndDoNotOverlap) {
  auto atlas = BuildTextureAtlas(BoxAndSphere());
  ASSERT_TRUE(atlas.ok()) << atlas.error().message();
  EXPECT_DOUBLE_EQ(atlas->scale, 1.0);
  std::vector<int> owner(static_cast<std::size_t>(atlas->width) * atlas->height, 0);
  int chart = 0;
  for (const AtlasPartLayout& part : atlas->parts) {
    const model::TriangleMesh& mesh = *part.mesh;
    ASSERT_TRUE(mesh.Validate().ok());
    ASSERT_EQ(part.source_triangle.size(), mesh.triangles.size());
    for (const Eigen::Vector3i& t : mesh.triangles) {
      ++chart;
      Eigen::Vector2d q[3];
      for (int k = 0; k < 3; ++k) {
        q[k] = Eigen::Vector2d(mesh.uvs[t[k]].x() * atlas->width, mesh.uvs[t[k]].y() * atlas->height);
        ASSERT_GE(q[k].x(), 0.0);
        ASSERT_LE(q[k].x(), atlas->width);
        ASSERT_GE(q[k].y(), 0.0);
        ASSERT_LE(q[k].y(), atlas->height);
      }
      // Isometric: the chart's area in texels times the texel area is the triangle's area.
      const Eigen::Vector3d p0 = mesh.positions[t[0]].cast<double>();
      const double area3 =
          0.5 * (mesh.positions[t[1]].cast<double>() - p0).cross(mesh.positions[t[2]].cast<double>() - p0).norm();
      EXPECT_NEAR(TriangleArea2(q[0], q[1], q[2]) * part.texel_size * part.texel_size, area3, 1e-3 * area3 + 1e-9);
      // Every texel centre inside the chart belongs to this chart alone.
      const int x0 = static_cast<int>(std::floor(std::min({q[0].x(), q[1].x(), q[2].x()})));
      const int x1 = static_cast<int>(std::ceil(std::max({q[0].x(), q[1].x(), q[2].x()})));
      const int y0 = static_cast<int>(std::floor(std::min({q[0].y(), q[1].y(), q[2].y()})));
      const int y1 = static_cast<int>(std::ceil(std::max({q[0].y(), q[1].y(), q[2].y()})));
      for (int y = std::max(y0, 0); y < std::min(y1, atlas->height); ++y) {
        for (int x = std::max(x0, 0); x < std::min(x1, atlas->width); ++x) {
          if (!Inside(Eigen::Vector2d(x + 0.5, y + 0.5), q[0], q[1], q[2])) continue;
          int& o = owner[static_cast<std::size_t>(y) * atlas->width + x];
          ASSERT_EQ(o, 0) << "texel (" << x << ", " << y << ") in two charts";
          o = chart;
        }
      }
    }
  }
  EXPECT_GT(atlas->occupancy, 0.3);
  EXPECT_LE(atlas->occupancy, 1.0);
  ASSERT_NE(atlas->Find(2), nullptr);
  EXPECT_EQ(atlas->Find(3), nullptr);
}

TEST(TextureAtlasTest, LongTrianglesAreSplit) {
  AtlasOptions options;
  options.max_edge = 0.25;
  auto atlas = BuildTextureAtlas({{7, Shared(model::MakePlane(2.0, 1.0)), 0.01, nullptr}}, options);
  ASSERT_TRUE(atlas.ok()) << atlas.error().message();
  const model::TriangleMesh& mesh = *atlas->parts[0].mesh;
  EXPECT_GT(mesh.triangle_count(), 2 * 16);
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_LE((mesh.positions[t[k]] - mesh.positions[t[(k + 1) % 3]]).norm(), 0.25 + 1e-6);
    }
  }
  EXPECT_NEAR(mesh.Area(), 2.0, 1e-5);
}

TEST(TextureAtlasTest, ScalesTexelsUpWhenTheAtlasIsTooSmall) {
  AtlasOptions options;
  options.max_size = 256;
  auto atlas = BuildTextureAtlas(BoxAndSphere(), options);
  ASSERT_TRUE(atlas.ok()) << atlas.error().message();
  EXPECT_GT(atlas->scale, 1.0);
  EXPECT_LE(atlas->width, 256);
  EXPECT_LE(atlas->height, 256);
  EXPECT_NEAR(atlas->parts[0].texel_size, 0.004 * atlas->scale, 1e-12);
}

TEST(TextureAtlasTest, RefusesBadParts) {
  auto no_mesh = BuildTextureAtlas({{1, nullptr, 0.01, nullptr}});
  ASSERT_FALSE(no_mesh.ok());
  EXPECT_NE(no_mesh.error().message().find("part 1 has no mesh"), std::string::npos);
  auto bad_texel = BuildTextureAtlas({{1, Shared(model::MakeBox(Eigen::Vector3d::Ones())), 0.0, nullptr}});
  ASSERT_FALSE(bad_texel.ok());
  EXPECT_NE(bad_texel.error().message().find("texel size"), std::string::npos);
  auto duplicate = BuildTextureAtlas({{1, Shared(model::MakeBox(Eigen::Vector3d::Ones())), 0.1, nullptr},
                                      {1, Shared(model::MakeBox(Eigen::Vector3d::Ones())), 0.1, nullptr}});
  ASSERT_FALSE(duplicate.ok());
  EXPECT_NE(duplicate.error().message().find("twice"), std::string::npos);
}

// Charts take the texel size at their centroid: the half of a plane at x < 0 at 4x the texel size covers
// about 1/16 of the texels of the other half.
TEST(TextureAtlasTest, TexelSizePerChart) {
  AtlasOptions options;
  options.max_edge = 0.25;
  AtlasPart part{7, Shared(model::MakePlane(2.0, 1.0)), 0.01, nullptr};
  part.texel_size_at = [](const Eigen::Vector3d& p) { return p.x() < 0.0 ? 0.04 : 0.01; };
  auto atlas = BuildTextureAtlas({part}, options);
  ASSERT_TRUE(atlas.ok()) << atlas.error().message();
  EXPECT_DOUBLE_EQ(atlas->scale, 1.0);
  EXPECT_NEAR(atlas->parts[0].texel_size, 0.01, 1e-12);
  const model::TriangleMesh& mesh = *atlas->parts[0].mesh;
  double fine = 0.0, coarse = 0.0;  // atlas area in texels^2
  for (const Eigen::Vector3i& t : mesh.triangles) {
    Eigen::Vector2d q[3];
    for (int k = 0; k < 3; ++k) {
      q[k] = Eigen::Vector2d(mesh.uvs[t[k]].x() * atlas->width, mesh.uvs[t[k]].y() * atlas->height);
    }
    const double area = TriangleArea2(q[0], q[1], q[2]);
    const double x = (mesh.positions[t[0]].x() + mesh.positions[t[1]].x() + mesh.positions[t[2]].x()) / 3.0;
    (x < 0.0 ? coarse : fine) += area;
  }
  EXPECT_NEAR(fine, 1.0 / (0.01 * 0.01), 1.0);
  EXPECT_NEAR(coarse, 1.0 / (0.04 * 0.04), 1.0);

  part.texel_size_at = [](const Eigen::Vector3d&) { return -1.0; };
  auto bad = BuildTextureAtlas({part}, options);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message().find("texel size at a chart"), std::string::npos);
}

TEST(TextureAtlasTest, TexelSizeMatchesOnePixel) {
  EXPECT_DOUBLE_EQ(TexelSizeForDistance(2.4, 1200.0), 0.002);
}

}  // namespace
}  // namespace presight::photometry
