#include "stimuli/ground_picks.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "camera/camera.h"

namespace percal::stimuli {

using nlohmann::json;

std::string CheckGroundPick(const GroundPick& p) {
  if (!std::isfinite(p.lon_deg) || p.lon_deg < -180 || p.lon_deg > 180) return "lon_deg must be in [-180, 180]";
  if (!std::isfinite(p.radius_deg) || p.radius_deg <= 0 || p.radius_deg > 45) return "radius_deg must be in (0, 45]";
  if (!std::isfinite(p.lat_deg) || p.lat_deg + p.radius_deg >= 0 || p.lat_deg - p.radius_deg < -90)
    return "the spot (lat_deg - radius_deg .. lat_deg + radius_deg) must lie below the horizon, above the nadir";
  return "";
}

GroundPicks LoadGroundPicks(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot read ground picks file " + path);
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    throw std::invalid_argument("ground picks file " + path + " is not JSON: " + e.what());
  }
  if (j.value("format", "") != "percal-ground-picks" || !j.contains("panoramas") || !j["panoramas"].is_object())
    throw std::invalid_argument("ground picks file " + path + ": expected {\"format\": \"percal-ground-picks\", \"panoramas\": {...}}");
  GroundPicks out;
  for (const auto& [name, list] : j["panoramas"].items()) {
    if (!list.is_array()) throw std::invalid_argument("ground picks file " + path + ": " + name + " needs a list of picks");
    for (size_t i = 0; i < list.size(); ++i) {
      const json& e = list[i];
      GroundPick p;
      try {
        p.lon_deg = e.at("lon_deg"), p.lat_deg = e.at("lat_deg"), p.radius_deg = e.at("radius_deg");
      } catch (const json::exception&) {
        throw std::invalid_argument("ground picks file " + path + ": pick " + std::to_string(i) + " of " + name +
                                    " needs numbers lon_deg, lat_deg, radius_deg");
      }
      if (const auto why = CheckGroundPick(p); !why.empty())
        throw std::invalid_argument("ground picks file " + path + ": pick " + std::to_string(i) + " of " + name + ": " + why);
      out[name].push_back(p);
    }
  }
  return out;
}

std::string GroundPicksToJsonText(const GroundPicks& picks) {
  json panoramas = json::object();
  for (const auto& [name, list] : picks) {
    json a = json::array();
    for (const auto& p : list) a.push_back({{"lon_deg", p.lon_deg}, {"lat_deg", p.lat_deg}, {"radius_deg", p.radius_deg}});
    panoramas[name] = a;
  }
  return json({{"format", "percal-ground-picks"}, {"version", 1}, {"panoramas", panoramas}}).dump(1) + "\n";
}

Eigen::Vector3d DirectionOfLonLat(double lon, double lat) {
  return Eigen::Vector3d(std::cos(lat) * std::sin(lon), std::cos(lat) * std::cos(lon), std::sin(lat));
}

double AngleFromPick(const GroundPick& pick, const Eigen::Vector3d& world_point, double cam_height) {
  const Eigen::Vector3d d = (world_point - Eigen::Vector3d(0, 0, cam_height)).normalized();
  const Eigen::Vector3d c = DirectionOfLonLat(camera::Deg2Rad(pick.lon_deg), camera::Deg2Rad(pick.lat_deg));
  return std::acos(std::clamp(d.dot(c), -1.0, 1.0));
}

}  // namespace percal::stimuli
