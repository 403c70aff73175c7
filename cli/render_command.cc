// percal render: renders a design into a stimulus set; percal merge-sets: combines sets.
#include <iostream>

#include "cli/commands.h"
#include "cli/run_cli.h"
#include "stimuli/stimulus_set.h"

namespace percal::cli {

int RunRender(int argc, char** argv) {
  CLI::App app{"Render a design into a stimulus set (images + manifest.jsonl) with Blender Cycles", "render"};
  std::string design_path, shard = "1/1";
  stimuli::RenderSetOptions o;
  int samples = 0;
  app.add_option("design", design_path, "design file (percal design)")->required();
  app.add_option("--out,-o", o.out_dir, "stimulus set folder")->required();
  app.add_option("--workers,-j", o.workers, "Blender processes in parallel")->capture_default_str();
  app.add_option("--shard", shard, "render shard K of N (1-based), e.g. 2/8")->capture_default_str();
  app.add_option("--samples", samples, "Cycles samples per pixel on the object and its contact shadow (default 160)");
  app.add_option("--base-samples", o.settings.base_samples,
                 "samples per pixel on the rest of the object's region, where only fainter shadow falls (0: --samples everywhere)")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--base-scale", o.settings.base_scale,
                 "the rest of the region renders at 1/N of the resolution, its soft shadow interpolated back up (1, 2 or 4)")
      ->capture_default_str();
  app.add_option("--threads", o.settings.threads, "Cycles threads per Blender worker (0: this machine's cores / workers)")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--adaptive-threshold", o.settings.adaptive_threshold, "Cycles adaptive sampling noise threshold")->capture_default_str();
  app.add_option("--timeout", o.blender.job_timeout_s, "seconds one job may take before Blender is killed and retried")->capture_default_str();
  app.add_option("--retries", o.blender.retries, "extra attempts after a crash or time-out")->capture_default_str();
  app.add_option("--blender", o.blender.blender, "Blender executable (default $PERCAL_BLENDER or blender)");
  app.add_flag("--resume", o.resume, "continue an interrupted set: finished pairs are skipped");
  app.add_flag("!--no-progress", o.progress, "no progress bar");
  return RunCli(app, argc, argv, [&] {
    const auto slash = shard.find('/');
    try {
      if (slash == std::string::npos) throw std::invalid_argument("");
      o.shard = std::stoi(shard.substr(0, slash));
      o.shard_count = std::stoi(shard.substr(slash + 1));
    } catch (const std::exception&) {
      throw UsageError("--shard must look like K/N, e.g. 2/8");
    }
    if (samples) o.samples = samples;
    const stimuli::Design design = stimuli::LoadDesign(design_path);
    const auto report = stimuli::RenderStimulusSet(design, o);
    std::cout << "rendered " << report.rendered << ", skipped " << report.skipped << " finished, failed " << report.failures.size()
              << " of " << report.total << " pairs -> " << o.out_dir << "\n";
    for (const auto& [id, reason] : report.failures) std::cerr << "failed: " << id << ": " << reason << "\n";
    if (!report.failures.empty()) throw std::runtime_error(std::to_string(report.failures.size()) + " pairs failed (listed in failures.jsonl)");
  });
}

int RunMergeSets(int argc, char** argv) {
  CLI::App app{"Merge stimulus sets (e.g. the shards of one design) into one", "merge-sets"};
  std::vector<std::string> sets;
  std::string out;
  app.add_option("sets", sets, "stimulus set folders")->required();
  app.add_option("--out,-o", out, "merged set folder")->required();
  return RunCli(app, argc, argv, [&] {
    const int n = stimuli::MergeStimulusSets(sets, out);
    std::cout << "merged " << n << " pairs into " << out << "\n";
  });
}

}  // namespace percal::cli
