// One finished pair of a stimulus set (docs/formats.md): its two display images under
// SET/images/ and its record SET/pairs/<id>.json, written last and atomically, so a pair is
// finished exactly when its record and both images exist. SET/manifest.jsonl is rebuilt from
// the records in design order.
#pragma once

#include <OpenImageIO/imagebuf.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "stimuli/design.h"
#include "stimuli/display_transform.h"
#include "stimuli/render_job.h"

namespace percal::stimuli {

class EquirectSampler;

// A pair's renders in the target lens, aligned, and composited on the background crop, in
// linear light, before the display transform (what `percal render` encodes).
struct ComposedPair {
  OIIO::ImageBuf gt_layers, perturbed_layers;  // render_layers.h
  OIIO::ImageBuf background, gt_linear, perturbed_linear;
};
ComposedPair ComposePair(const DesignPair& pair, const RenderJob& gt_job, const RenderJob& perturbed_job, const EquirectSampler& panorama);

// How a composed pair becomes the images participants see.
struct PairEncoding {
  ToneCurve tone_curve = ToneCurve::kFilmic;  // display_transform.h
  ExposureRule exposure;                      // auto
  std::string image_extension = ".jpg";
};

// Composes, encodes (one display transform for both images), measures (stimulus_quality.h)
// and writes the pair: images first, then the record.
void WritePairRecord(const DesignPair& pair, const RenderJob& gt_job, const RenderJob& perturbed_job, const EquirectSampler& panorama,
                     const PairEncoding& encoding, const std::string& set_dir);

bool PairFinished(const std::string& set_dir, const std::string& id);

// SET/manifest.jsonl from the finished pairs' records, in design order.
void WriteManifest(const Design& design, const std::string& set_dir);

// The records of SET/manifest.jsonl, in file order (common/stimulus_manifest.h: its policy,
// std::invalid_argument naming file and line).
std::vector<nlohmann::json> ReadManifest(const std::string& set_dir);

}  // namespace percal::stimuli
