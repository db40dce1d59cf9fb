// The HTML report of a calibration run (calibrate --report DIR): one
// self-contained report.html with
//   answer          first screen: the verdict (rwhe/verdict.h) with its reason
//                   and what to do next, X with its 1-sigma, the held-out error
//   summary         dataset, setup, views used, the camera, warnings, dropped views
//   methods         every method's metrics, held-out error and error bars, the
//                   recommended one marked (fits 1280 px; per-axis 1-sigma folded)
//   recommendation  X and Z of the recommended method with their 1-sigma, and
//                   the ROS lines of X
//   residuals       per-view reprojection error (in-sample and held out) as bars
//                   (pose-only data: per-view pose residuals of A_i X B_i against Z)
//   views           every used view's image with its detected and reprojected
//                   corners and the error vectors, scaled, with a legend
//   poses           the robot, camera and board poses in 3-D
//   advice          the pose-set advice (rwhe/pose_advice.h)
// Plots are drawn by gnuplot (rwhe/report/gnuplot.h), images by OpenCV.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "rwhe/calibration.h"
#include "rwhe/dataset.h"
#include "rwhe/report/pose_plot.h"  // the poses section's plot (also tools/plan's)

namespace rwhe {

// The ids of the report's sections, in order.
const std::vector<std::string>& CalibrationReportSections();

struct ReportOptions {
  int image_width = 960;          // views reduced to at most this width (pixels)
  int max_views = 200;            // views drawn; the rest are listed
  int threads = 1;                // views drawn in parallel
  std::string flag = "--report";  // how errors name the folder's option
};

// The page. The views and the residuals are those of the recommended
// method, or of the first method with a result when none is recommended.
// Throws InputError when gnuplot is missing or fails.
std::string CalibrationReportHtml(const Dataset& dataset, const Calibration& calibration,
                                  const ReportOptions& options = ReportOptions());

// Writes DIR/report.html (DIR created when missing) and returns its path.
std::string WriteCalibrationReport(const std::string& dir, const Dataset& dataset,
                                   const Calibration& calibration,
                                   const ReportOptions& options = ReportOptions());

}  // namespace rwhe
