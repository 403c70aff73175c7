// The pair ids of a design, in design order: what a sharded run must deliver.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace percal::slurm {

// Reads a design file written by `percal design` (stimuli::LoadDesign, docs/formats.md
// "Design file"). Throws std::invalid_argument for a missing or malformed design, a design
// without pairs, or an id given twice.
std::vector<std::string> DesignPairIds(const std::filesystem::path& design);

}  // namespace percal::slurm
