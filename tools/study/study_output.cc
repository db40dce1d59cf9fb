#include "study_output.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include "rwhe/report/gnuplot.h"
#include "rwhe/report/html.h"
#include "rwhe/version.h"
#include "tool_util.h"

namespace rwhe_study {
namespace {

// The metrics' names and titles: rwhe::MetricFields(), in its order.
const std::vector<rwhe::MetricField>& Fields() { return rwhe::MetricFields(); }

json Num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
double FromNum(const json& j) { return j.is_number() ? j.get<double>() : rwhe::kNaN; }

// A summary cell of a method's metric: "mean (median)", 4 decimals below 1.
std::string MeanMedian(const json& method, const rwhe::MetricField& f) {
  const double mean = FromNum(method.at(f.key).at("mean"));
  const double median = FromNum(method.at(f.key).at("median"));
  const int digits = std::isfinite(mean) && std::abs(mean) < 1.0 ? 4 : 3;
  return rwhe_tools::Fixed(mean, digits) + " (" + rwhe_tools::Fixed(median, digits) + ")";
}

json Vec3Json(const rwhe::Vec3& v) { return json::array({v[0], v[1], v[2]}); }

json StatJson(const rwhe::Stat& s) {
  return {{"mean", Num(s.mean)},
          {"median", Num(s.median)},
          {"std", Num(s.std)},
          {"p5", Num(s.p5)},
          {"p95", Num(s.p95)}};
}

double MetricOf(const rwhe::Metrics& m, int k) { return m.*Fields()[k].value; }

json Vec6Json(const rwhe::Vec6& v) {
  json a = json::array();
  for (int k = 0; k < 6; ++k) a.push_back(Num(v[k]));
  return a;
}

rwhe::Vec6 Vec6From(const json& a) {
  if (!a.is_array() || a.size() != 6) throw rwhe::InputError("merge: a shard row is malformed");
  rwhe::Vec6 v;
  for (int k = 0; k < 6; ++k) v[k] = FromNum(a[k]);
  return v;
}

const char* const kUnknowns[] = {"tool_from_cam", "base_from_target"};
const rwhe::Unknown kUnknownEnums[] = {rwhe::Unknown::kToolFromCam, rwhe::Unknown::kBaseFromTarget};

std::optional<rwhe::ErrorAndSigma>& CheckOf(rwhe::TrialOutcome& o, int unknown) {
  return unknown == 0 ? o.tool_from_cam : o.base_from_target;
}
const std::optional<rwhe::ErrorAndSigma>& CheckOf(const rwhe::TrialOutcome& o, int unknown) {
  return unknown == 0 ? o.tool_from_cam : o.base_from_target;
}

json UncertaintyCheckJson(const std::vector<rwhe::TrialOutcome>& outcomes) {
  json j = json::object();
  for (int u = 0; u < 2; ++u) {
    const rwhe::UncertaintyCheck c = rwhe::CheckUncertainty(outcomes, kUnknownEnums[u]);
    j[kUnknowns[u]] = {{"predicted_sigma", Vec6Json(c.predicted_sigma)},
                       {"empirical_sigma", Vec6Json(c.empirical_sigma)},
                       {"empirical_rms", Vec6Json(c.empirical_rms)},
                       {"coverage95", Num(c.coverage95)},
                       {"n", c.n}};
    // Where the error bars came from, trials per source.
    json sources = json::object();
    for (const auto& [source, count] : c.sources) {
      sources[rwhe::UncertaintySourceName(source)] = count;
    }
    j[kUnknowns[u]]["sources"] = sources;
  }
  return j;
}

bool HasChecks(const rwhe::TrialOutcome& o) { return o.tool_from_cam || o.base_from_target; }

json TrialChecksJson(const rwhe::TrialOutcome& o) {
  json j = json::object();
  for (int u = 0; u < 2; ++u) {
    if (const std::optional<rwhe::ErrorAndSigma>& c = CheckOf(o, u)) {
      j[kUnknowns[u]] = {{"error", Vec6Json(c->error)},
                         {"sigma", Vec6Json(c->sigma)},
                         {"source", rwhe::UncertaintySourceName(c->source)}};
    }
  }
  return j;
}

void ReadTrialChecks(const json& j, rwhe::TrialOutcome* o) {
  for (int u = 0; u < 2; ++u) {
    if (!j.contains(kUnknowns[u])) continue;
    const json& row = j[kUnknowns[u]];
    rwhe::ErrorAndSigma c;
    c.error = Vec6From(row.at("error"));
    c.sigma = Vec6From(row.at("sigma"));
    c.source = row.at("source").get<std::string>() ==
                       rwhe::UncertaintySourceName(rwhe::UncertaintySource::kJackknife)
                   ? rwhe::UncertaintySource::kJackknife
                   : rwhe::UncertaintySource::kJacobian;
    CheckOf(*o, u) = c;
  }
}

json SummaryJson(const rwhe::StudySummary& s, rwhe::Formulation form) {
  json j = {{"form", rwhe::FormulationName(form)}, {"ok", s.ok}, {"failed", s.failed}};
  if (!s.failures.empty()) j["failures"] = s.failures;
  const rwhe::Stat* stats[] = {&s.e_rR_deg, &s.e_rt_mm, &s.rrmse_px, &s.e_aR_deg, &s.e_at_mm};
  for (int k = 0; k < 5; ++k) j[Fields()[k].key] = StatJson(*stats[k]);
  return j;
}

[[noreturn]] void Fail(const std::string& what) { throw rwhe::InputError(what); }

}  // namespace

json HeaderJson(const Header& h) {
  json noise = {{"model", h.robot_noise_model},
                {"applied", h.noise_side == rwhe::NoiseSide::kBase
                                ? "N * base_from_tool_i (about the base origin), one draw per view"
                                : "base_from_tool_i * N (about the TCP), one draw per view"},
                {"rot_mean_deg", Vec3Json(h.robot_noise.rot_mean_deg)},
                {"rot_sigma_deg", Vec3Json(h.robot_noise.rot_sigma_deg)},
                {"trans_mean_m", Vec3Json(h.robot_noise.trans_mean_m)},
                {"trans_sigma_m", Vec3Json(h.robot_noise.trans_sigma_m)},
                {"side", rwhe::NoiseSideName(h.noise_side)},
                {"given_to_methods", h.told}};
  json out = {{"dataset", h.dataset},
              {"methods", h.methods},
              {"trials", h.trials},
              {"seed", h.seed},
              {"pixel_sigmas", h.pixel_sigmas},
              {"pixel_noise",
               "zero-mean Gaussian per coordinate on the undistorted corner pixels; PnP per view "
               "redone with the fixed camera"},
              {"robot_noise", noise},
              {"init", h.init},
              {"scoring",
               "e_rR, e_rt and rrmse on each trial's noisy inputs in the method's own form; e_aR "
               "and e_at of X against the ground truth; means over the ok trials"}};
  if (h.uncertainty) {
    out["uncertainty"] = {
        {"error_bars", h.jackknife_all
                           ? "the jackknife of held-out folds for every method (what calibrate "
                             "prints)"
                           : "each method's own (Jacobian) when it gives them, else the jackknife "
                             "of held-out folds"},
        {"folds", h.folds},
        {"folds_note", "0: one view left out per fold"},
        {"error",
         "d = the truth as a perturbation of the estimate: Log(R_est^T R_true) in deg "
         "about the estimate's own axes x y z, t_true - t_est in mm x y z"},
        {"predicted_sigma", "RMS over the trials of the method's 1-sigma"},
        {"empirical_sigma", "standard deviation of d over the trials"},
        {"empirical_rms", "RMS of d over the trials (spread and bias)"},
        {"coverage95", "fraction of trials and components with |d| < 1.96 sigma"},
        {"n", "trials in which the method succeeded and gave error bars for the unknown"}};
  }
  return out;
}

json RunJson(const json& header, const rwhe::StudyRun& run, const std::vector<double>& sigmas,
             int shard_index, int shard_count) {
  json out = header;
  const bool uncertainty = header.contains("uncertainty");
  json levels = json::array();
  for (size_t l = 0; l < run.samples.size(); ++l) {
    json methods = json::object();
    for (const auto& [method, outcomes] : run.samples[l]) {
      methods[method] = SummaryJson(rwhe::Summarize(outcomes), run.forms.at(method));
      if (uncertainty) methods[method]["uncertainty_check"] = UncertaintyCheckJson(outcomes);
    }
    levels.push_back({{"pixel_sigma", sigmas[l]}, {"methods", methods}});
  }
  out["levels"] = levels;
  if (shard_count > 1 || shard_index > 0) {
    out["shard"] = {{"index", shard_index + 1}, {"count", shard_count}};
    json forms = json::object();
    for (const auto& [m, f] : run.forms) forms[m] = rwhe::FormulationName(f);
    out["forms"] = forms;
    json samples = json::array();
    for (const rwhe::LevelSamples& level : run.samples) {
      json per_method = json::object();
      for (const auto& [method, outcomes] : level) {
        json rows = json::array();
        for (const rwhe::TrialOutcome& o : outcomes) {
          json row = json::array({o.trial});
          if (o.ok) {
            for (int k = 0; k < 5; ++k) row.push_back(Num(MetricOf(o.metrics, k)));
            if (HasChecks(o)) row.push_back(TrialChecksJson(o));
          } else {
            row.push_back(o.failure);
          }
          rows.push_back(row);
        }
        per_method[method] = rows;
      }
      samples.push_back(per_method);
    }
    out["samples"] = samples;
  }
  return out;
}

json MergeShards(const std::vector<json>& shards, const std::vector<std::string>& paths) {
  if (shards.empty()) Fail("merge: no shard files given");
  auto header_of = [](json j) {
    for (const char* key : {"levels", "samples", "shard", "forms"}) j.erase(key);
    return j;
  };
  const json header = header_of(shards[0]);
  const int count = static_cast<int>(shards.size());
  std::set<int> seen;
  for (size_t s = 0; s < shards.size(); ++s) {
    const json& j = shards[s];
    if (!j.contains("shard") || !j.contains("samples")) {
      Fail("merge: " + paths[s] + " is not a shard (written without --shard K/N)");
    }
    const int index = j["shard"].value("index", 0), n = j["shard"].value("count", 0);
    if (n != count) {
      Fail("merge: " + paths[s] + " is shard " + std::to_string(index) + " of " +
           std::to_string(n) + ", but " + std::to_string(count) +
           " files were given; pass every shard of one run once");
    }
    if (!seen.insert(index).second) {
      Fail("merge: " + paths[s] + " repeats shard " + std::to_string(index));
    }
    if (header_of(j) != header) {
      Fail("merge: " + paths[s] + " comes from another run than " + paths[0] +
           " (dataset, methods, trials, seed, sigmas or noise differ)");
    }
  }
  const std::vector<double> sigmas = header.at("pixel_sigmas").get<std::vector<double>>();
  const int trials = header.at("trials").get<int>();
  rwhe::StudyRun run;
  run.samples.resize(sigmas.size());
  for (const auto& [m, f] : shards[0].at("forms").items()) {
    run.forms[m] =
        f.get<std::string>() == "AXZB" ? rwhe::Formulation::kAXZB : rwhe::Formulation::kAXXB;
  }
  for (const json& j : shards) {
    const json& samples = j.at("samples");
    if (samples.size() != sigmas.size()) Fail("merge: a shard has the wrong number of levels");
    for (size_t l = 0; l < sigmas.size(); ++l) {
      for (const auto& [method, rows] : samples[l].items()) {
        for (const json& row : rows) {
          rwhe::TrialOutcome o;
          o.trial = row.at(0).get<int>();
          if (row.size() == 2 && row[1].is_string()) {
            o.failure = row[1].get<std::string>();
          } else {
            o.ok = true;
            o.metrics = {FromNum(row.at(1)), FromNum(row.at(2)), FromNum(row.at(3)),
                         FromNum(row.at(4)), FromNum(row.at(5))};
            if (row.size() > 6 && row[6].is_object()) ReadTrialChecks(row[6], &o);
          }
          run.samples[l][method].push_back(o);
        }
      }
    }
  }
  for (rwhe::LevelSamples& level : run.samples) {
    for (auto& [method, outcomes] : level) {
      std::sort(outcomes.begin(), outcomes.end(),
                [](const rwhe::TrialOutcome& a, const rwhe::TrialOutcome& b) {
                  return a.trial < b.trial;
                });
      if (static_cast<int>(outcomes.size()) != trials) {
        Fail("merge: the shards hold " + std::to_string(outcomes.size()) + " trials of " + method +
             " where the run has " + std::to_string(trials) + "; pass every shard of one run once");
      }
    }
  }
  return RunJson(header, run, sigmas, 0, 1);
}

std::string SummaryCsv(const json& run) {
  std::ostringstream s;
  s << "pixel_sigma,method,form,ok,failed";
  for (const rwhe::MetricField& f : Fields()) {
    for (const char* stat : {"mean", "median", "std", "p5", "p95"})
      s << ',' << f.key << '_' << stat;
  }
  s << '\n';
  auto cell = [](const json& v) {
    if (!v.is_number()) return std::string();
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", v.get<double>());
    return std::string(buf);
  };
  for (const json& level : run.at("levels")) {
    for (const auto& [method, m] : level.at("methods").items()) {
      s << cell(level.at("pixel_sigma")) << ',' << method << ',' << m.at("form").get<std::string>()
        << ',' << m.at("ok").get<int>() << ',' << m.at("failed").get<int>();
      for (const rwhe::MetricField& f : Fields()) {
        const char* metric = f.key;
        for (const char* stat : {"mean", "median", "std", "p5", "p95"}) {
          s << ',' << cell(m.at(metric).at(stat));
        }
      }
      s << '\n';
    }
  }
  return s.str();
}

namespace {

// The uncertainty check of one level: per method and unknown, predicted /
// empirical rms 1-sigma per component and the 95% coverage.
std::string UncertaintyTable(const json& level) {
  std::ostringstream s;
  s << "uncertainty check: 1-sigma predicted / empirical rms; rotation deg about x y z, "
       "translation mm x y z\n";
  char line[320];
  std::snprintf(line, sizeof line, "%-16s %-2s %4s %6s", "method", "", "n", "cov95");
  s << line;
  for (const char* c : {"rx", "ry", "rz", "tx", "ty", "tz"}) {
    std::snprintf(line, sizeof line, " %15s", c);
    s << line;
  }
  s << '\n';
  for (const auto& [method, m] : level.at("methods").items()) {
    if (!m.contains("uncertainty_check")) continue;
    for (int u = 0; u < 2; ++u) {
      const json& c = m.at("uncertainty_check").at(kUnknowns[u]);
      if (c.at("n").get<int>() == 0) continue;
      std::snprintf(line, sizeof line, "%-16s %-2s %4d %6s", method.c_str(), u == 0 ? "X" : "Z",
                    c.at("n").get<int>(),
                    rwhe_tools::Fixed(FromNum(c.at("coverage95")), 3).c_str());
      s << line;
      for (int k = 0; k < 6; ++k) {
        const double p = FromNum(c.at("predicted_sigma").at(k));
        const double e = FromNum(c.at("empirical_rms").at(k));
        const int digits = std::isfinite(p) && std::abs(p) < 0.1 ? 4 : 3;
        std::snprintf(line, sizeof line, " %15s",
                      (rwhe_tools::Fixed(p, digits) + "/" + rwhe_tools::Fixed(e, digits)).c_str());
        s << line;
      }
      s << '\n';
    }
  }
  return s.str();
}

}  // namespace

std::string SummaryTable(const json& run) {
  std::ostringstream s;
  for (const json& level : run.at("levels")) {
    char head[160];
    std::snprintf(head, sizeof head, "pixel sigma %g px, %d trials: mean (median) per method\n",
                  level.at("pixel_sigma").get<double>(), run.at("trials").get<int>());
    s << head;
    char line[256];
    std::snprintf(line, sizeof line, "%-16s %-5s %6s  %18s %18s %18s %18s %18s\n", "method", "form",
                  "failed", "e_rR deg", "e_rt mm", "rrmse px", "e_aR deg", "e_at mm");
    s << line;
    for (const auto& [method, m] : level.at("methods").items()) {
      std::snprintf(line, sizeof line, "%-16s %-5s %6d ", method.c_str(),
                    m.at("form").get<std::string>().c_str(), m.at("failed").get<int>());
      s << line;
      for (const rwhe::MetricField& f : Fields()) {
        std::snprintf(line, sizeof line, " %18s", MeanMedian(m, f).c_str());
        s << line;
      }
      s << '\n';
    }
    if (run.contains("uncertainty")) s << UncertaintyTable(level);
  }
  return s.str();
}

void PlotFigure7(const json& run, const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext != ".svg" && ext != ".png") Fail("--plot " + path + ": name a .svg or a .png file");
  std::vector<std::string> methods;
  for (const auto& [method, m] : run.at("levels").at(0).at("methods").items()) {
    methods.push_back(method);
  }
  // One colour and point type per method (14 distinct, then dashed).
  static const char* const kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                                         "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf",
                                         "#000000", "#aec7e8", "#98df8a", "#ffbb78"};
  auto style = [](size_t i) {
    std::ostringstream s;
    s << "with linespoints lw 1.5 lc rgb '" << kColours[i % 14] << "' pt " << i % 13 + 1 << " dt "
      << i / 14 + 1;
    return s.str();
  };
  std::ostringstream g;
  g << (ext == ".svg" ? "set terminal svg size 1500,900 dynamic noenhanced font 'sans,11'\n"
                      : "set terminal pngcairo size 1500,900 noenhanced font 'sans,10'\n");
  g << "set output " << rwhe::GnuplotQuote(path) << "\n";
  g << "set datafile missing 'NaN'\n";
  // One data block per method: pixel sigma and the five means.
  for (size_t i = 0; i < methods.size(); ++i) {
    g << "$m" << i << " << EOD\n";
    for (const json& level : run.at("levels")) {
      g << level.at("pixel_sigma").get<double>();
      const json& m = level.at("methods").at(methods[i]);
      for (const rwhe::MetricField& f : Fields()) {
        const char* metric = f.key;
        const double v = FromNum(m.at(metric).at("mean"));
        char buf[32];
        std::snprintf(buf, sizeof buf, " %.9g", v);
        g << (std::isfinite(v) ? buf : " NaN");
      }
      g << "\n";
    }
    g << "EOD\n";
  }
  g << "set multiplot layout 2,3 title '" << run.at("dataset").get<std::string>() << ": "
    << run.at("trials").get<int>() << " trials per point, robot noise "
    << run.at("robot_noise").at("model").get<std::string>() << "; means'\n";
  g << "set grid\nset key off\nset xlabel 'pixel noise sigma (px)'\n";
  for (int k = 0; k < 5; ++k) {
    double lo = HUGE_VAL, hi = 0.0;
    for (const json& level : run.at("levels")) {
      for (const std::string& method : methods) {
        const double v = FromNum(level.at("methods").at(method).at(Fields()[k].key).at("mean"));
        if (std::isfinite(v) && v > 0) lo = std::min(lo, v), hi = std::max(hi, v);
      }
    }
    g << (hi > 10 * lo ? "set logscale y\n" : "unset logscale y\n");
    g << "set title '" << Fields()[k].markdown << "'\nset ylabel '" << Fields()[k].markdown
      << "'\n";
    g << "plot ";
    for (size_t i = 0; i < methods.size(); ++i) {
      g << (i ? ", " : "") << "$m" << i << " using 1:" << k + 2 << " " << style(i) << " title '"
        << methods[i] << "'";
    }
    g << "\n";
  }
  // The sixth panel: the legend alone.
  g << "unset logscale y\nunset title\nunset xlabel\nunset ylabel\nunset grid\nunset border\n"
       "unset tics\nset key center center vertical\nset yrange [0:1]\nset xrange [0:1]\nplot ";
  for (size_t i = 0; i < methods.size(); ++i) {
    g << (i ? ", " : "") << "NaN " << style(i) << " title '" << methods[i] << "'";
  }
  g << "\nunset multiplot\n";
  rwhe::RunGnuplot(g.str(), "--plot " + path);
}

