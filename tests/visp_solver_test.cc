// The ViSP solver plugin (plugins/solvers/visp/visp_solver.cc): visp.handeye
// keeps stdout clean, on sound and on degenerate data (ViSP prints its
// failures there). Its results are checked with every classical method in
// opencv_solvers_test.cc, its held-out folds in visp_vvs_test.cc.
#include <fcntl.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <vector>

#include "rwhe/sim/synthetic.h"
#include "rwhe/solver.h"
#include "test_util.h"

using namespace rwhe;

namespace {

using rwhe_test::RunSolver;

// Captures what is written to file descriptor 1 while `fn` runs.
template <typename Fn>
std::string CaptureStdout(Fn fn) {
  const std::string path = rwhe_test::TempDir("stdout") + "/stdout.txt";
  std::cout.flush();
  std::fflush(stdout);
  const int saved = ::dup(STDOUT_FILENO);
  const int file = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  ::dup2(file, STDOUT_FILENO);
  ::close(file);
  fn();
  std::cout.flush();
  std::fflush(stdout);
  ::dup2(saved, STDOUT_FILENO);
  ::close(saved);
  std::ifstream in(path);
  const std::string captured((std::istreambuf_iterator<char>(in)),
                             std::istreambuf_iterator<char>());
  std::filesystem::remove_all(std::filesystem::path(path).parent_path());
  return captured;
}

}  // namespace

TEST_CASE("visp.handeye keeps stdout clean", "[solver]") {
  const Problem good = MakeSyntheticProblem(SceneSpec());
  Problem degenerate = good;  // ViSP prints its failure messages on this one
  degenerate.views.resize(4);
  for (View& v : degenerate.views) v = degenerate.views[0];
  for (const Problem* problem : std::vector<const Problem*>{&good, &degenerate}) {
    Estimate estimate;
    SolverSummary summary;
    const std::string captured =
        CaptureStdout([&] { summary = RunSolver("visp.handeye", *problem, &estimate); });
    INFO(summary.message);
    CHECK(captured.empty());
  }
  // And stdout works again afterwards.
  const std::string after = CaptureStdout([] { std::cout << "still here" << std::flush; });
  CHECK(after == "still here");
}
