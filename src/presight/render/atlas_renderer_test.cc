// The texture-space memory (AtlasRenderer), headless: baking a source image into the atlas, drawing the
// model with it, visibility at t_r and memory of texels no longer in view.
#include "presight/render/atlas_renderer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>

#include "presight/image/colour.h"
#include "presight/image/quality.h"
#include "presight/model/mesh.h"
#include "presight/photometry/irradiance_model.h"
#include "presight/render/egl_context.h"
#include "presight/render/render_test_scenes.h"
#include "presight/testing/testing.h"

namespace presight::render {
namespace {

using test_scenes::kHeight;
using test_scenes::kWidth;
constexpr int kWallId = 1;
constexpr int kBoxId = 2;

CameraModel SmallCamera() {
  return test_scenes::TestCamera(150.0, 150.0, 79.5, 59.5);
}

// The camera looks along world +x; image right = world -y, image down = world -z.
RenderCamera CameraAt(const Eigen::Vector3d& position) {
  RenderCamera camera;
  camera.model = SmallCamera();
  Eigen::Matrix3d r;
  r.col(0) = -Eigen::Vector3d::UnitY();
  r.col(1) = -Eigen::Vector3d::UnitZ();
  r.col(2) = Eigen::Vector3d::UnitX();
  camera.world_from_camera = Rigid3(r, position);
  return camera;
}

// A smooth random texture (blurred noise at a few scales), so that resampling it is well posed.
model::Texture Smooth(int size, int seed) {
  model::Texture texture;
  texture.name = "smooth";
  texture.image = Image(size, size, PixelFormat::kRgb8);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> phase(0.0, 2.0 * std::numbers::pi);
  double p[3][4];
  for (auto& c : p)
    for (double& v : c) v = phase(rng);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      cv::Vec3b& out = texture.image.mat().at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) {
        const double u = 2.0 * std::numbers::pi * x / size, v = 2.0 * std::numbers::pi * y / size;
        const double value = 128.0 + 60.0 * std::sin(2.0 * u + p[c][0]) * std::cos(3.0 * v + p[c][1]) +
                             40.0 * std::sin(5.0 * u + 4.0 * v + p[c][2]) +
                             20.0 * std::cos(7.0 * v - 3.0 * u + p[c][3]);
        out[c] = cv::saturate_cast<uint8_t>(value);
      }
    }
  return texture;
}

// A 2 m x 1.5 m wall at x = 2 facing -x (towards the cameras), textured, and optionally a red box
// in front of it.
model::SceneSnapshot Scene(bool with_box,
                           const Rigid3& world_from_wall = Rigid3(
                               Eigen::Quaterniond(Eigen::AngleAxisd(-std::numbers::pi / 2, Eigen::Vector3d::UnitY())),
                               Eigen::Vector3d(2.0, 0.0, 0.0))) {
  static const auto wall = std::make_shared<const model::TriangleMesh>(model::MakePlane(2.0, 1.5, 4, 3));
  static const auto box = std::make_shared<const model::TriangleMesh>(model::MakeBox({0.3, 0.3, 0.3}));
  model::SceneSnapshot snapshot;
  model::PosedPart w;
  w.part_id = kWallId;
  w.mesh = wall;
  w.material = 0;
  w.world_from_part = world_from_wall;
  snapshot.parts.push_back(w);
  if (with_box) {
    model::PosedPart b;
    b.part_id = kBoxId;
    b.mesh = box;
    b.material = 1;
    b.world_from_part = Rigid3::Translation(Eigen::Vector3d(1.0, 0.0, 0.0));
    snapshot.parts.push_back(b);
  }
  model::Material textured;
  textured.albedo = Eigen::Vector3f::Ones();
  textured.texture = 0;
  textured.uv_scale = 0.5f;  // the texture spans 2 m
  model::Material red;
  red.albedo = Eigen::Vector3f(0.8f, 0.02f, 0.02f);
  snapshot.materials =
      std::make_shared<const std::vector<model::Material>>(std::vector<model::Material>{textured, red});
  snapshot.textures = std::make_shared<const std::vector<model::Texture>>(std::vector<model::Texture>{Smooth(256, 3)});
  return snapshot;
}

photometry::TextureAtlas Layout(const model::SceneSnapshot& snapshot, double texel_size,
                                const photometry::AtlasOptions& options = {}) {
  std::vector<photometry::AtlasPart> parts;
  for (const model::PosedPart& part : snapshot.parts) parts.push_back({part.part_id, part.mesh, texel_size, nullptr});
  auto atlas = photometry::BuildTextureAtlas(parts, options);
  EXPECT_TRUE(atlas.ok()) << atlas.error().message();
  return *atlas;
}

class AtlasRendererTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto context = EglContext::CreateHeadless();
    ASSERT_TRUE(context.ok()) << context.error().message();
    context_ = std::move(*context);
    ASSERT_TRUE(context_->MakeCurrent().ok());
    auto renderer = SceneRenderer::Create();
    ASSERT_TRUE(renderer.ok());
    photographer_ = std::move(*renderer);
    auto target = RenderTarget::Create(kWidth, kHeight);
    ASSERT_TRUE(target.ok());
    target_ = std::move(*target);
  }

  // The "real" image: the model's exact unlit view from `camera`, and its part ids.
  std::pair<Image, Image> Photograph(const model::SceneSnapshot& snapshot, const RenderCamera& camera) {
    DrawOptions unlit;
    unlit.shading = Shading::kUnlit;
    EXPECT_TRUE(photographer_->DrawModel(snapshot, camera, unlit, *target_).ok());
    return {*target_->ReadColour(), *target_->ReadPartIds()};
  }

  SourceImage Source(const Image& image, const RenderCamera& camera) {
    SourceImage source;
    source.image = image;
    source.camera = camera.model;
    source.world_from_camera = camera.world_from_camera;
    return source;
  }

  // Draws with the atlas (untextured pixels cleared to black) and returns colour, textured mask, ids.
  struct Drawn {
    Image colour;
    Mask textured;
    Image ids;
  };
  Drawn Draw(AtlasRenderer& atlas, const model::SceneSnapshot& snapshot, const RenderCamera& camera) {
    DrawOptions draw;
    draw.shading = Shading::kUnlit;
    EXPECT_TRUE(atlas.Draw(snapshot, camera, draw, /*fill_untextured_with_model=*/false, *target_).ok());
    return {*target_->ReadColour(), *target_->ReadTexturedMask(), *target_->ReadPartIds()};
  }

  // Two atlas renderers over one layout of `scene` in many small charts, to compare two ways of baking.
  std::pair<std::unique_ptr<AtlasRenderer>, std::unique_ptr<AtlasRenderer>> TwinsWithManyCharts(
      const model::SceneSnapshot& scene) {
    photometry::AtlasOptions options;
    options.max_edge = 0.2;
    const photometry::TextureAtlas layout = Layout(scene, 0.01, options);
    auto first = AtlasRenderer::Create(layout, scene);
    auto second = AtlasRenderer::Create(layout, scene);
    EXPECT_TRUE(first.ok() && second.ok());
    if (!first.ok() || !second.ok()) return {};
    return {std::move(*first), std::move(*second)};
  }

  std::unique_ptr<EglContext> context_;
  std::unique_ptr<SceneRenderer> photographer_;
  std::unique_ptr<RenderTarget> target_;
};

