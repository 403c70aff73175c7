// Helpers for the object-insertion tests: small cameras, the test panoramas, Blender runs.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "camera/camera.h"
#include "camera/field_of_view.h"
#include "stimuli/blender_driver.h"
#include "stimuli/render_job.h"
#include "tests/stimuli/temp_dir.h"

namespace percal::stimuli::testing {

// CC0 panoramas shipped with Debian's blender-data (scripts/setup.sh installs it).
inline std::string StudioLight(const std::string& name) { return "/usr/share/blender/datafiles/studiolights/world/" + name; }

inline camera::Camera SmallCamera(int w, int h, double hfov_deg, double xi, double pitch_deg, double roll_deg, double yaw_deg) {
  camera::Camera c;
  c.width = w, c.height = h, c.xi = xi;
  c.f_px = camera::FocalFromFov(camera::Deg2Rad(hfov_deg), w, xi);
  c.pitch = camera::Deg2Rad(pitch_deg), c.roll = camera::Deg2Rad(roll_deg), c.yaw = camera::Deg2Rad(yaw_deg);
  return c;
}

// Renders the jobs in one Blender process and fails the test for any job that failed.
inline void RenderOrFail(const std::vector<RenderJob>& jobs, const std::filesystem::path& dir) {
  BlenderOptions o;
  o.work_dir = dir.string();
  o.retries = 0;
  for (const auto& [id, outcome] : RunBlenderJobs(jobs, o)) ASSERT_TRUE(outcome.ok) << id << ": " << outcome.reason;
}

}  // namespace percal::stimuli::testing
