// DetectBoards (detect_views.h): the detection stage of PrepareProblem.
#include "rwhe/detect_views.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <map>
#include <memory>
#include <opencv2/imgcodecs.hpp>

#include "rwhe/cancel.h"
#include "rwhe/image_file.h"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace rwhe {

namespace {

// "10 images: chessboard ... not found; 2 images (03.png, 07.png): ..."
std::string SummariseReasons(const std::vector<DroppedView>& dropped) {
  std::map<std::string, std::vector<std::string>> by_reason;
  std::vector<std::string> order;
  for (const DroppedView& d : dropped) {
    auto& images = by_reason[d.reason];
    if (images.empty()) order.push_back(d.reason);
    images.push_back(d.image);
  }
  std::string out;
  for (const std::string& reason : order) {
    const std::vector<std::string>& images = by_reason[reason];
    out += out.empty() ? "" : "; ";
    out += std::to_string(images.size()) + (images.size() == 1 ? " image" : " images");
    if (images.size() <= 3) {
      out += " (";
      for (size_t i = 0; i < images.size(); ++i) out += (i ? ", " : "") + images[i];
      out += ")";
    }
    out += ": " + reason;
  }
  return out;
}

std::string BoardHint(const BoardSpec& board) {
  return board.Describe() + (board.type == BoardType::kChessboard
                                 ? "; board.inner_corners = [cols, rows] counts INNER corners"
                                 : "");
}

// One image's outcome, computed in parallel and applied in input order.
struct ImageOutcome {
  bool done = false;
  std::string error;  // unreadable or of the wrong size: an InputError, thrown in order
  Detection detection;
  double seconds = 0;
};

ImageOutcome DetectImage(const Dataset& dataset, size_t i, const Detector& detector,
                         const DetectorOptions& detector_options) {
  ImageOutcome o;
  o.done = true;
  const std::string& file = dataset.image_files[i];
  cv::Mat gray;
  try {
    // Size and pixel limit checked from the header before decoding.
    gray = ReadGrayImage(file, dataset.image_width, dataset.image_height, dataset.manifest_path,
                         "replace it or remove it from 'images' in " + dataset.manifest_path +
                             " together with its line in the pose file");
  } catch (const InputError& e) {
    o.error = e.what();
    return o;
  }
  ThrowIfCancelled();  // decoding took a while
  const auto start = std::chrono::steady_clock::now();
  o.detection = detector.Detect(gray, *dataset.board, detector_options);
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return o;
}

}  // namespace

DetectionResult DetectBoards(const Dataset& dataset, const DetectOptions& options) {
  DetectionResult out;
  if (!dataset.HasImages() || !dataset.board) return out;
  const BoardSpec& board = *dataset.board;
  // image_size is required with images; every image is checked against it.
  const std::string misfit = board.CheckFitsImage(dataset.image_width, dataset.image_height);
  if (!misfit.empty()) throw InputError(dataset.manifest_path + ": " + misfit);
  const std::string detector_name =
      ResolveDetectorName(options.detector, board, dataset.manifest_path);
  const std::unique_ptr<Detector> detector = DetectorRegistry().Create(detector_name);
  const size_t n = dataset.NumViews();
  const char* stage = "detecting boards";
  if (options.progress) options.progress(stage, 0, n);
#ifdef _OPENMP
  const int threads = options.threads > 0 ? options.threads : omp_get_num_procs();
#else
  const int threads = 1;
#endif
  std::vector<ImageOutcome> outcomes(n);
  size_t reported = 0;
  std::atomic<bool> board_seen{false};  // DetectorOptions::board_seen
  // Detects images [from, to) in parallel, one detector per thread (the
  // first thread's is `detector`); an exception ends the batch with it.
  const std::atomic<bool>* cancel = CancelFlag();  // passed on to the workers
  const auto detect_batch = [&](size_t from, size_t to) {
    std::exception_ptr failure;
#pragma omp parallel num_threads(threads)
    {
      std::unique_ptr<Detector> own;
#ifdef _OPENMP
      if (omp_get_thread_num() > 0) own = DetectorRegistry().Create(detector_name);
#endif
      const Detector& d = own ? *own : *detector;
#pragma omp for schedule(dynamic, 1)
      for (long i = static_cast<long>(from); i < static_cast<long>(to); ++i) {
        try {
          const CancelScope scope(cancel);
          ThrowIfCancelled();
          DetectorOptions detector_options = options.detector_options;
          detector_options.board_seen = board_seen.load();
          outcomes[i] = DetectImage(dataset, i, d, detector_options);
          if (outcomes[i].detection.found) board_seen = true;
        } catch (...) {
#pragma omp critical(rwhe_detect_failure)
          if (!failure) failure = std::current_exception();
        }
#pragma omp critical(rwhe_detect_progress)
        if (options.progress) options.progress(stage, ++reported, n);
      }
    }
    if (failure) std::rethrow_exception(failure);
  };
  // The first fail_fast_after images first: when none of them shows the
  // board, the rest are not read.
  const size_t first = options.fail_fast_after > 0 ? std::min(n, options.fail_fast_after) : n;
  double miss_seconds = 0;
  for (size_t i = 0; i < n; ++i) {
    if (i == 0) detect_batch(0, first);
    if (i == first) detect_batch(first, n);
    const ImageOutcome& o = outcomes[i];
    if (!o.error.empty()) throw InputError(o.error);
    const Detection& det = o.detection;
    if (det.found && det.pixels.size() >= 4) {
      out.views.push_back(BoardView{i, det.ids, det.pixels, det.target_points});
      continue;
    }
    out.dropped.push_back({dataset.ViewName(i), det.found ? "fewer than 4 corners" : det.reason});
    miss_seconds += o.seconds;
    // The first images all without a board: the board spec is the likely
    // cause. Stop at once when the detector can say what the image shows,
    // or when the misses are slow (a wrong chessboard size costs seconds per
    // image), rather than spending minutes on the rest.
    if (options.fail_fast_after > 0 && out.views.empty() && i + 1 == options.fail_fast_after &&
        i + 1 < n) {
      const cv::Mat gray = cv::imread(dataset.image_files[i], cv::IMREAD_GRAYSCALE);
      const std::string hint = detector->ExplainMiss(gray, board);
      if (!hint.empty() || miss_seconds / (i + 1) > 1.0) {
        const std::string reasons = SummariseReasons(out.dropped);
        const bool hint_told = reasons.find(hint) != std::string::npos;  // by the detector
        throw InputError(
            dataset.manifest_path + ": no board in the first " + std::to_string(i + 1) +
            " images (" + reasons + "); " +
            (hint.empty() || hint_told ? "" : dataset.ViewName(i) + ": " + hint + "; ") +
            "the board spec is the likely cause: check 'board' (" + BoardHint(board) +
            ") and --detector. Stopped early so as not to spend minutes on the rest.");
      }
    }
  }
  if (out.views.size() < options.min_views) {
    throw InputError(dataset.manifest_path + ": the board was found in only " +
                     std::to_string(out.views.size()) + " of " + std::to_string(n) +
                     " images; at least " + std::to_string(options.min_views) +
                     " are needed. The detector said: " + SummariseReasons(out.dropped) +
                     ". Check the board (" + BoardHint(board) + ") and --detector");
  }
  return out;
}

}  // namespace rwhe
