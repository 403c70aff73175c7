#include "stimuli/crop_dataset.h"

#include <OpenImageIO/strutil.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>

#include "common/atomic_file.h"
#include "stimuli/progress_bar.h"

namespace percal::stimuli {

namespace fs = std::filesystem;

namespace {

bool IsPanoramaFile(const fs::path& p) {
  static const char* kExts[] = {".exr", ".hdr", ".jpg", ".jpeg", ".png", ".tif", ".tiff"};
  const std::string ext = OIIO::Strutil::lower(p.extension().string());
  return std::any_of(std::begin(kExts), std::end(kExts), [&](const char* e) { return ext == e; });
}

void CheckOptions(const DatasetOptions& o) {
  if (o.per_pano < 1 || o.per_pano > 100000) throw std::invalid_argument("--per-pano must be in [1, 100000]");
  CheckWritableImagePath("x" + o.image_extension);
}

void PrepareOutDir(const std::string& out_dir) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (!fs::is_directory(out_dir)) throw std::invalid_argument("cannot create output folder '" + out_dir + "'");
}

// The panorama file a record names: the exact file name, or a panorama with that stem.
std::string ResolvePanorama(const std::vector<std::string>& panoramas, const std::string& name) {
  for (const auto& p : panoramas)
    if (fs::path(p).filename() == name) return p;
  for (const auto& p : panoramas)
    if (fs::path(p).stem() == name) return p;
  throw std::invalid_argument("metadata names panorama '" + name + "', which is not in the panorama folder");
}

void CheckCropName(const std::string& name) {
  if (name.empty() || name.find('/') != std::string::npos || name.find('\\') != std::string::npos || name == "." || name == "..")
    throw std::invalid_argument("crop name '" + name + "' is not a plain file name");
}

// Renders the records (all of one panorama each group) into out_dir.
DatasetSummary RenderRecords(const std::vector<std::string>& panoramas,
                             const std::vector<camera::ReferenceMetadata>& records, const std::string& out_dir,
                             const DatasetOptions& options, bool write_metadata) {
  std::map<std::string, std::vector<const camera::ReferenceMetadata*>> by_pano;
  for (const auto& r : records) {
    CheckCropName(r.crop_name);
    CheckWritableImagePath((fs::path(out_dir) / r.crop_name).string());
    by_pano[ResolvePanorama(panoramas, r.pano_name)].push_back(&r);
  }
  for (const auto& [pano_path, group] : by_pano) CheckPanoramaFile(pano_path);  // fail before writing anything
  ProgressBar bar(static_cast<int>(records.size()), "percal dataset", options.progress);
  DatasetSummary summary;
  OIIO::ImageBuf crop;
  for (const auto& [pano_path, group] : by_pano) {
    const EquirectSampler sampler(LoadPanorama(pano_path, options.crop.SourceEncoding()));
    ++summary.panoramas;
    for (const camera::ReferenceMetadata* r : group) {
      sampler.RenderInto(r->camera, camera::WorldFromCamRotation(r->camera), options.crop.Sampling(), &crop);
      const fs::path image = fs::path(out_dir) / r->crop_name;
      WriteCrop(crop, image.string(), "", options.crop);
      if (write_metadata)
        common::WriteFileAtomically(fs::path(image).replace_extension(".json").string(), camera::ToReferenceJson(*r).dump() + "\n");
      ++summary.crops;
      bar.Step();
    }
  }
  return summary;
}

}  // namespace

std::vector<std::string> ListPanoramas(const std::string& dir) {
  if (!fs::is_directory(dir)) throw std::invalid_argument("panorama folder '" + dir + "' does not exist");
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && IsPanoramaFile(e.path())) out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  std::map<std::string, std::string> by_stem;
  for (const auto& p : out)
    if (const auto [it, fresh] = by_stem.emplace(fs::path(p).stem().string(), p); !fresh)
      throw std::invalid_argument("panoramas '" + it->second + "' and '" + p + "' share a name; crops are named after it");
  if (out.empty()) throw std::invalid_argument("panorama folder '" + dir + "' holds no panoramas (.exr .hdr .jpg .png .tif)");
  return out;
}

std::vector<camera::ReferenceMetadata> LoadMetadata(const std::string& file_or_dir) {
  std::vector<std::string> files;
  if (fs::is_directory(file_or_dir)) {
    for (const auto& e : fs::recursive_directory_iterator(file_or_dir))
      if (e.is_regular_file() && e.path().extension() == ".json") files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
    if (files.empty()) throw std::invalid_argument("metadata folder '" + file_or_dir + "' holds no .json files");
  } else if (fs::is_regular_file(file_or_dir)) {
    files.push_back(file_or_dir);
  } else {
    throw std::invalid_argument("metadata '" + file_or_dir + "' does not exist");
  }
  std::vector<camera::ReferenceMetadata> records;
  for (const auto& f : files) {
    std::ifstream in(f);
    nlohmann::json j;
    try {
      in >> j;
      // One record is [string, string, {...}]; anything else must be an array of records.
      if (j.is_array() && !j.empty() && j[0].is_string()) {
        records.push_back(camera::ParseReferenceMetadata(j));
      } else if (j.is_array()) {
        for (const auto& r : j) records.push_back(camera::ParseReferenceMetadata(r));
      } else {
        throw std::runtime_error("expected a record [pano, crop, {...}] or an array of them");
      }
    } catch (const std::exception& e) {
      throw std::invalid_argument("metadata file '" + f + "': " + e.what());
    }
  }
  return records;
}

DatasetSummary GenerateDataset(const std::string& pano_dir, const std::string& out_dir, const DatasetOptions& options) {
  CheckOptions(options);
  const std::vector<std::string> panoramas = ListPanoramas(pano_dir);
  PrepareOutDir(out_dir);
  camera::Rng rng(options.seed);
  std::vector<camera::ReferenceMetadata> records;
  for (const auto& pano : panoramas) {
    const std::string stem = fs::path(pano).stem().string();
    for (int k = 0; k < options.per_pano; ++k) {
      const camera::SampledCrop sample = camera::SampleCrop(options.sampler, k, rng);
      const camera::ReferenceMetadata drawn{stem, stem + "-" + std::to_string(k) + options.image_extension, sample.camera};
      // Render what the record says, so that the metadata regenerates this crop exactly.
      records.push_back(camera::ParseReferenceMetadata(camera::ToReferenceJson(drawn)));
    }
  }
  return RenderRecords(panoramas, records, out_dir, options, true);
}

DatasetSummary RegenerateDataset(const std::string& pano_dir, const std::string& metadata, const std::string& out_dir,
                                 const DatasetOptions& options) {
  const std::vector<camera::ReferenceMetadata> records = LoadMetadata(metadata);
  const std::vector<std::string> panoramas = ListPanoramas(pano_dir);
  PrepareOutDir(out_dir);
  return RenderRecords(panoramas, records, out_dir, options, false);
}

}  // namespace percal::stimuli
