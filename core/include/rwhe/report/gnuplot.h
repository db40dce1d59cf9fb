// gnuplot (Debian gnuplot-nox) as the plotting back end of every figure rwhe
// draws: the study's Figure 7 and the calibration report's plots. Scripts are
// piped to one gnuplot process; data go inline as datablocks ($name << EOD).
//
//   const std::string png = rwhe::GnuplotPng("plot sin(x)\n", 800, 400, "the test plot");
#pragma once

#include <functional>
#include <string>

namespace rwhe {

// `text` as a single-quoted gnuplot string (a quote doubled).
std::string GnuplotQuote(const std::string& text);

// A number in a datablock: 9 significant digits (%.9g), NaN when not finite.
std::string GnuplotNumber(double v);

// Runs `script` through gnuplot. Throws InputError naming `what` when gnuplot
// cannot be started or fails (with the hint to install gnuplot-nox and the
// first line gnuplot printed).
void RunGnuplot(const std::string& script, const std::string& what);

// The bytes a plot writes: `draw` is called with the path of `file_name` in
// a temporary folder, which is removed again (also when `draw` throws).
// Throws InputError naming `what` when nothing was written.
std::string PlotBytes(const std::string& file_name,
                      const std::function<void(const std::string& path)>& draw,
                      const std::string& what);

// `body` (everything after the terminal and the output) drawn by the
// pngcairo terminal at width x height pixels; returns the PNG's bytes. The
// file goes through a temporary folder that is removed again.
std::string GnuplotPng(const std::string& body, int width, int height, const std::string& what);

}  // namespace rwhe