const std::vector<std::string>& StudyReportSections() {
  static const std::vector<std::string> ids = {"summary", "panels", "table"};
  return ids;
}

std::string StudyReportHtml(const json& run) {
  const std::string png = rwhe::PlotBytes(
      "figure7.png", [&](const std::string& path) { PlotFigure7(run, path); }, "--report");

  const std::string dataset = run.at("dataset").get<std::string>();
  rwhe::HtmlPage page(dataset + ": noise study");
  page.SetSubtitle("rwhe " + std::string(rwhe::Version()) + "; study tool");
  std::vector<std::string> methods;
  for (const auto& [method, m] : run.at("levels").at(0).at("methods").items()) {
    methods.push_back(method);
  }
  std::string sigmas;
  for (const json& level : run.at("levels")) {
    sigmas +=
        (sigmas.empty() ? "" : ", ") + rwhe_tools::Fixed(level.at("pixel_sigma").get<double>(), 3);
  }
  std::string method_list;
  for (const std::string& m : methods) method_list += (method_list.empty() ? "" : ", ") + m;
  const json& noise = run.at("robot_noise");
  std::vector<std::vector<std::string>> rows = {
      {"dataset", rwhe::HtmlEscape(dataset)},
      {"trials per level", std::to_string(run.at("trials").get<int>())},
      {"seed", rwhe::HtmlEscape(run.at("seed").dump())},
      {"pixel noise sigma (px)", sigmas},
      {"robot noise",
       rwhe::HtmlEscape(noise.at("model").get<std::string>()) +
           (noise.contains("applied") ? " (" + rwhe::HtmlEscape(noise.at("applied").dump()) + ")"
                                      : std::string())},
      {"methods", rwhe::HtmlEscape(method_list)},
  };
  if (run.contains("shard")) rows.push_back({"shard", rwhe::HtmlEscape(run.at("shard").dump())});
  page.AddSection("summary", "Summary", rwhe::KeyValueTable(rows));
  page.AddSection("panels", "Figure 7: the metrics against the pixel noise",
                  rwhe::InlineImage(png, "Figure 7 panels") +
                      "<p>The mean of each metric over the trials at each pixel noise sigma, "
                      "one line per method; a log scale where the means spread over more than "
                      "a decade.</p>");
  std::string tables;
  for (const json& level : run.at("levels")) {
    tables += "<h3>pixel sigma " + rwhe_tools::Fixed(level.at("pixel_sigma").get<double>(), 3) +
              " px: mean (median)</h3>\n";
    std::vector<std::string> header = {"method", "form", "failed"};
    for (const rwhe::MetricField& f : Fields()) header.push_back(rwhe::HtmlEscape(f.header));
    std::vector<std::vector<std::string>> body;
    for (const auto& [method, m] : level.at("methods").items()) {
      std::vector<std::string> row = {rwhe::HtmlEscape(method),
                                      rwhe::HtmlEscape(m.at("form").get<std::string>()),
                                      std::to_string(m.at("failed").get<int>())};
      for (const rwhe::MetricField& f : Fields()) row.push_back(MeanMedian(m, f));
      body.push_back(row);
    }
    tables += "<div class=\"scroll\">" + rwhe::HtmlTable(header, body) + "</div>\n";
  }
  page.AddSection("table", "Summary per level", tables);
  return page.Render();
}

}  // namespace rwhe_study
