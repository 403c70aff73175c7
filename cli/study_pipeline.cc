#include "cli/study_pipeline.h"

#include <unistd.h>

#include <chrono>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "common/atomic_file.h"
#include "common/child_process.h"
#include "common/hex_token.h"
#include "common/self_executable.h"
#include "common/file_contents.h"

namespace percal::cli {

namespace fs = std::filesystem;

namespace {

void WriteAtomically(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  common::WriteFileAtomically(path.string(), text);
}

// FNV-1a: a stamp only needs to notice changes, not resist adversaries.
std::string Fingerprint(const std::string& text) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
  std::ostringstream out;
  out << std::hex << std::setw(16) << std::setfill('0') << h;
  return out.str();
}

fs::path StampPath(const StudyFile& study, const Stage& stage) { return study.work_dir / ".percal" / (stage.name + ".stamp"); }

}  // namespace

std::vector<Stage> PlanBuildStages(const StudyFile& study) {
  const fs::path w = study.work_dir;
  fs::create_directories(w / "config");

  // The panorama list file `percal design` reads: PATH TYPE [indoor|outdoor] [TAG ...].
  std::ostringstream list;
  list << "# written by percal run from " << study.path.string() << "\n";
  for (const auto& [file, scene] : study.scenes.items()) {
    list << (study.panorama_dir / file).string() << " " << scene["type"].get<std::string>() << " "
         << (scene.value("indoor", false) ? "indoor" : "outdoor");
    for (const auto& tag : scene.value("tags", nlohmann::json::array())) list << " " << tag.get<std::string>();
    list << "\n";
  }
  WriteAtomically(w / "panoramas.txt", list.str());

  nlohmann::json design = study.design;
  design["panoramas"] = (w / "panoramas.txt").string();
  // Ground picks (stimuli/ground_picks.h) resolve against the study file; their content is part
  // of the design's fingerprint.
  std::string picks_text;
  if (design.contains("ground_picks") && design["ground_picks"].is_string() && !design["ground_picks"].get<std::string>().empty()) {
    fs::path picks = design["ground_picks"].get<std::string>();
    if (picks.is_relative()) picks = study.path.parent_path() / picks;
    std::ifstream in(picks);
    if (!in) throw std::invalid_argument(study.path.string() + ": design.ground_picks names " + picks.string() + ", which cannot be read");
    picks_text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    design["ground_picks"] = fs::absolute(picks).lexically_normal().string();
  }
  WriteAtomically(w / "config" / "design.json", design.dump(2) + "\n");

  std::vector<Stage> stages;
  stages.push_back({"design",
                    {"design", "--config", (w / "config" / "design.json").string(), "--out", (w / "design.json").string()},
                    w / "design.json",
                    Fingerprint(design.dump() + list.str() + picks_text)});

  const nlohmann::json& r = study.render;
  std::vector<std::string> render = {"render", (w / "design.json").string(), "--out", (w / "stimuli").string(), "--resume"};
  static const std::pair<const char*, const char*> kRenderOptions[] = {
      {"workers", "--workers"}, {"samples", "--samples"}, {"base_samples", "--base-samples"},
      {"base_scale", "--base-scale"},
      {"adaptive_threshold", "--adaptive-threshold"}, {"tonemap", "--tonemap"}, {"exposure", "--exposure"},
      {"clamp_direct", "--clamp-direct"}, {"clamp_indirect", "--clamp-indirect"},
      {"timeout_s", "--timeout"}, {"retries", "--retries"}, {"blender", "--blender"}};
  for (const auto& [key, flag] : kRenderOptions) {
    if (!r.contains(key)) continue;
    render.push_back(flag);
    render.push_back(r[key].is_string() ? r[key].get<std::string>() : r[key].dump());
  }
  for (const auto& [key, value] : r.items()) {
    bool known = false;
    for (const auto& [k, f] : kRenderOptions) known |= key == k;
    if (!known) throw std::invalid_argument(study.path.string() + ": unknown key \"render." + key + "\"");
  }
  // Samples and thresholds change the images, workers and time-outs do not.
  nlohmann::json render_fp = r;
  render_fp.erase("workers"), render_fp.erase("timeout_s"), render_fp.erase("retries");
  stages.push_back({"render", render, w / "stimuli" / "manifest.jsonl", Fingerprint(stages.back().fingerprint + render_fp.dump())});
  return stages;
}

std::string SelfBinary() { return common::SelfExecutable().string(); }

