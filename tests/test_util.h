// Helpers shared by the tests: where ../shared lives, and skipping when it is
// absent (a user's clone) unless RWHE_REQUIRE_SHARED=1 (CI) makes it an error.
#pragma once

#include <catch2/catch.hpp>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <opencv2/core.hpp>
#include <random>
#include <string>
#include <vector>

#include "rwhe/camera.h"
#include "rwhe/dataset.h"
#include "rwhe/detect_views.h"
#include "rwhe/detector.h"
#include "rwhe/problem.h"
#include "rwhe/sim/synthetic.h"
#include "rwhe/solver.h"

namespace rwhe_test {

// Path of ../shared/datasets/<name>/dataset.yaml, or "" when not present.
std::string SharedDataset(const std::string& name);
// Returns true when the shared datasets are present. When absent: prints a
// skip message and returns false, or fails the test under RWHE_REQUIRE_SHARED=1.
bool RequireShared(const std::string& name);
// A fresh, empty temporary directory for one test. Every one the process
// made is removed when it exits (RWHE_KEEP_TEST_DIRS=1 keeps them, to look
// at what a failing test wrote).
std::string TempDir(const std::string& tag);

// Rotation (rad) and translation (m) error of an estimate against the truth.
double RotationError(const rwhe::Rigid& estimate, const rwhe::Rigid& truth);
double TranslationError(const rwhe::Rigid& estimate, const rwhe::Rigid& truth);
// CHECK_THAT(estimate, RigidNear(truth, 1e-9, 1e-9)): the rotation within
// rot_rad of the truth's (geodesic angle) and the translation within
// trans_m; a failure prints both errors.
class RigidNearMatcher : public Catch::MatcherBase<rwhe::Rigid> {
 public:
  RigidNearMatcher(const rwhe::Rigid& truth, double rot_rad, double trans_m)
      : truth_(truth), rot_rad_(rot_rad), trans_m_(trans_m) {}
  bool match(const rwhe::Rigid& estimate) const override;
  std::string describe() const override;

 private:
  rwhe::Rigid truth_;
  double rot_rad_, trans_m_;
  mutable double rot_ = 0.0, trans_ = 0.0;  // of the last match, for describe()
};
inline RigidNearMatcher RigidNear(const rwhe::Rigid& truth, double rot_rad, double trans_m) {
  return RigidNearMatcher(truth, rot_rad, trans_m);
}
// Runs a registered solver once.
rwhe::SolverSummary RunSolver(const std::string& name, const rwhe::Problem& problem,
                              rwhe::Estimate* estimate,
                              const rwhe::SolverOptions& options = rwhe::SolverOptions());

// The registered solvers less the test.* fixtures some test files register.
std::vector<std::string> ProjectSolvers();

// The boards the generated-data tests use: chessboard 9x6 inner corners of
// 30 mm; ChArUco 7x5 squares of 40 mm, 30 mm markers, DICT_5X5_100;
// AprilTag tag36h11 4x3 tags of 50 mm, 15 mm apart.
rwhe::BoardSpec TestBoard(const std::string& type);

// The problem PrepareProblem builds from a manifest before the consistency
// checks (no view dropped, no intrinsics sensitivity), detected once per
// manifest for the whole test run.
const rwhe::Problem& UncheckedProblem(const std::string& manifest);

// One line of a pose file: the row-major 4x4 matrix, full precision.
std::string PoseLine(const rwhe::Rigid& a_from_b);
// Writes a pose-only dataset (robot.txt, cam.txt, dataset.yaml) of the
// problem's poses into dir; `extra` is appended to the manifest. Returns
// the manifest's path.
std::string WritePoseOnlyDataset(const std::string& dir, const rwhe::Problem& problem,
                                 const std::string& extra = "");
// A 640x480 image dataset of 3 placeholder images (files "x": LoadDataset
// does not decode them), identity robot poses, a 9x6 chessboard of 30 mm,
// with `extra` (e.g. a camera: block) appended to the manifest. Returns the
// manifest's path.
std::string WritePlaceholderImageDataset(const std::string& dir, const std::string& extra);
// The same for an eye-to-hand scene given in the solvers' form (view
// base_from_tool = tool_from_base_i, X = base_from_cam, Z = tool_from_target):
// the robot file gets the robot's own base_from_tool_i, and the manifest the
// ground truth under its eye-to-hand names.
std::string WriteEyeToHandPoseOnlyDataset(const std::string& dir, const rwhe::Problem& problem,
                                          const rwhe::Rigid& base_from_cam,
                                          const rwhe::Rigid& tool_from_target);
// A number with all 17 significant digits, and numbers as a YAML flow list.
std::string Num17(double v);
std::string YamlList(const std::vector<double>& v);
// A 4x4 matrix as a YAML flow sequence of rows.
std::string MatrixYaml(const rwhe::Rigid& t);

// Runs a built tool with the given arguments (a shell command line tail) and
// captures its exit code, standard output and standard error.
struct ToolRun {
  int code = -1;
  std::string out;
  std::string err;
};
ToolRun RunTool(const std::string& binary, const std::string& args);
std::string ReadFile(const std::string& path);
int CountLines(const std::string& text);

}  // namespace rwhe_test

