// reproduce: runs every method on a dataset and prints our table beside the
// one published by Ali et al., "Methods for Simultaneous Robot-World Hand-Eye
// Calibration: A Comparative Study", Sensors 19(12):2837, 2019 (Table 2 for
// kuka_1, Table 4 for CS_synthetic_3), marking each cell better or worse.
//
//   reproduce --dataset ../shared/datasets/kuka_1/dataset.yaml --markdown kuka_1.md
//
// Exit 0 on success, 2 on bad input with one line on stderr.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "rwhe/dataset.h"
#include "rwhe/output_file.h"
#include "rwhe/pipeline.h"
#include "rwhe/solver.h"
#include "tool_main.h"

namespace {

using rwhe_tools::Fixed;

// One published row: the paper's method name, our registry name (the
// study's method, rwhe::StudyMethods(); the opencv.* baselines follow as
// methods the paper did not have), and its
// metrics in the order of rwhe::MetricFields() (NaN where the paper failed or
// gives none).
struct PaperRow {
  const char* paper_name;
  const char* method;
  const char* form;
  double metric[5];
};

constexpr double kNaN = rwhe::kNaN;

// The row of a method the paper did not have.
const PaperRow kNoPaperRow{"", "", "", {kNaN, kNaN, kNaN, kNaN, kNaN}};

// Table 2: kuka_1 (real; no ground truth).
const std::vector<PaperRow> kTable2 = {
    {"Tsai", "rwhe.tsai", "AXXB", 0.051508, 1.1855, 2.5386, kNaN, kNaN},
    {"Horaud-Dornaika", "rwhe.horaud", "AXXB", 0.051082, 1.0673, 2.5102, kNaN, kNaN},
    {"Park-Martin", "rwhe.park", "AXXB", 0.051046, 1.0669, 2.5091, kNaN, kNaN},
    {"Li", "rwhe.li", "AXZB", 0.043268, 1.6106, 2.5135, kNaN, kNaN},
    {"Shah", "rwhe.shah", "AXZB", 0.042594, 1.5907, 2.4828, kNaN, kNaN},
    {"Xc1", "ceres.xc1", "AXXB", 0.11619, 7.0582, 17.806, kNaN, kNaN},
    {"Xc2", "ceres.xc2", "AXXB", 0.075211, 0.71369, 3.3834, kNaN, kNaN},
    {"Tabb Zc1", "ceres.zc1", "AXXB", 0.051092, 1.1315, 2.5796, kNaN, kNaN},
    {"Tabb Zc2", "ceres.zc2", "AXZB", 0.10205, 3.6313, 5.2324, kNaN, kNaN},
    {"RX", "ceres.rx", "AXXB", 0.076491, 1.7654, 2.3673, kNaN, kNaN},
    {"Tabb rp1", "ceres.rp1", "AXZB", 0.066738, 1.9455, 2.4004, kNaN, kNaN},
    {"RZ", "ceres.rz", "AXZB", 0.079488, 2.0806, 2.4114, kNaN, kNaN},
};

// Table 4: CS_synthetic_3 (synthetic, no added noise; ground truth).
const std::vector<PaperRow> kTable4 = {
    {"Tsai", "rwhe.tsai", "AXXB", 0.65051, 50.062, 20.423, 1.1567, 8.2512},
    {"Horaud-Dornaika", "rwhe.horaud", "AXXB", 0.049173, 6.2428, 0.60685, 0.028066, 2.0674},
    {"Park-Martin", "rwhe.park", "AXXB", kNaN, kNaN, kNaN, kNaN, kNaN},  // failed in the paper
    {"Li", "rwhe.li", "AXZB", 0.031909, 3.6514, 0.44024, 0.012108, 1.0889},
    {"Shah", "rwhe.shah", "AXZB", 0.032997, 1.5195, 0.18418, 0.021235, 1.0213},
    {"Xc1", "ceres.xc1", "AXXB", 0.051304, 5.7074, 0.50083, 0.0079584, 0.73682},
    {"Xc2", "ceres.xc2", "AXXB", 0.051239, 5.7076, 0.493, 0.0075352, 0.75278},
    {"Tabb Zc1", "ceres.zc1", "AXXB", 0.049653, 5.8363, 0.45621, 0.01299, 0.97462},
    {"Tabb Zc2", "ceres.zc2", "AXZB", 0.033778, 1.9665, 0.31189, 0.011335, 0.69158},
    {"RX", "ceres.rx", "AXXB", 0.049583, 5.8213, 0.34127, 0.01078, 0.25753},
    {"Tabb rp1", "ceres.rp1", "AXZB", 0.031857, 1.0829, 0.057526, 0.0085848, 0.19154},
    {"RZ", "ceres.rz", "AXZB", 0.032432, 1.1072, 0.05826, 0.0084204, 0.21121},
};

// Table 5: CS_synthetic_3 with robot pose noise and visual noise.
const std::vector<PaperRow> kTable5 = {
    {"Tsai", "rwhe.tsai", "AXXB", 34.925, 2476.4, 99190, 28.04, 747.48},
    {"Horaud-Dornaika", "rwhe.horaud", "AXXB", 1.723, 199.92, 18.764, 0.43124, 47.913},
    {"Park-Martin", "rwhe.park", "AXXB", 1.7208, 199.98, 18.916, 0.43819, 47.733},
    {"Li", "rwhe.li", "AXZB", 1.177, 80.061, 7.8757, 0.0029485, 23.272},
    {"Shah", "rwhe.shah", "AXZB", 1.1767, 58.552, 8.5123, 0.51765, 8.3389},
    {"Xc1", "ceres.xc1", "AXXB", 1.7752, 192.86, 17.442, 0.12827, 37.068},
    {"Xc2", "ceres.xc2", "AXXB", 1.8026, 193.22, 19.031, 0.20831, 40.4},
    {"Tabb Zc1", "ceres.zc1", "AXXB", 1.7989, 206.01, 13.445, 0.0042828, 11.368},
    {"Tabb Zc2", "ceres.zc2", "AXZB", 1.2571, 86.844, 13.891, 0.050182, 27.247},
    {"RX", "ceres.rx", "AXXB", 1.8087, 204.06, 12.534, 0.027714, 7.0139},
    {"Tabb rp1", "ceres.rp1", "AXZB", 1.2093, 44.982, 1.5463, 0.0075401, 0.95904},
    {"RZ", "ceres.rz", "AXZB", 1.2079, 44.932, 1.546, 0.0069577, 0.95845},
};

// "ours / paper mark": lower is better for every metric of the study.
std::string Cell(double ours, double paper, int digits, int* better, int* worse) {
  if (!std::isfinite(ours)) return std::isfinite(paper) ? "- / " + Fixed(paper, digits) : "-";
  if (!std::isfinite(paper)) return Fixed(ours, digits);
  const bool is_better = ours <= paper;
  ++*(is_better ? better : worse);
  return Fixed(ours, digits) + " / " + Fixed(paper, digits) + (is_better ? " ✓" : " ✗");
}

double Mean(const nlohmann::json& m, const char* metric) {
  const nlohmann::json& v = m.at(metric).at("mean");
  return v.is_number() ? v.get<double>() : kNaN;
}

// Table 5 from a `study` run's JSON: for each of its pixel sigmas, the means
// of our trials beside the paper's row, and e_at's spread.
std::string StudyTable(const nlohmann::json& run, const std::string& source) {
  std::ostringstream md;
  const nlohmann::json& noise = run.at("robot_noise");
  md << "# " << run.at("dataset").get<std::string>()
     << " under noise: rwhe beside Ali et al. 2019, Table 5\n\n"
     << "Generated by `tools/reproduce --study " << source
     << "` from a `tools/study` run: " << run.at("trials").get<int>()
     << " trials per pixel sigma, seed " << run.at("seed").get<uint64_t>() << ", robot pose noise '"
     << noise.at("model").get<std::string>() << "' applied as "
     << noise.at("applied").get<std::string>() << " (rotation sigma "
     << noise.at("rot_sigma_deg").dump() << " deg, translation sigma "
     << noise.at("trans_sigma_m").dump() << " m), " << run.at("pixel_noise").get<std::string>()
     << ". Each cell is `our mean / paper`; ✓ where "
     << "ours is lower or equal, ✗ where higher. Metrics in each method's own form; e_aR and "
     << "e_at of X against the ground truth. The paper reports one configuration of both "
     << "noises; its trial count is not stated.\n";
  for (const nlohmann::json& level : run.at("levels")) {
    const nlohmann::json& methods = level.at("methods");
    md << "\n## Pixel sigma " << level.at("pixel_sigma").get<double>() << " px\n\n"
       << "| method | paper name | form |";
    for (const rwhe::MetricField& f : rwhe::MetricFields()) md << " " << f.markdown << " |";
    md << " e_at p5 / median / p95 | failed |\n|---|---|---|";
    for (size_t k = 0; k < rwhe::MetricFields().size(); ++k) md << "---|";
    md << "---|---|\n";
    int better = 0, worse = 0;
    std::vector<std::string> done;
    auto row = [&](const PaperRow* p, const std::string& name) {
      const PaperRow& paper = p ? *p : kNoPaperRow;
      if (!methods.contains(name)) {
        md << "| " << name << " | " << paper.paper_name << " | " << paper.form
           << " | not run | | | | | | |\n";
        return;
      }
      const nlohmann::json& m = methods.at(name);
      const nlohmann::json& at = m.at("e_at_mm");
      auto num = [](const nlohmann::json& v) { return v.is_number() ? v.get<double>() : kNaN; };
      md << "| " << name << " | " << (p ? paper.paper_name : "-") << " | "
         << m.at("form").get<std::string>() << " | ";
      for (size_t k = 0; k < rwhe::MetricFields().size(); ++k) {
        const rwhe::MetricField& f = rwhe::MetricFields()[k];
        md << Cell(Mean(m, f.key), paper.metric[k], f.digits, &better, &worse) << " | ";
      }
      md << Fixed(num(at.at("p5")), 3) << " / " << Fixed(num(at.at("median")), 3) << " / "
         << Fixed(num(at.at("p95")), 3) << " | " << m.at("failed").get<int>() << " |\n";
      done.push_back(name);
    };
    for (const PaperRow& p : kTable5) row(&p, p.method);
    for (const auto& [name, m] : methods.items()) {
      if (std::find(done.begin(), done.end(), name) == done.end()) row(nullptr, name);
    }
    // Which methods have the lowest mean e_at.
    std::vector<std::pair<double, std::string>> by_at;
    for (const auto& [name, m] : methods.items()) by_at.emplace_back(Mean(m, "e_at_mm"), name);
    std::sort(by_at.begin(), by_at.end());
    md << "\n" << better << " cells better or equal, " << worse << " worse. Lowest mean e_at: ";
    for (size_t k = 0; k < std::min<size_t>(3, by_at.size()); ++k) {
      md << (k ? ", " : "") << by_at[k].second << " " << Fixed(by_at[k].first, 3) << " mm";
    }
    md << ".\n";
  }
  return md.str();
}

// reproduce --study: Table 5 from a study run's JSON.
int RunStudyTable(const std::string& study_path, const std::string& markdown_path) {
  std::ifstream in(study_path);
  if (!in) throw rwhe::InputError("cannot read " + study_path + ": check the path");
  rwhe::CheckOutputIsNotInput("--markdown", markdown_path, {{"--study file", study_path}});
  nlohmann::json run;
  try {
    run = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw rwhe::InputError(study_path + " is not a study JSON file: " + e.what());
  }
  const std::string md = StudyTable(run, std::filesystem::path(study_path).filename().string());
  std::printf("%s", md.c_str());
  if (!markdown_path.empty()) {
    rwhe::WriteFileAtomically(markdown_path, md);
  }
  return 0;
}

// The paper's rows and our results side by side: the paper's rows first, in
// its order (null where we have no such method); then the methods it did
// not have.
using TableRows = std::vector<std::pair<const PaperRow*, const rwhe::MethodResult*>>;
TableRows PairRows(const std::vector<PaperRow>* table,
                   const std::vector<rwhe::MethodResult>& results) {
  std::map<std::string, const rwhe::MethodResult*> by_name;
  for (const rwhe::MethodResult& r : results) by_name[r.method] = &r;
  TableRows rows;
  if (table) {
    for (const PaperRow& p : *table) {
      auto it = by_name.find(p.method);
      rows.emplace_back(&p, it == by_name.end() ? nullptr : it->second);
      if (it != by_name.end()) by_name.erase(it);
    }
  }
  for (const rwhe::MethodResult& r : results) {
    if (by_name.count(r.method)) rows.emplace_back(nullptr, &r);
  }
  return rows;
}

// The Markdown table's title, note and head (metrics against the truth only
// when there is one).
std::string DatasetTableHead(const rwhe::Dataset& dataset, const rwhe::PreparedData& data,
                             const std::string& table_name) {
  const bool truth = dataset.ground_truth.has_value();
  std::ostringstream md;
  md << "# " << dataset.name << ": rwhe beside Ali et al. 2019, " << table_name << "\n\n";
  md << "Generated by `tools/reproduce` (rwhe) from `" << dataset.name
     << "/dataset.yaml`: " << data.problem.views.size() << " of " << data.total_views << " views";
  if (data.intrinsics) md << ", intrinsics rms " << Fixed(data.intrinsics->rms_px, 4) << " px";
  md << ". Each cell is `ours / paper`; ✓ where ours is lower (better) or equal, ✗ where "
        "higher. Metrics in each method's own form (AXXB: consecutive relative motions; "
        "AXZB: absolute poses); rotations in degrees, translations in mm, reprojection in px. "
        "Time is our solve time alone.\n\n";
  md << "| method | paper name | form |";
  for (const rwhe::MetricField& f : rwhe::MetricFields()) {
    if (!f.needs_truth || truth) md << " " << f.markdown << " |";
  }
  md << " time (ms) | status |\n|---|---|---|";
  for (const rwhe::MetricField& f : rwhe::MetricFields()) {
    if (!f.needs_truth || truth) md << "---|";
  }
  md << "---|---|\n";
  return md.str();
}

// The table's rows, the count of better and worse cells, and the failed
// methods' messages.
std::string DatasetTableBody(const TableRows& rows, bool truth) {
  std::ostringstream md;
  int better = 0, worse = 0;
  double total_ms = 0;
  for (const auto& [paper, ours] : rows) {
    const rwhe::Metrics m =
        ours && ours->status == rwhe::MethodStatus::kOk ? ours->OwnMetrics() : rwhe::Metrics();
    const PaperRow& p = paper ? *paper : kNoPaperRow;
    md << "| " << (ours ? ours->method : p.method) << " | " << (paper ? p.paper_name : "-") << " | "
       << (ours ? rwhe::FormulationName(ours->form) : p.form) << " |";
    for (size_t k = 0; k < rwhe::MetricFields().size(); ++k) {
      const rwhe::MetricField& f = rwhe::MetricFields()[k];
      if (!f.needs_truth || truth)
        md << " " << Cell(m.*f.value, p.metric[k], f.digits, &better, &worse) << " |";
    }
    md << " " << (ours ? Fixed(ours->time_ms, 2) : "-") << " | "
       << (ours ? rwhe::MethodStatusName(ours->status) : "not registered") << " |\n";
    if (ours) total_ms += ours->time_ms;
  }
  md << "\n"
     << better << " cells better or equal, " << worse << " worse; all methods together "
     << Fixed(total_ms, 1) << " ms of solving.\n";
  for (const auto& [paper, ours] : rows) {
    if (ours && ours->status != rwhe::MethodStatus::kOk)
      md << "\n- " << ours->method << ": " << ours->message << "\n";
  }
  return md.str();
}

// reproduce --dataset: every method on the dataset beside the paper's table
// of it (Table 2 for kuka_1, Table 4 for CS_synthetic_3), if any.
int RunDatasetTable(const std::string& dataset_path, const std::string& markdown_path,
                    const std::string& init) {
  const rwhe::Dataset dataset = rwhe::LoadDataset(dataset_path);
  rwhe::CheckOutputIsNotInput("--markdown", markdown_path, rwhe::DatasetInputs(dataset));
  const rwhe::PreparedData data = rwhe::PrepareProblem(dataset, rwhe::PrepareOptions());
  const std::vector<PaperRow>* table = nullptr;
  std::string table_name = "no published table";
  if (dataset.name == "kuka_1") table = &kTable2, table_name = "Table 2";
  if (dataset.name == "CS_synthetic_3") table = &kTable4, table_name = "Table 4";

  const std::vector<std::string> methods = rwhe::SolverRegistry().Names();
  rwhe::RunOptions run_options;
  run_options.init = init;
  const std::vector<rwhe::MethodResult> results =
      rwhe::RunMethods(methods, data.problem, dataset.ground_truth, run_options);
  const std::string md =
      DatasetTableHead(dataset, data, table_name) +
      DatasetTableBody(PairRows(table, results), dataset.ground_truth.has_value());
  std::printf("%s", md.c_str());
  if (!markdown_path.empty()) {
    rwhe::WriteFileAtomically(markdown_path, md);
  }
  return 0;
}

int Run(int argc, char** argv) {
  CLI::App app{"rwhe reproduce: our results beside the study's published tables"};
  std::string dataset_path, markdown_path, init = rwhe::RunOptions().init;
  std::string study_path;
  app.add_option("--dataset", dataset_path, "dataset manifest (dataset.yaml)");
  app.add_option("--study", study_path,
                 "Table 5 instead: the JSON of a `study` run on CS_synthetic_3");
  app.add_option("--markdown", markdown_path, "also write the table as Markdown to this file");
  app.add_option("--init", init,
                 "root of the iterative methods' initialisation chain (default rwhe.shah; "
                 "the study used opencv.li)");
  if (const int code = rwhe_tools::Parse(app, argc, argv, "reproduce"); code >= 0) return code;
  rwhe::CheckOutputPath("--markdown", markdown_path);
  if (!study_path.empty()) return RunStudyTable(study_path, markdown_path);
  if (dataset_path.empty()) {
    std::fprintf(stderr,
                 "reproduce: --dataset PATH/dataset.yaml or --study RUN.json is required\n");
    return 2;
  }
  return RunDatasetTable(dataset_path, markdown_path, init);
}

}  // namespace

int main(int argc, char** argv) { return rwhe_tools::Main("reproduce", Run, argc, argv); }
