#include "analysis/response_table_builder.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>

#include "analysis/csv_table.h"  // ParseDouble
#include "analysis/huge_pages.h"
#include "analysis/load_responses.h"

namespace percal::analysis {

namespace {
// Order matches the Column enum below.
const std::vector<std::string> kRequired = {
    "participant_id", "hit_id", "stimulus_id", "kind", "experiment", "chose_gt", "response_ms",
    "gt_horizon_midpoint", "gt_roll_deg", "gt_hfov_deg", "gt_xi",
    "d_horizon_midpoint", "d_roll_deg", "d_hfov_deg", "d_xi", "perturbed", "object",
    "object_height_fraction", "mean_brightness", "scene_type", "indoor", "insertion_x", "panorama"};
// Optional: the server's verdicts (without them analyze applies the attention rules) and
// the answer time (for the burst rule and the order of the sentinels).
const std::vector<std::string> kOptional = {"flagged", "participant_rejected", "answered_at"};
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool IsNull(std::string_view v) { return v.empty() || v == "NULL" || v == "null" || v == "NaN" || v == "nan"; }
}  // namespace

const std::vector<std::string>& RequiredAnswerColumns() { return kRequired; }

namespace {
const char* ColumnName(int col) {
  return col < static_cast<int>(kRequired.size()) ? kRequired[col].c_str() : kOptional[col - kRequired.size()].c_str();
}

// Days since 1970-01-01 of a proleptic Gregorian date (Howard Hinnant's algorithm).
double DaysFromCivil(int Y, int M, int D) {
  const int y = Y - (M <= 2);
  const int era = (y >= 0 ? y : y - 399) / 400;
  const int yoe = y - era * 400;
  const int doy = (153 * (M + (M > 2 ? -3 : 9)) + 2) / 5 + D - 1;
  const int doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097.0 + doe - 719468;
}

// The exact form the server writes, `YYYY-MM-DDTHH:MM:SS[.fff][Z]`, without sscanf (which
// cost a quarter of the CSV load): NaN when `v` is not in that form (ParseTimeMs then
// tries the lenient path).
double ParseIsoUtcMs(std::string_view v) {
  if (v.size() < 19 || v[4] != '-' || v[7] != '-' || v[10] != 'T' || v[13] != ':' || v[16] != ':') return kNaN;
  auto digits = [&](size_t at, size_t n, int* out) {
    int x = 0;
    for (size_t k = at; k < at + n; ++k) {
      const unsigned d = static_cast<unsigned char>(v[k]) - '0';
      if (d > 9) return false;
      x = 10 * x + static_cast<int>(d);
    }
    *out = x;
    return true;
  };
  int Y, M, D, h, m, s;
  if (!digits(0, 4, &Y) || !digits(5, 2, &M) || !digits(8, 2, &D) || !digits(11, 2, &h) || !digits(14, 2, &m) ||
      !digits(17, 2, &s))  // s: only checked, the seconds are parsed with their fraction below
    return kNaN;
  std::string_view seconds = v.substr(17);  // "SS[.fff]", parsed whole as sscanf's %lf did
  if (seconds.back() == 'Z') seconds.remove_suffix(1);
  if (seconds.size() > 2) {
    if (seconds[2] != '.' || seconds.size() < 4) return kNaN;
    for (const char c : seconds.substr(3))
      if (c < '0' || c > '9') return kNaN;
  }
  double sec = 0;
  const auto [end, ec] = std::from_chars(seconds.data(), seconds.data() + seconds.size(), sec);
  if (ec != std::errc() || end != seconds.data() + seconds.size()) return kNaN;
  return ((DaysFromCivil(Y, M, D) * 24 + h) * 60 + m) * 60000.0 + sec * 1000.0;
}

// ISO 8601 UTC `YYYY-MM-DDTHH:MM:SS[.fff][Z]` (the server's answered_at), or a plain number
// of milliseconds (e.g. a jsPsych time stamp); NaN when neither.
double ParseTimeMs(std::string_view v) {
  if (v.empty()) return kNaN;
  if (const double fast = ParseIsoUtcMs(v); !std::isnan(fast)) return fast;
  double ms = 0;
  if (const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), ms); ec == std::errc() && end == v.data() + v.size())
    return ms;
  int Y, M, D, h, m;
  double sec;
  if (v.size() < 19 || std::sscanf(std::string(v.substr(0, 32)).c_str(), "%4d-%2d-%2dT%2d:%2d:%lf", &Y, &M, &D, &h, &m, &sec) != 6)
    return kNaN;
  return ((DaysFromCivil(Y, M, D) * 24 + h) * 60 + m) * 60000.0 + sec * 1000.0;
}
}  // namespace