TEST_F(AtlasRendererTest, ReproducesThePlaneSeenFromTheSourceCamera) {
  const model::SceneSnapshot scene = Scene(false);
  const RenderCamera camera = CameraAt({0.0, 0.1, 0.05});
  // Half a source pixel per texel at the wall (2 m / 150 px = 13 mm per pixel).
  auto atlas = AtlasRenderer::Create(Layout(scene, 0.0066), scene);
  ASSERT_TRUE(atlas.ok()) << atlas.error().message();
  const auto [photo, ids] = Photograph(scene, camera);
  ASSERT_TRUE((*atlas)->Bake(Source(photo, camera), scene, {}).ok());
  EXPECT_EQ((*atlas)->stats().bakes, 1);
  const Drawn drawn = Draw(**atlas, scene, camera);
  // Every wall pixel is textured, and the image comes back through the atlas.
  int wall = 0, textured = 0;
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth; ++x) {
      if (ids.mat().at<int32_t>(y, x) != kWallId) continue;
      ++wall;
      textured += drawn.textured.IsValid(x, y);
    }
  ASSERT_GT(wall, kWidth * kHeight / 2);
  // All but the ring of texels whose lookup would reach past the wall's edge in the source.
  EXPECT_GE(textured, wall - wall / 50);
  auto psnr = Psnr(drawn.colour, photo, &drawn.textured);
  ASSERT_TRUE(psnr.ok());
  EXPECT_GT(*psnr, 38.0);
  RecordProperty("psnr_db", std::to_string(*psnr));

  // The part carries its texels: the wall moved and the camera with it show the same image.
  const Rigid3 moved =
      Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ())), Eigen::Vector3d(0.3, -0.4, 0.1));
  const model::SceneSnapshot later = Scene(false, moved * scene.parts[0].world_from_part);
  RenderCamera follower = camera;
  follower.world_from_camera = moved * camera.world_from_camera;
  const Drawn again = Draw(**atlas, later, follower);
  auto same = Psnr(again.colour, drawn.colour);
  ASSERT_TRUE(same.ok());
  EXPECT_GT(*same, 40.0);
}

TEST_F(AtlasRendererTest, ASurfaceHiddenAtCaptureReceivesNothingFromItsOccluder) {
  for (const bool sharp : {false, true}) {
    SCOPED_TRACE(sharp ? "Catmull-Rom lookup" : "bilinear lookup");
    const model::SceneSnapshot with_box = Scene(true);
    const model::SceneSnapshot without_box = Scene(false);
    const RenderCamera camera = CameraAt({0.0, 0.0, 0.0});
    auto atlas = AtlasRenderer::Create(Layout(with_box, 0.01), with_box);
    ASSERT_TRUE(atlas.ok()) << atlas.error().message();
    const auto [photo, ids_then] = Photograph(with_box, camera);
    AtlasBakeOptions bake;
    bake.sharp_lookup = sharp;
    ASSERT_TRUE((*atlas)->Bake(Source(photo, camera), with_box, bake).ok());
    // By t_p the box is gone: the wall behind it was never seen.
    const Drawn drawn = Draw(**atlas, without_box, camera);
    int hidden = 0, hidden_textured = 0, red = 0;
    for (int y = 0; y < kHeight; ++y)
      for (int x = 0; x < kWidth; ++x) {
        const cv::Vec3b c = drawn.colour.mat().at<cv::Vec3b>(y, x);
        if (drawn.textured.IsValid(x, y)) red += c[0] > 150 && c[1] < 60 && c[2] < 60;
        if (ids_then.mat().at<int32_t>(y, x) != kBoxId) continue;
        ++hidden;
        hidden_textured += drawn.textured.IsValid(x, y);
      }
    ASSERT_GT(hidden, 300);
    EXPECT_EQ(red, 0);  // not even at the box's silhouette
    // Only the wall texels within the lookup's reach of the silhouette border may be textured.
    EXPECT_LT(hidden_textured, hidden / 10);
    auto [atlas_image, atlas_textured] = *(*atlas)->ReadAtlas();
    EXPECT_GT(atlas_textured.CountValid(), 0);
  }
}

// With inference, the wall the box hid takes the colour of the wall seen beside it, on the same
// triangles: drawn as textured but not as seen, never in the box's red; a part no image saw any of
// (a tile behind the box) stays untextured although its charts lie beside seen ones in the atlas.
TEST_F(AtlasRendererTest, AnUnseenTexelIsInferredFromSeenTexelsOfItsOwnChart) {
  model::SceneSnapshot with_box = Scene(true);
  constexpr int kTileId = 3;
  model::PosedPart tile;
  tile.part_id = kTileId;
  tile.mesh = std::make_shared<const model::TriangleMesh>(model::MakePlane(0.2, 0.2));
  tile.material = 0;
  tile.world_from_part = Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(-std::numbers::pi / 2, Eigen::Vector3d::UnitY())),
                                Eigen::Vector3d(1.95, 0.0, 0.0));
  with_box.parts.push_back(tile);
  // A smoother wall (the texture over 8 m): what is beside the hidden wall says something about it.
  std::vector<model::Material> materials = *with_box.materials;
  materials[0].uv_scale = 0.125f;
  with_box.materials = std::make_shared<const std::vector<model::Material>>(std::move(materials));
  model::SceneSnapshot without_box = with_box;
  without_box.parts.erase(without_box.parts.begin() + 1);  // the box
  const RenderCamera camera = CameraAt({0.0, 0.0, 0.0});
  const auto [photo, ids_then] = Photograph(with_box, camera);
  const auto [truth, ids_now] = Photograph(without_box, camera);
  int seen_texels_without_inference = -1;
  for (const int radius : {0, 48}) {
    SCOPED_TRACE("infer_radius " + std::to_string(radius));
    auto atlas = AtlasRenderer::Create(Layout(with_box, 0.01), with_box);
    ASSERT_TRUE(atlas.ok()) << atlas.error().message();
    AtlasBakeOptions bake;
    bake.infer_radius = radius;
    ASSERT_TRUE((*atlas)->Bake(Source(photo, camera), with_box, bake).ok());
    const Drawn drawn = Draw(**atlas, without_box, camera);
    const Mask seen = *target_->ReadSeenMask();
    int hidden_wall = 0, hidden_seen = 0, inferred = 0, red = 0, tile_pixels = 0, tile_textured = 0;
    cv::Mat inferred_mask(kHeight, kWidth, CV_8U, cv::Scalar(0));
    for (int y = 0; y < kHeight; ++y)
      for (int x = 0; x < kWidth; ++x) {
        const cv::Vec3b c = drawn.colour.mat().at<cv::Vec3b>(y, x);
        if (drawn.textured.IsValid(x, y)) red += c[0] > 150 && c[1] < 60 && c[2] < 60;
        if (seen.IsValid(x, y)) {
          EXPECT_TRUE(drawn.textured.IsValid(x, y));
        }
        const int now = ids_now.mat().at<int32_t>(y, x);
        if (now == kTileId) {
          ++tile_pixels;
          tile_textured += drawn.textured.IsValid(x, y);
        }
        if (ids_then.mat().at<int32_t>(y, x) != kBoxId || now != kWallId) continue;
        ++hidden_wall;
        hidden_seen += seen.IsValid(x, y);
        if (drawn.textured.IsValid(x, y) && !seen.IsValid(x, y)) {
          ++inferred;
          inferred_mask.at<uint8_t>(y, x) = 255;
        }
      }
    ASSERT_GT(hidden_wall, 300);
    ASSERT_GT(tile_pixels, 200);
    EXPECT_EQ(red, 0);
    EXPECT_LT(hidden_seen, hidden_wall / 10);
    // The tile: hidden at t_r, its own charts hold no seen texel.
    EXPECT_LT(tile_textured, tile_pixels / 10);
    // The atlas's own mask holds the seen texels only: the same with and without inference.
    const int seen_texels = (*atlas)->ReadAtlas()->second.CountValid();
    EXPECT_GT(seen_texels, 0);
    if (radius == 0) {
      EXPECT_EQ(inferred, 0);
      seen_texels_without_inference = seen_texels;
      continue;
    }
    EXPECT_EQ(seen_texels, seen_texels_without_inference);
    // The box hid 0.6 m of wall; the wall's triangles are split to 0.25 m, so some lie wholly in its
    // shadow (nothing to infer from) and the rest within reach of their seen part.
    EXPECT_GT(inferred, hidden_wall / 2);
    // The colour is the wall's nearby colour: closer to what was there than the wall's mean colour.
    const Mask scored(inferred_mask);
    const auto psnr = Psnr(drawn.colour, truth, &scored);
    ASSERT_TRUE(psnr.ok());
    const cv::Scalar wall_mean = cv::mean(truth.mat(), ids_now.mat() == kWallId);
    Image flat = truth.Clone();
    flat.mat().setTo(wall_mean);
    const auto flat_psnr = Psnr(flat, truth, &scored);
    ASSERT_TRUE(flat_psnr.ok());
    EXPECT_GT(*psnr, *flat_psnr + 5.0);
    RecordProperty("inferred_psnr_db", std::to_string(*psnr));
    RecordProperty("mean_colour_psnr_db", std::to_string(*flat_psnr));
  }
}

