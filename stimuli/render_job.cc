#include "stimuli/render_job.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <mutex>
#include <stdexcept>

#include "camera/field_of_view.h"
#include "common/resource_dir.h"
#include "stimuli/mesh_footprint.h"
#include "stimuli/shadow_region.h"

namespace percal::stimuli {

using camera::Camera;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

// Blender's environment lookup puts the image's centre column along world +x with longitude
// growing towards -y; camera.h puts it along +y growing towards +x: a -90 degree turn about z.
constexpr double kEnvironmentRotationZ = -camera::kPi / 2;

Eigen::Matrix4d ToMatrix(const Eigen::Matrix3d& r, const Vector3d& t) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = r;
  m.topRightCorner<3, 1>() = t;
  return m;
}

nlohmann::json Rows(const Eigen::Matrix4d& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

}  // namespace

std::string StanfordBunnyMesh() {
  const char* env = std::getenv("PERCAL_BUNNY_MESH");
  return env && *env ? env : common::ResourcePath("data/generated/stanford_bunny.obj").string();
}

double FootprintRadius(const ObjectSpec& object) {
  if (!object.mesh_path.empty()) {
    // Read once per mesh file: percal design asks for every drawn camera.
    static std::mutex mutex;
    static std::map<std::string, double> cache;
    std::lock_guard<std::mutex> lock(mutex);
    auto it = cache.find(object.mesh_path);
    if (it == cache.end()) it = cache.emplace(object.mesh_path, MeshFootprintRadius(object.mesh_path).value_or(kUnknownFootprint)).first;
    return it->second;
  }
  return BuiltinFootprintRadius(object.name).value_or(1.0);
}

Eigen::Matrix4d WorldFromBlenderCamera(const Camera& cam, double cam_height) {
  const Eigen::Matrix3d r = camera::WorldFromCamRotation(cam) * Vector3d(1, -1, -1).asDiagonal();
  return ToMatrix(r, Vector3d(0, 0, cam_height));
}

Vector3d GroundPointThroughPixel(const Camera& cam, const Vector2d& pixel, double cam_height) {
  const Vector3d d = camera::WorldFromCamRotation(cam) * camera::Unproject(cam, pixel);
  if (d.z() > -1e-6)
    throw std::invalid_argument("insertion point (" + std::to_string(pixel.x()) + ", " + std::to_string(pixel.y()) +
                                ") is at or above the horizon: the ground is not visible there");
  const double t = cam_height / -d.z();
  return Vector3d(0, 0, cam_height) + t * d;
}

double HeightForImageFraction(const Camera& cam, const Vector3d& ground_point, double fraction, double cam_height) {
  if (!(fraction > 0 && fraction < 1)) throw std::invalid_argument("object height fraction must be in (0, 1)");
  const auto base = camera::ProjectWorld(cam, ground_point, cam_height);
  if (!base) throw std::invalid_argument("the object's ground point is not visible");
  const double target = fraction * cam.height;
  auto extent = [&](double h) -> std::optional<double> {
    const auto top = camera::ProjectWorld(cam, ground_point + Vector3d(0, 0, h), cam_height);
    if (!top) return std::nullopt;
    return std::abs(base->y() - top->y());
  };
  // The extent grows with h until the top reaches the horizon's far side; bisect below that.
  double lo = 0, hi = 1e-3;
  while (true) {
    const auto e = extent(hi);
    if (e && *e >= target) break;
    if (!e || hi > 1e4) throw std::invalid_argument("no object height spans " + std::to_string(fraction) + " of the image here");
    lo = hi, hi *= 2;
  }
  for (int i = 0; i < 100 && hi - lo > 1e-9 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    const auto e = extent(mid);
    (e && *e >= target ? hi : lo) = mid;
  }
  return 0.5 * (lo + hi);
}

Eigen::Matrix3d EquirectSourceFromCam() {
  Eigen::Matrix3d m;
  m << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  return m;
}

namespace {
Vector2d LonLat(const Vector3d& b_cam) {
  return Vector2d(std::atan2(b_cam.x(), b_cam.z()), std::atan2(-b_cam.y(), std::hypot(b_cam.x(), b_cam.z())));
}
}  // namespace

