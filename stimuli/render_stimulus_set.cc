#include "stimuli/render_stimulus_set.h"

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include "common/atomic_file.h"
#include "common/shard_of_pair.h"
#include "stimuli/contact_sheet.h"
#include "stimuli/equirect_sampler.h"
#include "stimuli/ground_albedo.h"
#include "stimuli/progress_bar.h"
#include "stimuli/render_layers.h"
#include "stimuli/stimulus_pair_record.h"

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

// One pair to render: its design entry and its two jobs.
struct Work {
  const DesignPair* pair;
  RenderJob gt, perturbed;
};

RenderSettings CheckedSettings(const RenderSetOptions& options) {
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
  return settings;
}

// This shard's pairs and their jobs, validated before anything is written.
std::vector<Work> ShardWork(const Design& design, const RenderSetOptions& options, const RenderSettings& settings) {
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
  return all;
}

// The pending pairs, rendered by `workers` Blender processes at once; each worker finishes a
// pair (WritePairRecord) as soon as Blender reports both of its jobs, so a killed run keeps it.
class SetRenderer {
 public:
  SetRenderer(const RenderSetOptions& options, const fs::path& out, std::vector<Work*> pending, RenderSetReport& report)
      : options_(options), out_(out), pending_(std::move(pending)), report_(report), progress_(int(pending_.size()), options.progress),
        workers_(std::min<int>(options.workers, std::max<size_t>(1, pending_.size()))) {}

  void Run() {
    std::vector<std::thread> threads;
    for (int w = 0; w < workers_ && !pending_.empty(); ++w) threads.emplace_back([this, w] { RunWorker(w); });
    for (auto& t : threads) t.join();
  }

 private:
  void Finish(Work* work) {
    try {
      const PairEncoding encoding{options_.tone_curve, options_.exposure, options_.image_extension};
      WritePairRecord(*work->pair, work->gt, work->perturbed, *panoramas_.Get(work->pair->panorama.path), encoding, out_.string());
      if (!options_.keep_renders) RemoveRender(work->gt.output), RemoveRender(work->perturbed.output);
      std::lock_guard<std::mutex> lock(mutex_);
      ++report_.rendered;
    } catch (const std::exception& e) {
      Fail(work, e.what());
      return;
    }
    progress_.Step();
  }

  void Fail(Work* work, const std::string& why) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      report_.failures.push_back({work->pair->id, why});
    }
    progress_.Step();
  }

  void RunWorker(int w) {
    std::vector<Work*> mine;
    for (size_t i = w; i < pending_.size(); i += workers_) mine.push_back(pending_[i]);
    // Pairs that share a panorama back to back: Blender keeps the world and its importance map.
    std::stable_sort(mine.begin(), mine.end(), [](const Work* a, const Work* b) { return a->pair->panorama.path < b->pair->panorama.path; });
    const int hw = std::max(1u, std::thread::hardware_concurrency());
    std::vector<RenderJob> jobs;
    std::map<std::string, Work*> by_job;
    for (Work* work : mine)
      for (RenderJob* j : {&work->gt, &work->perturbed}) {
        RenderJob copy = *j;
        if (copy.settings.threads == 0) copy.settings.threads = std::max(1, hw / workers_);
        jobs.push_back(copy);
        by_job[j->id] = work;
      }
    std::map<Work*, int> done_jobs;
    std::set<Work*> finished;
    auto finish = [&](Work* work) {
      Finish(work);
      finished.insert(work);
    };
    BlenderOptions blender = options_.blender;
    blender.work_dir = (out_ / ".work").string();
    std::map<std::string, JobOutcome> outcome;
    try {
      outcome = RunBlenderJobs(jobs, blender, [&](const std::string& id) {
        auto it = by_job.find(id);
        if (it != by_job.end() && ++done_jobs[it->second] == 2) finish(it->second);
      });
    } catch (const std::exception& e) {
      for (const auto& j : jobs) outcome[j.id] = {false, e.what(), 0};
    }
    for (const auto& [job_id, o] : outcome) {
      Work* work = by_job[job_id];
      if (o.ok || finished.count(work)) continue;
      Fail(work, job_id + ": " + o.reason + " (after " + std::to_string(o.attempts) + " attempts)");
      finished.insert(work);
    }
    // A job whose partner was retried in a later process: finish the pair now.
    for (auto& [work, n] : done_jobs)
      if (!finished.count(work) && fs::exists(work->gt.output) && fs::exists(work->perturbed.output)) finish(work);
  }

  const RenderSetOptions& options_;
  const fs::path out_;
  const std::vector<Work*> pending_;
  RenderSetReport& report_;
  Progress progress_;
  const int workers_;
  PanoramaCache panoramas_;
  std::mutex mutex_;
};

// After a run: the manifest, the set's quality summary, its contact sheet and failures.jsonl
// (removed when nothing failed).
void WriteSetSummary(const Design& design, const fs::path& out, RenderSetReport& report) {
  WriteManifest(design, out.string());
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
}

}  // namespace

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
  // One ground for both images: the one under the object in the gt camera's background, which
  // both images show.
  if (!pair.panorama.path.empty())
    gt.ground_albedo = p.ground_albedo = GroundAlbedoAt(pair.panorama.path, gt.placement.ground_point, 2 * gt.placement.height_m);
  if (pair.sentinel == common::SentinelFault::kTilted) p.placement.tilt = camera::Deg2Rad(pair.sentinel_amount);
  if (pair.sentinel == common::SentinelFault::kFloating) p.placement.lift_m = pair.sentinel_amount * p.placement.height_m;
  PrepareJobGeometry(gt);
  PrepareJobGeometry(p);
  return {gt, p};
}

RenderSetReport RenderStimulusSet(const Design& design, const RenderSetOptions& options) {
  const RenderSettings settings = CheckedSettings(options);
  const fs::path out = fs::absolute(options.out_dir);
  std::vector<Work> all = ShardWork(design, options, settings);
  if (fs::exists(out / "pairs") && !fs::is_empty(out / "pairs") && !options.resume)
    throw std::invalid_argument(out.string() + " already holds a stimulus set: pass --resume to continue it, or choose another folder");

  fs::create_directories(out / "images");
  fs::create_directories(out / "pairs");
  fs::create_directories(out / ".work");
  RenderSetReport report;
  report.total = int(all.size());
  std::vector<Work*> pending;
  for (auto& w : all) {
    if (PairFinished(out.string(), w.pair->id)) {
      ++report.skipped;
      continue;
    }
    w.gt.output = (out / ".work" / (w.gt.id + ".exr")).string();
    w.perturbed.output = (out / ".work" / (w.perturbed.id + ".exr")).string();
    pending.push_back(&w);
  }
  SetRenderer(options, out, std::move(pending), report).Run();
  WriteSetSummary(design, out, report);
  return report;
}

}  // namespace percal::stimuli