// A colour-only draw (what an operator's screen needs) still tells which pixels an image textured:
// the colour's alpha, the same pixels as the weight of a draw that writes it, and the same colour.
TEST_F(AtlasRendererTest, AColourOnlyDrawStillTellsTheTexturedPixels) {
  const model::SceneSnapshot with_box = Scene(true);
  const model::SceneSnapshot without_box = Scene(false);
  const RenderCamera camera = CameraAt({0.0, 0.0, 0.0});
  auto atlas = AtlasRenderer::Create(Layout(with_box, 0.01), with_box);
  ASSERT_TRUE(atlas.ok()) << atlas.error().message();
  ASSERT_TRUE((*atlas)->Bake(Source(Photograph(with_box, camera).first, camera), with_box, {}).ok());
  for (const bool fill : {false, true}) {
    SCOPED_TRACE(fill ? "untextured pixels filled from the model" : "untextured pixels cleared");
    DrawOptions full;
    full.shading = Shading::kUnlit;
    ASSERT_TRUE((*atlas)->Draw(without_box, camera, full, fill, *target_).ok());
    const Image colour = *target_->ReadColour();
    const Mask weighted(cv::Mat(target_->ReadTextureWeight()->mat() > 0.0f));
    DrawOptions colour_only = full;
    colour_only.write_depth = false;
    colour_only.write_ids = false;
    ASSERT_TRUE((*atlas)->Draw(without_box, camera, colour_only, fill, *target_).ok());
    const Mask textured = *target_->ReadTexturedMask();
    // Some pixels are textured (the wall around the box), some not (the wall the box hid).
    EXPECT_GT(textured.CountValid(), kWidth * kHeight / 4);
    EXPECT_LT(textured.CountValid(), kWidth * kHeight - 300);
    EXPECT_EQ(cv::countNonZero(textured.mat() != weighted.mat()), 0);
    EXPECT_EQ(cv::norm(target_->ReadColour()->mat(), colour.mat(), cv::NORM_INF), 0.0);
  }
}

// A part the atlas does not hold (it came after the layout) counts as untextured and, with the fill,
// shows its material's colour (without it, the clear colour), on the screen's colour-only draw as on
// the full one.
TEST_F(AtlasRendererTest, APartTheAtlasDoesNotHoldShowsItsMaterialsColour) {
  const model::SceneSnapshot wall_only = Scene(false);
  const model::SceneSnapshot with_box = Scene(true);
  const RenderCamera camera = CameraAt({0.0, 0.0, 0.0});
  auto atlas = AtlasRenderer::Create(Layout(wall_only, 0.01), wall_only);
  ASSERT_TRUE(atlas.ok()) << atlas.error().message();
  ASSERT_TRUE((*atlas)->Bake(Source(Photograph(wall_only, camera).first, camera), wall_only, {}).ok());
  const cv::Vec3b red(static_cast<uint8_t>(std::lround(255.0 * LinearToSrgb(0.8f))),
                      static_cast<uint8_t>(std::lround(255.0 * LinearToSrgb(0.02f))),
                      static_cast<uint8_t>(std::lround(255.0 * LinearToSrgb(0.02f))));
  for (const bool colour_only : {false, true}) {
    for (const bool fill : {false, true}) {
      SCOPED_TRACE(std::string(colour_only ? "colour only" : "colour, depth and ids") + (fill ? ", filled" : ""));
      DrawOptions draw;
      draw.shading = Shading::kUnlit;
      draw.write_depth = !colour_only;
      draw.write_ids = !colour_only;
      ASSERT_TRUE((*atlas)->Draw(with_box, camera, draw, fill, *target_).ok());
      const Image colour = *target_->ReadColour();
      const Mask textured = *target_->ReadTexturedMask();
      // The box (0.3 m at 1 m: about 45 px across) in the middle of the view.
      const cv::Vec3b centre = colour.mat().at<cv::Vec3b>(kHeight / 2, kWidth / 2);
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(centre[c], fill ? red[c] : std::lround(255.0 * draw.clear_srgb[c]), 1) << c;
      }
      EXPECT_FALSE(textured.IsValid(kWidth / 2, kHeight / 2));
      // The wall beside it is textured.
      EXPECT_TRUE(textured.IsValid(kWidth / 2 + 40, kHeight / 2));
    }
  }
}

