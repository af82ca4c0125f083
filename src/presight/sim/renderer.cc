#include "presight/sim/renderer.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "presight/sim/parallel.h"
#include "presight/sim/sample_random.h"
#include "presight/util/text.h"

namespace presight::sim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kTileRows = 8;
constexpr int kPacketTile = 16;          // pixels along a side of a packet-traced tile (a multiple of 4)
constexpr int kMaxLightsPerLookup = 32;  // lights whose visibility one light-map lookup returns

uint64_t NameHash(std::string_view name) {
  uint64_t h = 1469598103934665603ULL;  // FNV-1a
  for (char c : name) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ULL;
  }
  return h;
}

struct Shaded {
  Eigen::Vector3f radiance = Eigen::Vector3f::Zero();
  float laser = 0.0f;
};

std::string JoinNames(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::string CameraNames(const model::SceneSnapshot& snapshot) {
  std::vector<std::string> names;
  for (const model::PosedCamera& c : snapshot.cameras) names.push_back("'" + c.spec.name + "'");
  return names.empty() ? std::string("none") : JoinNames(names);
}

}  // namespace

Status RenderOptions::Validate() const {
  if (samples_per_pixel < 1) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("RenderOptions.samples_per_pixel = %d must be >= 1", samples_per_pixel));
  }
  if (laser_supersampling < 1 || laser_supersampling > 16) {
    return Error(ErrorCode::kInvalidArgument,
                 StringPrintf("RenderOptions.laser_supersampling = %d must be in 1..16", laser_supersampling));
  }
  if (threads < 0) {
    return Error(ErrorCode::kInvalidArgument, StringPrintf("RenderOptions.threads = %d must be >= 0", threads));
  }
  return lighting.Validate();
}

Renderer::Renderer(RenderOptions options) : options_(std::move(options)), scene_(std::make_unique<EmbreeScene>()) {
  const Status status = options_.Validate();
  PRESIGHT_CHECK(status.ok(), status.ok() ? std::string() : status.error().message());
}

Renderer::~Renderer() = default;

void Renderer::SetOptions(const RenderOptions& options) {
  const Status status = options.Validate();
  PRESIGHT_CHECK(status.ok(), status.ok() ? std::string() : status.error().message());
  options_ = options;
}

Status Renderer::Prepare(const model::SceneSnapshot& snapshot) {
  if (snapshot.materials == nullptr || snapshot.materials->empty()) {
    return Error(ErrorCode::kInvalidArgument, "scene snapshot has no materials");
  }
  const int material_count = static_cast<int>(snapshot.materials->size());
  for (const model::PosedPart& part : snapshot.parts) {
    if (part.mesh == nullptr) {
      return Error(ErrorCode::kInvalidArgument, "part '" + part.name + "' has no mesh");
    }
    if (part.material < 0 || part.material >= material_count) {
      return Error(ErrorCode::kInvalidArgument, StringPrintf("part '%s' has material %d; the scene has %d materials",
                                                             part.name.c_str(), part.material, material_count));
    }
  }
  scene_->Update(snapshot);
  if (!textures_.Holds(snapshot.textures)) textures_ = LinearTextures(snapshot.textures);
  LightingOptions lighting = options_.lighting;
  if (lighting.threads == 0) lighting.threads = options_.threads;
  lighting_.Update(snapshot, *scene_, textures_, lighting);
  return OkStatus();
}

const Renderer::RayTable& Renderer::RaysFor(const std::string& name, const CameraModel& model) {
  auto it = ray_tables_.find(name);
  if (it != ray_tables_.end() && it->second.model == model) return it->second;
  RayTable table;
  table.model = model;
  table.rays.resize(static_cast<std::size_t>(model.width) * model.height);
  ParallelFor(model.height, options_.threads, [&](int y) {
    for (int x = 0; x < model.width; ++x) {
      const std::optional<Eigen::Vector3d> ray = model.UnprojectToRay(Eigen::Vector2d(x, y));
      table.rays[static_cast<std::size_t>(y) * model.width + x] =
          ray ? *ray : Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    }
  });
  return ray_tables_[name] = std::move(table);
}

