// The catalogue of bad input: each case runs a tool as a user (careless or
// hostile) would, and asserts the exit code and the one line that names the
// file or flag and the fix. Exit 2 is the user's mistake; 1 ("internal
// error") is kept for real bugs, so no case here may end with it, nor with a
// signal. Cases that must still succeed (exit 0) check what they wrote.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "rwhe/sim/synthetic.h"
#include "test_util.h"

namespace fs = std::filesystem;

namespace {

// A bad-input case: `setup` prepares the folder (a valid pose-only dataset is
// already there: dataset.yaml, robot.txt, cam.txt) and returns the tool's
// arguments; {D} in them is replaced by the folder.
struct Case {
  std::string name;
  std::string tool;  // binary
  std::function<std::string(const fs::path& dir)> setup;
  int code = 2;
  std::vector<std::string> message;  // parts stderr must contain (exit 2: one line)
};

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  for (size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) {
    s.replace(at, from.size(), to);
  }
  return s;
}

void Write(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// The valid pose-only dataset every case starts from: 8 views with a known X.
rwhe::Problem Scene() {
  rwhe::SceneSpec spec;
  spec.num_views = 8;
  return rwhe::MakeSyntheticProblem(spec);
}

// The robot file with view `k`'s pose replaced by `line` (a whole line).
void ReplaceRobotLine(const fs::path& dir, size_t k, const std::string& line) {
  std::istringstream in(rwhe_test::ReadFile((dir / "robot.txt").string()));
  std::string out, l;
  for (size_t i = 0; std::getline(in, l); ++i) out += (i == k ? line : l) + "\n";
  Write(dir / "robot.txt", out);
}

// Runs every case in its own folder, each with its own INFO.
// images: the folder holds a copy of datasets/sim_franka (8 images, a
// camera file) instead of the pose-only dataset.
void RunCases(const std::vector<Case>& cases, const std::string& tag, bool images = false) {
  const rwhe::Problem scene = Scene();
  for (const Case& c : cases) {
    const fs::path dir = rwhe_test::TempDir(tag);
    if (images) {
      fs::copy(fs::path(RWHE_SOURCE_DIR) / "datasets" / "sim_franka", dir,
               fs::copy_options::recursive | fs::copy_options::overwrite_existing);
    } else {
      rwhe_test::WritePoseOnlyDataset(dir.string(), scene);
    }
    const std::string args = Replace(c.setup(dir), "{D}", dir.string());
    const rwhe_test::ToolRun r = rwhe_test::RunTool(c.tool, args);
    INFO("case: " << c.name << "\nargs: " << args.substr(0, 300)
                  << "\nstderr: " << r.err.substr(0, 2000));
    CHECK(r.code == c.code);
    if (c.code == 2) {
      CHECK(rwhe_test::CountLines(r.err) == 1);
      CHECK(r.err.find("internal error") == std::string::npos);
      CHECK(r.err.size() < 1200);  // never the whole of a huge input echoed back
    }
    for (const std::string& part : c.message) {
      CHECK_THAT(r.err, Catch::Contains(Replace(part, "{D}", dir.string())));
    }
    fs::remove_all(dir);
  }
}

std::string Dataset() { return "--dataset {D}/dataset.yaml --quiet "; }

}  // namespace