// The spline lookup blurs less: an image of fine detail (noise a little smoothed) baked at one texel
// per source pixel and drawn from the source camera comes back closer to itself than through the
// bilinear lookup, on the same texels.
TEST_F(AtlasRendererTest, TheSplineLookupKeepsMoreDetailThanBilinear) {
  const model::SceneSnapshot scene = Scene(false);
  const RenderCamera camera = CameraAt({0.0, 0.0, 0.0});
  Image detail(kWidth, kHeight, PixelFormat::kRgb8);
  cv::RNG rng(7);
  rng.fill(detail.mat(), cv::RNG::UNIFORM, cv::Scalar::all(30), cv::Scalar::all(225));
  cv::GaussianBlur(detail.mat(), detail.mat(), cv::Size(0, 0), 0.8);
  double psnr[2] = {0.0, 0.0};
  int textured[2] = {0, 0};
  for (const bool sharp : {false, true}) {
    auto atlas = AtlasRenderer::Create(Layout(scene, 2.0 / 150.0), scene);
    ASSERT_TRUE(atlas.ok()) << atlas.error().message();
    AtlasBakeOptions bake;
    bake.sharp_lookup = sharp;
    ASSERT_TRUE((*atlas)->Bake(Source(detail, camera), scene, bake).ok());
    const Drawn drawn = Draw(**atlas, scene, camera);
    textured[sharp ? 1 : 0] = drawn.textured.CountValid();
    auto p = Psnr(drawn.colour, detail, &drawn.textured);
    ASSERT_TRUE(p.ok());
    psnr[sharp ? 1 : 0] = *p;
  }
  RecordProperty("bilinear_psnr_db", std::to_string(psnr[0]));
  RecordProperty("spline_psnr_db", std::to_string(psnr[1]));
  EXPECT_GT(textured[0], kWidth * kHeight / 2);
  EXPECT_EQ(textured[1], textured[0]);
  EXPECT_GT(psnr[1], psnr[0] + 0.5) << psnr[0] << " dB bilinear";
}

// A part that moved since it was seen is drawn under the lighting of where it is now: turned away from
// the lamp, the wall is darker by (H_now / H_then)^(1/gamma) of the irradiance model; a part at its
// reference pose is drawn exactly as without relighting.
// Around the image centre: the mean ratio of a's colour values to b's (where b's are not dark).
double CentreRatio(const Image& a, const Image& b) {
  double sum = 0.0;
  int n = 0;
  for (int y = kHeight / 2 - 4; y < kHeight / 2 + 4; ++y)
    for (int x = kWidth / 2 - 4; x < kWidth / 2 + 4; ++x) {
      const cv::Vec3b va = a.mat().at<cv::Vec3b>(y, x);
      const cv::Vec3b vb = b.mat().at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) {
        if (vb[c] < 60) continue;
        sum += static_cast<double>(va[c]) / vb[c];
        ++n;
      }
    }
  EXPECT_GT(n, 50);
  return n > 0 ? sum / n : 0.0;
}

// Each kind of lamp relights as the irradiance model says (the draw compiles one term per lamp, of its kind): the
// wall, turned about the vertical through the lamp, keeps its distance to it and faces it as before, and crosses
// its beam, so that only the lamp's fall-off away from its axis (a spot's smooth edge between its half angles, an
// area lamp's cosine) changes its light.
TEST_F(AtlasRendererTest, RelightingFollowsEachKindOfLamp) {
  for (const auto& [kind, turn_angle] :
       {std::pair{model::Light::Kind::kSpot, -0.25}, {model::Light::Kind::kArea, -1.0}}) {
    SCOPED_TRACE(kind == model::Light::Kind::kSpot ? "spot" : "area");
    model::SceneSnapshot scene = Scene(false);
    const Eigen::Vector3d at(0.5, 0.0, 0.0);
    model::PosedLight lamp;
    lamp.light.kind = kind;
    lamp.light.intensity = Eigen::Vector3f(2.0f, 2.0f, 2.0f);
    lamp.light.radiance = Eigen::Vector3f(8.0f, 8.0f, 8.0f);
    lamp.light.spot_inner = 0.1;
    lamp.light.spot_outer = 0.5;
    // Its axis (+z) along +x, turned by 0.05 rad about z: the wall's centre 0.05 rad off it.
    lamp.world_from_light =
        Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitZ())) *
                   Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX()),
               at);
    scene.lights.push_back(lamp);
    const RenderCamera camera = CameraAt({0.0, 0.0, 0.0});
    const Image photo = Photograph(scene, camera).first;
    auto plain = AtlasRenderer::Create(Layout(scene, 0.01), scene);
    auto relit = AtlasRenderer::Create(Layout(scene, 0.01), scene, {}, {true, 2.2});
    ASSERT_TRUE(plain.ok() && relit.ok());
    ASSERT_TRUE((*plain)->Bake(Source(photo, camera), scene, {}).ok());
    ASSERT_TRUE((*relit)->Bake(Source(photo, camera), scene, {}).ok());
    const Rigid3 turn =
        Rigid3::Translation(at) *
        Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(turn_angle, Eigen::Vector3d::UnitZ())), Eigen::Vector3d::Zero()) *
        Rigid3::Translation(-at);
    model::SceneSnapshot turned = Scene(false, turn * scene.parts[0].world_from_part);
    turned.lights = scene.lights;
    RenderCamera follower = camera;
    follower.world_from_camera = turn * camera.world_from_camera;
    const photometry::IrradianceModel model = photometry::IrradianceModel::FromSnapshot(scene);
    const Eigen::Vector3d centre(2.0, 0.0, 0.0);
    const Eigen::Vector3d normal = -Eigen::Vector3d::UnitX();
    const double expected =
        std::pow(model.Irradiance(turn * centre, turn.rotation() * normal).x() / model.Irradiance(centre, normal).x(),
                 1.0 / 2.2);
    ASSERT_LT(expected, 0.9);
    EXPECT_NEAR(CentreRatio(Draw(**relit, turned, follower).colour, Draw(**plain, turned, follower).colour), expected,
                0.03);
  }
}

