// bench_stimulus_quality: the quality figures (stimuli/stimulus_quality.h) of default stimuli,
// one exp1 pair for each of the eight CC0 panoramas x seven built-in objects (56 pairs, 112
// images), rendered once by `percal render`'s path at its defaults with the shipped ground
// picks, and encoded twice from the same renders: percal's display transform (Filmic, auto
// exposure: the figures in the set's manifest) and the baseline, the map before issue 13
// (clip, the background's log-average to 0.18). Prints both distributions against the issue-13
// targets, the render time and the load average. Not run in CI (about an hour on 2 busy cores).
//
//   bench_stimulus_quality [width=512] [height=384] [samples: 0 = RenderSettings' default]
//                          [objects_per_panorama=7: fewer for a quick look, objects rotating over panoramas]
// PERCAL_BENCH_DIR=DIR keeps the set (DIR/new: manifest, images, contact_sheet.jpg, renders in
// .work) and writes the baseline's images and contact sheet to DIR/old; overview.jpg in both is
// the small sheet of docs/rendering.md. With PERCAL_BENCH_REENCODE=1
// as well, nothing is rendered: the kept renders are encoded again (WritePairRecord, as
// `percal render` does), for tuning the display transform.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>

#include "bench/bench_environment.h"
#include "stimuli/image_writer.h"
#include "stimuli/builtin_objects.h"
#include "stimuli/contact_sheet.h"
#include "stimuli/design.h"
#include "stimuli/equirect_sampler.h"
#include "stimuli/set_quality.h"
#include "stimuli/render_stimulus_set.h"

namespace fs = std::filesystem;
using namespace percal::stimuli;

namespace {

const char* const kPanoramas[] = {"city", "courtyard", "forest", "interior", "night", "studio", "sunrise", "sunset"};
// The built-in objects (stimuli/builtin_objects.h) and the Stanford bunny.
std::vector<std::string> BenchObjects() {
  std::vector<std::string> out = BuiltinObjects();
  out.push_back("stanford_bunny");
  return out;
}


// True when SET/pairs/<id>.json (the kept record) has the pair's insertion pixel, object turn
// and both cameras' pitch and yaw: the kept renders belong to this design.
bool SameDesignAsKept(const DesignPair& pair, const std::string& set_dir) {
  std::ifstream in(fs::path(set_dir) / "pairs" / (pair.id + ".json"));
  if (!in) return false;
  const nlohmann::json r = nlohmann::json::parse(in, nullptr, false);
  if (r.is_discarded()) return false;
  auto near = [](double a, double b) { return std::abs(a - b) < 1e-6; };
  const auto& px = r.value("insertion_pixel", nlohmann::json::array());
  return px.size() == 2 && near(px[0].get<double>(), pair.insertion_pixel.x()) && near(px[1].get<double>(), pair.insertion_pixel.y()) &&
         near(r.at("object").value("rotation_deg", 0.0), pair.rotation_deg) &&
         near(r.at("gt_camera").value("pitch_rad", 0.0), pair.gt.pitch) && near(r.at("gt_camera").value("yaw_rad", 0.0), pair.gt.yaw) &&
         near(r.at("perturbed_camera").value("pitch_rad", 0.0), pair.perturbed.pitch);
}

void PrintRow(const char* name, const SetQuality& old_q, const SetQuality& new_q, const char* target, double (*get)(const SetQuality&),
              const char* unit) {
  std::printf("| %s | %.2f%s | %.2f%s | %s |\n", name, get(old_q), unit, get(new_q), unit, target);
}

}  // namespace

