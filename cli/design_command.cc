// percal design: draws a study design (stimuli/design.h) and writes it as JSON.
#include <algorithm>
#include <fstream>
#include <iostream>

#include "cli/commands.h"
#include "cli/run_cli.h"
#include "stimuli/design.h"
#include "stimuli/design_strata.h"
#include "stimuli/render_job.h"

namespace percal::cli {
namespace {

// Pairs per ground pick, and a warning for each pick that holds less than a tenth of an even
// share (judged once the panorama has at least 10 pairs per pick).
void PrintGroundPickUse(const std::vector<stimuli::GroundPickUse>& use) {
  for (size_t i = 0; i < use.size();) {
    size_t end = i;
    while (end < use.size() && use[end].panorama == use[i].panorama) ++end;
    std::cout << "ground picks on " << use[i].panorama << " (pairs per spot):";
    for (size_t k = i; k < end; ++k) std::cout << " " << use[k].pairs;
    std::cout << "\n";
    const double even = double(use[i].panorama_pairs) / double(end - i);
    for (size_t k = i; k < end && even >= 10; ++k)
      if (use[k].pairs < even / 10)
        std::cout << "warning: " << use[k].panorama << "'s pick " << use[k].pick << " (lon " << use[k].spot.lon_deg << ", lat "
                  << use[k].spot.lat_deg << ", radius " << use[k].spot.radius_deg << ") holds " << use[k].pairs << " of "
                  << use[k].panorama_pairs << " pairs (an even share: " << int(even + 0.5)
                  << "): the cameras the distributions draw seldom see it with room for the object. A spot far below "
                     "the horizon needs a camera pitched far down; move it nearer the horizon or drop it.\n";
    i = end;
  }
}

}  // namespace

int RunDesign(int argc, char** argv) {
  CLI::App app{"Draw a study design (pairs of ground-truth and perturbed cameras, objects, insertion points)", "design"};
  stimuli::DesignConfig c;
  std::string config_file, out, objects, experiment;
  app.add_option("--config", config_file, "design config JSON (keys as in docs/formats.md); flags override it");
  app.add_option("--out,-o", out, "design file to write")->required();
  auto* exp = app.add_option("--experiment", experiment, "exp1 | exp2 | exp2a");
  auto* pairs = app.add_option("--pairs", c.pairs, "number of stimulus pairs");
  auto* seed = app.add_option("--seed", c.seed, "random seed");
  auto* width = app.add_option("--width", c.width, "image width (px)");
  auto* height = app.add_option("--height", c.height, "image height (px)");
  auto* panoramas = app.add_option("--panoramas", c.panoramas, "panorama list file: PATH TYPE [indoor|outdoor] [TAG...] per line");
  auto* points = app.add_option("--points", c.points, "points file (percal-points JSON) with manual insertion points");
  auto* ground_picks = app.add_option("--ground-picks", c.ground_picks,
                                      "ground picks file (percal pick --panoramas): cameras are sampled to see a picked ground spot");
  auto* size_min = app.add_option("--size-min", c.size_min, "smallest object height, fraction of the image height");
  auto* size_max = app.add_option("--size-max", c.size_max, "largest object height, fraction of the image height");
  auto* sentinels = app.add_option("--sentinels", c.sentinel_fraction, "share of sentinel pairs");
  auto* multi = app.add_option("--multi", c.multi_fraction, "exp1: share of multi-parameter pairs");
  bool stratify = false;
  app.add_flag("--stratify", stratify,
               "spread single-parameter pairs evenly over the possible (value bin, error bin) cells of each parameter's 7x7 grid "
               "(exp1: pitch, roll, hfov; exp2: xi), drawn uniformly in each cell; config keys \"stratify\", \"strata\" "
               "(docs/formats.md)");
  app.add_option("--objects", objects, "objects as NAME[=MESH][:WEIGHT],... (built-ins: " + stimuli::BuiltinObjectNames() +
                                     ", stanford_bunny; a mesh: horse=statue.glb)");
  return RunCli(app, argc, argv, [&] {
    stimuli::DesignConfig base;
    if (!config_file.empty()) {
      std::ifstream in(config_file);
      if (!in) throw UsageError("cannot read " + config_file);
      base = stimuli::DesignConfig::FromJson(nlohmann::json::parse(in));
    }
    // Flags given on the command line override the config file.
    if (*exp) base.experiment = common::ParseExperiment(experiment);
    if (*pairs) base.pairs = c.pairs;
    if (*seed) base.seed = c.seed;
    if (*width) base.width = c.width;
    if (*height) base.height = c.height;
    if (*panoramas) base.panoramas = c.panoramas;
    if (*points) base.points = c.points;
    if (*ground_picks) base.ground_picks = c.ground_picks;
    if (*size_min) base.size_min = c.size_min;
    if (*size_max) base.size_max = c.size_max;
    if (*sentinels) base.sentinel_fraction = c.sentinel_fraction;
    if (*multi) base.multi_fraction = c.multi_fraction;
    if (stratify) base.stratify = true;
    if (!objects.empty()) {
      base.objects.clear();
      size_t start = 0;
      while (start <= objects.size()) {
        const size_t comma = std::min(objects.find(',', start), objects.size());
        std::string item = objects.substr(start, comma - start);
        start = comma + 1;
        if (item.empty()) continue;
        stimuli::WeightedObject o;
        if (const auto colon = item.rfind(':'); colon != std::string::npos) {
          o.weight = std::stod(item.substr(colon + 1));
          item = item.substr(0, colon);
        }
        if (const auto eq = item.find('='); eq != std::string::npos) o.mesh = item.substr(eq + 1), item = item.substr(0, eq);
        o.name = item;
        base.objects.push_back(o);
      }
    }
    const stimuli::Design d = stimuli::MakeDesign(base);
    stimuli::SaveDesign(d, out);
    int sentinel_count = 0;
    for (const auto& p : d.pairs) sentinel_count += p.kind == common::StimulusKind::kSentinel;
    int on_picks = 0;
    for (const auto& p : d.pairs) on_picks += p.ground_pick >= 0;
    std::cout << "wrote " << out << ": " << d.pairs.size() << " pairs (" << sentinel_count << " sentinels), " << on_picks
              << " on picked ground\n";
    if (d.config.stratify) {
      const auto strata = stimuli::MakeStrata(d.config);
      const auto fill = stimuli::CountPerCell(strata, d);
      for (size_t k = 0; k < strata.size(); ++k) {
        const auto [lo, hi] = std::minmax_element(fill.counts[k].begin(), fill.counts[k].end());
        std::cout << "stratified " << strata[k].grid.parameter << ": " << strata[k].cells.size() << " of "
                  << strata[k].grid.value_bins * strata[k].grid.error_bins << " cells possible, " << *lo << "-" << *hi
                  << " pairs per cell\n";
      }
    }
    PrintGroundPickUse(stimuli::CountGroundPickUse(d));
    const int automatic = int(d.pairs.size()) - on_picks;
    if (automatic > 0 && base.points.empty())
      std::cout << "note: " << automatic << " pairs use automatic insertion points. An automatic point only knows that its pixel "
                << "looks down at the ground plane between distance_min and distance_max; it cannot know whether the panorama "
                << "shows floor there or a wall, door or tree trunk. Mark ground spots with `percal pick --panoramas DIR` and "
                << "pass them with --ground-picks.\n";
  });
}

}  // namespace percal::cli