TEST_F(AtlasRendererTest, RelightingCarriesAMovedPartToTheLightOfItsNewPlace) {
  model::SceneSnapshot scene = Scene(false);
  model::PosedLight lamp;
  lamp.light.kind = model::Light::Kind::kPoint;
  lamp.light.intensity = Eigen::Vector3f(2.0f, 2.0f, 2.0f);
  lamp.world_from_light = Rigid3::Translation(Eigen::Vector3d(0.5, 0.0, 0.0));
  scene.lights.push_back(lamp);
  const RenderCamera camera = CameraAt({0.0, 0.0, 0.0});
  const Image photo = Photograph(scene, camera).first;
  AtlasRelighting relighting;
  relighting.enabled = true;
  auto plain = AtlasRenderer::Create(Layout(scene, 0.01), scene);
  auto relit = AtlasRenderer::Create(Layout(scene, 0.01), scene, {}, relighting);
  ASSERT_TRUE(plain.ok() && relit.ok());
  ASSERT_TRUE((*plain)->Bake(Source(photo, camera), scene, {}).ok());
  ASSERT_TRUE((*relit)->Bake(Source(photo, camera), scene, {}).ok());
  const Drawn still_plain = Draw(**plain, scene, camera);
  const Drawn still_relit = Draw(**relit, scene, camera);
  EXPECT_EQ(cv::norm(still_plain.colour.mat(), still_relit.colour.mat(), cv::NORM_INF), 0.0);

  // The wall turns by 0.7 rad about its centre's vertical; the camera turns with it, so the view of the
  // wall is the same and only its light changes.
  const Eigen::Vector3d centre(2.0, 0.0, 0.0);
  const Rigid3 turn =
      Rigid3::Translation(centre) *
      Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ())), Eigen::Vector3d::Zero()) *
      Rigid3::Translation(-centre);
  const model::SceneSnapshot turned = [&] {
    model::SceneSnapshot s = Scene(false, turn * scene.parts[0].world_from_part);
    s.lights = scene.lights;
    return s;
  }();
  RenderCamera follower = camera;
  follower.world_from_camera = turn * camera.world_from_camera;
  const Drawn moved_plain = Draw(**plain, turned, follower);
  const Drawn moved_relit = Draw(**relit, turned, follower);
  const photometry::IrradianceModel model = photometry::IrradianceModel::FromSnapshot(scene);
  const Eigen::Vector3d normal = -Eigen::Vector3d::UnitX();  // the wall faces the camera
  const double h_then = model.Irradiance(centre, normal).x();
  const double h_now = model.Irradiance(turn * centre, turn.rotation() * normal).x();
  ASSERT_LT(h_now, 0.9 * h_then);
  const double expected = std::pow(h_now / h_then, 1.0 / 2.2);
  const double ratio = CentreRatio(moved_relit.colour, moved_plain.colour);
  EXPECT_NEAR(ratio, expected, 0.03);
  // The screen's draw (colour alone, a program without depth and ids, the wall from the moving batch with its H
  // at the reference pose computed once on the CPU) relights it the same, but for float rounding: one level in a
  // few values.
  DrawOptions colour_only;
  colour_only.shading = Shading::kUnlit;
  colour_only.write_depth = false;
  colour_only.write_ids = false;
  const auto expect_same = [&](const cv::Mat& difference, const char* what) {
    EXPECT_LE(cv::norm(difference, cv::NORM_INF), 1.0) << what;
    EXPECT_LE(cv::countNonZero(difference.reshape(1)), static_cast<int>(difference.total()) / 1000) << what;
  };
  ASSERT_TRUE((*relit)->Draw(turned, follower, colour_only, /*fill_untextured_with_model=*/false, *target_).ok());
  {
    cv::Mat difference;
    cv::absdiff(target_->ReadColour()->mat(), moved_relit.colour.mat(), difference);
    expect_same(difference, "colour only");
  }
  // With the untextured pixels filled from the model, the textured ones are relit the same, on both draws.
  for (const bool with_surface : {true, false}) {
    DrawOptions filled = colour_only;
    filled.write_depth = with_surface;
    filled.write_ids = with_surface;
    ASSERT_TRUE((*relit)->Draw(turned, follower, filled, /*fill_untextured_with_model=*/true, *target_).ok());
    const Mask textured = *target_->ReadTexturedMask();
    ASSERT_GT(textured.CountValid(), kWidth * kHeight / 4);
    cv::Mat difference;
    cv::absdiff(target_->ReadColour()->mat(), moved_relit.colour.mat(), difference);
    difference.setTo(cv::Scalar::all(0), textured.mat() == 0);
    if (with_surface) {
      EXPECT_EQ(cv::norm(difference, cv::NORM_INF), 0.0) << "with depth and ids";
    } else {
      expect_same(difference, "colour only, filled");
    }
  }
  RecordProperty("relight_ratio", std::to_string(ratio));
  RecordProperty("relight_expected", std::to_string(expected));
  EXPECT_FALSE(AtlasRenderer::Create(Layout(scene, 0.01), scene, {}, {true, 0.0}).ok());
}

TEST_F(AtlasRendererTest, TexelsSeenEarlierKeepTheirColourOutOfView) {
  const model::SceneSnapshot scene = Scene(false);
  const RenderCamera camera = CameraAt({0.0, 0.0, 0.0});
  auto atlas = AtlasRenderer::Create(Layout(scene, 0.01), scene);
  ASSERT_TRUE(atlas.ok()) << atlas.error().message();
  const auto [photo, ids] = Photograph(scene, camera);
  ASSERT_TRUE((*atlas)->Bake(Source(photo, camera), scene, {}).ok());
  const Drawn first = Draw(**atlas, scene, camera);
  // The next images look away (the wall leaves the view) and then see it darker (a changed light):
  // texels out of view keep the first image's colour; the newest image wins where it sees the wall.
  RenderCamera away = camera;
  away.world_from_camera =
      camera.world_from_camera *
      Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(2.5, Eigen::Vector3d::UnitY())), Eigen::Vector3d::Zero());
  const auto [away_photo, away_ids] = Photograph(scene, away);
  ASSERT_TRUE((*atlas)->Bake(Source(away_photo, away), scene, {}).ok());
  EXPECT_EQ((*atlas)->stats().parts_baked, 0);
  const Drawn kept = Draw(**atlas, scene, camera);
  auto psnr = Psnr(kept.colour, first.colour);
  ASSERT_TRUE(psnr.ok());
  EXPECT_GT(*psnr, 50.0);
  EXPECT_EQ(kept.textured.CountValid(), first.textured.CountValid());

  // A darker image of the right half of the wall only.
  RenderCamera right = CameraAt({0.0, -0.8, 0.0});
  Image dark = Photograph(scene, right).first;
  cv::Mat dark_pixels = dark.mat();
  dark_pixels *= 0.5;
  ASSERT_TRUE((*atlas)->Bake(Source(dark, right), scene, {}).ok());
  const Drawn mixed = Draw(**atlas, scene, camera);
  const Drawn from_right = Draw(**atlas, scene, right);
  auto dark_psnr = Psnr(from_right.colour, dark, &from_right.textured);
  ASSERT_TRUE(dark_psnr.ok());
  EXPECT_GT(*dark_psnr, 30.0);  // the newest image dominates (older terms weigh 0.05)
  // The left part of the wall, which the dark image did not see, is as the first image showed it.
  Mask left_part(kWidth, kHeight, false);
  for (int y = 0; y < kHeight; ++y)
    for (int x = 0; x < kWidth / 4; ++x) left_part.mat().at<uint8_t>(y, x) = first.textured.IsValid(x, y) ? 255 : 0;
  ASSERT_GT(left_part.CountValid(), 1000);
  auto left_psnr = Psnr(mixed.colour, first.colour, &left_part);
  ASSERT_TRUE(left_psnr.ok());
  EXPECT_GT(*left_psnr, 45.0);

  // Forgetting the wall takes it back to untextured.
  (*atlas)->Forget({kWallId});
  EXPECT_EQ(Draw(**atlas, scene, camera).textured.CountValid(), 0);
}

