// rwhe/report/gnuplot.h: gnuplot run for a PNG, and its failure named.
#include "rwhe/report/gnuplot.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>
#include <string>

#include "rwhe/output_file.h"
#include "test_util.h"

TEST_CASE("report: gnuplot draws a PNG and names what failed", "[report]") {
  const std::string png = rwhe::GnuplotPng("plot sin(x)\n", 320, 200, "the test plot");
  REQUIRE(png.size() > 100);
  CHECK(png.substr(1, 3) == "PNG");
  CHECK_INPUT_ERROR(rwhe::GnuplotPng("plot $nosuchblock\n", 320, 200, "the test plot"),
                    "the test plot: gnuplot failed");
}

TEST_CASE("gnuplot: strings quoted, numbers to 9 digits, NaN for what is not finite", "[report]") {
  CHECK(rwhe::GnuplotQuote("kuka_1") == "'kuka_1'");
  CHECK(rwhe::GnuplotQuote("the robot's poses") == "'the robot''s poses'");
  CHECK(rwhe::GnuplotNumber(1.0 / 3.0) == "0.333333333");
  CHECK(rwhe::GnuplotNumber(-2.5e-12) == "-2.5e-12");
  CHECK(rwhe::GnuplotNumber(std::numeric_limits<double>::infinity()) == "NaN");
  CHECK(rwhe::GnuplotNumber(std::nan("")) == "NaN");
}

TEST_CASE("gnuplot: PlotBytes returns what the drawing wrote and names a plot that wrote nothing",
          "[report]") {
  std::string folder;
  const std::string bytes = rwhe::PlotBytes(
      "out.bin",
      [&](const std::string& path) {
        folder = std::filesystem::path(path).parent_path().string();
        rwhe::WriteFileAtomically(path, std::string("\x89PNG\x00\x01\x02\x03\x04", 9));
      },
      "the bytes plot");
  CHECK(bytes == std::string("\x89PNG\x00\x01\x02\x03\x04", 9));
  CHECK_FALSE(std::filesystem::exists(folder));  // the temporary folder is gone
  CHECK_INPUT_ERROR(rwhe::PlotBytes(
                        "out.bin", [](const std::string&) {}, "the empty plot"),
                    "the empty plot", "came out empty");
  CHECK_THROWS_AS(rwhe::PlotBytes(
                      "out.bin", [](const std::string&) { throw std::runtime_error("inside"); },
                      "the throwing plot"),
                  std::runtime_error);
}
