// percal render: renders a design into a stimulus set; percal check-set: lists its failing
// stimuli (exit 1 when any); percal merge-sets: combines sets.
#include <iostream>

#include "cli/commands.h"
#include "cli/run_cli.h"
#include "stimuli/merge_stimulus_sets.h"
#include "stimuli/render_stimulus_set.h"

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
  app.add_option("--samples", samples, "Cycles samples per pixel on the object and its contact shadow (default 1024)");
  app.add_option("--base-samples", o.settings.base_samples,
                 "samples per pixel on the rest of the object's region, where only fainter shadow falls (0: --samples everywhere)")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--base-scale", o.settings.base_scale,
                 "the rest of the region renders at 1/N of the resolution, its soft shadow interpolated back up (1, 2 or 4)")
      ->capture_default_str();
  app.add_option("--threads", o.settings.threads, "Cycles threads per Blender worker (0: this machine's cores / workers)")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--adaptive-threshold", o.settings.adaptive_threshold, "Cycles adaptive sampling noise threshold")->capture_default_str();
  app.add_option("--clamp-direct", o.settings.clamp_direct, "Cycles' clamp of direct light per sample (0: off)")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--clamp-indirect", o.settings.clamp_indirect, "Cycles' clamp of indirect light per sample (0: off)")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--timeout", o.blender.job_timeout_s, "seconds one job may take before Blender is killed and retried")->capture_default_str();
  app.add_option("--retries", o.blender.retries, "extra attempts after a crash or time-out")->capture_default_str();
  app.add_option("--blender", o.blender.blender, "Blender executable (default $PERCAL_BLENDER or blender)");
  std::string tonemap = "filmic", exposure = "auto";
  app.add_option("--tonemap", tonemap,
                 "tone curve: filmic (Blender's Filmic view, High Contrast look, through OpenColorIO: highlights roll off), filmic-base "
                 "(the view without a look) or clip (exposure, clip, sRGB)")
      ->capture_default_str();
  app.add_option("--exposure", exposure,
                 "auto (keyed on the object within 2 stops of the scene's metering; neither object nor background clips), background (the background's log-average to 0.18, "
                 "the old rule) or a fixed exposure in stops (EV)")
      ->capture_default_str();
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
    const auto curve = stimuli::ParseToneCurve(tonemap);
    if (!curve) throw UsageError("--tonemap must be filmic, filmic-base or clip, not '" + tonemap + "'");
    const auto rule = stimuli::ParseExposureRule(exposure);
    if (!rule) throw UsageError("--exposure must be auto, background or a number of stops, not '" + exposure + "'");
    o.tone_curve = *curve, o.exposure = *rule;
    const stimuli::Design design = stimuli::LoadDesign(design_path);
    const auto report = stimuli::RenderStimulusSet(design, o);
    std::cout << "rendered " << report.rendered << ", skipped " << report.skipped << " finished, failed " << report.failures.size()
              << " of " << report.total << " pairs -> " << o.out_dir << "\n";
    std::cout << stimuli::FormatSetQuality(report.quality, 20);
    if (!report.quality.problems.empty())
      std::cout << report.quality.problems.size() << " images miss a quality threshold: percal check-set " << o.out_dir
                << " lists them; contact_sheet.jpg shows the set\n";
    for (const auto& [id, reason] : report.failures) std::cerr << "failed: " << id << ": " << reason << "\n";
    if (!report.failures.empty()) throw std::runtime_error(std::to_string(report.failures.size()) + " pairs failed (listed in failures.jsonl)");
  });
}

int RunCheckSet(int argc, char** argv) {
  CLI::App app{"List the stimuli of a set that miss the quality thresholds (clipping, flat shading, cut by the frame, noise, speckle) and why",
               "check-set"};
  std::string set;
  stimuli::QualityThresholds t;
  app.add_option("set", set, "stimulus set folder (percal render)")->required();
  app.add_option("--max-object-clipped", t.max_object_clipped, "largest share of clipped object pixels")->capture_default_str();
  app.add_option("--min-shading-range", t.min_shading_range, "smallest 5th-95th percentile range of the object's luma")
      ->capture_default_str();
  app.add_option("--max-background-clipped", t.max_background_clipped, "largest share of clipped background pixels")
      ->capture_default_str();
  app.add_option("--max-noise", t.max_noise_rms, "largest noise on object and shadow, 8-bit levels RMS")->capture_default_str();
  app.add_option("--max-speckle", t.max_speckle, "largest share of object and shadow pixels off by > 16 levels")->capture_default_str();
  app.add_option("--min-object-pixels", t.min_object_pixels, "smallest object, pixels")->capture_default_str();
  app.add_option("--max-object-at-edge", t.max_object_at_edge,
                 "most object pixels on the frame's edge (the object cut by the frame; exp2a stands it near the left edge on purpose)")
      ->capture_default_str();
  int failing = 0;
  const int rc = RunCli(app, argc, argv, [&] {
    std::vector<nlohmann::json> manifest;
    try {
      manifest = stimuli::ReadManifest(set);
    } catch (const std::invalid_argument& e) {
      throw UsageError(e.what());
    }
    const auto q = stimuli::SummarizeSetQuality(manifest, t);
    std::cout << stimuli::FormatSetQuality(q, 1 << 30);
    if (!q.problems.empty()) {
      std::cout << q.problems.size() << " of " << 2 * manifest.size() << " images fail\n";
      failing = 1;
      return;
    }
    std::cout << "all " << 2 * manifest.size() << " images pass\n";
  });
  return rc ? rc : failing;  // 1: some images fail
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
