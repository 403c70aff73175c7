#include "stimuli/stimulus_set.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include "stimuli/align.h"
#include "common/atomic_file.h"
#include "common/stimulus_manifest.h"
#include "common/shard_of_pair.h"
#include "stimuli/camera_json.h"
#include "stimuli/composite.h"
#include "stimuli/contact_sheet.h"
#include "stimuli/display_transform.h"
#include "stimuli/equirect_sampler.h"
#include "stimuli/image_writer.h"
#include "stimuli/lens_warp.h"
#include "stimuli/progress_bar.h"
#include "stimuli/render_layers.h"
#include "stimuli/stimulus_quality.h"

namespace percal::stimuli {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

Placement PlaceObject(const camera::Camera& cam, const DesignPair& pair) {
  Placement pl;
  pl.ground_point = GroundPointThroughPixel(cam, pair.insertion_pixel);
  pl.height_m = HeightForImageFraction(cam, pl.ground_point, pair.height_fraction);
  pl.rotation_z = camera::Deg2Rad(pair.rotation_deg);
  return pl;
}

// The shared progress bar (progress_bar.h), stepped from several worker threads.
class Progress {
 public:
  Progress(int total, bool enabled) : bar_(total, "pairs", enabled) {}
  void Step() {
    std::lock_guard<std::mutex> lock(mutex_);
    bar_.Step();
  }

 private:
  std::mutex mutex_;
  ProgressBar bar_;
};

// Loaded panoramas, shared between workers.
class PanoramaCache {
 public:
  std::shared_ptr<const EquirectSampler> Get(const std::string& path) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto& s = samplers_[path];
    if (!s) s = std::make_shared<const EquirectSampler>(LoadPanorama(path));
    return s;
  }

 private:
  std::mutex mutex_;
  std::map<std::string, std::shared_ptr<const EquirectSampler>> samplers_;
};

OIIO::ImageBuf LayersInTargetLens(const RenderJob& job) {
  OIIO::ImageBuf layers = LoadRenderLayers(job.output, job.border);
  if (job.equirect) return WarpToUnified(layers, *job.equirect, job.cam);
  return layers;
}

std::string PairRecordPath(const fs::path& out, const std::string& id) { return (out / "pairs" / (id + ".json")).string(); }

bool PairFinished(const fs::path& out, const std::string& id) {
  const std::string path = PairRecordPath(out, id);
  if (!fs::exists(path)) return false;
  std::ifstream in(path);
  try {
    const json r = json::parse(in);
    return fs::exists(out / r.at("images").at("gt").get<std::string>()) && fs::exists(out / r.at("images").at("perturbed").get<std::string>());
  } catch (const std::exception&) {
    return false;
  }
}

void FinishPair(const DesignPair& pair, const RenderJob& gt_job, const RenderJob& p_job, const fs::path& out, PanoramaCache& panoramas,
                const RenderSetOptions& options) {
  const std::string& ext = options.image_extension;
  const ComposedPair c = ComposePair(pair, gt_job, p_job, *panoramas.Get(pair.panorama.path));
  const OIIO::ImageBuf &gt = c.gt_layers, &pert = c.perturbed_layers;
  const DisplayTransform transform =
      ChooseDisplayTransform(options.tone_curve, options.exposure, c.gt_linear, c.perturbed_linear, c.background, &gt, &pert);
  const OIIO::ImageBuf gt_image = ApplyDisplayTransform(c.gt_linear, transform);
  const OIIO::ImageBuf p_image = ApplyDisplayTransform(c.perturbed_linear, transform);
  const ShadowProbe gt_probe = MakeShadowProbe(transform, gt, c.background), p_probe = MakeShadowProbe(transform, pert, c.background);
  const std::string gt_rel = "images/" + pair.id + "_gt" + ext, p_rel = "images/" + pair.id + "_perturbed" + ext;
  WriteImageAtomic(gt_image, (out / gt_rel).string(), 95);
  WriteImageAtomic(p_image, (out / p_rel).string(), 95);
  json record = {{"id", pair.id}, {"kind", pair.kind}, {"experiment", pair.experiment},
                 {"panorama", fs::path(pair.panorama.path).filename().string()},
                 {"scene", {{"type", pair.panorama.scene.type}, {"indoor", pair.panorama.scene.indoor}, {"tags", pair.panorama.scene.tags}}},
                 {"gt_camera", CameraToJson(pair.gt)}, {"perturbed_camera", CameraToJson(pair.perturbed)},
                 {"deltas", pair.Deltas()}, {"perturbed", pair.perturbed_params},
                 {"object", {{"name", pair.object.name}, {"rotation_deg", pair.rotation_deg}}},
                 {"insertion_pixel", {pair.insertion_pixel.x(), pair.insertion_pixel.y()}},
                 {"object_height_fraction", pair.height_fraction}, {"mean_brightness", MeanBrightness(gt_image)},
                 {"sentinel", pair.sentinel.empty() ? json(nullptr) : json(pair.sentinel)},
                 {"images", {{"gt", gt_rel}, {"perturbed", p_rel}}}, {"display_transform", transform.ToJson()},
                 {"quality", {{"gt", MeasureQuality(gt_image, gt, &gt_probe).ToJson()}, {"perturbed", MeasureQuality(p_image, pert, &p_probe).ToJson()}}}};
  common::WriteFileAtomically(PairRecordPath(out, pair.id), record.dump() + "\n");
}

