// The study tool's files: the JSON of a run (or of one shard, with every
// trial's numbers so that shards can be merged), the CSV of the summaries and
// Figure 7's five panels drawn by gnuplot.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rwhe/study.h"

namespace rwhe_study {

using nlohmann::json;

// The run's description: everything that must agree between shards.
struct Header {
  std::string dataset;
  std::vector<std::string> methods;
  int trials = 0;
  uint64_t seed = 0;
  std::vector<double> pixel_sigmas;
  std::string robot_noise_model;  // study | derived | none | custom
  rwhe::RobotPoseNoise robot_noise;
  rwhe::NoiseSide noise_side = rwhe::NoiseSide::kBase;
  bool told = true;
  std::string init;
  // The uncertainty check (rwhe::StudyOptions::uncertainty) and the
  // jackknife's folds (0: one per view); absent from the JSON when off.
  bool uncertainty = false;
  bool jackknife_all = false;
  int folds = 0;
};

json HeaderJson(const Header& h);
// Header, levels with the summaries (and each method's "uncertainty_check"
// when the header has "uncertainty") and, for a shard, "shard" and
// "samples": one row per trial, [trial, e_rR, e_rt, rrmse, e_aR, e_at] or
// [trial, failure], an ok row followed by {"source", "tool_from_cam":
// {"error": [6], "sigma": [6]}, "base_from_target": ...} when the trial has
// error bars (readers of the first six elements are not affected).
json RunJson(const json& header, const rwhe::StudyRun& run, const std::vector<double>& sigmas,
             int shard_index, int shard_count);
// Shards (parsed JSON) -> the one run they make up, in the form of RunJson
// without a shard. Throws rwhe::InputError naming the file that does not fit.
json MergeShards(const std::vector<json>& shards, const std::vector<std::string>& paths);

std::string SummaryCsv(const json& run);
// A fixed-width table of the means, one block per level, for the terminal.
std::string SummaryTable(const json& run);
// Figure 7: e_rR, e_rt, rrmse, e_aR and e_at against the pixel sigma, one
// line per method (the mean), log scale where the means spread over more
// than a decade. SVG or PNG by the extension. Throws rwhe::InputError when
// gnuplot is missing or fails.
void PlotFigure7(const json& run, const std::string& path);
// The run as one self-contained HTML page (study --report DIR): sections
// "summary" (dataset, trials, noise, methods), "panels" (Figure 7's five
// panels, inline) and "table" (each level's mean and median per method).
// The ids of its sections, in order.
const std::vector<std::string>& StudyReportSections();
std::string StudyReportHtml(const json& run);

}  // namespace rwhe_study
