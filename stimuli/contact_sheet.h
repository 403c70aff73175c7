// A stimulus set at a glance (`percal render` writes SET/contact_sheet.jpg): each pair's two
// images side by side (gt left, perturbed right) at their native size up to tile_width, with
// the pair id and each image's quality figures (stimulus_quality.h) under it; failing images
// get a red caption. Text is drawn by OpenImageIO with DejaVu Sans Mono (Debian's
// fonts-dejavu-core); without the font the sheet has no captions.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace percal::stimuli {

struct ContactSheetOptions {
  int tile_width = 256;    // images wider than this are scaled down to it
  int pairs_per_row = 2;
  int max_pairs = 120;     // the first this many pairs of the manifest (the caption says so)
};

// Returns the number of pairs drawn. Throws std::runtime_error when no image can be read.
int WriteContactSheet(const std::string& set_dir, const std::vector<nlohmann::json>& manifest, const std::string& out_path,
                      const ContactSheetOptions& options = {});

}  // namespace percal::stimuli
