// The lapse rate: the share of the fit's answers given at random. Measured where it can be
// measured, on sentinels: their defect (a tilted or floating object) is obvious, so an
// attentive observer misses one only by lapsing, and then answers right half the time.
//
// Selection: the rejection rule (attention_rules.h) removes participants whose sentinels
// went wrong, honest ones who happened to lapse early included, and keeps random clickers
// who met too few sentinels to be judged. Neither 2 wrong / answered over accepted
// participants (0.023-0.037 for a true 0.05) nor any count over a selected set measures the
// lapse of the answers the fit uses. The estimate is therefore a two-class mixture fitted by
// maximum likelihood (EM) to the sentinel records of *all* participants, accepted and
// rejected, where no selection has happened yet:
//   honest  (share 1 - c): each sentinel wrong with q = lapse_honest / 2;
//   random  (share c):     each sentinel wrong with 1/2.
// The lapse of the fit's answers is then the average over accepted participants, weighted by
// their used trial answers u_p, of r_p + (1 - r_p) lapse_honest, r_p the posterior chance
// that p answers at random given their sentinel record (c for someone without sentinels).
// Too-fast sentinel answers (below min_response_ms) are flagged random answers and measure
// nothing: they are left out of the records.
#pragma once

#include <vector>

#include "analysis/attention_rules.h"
#include "analysis/response_table.h"

namespace percal::analysis {

struct SentinelCounts {
  // Per table participant: attentive (not too-fast) sentinel answers, wrong ones, whether
  // rejected, and their answers in `used` that are trials (the fit's answers).
  std::vector<double> answered, wrong, used_trials;
  std::vector<uint8_t> rejected;
  double Answered() const;  // of accepted participants
  double Wrong() const;
};

SentinelCounts CountSentinels(const ResponseTable& table, const std::vector<size_t>& used, const AttentionRules& rules = {});

struct LapseFit {
  double lapse = 0;          // of the fit's answers (accepted participants)
  double honest_lapse = 0;   // of the honest class
  double random_share = 0;   // prior share of random answerers among all participants
};

// Participant weights (a bootstrap's multiplicities) multiply each participant's terms;
// nullptr: all 1. Lapses in [0, 1].
LapseFit EstimateLapse(const SentinelCounts& counts, const std::vector<double>* weights = nullptr);

// The raw estimate, 2 wrong / answered of accepted participants (biased by the selection).
double NaiveLapse(double answered, double wrong, double max_lapse = 0.5);

}  // namespace percal::analysis
