#include "rwhe/report/gnuplot.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "rwhe/dataset.h"  // InputError

namespace rwhe {

std::string GnuplotQuote(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) {
    if (c == '\'') quoted += '\'';
    quoted += c;
  }
  return quoted + "'";
}

std::string GnuplotNumber(double v) {
  if (!std::isfinite(v)) return "NaN";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

void RunGnuplot(const std::string& script, const std::string& what) {
  namespace fs = std::filesystem;
  // gnuplot's own messages go to a file, so that only the first line of a
  // failure reaches the error (and nothing reaches the user's terminal).
  char folder[] = "/tmp/rwhe_gnuplot_XXXXXX";
  if (!::mkdtemp(folder)) throw InputError(what + ": cannot create a temporary folder in /tmp");
  const fs::path log = fs::path(folder) / "gnuplot.log";
  const std::string command = "gnuplot 2>" + log.string() + " >&2";
  FILE* pipe = ::popen(command.c_str(), "w");
  if (!pipe) {
    fs::remove_all(folder);
    throw InputError(what + ": cannot run gnuplot (install gnuplot-nox; tools/setup.sh does)");
  }
  std::fwrite(script.data(), 1, script.size(), pipe);
  const int status = ::pclose(pipe);
  std::string first;
  {
    std::ifstream in(log);
    std::string line;
    while (first.empty() && std::getline(in, line)) {
      if (line.find_first_not_of(" \t^") != std::string::npos) first = line;
    }
  }
  std::error_code ec;
  fs::remove_all(folder, ec);
  if (status != 0) {
    throw InputError(what + ": gnuplot failed" + (first.empty() ? "" : " (" + first + ")") +
                     "; is gnuplot-nox installed? tools/setup.sh installs it");
  }
}

std::string PlotBytes(const std::string& file_name,
                      const std::function<void(const std::string& path)>& draw,
                      const std::string& what) {
  namespace fs = std::filesystem;
  char folder[] = "/tmp/rwhe_plot_XXXXXX";
  if (!::mkdtemp(folder)) throw InputError(what + ": cannot create a temporary folder in /tmp");
  std::string bytes;
  try {
    const fs::path path = fs::path(folder) / file_name;
    draw(path.string());
    std::ifstream in(path, std::ios::binary);
    std::ostringstream data;
    data << in.rdbuf();
    bytes = data.str();
  } catch (...) {
    std::error_code ec;
    fs::remove_all(folder, ec);
    throw;
  }
  std::error_code ec;
  fs::remove_all(folder, ec);
  if (bytes.size() < 8) throw InputError(what + ": the plot came out empty");
  return bytes;
}

std::string GnuplotPng(const std::string& body, int width, int height, const std::string& what) {
  return PlotBytes(
      "plot.png",
      [&](const std::string& png) {
        std::ostringstream script;
        script << "set terminal pngcairo size " << width << "," << height
               << " noenhanced font 'sans,10'\nset output " << GnuplotQuote(png) << "\n"
               << body << "\nunset output\n";
        RunGnuplot(script.str(), what);
      },
      what);
}

}  // namespace rwhe