TEST_CASE("bad input catalogue 2: pose-file text", "[catalogue][cli][errors][dataset]") {
  const std::string cal = RWHE_CALIBRATE;
  // robot.txt's line k (0-based) rewritten by `edit`.
  const auto edit_line = [](const fs::path& dir, size_t k,
                            const std::function<std::string(std::string)>& edit) {
    std::istringstream in(rwhe_test::ReadFile((dir / "robot.txt").string()));
    std::string line;
    for (size_t i = 0; i <= k; ++i) std::getline(in, line);
    ReplaceRobotLine(dir, k, edit(line));
  };
  const auto decimal_commas = [](std::string line, char separator) {
    for (char& c : line) c = c == '.' ? ',' : c == ' ' ? separator : c;
    return line;
  };
  const std::vector<Case> cases = {
      {"decimal commas between semicolons",
       cal,
       [&](const fs::path& d) {
         edit_line(d, 2, [&](std::string l) { return decimal_commas(l, ';'); });
         return Dataset();
       },
       2,
       {"{D}/robot.txt:3: '", "is written with a decimal comma", "write '",
        "replace every ',' in the file by '.'"}},
      {"decimal commas between spaces",
       cal,
       [&](const fs::path& d) {
         edit_line(d, 2, [&](std::string l) { return decimal_commas(l, ' '); });
         return Dataset();
       },
       2,
       {"{D}/robot.txt:3: '", "is written with a decimal comma", "'.' as the decimal separator"}},
      {"a thousands separator",
       cal,
       [](const fs::path& d) {
         ReplaceRobotLine(d, 2, "1 0 0 1,234.5 0 1 0 0 0 0 1 0 0 0 0 1");
         return Dataset();
       },
       2,
       {"{D}/robot.txt:3: '1,234.5' is written with a thousands separator",
        "would read as more than one number", "write '1234.5'", "without digit grouping"}},
      {"a comma that is a decimal comma or a thousands separator",
       cal,
       [](const fs::path& d) {
         ReplaceRobotLine(d, 2, "1 0 0 1,234 0 1 0 0 0 0 1 0 0 0 0 1");
         return Dataset();
       },
       2,
       {"{D}/robot.txt:3: '1,234' has a comma inside a number",
        "a decimal comma or a thousands separator", "write '1.234' or '1234'"}},
      {"a note after the numbers without '#'",
       cal,
       [&](const fs::path& d) {
         edit_line(d, 2, [](std::string l) { return l + " view 3"; });
         return Dataset();
       },
       2,
       {"{D}/robot.txt:3: 'view' is not a number", "a note after the numbers must start with '#'"}},
      {"a UTF-16 pose file",
       cal,
       [](const fs::path& d) {
         const std::string text = rwhe_test::ReadFile((d / "robot.txt").string());
         std::string utf16 = "\xFF\xFE";
         for (char c : text) utf16 += std::string{c, '\0'};
         Write(d / "robot.txt", utf16);
         return Dataset();
       },
       2,
       {"{D}/robot.txt:1: the file is UTF-16 text", "save it as UTF-8"}},
  };
  RunCases(cases, "catalogue_text");

  // Read as written, with the same X as the plain file.
  rwhe::SceneSpec spec;
  spec.num_views = 8;
  const auto every_line = [](const fs::path& dir, const std::string& file,
                             const std::function<std::string(std::string)>& edit) {
    std::istringstream in(rwhe_test::ReadFile((dir / file).string()));
    std::string out, line;
    while (std::getline(in, line)) out += edit(line);
    Write(dir / file, out);
  };
  const std::vector<std::pair<std::string, std::function<void(const fs::path&)>>> read = {
      {"a UTF-8 BOM",
       [](const fs::path& d) {
         Write(d / "robot.txt", "\xEF\xBB\xBF" + rwhe_test::ReadFile((d / "robot.txt").string()));
       }},
      {"a UTF-8 BOM before a header comment",
       [](const fs::path& d) {
         Write(d / "robot.txt", "\xEF\xBB\xBF# r11 r12 r13 tx ...\r\n" +
                                    rwhe_test::ReadFile((d / "robot.txt").string()));
       }},
      {"a trailing # note on every line",
       [&](const fs::path& d) {
         every_line(d, "robot.txt", [](std::string l) { return l + "  # view, as noted\n"; });
         every_line(d, "cam.txt", [](std::string l) { return l + "#seen\n"; });
       }},
      {"CRLF, tabs, semicolons and trailing separators",
       [&](const fs::path& d) {
         every_line(d, "robot.txt", [](std::string l) {
           for (char& c : l) c = c == ' ' ? '\t' : c;
           return l + "\t\r\n";
         });
         every_line(d, "cam.txt", [](std::string l) {
           for (char& c : l) c = c == ' ' ? ';' : c;
           return l + ";\r\n";
         });
       }},
  };
  for (const auto& [name, setup] : read) {
    const fs::path dir = rwhe_test::TempDir("catalogue_text_ok");
    rwhe_test::WritePoseOnlyDataset(dir.string(), rwhe::MakeSyntheticProblem(spec));
    setup(dir);
    const rwhe_test::ToolRun r = rwhe_test::RunTool(
        cal, "--quiet --methods opencv.park --json " + (dir / "out.json").string() + " --dataset " +
                 (dir / "dataset.yaml").string());
    INFO("case: " << name << "\nstderr: " << r.err.substr(0, 2000));
    REQUIRE(r.code == 0);
    const nlohmann::json j =
        nlohmann::json::parse(rwhe_test::ReadFile((dir / "out.json").string()));
    CHECK(j["views"]["used"] == 8);
    const auto& x = j["results"].at(0)["tool_from_cam"];
    for (int a = 0; a < 4; ++a) {
      for (int b = 0; b < 4; ++b) {
        CHECK(x[a][b].get<double>() == Approx(spec.tool_from_cam.matrix()(a, b)).margin(1e-9));
      }
    }
    fs::remove_all(dir);
  }
}

