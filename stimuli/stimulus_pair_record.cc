#include "stimuli/stimulus_pair_record.h"

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "common/atomic_file.h"
#include "common/stimulus_manifest.h"
#include "stimuli/align.h"
#include "stimuli/camera_json.h"
#include "stimuli/composite.h"
#include "stimuli/equirect_sampler.h"
#include "stimuli/image_writer.h"
#include "stimuli/lens_warp.h"
#include "stimuli/render_layers.h"
#include "stimuli/stimulus_quality.h"

namespace percal::stimuli {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

OIIO::ImageBuf LayersInTargetLens(const RenderJob& job) {
  OIIO::ImageBuf layers = LoadRenderLayers(job.output, job.border);
  if (job.equirect) return WarpToUnified(layers, *job.equirect, job.cam);
  return layers;
}

std::string PairRecordPath(const fs::path& out, const std::string& id) { return (out / "pairs" / (id + ".json")).string(); }

}  // namespace

bool PairFinished(const std::string& set_dir, const std::string& id) {
  const fs::path out(set_dir);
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

ComposedPair ComposePair(const DesignPair& pair, const RenderJob& gt_job, const RenderJob& p_job, const EquirectSampler& panorama) {
  ComposedPair c;
  c.gt_layers = LayersInTargetLens(gt_job);
  c.perturbed_layers = LayersInTargetLens(p_job);
  if (pair.sentinel == common::SentinelFault::kNone) {
    c.perturbed_layers = ApplyAlignment(c.perturbed_layers, ComputeAlignment(c.gt_layers, c.perturbed_layers));
  } else if (MaskBounds(c.gt_layers).Empty() || MaskBounds(c.perturbed_layers).Empty()) {
    throw std::runtime_error("the object is not visible in the render");
  }
  c.background = panorama.RenderCamera(pair.gt);
  c.gt_linear = CompositeLinear(c.gt_layers, c.background);
  c.perturbed_linear = CompositeLinear(c.perturbed_layers, c.background);
  return c;
}

void WritePairRecord(const DesignPair& pair, const RenderJob& gt_job, const RenderJob& p_job, const EquirectSampler& panorama,
                     const PairEncoding& encoding, const std::string& set_dir) {
  const fs::path out(set_dir);
  const std::string& ext = encoding.image_extension;
  const ComposedPair c = ComposePair(pair, gt_job, p_job, panorama);
  const OIIO::ImageBuf &gt = c.gt_layers, &pert = c.perturbed_layers;
  const DisplayTransform transform =
      ChooseDisplayTransform(encoding.tone_curve, encoding.exposure, c.gt_linear, c.perturbed_linear, c.background, &gt, &pert);
  const OIIO::ImageBuf gt_image = ApplyDisplayTransform(c.gt_linear, transform);
  const OIIO::ImageBuf p_image = ApplyDisplayTransform(c.perturbed_linear, transform);
  const ShadowProbe gt_probe = MakeShadowProbe(transform, gt, c.background), p_probe = MakeShadowProbe(transform, pert, c.background);
  const std::string gt_rel = "images/" + pair.id + "_gt" + ext, p_rel = "images/" + pair.id + "_perturbed" + ext;
  WriteImageAtomic(gt_image, (out / gt_rel).string(), 95);
  WriteImageAtomic(p_image, (out / p_rel).string(), 95);
  json record = {{"id", pair.id}, {"kind", common::ToString(pair.kind)}, {"experiment", common::ToString(pair.experiment)},
                 {"panorama", fs::path(pair.panorama.path).filename().string()},
                 {"scene", {{"type", pair.panorama.scene.type}, {"indoor", pair.panorama.scene.indoor}, {"tags", pair.panorama.scene.tags}}},
                 {"gt_camera", CameraToJson(pair.gt)}, {"perturbed_camera", CameraToJson(pair.perturbed)},
                 {"deltas", pair.Deltas()}, {"perturbed", pair.perturbed_params},
                 {"object", {{"name", pair.object.name}, {"rotation_deg", pair.rotation_deg}}},
                 {"insertion_pixel", {pair.insertion_pixel.x(), pair.insertion_pixel.y()}},
                 {"object_height_fraction", pair.height_fraction}, {"mean_brightness", MeanBrightness(gt_image)},
                 {"sentinel", pair.sentinel == common::SentinelFault::kNone ? json(nullptr) : json(common::ToString(pair.sentinel))},
                 {"images", {{"gt", gt_rel}, {"perturbed", p_rel}}}, {"display_transform", transform.ToJson()},
                 {"quality", {{"gt", MeasureQuality(gt_image, gt, &gt_probe).ToJson()}, {"perturbed", MeasureQuality(p_image, pert, &p_probe).ToJson()}}}};
  common::WriteFileAtomically(PairRecordPath(out, pair.id), record.dump() + "\n");
}

void WriteManifest(const Design& design, const std::string& set_dir) {
  const fs::path out(set_dir);
  std::string lines;
  for (const auto& p : design.pairs) {
    if (!PairFinished(set_dir, p.id)) continue;
    std::ifstream in(PairRecordPath(out, p.id));
    lines += json::parse(in).dump() + "\n";
  }
  common::WriteFileAtomically((out / "manifest.jsonl").string(), lines);
}

std::vector<json> ReadManifest(const std::string& set_dir) {
  std::vector<json> records;
  for (auto& entry : common::ReadStimulusManifest(common::ManifestPathOfSet(set_dir))) records.push_back(std::move(entry.record));
  return records;
}

}  // namespace percal::stimuli