cv::Mat Renderer::Buffer(int rows, int cols, int type) {
  // A pooled matrix that nobody else references any more (its frame was dropped) is reused: its pages
  // are already mapped, where a new 1-4 MB matrix would fault in every page again.
  constexpr std::size_t kMaxPooled = 24;  // three frames' images
  for (cv::Mat& pooled : buffer_pool_) {
    if (pooled.rows == rows && pooled.cols == cols && pooled.type() == type && pooled.u != nullptr &&
        pooled.u->refcount == 1) {
      return pooled;
    }
  }
  cv::Mat fresh(rows, cols, type);
  if (buffer_pool_.size() >= kMaxPooled) {
    // Drop pooled matrices no frame uses (the oldest first); if every one is in use, keep the pool as it is.
    auto unused = std::find_if(buffer_pool_.begin(), buffer_pool_.end(),
                               [](const cv::Mat& m) { return m.u == nullptr || m.u->refcount == 1; });
    if (unused == buffer_pool_.end()) return fresh;
    buffer_pool_.erase(unused);
  }
  buffer_pool_.push_back(fresh);
  return fresh;
}

Result<CameraFrame> Renderer::RenderCamera(const model::SceneSnapshot& snapshot, std::string_view camera) {
  for (const model::PosedCamera& c : snapshot.cameras) {
    if (c.spec.name == camera) return RenderCamera(snapshot, c);
  }
  return Error(ErrorCode::kNotFound,
               StringPrintf("no camera '%.*s' in the scene (cameras: %s)", static_cast<int>(camera.size()),
                            camera.data(), CameraNames(snapshot).c_str()));
}

