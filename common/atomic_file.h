// Atomic file writes: the content goes to a temporary sibling (same folder, so the rename
// cannot cross file systems), which is renamed over the final name only once it is complete.
// On any failure the temporary is removed, the old file (if any) stays, and an exception says
// what failed: std::invalid_argument when the file cannot be created there (missing folder, no
// permission: the caller's input), std::runtime_error otherwise. Every percal output that a reader may open while it is written goes through here.
#pragma once

#include <functional>
#include <ostream>
#include <string>

namespace percal::common {

// "dir/name.ext" -> "dir/.name.tmp<pid>-<n>.ext": unique per process and call; the extension
// stays, so writers that pick a format from it (images) still do.
std::string TemporarySiblingPath(const std::string& path);

// Calls write(temporary path), then renames it over `path`. `write` creates the file (any
// writer that takes a path) and throws on failure.
void WriteAtomically(const std::string& path, const std::function<void(const std::string& temporary_path)>& write);

void WriteFileAtomically(const std::string& path, const std::string& content);
// Streams the content: `write` fills the stream (for outputs too large to build in memory).
void WriteFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write);

}  // namespace percal::common
