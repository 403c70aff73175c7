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

}  // namespace percal::study_server
