// percal dataset: N crops per panorama with sampled cameras, or regeneration from metadata.
#include <fstream>

#include "cli/commands.h"
#include "cli/crop_options.h"
#include "cli/run_cli.h"
#include "stimuli/crop_dataset.h"
#include "stimuli/progress_bar.h"

namespace percal::cli {

int RunDataset(int argc, char** argv) {
  CLI::App app{"Sample a crop dataset from a folder of panoramas (or regenerate one from its metadata)", "dataset"};
  std::string pano_dir, out_dir, config_path, metadata, filter = "aa", tonemap = "none", ext = "jpg";
  int height = 0;
  bool progress = false;
  stimuli::DatasetOptions options;
  app.add_option("PANO_DIR", pano_dir, "folder of equirectangular panoramas")->required();
  app.add_option("--out", out_dir, "output folder (created if missing)")->required();
  app.add_option("--per-pano", options.per_pano, "crops per panorama")->capture_default_str();
  app.add_option("--seed", options.seed, "random seed")->capture_default_str();
  app.add_option("--config", config_path, "sampler config JSON (camera/camera_distribution_sampler.h keys)");
  app.add_option("--height", height, "crop height in px (overrides the config's)");
  auto* meta_opt = app.add_option("--metadata", metadata, "regenerate the crops of these records (a .json file or a folder of them)");
  meta_opt->excludes(app.get_option("--per-pano"))->excludes(app.get_option("--seed"));
  app.add_option("--format", ext, "crop image format")->check(CLI::IsMember({"jpg", "png"}))->capture_default_str();
  app.add_flag("--progress", progress, "draw the progress bar even when stderr is not a terminal");
  AddCropOptions(app, &options.crop, &filter, &tonemap);
  return RunCli(app, argc, argv, [&] {
    ResolveCropOptions(filter, tonemap, &options.crop);
    if (!config_path.empty()) {
      std::ifstream in(config_path);
      if (!in) throw UsageError("cannot read sampler config '" + config_path + "'");
      nlohmann::json j;
      try {
        in >> j;
      } catch (const std::exception& e) {
        throw UsageError("sampler config '" + config_path + "' is not valid JSON: " + e.what());
      }
      options.sampler = camera::CameraDistributionConfig::FromJson(j);
    }
    if (app.count("--height")) {
      if (height < 2 || height > 65536) throw UsageError("--height must be in [2, 65536]");
      options.sampler.height = height;
    }
    options.image_extension = "." + ext;
    options.progress = progress || stimuli::ProgressBar::StderrIsTerminal();
    const stimuli::DatasetSummary s = *meta_opt ? stimuli::RegenerateDataset(pano_dir, metadata, out_dir, options)
                                                : stimuli::GenerateDataset(pano_dir, out_dir, options);
    std::cout << "wrote " << s.crops << " crops from " << s.panoramas << " panoramas to " << out_dir << "\n";
  });
}

}  // namespace percal::cli
