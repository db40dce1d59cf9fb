// rwhe/report/calibration_report.h: the report page of a calibration built
// through its header (sections in order, what a pose-only dataset says, the
// recommended row) and its folder refused by the caller's flag. The page in
// a browser, through calibrate --report, is tests/scenarios/report_test.cc.
#include "rwhe/report/calibration_report.h"

#include <catch2/catch.hpp>
#include <filesystem>
#include <string>

#include "rwhe/output_file.h"
#include "rwhe/sim/synthetic.h"
#include "test_util.h"

namespace fs = std::filesystem;

TEST_CASE("calibration report: a pose-only calibration's page has every section in order",
          "[report]") {
  rwhe::SceneSpec spec;
  spec.num_views = 10;
  const fs::path dir = rwhe_test::TempDir("calibration_report");
  const rwhe::Dataset dataset = rwhe::LoadDataset(
      rwhe_test::WritePoseOnlyDataset(dir.string(), rwhe::MakeSyntheticProblem(spec)));
  rwhe::CalibrationOptions options;
  options.methods = {"opencv.park", "ceres.zc1"};
  const rwhe::Calibration calibration = rwhe::CalibrateDataset(dataset, options);
  const std::string html = rwhe::CalibrationReportHtml(dataset, calibration);
  size_t at = 0;
  for (const std::string& id : rwhe::CalibrationReportSections()) {
    INFO(id);
    const size_t found = html.find("<section id=\"" + id + "\">");
    REQUIRE(found != std::string::npos);
    CHECK(found > at);
    at = found;
  }
  CHECK_THAT(html, Catch::Contains("Pose-only dataset: there are no images"));
  CHECK_THAT(html, Catch::Contains("&#9733; "));  // a recommended row
  CHECK_THAT(html, Catch::Contains("opencv.park"));
  CHECK_THAT(html, Catch::Contains("ceres.zc1"));

  // The folder: written as DIR/report.html; a file there is refused, named by the flag.
  const std::string path =
      rwhe::WriteCalibrationReport((dir / "out").string(), dataset, calibration);
  CHECK(path == (dir / "out" / "report.html").string());
  CHECK(fs::file_size(path) > 1000u);
  rwhe::WriteFileAtomically((dir / "a_file").string(), "x");
  rwhe::ReportOptions named;
  named.flag = "--plan-report";
  CHECK_INPUT_ERROR(
      rwhe::WriteCalibrationReport((dir / "a_file").string(), dataset, calibration, named),
      "--plan-report", "a_file is a file: give a folder");
  fs::remove_all(dir);
}
