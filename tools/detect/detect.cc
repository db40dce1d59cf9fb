// detect: board detection only. Per image: the corner ids, their sub-pixel
// (raw, distorted) pixels and target-frame points, as the calibration
// pipeline would use them.
//
//   detect --dataset ../shared/datasets/kuka_3/dataset.yaml --json corners.json
//   detect --board board.yaml --overlay out/ --json corners.json a.png b.png
//
// BOARD.yaml holds a `board:` block in the manifest format (datasets/README.md).
// The JSON: {"detector": str, "board": str, "images": [{"image": str,
// "detected": bool, "reason": str, "corners": [{"id": int, "px": [x, y],
// "target": [x, y, z]}]}]}. --overlay writes DIR/<name>_corners.png with the
// corners and their ids drawn (green: usable view, red: not).
//
// Exit 0 when every image was read (a board not found is a result, not an
// error), 2 on bad input with one line on stderr naming the problem.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "rwhe/dataset.h"
#include "rwhe/detector.h"
#include "rwhe/image_file.h"
#include "rwhe/output_file.h"
#include "tool_main.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The image with the detection drawn: a ring and the id at every corner.
cv::Mat Overlay(const cv::Mat& gray, const rwhe::Detection& det) {
  cv::Mat out;
  cv::cvtColor(gray, out, cv::COLOR_GRAY2BGR);
  const double scale = std::max(0.35, std::max(out.cols, out.rows) / 2500.0);
  const int thick = std::max(1, static_cast<int>(std::lround(2 * scale)));
  const int radius = std::max(3, static_cast<int>(std::lround(6 * scale)));
  const cv::Scalar colour = det.found ? cv::Scalar(0, 200, 0) : cv::Scalar(0, 0, 255);
  for (size_t i = 0; i < det.ids.size(); ++i) {
    // Sub-pixel centre: cv::circle takes fixed-point coordinates with `shift` bits.
    const int shift = 4;
    const cv::Point c(static_cast<int>(std::lround(det.pixels[i].x() * (1 << shift))),
                      static_cast<int>(std::lround(det.pixels[i].y() * (1 << shift))));
    cv::circle(out, c, radius << shift, colour, thick, cv::LINE_AA, shift);
    cv::putText(out, std::to_string(det.ids[i]),
                cv::Point(static_cast<int>(det.pixels[i].x()) + radius + 1,
                          static_cast<int>(det.pixels[i].y()) - radius - 1),
                cv::FONT_HERSHEY_SIMPLEX, 0.5 * scale, cv::Scalar(255, 80, 0), thick, cv::LINE_AA);
  }
  const std::string caption =
      det.found ? std::to_string(det.ids.size()) + " corners" : "not found: " + det.reason;
  cv::putText(out, caption, cv::Point(10, static_cast<int>(30 * scale) + 10),
              cv::FONT_HERSHEY_SIMPLEX, 0.9 * scale, colour, thick + 1, cv::LINE_AA);
  return out;
}

struct Flags {
  std::string board_path, dataset_path, detector_arg = "auto", json_path, overlay_dir;
  std::vector<std::string> images;
  bool list = false, use_sb = false;
  std::string tag_refine = "edges", corner_refine = "model";
};

void AddFlags(CLI::App& app, Flags* f) {
  auto* board_opt = app.add_option("--board", f->board_path, "YAML file with a board: block");
  auto* dataset_opt =
      app.add_option("--dataset", f->dataset_path,
                     "dataset manifest: its board, and its images when none are given");
  board_opt->excludes(dataset_opt);
  app.add_option("--detector", f->detector_arg,
                 "detector name, or auto (the one named by board.type)");
  app.add_option("--json", f->json_path, "write the corners as JSON to this file");
  app.add_option("--overlay", f->overlay_dir,
                 "write <name>_corners.png with the corners drawn here");
  app.add_flag("--sb", f->use_sb, "chessboard: use OpenCV's SB detector");
  app.add_option("--tag-refine", f->tag_refine,
                 "apriltag corners: edges (lines through sub-pixel edge points), cornersubpix, "
                 "or none (the library's)")
      ->check(CLI::IsMember({"edges", "cornersubpix", "none"}));
  app.add_option("--corner-refine", f->corner_refine,
                 "chessboard: final sub-pixel step, model (a blurred X-junction fitted to each "
                 "corner, default) or cornersubpix (cv::cornerSubPix alone)")
      ->check(CLI::IsMember({"model", "cornersubpix"}));
  app.add_flag("--list-detectors", f->list, "list the registered detectors and exit");
  app.add_option("images", f->images, "image files");
}

// The board and the images to read (into f->images when none are given):
// the dataset's, or the --board file's. Sets `source` to the file the board
// came from; false (after a message) when there is nothing to read.
bool LoadBoardAndImages(Flags* f, rwhe::BoardSpec* board, std::string* source) {
  if (!f->dataset_path.empty()) {
    const rwhe::Dataset dataset = rwhe::LoadDataset(f->dataset_path);
    if (!dataset.board) {
      throw rwhe::InputError(f->dataset_path +
                             ": a pose-only dataset has no board to detect "
                             "(it gives camera_poses instead of images)");
    }
    *board = *dataset.board;
    if (f->images.empty()) f->images = dataset.image_files;
    rwhe::CheckOutputIsNotInput("--json", f->json_path, rwhe::DatasetInputs(dataset));
    *source = f->dataset_path;
    return true;
  }
  *board = rwhe::LoadBoardFile(f->board_path);
  *source = f->board_path;
  if (f->images.empty()) {
    std::fprintf(stderr, "detect: no images given (detect --board %s IMAGE...)\n",
                 f->board_path.c_str());
    return false;
  }
  return true;
}

