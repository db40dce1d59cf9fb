// The first stage of PrepareProblem (prepare.h): the board's corners found
// in every image (DetectBoards), with the views it was not found in.
//
//   rwhe::DetectionResult det = rwhe::DetectBoards(dataset, options);
//   for (const rwhe::DroppedView& d : det.dropped) std::cerr << d.image << ": " << d.reason;
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "rwhe/dataset.h"
#include "rwhe/detector.h"
#include "rwhe/problem.h"

namespace rwhe {

// Progress of a long stage: `done` of `total` steps of `stage` ("detecting
// boards", "solving"); called with done == 0 when a stage starts and done ==
// total when it ends. May be empty.
using ProgressFn = std::function<void(const std::string& stage, size_t done, size_t total)>;

// One view's board corners as detected, before undistortion.
struct BoardView {
  size_t index = 0;  // into the dataset's views
  std::vector<int> ids;
  std::vector<Vec2> raw_pixels;  // distorted, as detected
  std::vector<Vec3> target_points;
};

struct DroppedView {
  std::string image;
  std::string reason;
};

struct CorrectedView {
  std::string image;
  std::string what;  // e.g. "corner order reversed (flipped detection)"
};

struct DetectionResult {
  std::vector<BoardView> views;      // where the board was found, in dataset order
  std::vector<DroppedView> dropped;  // the others, with the detector's reason
};

// Detects the board in every image of `dataset`. Throws InputError naming
// the file for an unreadable image or one of the wrong size; when the board
// is found in fewer than `min_views` images, with the detectors' reasons
// summarised ("12 images: chessboard with 27x17 inner corners not found");
// and early, after the first `fail_fast_after` images in a row without a
// board, with the detector's hint (Detector::ExplainMiss) when it has one,
// so that a wrong board spec costs seconds, not minutes.
struct DetectOptions {
  std::string detector = "auto";  // registered name, or auto: the one named by board.type
  DetectorOptions detector_options;
  size_t min_views = 3;
  size_t fail_fast_after = 3;  // 0: never
  // Images decoded and detected in parallel (OpenMP; 0: every core), one
  // detector per thread; results in input order, the same for any count.
  int threads = 0;
  ProgressFn progress;  // called from one thread at a time
};
DetectionResult DetectBoards(const Dataset& dataset, const DetectOptions& options);

}  // namespace rwhe
