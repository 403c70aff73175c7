#include "study_server/point_picker.h"

#include <algorithm>
#include <fstream>
#include <stdexcept>

#include "common/atomic_file.h"
#include "study_server/study_server.h"

namespace percal::study_server {

PointPicker::PointPicker(const std::filesystem::path& crops_dir, const std::filesystem::path& points_path,
                         const std::filesystem::path& web_dir)
    : crops_dir_(crops_dir), points_path_(points_path) {
  if (!std::filesystem::is_directory(crops_dir)) throw std::invalid_argument("crops folder '" + crops_dir.string() + "' does not exist");
  for (const auto& e : std::filesystem::directory_iterator(crops_dir)) {
    auto ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (e.is_regular_file() && (ext == ".png" || ext == ".jpg" || ext == ".jpeg")) crops_.push_back(e.path().filename().string());
  }
  std::sort(crops_.begin(), crops_.end());
  if (crops_.empty()) throw std::invalid_argument("no .png or .jpg crops in '" + crops_dir.string() + "'");
  if (std::filesystem::exists(points_path)) {
    std::ifstream in(points_path);
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(in);
    } catch (const nlohmann::json::parse_error& e) {
      throw std::invalid_argument("points file '" + points_path.string() + "' is not valid JSON: " + e.what());
    }
    if (!j.is_object() || j.value("format", "") != "percal-points" || !j.contains("points") || !j["points"].is_object())
      throw std::invalid_argument("points file '" + points_path.string() + "' is not a percal-points file");
    points_ = j["points"];
  }
  if (!std::filesystem::is_regular_file(web_dir / "pick.html")) throw std::invalid_argument("web client not found in " + web_dir.string());

  http_.set_payload_max_length(4096);
  http_.set_mount_point("/static", web_dir.string());
  http_.Get("/", [web_dir](const httplib::Request&, httplib::Response& res) { ReplyFile(res, web_dir, "pick.html", false); });
  http_.Get("/api/crops", [this](const httplib::Request&, httplib::Response& res) {
    std::lock_guard lock(mu_);
    nlohmann::json out = nlohmann::json::array();
    for (const auto& c : crops_) out.push_back({{"name", c}, {"point", points_.contains(c) ? points_[c] : nlohmann::json(nullptr)}});
    ReplyJson(res, 200, out);
  });
  http_.Get(R"(/api/crop/([^/]+))", [this](const httplib::Request& req, httplib::Response& res) {
    const std::string name = req.matches[1];
    if (std::find(crops_.begin(), crops_.end(), name) == crops_.end()) return ReplyJson(res, 404, {{"error", "no such crop"}});
    ReplyFile(res, crops_dir_, name, true);
  });
  http_.Post("/api/point", [this](const httplib::Request& req, httplib::Response& res) {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(req.body);
    } catch (const nlohmann::json::parse_error&) {
      return ReplyJson(res, 400, {{"error", "malformed JSON body"}});
    }
    if (!j.is_object() || !j.contains("crop") || !j["crop"].is_string()) return ReplyJson(res, 400, {{"error", "missing field 'crop'"}});
    const std::string crop = j["crop"];
    if (std::find(crops_.begin(), crops_.end(), crop) == crops_.end()) return ReplyJson(res, 404, {{"error", "no such crop"}});
    std::lock_guard lock(mu_);
    if (j.value("clear", false)) {
      points_.erase(crop);
    } else {
      if (!j.contains("x") || !j.contains("y") || !j["x"].is_number() || !j["y"].is_number())
        return ReplyJson(res, 400, {{"error", "fields 'x' and 'y' must be numbers (pixels)"}});
      const double x = j["x"], y = j["y"];
      if (!(x >= 0 && y >= 0 && x < 1e5 && y < 1e5)) return ReplyJson(res, 400, {{"error", "the point is outside the image"}});
      points_[crop] = {{"x", x}, {"y", y}};
    }
    Save();
    ReplyJson(res, 200, {{"ok", true}, {"points", points_.size()}});
  });
}

int PointPicker::Bind(const std::string& host, int port) {
  if (port == 0) return http_.bind_to_any_port(host);
  if (!http_.bind_to_port(host, port)) throw std::runtime_error("cannot bind " + host + ":" + std::to_string(port));
  return port;
}

void PointPicker::Save() {
  // crops_dir lets `percal design` find each crop's metadata (its camera and panorama).
  common::WriteFileAtomically(points_path_.string(),
                              nlohmann::json{{"format", "percal-points"}, {"version", 1},
                                             {"crops_dir", std::filesystem::absolute(crops_dir_).string()}, {"points", points_}}
                                      .dump(2) +
                                  "\n");
}