// Forgetting a part takes its own texels back to the model's colour and no other: the rectangles it resolves
// again reach into its neighbours' charts, whose texels (the inferred ones among them) keep what they hold.
TEST_F(AtlasRendererTest, ForgettingAPartLeavesItsNeighboursTexelsAsTheyAre) {
  const model::SceneSnapshot scene = Scene(true);
  auto [atlas, never_seen] = TwinsWithManyCharts(scene);
  ASSERT_TRUE(atlas && never_seen);
  AtlasBakeOptions bake;
  bake.infer_radius = 16;
  const RenderCamera camera = CameraAt({0.0, -0.3, 0.0});
  ASSERT_TRUE(atlas->Bake(Source(Photograph(scene, camera).first, camera), scene, bake).ok());
  const auto [before, before_seen] = *atlas->ReadAtlas();
  const cv::Mat owners = atlas->ReadTexelOwners();
  atlas->Forget({kBoxId});
  const auto [after, after_seen] = *atlas->ReadAtlas();
  const auto [model_colour, none_seen] = *never_seen->ReadAtlas();
  ASSERT_EQ(none_seen.CountValid(), 0);
  int box_texels = 0;
  int box_texels_seen = 0;
  int other_texels = 0;
  int changed = 0;
  for (int y = 0; y < owners.rows; ++y)
    for (int x = 0; x < owners.cols; ++x) {
      const cv::Vec3b now = after.mat().at<cv::Vec3b>(y, x);
      if (owners.at<int32_t>(y, x) == kBoxId) {
        ++box_texels;
        box_texels_seen += before_seen.IsValid(x, y);
        EXPECT_EQ(now, model_colour.mat().at<cv::Vec3b>(y, x)) << "box texel " << x << "," << y;
        EXPECT_FALSE(after_seen.IsValid(x, y));
      } else {
        ++other_texels;
        changed += now != before.mat().at<cv::Vec3b>(y, x) || after_seen.IsValid(x, y) != before_seen.IsValid(x, y);
      }
    }
  EXPECT_GT(box_texels, 1000);
  EXPECT_GT(box_texels_seen, 500);
  EXPECT_GT(other_texels, 10000);
  EXPECT_EQ(changed, 0);
}

