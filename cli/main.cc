// percal: one executable, a table of subcommands (see commands.h).
#include <cstring>
#include <iostream>
#include <string>

#include "cli/commands.h"

namespace {

struct Command {
  const char* name;
  int (*run)(int, char**);
  const char* help;
};

const Command kCommands[] = {
    {"run", percal::cli::RunStudy, "run a study file: build what is missing, serve, simulate, analyze"},
    {"camera", percal::cli::RunCameraInfo, "conversions for one camera: FoV, focal, horizon midpoint, reference angles"},
    {"crop", percal::cli::RunCrop, "one crop of an equirectangular panorama for given camera parameters"},
    {"dataset", percal::cli::RunDataset, "N crops per panorama with sampled cameras and metadata, or regenerate from metadata"},
    {"undistort", percal::cli::RunUndistort, "remove unified-model lens distortion (reproject onto a pinhole)"},
    {"horizon", percal::cli::RunHorizon, "draw the curved horizon of a camera over an image"},
    {"design", percal::cli::RunDesign, "draw a study design (exp1, exp2, exp2a, sentinels)"},
    {"render", percal::cli::RunRender, "render a design into a stimulus set with Blender Cycles"},
    {"merge-sets", percal::cli::RunMergeSets, "merge stimulus sets (e.g. shards) into one"},
    {"check-set", percal::cli::RunCheckSet, "list the stimuli of a set that miss the quality thresholds, and why"},
    {"slurm", percal::cli::RunSlurm, "render a design as a Slurm array job (submit, resubmit, status, merge)"},
    {"pick", percal::cli::RunPick, "click insertion points on background crops in the browser"},
    {"serve", percal::cli::RunServe, "run the 2AFC study server on a stimulus set"},
    {"export", percal::cli::RunExport, "export study answers (CSV/JSON) joined with stimulus metadata"},
    {"simulate", percal::cli::RunSimulate, "simulated observers with a known measure -> answers export (CSV or SQLite)"},
    {"analyze", percal::cli::RunAnalyze, "answers -> curves, 7x7 maps, fitted measure with intervals, figures, report.html"},
    {"measure", percal::cli::RunMeasure, "the perceptual measure file: import the authors' planes, evaluate points"},
    {"score", percal::cli::RunScore, "score a calibration method's predictions with the perceptual measure"},
    {"version", percal::cli::RunVersion, "print the version"},
};

void PrintUsage(std::ostream& out) {
  out << "usage: percal <command> [options]   (percal <command> --help for its options)\n\ncommands:\n";
  for (const auto& c : kCommands) out << "  " << c.name << std::string(14 - std::strlen(c.name), ' ') << c.help << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "help")) {
    PrintUsage(std::cout);
    return argc < 2 ? 2 : 0;
  }
  for (const auto& c : kCommands)
    if (std::strcmp(argv[1], c.name) == 0) return c.run(argc - 1, argv + 1);
  std::cerr << "percal: unknown command '" << argv[1] << "'\n\n";
  PrintUsage(std::cerr);
  return 2;
}
