// `percal pick`: small browser tools to mark where objects may stand.
//
// PointPicker: the ground insertion point of each background crop. Points are written to a JSON file after every click (temporary file,
// then rename), in the pixel convention of camera/camera.h (continuous coordinates, origin
// at the top-left corner of the top-left pixel):
//   {"format": "percal-points", "version": 1, "points": {"<crop file name>": {"x": 301.5, "y": 290.0}}}
//
// PanoramaPicker (`percal pick --panoramas`): ground spots on whole panoramas, shown as
// equirectangular previews; each click adds a spot (longitude, latitude, radius in degrees,
// the panorama's frame: stimuli/ground_picks.h), a click on a spot removes it. The file is
// rewritten (temporary file, then rename) after every change:
//   {"format": "percal-ground-picks", "version": 1, "panoramas": {"<file>": [{"lon_deg", "lat_deg", "radius_deg"}]}}
#pragma once

#include <httplib.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

namespace percal::study_server {

class PointPicker {
 public:
  // Lists the .png/.jpg/.jpeg files of `crops_dir`; reads `points_path` if it exists.
  PointPicker(const std::filesystem::path& crops_dir, const std::filesystem::path& points_path, const std::filesystem::path& web_dir);
  int Bind(const std::string& host, int port);
  bool Run() { return http_.listen_after_bind(); }
  void Stop() {
    if (http_.is_running()) http_.stop();
  }
  const std::vector<std::string>& crops() const { return crops_; }

 private:
  void Save();  // under mu_

  std::filesystem::path crops_dir_, points_path_;
  std::vector<std::string> crops_;
  std::mutex mu_;
  nlohmann::json points_ = nlohmann::json::object();
  httplib::Server http_;
};

class PanoramaPicker {
 public:
  // Checks one pick ({"lon_deg", "lat_deg", "radius_deg"}); empty when valid, else why not.
  using PickCheck = std::function<std::string(const nlohmann::json& pick)>;
  // previews_dir holds one JPEG per panorama, named <panorama file name>.jpg; `panoramas` are
  // the panorama file names. Reads `picks_path` if it exists.
  PanoramaPicker(const std::filesystem::path& previews_dir, const std::vector<std::string>& panoramas,
                 const std::filesystem::path& picks_path, const std::filesystem::path& web_dir, PickCheck check);
  int Bind(const std::string& host, int port);
  bool Run() { return http_.listen_after_bind(); }
  void Stop() {
    if (http_.is_running()) http_.stop();
  }
  const std::vector<std::string>& panoramas() const { return panoramas_; }

 private:
  void Save();  // under mu_

  std::filesystem::path previews_dir_, picks_path_;
  std::vector<std::string> panoramas_;
  PickCheck check_;
  std::mutex mu_;
  nlohmann::json picks_ = nlohmann::json::object();
  httplib::Server http_;
};

}  // namespace percal::study_server