// Culling charts on the CPU and resolving only what they reach bake the same atlas as drawing every chart
// of every part in view and resolving all of it.
TEST_F(AtlasRendererTest, CullingChartsDoesNotChangeTheBake) {
  const model::SceneSnapshot scene = Scene(true);
  auto [culled, full] = TwinsWithManyCharts(scene);
  ASSERT_TRUE(culled && full);
  AtlasBakeOptions all_charts;
  all_charts.cull_charts = false;
  for (const Eigen::Vector3d& at : {Eigen::Vector3d(0.0, -0.8, 0.0), Eigen::Vector3d(0.1, 0.5, 0.1)}) {
    const RenderCamera camera = CameraAt(at);
    const Image photo = Photograph(scene, camera).first;
    ASSERT_TRUE(culled->Bake(Source(photo, camera), scene, {}).ok());
    ASSERT_TRUE(full->Bake(Source(photo, camera), scene, all_charts).ok());
    const AtlasStats culled_stats = culled->stats();
    EXPECT_GT(culled_stats.charts_baked, 0);
    EXPECT_LT(culled_stats.charts_baked, full->stats().charts_baked);
    EXPECT_LE(full->stats().charts_baked, culled_stats.charts);
    const auto [culled_image, culled_mask] = *culled->ReadAtlas();
    const auto [full_image, full_mask] = *full->ReadAtlas();
    EXPECT_GT(culled_mask.CountValid(), 0);
    EXPECT_EQ(cv::norm(culled_image.mat(), full_image.mat(), cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::countNonZero(culled_mask.mat() != full_mask.mat()), 0);
  }
}

// A bake in slices (BeginBake, then ContinueBake until nothing is pending) leaves the atlas that one Bake
// leaves, inference included; a draw part way shows the charts resolved so far.
TEST_F(AtlasRendererTest, ABakeInSlicesGivesTheAtlasOfOneBake) {
  const model::SceneSnapshot scene = Scene(true);
  auto [whole, sliced] = TwinsWithManyCharts(scene);
  ASSERT_TRUE(whole && sliced);
  AtlasBakeOptions bake;
  bake.infer_radius = 16;
  bool first = true;
  for (const Eigen::Vector3d& at : {Eigen::Vector3d(0.0, -0.8, 0.0), Eigen::Vector3d(0.1, 0.5, 0.1)}) {
    const RenderCamera camera = CameraAt(at);
    const Image photo = Photograph(scene, camera).first;
    ASSERT_TRUE(whole->Bake(Source(photo, camera), scene, bake).ok());
    ASSERT_TRUE(sliced->BeginBake(Source(photo, camera), scene, bake).ok());
    EXPECT_TRUE(sliced->bake_pending());
    int slices = 0, part_way = 0;
    while (sliced->bake_pending()) {
      sliced->ContinueBake(20000);
      ++slices;
      if (first && part_way == 0 && sliced->bake_pending()) {
        // The charts are accumulated first, then resolved: part way, some of the texels this image
        // textures show it, not all.
        part_way = sliced->ReadAtlas()->second.CountValid();
        if (part_way > 0) {
          EXPECT_LT(part_way, whole->ReadAtlas()->second.CountValid());
          EXPECT_GT(Draw(*sliced, scene, camera).textured.CountValid(), 0);
        }
      }
    }
    EXPECT_TRUE(!first || part_way > 0);
    first = false;
    EXPECT_GT(slices, 3);
    EXPECT_FALSE(whole->bake_pending());
    const auto [whole_image, whole_mask] = *whole->ReadAtlas();
    const auto [sliced_image, sliced_mask] = *sliced->ReadAtlas();
    EXPECT_GT(whole_mask.CountValid(), 0);
    EXPECT_EQ(cv::norm(whole_image.mat(), sliced_image.mat(), cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::countNonZero(whole_mask.mat() != sliced_mask.mat()), 0);
  }
}

// A part's fill gain scales the model's colour of its own unseen texels and nothing else: not the texels an
// image saw, not its neighbours' texels (their charts share the atlas, and each chart's resolve rectangle reaches
// into theirs). Applied at the next draw or in the next bake's steps, the atlas is the same either way.
TEST_F(AtlasRendererTest, AFillGainScalesOnlyTheUnseenTexelsOfItsOwnPart) {
  const model::SceneSnapshot scene = Scene(true);
  auto [drawn_first, baked_first] = TwinsWithManyCharts(scene);
  ASSERT_TRUE(drawn_first && baked_first);
  const RenderCamera camera = CameraAt({0.0, 0.0, 0.0});
  const auto [photo, part_ids] = Photograph(scene, camera);
  // The left half of the wall seen, the box not at all.
  SourceImage half = Source(photo, camera);
  half.valid = Mask(kWidth, kHeight, false);
  half.valid.mat().colRange(0, kWidth / 2).setTo(1);
  half.valid.mat().setTo(0, part_ids.mat() == kBoxId);
  AtlasBakeOptions bake;
  bake.infer_radius = 4;
  ASSERT_TRUE(drawn_first->Bake(half, scene, bake).ok());
  DrawOptions colour_only;
  colour_only.write_depth = false;
  colour_only.write_ids = false;
  const auto draw = [&](AtlasRenderer& atlas) {
    EXPECT_TRUE(atlas.Draw(scene, camera, colour_only, /*fill_untextured_with_model=*/true, *target_).ok());
    return std::make_pair(*target_->ReadColour(), *target_->ReadTexturedMask());
  };
  const auto [before, textured] = draw(*drawn_first);
  // Pixels that only seen texels make (seen, and so are their neighbours).
  const Mask seen = *target_->ReadSeenMask();
  cv::Mat only_seen;
  cv::erode(seen.mat(), only_seen, cv::Mat::ones(3, 3, CV_8U));

  const Eigen::Vector3f gain(0.5f, 1.0f, 1.5f);
  drawn_first->SetFillGain(kWallId, gain);
  const Image after = draw(*drawn_first).first;
  int scaled = 0, kept = 0;
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const cv::Vec3b b = before.mat().at<cv::Vec3b>(y, x), a = after.mat().at<cv::Vec3b>(y, x);
      const bool wall_unseen = part_ids.At<int32_t>(x, y) == kWallId && !textured.IsValid(x, y);
      for (int c = 0; c < 3; ++c) {
        // (Each texel is rounded, and clamped to 255, before the lookup filters them; b is rounded too.)
        if (wall_unseen && b[c] * gain[c] < 240.0f) {
          EXPECT_NEAR(a[c], b[c] * gain[c], 3.0) << "wall pixel " << x << "," << y;
        } else if (part_ids.At<int32_t>(x, y) == kBoxId || only_seen.at<uint8_t>(y, x) != 0) {
          EXPECT_EQ(a[c], b[c]) << "pixel " << x << "," << y;
        }
      }
      scaled += wall_unseen;
      kept += part_ids.At<int32_t>(x, y) == kBoxId;
    }
  }
  EXPECT_GT(scaled, kWidth * kHeight / 8);
  EXPECT_GT(kept, 100);
  EXPECT_EQ(drawn_first->AppliedFillGain(kWallId), gain);
  EXPECT_EQ(drawn_first->AppliedFillGain(kBoxId), Eigen::Vector3f::Ones());
  EXPECT_EQ(drawn_first->stats().gain_resolves, 1);

  // The box's texels resolved again keep their own gain (1), and the wall keeps what it showed.
  drawn_first->Forget({kBoxId});
  const Image box_again = draw(*drawn_first).first;
  EXPECT_EQ(cv::norm(box_again.mat(), after.mat(), cv::NORM_INF, part_ids.mat() == kBoxId), 0.0);
  EXPECT_EQ(cv::norm(box_again.mat(), after.mat(), cv::NORM_INF, part_ids.mat() == kWallId), 0.0);

  // Within the tolerance (1 %), the texels keep the gain they show.
  drawn_first->SetFillGain(kWallId, gain * 1.005f);
  EXPECT_EQ(cv::norm(draw(*drawn_first).first.mat(), after.mat(), cv::NORM_INF), 0.0);
  EXPECT_EQ(drawn_first->AppliedFillGain(kWallId), gain);
  EXPECT_EQ(drawn_first->stats().gain_resolves, 1);
  drawn_first->SetFillGain(kWallId, gain);

  // The same gain set before a bake in steps: the bake resolves the wall's charts again with it.
  baked_first->SetFillGain(kWallId, gain);
  ASSERT_TRUE(baked_first->BeginBake(half, scene, bake).ok());
  while (baked_first->bake_pending()) baked_first->ContinueBake(20000);
  EXPECT_EQ(baked_first->AppliedFillGain(kWallId), gain);
  const auto [drawn_image, drawn_mask] = *drawn_first->ReadAtlas();
  const auto [baked_image, baked_mask] = *baked_first->ReadAtlas();
  EXPECT_EQ(cv::norm(drawn_image.mat(), baked_image.mat(), cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::countNonZero(drawn_mask.mat() != baked_mask.mat()), 0);
}

// Culling parts and charts outside the view on the CPU leaves the drawn image as it was.
TEST_F(AtlasRendererTest, CullingInTheDrawDoesNotChangeTheImage) {
  const model::SceneSnapshot scene = Scene(true);
  photometry::AtlasOptions options;
  options.max_edge = 0.1;  // the wall in many charts
  std::vector<photometry::AtlasPart> parts;
  for (const model::PosedPart& part : scene.parts) parts.push_back({part.part_id, part.mesh, 0.01, nullptr});
  auto layout = photometry::BuildTextureAtlas(parts, options);
  ASSERT_TRUE(layout.ok()) << layout.error().message();
  auto atlas = AtlasRenderer::Create(*layout, scene);
  ASSERT_TRUE(atlas.ok());
  // The box is closed: its back faces are culled in the rasterizer.
  for (const model::PosedPart& part : scene.parts) EXPECT_EQ(part.mesh->IsClosed(), part.part_id == kBoxId);
  const RenderCamera source = CameraAt({0.0, 0.0, 0.0});
  ASSERT_TRUE((*atlas)->Bake(Source(Photograph(scene, source).first, source), scene, {}).ok());
  // Views that see the wall's corner, part of it, and the box from close by with the wall mostly out of view.
  for (const Eigen::Vector3d& at :
       {Eigen::Vector3d(1.2, 0.6, 0.5), Eigen::Vector3d(0.5, -0.5, 0.0), Eigen::Vector3d(0.6, 0.05, 0.0)}) {
    const RenderCamera camera = CameraAt(at);
    (*atlas)->set_draw_culling(true);
    const Drawn culled = Draw(**atlas, scene, camera);
    (*atlas)->set_draw_culling(false);
    const Drawn everything = Draw(**atlas, scene, camera);
    EXPECT_GT(everything.textured.CountValid(), 0);
    EXPECT_EQ(cv::norm(culled.colour.mat(), everything.colour.mat(), cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::countNonZero(culled.textured.mat() != everything.textured.mat()), 0);
    EXPECT_EQ(cv::norm(culled.ids.mat(), everything.ids.mat(), cv::NORM_INF), 0.0);
  }
}

// A colour-only draw batches the atlas parts that are not relit, and draws the moved ones (relit or not) in one
// call from the moving batch: the image is that of drawing each part alone, with each part's own matrix and fill
// gain, around a part drawn alone (not in the atlas).
TEST_F(AtlasRendererTest, ABatchedDrawShowsWhatDrawingEachPartAloneShows) {
  model::SceneSnapshot scene = Scene(true);
  const auto small_box = std::make_shared<const model::TriangleMesh>(model::MakeBox({0.2, 0.2, 0.2}));
  for (const auto& [id, position] :
       {std::pair{3, Eigen::Vector3d(1.3, 0.4, 0.3)}, std::pair{4, Eigen::Vector3d(1.6, -0.45, -0.25)},
        std::pair{5, Eigen::Vector3d(1.7, 0.3, -0.3)}, std::pair{6, Eigen::Vector3d(1.75, -0.1, 0.35)},
        std::pair{7, Eigen::Vector3d(0.8, -0.3, 0.2)}}) {
    model::PosedPart part;
    part.part_id = id;
    part.mesh = small_box;
    part.material = 1;
    part.world_from_part = Rigid3::Translation(position);
    scene.parts.push_back(part);
  }
  model::PosedLight lamp;
  lamp.light.kind = model::Light::Kind::kPoint;
  lamp.light.intensity = Eigen::Vector3f(2.0f, 2.0f, 2.0f);
  lamp.world_from_light = Rigid3::Translation(Eigen::Vector3d(0.5, 0.0, 0.5));
  scene.lights.push_back(lamp);
  // The layout holds every part but 7, which is drawn in its material's colour.
  model::SceneSnapshot held = scene;
  held.parts.pop_back();
  // Boxes 3 and 6 have moved: with relighting they are relit, drawn from the moving batch before the batched
  // parts; without, they are drawn from it all the same (the batch holds them where they were).
  for (const bool relit : {true, false}) {
    SCOPED_TRACE(relit ? "relit" : "not relit");
    AtlasRelighting relighting;
    relighting.enabled = relit;
    auto atlas = AtlasRenderer::Create(Layout(held, 0.01), scene, {}, relighting);
    ASSERT_TRUE(atlas.ok()) << atlas.error().message();
    // Bit for bit: without the occlusion cut, whose pieces interpolate texture coordinates from other vertices
    // (TheOcclusionCutLeavesTheImageAsItIs).
    (*atlas)->set_draw_occlusion_cut(false);
    const RenderCamera camera = CameraAt({0.0, 0.0, 0.0});
    // Half the view baked: the other half shows the model's colour times each part's fill gain.
    SourceImage source = Source(Photograph(scene, camera).first, camera);
    source.valid = Mask(kWidth, kHeight, false);
    source.valid.mat().colRange(0, kWidth / 2).setTo(1);
    ASSERT_TRUE((*atlas)->Bake(source, scene, {}).ok());
    for (int id = 1; id <= 6; ++id)
      (*atlas)->SetFillGain(id, Eigen::Vector3f(0.5f + 0.2f * id, 1.0f, 1.6f - 0.2f * id));
    model::SceneSnapshot now = scene;
    now.parts[2].world_from_part = Rigid3::Translation(Eigen::Vector3d(0.0, 0.05, 0.0)) * now.parts[2].world_from_part;
    model::SceneSnapshot one_moved = now;
    now.parts[5].world_from_part = Rigid3(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY())),
                                          Eigen::Vector3d(0.0, -0.04, 0.02)) *
                                   now.parts[5].world_from_part;
    DrawOptions colour_only;
    colour_only.write_depth = false;
    colour_only.write_ids = false;
    for (const RenderCamera& view : {camera, CameraAt({0.3, 0.2, -0.1})}) {
      (*atlas)->set_draw_batching(true);
      ASSERT_TRUE((*atlas)->Draw(one_moved, view, colour_only, /*fill_untextured_with_model=*/true, *target_).ok());
      const int one_moved_calls = (*atlas)->stats().draw_calls;
      ASSERT_TRUE((*atlas)->Draw(now, view, colour_only, /*fill_untextured_with_model=*/true, *target_).ok());
      const int batched_calls = (*atlas)->stats().draw_calls;
      EXPECT_EQ(batched_calls, one_moved_calls);  // the second moved box joins the first's call
      const Image batched = *target_->ReadColour();
      const Mask batched_seen = *target_->ReadSeenMask();
      (*atlas)->set_draw_batching(false);
      ASSERT_TRUE((*atlas)->Draw(now, view, colour_only, /*fill_untextured_with_model=*/true, *target_).ok());
      const int alone_calls = (*atlas)->stats().draw_calls;
      EXPECT_GE(alone_calls, 5);
      EXPECT_LT(batched_calls, alone_calls);
      EXPECT_GT(batched_seen.CountValid(), kWidth * kHeight / 8);
      EXPECT_EQ(cv::norm(batched.mat(), target_->ReadColour()->mat(), cv::NORM_INF), 0.0);
      EXPECT_EQ(cv::countNonZero(batched_seen.mat() != target_->ReadSeenMask()->mat()), 0);
    }
  }
}

