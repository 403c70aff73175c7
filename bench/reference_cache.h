// A benchmark's cached renders (PERCAL_BENCH_DIR) are reused only while they are what the bench
// would render now: each EXR keeps its job (the job JSON without its output path) and a hash of
// the Blender scripts that build the scene (materials live in object_library.py, not in the job)
// beside it, as JOB.job.json. A render whose job or scripts changed is rendered again.
#pragma once

#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include "common/resource_dir.h"
#include "stimuli/render_job.h"
#include "common/file_contents.h"

namespace percal::bench {

inline std::string JobFingerprint(const stimuli::RenderJob& job) {
  nlohmann::json j = job.ToJson();
  j.erase("output");
  std::string scripts;
  for (const char* name : {"render_jobs.py", "object_library.py"}) {
    scripts += common::ReadFileContents(common::ResourcePath(std::string("renderer_scripts/") + name));
  }
  j["renderer_scripts_hash"] = std::to_string(std::hash<std::string>{}(scripts));
  return j.dump(1) + "\n";
}

inline std::filesystem::path JobFingerprintPath(const stimuli::RenderJob& job) {
  return std::filesystem::path(job.output).replace_extension(".job.json");
}

// True when the job's render exists and was made from this very job and these scripts.
inline bool CachedRenderIsCurrent(const stimuli::RenderJob& job) {
  if (!std::filesystem::exists(job.output) || !std::filesystem::exists(JobFingerprintPath(job))) return false;
  return common::ReadFileContents(JobFingerprintPath(job)) == JobFingerprint(job);
}

inline void RecordFingerprint(const stimuli::RenderJob& job) { std::ofstream(JobFingerprintPath(job)) << JobFingerprint(job); }

}  // namespace percal::bench
