// `percal render`: a design -> a stimulus set (docs/formats.md: SET/manifest.jsonl + images/).
//
// Per pair: two Blender jobs (ground-truth and perturbed camera), then in C++ the lens warp
// (xi > 0), the alignment of the perturbed render to the ground-truth one, the composite on
// the shared background crop and one display transform (stimulus_pair_record.h). N workers each
// run one Blender process over their share of the pairs. Every file is written atomically; a
// pair is finished when SET/pairs/<id>.json exists, and --resume skips finished pairs.
// manifest.jsonl is rebuilt from the pair records (design order) after every run, so a killed
// run loses no finished pair. Pairs that still fail after the retries are listed in
// SET/failures.jsonl and reported. SET/contact_sheet.jpg shows the set (contact_sheet.h).
// Merging sets: merge_stimulus_sets.h.
//
// Shards: shard K of N (1-based) takes the design's pairs that common::ShardOfPair gives to
// K. Each shard writes a self-contained set; MergeStimulusSets combines them.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "stimuli/blender_driver.h"
#include "stimuli/design.h"
#include "stimuli/display_transform.h"
#include "stimuli/render_job.h"
#include "stimuli/set_quality.h"
#include "stimuli/stimulus_pair_record.h"

namespace percal::stimuli {

struct RenderSetOptions {
  std::string out_dir;
  int workers = 1;
  int shard = 1, shard_count = 1;  // 1-based K of N
  std::optional<int> samples;      // overrides RenderSettings::samples
  RenderSettings settings;
  bool resume = false;
  bool progress = true;            // progress bar with ETA on stderr
  BlenderOptions blender;
  std::string image_extension = ".jpg";
  ToneCurve tone_curve = ToneCurve::kFilmic;  // display_transform.h
  ExposureRule exposure;                       // auto
  bool keep_renders = false;  // leave the Blender renders in SET/.work (bench_stimulus_quality)
};

struct RenderSetReport {
  int total = 0, skipped = 0, rendered = 0;
  std::vector<std::pair<std::string, std::string>> failures;  // id, reason
  SetQuality quality;  // of the whole set after this run (set_quality.h); contact_sheet.jpg shows it
};

// Validates everything first (Blender, panoramas, meshes, cameras, insertion points, output
// folder) and throws std::invalid_argument / std::runtime_error before writing anything.
RenderSetReport RenderStimulusSet(const Design& design, const RenderSetOptions& options);

// The two render jobs of a pair (without output paths).
std::pair<RenderJob, RenderJob> JobsForPair(const DesignPair& pair, const RenderSettings& settings);

}  // namespace percal::stimuli