EquirectWindow EquirectWindowFor(const Camera& cam, double oversample) {
  if (!cam.Check().empty()) throw std::invalid_argument(cam.Check());
  // Field: the bearings of the image border (and centre lines, which hold the extremes of
  // latitude and longitude for rolled-free intrinsics).
  double lon_min = 1e9, lon_max = -1e9, lat_min = 1e9, lat_max = -1e9;
  const int n = 64;
  auto visit = [&](double x, double y) {
    const Vector2d ll = LonLat(camera::Unproject(cam, Vector2d(x, y)));
    lon_min = std::min(lon_min, ll.x()), lon_max = std::max(lon_max, ll.x());
    lat_min = std::min(lat_min, ll.y()), lat_max = std::max(lat_max, ll.y());
  };
  for (int i = 0; i <= n; ++i) {
    const double s = double(i) / n;
    visit(s * cam.width, 0), visit(s * cam.width, cam.height), visit(s * cam.width, cam.cy());
    visit(0, s * cam.height), visit(cam.width, s * cam.height), visit(cam.cx(), s * cam.height);
  }
  // Resolution: at least the finest angular pitch of the target image's pixels.
  double min_angle = 1e9;
  const int g = 24;
  for (int i = 0; i <= g; ++i)
    for (int j = 0; j <= g; ++j) {
      const Vector2d p(std::min(cam.width - 1.0, i * cam.width / double(g)), std::min(cam.height - 1.0, j * cam.height / double(g)));
      const Vector3d b = camera::Unproject(cam, p);
      min_angle = std::min({min_angle, std::acos(std::clamp(b.dot(camera::Unproject(cam, p + Vector2d(1, 0))), -1.0, 1.0)),
                            std::acos(std::clamp(b.dot(camera::Unproject(cam, p + Vector2d(0, 1))), -1.0, 1.0))});
    }
  const double px_per_rad = oversample / min_angle;
  EquirectWindow w;
  const double margin = 3.0 / px_per_rad;  // room for the resampling filter
  w.lon_min = std::max(-camera::kPi, lon_min - margin), w.lon_max = std::min(camera::kPi, lon_max + margin);
  w.lat_min = std::max(-camera::kPi / 2, lat_min - margin), w.lat_max = std::min(camera::kPi / 2, lat_max + margin);
  // Multiples of 4, so a region pass can render at 1/2 or 1/4 of the size (RenderSettings).
  auto multiple_of_4 = [](double v) { return 4 * int(std::ceil(v / 4)); };
  w.width = multiple_of_4((w.lon_max - w.lon_min) * px_per_rad);
  w.height = multiple_of_4((w.lat_max - w.lat_min) * px_per_rad);
  if (w.width > 16384 || w.height > 16384) throw std::invalid_argument("equirectangular render would be too large");
  return w;
}

std::optional<Vector2d> ProjectToRender(const RenderJob& job, const Vector3d& p_world) {
  if (!job.equirect) return camera::ProjectWorld(job.cam, p_world);
  const Vector3d p_cam = camera::CamFromWorld(job.cam) * p_world;
  if (p_cam.norm() < 1e-12) return std::nullopt;
  const Vector2d ll = LonLat(p_cam);
  const auto& w = *job.equirect;
  return Vector2d((ll.x() - w.lon_min) / (w.lon_max - w.lon_min) * w.width, (w.lat_max - ll.y()) / (w.lat_max - w.lat_min) * w.height);
}

namespace {

// Pixel bounds of the projected points, widened by `margin` and clipped to the render; nullopt
// when none projects. Ground the lens cannot image (behind the camera) lies beyond the bottom
// edge, so then the bounds reach down to it.
std::optional<PixelRect> ProjectedBounds(const RenderJob& job, const std::vector<Vector3d>& points, double margin) {
  double x0 = 1e18, y0 = 1e18, x1 = -1e18, y1 = -1e18;
  bool behind = false;
  for (const auto& p : points) {
    const auto q = ProjectToRender(job, p);
    if (!q) {
      behind = true;
      continue;
    }
    x0 = std::min(x0, q->x()), x1 = std::max(x1, q->x()), y0 = std::min(y0, q->y()), y1 = std::max(y1, q->y());
  }
  if (x0 > x1) return std::nullopt;
  const int w = job.RenderWidth(), h = job.RenderHeight();
  if (behind) y1 = std::max(y1, double(h));
  PixelRect r;
  r.x0 = std::clamp(int(std::floor(x0 - margin)), 0, w);
  r.x1 = std::clamp(int(std::ceil(x1 + margin)), 0, w);
  r.y0 = std::clamp(int(std::floor(y0 - margin)), 0, h);
  r.y1 = std::clamp(int(std::ceil(y1 + margin)), 0, h);
  return r;
}

}  // namespace