rwhe::DetectorOptions DetectorOptionsOf(const Flags& f) {
  rwhe::DetectorOptions options;
  options.chessboard.use_sb = f.use_sb;
  using TagRefinement = rwhe::AprilTagOptions::TagRefinement;
  options.apriltag.tag_refinement = f.tag_refine == "none"           ? TagRefinement::kNone
                                    : f.tag_refine == "cornersubpix" ? TagRefinement::kCornerSubPix
                                                                     : TagRefinement::kEdges;
  options.corner_refinement = f.corner_refine == "model"
                                  ? rwhe::DetectorOptions::CornerRefinement::kModel
                                  : rwhe::DetectorOptions::CornerRefinement::kCornerSubPix;
  return options;
}

// One image's entry of the JSON.
json ImageJson(const std::string& file, const rwhe::Detection& det) {
  json corners = json::array();
  for (size_t i = 0; i < det.ids.size(); ++i) {
    const rwhe::Vec3& t = det.target_points[i];
    corners.push_back({{"id", det.ids[i]},
                       {"px", {det.pixels[i].x(), det.pixels[i].y()}},
                       {"target", {t.x(), t.y(), t.z()}}});
  }
  return {{"image", file}, {"detected", det.found}, {"reason", det.reason}, {"corners", corners}};
}

// Writes <stem>_corners.png (or _corners_2, ... when two images share a
// stem: `taken` holds the names used) into `dir`.
void WriteOverlay(const std::string& dir, const std::string& file, const cv::Mat& gray,
                  const rwhe::Detection& det, std::set<std::string>* taken) {
  std::string stem = fs::path(file).stem().string() + "_corners";
  for (int k = 2; !taken->insert(stem).second; ++k) {
    stem = fs::path(file).stem().string() + "_corners_" + std::to_string(k);
  }
  const fs::path out = fs::path(dir) / (stem + ".png");
  bool ok = false;
  try {
    ok = cv::imwrite(out.string(), Overlay(gray, det));
  } catch (const cv::Exception&) {
  }
  if (!ok) throw rwhe::InputError(out.string() + ": cannot write the overlay image");
}

int Run(int argc, char** argv) {
  // Errors reach the user as one line from here, not as OpenCV's log lines.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
  CLI::App app{"rwhe detect: board corners (ids, sub-pixel pixels, target points) per image"};
  Flags f;
  AddFlags(app, &f);
  if (const int code = rwhe_tools::Parse(app, argc, argv, "detect"); code >= 0) return code;
  if (f.list) {
    for (const std::string& name : rwhe::DetectorRegistry().Names()) {
      std::printf("%s\n", name.c_str());
    }
    return 0;
  }
  if (f.board_path.empty() && f.dataset_path.empty()) {
    std::fprintf(stderr,
                 "detect: give --board BOARD.yaml or --dataset dataset.yaml (see --help)\n");
    return 2;
  }
  if (f.detector_arg != "auto" && !rwhe::DetectorRegistry().Has(f.detector_arg)) {
    rwhe::DetectorRegistry().Create(f.detector_arg);  // throws, listing the known names
  }
  rwhe::CheckOutputPath("--json", f.json_path);
  rwhe::CheckOutputPath("--overlay", f.overlay_dir, rwhe::OutputKind::kFolder);

  rwhe::BoardSpec board;
  std::string source;
  if (!LoadBoardAndImages(&f, &board, &source)) return 2;
  {
    std::vector<std::pair<std::string, std::string>> inputs{{"--board file", f.board_path}};
    for (const std::string& image : f.images) inputs.emplace_back("image", image);
    rwhe::CheckOutputIsNotInput("--json", f.json_path, inputs);
  }
  const std::string detector_name = rwhe::ResolveDetectorName(f.detector_arg, board, source);
  const std::unique_ptr<rwhe::Detector> detector = rwhe::DetectorRegistry().Create(detector_name);
  const rwhe::DetectorOptions options = DetectorOptionsOf(f);

  if (!f.overlay_dir.empty()) {
    std::error_code ec;
    fs::create_directories(f.overlay_dir, ec);
    if (!fs::is_directory(f.overlay_dir)) {
      throw rwhe::InputError(f.overlay_dir + ": cannot create the --overlay folder");
    }
  }

  json results = json::array();
  std::set<std::string> overlay_names;
  for (const std::string& file : f.images) {
    // Folders, devices, cut-short files and the pixel limit checked before decoding.
    const cv::Mat gray = rwhe::ReadGrayImage(file, 0, 0, source, "");
    const rwhe::Detection det = detector->Detect(gray, board, options);
    results.push_back(ImageJson(file, det));
    const std::string name = fs::path(file).filename().string();
    if (det.found) {
      std::printf("%s: %zu corners\n", name.c_str(), det.ids.size());
    } else {
      std::printf("%s: not found: %s\n", name.c_str(), det.reason.c_str());
    }
    if (!f.overlay_dir.empty()) WriteOverlay(f.overlay_dir, file, gray, det, &overlay_names);
  }

  if (!f.json_path.empty()) {
    const json j = {{"detector", detector_name}, {"board", board.Describe()}, {"images", results}};
    rwhe::WriteFileAtomically(f.json_path, j.dump(2) + "\n");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) { return rwhe_tools::Main("detect", Run, argc, argv); }