enum ResponseTableBuilder::Column : int {
  kParticipant, kHit, kStimulus, kKind, kExperiment, kChoseGt, kResponseMs,
  kGtMidpoint, kGtRoll, kGtHfov, kGtXi, kDMidpoint, kDRoll, kDHfov, kDXi, kPerturbed, kObject,
  kObjectHeight, kBrightness, kSceneType, kIndoor, kInsertionX, kPanorama,
  kFlagged, kRejected, kAnsweredAt};  // optional ones, in kOptional order

ResponseTableBuilder::ResponseTableBuilder(const std::vector<std::string>& header, std::string source)
    : source_(std::move(source)), column_count_(header.size()) {
  std::string missing;
  for (const auto& name : kRequired) {
    int found = -1;
    for (size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) found = static_cast<int>(i);
    if (found < 0) missing += (missing.empty() ? "" : ", ") + name;
    col_.push_back(found);
  }
  if (!missing.empty())
    throw InputError(source_ + ": not an answers export (docs/formats.md): missing column(s) " + missing);
  for (const auto& name : kOptional) {
    int found = -1;
    for (size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) found = static_cast<int>(i);
    col_.push_back(found);
  }
  if ((col_[kFlagged] < 0) != (col_[kRejected] < 0))
    throw InputError(source_ + ": give both columns flagged and participant_rejected, or neither (then analyze applies "
                               "the attention rules itself)");
  table_.source = source_;
  table_.server_flags = col_[kFlagged] >= 0;
  if (!table_.server_flags) table_.attention_source = "none yet (the source has no server flags)";
}

int ResponseTableBuilder::stimulus_column() const { return col_[kStimulus]; }

void ResponseTableBuilder::Fail(size_t row, const char* column, std::string_view value, const char* why) const {
  throw InputError(source_ + ": row " + std::to_string(row) + ", column " + column + ": " + why + " (got '" +
                   std::string(value.substr(0, 40)) + "')");
}

double ResponseTableBuilder::Number(const std::vector<std::string_view>& f, int col, size_t row, bool allow_empty) const {
  const std::string_view v = f[col_[col]];
  if (IsNull(v)) {
    if (!allow_empty) Fail(row, ColumnName(col), v, "a number is required");
    return kNaN;
  }
  double x = 0;
  if (!ParseDouble(v, &x) || !std::isfinite(x)) Fail(row, ColumnName(col), v, "not a finite number");
  return x;
}

int ResponseTableBuilder::Flag(const std::vector<std::string_view>& f, int col, size_t row, bool allow_empty) const {
  const std::string_view v = f[col_[col]];
  if (v == "0" || v == "false") return 0;
  if (v == "1" || v == "true") return 1;
  if (allow_empty && IsNull(v)) return -1;
  Fail(row, ColumnName(col), v, "expected 0 or 1");
}

int32_t ResponseTableBuilder::Intern(IdIndex& ids, std::vector<std::string>& names, std::string_view key, bool& inserted) {
  return ids.Intern(key, names, &inserted);
}