PanoramaPicker::PanoramaPicker(const std::filesystem::path& previews_dir, const std::vector<std::string>& panoramas,
                               const std::filesystem::path& picks_path, const std::filesystem::path& web_dir, PickCheck check)
    : previews_dir_(previews_dir), picks_path_(picks_path), panoramas_(panoramas), check_(std::move(check)) {
  if (panoramas_.empty()) throw std::invalid_argument("no panoramas to pick on");
  if (std::filesystem::exists(picks_path)) {
    std::ifstream in(picks_path);
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(in);
    } catch (const nlohmann::json::parse_error& e) {
      throw std::invalid_argument("ground picks file '" + picks_path.string() + "' is not valid JSON: " + e.what());
    }
    if (!j.is_object() || j.value("format", "") != "percal-ground-picks" || !j.contains("panoramas") || !j["panoramas"].is_object())
      throw std::invalid_argument("'" + picks_path.string() + "' is not a percal-ground-picks file");
    picks_ = j["panoramas"];
  }
  if (!std::filesystem::is_regular_file(web_dir / "pick_panorama.html")) throw std::invalid_argument("web client not found in " + web_dir.string());

  http_.set_payload_max_length(64 * 1024);
  http_.set_mount_point("/static", web_dir.string());
  http_.Get("/", [web_dir](const httplib::Request&, httplib::Response& res) { ReplyFile(res, web_dir, "pick_panorama.html", false); });
  http_.Get("/api/panoramas", [this](const httplib::Request&, httplib::Response& res) {
    std::lock_guard lock(mu_);
    nlohmann::json out = nlohmann::json::array();
    for (const auto& p : panoramas_) out.push_back({{"name", p}, {"picks", picks_.contains(p) ? picks_[p] : nlohmann::json::array()}});
    ReplyJson(res, 200, out);
  });
  http_.Get(R"(/api/panorama/([^/]+))", [this](const httplib::Request& req, httplib::Response& res) {
    const std::string name = req.matches[1];
    if (std::find(panoramas_.begin(), panoramas_.end(), name) == panoramas_.end()) return ReplyJson(res, 404, {{"error", "no such panorama"}});
    ReplyFile(res, previews_dir_, name + ".jpg", true);
  });
  // The whole pick list of one panorama, replacing the old one.
  http_.Post("/api/picks", [this](const httplib::Request& req, httplib::Response& res) {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(req.body);
    } catch (const nlohmann::json::parse_error&) {
      return ReplyJson(res, 400, {{"error", "malformed JSON body"}});
    }
    if (!j.is_object() || !j.contains("panorama") || !j["panorama"].is_string() || !j.contains("picks") || !j["picks"].is_array())
      return ReplyJson(res, 400, {{"error", "need 'panorama' (string) and 'picks' (list)"}});
    const std::string name = j["panorama"];
    if (std::find(panoramas_.begin(), panoramas_.end(), name) == panoramas_.end()) return ReplyJson(res, 404, {{"error", "no such panorama"}});
    nlohmann::json list = nlohmann::json::array();
    for (const auto& p : j["picks"]) {
      if (!p.is_object() || !p.contains("lon_deg") || !p.contains("lat_deg") || !p.contains("radius_deg") || !p["lon_deg"].is_number() ||
          !p["lat_deg"].is_number() || !p["radius_deg"].is_number())
        return ReplyJson(res, 400, {{"error", "each pick needs numbers lon_deg, lat_deg, radius_deg"}});
      const nlohmann::json pick = {{"lon_deg", p["lon_deg"]}, {"lat_deg", p["lat_deg"]}, {"radius_deg", p["radius_deg"]}};
      if (const std::string why = check_(pick); !why.empty()) return ReplyJson(res, 400, {{"error", why}});
      list.push_back(pick);
    }
    std::lock_guard lock(mu_);
    picks_[name] = list;
    Save();
    ReplyJson(res, 200, {{"ok", true}, {"picks", list.size()}});
  });
}

int PanoramaPicker::Bind(const std::string& host, int port) {
  if (port == 0) return http_.bind_to_any_port(host);
  if (!http_.bind_to_port(host, port)) throw std::runtime_error("cannot bind " + host + ":" + std::to_string(port));
  return port;
}

void PanoramaPicker::Save() {
  common::WriteFileAtomically(picks_path_.string(),
                              nlohmann::json{{"format", "percal-ground-picks"}, {"version", 1}, {"panoramas", picks_}}.dump(1) + "\n");
}

}  // namespace percal::study_server
