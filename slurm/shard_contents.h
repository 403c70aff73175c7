// What a shard's stimulus-set folder holds against what the plan says the shard owes.
#pragma once

#include <nlohmann/json.hpp>

#include "common/stimulus_manifest.h"

#include <filesystem>
#include <string>
#include <vector>

namespace percal::slurm {

struct ShardContents {
  std::vector<std::string> done;            // owed and present once with their images
  std::vector<std::string> missing;         // owed, absent from the manifest
  std::vector<std::string> not_owed;        // present but owed by no one / another shard
  std::vector<std::string> missing_images;  // "id: images/x.jpg" for referenced files not on disk
  // Owed, not in the manifest yet, but finished per the renderer's own record
  // SET/pairs/<id>.json (`percal render` rebuilds the manifest from these at the end of a
  // run, so a running or killed render has them first). Counted by status, never merged.
  std::vector<std::string> recorded;
  // Failures the renderer listed in SET/failures.jsonl: "id: reason".
  std::vector<std::string> failures;
  // The manifest's error under the one manifest policy (common/stimulus_manifest.h: bad line,
  // missing id, duplicate id), naming file and line; empty when it reads.
  std::string unreadable_manifest;
  // The manifest as read (empty when absent or unreadable).
  std::vector<common::ManifestEntry> entries;
  bool Complete() const {
    return missing.empty() && unreadable_manifest.empty() && not_owed.empty() && missing_images.empty();
  }
  // One-line summary of what is wrong, empty when Complete().
  std::string Problems() const;
};

// Reads SET/manifest.jsonl (absent: nothing done) and checks every referenced image exists;
// also SET/pairs/*.json and SET/failures.jsonl when the renderer wrote them.
ShardContents InspectShardSet(const std::filesystem::path& set, const std::vector<std::string>& owed);

// The image paths (relative to the set) one manifest record references, from its "images" object.
std::vector<std::string> ImagePathsOf(const nlohmann::json& record);

}  // namespace percal::slurm