int SpawnPercal(const std::string& binary, const std::vector<std::string>& args) {
  std::vector<std::string> argv = {binary};
  argv.insert(argv.end(), args.begin(), args.end());
  return common::StartChild(argv).pid;
}

int WaitForChild(int pid) { return common::WaitChild(pid).code; }

StageRunner SelfRunner() { return BinaryRunner(SelfBinary()); }

StageRunner BinaryRunner(const std::string& binary) {
  return [binary](const std::vector<std::string>& args) { return WaitForChild(SpawnPercal(binary, args)); };
}

StageState StateOf(const StudyFile& study, const Stage& stage) {
  const fs::path stamp = StampPath(study, stage);
  if (!fs::exists(stamp) || !fs::exists(stage.output)) return StageState::kPending;
  return common::ReadFileContents(stamp) == stage.fingerprint ? StageState::kUpToDate : StageState::kStale;
}

void RunBuildStages(const StudyFile& study, const std::vector<Stage>& stages, const StageRunner& run, std::ostream& log) {
  bool upstream_ran = false;
  for (const Stage& stage : stages) {
    const StageState state = StateOf(study, stage);
    if (state == StageState::kUpToDate && !upstream_ran) {
      log << "percal run: " << stage.name << ": up to date\n";
      continue;
    }
    if (fs::exists(stage.output) && state != StageState::kPending) {
      // The stage's inputs changed since it ran. Answers refer to the stimuli: never replace
      // them under a running study.
      if (fs::exists(study.work_dir / "study.sqlite"))
        throw std::runtime_error("the " + stage.name + " stage's settings changed since it ran, but " +
                                 (study.work_dir / "study.sqlite").string() +
                                 " already holds the study; answers refer to those stimuli. Use a new work_dir for a new study.");
      const fs::path aside = study.work_dir / ".percal" / "replaced" /
                             (stage.name + "-" + std::to_string(std::chrono::system_clock::now().time_since_epoch().count()));
      fs::create_directories(aside.parent_path());
      const fs::path top = stage.name == "render" ? stage.output.parent_path() : stage.output;
      fs::rename(top, aside);
      log << "percal run: " << stage.name << ": settings changed; old output moved to " << aside.string() << "\n";
    }
    log << "percal run: " << stage.name << ": running percal";
    for (const auto& a : stage.args) log << " " << a;
    log << "\n" << std::flush;
    const int code = run(stage.args);
    if (code != 0) throw std::runtime_error("stage " + stage.name + " failed (exit code " + std::to_string(code) + "); fix the problem above and run again: finished work is kept");
    if (!fs::exists(stage.output)) throw std::runtime_error("stage " + stage.name + " succeeded but did not write " + stage.output.string());
    WriteAtomically(StampPath(study, stage), stage.fingerprint);
    upstream_ran = true;
  }
}

std::string AdminToken(const StudyFile& study) {
  if (study.server.contains("admin_token") && study.server["admin_token"].is_string()) return study.server["admin_token"];
  const fs::path path = study.work_dir / "admin_token";
  if (fs::exists(path)) return common::ReadFileContents(path);
  const std::string token = common::RandomHexToken(32);
  WriteAtomically(path, token);
  fs::permissions(path, fs::perms::owner_read | fs::perms::owner_write);
  return token;
}

std::vector<std::string> ServeArgs(const StudyFile& study, int port, const std::string& admin_token) {
  const fs::path w = study.work_dir;
  nlohmann::json config = study.server;
  config.erase("port");
  config.erase("admin_token");
  config.erase("recruitment");
  WriteAtomically(w / "config" / "server.json", config.dump(2) + "\n");
  return {"serve", (w / "stimuli").string(), "--db", (w / "study.sqlite").string(), "--config",
          (w / "config" / "server.json").string(), "--port", std::to_string(port), "--admin-token", admin_token};
}

std::vector<std::string> AnalyzeArgs(const StudyFile& study, bool simulated) {
  const fs::path w = study.work_dir;
  std::vector<std::string> args = {"analyze", "--db", (w / "study.sqlite").string(), "--stimuli", (w / "stimuli").string(),
                                   "--out", (w / "report").string()};
  if (study.analysis.contains("bootstrap")) args.insert(args.end(), {"--bootstrap", study.analysis["bootstrap"].dump()});
  if (study.analysis.value("include_flagged", false)) args.push_back("--include-flagged");
  if (simulated) args.push_back("--simulated-note");
  return args;
}

}  // namespace percal::cli
