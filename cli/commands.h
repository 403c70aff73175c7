// The percal subcommands. Each RunX(argc, argv) is a thin shell: it parses options with
// CLI11 and calls library functions that the tests call directly. argv[0] is the subcommand.
// Exit codes: 0 success, 1 runtime failure, 2 bad usage or bad input.
#pragma once

namespace percal::cli {

int RunVersion(int argc, char** argv);
int RunStudy(int argc, char** argv);
int RunCameraInfo(int argc, char** argv);
int RunAnalyze(int argc, char** argv);
int RunSimulate(int argc, char** argv);
int RunMeasure(int argc, char** argv);
int RunScore(int argc, char** argv);
int RunDesign(int argc, char** argv);
int RunRender(int argc, char** argv);
int RunMergeSets(int argc, char** argv);
int RunCheckSet(int argc, char** argv);
int RunCrop(int argc, char** argv);
int RunDataset(int argc, char** argv);
int RunUndistort(int argc, char** argv);
int RunHorizon(int argc, char** argv);
int RunServe(int argc, char** argv);
int RunExport(int argc, char** argv);
int RunPick(int argc, char** argv);
int RunSlurm(int argc, char** argv);

}  // namespace percal::cli