void WriteManifest(const Design& design, const fs::path& out) {
  std::string lines;
  for (const auto& p : design.pairs) {
    if (!PairFinished(out, p.id)) continue;
    std::ifstream in(PairRecordPath(out, p.id));
    lines += json::parse(in).dump() + "\n";
  }
  common::WriteFileAtomically((out / "manifest.jsonl").string(), lines);
}

}  // namespace

ComposedPair ComposePair(const DesignPair& pair, const RenderJob& gt_job, const RenderJob& p_job, const EquirectSampler& panorama) {
  ComposedPair c;
  c.gt_layers = LayersInTargetLens(gt_job);
  c.perturbed_layers = LayersInTargetLens(p_job);
  if (pair.sentinel.empty()) {
    c.perturbed_layers = ApplyAlignment(c.perturbed_layers, ComputeAlignment(c.gt_layers, c.perturbed_layers));
  } else if (MaskBounds(c.gt_layers).Empty() || MaskBounds(c.perturbed_layers).Empty()) {
    throw std::runtime_error("the object is not visible in the render");
  }
  c.background = panorama.RenderCamera(pair.gt);
  c.gt_linear = CompositeLinear(c.gt_layers, c.background);
  c.perturbed_linear = CompositeLinear(c.perturbed_layers, c.background);
  return c;
}

std::pair<RenderJob, RenderJob> JobsForPair(const DesignPair& pair, const RenderSettings& settings) {
  RenderJob gt, p;
  for (RenderJob* job : {&gt, &p}) {
    const bool is_gt = job == &gt;
    job->id = pair.id + (is_gt ? "_gt" : "_perturbed");
    job->cam = is_gt ? pair.gt : pair.perturbed;
    if (const auto why = job->cam.Check(); !why.empty()) throw std::invalid_argument(pair.id + ": invalid camera: " + why);
    job->panorama = pair.panorama.path;
    ObjectSpec object{pair.object.name, pair.object.mesh};
    job->object = object;
    job->placement = PlaceObject(job->cam, pair);
    job->settings = settings;
    job->seed = int(pair.render_seed % 1000003);
  }
  if (pair.sentinel == "tilted") p.placement.tilt = camera::Deg2Rad(pair.sentinel_amount);
  if (pair.sentinel == "floating") p.placement.lift_m = pair.sentinel_amount * p.placement.height_m;
  PrepareJobGeometry(gt);
  PrepareJobGeometry(p);
  return {gt, p};
}

