// Crop datasets: N crops per panorama with sampled cameras (camera/camera_distribution_sampler.h), and their
// regeneration from metadata.
//
// Layout of a dataset folder (as the authors publish theirs: one record per crop):
//   OUT/<pano_stem>-<k>.jpg   the crop (k = 0 .. N-1)
//   OUT/<pano_stem>-<k>.json  its metadata, one record in the reference format
//                             (camera/reference_convention.h): [pano_stem, crop_name, {...}]
// Randomness: one std::mt19937_64 seeded with `seed` draws every camera, panoramas taken in
// sorted file-name order, so a (folder, N, seed, config) always gives the same dataset.
// Each crop is rendered from the camera parsed back from its own record, so regenerating a
// dataset from its metadata reproduces it exactly.
#pragma once

#include <string>
#include <vector>

#include "camera/camera_distribution_sampler.h"
#include "camera/reference_convention.h"
#include "stimuli/panorama_crop.h"

namespace percal::stimuli {

struct DatasetOptions {
  int per_pano = 7;
  unsigned long long seed = 1;
  camera::CameraDistributionConfig sampler = camera::CameraDistributionConfig::Defaults();
  CropOptions crop;
  std::string image_extension = ".jpg";
  bool progress = false;  // draw a progress bar with ETA on stderr
};

struct DatasetSummary {
  int panoramas = 0;
  int crops = 0;
};

// Panorama files (.exr .hdr .jpg .jpeg .png .tif .tiff) directly in `dir`, sorted by name.
// Throws std::invalid_argument when the folder is missing or holds none.
std::vector<std::string> ListPanoramas(const std::string& dir);

// Metadata records from one JSON file (a record or an array of records) or from every .json
// file under a folder (recursively, sorted). Throws std::invalid_argument naming the file.
std::vector<camera::ReferenceMetadata> LoadMetadata(const std::string& file_or_dir);

DatasetSummary GenerateDataset(const std::string& pano_dir, const std::string& out_dir, const DatasetOptions& options);
DatasetSummary RegenerateDataset(const std::string& pano_dir, const std::string& metadata, const std::string& out_dir,
                                 const DatasetOptions& options);

}  // namespace percal::stimuli