TEST_CASE("bad input catalogue: command-line options", "[catalogue][cli][errors]") {
  const std::string cal = RWHE_CALIBRATE;
  const auto args = [](std::string a) { return [a](const fs::path&) { return Dataset() + a; }; };
  const std::vector<Case> cases = {
      {"NaN tolerance",
       cal,
       args("--consistency-tol nan"),
       2,
       {"--consistency-tol", "nan", "finite"}},
      {"infinite tolerance",
       cal,
       args("--consistency-tol inf"),
       2,
       {"--consistency-tol", "inf is not a positive finite number"}},
      {"negative tolerance", cal, args("--consistency-tol -1"), 2, {"--consistency-tol"}},
      {"NaN subpix fraction", cal, args("--subpix-fraction nan"), 2, {"--subpix-fraction nan"}},
      {"subpix fraction as words", cal, args("--subpix-fraction half"), 2, {"--subpix-fraction"}},
      {"empty method list", cal, args("--methods ''"), 2, {"names no method"}},
      {"method list of commas", cal, args("--methods ,,"), 2, {"names no method"}},
      {"unknown method",
       cal,
       args("--methods opencv.nosuch"),
       2,
       {"unknown solver 'opencv.nosuch'"}},
      {"a 120 KB method name",
       cal,
       args("--methods " + std::string(120000, 'x')),
       2,
       {"unknown solver 'xxxx", "..."}},
      {"two folds", cal, args("--folds 2"), 2, {"--folds"}},
      {"zero threads", cal, args("--threads 0"), 2, {"--threads"}},
      {"zero iterations", cal, args("--max-iterations 0"), 2, {"--max-iterations"}},
      {"unknown init", cal, args("--init nosuch"), 2, {"unknown solver 'nosuch'"}},
      {"unknown flag", cal, args("--bogus"), 2, {"--bogus"}},
      {"no dataset", cal, [](const fs::path&) { return std::string("--quiet"); }, 2, {"--dataset"}},
      {"make_dataset NaN square",
       RWHE_MAKE_DATASET,
       [](const fs::path& d) { return "--out " + (d / "new").string() + " --square nan"; },
       2,
       {"--square nan", "finite"}},
      {"make_dataset NaN noise",
       RWHE_MAKE_DATASET,
       [](const fs::path& d) { return "--out " + (d / "new").string() + " --noise nan"; },
       2,
       {"--noise nan"}},
      {"make_dataset seed of 2^64",
       RWHE_MAKE_DATASET,
       [](const fs::path& d) {
         return "--out " + (d / "new").string() + " --seed 18446744073709551616";
       },
       2,
       {"--seed", "18446744073709551616 is not a whole number"}},
      {"make_dataset negative seed",
       RWHE_MAKE_DATASET,
       [](const fs::path& d) { return "--out " + (d / "new").string() + " --seed -1"; },
       2,
       {"--seed", "-1 is not a whole number"}},
      {"make_dataset two million views",
       RWHE_MAKE_DATASET,
       [](const fs::path& d) { return "--out " + (d / "new").string() + " --views 2000000"; },
       2,
       {"--views must be in 1..100000"}},
      {"make_dataset options that admit no view",
       RWHE_MAKE_DATASET,
       [](const fs::path& d) {
         return "--out " + (d / "new").string() +
                " --views 2 --width 64 --height 64 --min-distance 0.1 --max-distance 0.1";
       },
       2,
       {"make_dataset:"}},
      {"study NaN pixel sigma",
       RWHE_STUDY,
       args("--pixel-sigma nan --trials 1"),
       2,
       {"--pixel-sigma"}},
      {"study NaN in a robot noise option",
       RWHE_STUDY,
       args("--trials 1 --robot-noise nan"),
       2,
       {"--robot-noise"}},
  };
  RunCases(cases, "catalogue_cli");
}

TEST_CASE("bad input catalogue: output files", "[catalogue][cli][errors][output]") {
  const std::string cal = RWHE_CALIBRATE;
  const std::string park = "--methods opencv.park ";
  std::vector<Case> cases = {
      {"--json is the manifest",
       cal,
       [&](const fs::path&) { return Dataset() + park + "--json {D}/dataset.yaml"; },
       2,
       {"--json", "is the dataset manifest", "name another file"}},
      {"--json is the manifest by another name",
       cal,
       [&](const fs::path&) { return Dataset() + park + "--json {D}/./dataset.yaml"; },
       2,
       {"is the dataset manifest"}},
      {"--json is the robot pose file",
       cal,
       [&](const fs::path&) { return Dataset() + park + "--json {D}/robot.txt"; },
       2,
       {"is the robot pose file"}},
      {"--json in a missing folder",
       cal,
       [&](const fs::path&) { return Dataset() + park + "--json {D}/no/such/out.json"; },
       2,
       {"{D}/no/such/out.json", "does not exist"}},
      {"--json is a folder",
       cal,
       [&](const fs::path& d) {
         fs::create_directory(d / "out.json");
         return Dataset() + park + "--json {D}/out.json";
       },
       2,
       {"it is a folder"}},
      {"--json in a read-only folder",
       cal,
       [&](const fs::path& d) {
         fs::create_directory(d / "ro");
         fs::permissions(d / "ro", fs::perms::owner_read | fs::perms::owner_exec);
         return Dataset() + park + "--json {D}/ro/out.json";
       },
       // root writes anywhere: then the write succeeds
       getuid() == 0 ? 0 : 2,
       {}},
      {"study --csv is the robot pose file",
       RWHE_STUDY,
       [&](const fs::path&) { return Dataset() + park + "--trials 1 --csv {D}/robot.txt"; },
       2,
       {"--csv", "is the robot pose file"}},
      {"reproduce --markdown is the manifest",
       RWHE_REPRODUCE,
       [&](const fs::path&) { return "--dataset {D}/dataset.yaml --markdown {D}/dataset.yaml"; },
       2,
       {"--markdown", "is the dataset manifest"}},
  };
  if (fs::exists("/dev/full")) {
    cases.push_back({"--json to a full disk",
                     cal,
                     [&](const fs::path&) { return Dataset() + park + "--json /dev/full"; },
                     2,
                     {"cannot write /dev/full", "the disk is full"}});
  }
  RunCases(cases, "catalogue_out");

  // The manifest the refused --json named is unchanged, and a good write
  // leaves the file whole and no temporary file behind.
  const fs::path dir = rwhe_test::TempDir("catalogue_out_ok");
  const std::string manifest = rwhe_test::WritePoseOnlyDataset(dir.string(), Scene());
  const std::string before = rwhe_test::ReadFile(manifest);
  rwhe_test::ToolRun r =
      rwhe_test::RunTool(cal, "--dataset " + manifest + " --quiet " + park + "--json " + manifest);
  CHECK(r.code == 2);
  CHECK(rwhe_test::ReadFile(manifest) == before);
  r = rwhe_test::RunTool(
      cal, "--dataset " + manifest + " --quiet " + park + "--json " + (dir / "out.json").string());
  REQUIRE(r.code == 0);
  CHECK(nlohmann::json::parse(rwhe_test::ReadFile((dir / "out.json").string()))["results"].size() ==
        1);
  for (const auto& entry : fs::directory_iterator(dir)) {
    CHECK(entry.path().filename().string().find(".tmp") == std::string::npos);
  }
  fs::remove_all(dir);
}