Result<CameraFrame> Renderer::RenderCamera(const model::SceneSnapshot& snapshot, const model::PosedCamera& camera) {
  const CameraModel& model = camera.spec.model;
  if (Status status = model.Validate(); !status.ok()) {
    return status.error().WithContext("camera '" + camera.spec.name + "'");
  }
  PRESIGHT_TRY(Prepare(snapshot));
  const RayTable& table = RaysFor(camera.spec.name, model);
  const int width = model.width, height = model.height;

  CameraFrame frame;
  frame.camera = camera.spec.name;
  frame.time = snapshot.time;
  frame.model = model;
  frame.world_from_camera = camera.world_from_camera;
  frame.effects = camera.spec.effects;
  // Every pixel of these is written below, so they start uninitialised.
  frame.radiance = Image(Buffer(height, width, CV_32FC3));
  frame.laser_radiance = Image(Buffer(height, width, CV_32FC1));
  frame.depth = Image(Buffer(height, width, CV_32FC1));
  frame.normals = Image(Buffer(height, width, CV_32FC3));
  frame.object_ids = Image(Buffer(height, width, CV_32SC1));
  frame.part_ids = Image(Buffer(height, width, CV_32SC1));

  const Eigen::Matrix3d world_from_camera_rotation = camera.world_from_camera.RotationMatrix();
  const Eigen::Vector3d eye = camera.world_from_camera.translation();
  const int grid = std::max(1, static_cast<int>(std::lround(std::sqrt(options_.samples_per_pixel))));
  const bool jitter = options_.samples_per_pixel > 1;
  const uint64_t camera_hash = NameHash(camera.spec.name);
  const EmbreeScene& scene = *scene_;

  // Per-frame constants of the lights and lasers (nothing is rotated or inverted per pixel).
  const int light_count = static_cast<int>(snapshot.lights.size());
  std::vector<SpecularLight> specular_lights;
  specular_lights.reserve(snapshot.lights.size());
  for (const model::PosedLight& light : snapshot.lights) specular_lights.emplace_back(light);
  std::vector<Rigid3> laser_from_world;
  laser_from_world.reserve(snapshot.lasers.size());
  for (const model::PosedLaser& laser : snapshot.lasers) laser_from_world.push_back(laser.world_from_laser.Inverse());

  bool any_laser = false;
  for (const model::PosedLaser& laser : snapshot.lasers) any_laser = any_laser || laser.spec.on;
  const int laser_k = options_.laser_supersampling;
  // The sub-pixel laser layer is for 690 nm images (stripes); colour images shade the laser per sample.
  const bool fine_laser = any_laser && laser_k > 1 && camera.spec.effects.narrow_band_690nm;
  const bool laser_in_shading = any_laser && !fine_laser;
  auto laser_radiance = [&](const Eigen::Vector3f& albedo, const Eigen::Vector3d& start,
                            const Eigen::Vector3d& normal) {
    double sum = 0.0;
    for (std::size_t i = 0; i < snapshot.lasers.size(); ++i) {
      const model::PosedLaser& laser = snapshot.lasers[i];
      if (laser.spec.on) sum += albedo.x() * LaserIrradiance(scene, laser, laser_from_world[i], start, normal) / kPi;
    }
    return static_cast<float>(sum);
  };
  auto front_normal = [](const SurfaceHit& hit) {
    return hit.shading_normal_in_world.dot(hit.geometric_normal_in_world) > 0.0 ? hit.shading_normal_in_world
                                                                                : hit.geometric_normal_in_world;
  };
  // Pixels whose centre ray lands near a laser sheet (for the supersampled laser layer).
  std::vector<uint8_t> near_sheet(fine_laser ? static_cast<std::size_t>(width) * height : 0, 0);
  const double focal = std::min(model.fx, model.fy);

  auto shade = [&](const SurfaceHit& hit, const Eigen::Vector3d& direction) {
    Shaded out;
    if (!hit.front_face) return out;
    const model::Material& material = MaterialOf(snapshot, hit);
    const Eigen::Vector3f albedo = AlbedoAt(snapshot, textures_, hit);
    const Eigen::Vector3d normal = front_normal(hit);
    // One light-map lookup gives the irradiance and, for highlights, every light's visibility.
    float visibility[kMaxLightsPerLookup];
    const bool specular = material.specular > 0.0f;
    const bool one_lookup = light_count <= kMaxLightsPerLookup;
    const Eigen::Vector3f irradiance =
        one_lookup ? lighting_.IrradianceAndVisibility(hit, specular ? light_count : 0, visibility)
                   : lighting_.Irradiance(hit);
    out.radiance = material.emission + albedo.cwiseProduct(irradiance) / static_cast<float>(kPi);
    const Eigen::Vector3d start = hit.point_in_world + RayEpsilon(hit.point_in_world) * hit.geometric_normal_in_world;
    if (specular) {
      // Highlights from each light at its centre, shadowed by the cached visibility (no rays per frame).
      const Eigen::Vector3d to_eye = -direction;
      for (int l = 0; l < light_count; ++l) {
        const float v = one_lookup ? visibility[l] : lighting_.Visibility(hit, l);
        if (v <= 0.0f) continue;
        out.radiance +=
            v * SpecularFromLight(specular_lights[l], start, normal, to_eye, material.specular, material.shininess);
      }
    }
    if (laser_in_shading) out.laser = laser_radiance(albedo, start, normal);
    return out;
  };

  // Everything about pixel (x, y) once its centre ray (camera and world frame) and hit are known.
  auto finish_pixel = [&](int x, int y, const Eigen::Vector3d& ray_in_camera, const Eigen::Vector3d& direction,
                          const std::optional<SurfaceHit>& hit) {
    const uint64_t pixel = static_cast<uint64_t>(y) * width + x;
    float depth = std::numeric_limits<float>::quiet_NaN();
    Eigen::Vector3f normal = Eigen::Vector3f::Zero();
    int object_id = 0, part_id = 0;
    Shaded sum;
    if (hit) {
      const model::PosedPart& part = snapshot.parts[hit->part_index];
      depth = static_cast<float>(hit->distance * ray_in_camera.z());
      normal = hit->shading_normal_in_world.cast<float>();
      object_id = part.object_id;
      part_id = part.part_id;
      if (!near_sheet.empty()) {
        const double footprint = hit->distance / focal;
        for (std::size_t i = 0; i < snapshot.lasers.size(); ++i) {
          const model::PosedLaser& laser = snapshot.lasers[i];
          if (!laser.spec.on) continue;
          const Eigen::Vector3d q = laser_from_world[i] * hit->point_in_world;
          const double half_width = 0.5 * laser.spec.line_width * q.norm();
          if (std::abs(q.y()) < 4.0 * half_width + 4.0 * footprint) near_sheet[pixel] = 1;
        }
      }
      if (!jitter) sum = shade(*hit, direction);
    }
    if (jitter) {
      SampleStream random(options_.seed, kDomainPixelJitter ^ camera_hash, pixel, 0);
      const int count = grid * grid;
      for (int s = 0; s < count; ++s) {
        const double ox = ((s % grid) + random.Uniform()) / grid - 0.5;
        const double oy = ((s / grid) + random.Uniform()) / grid - 0.5;
        const std::optional<Eigen::Vector3d> ray = model.UnprojectToRay(Eigen::Vector2d(x + ox, y + oy));
        if (!ray) continue;
        const Eigen::Vector3d sample_direction = world_from_camera_rotation * *ray;
        const std::optional<SurfaceHit> sample_hit =
            scene.Intersect(eye, sample_direction, 0.0, std::numeric_limits<double>::infinity());
        if (!sample_hit) continue;
        const Shaded s_value = shade(*sample_hit, sample_direction);
        sum.radiance += s_value.radiance;
        sum.laser += s_value.laser;
      }
      sum.radiance /= static_cast<float>(count);
      sum.laser /= static_cast<float>(count);
    }
    frame.radiance.At<cv::Vec3f>(x, y) = cv::Vec3f(sum.radiance.x(), sum.radiance.y(), sum.radiance.z());
    frame.laser_radiance.At<float>(x, y) = sum.laser;
    frame.depth.At<float>(x, y) = depth;
    frame.normals.At<cv::Vec3f>(x, y) = cv::Vec3f(normal.x(), normal.y(), normal.z());
    frame.object_ids.At<int32_t>(x, y) = object_id;
    frame.part_ids.At<int32_t>(x, y) = part_id;
  };

  const int tiles = (height + kTileRows - 1) / kTileRows;
  if (options_.packets) {
    // Square tiles of kPacketTile^2 pixels, traced as packets of 4 x 4 neighbouring centre rays.
    const int tiles_x = (width + kPacketTile - 1) / kPacketTile;
    const int tiles_y = (height + kPacketTile - 1) / kPacketTile;
    ParallelFor(tiles_x * tiles_y, options_.threads, [&](int tile) {
      constexpr int kPixels = kPacketTile * kPacketTile;
      std::array<Eigen::Vector3d, kPixels> directions;
      std::array<std::optional<SurfaceHit>, kPixels> hits;
      std::array<int, kPixels> xs, ys;
      const int tx = (tile % tiles_x) * kPacketTile, ty = (tile / tiles_x) * kPacketTile;
      int n = 0;
      for (int by = 0; by < kPacketTile; by += 4) {
        for (int bx = 0; bx < kPacketTile; bx += 4) {
          for (int j = 0; j < 4; ++j) {
            for (int i = 0; i < 4; ++i) {
              const int x = tx + bx + i, y = ty + by + j;
              if (x >= width || y >= height) continue;
              const Eigen::Vector3d& ray = table.rays[static_cast<std::size_t>(y) * width + x];
              directions[n] = ray.allFinite() ? Eigen::Vector3d(world_from_camera_rotation * ray) : ray;
              xs[n] = x;
              ys[n] = y;
              ++n;
            }
          }
        }
      }
      scene.IntersectCoherent(eye, directions.data(), n, hits.data());
      for (int k = 0; k < n; ++k) {
        finish_pixel(xs[k], ys[k], table.rays[static_cast<std::size_t>(ys[k]) * width + xs[k]], directions[k], hits[k]);
      }
    });
  } else {
    // One ray at a time, row by row (the reference path).
    ParallelFor(tiles, options_.threads, [&](int tile) {
      for (int y = tile * kTileRows; y < std::min(height, (tile + 1) * kTileRows); ++y) {
        for (int x = 0; x < width; ++x) {
          const Eigen::Vector3d& ray_in_camera = table.rays[static_cast<std::size_t>(y) * width + x];
          if (!ray_in_camera.allFinite()) {
            finish_pixel(x, y, ray_in_camera, ray_in_camera, std::nullopt);
            continue;
          }
          const Eigen::Vector3d direction = world_from_camera_rotation * ray_in_camera;
          finish_pixel(x, y, ray_in_camera, direction,
                       scene.Intersect(eye, direction, 0.0, std::numeric_limits<double>::infinity()));
        }
      }
    });
  }

  if (!near_sheet.empty()) {
    // The laser layer on a sub-pixel grid around the sheet, blurred by the point spread, then averaged.
    const int k = laser_k;
    cv::Mat fine(height * k, width * k, CV_32FC1, cv::Scalar(0.0f));
    ParallelFor(tiles, options_.threads, [&](int tile) {
      for (int y = tile * kTileRows; y < std::min(height, (tile + 1) * kTileRows); ++y) {
        for (int x = 0; x < width; ++x) {
          bool marked = false;
          for (int dy = -1; dy <= 1 && !marked; ++dy) {
            for (int dx = -1; dx <= 1 && !marked; ++dx) {
              const int xx = x + dx, yy = y + dy;
              marked = xx >= 0 && yy >= 0 && xx < width && yy < height &&
                       near_sheet[static_cast<std::size_t>(yy) * width + xx] != 0;
            }
          }
          if (!marked) continue;
          for (int j = 0; j < k; ++j) {
            for (int i = 0; i < k; ++i) {
              const Eigen::Vector2d sub(x + (i + 0.5) / k - 0.5, y + (j + 0.5) / k - 0.5);
              const std::optional<Eigen::Vector3d> ray = model.UnprojectToRay(sub);
              if (!ray) continue;
              const Eigen::Vector3d direction = world_from_camera_rotation * *ray;
              const std::optional<SurfaceHit> hit =
                  scene.Intersect(eye, direction, 0.0, std::numeric_limits<double>::infinity());
              if (!hit || !hit->front_face) continue;
              const Eigen::Vector3d normal = front_normal(*hit);
              const Eigen::Vector3d start =
                  hit->point_in_world + RayEpsilon(hit->point_in_world) * hit->geometric_normal_in_world;
              fine.at<float>(y * k + j, x * k + i) = laser_radiance(AlbedoAt(snapshot, textures_, *hit), start, normal);
            }
          }
        }
      }
    });
    if (options_.laser_blur_px > 0.0) {
      cv::GaussianBlur(fine, fine, cv::Size(0, 0), options_.laser_blur_px * k);
    }
    cv::Mat coarse;
    cv::resize(fine, coarse, cv::Size(width, height), 0.0, 0.0, cv::INTER_AREA);
    frame.laser_radiance = Image(coarse);
  } else if (laser_in_shading && options_.laser_blur_px > 0.0) {
    cv::Mat blurred = Buffer(height, width, CV_32FC1);
    cv::GaussianBlur(frame.laser_radiance.mat(), blurred, cv::Size(0, 0), options_.laser_blur_px);
    frame.laser_radiance = Image(blurred);
  }

  // The camera: exposure, gamma, noise, 8 bits.
  const model::CameraEffects& effects = camera.spec.effects;
  const bool narrow = effects.narrow_band_690nm;
  frame.image = Image(Buffer(height, width, narrow ? CV_8UC1 : CV_8UC3));
  const double inverse_gamma = effects.gamma > 0.0 ? 1.0 / effects.gamma : 1.0;
  const bool add_noise = options_.noise && effects.noise_sigma > 0.0;
  // v^(1/gamma) * 255 tabulated at v = 2 (i / n)^2, linear in sqrt(v) between entries (fine near black,
  // where the curve is steep); beyond v = 2 every value saturates anyway.
  constexpr int kTable = 8192;
  constexpr double kTableMax = 2.0;
  std::vector<float> encoding(kTable + 2);
  for (int i = 0; i <= kTable + 1; ++i) {
    const double s = static_cast<double>(i) / kTable;
    encoding[i] = static_cast<float>(std::pow(kTableMax * s * s, inverse_gamma) * 255.0);
  }
  const float* curve = encoding.data();
  const double exposure = effects.exposure, noise_sigma = effects.noise_sigma;
  const uint64_t seed = options_.seed;
  ParallelFor(tiles, options_.threads, [&](int tile) {
    for (int y = tile * kTileRows; y < std::min(height, (tile + 1) * kTileRows); ++y) {
      const cv::Vec3f* radiance_row = frame.radiance.Row<cv::Vec3f>(y);
      const float* laser_row = frame.laser_radiance.Row<float>(y);
      uint8_t* out = narrow ? frame.image.Row<uint8_t>(y) : frame.image.Row<cv::Vec3b>(y)->val;
      for (int x = 0; x < width; ++x) {
        const uint64_t pixel = static_cast<uint64_t>(y) * width + x;
        SampleStream random(seed, kDomainNoise ^ camera_hash, pixel, 0);
        auto encode = [&](double value) {
          const double t = std::sqrt(std::clamp(exposure * value, 0.0, kTableMax) / kTableMax) * kTable;
          const int i = static_cast<int>(t);
          double v = curve[i] + (t - i) * (curve[i + 1] - curve[i]);
          if (add_noise) v += noise_sigma * random.GaussianFloat();
          // Rounded half away from zero, saturated (std::lround's rounding, without the call).
          return static_cast<uint8_t>(v <= 0.0 ? 0 : v >= 255.0 ? 255 : static_cast<int>(v + 0.5));
        };
        const cv::Vec3f& l = radiance_row[x];
        const float laser = laser_row[x];
        if (narrow) {
          out[x] = encode(kNarrowBandAmbientTransmission * l[0] + laser);
        } else {
          out[3 * x] = encode(l[0] + laser);
          out[3 * x + 1] = encode(l[1]);
          out[3 * x + 2] = encode(l[2]);
        }
      }
    }
  });
  return frame;
}

