// The labels a stimulus pair carries from the design to the analysis: its kind, its
// experiment and, for sentinels, what is wrong with the perturbed image. Inside percal they
// are enums; the strings below are their one spelling in design files, manifests, the study
// database and exports. Parse* throws std::invalid_argument naming the allowed values.
#pragma once

#include <string>
#include <string_view>

namespace percal::common {

// "trial": the two images differ in the camera; "sentinel": an attention check with an
// obvious fault in the perturbed image.
enum class StimulusKind { kTrial, kSentinel };
// The paper's experiments a design draws (stimuli/design.h): "exp1", "exp2", "exp2a".
enum class Experiment { kExp1, kExp2, kExp2a };
// A sentinel's fault: none (trials; JSON null), "tilted" or "floating".
enum class SentinelFault { kNone, kTilted, kFloating };

std::string_view ToString(StimulusKind kind);
std::string_view ToString(Experiment experiment);
std::string_view ToString(SentinelFault fault);  // "" for kNone

StimulusKind ParseStimulusKind(std::string_view text);  // "kind must be trial or sentinel, not 'x'"
Experiment ParseExperiment(std::string_view text);      // "experiment must be exp1, exp2 or exp2a, not 'x'"
SentinelFault ParseSentinelFault(std::string_view text);  // "" is kNone

}  // namespace percal::common
