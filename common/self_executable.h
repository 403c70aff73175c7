// The running executable's own path (Linux: /proc/self/exe, read once per process), for
// commands that start percal again (Slurm tasks, the study pipeline) and for finding the
// installed resources next to it (resource_dir.h).
#pragma once

#include <filesystem>

namespace percal::common {

// Absolute path of the running executable; throws std::runtime_error if it cannot be read.
const std::filesystem::path& SelfExecutable();

}  // namespace percal::common