Result<StripeFrame> Renderer::RenderStripe(const model::SceneSnapshot& snapshot, std::string_view laser,
                                           std::string_view camera) {
  model::SceneSnapshot lit = snapshot;
  const model::PosedLaser* chosen = nullptr;
  std::vector<std::string> laser_names;
  for (model::PosedLaser& l : lit.lasers) {
    laser_names.push_back("'" + l.spec.name + "'");
    l.spec.on = l.spec.name == laser;
    if (l.spec.on) chosen = &l;
  }
  if (chosen == nullptr) {
    return Error(ErrorCode::kNotFound,
                 StringPrintf("no laser '%.*s' in the scene (lasers: %s)", static_cast<int>(laser.size()), laser.data(),
                              laser_names.empty() ? "none" : JoinNames(laser_names).c_str()));
  }
  const model::PosedCamera* found = nullptr;
  for (const model::PosedCamera& c : snapshot.cameras) {
    if (c.spec.name == camera) found = &c;
  }
  if (found == nullptr) {
    return Error(ErrorCode::kNotFound,
                 StringPrintf("no camera '%.*s' in the scene (cameras: %s)", static_cast<int>(camera.size()),
                              camera.data(), CameraNames(snapshot).c_str()));
  }
  model::PosedCamera narrow = *found;
  narrow.spec.effects.narrow_band_690nm = true;
  StripeFrame out;
  PRESIGHT_ASSIGN_OR_RETURN(out.frame, RenderCamera(lit, narrow));
  out.points = TrueStripePoints(lit, *scene_, *chosen, narrow);
  return out;
}

}  // namespace presight::sim
