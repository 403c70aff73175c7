// percal pick: insertion points on crops, or ground spots on whole panoramas, in the browser.
// Its own file: the panorama previews need image I/O, so pick runs in percal-image.
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <iostream>

#include "cli/commands.h"
#include "cli/run_cli.h"
#include "cli/stop_on_signal.h"
#include "stimuli/display_transform.h"
#include "stimuli/ground_picks.h"
#include "stimuli/image_writer.h"
#include "study_server/point_picker.h"
#include "study_server/study_server.h"

namespace percal::cli {

namespace {

// Equirectangular JPEG previews of the panoramas in `dir` (Filmic, the panorama's log-average
// to middle grey) in `out`, named <file>.jpg; returns the panorama file names.
std::vector<std::string> WritePanoramaPreviews(const std::filesystem::path& dir, const std::filesystem::path& out) {
  if (!std::filesystem::is_directory(dir)) throw UsageError("panorama folder '" + dir.string() + "' does not exist");
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (e.is_regular_file() && (ext == ".exr" || ext == ".hdr" || ext == ".png" || ext == ".jpg" || ext == ".jpeg"))
      names.push_back(e.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  if (names.empty()) throw UsageError("no panoramas (.exr, .hdr, .png, .jpg) in '" + dir.string() + "'");
  for (const auto& name : names) {
    const OIIO::ImageBuf linear = stimuli::LoadLinearImage((dir / name).string());
    const auto t = stimuli::ChooseDisplayTransform(stimuli::ToneCurve::kFilmic, {stimuli::ExposureRule::Kind::kBackground, 0}, linear,
                                                   linear, linear, nullptr, nullptr);
    stimuli::WriteImageAtomic(stimuli::ApplyDisplayTransform(linear, t), (out / (name + ".jpg")).string(), 95);
  }
  return names;
}

}  // namespace

int RunPick(int argc, char** argv) {
  CLI::App app{"Mark where objects may stand, in the browser: an insertion point on each crop, or ground spots on whole panoramas",
               "pick"};
  std::string crops_dir, points_path, panoramas_dir, picks_path, host = "127.0.0.1", web_dir;
  int port = 8081;
  app.add_option("CROPS_DIR", crops_dir, "folder of background crops (.png/.jpg): click one insertion point per crop");
  app.add_option("--points", points_path, "with CROPS_DIR: points JSON file (read if present, rewritten after every click)");
  app.add_option("--panoramas", panoramas_dir,
                 "folder of equirectangular panoramas: click ground spots (longitude, latitude, radius) on each; "
                 "percal design --ground-picks samples cameras that see them");
  app.add_option("--picks", picks_path, "with --panoramas: ground picks JSON file (read if present, rewritten after every change)");
  app.add_option("--port", port, "TCP port (0: any free port)")->capture_default_str();
  app.add_option("--host", host, "address to listen on")->capture_default_str();
  app.add_option("--web-dir", web_dir, "web client folder");
  return RunCli(app, argc, argv, [&] {
    using namespace percal::study_server;
    const std::filesystem::path web = web_dir.empty() ? DefaultWebDir() : std::filesystem::path(web_dir);
    if (!panoramas_dir.empty()) {
      if (!crops_dir.empty() || !points_path.empty()) throw UsageError("give either CROPS_DIR --points FILE or --panoramas DIR --picks FILE");
      if (picks_path.empty()) throw UsageError("--panoramas needs --picks FILE");
      // Block SIGINT/SIGTERM before OpenImageIO starts its worker threads, so only
      // StopOnSignal's thread takes them and the previews folder is removed on the way out.
      sigset_t signals;
      sigemptyset(&signals);
      sigaddset(&signals, SIGINT);
      sigaddset(&signals, SIGTERM);
      pthread_sigmask(SIG_BLOCK, &signals, nullptr);
      const std::filesystem::path previews =
          std::filesystem::temp_directory_path() / ("percal_pick_previews_" + std::to_string(::getpid()));
      std::filesystem::create_directories(previews);
      struct Cleanup {
        std::filesystem::path p;
        ~Cleanup() {
          std::error_code ignored;
          std::filesystem::remove_all(p, ignored);
        }
      } cleanup{previews};
      const auto names = WritePanoramaPreviews(panoramas_dir, previews);
      PanoramaPicker picker(previews, names, picks_path, web, [](const nlohmann::json& j) {
        return stimuli::CheckGroundPick({j["lon_deg"].get<double>(), j["lat_deg"].get<double>(), j["radius_deg"].get<double>()});
      });
      const int bound = picker.Bind(host, port);
      StopOnSignal(picker);
      std::cout << "percal pick: " << names.size() << " panoramas; open http://" << host << ":" << bound << "/" << std::endl;
      picker.Run();
      return;
    }
    if (crops_dir.empty() || points_path.empty()) throw UsageError("give CROPS_DIR --points FILE (crops) or --panoramas DIR --picks FILE");
    PointPicker picker(crops_dir, points_path, web);
    const int bound = picker.Bind(host, port);
    StopOnSignal(picker);
    std::cout << "percal pick: " << picker.crops().size() << " crops; open http://" << host << ":" << bound << "/" << std::endl;
    picker.Run();
  });
}

}  // namespace percal::cli