RenderSetReport RenderStimulusSet(const Design& design, const RenderSetOptions& options) {
  if (options.workers < 1) throw std::invalid_argument("--workers must be >= 1");
  if (options.shard_count < 1 || options.shard < 1 || options.shard > options.shard_count)
    throw std::invalid_argument("--shard K/N needs 1 <= K <= N");
  if (options.out_dir.empty()) throw std::invalid_argument("give an output folder");
  RenderSettings settings = options.settings;
  if (options.samples) settings.samples = *options.samples;
  if (settings.samples < 1) throw std::invalid_argument("--samples must be >= 1");
  if (settings.base_samples < 0) throw std::invalid_argument("--base-samples must be >= 0");
  if (!IsBaseScale(settings.base_scale)) throw std::invalid_argument("--base-scale must be 1, 2 or 4");
  if (!(settings.adaptive_threshold >= 0)) throw std::invalid_argument("adaptive threshold must be >= 0");
  if (options.tone_curve == ToneCurve::kFilmic) FilmicConfigPath();  // throws when the OCIO config is missing
  FindBlender(options.blender);  // Blender missing or too old: fail before anything is written
  const fs::path out = fs::absolute(options.out_dir);

  // This shard's pairs and their jobs, validated before anything is written.
  struct Work {
    const DesignPair* pair;
    RenderJob gt, perturbed;
  };
  std::vector<Work> all;
  std::set<std::string> ids;
  for (size_t i = 0; i < design.pairs.size(); ++i) {
    if (common::ShardOfPair(static_cast<int>(i), options.shard_count) != options.shard) continue;
    const DesignPair& pair = design.pairs[i];
    if (!ids.insert(pair.id).second) throw std::invalid_argument("design has two pairs with id " + pair.id);
    if (!fs::is_regular_file(pair.panorama.path)) throw std::invalid_argument(pair.id + ": panorama not found: " + pair.panorama.path);
    if (!pair.object.mesh.empty() && !fs::is_regular_file(pair.object.mesh))
      throw std::invalid_argument(pair.id + ": mesh not found: " + pair.object.mesh);
    if (pair.object.mesh.empty() && std::find(BuiltinObjects().begin(), BuiltinObjects().end(), pair.object.name) == BuiltinObjects().end())
      throw std::invalid_argument(pair.id + ": unknown object '" + pair.object.name + "'");
    if (!(pair.height_fraction > 0 && pair.height_fraction < 1)) throw std::invalid_argument(pair.id + ": object height fraction must be in (0, 1)");
    try {
      auto [g, p] = JobsForPair(pair, settings);
      all.push_back({&pair, g, p});
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(pair.id + ": " + e.what());
    }
  }
  if (fs::exists(out / "pairs") && !fs::is_empty(out / "pairs") && !options.resume)
    throw std::invalid_argument(out.string() + " already holds a stimulus set: pass --resume to continue it, or choose another folder");

  fs::create_directories(out / "images");
  fs::create_directories(out / "pairs");
  fs::create_directories(out / ".work");
  RenderSetReport report;
  report.total = int(all.size());
  std::vector<Work*> pending;
  for (auto& w : all) {
    if (PairFinished(out, w.pair->id)) {
      ++report.skipped;
      continue;
    }
    w.gt.output = (out / ".work" / (w.gt.id + ".exr")).string();
    w.perturbed.output = (out / ".work" / (w.perturbed.id + ".exr")).string();
    pending.push_back(&w);
  }

  PanoramaCache panoramas;
  Progress progress(int(pending.size()), options.progress);
  std::mutex mutex;
  const int workers = std::min<int>(options.workers, std::max<size_t>(1, pending.size()));
  const int hw = std::max(1u, std::thread::hardware_concurrency());
  auto run_worker = [&](int w) {
    std::vector<RenderJob> jobs;
    std::map<std::string, Work*> by_job;
    std::vector<Work*> mine;
    for (size_t i = w; i < pending.size(); i += workers) mine.push_back(pending[i]);
    // Pairs that share a panorama back to back: Blender keeps the world and its importance map.
    std::stable_sort(mine.begin(), mine.end(), [](const Work* a, const Work* b) { return a->pair->panorama.path < b->pair->panorama.path; });
    for (Work* work : mine) {
      for (RenderJob* j : {&work->gt, &work->perturbed}) {
        RenderJob copy = *j;
        if (copy.settings.threads == 0) copy.settings.threads = std::max(1, hw / workers);
        jobs.push_back(copy);
        by_job[j->id] = work;
      }
    }
    std::map<Work*, int> done_jobs;
    std::set<Work*> finished;
    auto finish = [&](Work* work) {
      try {
        FinishPair(*work->pair, work->gt, work->perturbed, out, panoramas, options);
        if (!options.keep_renders) RemoveRender(work->gt.output), RemoveRender(work->perturbed.output);
        std::lock_guard<std::mutex> lock(mutex);
        ++report.rendered;
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mutex);
        report.failures.push_back({work->pair->id, e.what()});
      }
      finished.insert(work);
      progress.Step();
    };
    BlenderOptions blender = options.blender;
    blender.work_dir = (out / ".work").string();
    std::map<std::string, JobOutcome> outcome;
    try {
      outcome = RunBlenderJobs(jobs, blender, [&](const std::string& id) {
        auto it = by_job.find(id);
        if (it == by_job.end()) return;
        if (++done_jobs[it->second] == 2) finish(it->second);
      });
    } catch (const std::exception& e) {
      for (const auto& j : jobs) outcome[j.id] = {false, e.what(), 0};
    }
    for (const auto& [job_id, o] : outcome) {
      Work* work = by_job[job_id];
      if (o.ok || finished.count(work)) continue;
      {
        std::lock_guard<std::mutex> lock(mutex);
        report.failures.push_back({work->pair->id, job_id + ": " + o.reason + " (after " + std::to_string(o.attempts) + " attempts)"});
      }
      finished.insert(work);
      progress.Step();
    }
    // A job whose partner was retried in a later process: finish the pair now.
    for (auto& [work, n] : done_jobs)
      if (!finished.count(work) && fs::exists(work->gt.output) && fs::exists(work->perturbed.output)) finish(work);
  };
  std::vector<std::thread> threads;
  for (int w = 0; w < workers && !pending.empty(); ++w) threads.emplace_back(run_worker, w);
  for (auto& t : threads) t.join();

  WriteManifest(design, out);
  const std::vector<json> manifest = ReadManifest(out.string());
  report.quality = SummarizeSetQuality(manifest);
  if (!manifest.empty()) {
    try {
      WriteContactSheet(out.string(), manifest, (out / "contact_sheet.jpg").string());
    } catch (const std::exception& e) {
      std::cerr << "warning: no contact sheet: " << e.what() << "\n";
    }
  }
  std::string failures;
  std::sort(report.failures.begin(), report.failures.end());
  for (const auto& [id, reason] : report.failures) failures += json({{"id", id}, {"reason", reason}}).dump() + "\n";
  if (!failures.empty())
    common::WriteFileAtomically((out / "failures.jsonl").string(), failures);
  else if (fs::exists(out / "failures.jsonl"))
    fs::remove(out / "failures.jsonl");
  return report;
}

