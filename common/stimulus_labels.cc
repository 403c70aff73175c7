#include "common/stimulus_labels.h"

#include <stdexcept>

namespace percal::common {

std::string_view ToString(StimulusKind kind) { return kind == StimulusKind::kTrial ? "trial" : "sentinel"; }

std::string_view ToString(Experiment experiment) {
  switch (experiment) {
    case Experiment::kExp1: return "exp1";
    case Experiment::kExp2: return "exp2";
    case Experiment::kExp2a: return "exp2a";
  }
  return "?";
}

std::string_view ToString(SentinelFault fault) {
  switch (fault) {
    case SentinelFault::kNone: return "";
    case SentinelFault::kTilted: return "tilted";
    case SentinelFault::kFloating: return "floating";
  }
  return "?";
}

StimulusKind ParseStimulusKind(std::string_view text) {
  if (text == "trial") return StimulusKind::kTrial;
  if (text == "sentinel") return StimulusKind::kSentinel;
  throw std::invalid_argument("kind must be trial or sentinel, not '" + std::string(text) + "'");
}

Experiment ParseExperiment(std::string_view text) {
  for (Experiment e : {Experiment::kExp1, Experiment::kExp2, Experiment::kExp2a})
    if (text == ToString(e)) return e;
  throw std::invalid_argument("experiment must be exp1, exp2 or exp2a, not '" + std::string(text) + "'");
}

SentinelFault ParseSentinelFault(std::string_view text) {
  for (SentinelFault f : {SentinelFault::kNone, SentinelFault::kTilted, SentinelFault::kFloating})
    if (text == ToString(f)) return f;
  throw std::invalid_argument("sentinel must be tilted, floating or null, not '" + std::string(text) + "'");
}

}  // namespace percal::common