TEST_CASE("bad input catalogue: plugins cannot take the run down", "[catalogue][cli][plugin]") {
  const std::string cal = RWHE_CALIBRATE;
  const std::vector<Case> cases = {
      {"plugin registers an existing name",
       cal,
       [](const fs::path&) {
         return std::string("--list-methods --plugin ") + RWHE_TEST_DUP_PLUGIN;
       },
       2,
       {"registers solver 'opencv.park'", "already registered", "rename it"}},
      {"plugin that does not exist",
       cal,
       [](const fs::path&) { return Dataset() + "--plugin {D}/nosuch.so"; },
       2,
       {"cannot load plugin {D}/nosuch.so"}},
      {"plugin that is not a library",
       cal,
       [](const fs::path& d) {
         Write(d / "fake.so", "not a shared library\n");
         return Dataset() + "--plugin {D}/fake.so";
       },
       2,
       {"cannot load plugin {D}/fake.so"}},
  };
  // {D} is replaced in the message parts too.
  const rwhe::Problem scene = Scene();
  for (const Case& c : cases) {
    const fs::path dir = rwhe_test::TempDir("catalogue_plugin");
    rwhe_test::WritePoseOnlyDataset(dir.string(), scene);
    const rwhe_test::ToolRun r =
        rwhe_test::RunTool(c.tool, Replace(c.setup(dir), "{D}", dir.string()));
    INFO("case: " << c.name << "\nstderr: " << r.err);
    CHECK(r.code == c.code);
    CHECK(rwhe_test::CountLines(r.err) == 1);
    for (const std::string& part : c.message) {
      CHECK_THAT(r.err, Catch::Contains(Replace(part, "{D}", dir.string())));
    }
    fs::remove_all(dir);
  }

  // Methods that throw or return NaN fail with the reason; the others and
  // the JSON carry on.
  const fs::path dir = rwhe_test::TempDir("catalogue_plugin_bad");
  const std::string manifest = rwhe_test::WritePoseOnlyDataset(dir.string(), scene);
  const rwhe_test::ToolRun r = rwhe_test::RunTool(
      cal, "--dataset " + manifest + " --quiet --plugin " + RWHE_TEST_BAD_PLUGIN +
               " --methods test.throws,opencv.park,test.throws_int,test.nan,ceres.xc1 --json " +
               (dir / "out.json").string());
  INFO(r.err);
  REQUIRE(r.code == 0);
  const nlohmann::json j = nlohmann::json::parse(rwhe_test::ReadFile((dir / "out.json").string()));
  std::map<std::string, nlohmann::json> by_method;
  for (const auto& res : j["results"]) by_method[res["method"]] = res;
  REQUIRE(by_method.size() == 5);
  CHECK(by_method["test.throws"]["status"] == "failed");
  CHECK_THAT(by_method["test.throws"]["message"].get<std::string>(),
             Catch::Contains("threw") && Catch::Contains("deliberate failure"));
  CHECK(by_method["test.throws_int"]["status"] == "failed");
  CHECK_THAT(by_method["test.throws_int"]["message"].get<std::string>(),
             Catch::Contains("not a std::exception"));
  CHECK(by_method["test.nan"]["status"] == "failed");
  CHECK_THAT(by_method["test.nan"]["message"].get<std::string>(), Catch::Contains("non-finite"));
  CHECK(by_method["opencv.park"]["status"] == "ok");
  CHECK(by_method["ceres.xc1"]["status"] == "ok");  // seeded by the chain root, not by a bad one
  CHECK(by_method["opencv.park"]["metrics_axzb"]["e_rt_mm"].get<double>() < 1e-6);
  fs::remove_all(dir);
}