void ResponseTableBuilder::AddRow(const std::vector<std::string_view>& f, size_t row) {
  if (f.size() != column_count_)
    throw InputError(source_ + ": row " + std::to_string(row) + " has " + std::to_string(f.size()) + " fields, the header " +
                     std::to_string(column_count_));
  AnswerRecord a;
  if (f[col_[kParticipant]].empty()) Fail(row, "participant_id", "", "empty");
  const std::string_view stimulus_id = f[col_[kStimulus]];
  if (stimulus_id.empty()) Fail(row, "stimulus_id", "", "empty");
  // The stimulus index is larger than the caches: start its memory access before the row's other work.
  const uint64_t stimulus_hash = IdIndex::Hash(stimulus_id);
  stimulus_index_.Prefetch(stimulus_hash);
  bool inserted = false;
  // Exports list a HIT's answers together: most rows repeat the previous participant and HIT.
  const std::string_view participant = f[col_[kParticipant]], hit = f[col_[kHit]];
  if (table_.answers.empty() || participant != table_.participant_ids[last_.participant])
    last_.participant = Intern(participant_index_, table_.participant_ids, participant, inserted);
  if (table_.answers.empty() || hit != table_.hit_ids[last_.hit]) last_.hit = Intern(hit_index_, table_.hit_ids, hit, inserted);
  a.participant = last_.participant, a.hit = last_.hit;
  a.chose_gt = static_cast<uint8_t>(Flag(f, kChoseGt, row, false));
  if (table_.server_flags) {
    a.flagged = static_cast<uint8_t>(Flag(f, kFlagged, row, false));
    a.participant_rejected = static_cast<uint8_t>(Flag(f, kRejected, row, false));
  }
  if (col_[kAnsweredAt] >= 0) {
    const std::string_view at = f[col_[kAnsweredAt]];
    a.answered_at_ms = ParseTimeMs(at);
    if (!IsNull(at) && !std::isfinite(a.answered_at_ms))
      Fail(row, "answered_at", at, "expected ISO 8601 (2026-12-13T12:00:00Z) or milliseconds");
  }
  a.response_ms = static_cast<float>(Number(f, kResponseMs, row, true));

  a.stimulus = stimulus_index_.Intern(stimulus_id, stimulus_hash, stimulus_ids_, &inserted);
  if (inserted) {  // metadata is read once per stimulus
    StimulusInfo s;
    s.id = std::string(stimulus_id);
    try {
      s.kind = common::ParseStimulusKind(f[col_[kKind]]);
    } catch (const std::invalid_argument&) {
      Fail(row, "kind", f[col_[kKind]], "expected trial or sentinel");
    }
    s.experiment = std::string(f[col_[kExperiment]]);
    const bool trial = s.IsTrial();
    s.gt_value = {Number(f, kGtMidpoint, row, !trial), Number(f, kGtRoll, row, !trial), Number(f, kGtHfov, row, !trial),
                  Number(f, kGtXi, row, !trial)};
    s.error = {Number(f, kDMidpoint, row, !trial), Number(f, kDRoll, row, !trial), Number(f, kDHfov, row, !trial),
               Number(f, kDXi, row, !trial)};
    std::string_view perturbed = f[col_[kPerturbed]];
    while (!perturbed.empty()) {
      const size_t cut = perturbed.find(';');
      const std::string_view name = perturbed.substr(0, cut);
      if (!name.empty()) {
        const auto p = measure::ParseParameter(std::string(name));
        if (!p) Fail(row, "perturbed", name, "unknown parameter (pitch, roll, hfov, xi)");
        s.perturbed_mask |= static_cast<uint8_t>(1u << ParameterIndex(*p));
      }
      perturbed = cut == std::string_view::npos ? std::string_view() : perturbed.substr(cut + 1);
    }
    s.object = std::string(f[col_[kObject]]);
    s.scene_type = std::string(f[col_[kSceneType]]);
    s.panorama = std::string(f[col_[kPanorama]]);
    s.indoor = Flag(f, kIndoor, row, true);
    s.object_height_fraction = Number(f, kObjectHeight, row, true);
    s.mean_brightness = Number(f, kBrightness, row, true);
    s.insertion_x = Number(f, kInsertionX, row, true);
    s.image_width = kNaN;
    PushBackOnHugePages(table_.stimuli, std::move(s));
  }
  PushBackOnHugePages(table_.answers, a);
}

void ResponseTableBuilder::Reserve(size_t answers) { ReserveOnHugePages(table_.answers, answers); }

ResponseTable ResponseTableBuilder::Finish() { return std::move(table_); }

}  // namespace percal::analysis