TEST_F(AtlasRendererTest, TheOcclusionCutLeavesTheImageAsItIs) {
  // The box's front face hides part of the wall behind it: the batch draws the wall cut, and the image stays the
  // same (to one level, where the wall's pieces interpolate its texture coordinates from other vertices).
  const model::SceneSnapshot scene = Scene(true);
  auto atlas = AtlasRenderer::Create(Layout(scene, 0.01), scene);
  ASSERT_TRUE(atlas.ok()) << atlas.error().message();
  const RenderCamera camera = CameraAt({0.0, 0.0, 0.0});
  SourceImage source = Source(Photograph(scene, camera).first, camera);
  source.valid = Mask(kWidth, kHeight, false);
  source.valid.mat().rowRange(0, 3 * kHeight / 4).setTo(1);  // the bottom quarter keeps the model's colour
  ASSERT_TRUE((*atlas)->Bake(source, scene, {}).ok());
  DrawOptions colour_only;
  colour_only.write_depth = false;
  colour_only.write_ids = false;
  for (const RenderCamera& view : {camera, CameraAt({0.1, 0.15, -0.1}), CameraAt({-0.3, -0.2, 0.1})}) {
    (*atlas)->set_draw_occlusion_cut(true);
    ASSERT_TRUE((*atlas)->Draw(scene, view, colour_only, /*fill_untextured_with_model=*/true, *target_).ok());
    EXPECT_EQ((*atlas)->stats().cut_parts, 1);
    EXPECT_GT((*atlas)->stats().cut_area, 0.1);  // of the wall, behind the 0.3 m box
    const Image cut = *target_->ReadColour();
    const Mask cut_seen = *target_->ReadSeenMask();
    (*atlas)->set_draw_occlusion_cut(false);
    ASSERT_TRUE((*atlas)->Draw(scene, view, colour_only, /*fill_untextured_with_model=*/true, *target_).ok());
    EXPECT_EQ((*atlas)->stats().cut_parts, 0);
    EXPECT_LE(cv::norm(cut.mat(), target_->ReadColour()->mat(), cv::NORM_INF), 1.0);
    EXPECT_EQ(cv::countNonZero(cut_seen.mat() != target_->ReadSeenMask()->mat()), 0);
    EXPECT_GT(cut_seen.CountValid(), kWidth * kHeight / 4);
  }
  // A moved box is drawn alone, not in the batch, so it hides nothing from it.
  model::SceneSnapshot moved = scene;
  moved.parts[1].world_from_part =
      Rigid3::Translation(Eigen::Vector3d(0.0, 0.05, 0.0)) * moved.parts[1].world_from_part;
  (*atlas)->set_draw_occlusion_cut(true);
  ASSERT_TRUE((*atlas)->Draw(moved, camera, colour_only, /*fill_untextured_with_model=*/true, *target_).ok());
  EXPECT_EQ((*atlas)->stats().cut_parts, 0);
}

TEST_F(AtlasRendererTest, BadInputIsRefused) {
  const model::SceneSnapshot scene = Scene(false);
  auto atlas = AtlasRenderer::Create(Layout(scene, 0.02), scene);
  ASSERT_TRUE(atlas.ok());
  const RenderCamera camera = CameraAt({0.0, 0.0, 0.0});
  SourceImage source = Source(Image(10, 10, PixelFormat::kRgb8), camera);
  auto bad_size = (*atlas)->Bake(source, scene, {});
  ASSERT_FALSE(bad_size.ok());
  EXPECT_NE(bad_size.error().message().find("160x120"), std::string::npos) << bad_size.error().message();
  source.image = Photograph(scene, camera).first;
  AtlasBakeOptions options;
  options.older_weight = 0.0;
  auto bad_weight = (*atlas)->Bake(source, scene, options);
  ASSERT_FALSE(bad_weight.ok());
  EXPECT_NE(bad_weight.error().message().find("older_weight"), std::string::npos);
  EXPECT_FALSE(AtlasRenderer::Create(photometry::TextureAtlas{}, scene).ok());
}

}  // namespace
}  // namespace presight::render