void PrepareJobGeometry(RenderJob& job) {
  job.equirect.reset();
  if (job.cam.xi > 0) job.equirect = EquirectWindowFor(job.cam);
  job.border.reset();
  job.detail.reset();
  job.region_scale = 1;
  if (!job.object || !job.settings.border) return;
  const Placement& pl = job.placement;
  const double r_obj = std::max(FootprintRadius(*job.object), pl.tilt != 0 ? 1.0 : 0.0) * pl.height_m;
  const double r_shadow = job.settings.shadow_extent * pl.height_m;
  // The object's cylinder (border and detail rectangle) and (without the light analysis) the
  // shadow disc.
  std::vector<Vector3d> object_points, points;
  const int k = 24;
  for (int i = 0; i < k; ++i) {
    const double a = 2 * camera::kPi * i / k;
    const Vector3d dir(std::cos(a), std::sin(a), 0);
    if (job.settings.shadow_threshold <= 0) points.push_back(pl.ground_point + r_shadow * dir);
    for (double z : {0.0, 0.5, 1.0}) object_points.push_back(pl.ground_point + r_obj * dir + Vector3d(0, 0, pl.lift_m + z * pl.height_m));
  }
  points.insert(points.end(), object_points.begin(), object_points.end());
  if (job.settings.shadow_threshold > 0 && job.ground) {
    // A tilted object leans up to its height away from the axis: r_obj covers it.
    const ShadowCaster caster{pl.ground_point, r_obj, pl.lift_m, pl.lift_m + pl.height_m};
    const auto light = job.panorama.empty() ? UniformGroundIrradiance() : GroundIrradianceOfPanorama(job.panorama);
    const auto shadow = ShadowGroundPoints(*light, caster, job.settings.shadow_threshold, r_shadow);
    points.insert(points.end(), shadow.begin(), shadow.end());
  }
  // The bounds are already conservative (cylinder, 1 % shadow): the margin only covers the pixel
  // filter (1.5 px) and the 24-sided outline of the cylinder.
  const double margin = 4 + 0.01 * std::max(job.RenderWidth(), job.RenderHeight());
  const auto border = ProjectedBounds(job, points, margin);
  if (!border) return;  // nothing projects: render the full frame
  if (border->Empty()) throw std::invalid_argument("job " + job.id + ": the object is outside the image");
  job.border = border;
  const RenderSettings& s = job.settings;
  if (s.base_samples <= 0 || s.base_samples >= s.samples) return;
  auto detail = ProjectedBounds(job, object_points, margin);
  if (!detail) return;
  detail->x0 = std::max(detail->x0, border->x0), detail->y0 = std::max(detail->y0, border->y0);
  detail->x1 = std::min(detail->x1, border->x1), detail->y1 = std::min(detail->y1, border->y1);
  // A detail rectangle that is most of the region saves less than its second pass costs.
  if (detail->Empty() || detail->Area() >= 0.8 * border->Area()) return;
  job.detail = detail;
  const int scale = s.base_scale, w = job.RenderWidth(), h = job.RenderHeight();
  if (scale <= 1 || w % scale != 0 || h % scale != 0) return;
  job.region_scale = scale;
  PixelRect& b = *job.border;
  b.x0 -= b.x0 % scale, b.y0 -= b.y0 % scale;
  b.x1 = std::min(w, (b.x1 + scale - 1) / scale * scale), b.y1 = std::min(h, (b.y1 + scale - 1) / scale * scale);
}

nlohmann::json RenderJob::ToJson() const {
  nlohmann::json j;
  j["id"] = id;
  j["output"] = output;
  j["width"] = RenderWidth();
  j["height"] = RenderHeight();
  if (equirect) {
    j["camera"] = {{"type", "equirectangular"}, {"longitude_min_rad", equirect->lon_min}, {"longitude_max_rad", equirect->lon_max},
                   {"latitude_min_rad", equirect->lat_min}, {"latitude_max_rad", equirect->lat_max}};
  } else {
    j["camera"] = {{"type", "perspective"}, {"hfov_rad", camera::FovFromFocal(cam.f_px, cam.width, 0.0)}};
  }
  j["world_from_blender_camera"] = Rows(WorldFromBlenderCamera(cam));
  if (!panorama.empty())
    j["environment"] = {{"panorama", panorama}, {"rotation_z_rad", kEnvironmentRotationZ}, {"strength", environment_strength}};
  else
    j["environment"] = {{"color", {environment_color.x(), environment_color.y(), environment_color.z()}}, {"strength", environment_strength}};
  j["ground"] = ground;
  j["ground_albedo"] = ground_albedo;
  j["film_transparent"] = transparent;
  if (object) {
    j["object"] = {{"name", object->name},
                   {"location", {placement.ground_point.x(), placement.ground_point.y(), placement.ground_point.z() + placement.lift_m}},
                   {"rotation_z_rad", placement.rotation_z}, {"tilt_rad", placement.tilt}, {"height_m", placement.height_m}};
    if (!object->mesh_path.empty()) j["object"]["mesh"] = object->mesh_path;
  }
  j["markers"] = nlohmann::json::array();
  for (const auto& m : markers) j["markers"].push_back({{"position", {m.position.x(), m.position.y(), m.position.z()}}, {"radius", m.radius}});
  if (border) j["border_px"] = {border->x0, border->y0, border->x1, border->y1};
  j["samples"] = settings.samples;
  if (detail) {
    j["detail_px"] = {detail->x0, detail->y0, detail->x1, detail->y1};
    j["base_samples"] = settings.base_samples;
    j["base_scale"] = region_scale;
  }
  j["adaptive_sampling"] = settings.adaptive_sampling;
  j["adaptive_threshold"] = settings.adaptive_threshold;
  j["adaptive_min_samples"] = settings.adaptive_min_samples;
  j["max_bounces"] = settings.max_bounces;
  j["clamp_direct"] = settings.clamp_direct;
  j["clamp_indirect"] = settings.clamp_indirect;
  j["filter_glossy"] = settings.filter_glossy;
  j["filter_width"] = settings.filter_width;
  j["world_map_resolution"] = settings.world_map_resolution;
  j["light_threshold"] = settings.light_threshold;
  j["threads"] = settings.threads;
  j["seed"] = seed;
  return j;
}

}  // namespace percal::stimuli
