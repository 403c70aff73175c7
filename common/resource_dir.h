// Where percal finds the files it ships besides the executable (renderer scripts, the web
// client, plotting scripts, data). They sit in one folder laid out like the source tree:
//
//   renderer_scripts/          Blender's Python (render_jobs.py, object_library.py)
//   study_server/web/          the study's web client
//   analysis/plots.py          figures of `percal analyze`
//   measure/plot_cumulative.py figure of `percal score`
//   data/                      data files (data/generated/stanford_bunny.obj)
//
// ResourceDir() is, in this order:
//   1. $PERCAL_SHARE_DIR, if set (an explicit override; it must be such a folder);
//   2. <prefix>/share/percal for an installed <prefix>/bin/percal (`cmake --install`);
//   3. the source tree, for a percal run from its build tree.
#pragma once

#include <filesystem>
#include <string>

namespace percal::common {

const std::filesystem::path& ResourceDir();
// ResourceDir() / relative, e.g. ResourcePath("study_server/web").
std::filesystem::path ResourcePath(const std::string& relative);

}  // namespace percal::common
