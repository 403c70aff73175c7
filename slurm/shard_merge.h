// Merges the shards of a run into one stimulus set: every pair of the design must be
// present exactly once, in the complete folder of the shard that owes it, with its images.
// Otherwise nothing is written and the report lists each missing pair with the shard and
// task that owed it. The set is built under a temporary name beside OUT and renamed into
// place; manifest lines are copied verbatim, in design order; images are hard-linked
// (copied across file systems).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "slurm/sharded_run.h"

namespace percal::slurm {

struct MissingPair {
  std::string id;
  int shard = 0;
  std::string shard_state;  // as in `percal slurm status`
  std::string job_id;       // the last task that worked on the shard
};

// A shard that is not complete: its pairs cannot be merged, even those already rendered
// in its .partial folder (a resubmission finishes them without rendering them again).
struct IncompleteShard {
  int shard = 0;
  std::string state;
  std::string job_id;
  int owed = 0;
  int rendered = 0;  // pairs already in shards/shard-K.partial
};

struct MergeReport {
  int pairs_written = 0;
  std::vector<MissingPair> missing;  // owed and not rendered anywhere yet
  std::vector<IncompleteShard> incomplete;
  std::vector<std::string> problems;  // duplicates, pairs in the wrong shard, missing images
  bool Ok() const { return missing.empty() && incomplete.empty() && problems.empty(); }
  std::string Text() const;  // what is wrong, one line per shard and per problem
};

// Writes OUT (which must not exist) when the run is complete and consistent.
MergeReport MergeShards(const RunLayout& run, const std::filesystem::path& out);

}  // namespace percal::slurm
