// The one reader of a stimulus set's SET/manifest.jsonl (docs/formats.md): one JSON object
// per line, one line per stimulus pair. Every module that reads a manifest goes through here,
// so they agree on what is an error:
//   - blank lines (spaces, tabs, CR only) are skipped;
//   - every other line must be a JSON object with a non-empty string "id";
//   - an id may appear only once;
//   - a missing file is an error (callers to whom "absent" means "nothing yet" check first).
// Each error is a std::invalid_argument naming the file and the line ("PATH:LINE: ...").
// What a record must hold beyond its id is the caller's business: Field() names the line.
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace percal::common {

struct ManifestEntry {
  std::string id;
  nlohmann::json record;  // the whole line, parsed
  std::string text;       // the line as written (merges copy it byte for byte)
  std::string where;      // "PATH:LINE", for messages about this record

  // record[key]; throws std::invalid_argument "PATH:LINE: needs field \"key\"" when absent.
  const nlohmann::json& Field(const char* key) const;
};

// Reads `manifest_file` (usually SET/manifest.jsonl) under the policy above, in file order.
std::vector<ManifestEntry> ReadStimulusManifest(const std::filesystem::path& manifest_file);

// SET/manifest.jsonl for a stimulus-set folder.
std::filesystem::path ManifestPathOfSet(const std::filesystem::path& set_dir);

}  // namespace percal::common
