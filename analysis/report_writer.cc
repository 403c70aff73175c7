#include "analysis/report_writer.h"
#include "common/atomic_file.h"
#include "common/child_process.h"
#include "common/resource_dir.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "analysis/parameter_axes.h"
#include "analysis/robust_stats.h"

namespace percal::analysis {

namespace fs = std::filesystem;

using common::WriteFileAtomically;

namespace {

nlohmann::json Num(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); }

std::string Html(const std::string& s) {
  std::string out;
  for (char c : s) out += c == '<' ? "&lt;" : c == '>' ? "&gt;" : c == '&' ? "&amp;" : std::string(1, c);
  return out;
}

std::string Fixed(double x, int digits) {
  if (!std::isfinite(x)) return "&ndash;";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}

std::string PValue(double p) {
  char buf[64];
  std::snprintf(buf, sizeof buf, p < 1e-4 ? "%.1e" : "%.4f", p);
  return buf;
}

// Per plane and ground-truth bin: pooled observed share per error bin, and the fitted curve.
nlohmann::json FitJson(const AnalysisResult& r, const ResponseTable& t) {
  nlohmann::json planes = nlohmann::json::array();
  for (Parameter p : measure::kAllParameters) {
    const int pi = ParameterIndex(p);
    const ParameterAxes& ax = AxesOf(p);
    const PlaneFit& fit = r.fits[pi];
    // Curves at 7 ground-truth bins (the paper's), drawn from the fit at the bin centres.
    const int bins = 7, error_bins = 15;
    const std::vector<double> centres = Linspace(ax.value_min + 0.5 * (ax.value_max - ax.value_min) / bins,
                                                 ax.value_max - 0.5 * (ax.value_max - ax.value_min) / bins, bins);
    std::vector<std::vector<double>> k(bins, std::vector<double>(error_bins, 0)), n = k;
    for (const auto& sh : r.shares) {
      const StimulusInfo& s = t.stimuli[sh.stimulus];
      if (s.SingleParameter() != pi) continue;
      const int b = BinOf(s.gt_value[pi], ax.value_min, ax.value_max, bins);
      const int e = BinOf(s.error[pi], ax.error_min, ax.error_max, error_bins);
      if (b < 0 || e < 0) continue;
      k[b][e] += sh.chose_gt, n[b][e] += sh.answers;
    }
    nlohmann::json jb = nlohmann::json::array();
    const double width = (ax.error_max - ax.error_min) / error_bins;
    for (int b = 0; b < bins; ++b) {
      nlohmann::json observed = nlohmann::json::array(), curve = nlohmann::json::array();
      for (int e = 0; e < error_bins; ++e) {
        if (n[b][e] <= 0) continue;
        const Interval w = WilsonInterval(k[b][e], n[b][e]);
        observed.push_back({{"error", ax.error_min + (e + 0.5) * width}, {"answers", n[b][e]},
                            {"share", k[b][e] / n[b][e]}, {"lower", w.lower}, {"upper", w.upper}});
      }
      for (double e : Linspace(ax.error_min, ax.error_max, 121))
        curve.push_back({e, Num(fit.ObservedShare(centres[b], e))});
      jb.push_back({{"value", centres[b]}, {"observed", observed}, {"fitted_share", curve}});
    }
    planes.push_back({{"parameter", measure::ParameterName(p)}, {"unit", ax.unit}, {"lapse", fit.lapse},
                      {"lapse_95", r.bootstrap.resamples > 0 ? nlohmann::json{r.bootstrap.planes[pi].lapse_lower,
                                                                              r.bootstrap.planes[pi].lapse_upper}
                                                             : nlohmann::json()},
                      {"smoothness", {{"across_values_multiplier", r.smoothness[pi].multiplier},
                                      {"along_error_multiplier", r.smoothness[pi].error_multiplier},
                                      {"candidate_scores", r.smoothness[pi].score}}},
                      {"bins", jb}});
  }
  return planes;
}

std::string StimulusSharesCsv(const AnalysisResult& r, const ResponseTable& t) {
  std::ostringstream out;
  out.precision(10);
  out << "stimulus_id,kind,experiment,perturbed,parameter,value,error,answers,chose_gt,share,wilson_lower,wilson_upper\n";
  for (const auto& sh : r.shares) {
    const StimulusInfo& s = t.stimuli[sh.stimulus];
    std::string perturbed;
    for (Parameter p : measure::kAllParameters)
      if (s.Perturbs(p)) perturbed += (perturbed.empty() ? "" : ";") + std::string(measure::ParameterName(p));
    const int single = s.SingleParameter();
    out << '"' << s.id << "\"," << common::ToString(s.kind) << ',' << s.experiment << ',' << perturbed << ',';
    if (single >= 0)
      out << measure::ParameterName(measure::kAllParameters[single]) << ',' << s.gt_value[single] << ',' << s.error[single];
    else
      out << ",,";
    out << ',' << sh.answers << ',' << sh.chose_gt << ',' << sh.share << ',' << sh.lower << ',' << sh.upper << '\n';
  }
  return out.str();
}

std::string GroupTestsCsv(const AnalysisResult& r) {
  std::ostringstream out;
  out << "factor,parameter,groups,stimuli,lr_statistic,df,p_value,note\n";
  for (const auto& g : r.groups) {
    std::string names;
    for (const auto& c : g.groups) names += (names.empty() ? "" : ";") + c.group;
    out << g.factor << ',' << measure::ParameterName(g.parameter) << ",\"" << names << "\"," << g.stimuli << ','
        << g.statistic << ',' << g.df << ',' << g.p_value << ",\"" << g.note << "\"\n";
  }
  return out.str();
}

std::string Figure(const std::string& name, const std::string& caption, bool drawn) {
  if (!drawn) return "<p class=missing>Figure " + Html(name) + " not drawn (see the note at the top).</p>\n";
  return "<figure><a href=\"figures/" + name + ".svg\"><img src=\"figures/" + name + ".png\" alt=\"" + Html(caption) +
         "\"></a><figcaption>" + Html(caption) + " (<a href=\"figures/" + name + ".svg\">SVG</a>)</figcaption></figure>\n";
}

// The page head, the simulated-data banner and the source line.
void WriteReportHead(std::ostream& h, const StudySummary& s, const ResponseTable& t, bool simulated, const ReportOutcome& figs) {
  h << "<!DOCTYPE html>\n<html lang=en><head><meta charset=utf-8><title>percal analysis</title><style>"
       "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}table{border-collapse:collapse;margin:1em 0}"
       "td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}th{background:#eee}td.l{text-align:left}"
       "img{max-width:100%}.banner{background:#fde2a4;border:2px solid #c98a00;padding:1em;font-size:1.2em}"
       ".missing{color:#a00}figure{margin:1.5em 0}</style></head><body>\n";
  if (simulated)
    h << "<div class=banner><b>SIMULATED DATA.</b> These answers come from simulated observers, not from people. "
         "Nothing in this report is a finding about human perception.</div>\n";
  h << "<h1>percal analysis</h1>\n<p>Source: " << Html(t.source) << ". "
    << (s.include_flagged ? "Flagged answers and rejected participants are <b>included</b>."
                          : "Flagged answers and all answers of rejected participants are excluded.")
    << "</p>\n";
  if (!figs.figures_drawn) h << "<p class=missing>Figures were not drawn: " << Html(figs.figures_message) << "</p>\n";
}

void WriteStudySection(std::ostream& h, const StudySummary& s) {
  h << "<h2>Study</h2><table>";
  auto row = [&](const std::string& k, const std::string& v) { h << "<tr><td class=l>" << k << "</td><td>" << v << "</td></tr>"; };
  row("participants", std::to_string(s.participants));
  row("submissions (HITs)", std::to_string(s.submissions));
  row("accepted participants", std::to_string(s.accepted_participants));
  row("rejected participants", std::to_string(s.rejected_participants));
  row("answers", std::to_string(s.answers_total));
  row("rejected answers (flagged or from rejected participants)", std::to_string(s.rejected_answers));
  row("trial answers used", std::to_string(s.trial_answers_used));
  row("stimuli answered", std::to_string(s.stimuli_answered));
  row("answers per stimulus, mean / median", Fixed(s.answers_per_stimulus_mean, 2) + " / " + Fixed(s.answers_per_stimulus_median, 1));
  row("median response time (s)", Fixed(s.median_response_ms / 1000, 2));
  h << "</table>\n<p>Per-stimulus shares with Wilson 95 % intervals: <a href=stimulus_shares.csv>stimulus_shares.csv</a>.</p>\n";

}

// Sensitivity curves and the joint maps.
void WriteCurvesSection(std::ostream& h, const AnalysisResult& r, const ReportOutcome& figs) {
  h << "<h2>Sensitivity curves</h2><p>Single-parameter pairs only (sentinels excluded); x = signed error "
       "(estimate &minus; ground truth; pitch as the horizon midpoint, +0.5 = top edge), median and quartiles across stimuli.</p>"
       "<table><tr><th>parameter</th><th>unit</th><th>mean IQR (share)</th></tr>";
  for (const auto& c : r.curves)
    h << "<tr><td class=l>" << measure::ParameterName(c.parameter) << "</td><td class=l>" << AxesOf(c.parameter).unit
      << "</td><td>" << Fixed(c.mean_iqr, 3) << "</td></tr>";
  h << "</table>\n" << Figure("curves", "Share choosing the ground truth against the signed error", figs.figures_drawn);

  h << "<h2>Joint maps (7 &times; 7)</h2><p>Median per-stimulus share per (ground-truth value, error) bin; the number "
       "is the count of stimuli; grey: empty, hatched: impossible (the estimate would leave the physical range).</p>\n";
  for (const auto& m : r.maps)
    h << Figure(std::string("joint_map_") + measure::ParameterName(m.parameter),
                std::string("Joint map, ") + measure::ParameterName(m.parameter), figs.figures_drawn);

}

void WriteFitSection(std::ostream& h, const AnalysisResult& r, const ReportOutcome& figs) {
  h << "<h2>The fitted measure</h2><p>Per error sign and ground-truth value node, m(|e|) is monotone piecewise-linear "
       "from 50 % at zero error with knots at the grid's error nodes: it can stay at 50 % (a tolerance zone), rise, and "
       "level off at a plateau at or below 100 %; knots are interpolated linearly between value nodes. The share choosing the ground truth is lapse/2 + (1 &minus; lapse) m, with the lapse "
       "measured from the sentinels of accepted participants (" << Fixed(r.sentinel_wrong, 0) << " wrong of "
    << Fixed(r.sentinel_answers, 0) << "; a two-class mixture of honest observers and random answerers fitted to the sentinels of all participants "
       "corrects the rejection rule's selection, raw estimate "
    << Fixed(r.naive_lapse, 3) << "). Penalised binomial maximum likelihood on per-stimulus counts; attention filtering: "
    << r.attention_source << ". "
       "The measure file (<a href=measure.json>measure.json</a>) holds m on the authors' 15 &times; 15 grids";
  if (r.bootstrap.resamples > 0)
    h << " with bootstrap 95 % intervals (" << r.bootstrap.resamples
      << " resamples of participants and stimuli; answer weight = product of the two resampling counts)";
  h << ".</p><table><tr><th>parameter</th><th>answers in fit</th><th>lapse</th><th>lapse 95 %</th>"
       "<th>tolerance |e| (median over value nodes), e&lt;0</th><th>e&gt;0</th><th>plateau (median), e&lt;0</th><th>e&gt;0</th></tr>";
  for (Parameter p : measure::kAllParameters) {
    const PlaneFit& f = r.fits[ParameterIndex(p)];
    std::vector<double> sat[2], plateau[2];
    double answers = 0;
    for (size_t b = 0; b < f.value_nodes.size(); ++b)
      for (int side = 0; side < 2; ++side) {
        answers += f.answers[b][side];
        if (f.defined[side]) sat[side].push_back(f.Tolerance(static_cast<int>(b), side)), plateau[side].push_back(100 * f.Plateau(static_cast<int>(b), side));
      }
    const auto& bi = r.bootstrap.planes[ParameterIndex(p)];
    h << "<tr><td class=l>" << measure::ParameterName(p) << "</td><td>" << static_cast<long>(answers) << "</td><td>"
      << Fixed(f.lapse, 3) << "</td><td>"
      << (r.bootstrap.resamples > 0 ? Fixed(bi.lapse_lower, 3) + " &ndash; " + Fixed(bi.lapse_upper, 3) : "&ndash;")
      << "</td><td>" << Fixed(Quantile(sat[0], 0.5), 3) << " " << AxesOf(p).unit << "</td><td>"
      << Fixed(Quantile(sat[1], 0.5), 3) << " " << AxesOf(p).unit << "</td><td>" << Fixed(Quantile(plateau[0], 0.5), 1)
      << " %</td><td>" << Fixed(Quantile(plateau[1], 0.5), 1) << " %</td></tr>";
  }
  h << "</table>\n";
  for (Parameter p : measure::kAllParameters) {
    const std::string name = measure::ParameterName(p);
    h << Figure("fit_" + name, "Fit per ground-truth bin, " + name + " (points: pooled observed share, Wilson 95 %)",
                figs.figures_drawn);
  }
  h << Figure("measure_grids", "The fitted measure on the 15 x 15 grids (percent) and the bootstrap interval width",
              figs.figures_drawn);

}

void WriteGroupsSection(std::ostream& h, const AnalysisResult& r, const ReportOutcome& figs) {
  h << "<h2>Group comparisons</h2><p>Logistic-regression likelihood-ratio test per factor and parameter "
       "(null: intercept and one slope per error sign; full: plus per-group intercept and slopes), single-parameter "
       "trials. Table also in <a href=group_tests.csv>group_tests.csv</a>.</p><table><tr><th>factor</th><th>parameter</th>"
       "<th>groups</th><th>stimuli</th><th>LR</th><th>df</th><th>p</th><th>note</th></tr>";
  for (const auto& g : r.groups) {
    std::string names;
    for (const auto& c : g.groups) names += (names.empty() ? "" : ", ") + c.group;
    h << "<tr><td class=l>" << g.factor << "</td><td class=l>" << measure::ParameterName(g.parameter) << "</td><td class=l>"
      << Html(names) << "</td><td>" << g.stimuli << "</td><td>" << Fixed(g.statistic, 2) << "</td><td>" << g.df
      << "</td><td>" << (g.df > 0 ? PValue(g.p_value) : "&ndash;") << "</td><td class=l>" << Html(g.note) << "</td></tr>";
  }
  h << "</table>\n";
  std::vector<std::string> factors;
  for (const auto& g : r.groups)
    if (factors.empty() || factors.back() != g.factor) factors.push_back(g.factor);
  for (const auto& f : factors) h << Figure("groups_" + f, "Per-group curves: " + f + " (Wilson 95 %)", figs.figures_drawn);

}

void WriteCombinationSection(std::ostream& h, const AnalysisResult& r, const ReportOutcome& figs) {
  const CombinationCheck& c = r.combination;
  h << "<h2>Combination rule</h2><p>Pairs with several perturbed parameters: observed share choosing the ground truth "
       "against this study's measure combined per rule (measure/combination.h), with the fitted lapse rate "
    << Fixed(100 * c.lapse, 1) << " %. " << c.stimuli << " stimuli, " << c.answers << " answers; " << c.left_out
    << " left out (outside the measure's range).</p><table><tr><th>rule</th><th>log-likelihood</th>"
       "<th>mean |obs &minus; pred| (pp)</th><th>pooled bias (pp)</th></tr>";
  for (const auto& rule : c.rules) {
    std::string name = measure::CombinationRuleName(rule.fit.rule);
    if (rule.fit.rule == measure::CombinationRule::kMinkowski) name += " (beta " + Fixed(rule.fit.beta, 2) + ")";
    h << "<tr><td class=l>" << name << "</td><td>" << Fixed(rule.fit.log_likelihood, 1) << "</td><td>"
      << Fixed(rule.fit.weighted_mae_pp, 2) << "</td><td>" << Fixed(rule.fit.weighted_bias_pp, 2) << "</td></tr>";
  }
  h << "</table>\n" << Figure("combination", "Observed against predicted share, multi-parameter pairs", figs.figures_drawn);
}

std::string ReportHtml(const AnalysisResult& r, const ResponseTable& t, bool simulated, const ReportOutcome& figs) {
  std::ostringstream h;
  WriteReportHead(h, r.summary, t, simulated, figs);
  WriteStudySection(h, r.summary);
  WriteCurvesSection(h, r, figs);
  WriteFitSection(h, r, figs);
  WriteGroupsSection(h, r, figs);
  WriteCombinationSection(h, r, figs);
  h << "</body></html>\n";
  return h.str();
}

}  // namespace

