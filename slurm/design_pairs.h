// The pair ids of a design, in design order: what a sharded run must deliver.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace percal::slurm {

// Reads a design file: a JSON object whose "pairs" array holds objects with a string "id",
// or JSON Lines with one such object per line. Throws std::invalid_argument for a missing
// or unreadable design, a pair without id, or an id given twice.
std::vector<std::string> DesignPairIds(const std::filesystem::path& design);

}  // namespace percal::slurm