int main(int argc, char** argv) {
  auto arg = [&](int i, double fallback) { return argc > i ? std::atof(argv[i]) : fallback; };
  const int width = int(arg(1, 512)), height = int(arg(2, 384));
  RenderSetOptions o;
  if (argc > 3 && arg(3, 0) > 0) o.samples = int(arg(3, 0));
  const int objects_per_panorama = std::clamp(int(arg(4, 7)), 1, 7);
  const char* keep = std::getenv("PERCAL_BENCH_DIR");
  const fs::path dir = keep && *keep ? fs::path(keep) : fs::temp_directory_path() / ("percal_bench_quality_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string world = "/usr/share/blender/datafiles/studiolights/world/";
  const std::string picks = std::string(PERCAL_SOURCE_DIR) + "/data/ground_picks/blender_cc0_worlds.json";

  // Drawn object by object across the panoramas (j outer) and rendered in strata of 8 (below),
  // so that a run cut short still covers every panorama, the overview's pairs (j = 0) first;
  // each pair's seed is its (i, j)'s.
  Design design;
  for (int j = 0; j < objects_per_panorama; ++j)
    for (int i = 0; i < 8; ++i) {
      const int k = i * objects_per_panorama + j;
      const char* pano = kPanoramas[i];
      const std::string object = BenchObjects()[(i + j) % BenchObjects().size()];
      std::ofstream((dir / "one.txt").string()) << world << pano << ".exr artificial outdoor\n";
      DesignConfig c;
      c.pairs = 1, c.width = width, c.height = height, c.seed = 1000 + k, c.sentinel_fraction = 0;
      c.panoramas = (dir / "one.txt").string();
      c.ground_picks = picks;
      c.objects = {{object, "", 1.0}};
      Design one;
      for (int attempt = 0; attempt < 4 && one.pairs.empty(); ++attempt) {
        c.seed += 100 * attempt;
        try {
          one = MakeDesign(c);
        } catch (const std::invalid_argument& e) {
          std::cerr << pano << " x " << object << ", seed " << c.seed << ": " << e.what() << "\n";
        }
      }
      if (one.pairs.empty()) continue;  // reported above; the table counts the pairs drawn
      one.pairs[0].id = std::string("q-") + pano + "-" + object;
      if (design.pairs.empty()) design.config = one.config;
      design.pairs.push_back(one.pairs[0]);
    }

  o.out_dir = (dir / "new").string();
  o.resume = true;
  o.keep_renders = true;
  const auto t0 = std::chrono::steady_clock::now();
  const std::string load_before = percal::bench::LoadAverages();
  const char* reencode = std::getenv("PERCAL_BENCH_REENCODE");
  RenderSetReport report;
  if (reencode && *reencode == '1' && keep && *keep) {
    fs::create_directories(fs::path(o.out_dir) / "images");  // a copy of the renders alone holds .work only
    for (const auto& pair : design.pairs) {
      auto [gt, pert] = JobsForPair(pair, o.settings);
      gt.output = (fs::path(o.out_dir) / ".work" / (gt.id + ".exr")).string();
      pert.output = (fs::path(o.out_dir) / ".work" / (pert.id + ".exr")).string();
      if (!fs::exists(gt.output) || !fs::exists(pert.output)) continue;
      // Renders kept from another design (the design code changed since) would be composited
      // on this design's crops: skip the pair unless its kept record has the same cameras.
      if (!SameDesignAsKept(pair, o.out_dir)) {
        std::cerr << pair.id << ": the kept renders are of another design, not re-encoded\n";
        continue;
      }
      try {
        WritePairRecord(pair, gt, pert, EquirectSampler(LoadPanorama(pair.panorama.path)), PairEncoding{}, o.out_dir);
        ++report.rendered;
      } catch (const std::exception& e) {
        report.failures.push_back({pair.id, e.what()});
      }
    }
    WriteManifest(design, o.out_dir);
    WriteContactSheet(o.out_dir, ReadManifest(o.out_dir), (fs::path(o.out_dir) / "contact_sheet.jpg").string());
  } else {
    // One stratum (the j-th object of every panorama) at a time: RenderStimulusSet renders a
    // design panorama by panorama, so a run cut short would otherwise hold whole panoramas only.
    for (size_t first = 0; first < design.pairs.size(); first += 8) {
      Design stratum = design;
      stratum.pairs.assign(design.pairs.begin() + first, design.pairs.begin() + std::min(design.pairs.size(), first + 8));
      const RenderSetReport r = RenderStimulusSet(stratum, o);
      report.total += r.total, report.skipped += r.skipped, report.rendered += r.rendered;
      report.failures.insert(report.failures.end(), r.failures.begin(), r.failures.end());
    }
    WriteManifest(design, o.out_dir);
    WriteContactSheet(o.out_dir, ReadManifest(o.out_dir), (fs::path(o.out_dir) / "contact_sheet.jpg").string());
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (const auto& [id, why] : report.failures) std::cerr << "failed: " << id << ": " << why << "\n";

  // The baseline from the same renders.
  const fs::path old_dir = dir / "old";
  fs::create_directories(old_dir / "images");
  std::vector<nlohmann::json> new_manifest = ReadManifest(o.out_dir), old_manifest;
  const RenderSettings settings = [&] {
    RenderSettings s = o.settings;
    if (o.samples) s.samples = *o.samples;
    return s;
  }();
  for (const auto& pair : design.pairs) {
    auto [gt, pert] = JobsForPair(pair, settings);
    gt.output = (fs::path(o.out_dir) / ".work" / (gt.id + ".exr")).string();
    pert.output = (fs::path(o.out_dir) / ".work" / (pert.id + ".exr")).string();
    if (!fs::exists(gt.output) || !fs::exists(pert.output)) continue;
    const EquirectSampler panorama(LoadPanorama(pair.panorama.path));
    ComposedPair c;
    try {
      c = ComposePair(pair, gt, pert, panorama);
    } catch (const std::exception& e) {
      continue;  // listed as failed above
    }
    const DisplayTransform t = ChooseDisplayTransform(ToneCurve::kClip, {ExposureRule::Kind::kBackground, 0}, c.gt_linear,
                                                      c.perturbed_linear, c.background, &c.gt_layers, &c.perturbed_layers);
    const OIIO::ImageBuf g = ApplyDisplayTransform(c.gt_linear, t), p = ApplyDisplayTransform(c.perturbed_linear, t);
    const ShadowProbe gp = MakeShadowProbe(t, c.gt_layers, c.background), pp = MakeShadowProbe(t, c.perturbed_layers, c.background);
    const std::string gr = "images/" + pair.id + "_gt.jpg", pr = "images/" + pair.id + "_perturbed.jpg";
    WriteImageAtomic(g, (old_dir / gr).string(), 95);
    WriteImageAtomic(p, (old_dir / pr).string(), 95);
    old_manifest.push_back({{"id", pair.id}, {"images", {{"gt", gr}, {"perturbed", pr}}},
                            {"quality", {{"gt", MeasureQuality(g, c.gt_layers, &gp).ToJson()}, {"perturbed", MeasureQuality(p, c.perturbed_layers, &pp).ToJson()}}}});
  }
  WriteContactSheet(old_dir.string(), old_manifest, (old_dir / "contact_sheet.jpg").string());
  // The small sheets of docs/rendering.md ("Pictures"): one pair per panorama, the objects
  // rotating (the i-th panorama's pair with the (i mod 7)-th object), both maps.
  auto write_overview = [&](const fs::path& set, const std::vector<nlohmann::json>& manifest) {
    std::vector<nlohmann::json> picked;
    for (int i = 0; i < 8; ++i)
      for (const auto& r : manifest)
        if (r.at("id") == std::string("q-") + kPanoramas[i] + "-" + BenchObjects()[i % BenchObjects().size()]) picked.push_back(r);
    if (!picked.empty()) WriteContactSheet(set.string(), picked, (set / "overview.jpg").string(), {192, 2, 8});
  };
  write_overview(o.out_dir, new_manifest);
  write_overview(old_dir, old_manifest);
  const SetQuality old_q = SummarizeSetQuality(old_manifest), new_q = SummarizeSetQuality(new_manifest);

  std::printf("bench_stimulus_quality: %zu pairs (8 CC0 panoramas x %d objects, shipped ground picks), %dx%d, %d samples, "
              "%zu failed; rendered in %.0f s (%.1f s per pair) at load average %s (before) / %s (after)\n\n",
              design.pairs.size(), objects_per_panorama, width, height, settings.samples, report.failures.size(), seconds,
              seconds / std::max<size_t>(1, design.pairs.size() - report.skipped), load_before.c_str(), percal::bench::LoadAverages().c_str());
  std::printf("| figure over %d images | baseline: clip, background exposure | percal: Filmic, auto exposure | target |\n|---|---:|---:|---|\n",
              new_q.images);
  PrintRow("object pixels clipped, median", old_q, new_q, "<= 1 %", [](const SetQuality& q) { return 100 * q.object_clipped_median; }, " %");
  PrintRow("object pixels clipped, 95th percentile", old_q, new_q, "<= 5 %", [](const SetQuality& q) { return 100 * q.object_clipped_p95; }, " %");
  PrintRow("images with shading range >= 0.15", old_q, new_q, ">= 95 %", [](const SetQuality& q) { return 100 * q.shading_ok_share; }, " %");
  PrintRow("background pixels clipped, median", old_q, new_q, "", [](const SetQuality& q) { return 100 * q.background_clipped_median; }, " %");
  PrintRow("noise on object + shadow, median (levels RMS)", old_q, new_q, "", [](const SetQuality& q) { return q.noise_rms_median; }, "");
  PrintRow("noise on object + shadow, 95th percentile", old_q, new_q, "", [](const SetQuality& q) { return q.noise_rms_p95; }, "");
  PrintRow("speckle (> 16 levels), worst image", old_q, new_q, "< 0.1 %", [](const SetQuality& q) { return 100 * q.speckle_max; }, " %");
  std::printf("| images with the object cut by the frame | %d | %d | |\n", old_q.cut_by_frame, new_q.cut_by_frame);
  std::printf("| images failing a threshold | %zu | %zu | |\n\n", old_q.problems.size(), new_q.problems.size());
  // What set each pair's exposure (auto_exposure.h), and the images that look flat.
  std::map<std::string, int> limits;
  for (const auto& r : new_manifest) ++limits[r.at("display_transform").value("limited_by", std::string("-"))];
  std::printf("exposure set by (pairs):");
  for (const auto& [why, n] : limits) std::printf(" %s %d;", why.c_str(), n);
  std::printf("\nshading range < %.2f:", QualityThresholds{}.min_shading_range);
  for (const auto& r : new_manifest)
    for (const char* image : {"gt", "perturbed"})
      if (const double range = r.at("quality").at(image).at("shading_range").get<double>(); range < QualityThresholds{}.min_shading_range)
        std::printf(" %s %s %.3f (%s, %+.2f EV from metering);", r.at("id").get<std::string>().c_str(), image, range,
                    r.at("display_transform").value("limited_by", std::string("-")).c_str(), r.at("display_transform").value("from_metering_ev", 0.0));
  std::printf("\n\npercal's failing images:\n%s", FormatSetQuality(new_q, 60).c_str());
  if (!(keep && *keep)) fs::remove_all(dir);
  return 0;
}