ReportOutcome WriteAnalysisReport(const AnalysisResult& r, const ResponseTable& t, const std::string& out_dir,
                                  const ReportOptions& options) {
  fs::create_directories(fs::path(out_dir) / "figures");
  const bool simulated = options.simulated_note || t.simulated;
  measure::SaveMeasure(r.measure, (fs::path(out_dir) / "measure.json").string());

  nlohmann::json curves = nlohmann::json::array(), maps = nlohmann::json::array(), groups = nlohmann::json::array();
  for (const auto& c : r.curves) curves.push_back(ToJson(c));
  for (const auto& m : r.maps) maps.push_back(ToJson(m));
  for (const auto& g : r.groups) groups.push_back(ToJson(g));
  const nlohmann::json analysis = {{"simulated", simulated}, {"source", t.source},       {"summary", r.summary.ToJson()},
                                   {"curves", curves},       {"joint_maps", maps},        {"fit", FitJson(r, t)},
                                   {"groups", groups},       {"combination", ToJson(r.combination)}};
  WriteFileAtomically((fs::path(out_dir) / "analysis.json").string(), analysis.dump(1));
  WriteFileAtomically((fs::path(out_dir) / "stimulus_shares.csv").string(), StimulusSharesCsv(r, t));
  WriteFileAtomically((fs::path(out_dir) / "group_tests.csv").string(), GroupTestsCsv(r));

  ReportOutcome outcome;
  if (options.figures) {
    const std::string script = options.plots_script.empty() ? common::ResourcePath("analysis/plots.py").string() : options.plots_script;
    if (!fs::exists(script)) {
      outcome.figures_message = "plotting script " + script + " not found";
    } else {
      common::ChildOptions to_log;
      to_log.output_file = (fs::path(out_dir) / "figures" / "plots.log").string();
      to_log.stderr_to_output = true;
      const int rc = common::RunToEnd({options.python, script, out_dir}, to_log);
      outcome.figures_drawn = rc == 0;
      if (rc != 0) outcome.figures_message = "plots.py failed (see figures/plots.log); needs python3-matplotlib";
    }
  } else {
    outcome.figures_message = "figures disabled (--no-figures)";
  }
  WriteFileAtomically((fs::path(out_dir) / "report.html").string(), ReportHtml(r, t, simulated, outcome));
  return outcome;
}

}  // namespace percal::analysis