// CHECK_INPUT_ERROR(expr, "part", "another part"): expr throws rwhe::InputError
// whose message contains every part.
#define CHECK_INPUT_ERROR(expr, ...)                                                \
  CHECK_THROWS_MATCHES(expr, ::rwhe::InputError,                                    \
                       Catch::Matchers::Predicate<::rwhe::InputError>(              \
                           [&](const ::rwhe::InputError& e) {                       \
                             const std::string what = e.what();                     \
                             for (const std::string& s : {__VA_ARGS__})             \
                               if (what.find(s) == std::string::npos) return false; \
                             return true;                                           \
                           },                                                       \
                           std::string("error message contains: ") + #__VA_ARGS__))

// ---- Helpers of the test files named after their sources (issue 26 item
// 6), each with the files that share it.
namespace rwhe_test {

// Writes `text` to `path` as it is (binary). Used by board_file_test,
// camera_file_test, dataset_test, image_file_test, known_camera_test,
// pose_format_test and scenarios/parser_hardening_test.
void WriteText(const std::string& path, const std::string& text);

// The camera stage against cv::calibrateCamera on the same corners. Used by
// intrinsics_test (CalibrateFromViews) and known_camera_test (the refit of a
// known camera); board_check_test takes DistortedViews of the pinhole part.
// A 1280x960 camera with 5-term distortion (k1 -0.21, k2 0.09).
rwhe::Camera DistortedCamera();
// n views of a 9x6 board through `camera` (distortion included), corners
// with Gaussian noise of `noise_px`.
std::vector<rwhe::BoardView> DistortedViews(int n, uint64_t seed, const rwhe::Camera& camera,
                                            double noise_px);
struct CvFit {
  rwhe::Camera camera;
  double rms = 0;
};
// cv::calibrateCamera itself (with CALIB_USE_LU), as the camera stage
// called it before; from `guess` when given.
CvFit OpenCvFit(const std::vector<rwhe::BoardView>& views, int width, int height, int flags,
                const rwhe::Camera* guess = nullptr);
// The largest relative difference of fx fy cx cy, and the largest absolute
// one of the distortion terms.
struct CameraDifference {
  double k_rel = 0;
  double dist_abs = 0;
};
CameraDifference CompareCameras(const rwhe::Camera& a, const rwhe::Camera& b);

// holdout_test.cc, outliers_test.cc, recommend_test.cc: a generated scene of
// `views` views (seed `seed`); the scene with pixel noise and every board
// pose from PnP on the noisy pixels, as a real detection gives them; and a
// method's estimate, which must succeed.
rwhe::Problem SeededScene(int views, uint64_t seed);
rwhe::Problem NoisyPnpScene(const rwhe::Problem& clean, double sigma_px, uint64_t trial);
rwhe::Estimate SolveOk(const std::string& method, const rwhe::Problem& p);

// prepare_test.cc, detect_views_test.cc, intrinsics_test.cc,
// known_camera_test.cc: a copy of the shipped datasets/sim_chessboard in a
// fresh temporary folder, its manifest with `edit` applied when given
// (returns the folder); and the shipped sim_chessboard's detections, once
// for the run.
std::filesystem::path CopyShipped(const std::string& tag,
                                  const std::function<std::string(std::string)>& edit = nullptr);
const rwhe::DetectionResult& ShippedDetections();

// motion_check_test.cc, board_check_test.cc, diagnosis_test.cc,
// scenarios/diagnosis_mistakes_test.cc: the manifest of the shipped
// datasets/<name>; a shipped image dataset copied to a temporary folder with
// `from` replaced by `to` in its manifest (once), returning the manifest's
// path; and the message of the InputError PrepareProblem throws on a
// dataset with the default options ("" when none).
std::string Shipped(const std::string& name);
std::string CopyWith(const std::string& name, const std::string& tag, const std::string& from,
                     const std::string& to);
std::string PrepareError(const rwhe::Dataset& d);

// diagnosis_test.cc, consistency_test.cc: a copy of a shipped image dataset
// in the folder dir: the manifest with each `edits` key's line replaced (and
// the images by absolute path), the pose file rewritten by `poses` when
// given; returns the manifest's path. And both few-views rules run as
// PrepareProblem runs them (EnforceConsistency, DropLoopOutliers); returns
// the names of the views dropped.
std::string CopyDataset(const std::string& name, const std::string& dir,
                        const std::map<std::string, std::string>& edits,
                        const std::vector<rwhe::Rigid>* poses = nullptr);
std::vector<std::string> FewViewsDropped(rwhe::Problem p);
// Each of `views` of `clean`, its robot pose shifted 2 cm along each base
// axis in turn, is the one view FewViewsDropped drops (Catch checks).
void CheckShiftedViewDropped(const rwhe::Problem& clean, const std::vector<size_t>& views);

}  // namespace rwhe_test

// ---------------------------------------------------------------------------
// Shared by the test files named after the plugins' sources (issue 26 item 6).
namespace rwhe_test {

// apriltag_detector_test.cc, charuco_detector_test.cc, scenarios/detectors_test.cc:
// a flat board image (pixel centres at integer coordinates) warped through a
// known homography from the board plane (target x, y in metres) to the image.
struct FlatBoard {
  cv::Mat image;
  cv::Matx33d flat_from_target;  // target (x, y, 1) -> flat pixel (centre convention)
};
// The image point of board point p through the homography H.
rwhe::Vec2 Apply(const cv::Matx33d& H, const rwhe::Vec3& p);
struct RenderSpec {
  int width = 1280;
  int height = 960;
  int supersample = 4;       // box filter over n x n samples per pixel
  double blur_sigma = 0.0;   // px, optics
  double noise_sigma = 0.0;  // grey levels
  uint64_t seed = 7;
};
// The flat board seen through image_from_target: warped at `supersample`
// times the resolution, box-filtered down, blurred, noised. A board point P
// then appears at Apply(image_from_target, P).
cv::Mat RenderView(const FlatBoard& flat, const cv::Matx33d& image_from_target,
                   const RenderSpec& spec);
// An AprilTag family's sizes in bits and its number of codes, from the library.
struct FamilyInfo {
  int width_at_border = 0;
  int total_width = 0;
  int ncodes = 0;
};
FamilyInfo Info(const std::string& name);
// AprilTag boards from the library's own tag images, `bits_px` flat pixels
// per tag bit (tag_spacing must be whole bits); TagBoard's bits are 10 mm.
FlatBoard AprilTagFlat(const rwhe::BoardSpec& b, int bits_px);
rwhe::BoardSpec TagBoard(const std::string& family, int cols, int rows, int first_id = 0);
// ChArUco boards (40 mm squares, 30 mm DICT_5X5_100 markers) drawn by OpenCV.
rwhe::BoardSpec CharucoSpec(int cols = 7, int rows = 5);
FlatBoard CharucoFlat(const rwhe::BoardSpec& b, int square_px);
// A camera `distance` in front of the board centre, tilted about a skew axis.
struct Scene {
  rwhe::Mat3 K;
  rwhe::Rigid cam_from_target;
  cv::Matx33d H;  // image_from_target
};
Scene ViewOf(const rwhe::Vec3& board_centre, double distance, double tilt_deg,
             const rwhe::Vec2& shift = rwhe::Vec2(0, 0));
// A detection's corners against their true projection through H.
struct CornerErrors {
  double mean = 0, max = 0;
  rwhe::Vec2 bias = rwhe::Vec2::Zero();  // mean of detected - true
  int n = 0;
};
CornerErrors Errors(const rwhe::Detection& d, const cv::Matx33d& H);
// Runs the named detector on an image.
rwhe::Detection Run(const std::string& detector, const cv::Mat& image, const rwhe::BoardSpec& board,
                    const rwhe::DetectorOptions& options = rwhe::DetectorOptions());

// chessboard_detector_test.cc, charuco_detector_test.cc, apriltag_detector_test.cc
// (ExplainMiss): the shipped datasets' folder, an image read as gray (it must
// exist), and a substring test.
extern const std::string kDatasets;
cv::Mat Read(const std::string& file);
bool Contains(const std::string& text, const std::string& part);

// opencv_solvers_test.cc, hand_eye_closed_forms_test.cc: runs a registered
// solver that must succeed, and returns its X.
rwhe::Rigid SolveToolFromCam(const std::string& name, const rwhe::Problem& problem);

// ceres_solvers_test.cc, ceres_uncertainty_test.cc, ceres_rz_test.cc,
// ceres_rp1_ml_test.cc: every ceres.* method, the registry contract's start
// (the scene's truth perturbed by 10 deg and 50 mm), solver options from a
// start, and RunSolver in the argument order of these files.
extern const std::vector<std::string> kAllCeres;
rwhe::Estimate PerturbedStart(const rwhe::SceneSpec& spec);
rwhe::SolverOptions WithStart(const rwhe::Estimate& start);
rwhe::SolverSummary Run(const std::string& name, const rwhe::SolverOptions& options,
                        const rwhe::Problem& problem, rwhe::Estimate* estimate);
// ceres_costs_test.cc, ceres_uncertainty_test.cc, ceres_rz_test.cc: the Ceres
// solvers' parameter blocks at X and Z (Eigen quaternion order x, y, z, w),
// and a copy of a problem with Gaussian pixel noise of sigma px.
struct CeresPoint {
  double q_x[4], t_x[3], q_z[4], t_z[3];
  explicit CeresPoint(const rwhe::Rigid& x, const rwhe::Rigid& z);
  static void Write(const rwhe::Rigid& r, double* q, double* t);
};
rwhe::Problem WithPixelNoise(const rwhe::Problem& exact, double sigma, std::mt19937_64* rng);

}  // namespace rwhe_test