TEST_CASE("bad input catalogue: datasets, paths and poses", "[catalogue][cli][errors][dataset]") {
  const std::string cal = RWHE_CALIBRATE;
  const std::string visp = "--methods visp.handeye,opencv.park ";
  const std::vector<Case> cases = {
      {"dataset folder without a manifest",
       cal,
       [](const fs::path& d) {
         fs::create_directory(d / "empty");
         return std::string("--quiet --dataset {D}/empty");
       },
       2,
       {"{D}/empty", "without a dataset.yaml"}},
      {"dataset folder with a manifest",
       cal,
       [](const fs::path&) { return std::string("--quiet --methods opencv.park --dataset {D}"); },
       0,
       {}},
      {"manifest missing",
       cal,
       [](const fs::path&) { return std::string("--quiet --dataset {D}/nosuch.yaml"); },
       2,
       {"{D}/nosuch.yaml"}},
      {"manifest is a symlink loop",
       cal,
       [](const fs::path& d) {
         fs::create_symlink(d / "loop_b.yaml", d / "loop_a.yaml");
         fs::create_symlink(d / "loop_a.yaml", d / "loop_b.yaml");
         return std::string("--quiet --dataset {D}/loop_a.yaml");
       },
       2,
       {"loop_a.yaml"}},
      {"manifest path over NAME_MAX",
       cal,
       [](const fs::path&) { return "--quiet --dataset {D}/" + std::string(300, 'n') + ".yaml"; },
       2,
       {"nnnn"}},
      {"manifest is empty",
       cal,
       [](const fs::path& d) {
         Write(d / "dataset.yaml", "");
         return Dataset();
       },
       2,
       {"dataset.yaml"}},
      {"manifest is binary garbage",
       cal,
       [](const fs::path& d) {
         Write(d / "dataset.yaml", std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR{[:", 20));
         return Dataset();
       },
       2,
       {"dataset.yaml"}},
      {"robot pose file missing",
       cal,
       [](const fs::path& d) {
         fs::remove(d / "robot.txt");
         return Dataset();
       },
       2,
       {"robot.txt"}},
      {"robot pose file one line short",
       cal,
       [](const fs::path& d) {
         std::string text = rwhe_test::ReadFile((d / "robot.txt").string());
         text.erase(text.rfind('\n', text.size() - 2) + 1);
         Write(d / "robot.txt", text);
         return Dataset();
       },
       2,
       {"robot.txt", "7", "8"}},
      {"robot pose with NaN",
       cal,
       [](const fs::path& d) {
         ReplaceRobotLine(d, 2, "1 0 0 nan 0 1 0 0 0 0 1 0 0 0 0 1");
         return Dataset();
       },
       2,
       {"robot.txt"}},
      {"robot pose not rigid",
       cal,
       [](const fs::path& d) {
         ReplaceRobotLine(d, 2, "2 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1");
         return Dataset();
       },
       2,
       {"robot.txt"}},
      {"robot translation of 1e100 m (ViSP's GSL SVD aborted)",
       cal,
       [&](const fs::path& d) {
         ReplaceRobotLine(d, 3, "1 0 0 1e100 0 1 0 0 0 0 1 0 0 0 0 1");
         return Dataset() + visp;
       },
       2,
       {"robot.txt", "m from the origin", "units"}},
      {"robot units unknown",
       cal,
       [](const fs::path& d) {
         std::string text = rwhe_test::ReadFile((d / "dataset.yaml").string());
         Write(d / "dataset.yaml",
               Replace(text, "base_from_tool, units: m}", "base_from_tool, units: km}"));
         return Dataset();
       },
       2,
       {"units", "km"}},
      {"robot translations in mm read as m",
       cal,
       [](const fs::path& d) {
         ReplaceRobotLine(d, 1, "1 0 0 850 0 1 0 -120 0 0 1 430 0 0 0 1");
         return Dataset();
       },
       2,
       {"robot.txt", "look like millimetres", "units: mm"}},
      {"intrinsics file missing",
       cal,
       [](const fs::path&) { return Dataset() + "--intrinsics {D}/nosuch.yaml"; },
       2,
       {"{D}/nosuch.yaml"}},
      {"degenerate motion: rotations about one axis",
       cal,
       [](const fs::path& d) {
         std::string robot, cam;
         for (int i = 0; i < 6; ++i) {
           const rwhe::Rigid a =
               rwhe::MakeRigid(Eigen::AngleAxisd(0.2 * i, rwhe::Vec3::UnitZ()).toRotationMatrix(),
                               rwhe::Vec3(0.1 * i, 0.05, 0.4));
           robot += rwhe_test::PoseLine(a);
           cam += rwhe_test::PoseLine(a.inverse());  // X = Z = identity
         }
         Write(d / "robot.txt", robot);
         Write(d / "cam.txt", cam);
         return Dataset();
       },
       2,
       {"degenerate robot motion"}},
  };
  RunCases(cases, "catalogue_data");
}

namespace {

// The manifest in `dir` with `from` replaced by `to` (which must be there).
void EditManifest(const fs::path& dir, const std::string& from, const std::string& to) {
  const std::string text = rwhe_test::ReadFile((dir / "dataset.yaml").string());
  REQUIRE(text.find(from) != std::string::npos);
  Write(dir / "dataset.yaml", Replace(text, from, to));
}

// A PNG signature, an IHDR chunk claiming width x height and the IEND
// chunk: no image data.
std::string PngHeader(uint32_t width, uint32_t height) {
  std::string h("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR", 16);
  for (uint32_t v : {width, height}) {
    for (int shift = 24; shift >= 0; shift -= 8) h += static_cast<char>((v >> shift) & 0xff);
  }
  h += std::string("\x08\x00\x00\x00\x00", 5);           // 8-bit grey
  h += std::string(4, '\0');                             // CRC (not checked before the size)
  h += std::string("\0\0\0\0IEND\xae\x42\x60\x82", 12);  // the last chunk
  return h;
}

}  // namespace

TEST_CASE("bad input catalogue: manifest keys, board sizes and images",
          "[catalogue][cli][dataset]") {
  const std::string cal = RWHE_CALIBRATE;
  const std::string park = "--methods opencv.park ";
  const std::vector<Case> cases = {
      {"misspelt top-level key",
       cal,
       [&](const fs::path& d) {
         EditManifest(d, "setup: eye_in_hand", "setpu: eye_in_hand");
         return Dataset() + park;
       },
       2,
       {"dataset.yaml", "unknown key 'setpu'", "did you mean 'setup'?"}},
      {"misspelt board key",
       cal,
       [&](const fs::path& d) {
         EditManifest(d, "square_size:", "sqare_size:");
         return Dataset() + park;
       },
       2,
       {"sqare_size", "did you mean", "square_size"}},
      {"duplicate key",
       cal,
       [&](const fs::path& d) {
         EditManifest(d, "setup: eye_in_hand", "setup: eye_in_hand\nsetup: eye_to_hand");
         return Dataset() + park;
       },
       2,
       {"duplicate key 'setup'"}},
      {"a board of a million by a million corners",
       cal,
       [&](const fs::path& d) {
         EditManifest(d, "inner_corners: [9, 6]", "inner_corners: [1000000, 1000000]");
         return Dataset() + park;
       },
       2,
       {"board.inner_corners", "at most 100000"}},
      {"a board too fine for the image (refused before any detection)",
       cal,
       [&](const fs::path& d) {
         EditManifest(d, "inner_corners: [9, 6]", "inner_corners: [300, 300]");
         return Dataset() + park + "--sb";
       },
       2,
       {"dataset.yaml", "board.inner_corners", "board's 301 x 301 squares", "640 x 480 image",
        "4 x 4 pixels"}},
      {"square size of 1e-300",
       cal,
       [&](const fs::path& d) {
         EditManifest(d, "square_size: 0.025", "square_size: 1e-300");
         return Dataset() + park;
       },
       2,
       {"square_size", "1e-300"}},
      {"square size in mm",
       cal,
       [&](const fs::path& d) {
         EditManifest(d, "square_size: 0.025", "square_size: 25");
         return Dataset() + park;
       },
       2,
       {"square_size", "mm"}},
      {"an image that is a folder",
       cal,
       [&](const fs::path& d) {
         fs::remove(d / "im_03.png");
         fs::create_directory(d / "im_03.png");
         return Dataset() + park;
       },
       2,
       {"im_03.png", "is a folder"}},
      {"an image that is /dev/zero",
       cal,
       [&](const fs::path& d) {
         fs::remove(d / "im_03.png");
         fs::create_symlink("/dev/zero", d / "im_03.png");
         return Dataset() + park;
       },
       2,
       {"im_03.png", "not a regular file"}},
      {"an image of 400 megapixels (not decoded)",
       cal,
       [&](const fs::path& d) {
         Write(d / "im_03.png", PngHeader(20000, 20000));
         return Dataset() + park;
       },
       2,
       {"im_03.png", "megapixels"}},
      {"an image of another size than image_size",
       cal,
       [&](const fs::path& d) {
         Write(d / "im_03.png", PngHeader(1, 1));
         return Dataset() + park;
       },
       2,
       {"im_03.png", "1x1", "image_size"}},
      {"an image cut short",
       cal,
       [&](const fs::path& d) {
         const std::string png = rwhe_test::ReadFile((d / "im_03.png").string());
         Write(d / "im_03.png", png.substr(0, png.size() / 2));
         return Dataset() + park;
       },
       2,
       {"im_03.png", "cut short"}},
      {"an image that is text",
       cal,
       [&](const fs::path& d) {
         Write(d / "im_03.png", "this is not an image\n");
         return Dataset() + park;
       },
       2,
       {"im_03.png"}},
      {"the camera file missing",
       cal,
       [&](const fs::path& d) {
         fs::remove(d / "camera.yaml");
         return Dataset() + park;
       },
       2,
       {"camera.yaml"}},
  };
  RunCases(cases, "catalogue_images", true);
}

TEST_CASE("bad input catalogue 2: cameras", "[catalogue][cli][dataset][camera_check]") {
  const std::string cal = RWHE_CALIBRATE;
  const std::string park = "--methods opencv.park ";
  // sim_franka's camera file with its focal lengths (605.1, 604.8) replaced.
  const auto focal = [](const fs::path& d, const std::string& fx, const std::string& fy) {
    const std::string text = rwhe_test::ReadFile((d / "camera.yaml").string());
    Write(d / "camera.yaml",
          Replace(Replace(text, "6.0510000000000002e+02", fx), "6.0479999999999995e+02", fy));
  };
  const std::string inline_k = "  K: [[605.1, 0, 325.5], [0, 604.8, 244.9], [0, 0, 1]]\n";
  const std::vector<Case> cases = {
      {"a camera whose focal lengths are 10% too large",
       cal,
       [&](const fs::path& d) {
         focal(d, "665.61", "665.28");
         return Dataset() + park;
       },
       2,
       {"{D}/camera.yaml: the views contradict the known camera",
        "its focal lengths fx 665.6 fy 665.3 px", "where the 8 views give fx 60",
        "check that the camera file belongs to this camera", "remove camera:"}},
      {"the same camera given by --intrinsics",
       cal,
       [&](const fs::path& d) {
         fs::copy_file(d / "camera.yaml", d / "true.yaml");
         focal(d, "665.61", "665.28");  // camera.yaml, then the manifest's again the true one
         fs::rename(d / "camera.yaml", d / "other.yaml");
         fs::rename(d / "true.yaml", d / "camera.yaml");
         return Dataset() + park + "--intrinsics {D}/other.yaml";
       },
       2,
       {"{D}/other.yaml: the views contradict the known camera", "fx 665.6"}},
      {"a camera file of 1280x960 on 640x480 images",
       cal,
       [&](const fs::path& d) {
         focal(d, "1210.2", "1209.6");
         const std::string text = rwhe_test::ReadFile((d / "camera.yaml").string());
         Write(d / "camera.yaml",
               Replace(Replace(Replace(Replace(text, "image_width: 640", "image_width: 1280"),
                                       "image_height: 480", "image_height: 960"),
                               "3.2550000000000000e+02", "651.5"),
                       "2.4490000000000001e+02", "490.3"));
         return Dataset() + park;
       },
       2,
       {"dataset.yaml", "camera.file", "describes a 1280x960 camera but image_size is 640x480",
        "the camera was calibrated at 1280x960: calibrate at 640x480", "scale K by 0.5"}},
      {"an inline K of 1280x960",
       cal,
       [&](const fs::path& d) {
         EditManifest(d, "  file: camera.yaml\n",
                      "  K: [[1210.2, 0, 651.5], [0, 1209.6, 490.3], [0, 0, 1]]\n");
         return Dataset() + park;
       },
       2,
       {"dataset.yaml", "field 'camera.K'", "principal point", "calibrated at 1280x960"}},
      {"a principal point outside the image",
       cal,
       [&](const fs::path& d) {
         EditManifest(d, "  file: camera.yaml\n",
                      "  K: [[605.1, 0, 700], [0, 604.8, 244.9], [0, 0, 1]]\n");
         return Dataset() + park;
       },
       2,
       {"dataset.yaml", "field 'camera.K'", "(700.0, 244.9)", "outside the 640x480 image"}},
      {"a distortion that folds over inside the image",
       cal,
       [&](const fs::path& d) {
         EditManifest(d, "  file: camera.yaml\n", inline_k + "  dist: [-0.6, 0, 0, 0, 0]\n");
         return Dataset() + park;
       },
       2,
       {"dataset.yaml", "field 'camera.dist'", "folds over inside the 640x480 image"}},
      {"a focal length in millimetres",
       cal,
       [&](const fs::path& d) {
         focal(d, "4.0", "4.0");
         return Dataset() + park;
       },
       2,
       {"camera.yaml", "camera_matrix", "field of view", "focal lengths are in pixels"}},
  };
  RunCases(cases, "catalogue_cameras", true);
}

TEST_CASE("bad input catalogue 2: outputs, study, make_board, frames",
          "[catalogue][cli][errors][output2]") {
  const std::string cal = RWHE_CALIBRATE;
  const std::string study = RWHE_STUDY;
  const std::string park = "--methods opencv.park ";
  // Every output refused before any work: the images' dataset without
  // --quiet, so that a single stderr line also says that no progress line
  // (detection) came first.
  const auto images = [&](std::string a) {
    return [a](const fs::path&) { return "--dataset {D}/dataset.yaml " + a; };
  };
  const std::vector<Case> outputs = {
      {"--json into a missing folder",
       cal,
       images(park + "--json {D}/no/such/out.json"),
       2,
       {"--json {D}/no/such/out.json", "its folder {D}/no/such does not exist", "mkdir -p"}},
      {"--json is a folder",
       cal,
       [](const fs::path& d) {
         fs::create_directory(d / "out.json");
         return "--dataset {D}/dataset.yaml --methods opencv.park --json {D}/out.json";
       },
       2,
       {"--json {D}/out.json", "it is a folder", "name a file in it"}},
      {"--json /proc/version", cal, images(park + "--json /proc/version"), 2, {"--json", "/proc"}},
      {"--json into /proc", cal, images(park + "--json /proc/out.json"), 2, {"--json", "/proc"}},
      {"--ros into a missing folder",
       cal,
       images(park + "--ros {D}/no/handeye.yaml"),
       2,
       {"--ros {D}/no/handeye.yaml", "does not exist"}},
      {"--ros is a folder", cal, images(park + "--ros {D}"), 2, {"--ros", "it is a folder"}},
      {"--report is a file",
       cal,
       images(park + "--json {D}/out.json --ros {D}/h.yaml --report {D}/dataset.yaml"),
       2,
       {"--report {D}/dataset.yaml", "is a file: give a folder", "report.html goes in it"}},
      {"--report under a file",
       cal,
       images(park + "--report {D}/dataset.yaml/rep"),
       2,
       {"--report", "{D}/dataset.yaml is a file"}},
      {"--report whose report.html is a folder",
       cal,
       [](const fs::path& d) {
         fs::create_directories(d / "rep" / "report.html");
         return "--dataset {D}/dataset.yaml --methods opencv.park --report {D}/rep";
       },
       2,
       {"--report {D}/rep/report.html", "it is a folder"}},
      {"--report in /proc", cal, images(park + "--report /proc/rep"), 2, {"--report", "/proc"}},
  };
  RunCases(outputs, "catalogue2_out", true);
  std::vector<Case> more = {
      {"study --report is a file",
       study,
       [](const fs::path&) {
         return Dataset() +
                "--methods opencv.park --trials 2 --json {D}/s.json --csv {D}/s.csv "
                "--report {D}/robot.txt";
       },
       2,
       {"--report {D}/robot.txt", "is a file: give a folder"}},
      {"study --json is a folder",
       study,
       [](const fs::path&) { return Dataset() + "--trials 2 --json {D}"; },
       2,
       {"--json {D}", "it is a folder"}},
      {"study merge --csv into a missing folder",
       study,
       [](const fs::path&) { return "merge {D}/a.json --csv {D}/no/s.csv"; },
       2,
       {"--csv {D}/no/s.csv", "does not exist"}},
      {"detect --json into /proc",
       RWHE_DETECT,
       [](const fs::path&) { return "--board {D}/dataset.yaml {D}/robot.txt --json /proc/d.json"; },
       2,
       {"--json /proc/d.json", "/proc"}},
      {"make_board: the board file's path is a folder",
       RWHE_MAKE_BOARD,
       [](const fs::path& d) {
         fs::create_directory(d / "board.yaml");
         return "--out {D}/board.png";
       },
       2,
       {"--out {D}/board.yaml", "it is a folder"}},
      {"make_dataset --out in /proc",
       RWHE_MAKE_DATASET,
       [](const fs::path&) { return "--out /proc/rwhe_dataset"; },
       2,
       {"--out /proc/rwhe_dataset", "/proc"}},
  };
  if (fs::exists("/dev/full")) {
    more.push_back({"study --csv /dev/full",
                    study,
                    [](const fs::path&) { return Dataset() + "--trials 2 --csv /dev/full"; },
                    2,
                    {"--csv /dev/full", "the disk is full", "device"}});
  }
  RunCases(more, "catalogue2_out_more");

  // make_dataset's image size, study's levels, runs and JSON, make_board's
  // print, and --frames.
  const auto poses = [](std::string a) { return [a](const fs::path&) { return Dataset() + a; }; };
  const auto board = [](std::string a) {
    return [a](const fs::path&) { return "--out {D}/b.png " + a; };
  };
  std::vector<Case> tools = {
      {"make_dataset 40000 x 40000 pixels",
       RWHE_MAKE_DATASET,
       [](const fs::path&) { return std::string("--out {D}/new --width 40000 --height 40000"); },
       2,
       {"--width 40000 --height 40000", "150 megapixels"}},
      {"make_dataset zero width",
       RWHE_MAKE_DATASET,
       [](const fs::path&) { return std::string("--out {D}/new --width 0"); },
       2,
       {"--width 0", "positive size"}},
      {"study: pixel noise on camera poses",
       study,
       poses("--methods opencv.park --trials 2 --pixel-sigma 0,5"),
       2,
       {"--pixel-sigma 0,5", "camera poses only", "5 px level", "--pixel-sigma 0",
        "dataset with images"}},
      {"study: 10^8 trials",
       study,
       poses("--trials 100000000 --pixel-sigma 0"),
       2,
       {"100000000 trials", "GB", "give at most"}},
      {"study merge: JSON that is not a run",
       study,
       [](const fs::path& d) {
         Write(d / "x.json", "{\"levels\": 3}");
         return std::string("merge {D}/x.json");
       },
       2,
       {"{D}/x.json"}},
      {"study plot: JSON that is not a run",
       study,
       [](const fs::path& d) {
         Write(d / "x.json", "[1, 2, 3]");
         return std::string("plot {D}/x.json --plot {D}/p.svg");
       },
       2,
       {"{D}/x.json", "is not a study run's JSON"}},
      {"study plot: JSON cut short",
       study,
       [](const fs::path& d) {
         Write(d / "x.json", "{\"levels\": [");
         return std::string("plot {D}/x.json --plot {D}/p.svg");
       },
       2,
       {"{D}/x.json", "is not a study JSON file"}},
      {"make_board: 0.1 mm squares at 50 dpi",
       RWHE_MAKE_BOARD,
       board("--square 0.0001 --dpi 50"),
       2,
       {"squares of 0.1 mm", "dots wide", "at least 10", "larger --square"}},
      {"make_board: 5 mm squares at 50 dpi",
       RWHE_MAKE_BOARD,
       board("--square 0.005 --dpi 50"),
       2,
       {"squares of 5 mm", "--dpi 51 or more"}},
      {"make_board: negative margin", RWHE_MAKE_BOARD, board("--margin -5"), 2, {"--margin -5"}},
      {"make_board: the PNG's path is a folder",
       RWHE_MAKE_BOARD,
       [](const fs::path& d) {
         fs::create_directory(d / "b.png");
         return std::string("--out {D}/b.png");
       },
       2,
       {"--out {D}/b.png", "it is a folder"}},
      {"--frames base=/world",
       cal,
       poses(park + "--ros {D}/h.yaml --frames base=/world"),
       2,
       {"--frames", "base=/world", "cannot start with a '/'", "base=world"}},
      {"--frames tool=link,cam=link",
       cal,
       poses(park + "--ros {D}/h.yaml --frames tool=link,cam=link"),
       2,
       {"--frames", "tool and cam are both 'link'"}},
      {"--frames base=tool0 (the default tool's name)",
       cal,
       poses(park + "--ros {D}/h.yaml --frames base=tool0"),
       2,
       {"base and tool are both 'tool0'"}},
      {"--frames without --ros",
       cal,
       poses(park + "--frames tool=flange"),
       2,
       {"--frames", "give --ros"}},
  };
  RunCases(tools, "catalogue2_tools");

  // What was written: nothing, when one output is refused (calibrate's --ros
  // and --json are not written before a --report that cannot be; study's
  // JSON and CSV not before its --report; make_board's PNG not without its
  // YAML).
  const fs::path dir = rwhe_test::TempDir("catalogue2_written");
  const std::string manifest = rwhe_test::WritePoseOnlyDataset(dir.string(), Scene());
  rwhe_test::ToolRun r = rwhe_test::RunTool(
      cal, "--dataset " + manifest + " --methods opencv.park --json " + (dir / "o.json").string() +
               " --ros " + (dir / "h.yaml").string() + " --report " + manifest);
  CHECK(r.code == 2);
  CHECK(rwhe_test::CountLines(r.err) == 1);
  CHECK_FALSE(fs::exists(dir / "o.json"));
  CHECK_FALSE(fs::exists(dir / "h.yaml"));
  r = rwhe_test::RunTool(study, "--dataset " + manifest +
                                    " --methods opencv.park --trials 2 --json " +
                                    (dir / "s.json").string() + " --report " + manifest);
  CHECK(r.code == 2);
  CHECK_FALSE(fs::exists(dir / "s.json"));
  fs::create_directory(dir / "b.yaml");
  r = rwhe_test::RunTool(RWHE_MAKE_BOARD, "--out " + (dir / "b.png").string());
  CHECK(r.code == 2);
  CHECK_FALSE(fs::exists(dir / "b.png"));
  fs::remove_all(dir);
}