std::vector<json> ReadManifest(const std::string& set_dir) {
  std::vector<json> records;
  for (auto& entry : common::ReadStimulusManifest(common::ManifestPathOfSet(set_dir))) records.push_back(std::move(entry.record));
  return records;
}

int MergeStimulusSets(const std::vector<std::string>& sets, const std::string& out_dir) {
  if (sets.empty()) throw std::invalid_argument("give the stimulus sets to merge");
  const fs::path out(out_dir);
  std::map<std::string, json> records;
  std::map<std::string, std::string> origin;
  for (const auto& set : sets) {
    for (const json& r : ReadManifest(set)) {
      const std::string id = r.at("id");
      if (records.count(id) && records[id] != r)
        throw std::invalid_argument("pair " + id + " differs between " + origin[id] + " and " + set);
      records[id] = r, origin[id] = set;
    }
  }
  fs::create_directories(out / "images");
  fs::create_directories(out / "pairs");
  std::string lines;
  for (const auto& [id, r] : records) {
    for (const char* key : {"gt", "perturbed"}) {
      const std::string rel = r.at("images").at(key);
      const fs::path src = fs::path(origin[id]) / rel, dst = out / rel;
      if (fs::equivalent(fs::path(origin[id]), out)) continue;
      if (!fs::exists(src)) throw std::invalid_argument("missing image " + src.string());
      if (fs::exists(dst)) fs::remove(dst);
      std::error_code ec;
      fs::create_hard_link(src, dst, ec);
      if (ec) fs::copy_file(src, dst);
    }
    common::WriteFileAtomically((out / "pairs" / (id + ".json")).string(), r.dump() + "\n");
    lines += r.dump() + "\n";
  }
  common::WriteFileAtomically((out / "manifest.jsonl").string(), lines);
  return int(records.size());
}

}  // namespace percal::stimuli
