// The HTML report (rwhe/report/*.h, calibrate --report, study --report),
// checked in a real browser: Debian's chromium, headless. A page passes
// when Chromium renders it to a screenshot that is not blank, its own check
// (html.h: data-images, data-sections) finds every image decoded and every
// section present, and the console stays silent (the page writes to it only
// when something is wrong; an uncaught exception lands there too).
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <sstream>

#include "rwhe/report/calibration_report.h"
#include "rwhe/report/gnuplot.h"
#include "rwhe/report/html.h"
#include "rwhe/report/view_image.h"
#include "rwhe/sim/synthetic.h"
#include "test_util.h"

namespace fs = std::filesystem;

namespace {

// Chromium's path, or "" (then the browser tests skip, or fail under
// RWHE_REQUIRE_SHARED=1: CI installs it through tools/setup.sh).
std::string Chromium() {
  for (const char* p : {"/usr/bin/chromium", "/usr/bin/chromium-browser"}) {
    if (fs::exists(p)) return p;
  }
  return "";
}

bool RequireChromium() {
  if (!Chromium().empty()) return true;
  const char* require = std::getenv("RWHE_REQUIRE_SHARED");
  if (require && std::string(require) == "1") {
    FAIL("chromium is not installed (tools/setup.sh installs it); CI requires it");
  }
  WARN("skipped: chromium is not installed (tools/setup.sh installs it)");
  return false;
}

struct Rendered {
  int code = -1;
  std::string body;                  // the <body ...> tag after the page's own check
  std::vector<std::string> console;  // every console message Chromium logged
  cv::Mat screenshot;                // gray
};

int Shell(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Renders `html` in headless Chromium twice, in a profile of its own (tests
// run in parallel): once for a width x height screenshot with the console
// logged, once for the DOM after the load event.
Rendered Render(const std::string& html, int width = 1280, int height = 2400) {
  const fs::path dir = rwhe_test::TempDir("chromium");
  const std::string flags =
      " --headless --no-sandbox --disable-gpu --disable-dev-shm-usage --no-first-run "
      "--hide-scrollbars --user-data-dir=" +
      (dir / "profile").string() + " ";
  const std::string url = "file://" + fs::absolute(html).string();
  Rendered r;
  r.code = Shell("timeout 120 " + Chromium() + flags + "--enable-logging=stderr --v=0 " +
                 "--window-size=" + std::to_string(width) + "," + std::to_string(height) +
                 " --screenshot=" + (dir / "shot.png").string() + " '" + url + "' > " +
                 (dir / "log").string() + " 2>&1");
  const int dom_code =
      Shell("timeout 120 " + Chromium() + flags + "--window-size=" + std::to_string(width) + "," +
            std::to_string(height) + " --dump-dom '" + url + "' > " + (dir / "dom").string() +
            " 2> /dev/null");
  if (dom_code != 0) r.code = dom_code;
  std::istringstream log(rwhe_test::ReadFile((dir / "log").string()));
  for (std::string line; std::getline(log, line);) {
    if (line.find(":CONSOLE") != std::string::npos) r.console.push_back(line);
  }
  const std::string dom = rwhe_test::ReadFile((dir / "dom").string());
  std::smatch m;
  if (std::regex_search(dom, m, std::regex("<body[^>]*>"))) r.body = m.str();
  r.screenshot = cv::imread((dir / "shot.png").string(), cv::IMREAD_GRAYSCALE);
  fs::remove_all(dir);
  return r;
}

// The value of data-NAME in a tag.
std::string Attribute(const std::string& tag, const std::string& name) {
  std::smatch m;
  if (!std::regex_search(tag, m, std::regex("data-" + name + "=\"([^\"]*)\""))) return "";
  return m[1];
}

// Not blank: a spread of grey levels, and some of the pixels (1%: a short
// page leaves most of the window white) darker than the background.
void CheckNotBlank(const cv::Mat& shot) {
  REQUIRE_FALSE(shot.empty());
  cv::Scalar mean, stddev;
  cv::meanStdDev(shot, mean, stddev);
  CHECK(stddev[0] > 20.0);
  const double dark = cv::countNonZero(shot < 200) / static_cast<double>(shot.total());
  CHECK(dark > 0.01);
}

// Everything a report must be when it opens: exit 0, silent console, every
// image decoded (`images` of them), the sections in order, no blank shot.
Rendered CheckOpens(const std::string& html, const std::vector<std::string>& sections, int images) {
  const Rendered r = Render(html);
  INFO(html);
  REQUIRE(r.code == 0);
  for (const std::string& line : r.console) INFO(line);
  CHECK(r.console.empty());
  std::string ids;
  for (const std::string& s : sections) ids += (ids.empty() ? "" : " ") + s;
  CHECK(Attribute(r.body, "sections") == ids);
  CHECK(Attribute(r.body, "images") == std::to_string(images) + "/" + std::to_string(images));
  CheckNotBlank(r.screenshot);
  // Self-contained: every src is inline.
  const std::string page = rwhe_test::ReadFile(html);
  CHECK(page.find("src=\"http") == std::string::npos);
  CHECK(std::regex_search(page, std::regex("src=\"(?!data:)")) == false);
  return r;
}

// The first screen at 1280 px wide: X with its 1-sigma, the held-out error
// and the verdict end within the first 900 px, in that DOM order after the
// verdict, before the methods' table, which fits without a scrollbar.
void CheckFirstScreen(const Rendered& r) {
  const std::string bottoms = Attribute(r.body, "key-bottoms");
  INFO("data-key-bottoms: " << bottoms);
  std::map<std::string, int> at;
  std::vector<std::string> order;
  std::istringstream in(bottoms);
  for (std::string item; in >> item;) {
    const size_t colon = item.find(':');
    order.push_back(item.substr(0, colon));
    at[order.back()] = std::stoi(item.substr(colon + 1));
  }
  CHECK(order == std::vector<std::string>{"verdict", "x", "heldout"});
  for (const char* key : {"verdict", "x", "heldout"}) {
    INFO(key);
    REQUIRE(at.count(key));
    CHECK(at[key] > 0);
    CHECK(at[key] <= 900);
  }
  CHECK(Attribute(r.body, "overflow").empty());
}

// calibrate --report into a fresh folder; returns the page's path.
std::string CalibrateReport(const std::string& manifest, const std::string& tag,
                            const std::string& extra = "") {
  const fs::path dir = rwhe_test::TempDir("report_" + tag);
  const rwhe_test::ToolRun r =
      rwhe_test::RunTool(RWHE_CALIBRATE, "--dataset " + manifest + " --quiet --report " +
                                             (dir / "out").string() + " " + extra);
  INFO(r.err);
  REQUIRE(r.code == 0);
  return (dir / "out" / "report.html").string();
}

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t k = text.find(what); k != std::string::npos; k = text.find(what, k + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("report: the browser check sees console errors, exceptions and broken images",
          "[report][browser]") {
  if (!RequireChromium()) return;
  // The negative controls: without them a silent console proves nothing.
  const fs::path dir = rwhe_test::TempDir("report_controls");
  const auto page = [&](const std::string& name, const std::string& body) {
    rwhe::HtmlPage p("control");
    p.AddSection("only", "Only", body);
    rwhe::WriteReportPage((dir / name).string(), p.Render());
    return (dir / name / "report.html").string();
  };
  const std::string good =
      page("good", rwhe::InlineImage(rwhe::GnuplotPng("plot x\n", 200, 120, "p"), "plot"));
  const std::string broken = page("broken", rwhe::InlineImage("\x89PNG not really", "broken"));
  const std::string thrown = page("thrown", "<script>undefinedFunction();</script>");
  const std::string logged = page("logged", "<script>console.error('boom');</script>");

  const Rendered g = Render(good, 800, 600);
  CHECK(g.code == 0);
  CHECK(g.console.empty());
  CHECK(Attribute(g.body, "images") == "1/1");
  CHECK(Attribute(g.body, "sections") == "only");
  const Rendered b = Render(broken, 800, 600);
  CHECK(Attribute(b.body, "images") == "0/1");
  REQUIRE(b.console.size() == 1);
  CHECK_THAT(b.console[0], Catch::Contains("did not decode: broken"));
  const Rendered t = Render(thrown, 800, 600);
  REQUIRE(t.console.size() == 1);
  CHECK_THAT(t.console[0], Catch::Contains("undefinedFunction is not defined"));
  const Rendered l = Render(logged, 800, 600);
  REQUIRE(l.console.size() == 1);
  CHECK_THAT(l.console[0], Catch::Contains("boom"));
  fs::remove_all(dir);
}

TEST_CASE("report: calibrate --report of sim_chessboard opens in Chromium with every section",
          "[report][browser]") {
  if (!RequireChromium()) return;
  const std::string html =
      CalibrateReport(std::string(RWHE_SOURCE_DIR) + "/datasets/sim_chessboard/dataset.yaml",
                      "sim_chessboard", "--methods opencv.park,rwhe.shah,ceres.rp1");
  const std::string page = rwhe_test::ReadFile(html);
  // 12 views, the residual bars, the error scatter and the pose plot.
  CheckFirstScreen(CheckOpens(html, rwhe::CalibrationReportSections(), 12 + 3));
  CHECK(Count(page, "<figure>") == 12);
  // Noise-free renders: the corners' own noise is all there is, and the ROS
  // lines of X are on the page.
  CHECK_THAT(page, Catch::Contains("limited by the corners&#39; own noise"));
  CHECK_THAT(page, Catch::Contains("static_transform_publisher"));
  CHECK_THAT(page, Catch::Contains("&#9733; ceres.rp1"));             // the recommended row
  CHECK_THAT(page, Catch::Contains("&plusmn; "));                     // its error bars
  CHECK_THAT(page, Catch::Contains("rotation axes (camera frame)"));  // the pose advice
  // Each view's figures are the recommended method's own: rp1's in-sample
  // rms on these noise-free renders is a few thousandths of a pixel.
  std::smatch m;
  REQUIRE(std::regex_search(page, m, std::regex("im_01\\.png: 54 corners, rms ([0-9.]+) px")));
  CHECK(std::stod(m[1]) < 0.02);
}

TEST_CASE("report: every shipped dataset's report opens in Chromium with every section",
          "[report][browser]") {
  if (!RequireChromium()) return;
  for (const std::string name :
       {"sim_chessboard", "sim_charuco", "sim_apriltag", "sim_eye_to_hand", "sim_franka"}) {
    INFO(name);
    const std::string manifest = std::string(RWHE_SOURCE_DIR) + "/datasets/" + name;
    const rwhe::Dataset d = rwhe::LoadDataset(manifest + "/dataset.yaml");
    const std::string html = CalibrateReport(manifest, name);
    const std::string page = rwhe_test::ReadFile(html);
    const int figures = Count(page, "<figure>");
    CHECK(figures >= static_cast<int>(d.NumViews()) - 2);  // a view may be dropped
    CheckOpens(html, rwhe::CalibrationReportSections(), figures + 3);
    CHECK_THAT(page, Catch::Contains("&#9733; "));
  }
}

TEST_CASE("report: a pose-only dataset's report has every section and says there are no images",
          "[report][browser]") {
  if (!RequireChromium()) return;
  rwhe::SceneSpec spec;
  spec.num_views = 10;
  const fs::path dir = rwhe_test::TempDir("report_pose_only");
  const std::string manifest =
      rwhe_test::WritePoseOnlyDataset(dir.string(), rwhe::MakeSyntheticProblem(spec));
  const std::string html =
      CalibrateReport(manifest, "pose_only", "--methods opencv.park,rwhe.shah,ceres.zc1");
  const std::string page = rwhe_test::ReadFile(html);
  CHECK_THAT(page, Catch::Contains("Pose-only dataset: there are no images"));
  CHECK_THAT(page, Catch::Contains("between Z and the board pose the view gives"));
  CheckOpens(html, rwhe::CalibrationReportSections(), 2);  // the bars and the poses
  fs::remove_all(dir);
}

TEST_CASE("report: --report that names a file is refused before anything runs", "[report]") {
  const fs::path dir = rwhe_test::TempDir("report_bad");
  { std::ofstream(dir / "a_file") << "x"; }
  const rwhe_test::ToolRun r = rwhe_test::RunTool(
      RWHE_CALIBRATE, "--dataset " + std::string(RWHE_SOURCE_DIR) +
                          "/datasets/sim_chessboard --quiet --methods opencv.park --report " +
                          (dir / "a_file").string());
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("a_file is a file: give a folder"));
  CHECK(rwhe_test::CountLines(r.err) == 1);
  fs::remove_all(dir);
}

TEST_CASE("kuka_1: the report opens in Chromium with every section", "[report][browser][shared]") {
  if (!rwhe_test::RequireShared("kuka_1") || !RequireChromium()) return;
  const std::string html = CalibrateReport(rwhe_test::SharedDataset("kuka_1"), "kuka_1");
  const std::string page = rwhe_test::ReadFile(html);
  CHECK(Count(page, "<figure>") == 30);
  // 24 methods: the table still fits 1280 px, X and the verdict come first,
  // and the verdict names kuka_1's limit: its corners fit each view's own
  // pose to a fraction of a pixel and the robot's chain to ~2.5 px.
  CheckFirstScreen(CheckOpens(html, rwhe::CalibrationReportSections(), 30 + 3));
  CHECK_THAT(page, Catch::Contains("limited by the robot&#39;s pose error"));
}

TEST_CASE("study tool: --report opens in Chromium with Figure 7's panels", "[report][browser]") {
  if (!RequireChromium()) return;
  const fs::path dir = rwhe_test::TempDir("report_study");
  const rwhe_test::ToolRun r = rwhe_test::RunTool(
      RWHE_STUDY, "--dataset " + std::string(RWHE_SOURCE_DIR) +
                      "/datasets/sim_chessboard/dataset.yaml --methods opencv.park,ceres.rp1 "
                      "--trials 2 --pixel-sigma 0,0.5 --quiet --report " +
                      (dir / "out").string());
  INFO(r.err);
  REQUIRE(r.code == 0);
  const std::string html = (dir / "out" / "report.html").string();
  CheckOpens(html, {"summary", "panels", "table"}, 1);
  const std::string page = rwhe_test::ReadFile(html);
  CHECK_THAT(page, Catch::Contains("pixel sigma 0.500 px"));
  CHECK(Count(page, "<td>ceres.rp1</td>") == 2);  // one row per level
  fs::remove_all(dir);
}
