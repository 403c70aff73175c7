// percal: one command line, a table of subcommands (see commands.h). This file builds two
// executables, installed side by side:
//   percal        the table, linked without OpenImageIO: Debian's libOpenImageIO pulls in about
//                 260 shared libraries, whose loading and relocation dominate a short command's
//                 run time (docs/startup.md). It runs the commands that need no image I/O itself
//                 and hands the others to percal-image (execv, same arguments).
//   percal-image  every command (PERCAL_WITH_IMAGE_IO); `percal run` and `percal slurm` start
//                 their sub-steps through it.
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <string>

#include "cli/commands.h"
#include "common/self_executable.h"

#ifdef PERCAL_WITH_IMAGE_IO
#define PERCAL_IMAGE_COMMAND(fn) fn
#else
#define PERCAL_IMAGE_COMMAND(fn) nullptr  // runs in percal-image
#endif

namespace {

using namespace percal::cli;

struct Command {
  const char* name;
  int (*run)(int, char**);  // null: the command lives in percal-image
  const char* help;
};

const Command kCommands[] = {
    {"run", PERCAL_IMAGE_COMMAND(RunStudy), "run a study file: build what is missing, serve, simulate, analyze"},
    {"camera", RunCameraInfo, "conversions for one camera: FoV, focal, horizon midpoint, reference angles"},
    {"crop", PERCAL_IMAGE_COMMAND(RunCrop), "one crop of an equirectangular panorama for given camera parameters"},
    {"dataset", PERCAL_IMAGE_COMMAND(RunDataset), "N crops per panorama with sampled cameras and metadata, or regenerate from metadata"},
    {"undistort", PERCAL_IMAGE_COMMAND(RunUndistort), "remove unified-model lens distortion (reproject onto a pinhole)"},
    {"horizon", PERCAL_IMAGE_COMMAND(RunHorizon), "draw the curved horizon of a camera over an image"},
    {"design", PERCAL_IMAGE_COMMAND(RunDesign), "draw a study design (exp1, exp2, exp2a, sentinels)"},
    {"render", PERCAL_IMAGE_COMMAND(RunRender), "render a design into a stimulus set with Blender Cycles"},
    {"merge-sets", PERCAL_IMAGE_COMMAND(RunMergeSets), "merge stimulus sets (e.g. shards) into one"},
    {"check-set", PERCAL_IMAGE_COMMAND(RunCheckSet), "list the stimuli of a set that miss the quality thresholds, and why"},
    {"slurm", PERCAL_IMAGE_COMMAND(RunSlurm), "render a design as a Slurm array job (submit, resubmit, status, merge)"},
    {"pick", PERCAL_IMAGE_COMMAND(RunPick), "click insertion points on background crops in the browser"},
    {"serve", RunServe, "run the 2AFC study server on a stimulus set"},
    {"export", RunExport, "export study answers (CSV/JSON) joined with stimulus metadata"},
    {"simulate", RunSimulate, "simulated observers with a known measure -> answers export (CSV or SQLite)"},
    {"analyze", RunAnalyze, "answers -> curves, 7x7 maps, fitted measure with intervals, figures, report.html"},
    {"measure", RunMeasure, "the perceptual measure file: import the authors' planes, evaluate points"},
    {"score", RunScore, "score a calibration method's predictions with the perceptual measure"},
    {"version", RunVersion, "print the version"},
};

void PrintUsage(std::ostream& out) {
  out << "usage: percal <command> [options]   (percal <command> --help for its options)\n\ncommands:\n";
  for (const auto& c : kCommands) out << "  " << c.name << std::string(14 - std::strlen(c.name), ' ') << c.help << "\n";
}

// Replaces this process with percal-image from this executable's folder, same arguments.
int RunInImageBinary(char** argv) {
  std::filesystem::path folder;
  try {
    folder = percal::common::SelfExecutable().parent_path();
  } catch (const std::runtime_error&) {  // no /proc: the folder this was started from
    folder = std::filesystem::path(argv[0]).parent_path();
  }
  const std::filesystem::path image = folder / "percal-image";
  const std::string path = image.string();
  argv[0] = const_cast<char*>(path.c_str());
  ::execv(path.c_str(), argv);
  std::cerr << "percal: '" << argv[1] << "' runs in " << path << " (the commands with image I/O), which cannot be started: "
            << std::strerror(errno) << "\n";
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "help")) {
    PrintUsage(std::cout);
    return argc < 2 ? 2 : 0;
  }
  for (const auto& c : kCommands)
    if (std::strcmp(argv[1], c.name) == 0) return c.run ? c.run(argc - 1, argv + 1) : RunInImageBinary(argv);
  std::cerr << "percal: unknown command '" << argv[1] << "'\n\n";
  PrintUsage(std::cerr);
  return 2;
}
