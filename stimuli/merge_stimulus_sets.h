// `percal merge-sets`: stimulus sets (e.g. the shards of one design) into one.
#pragma once

#include <string>
#include <vector>

namespace percal::stimuli {

// Merges stimulus sets into `out_dir`: images are hard-linked (or copied), the pair records
// and manifests combined in id order. Throws std::invalid_argument on an id whose records
// differ between sets, or a missing image. Returns the number of pairs.
int MergeStimulusSets(const std::vector<std::string>& sets, const std::string& out_dir);

}  // namespace percal::stimuli
