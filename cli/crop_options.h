// Crop options shared by `percal crop` and `percal dataset`.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "stimuli/panorama_crop.h"

namespace percal::cli {

// Shared by crop and dataset: --filter, --reference-compat, --exposure, --tonemap, --threads.
inline void AddCropOptions(CLI::App& app, stimuli::CropOptions* o, std::string* filter, std::string* tonemap) {
  app.add_option("--filter", *filter, "aa (antialiased: trilinear MIP, bounded cost; default), anisotropic (up to 16 taps, the default until 2026-12-16), bilinear; trilinear = aa")->check(CLI::IsMember({"aa", "anisotropic", "trilinear", "bilinear"}))->capture_default_str();
  app.add_flag("--reference-compat", o->reference_compat,
               "the reference generator's conventions: pixel grid, panorama scaling, bilinear, file values, uint8 truncation");
  app.add_option("--exposure", o->exposure_ev, "exposure (EV stops) before tone mapping")->capture_default_str();
  app.add_option("--tonemap", *tonemap, "none (clamp), reinhard or aces")->check(CLI::IsMember({"none", "reinhard", "aces"}))->capture_default_str();
  app.add_option("--threads", o->threads, "threads (0: all)")->check(CLI::NonNegativeNumber);
}

inline void ResolveCropOptions(const std::string& filter, const std::string& tonemap, stimuli::CropOptions* o) {
  o->filter = filter == "bilinear" ? stimuli::Filter::kBilinear
              : filter == "anisotropic" ? stimuli::Filter::kAnisotropic
                                      : stimuli::Filter::kAntialiased;
  o->tonemap = *stimuli::ParseTonemap(tonemap);
}

}  // namespace percal::cli
