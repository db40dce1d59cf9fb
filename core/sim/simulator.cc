#include "rwhe/sim/simulator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <set>
#include <stdexcept>

#include "rwhe/detector.h"
#include "rwhe/sim/synthetic.h"
#include "sim_text.h"

namespace rwhe {

using sim_text::Fixed;
using sim_text::Num;

namespace {

// Reproducible per-view seeds (SplitMix64 of the run seed and the view).
uint64_t ViewSeed(uint64_t seed, size_t view) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ull * static_cast<uint64_t>(view + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// The occluders' stream, independent of the noise's.
uint64_t OccluderSeed(uint64_t seed, size_t view) {
  return ViewSeed(seed ^ 0x6F63636C75646572ull, view);  // "occluder"
}

// The robot noise's stream, independent of the image noise's and the
// occluders'.
uint64_t RobotNoiseSeed(uint64_t seed, size_t view) {
  return ViewSeed(seed ^ 0x726F626F744E6F69ull, view);  // "robotNoi"
}

// Uniform deviates in [0, 1) straight from the engine's bits (the standard
// fixes mt19937_64's sequence, not uniform_real_distribution's algorithm).
class Uniform {
 public:
  explicit Uniform(uint64_t seed) : rng_(seed) {}
  double Next() { return static_cast<double>(rng_() >> 11) * 0x1.0p-53; }
  double In(double a, double b) { return a + (b - a) * Next(); }

 private:
  std::mt19937_64 rng_;
};

// The pitch of the board's grid: square side, or tag pitch.
double Pitch(const BoardSpec& b) {
  return b.type == BoardType::kAprilTag ? b.TagPitch() : b.square_size;
}

// The make_dataset flags that set a manifest's board field, for messages.
const char* BoardFlags(const std::string& field) {
  static const std::pair<const char*, const char*> flags[] = {
      {"board.inner_corners", "--cols/--rows"},
      {"board.squares", "--cols/--rows"},
      {"board.tags", "--cols/--rows"},
      {"board.square_size", "--square"},
      {"board.marker_size", "--marker"},
      {"board.dictionary", "--dictionary"},
      {"board.family", "--family"},
      {"board.tag_size", "--tag-size"},
      {"board.tag_spacing", "--tag-spacing"},
      {"board.first_id", "--first-id"}};
  for (const auto& [name, flag] : flags) {
    if (field == name) return flag;
  }
  return "--board";
}

// Camera at `eye` looking at `aim` (both in the base frame), image x
// horizontal (perpendicular to the base z axis).
Rigid BaseFromCamLookAt(const Vec3& eye, const Vec3& aim) {
  const Vec3 z = (aim - eye).normalized();
  const Vec3 x = z.cross(Vec3(0, 0, 1)).normalized();
  const Vec3 y = z.cross(x);
  Mat3 r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = z;
  return MakeRigid(r, eye);
}

// Chessboard views are checked the way a user would read them:
// cv::findChessboardCorners, then cornerSubPix with a window of 0.4 of the
// smallest imaged square, compared with the truth in the board's corner order
// (or its reverse for a board that looks the same turned by 180 degrees:
// cols + rows even). Returns the largest error in px, or -1 if not found.
double ChessboardDetectionError(const cv::Mat& gray, const Camera& cam, const BoardSpec& board,
                                const Rigid& cam_from_target) {
  std::vector<cv::Point2f> found;
  if (!cv::findChessboardCorners(gray, cv::Size(board.cols, board.rows), found,
                                 cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE) ||
      static_cast<int>(found.size()) != board.NumCorners()) {
    return -1.0;
  }
  std::vector<Vec2> truth(board.NumCorners());
  for (int id = 0; id < board.NumCorners(); ++id) {
    cam.Project(cam_from_target * board.CornerPoint(id), &truth[id]);
  }
  double side = 1e9;
  for (int id = 0; id < board.NumCorners(); ++id) {
    if ((id + 1) % board.cols != 0) side = std::min(side, (truth[id + 1] - truth[id]).norm());
    if (id + board.cols < board.NumCorners()) {
      side = std::min(side, (truth[id + board.cols] - truth[id]).norm());
    }
  }
  const int half = std::max(2, static_cast<int>(0.4 * side));
  cv::cornerSubPix(gray, found, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-5));
  const bool symmetric = (board.cols + board.rows) % 2 == 0;
  double worst = 0.0, worst_reversed = 0.0;
  const int n = board.NumCorners();
  for (int id = 0; id < n; ++id) {
    const Vec2 f(found[id].x, found[id].y);
    worst = std::max(worst, (f - truth[id]).norm());
    worst_reversed = std::max(worst_reversed, (f - truth[n - 1 - id]).norm());
  }
  return symmetric ? std::min(worst, worst_reversed) : worst;
}

}  // namespace

// ---------------------------------------------------------------------------
// Options

GeneratorOptions::GeneratorOptions() {
  camera = Camera::Make(1024, 768, 900, 900, 512, 384, {-0.15, 0.05, 0.001, -0.0005, 0.0});
  board.type = BoardType::kChessboard;
  board.cols = 9;
  board.rows = 6;
  board.square_size = 0.03;
  render.noise_sigma = 1.5;
  render.blur_sigma = 0.8;
  SetDefaultTruth();
}

void GeneratorOptions::SetDefaultTruth() {
  if (setup == Setup::kEyeInHand) {
    x = DefaultToolFromCam();
    z = DefaultBaseFromTarget();
  } else {
    x = DefaultBaseFromCam();
    z = DefaultToolFromTarget();
  }
}

std::string GeneratorOptions::Check() const {
  // At most 100000: the pose sampler draws 200 candidates per view.
  if (robot_poses.empty() && (views < 1 || views > 100000)) return "--views must be in 1..100000";
  if (robot_poses.size() > 100000) return "--robot-poses: at most 100000 poses";
  for (size_t i = 0; i < robot_poses.size(); ++i) {
    if (!IsRigidMatrix(robot_poses[i].matrix(), 1e-6, nullptr)) {
      return "--robot-poses: pose " + std::to_string(i + 1) + " is not a finite rigid transform";
    }
  }
  if (camera.width < 64 || camera.height < 64) return "--width and --height must be at least 64 px";
  if (const std::string why = camera.Check(); !why.empty()) return "camera: " + why;
  const BoardSpec& b = board;
  // The loader's checks, named by the flags: "--marker (board.marker_size): ...".
  if (const std::string why = b.Check(); !why.empty()) {
    const size_t colon = why.find(": ");
    return std::string(BoardFlags(why.substr(0, colon))) + " (" + why.substr(0, colon) +
           "): " + why.substr(colon + 2);
  }
  // And what only the generator needs.
  switch (b.type) {
    case BoardType::kChessboard:
      if (b.cols == b.rows) {
        return "--cols and --rows must differ: a square chessboard has no unique corner order";
      }
      if (occlusion > 0) {
        return "--occlusion needs a coded board (charuco or apriltag): a chessboard detector "
               "needs every corner, so an occluded chessboard view is lost";
      }
      break;
    case BoardType::kCharuco:
      break;
    case BoardType::kAprilTag: {
      const double min_spacing = MinTagSpacing(b.family, b.tag_size);
      if (b.NumCodes() > 1 && b.tag_spacing < min_spacing - 1e-12) {
        return "--tag-spacing must be at least " + Num(min_spacing) + " m for " + b.family +
               " tags of " + Num(b.tag_size) + " m (the tags' outer bits would overlap)";
      }
      break;
    }
  }
  if (!(occlusion >= 0 && occlusion <= 1)) return "--occlusion is a fraction of the views, 0..1";
  if (const std::string why = robot_noise.Check(); !why.empty()) return "robot noise: " + why;
  if (render.noise_sigma < 0 || render.blur_sigma < 0) {
    return "--noise and --blur must not be negative";
  }
  if (render.supersample < 1 || render.supersample > 64) return "--supersample must be in 1..64";
  if (!(min_distance > 0) || max_distance < min_distance) {
    return "need 0 < --min-distance <= --max-distance (metres)";
  }
  if (max_tilt_deg < 0 || max_tilt_deg >= 80) return "--max-tilt must be in [0, 80) degrees";
  if (max_roll_deg < 0 || max_roll_deg > 180) return "--max-roll must be in [0, 180] degrees";
  if (edge_margin < 0) return "--edge-margin must not be negative";
  if (!(check_tolerance_px > 0)) return "the check tolerance must be positive";
  return "";
}

Rigid DefaultBaseFromCam() {
  // 1.2 m out, 0.5 m to the side and 0.9 m up, looking at the workspace.
  return BaseFromCamLookAt(Vec3(1.2, 0.5, 0.9), Vec3(0.6, 0.05, 0.3));
}

Rigid DefaultToolFromTarget() {
  const Mat3 r = RotationFromAxisAngle(Vec3(0.15, -0.1, 2.0));
  return MakeRigid(r, Vec3(0.06, -0.11, 0.08));
}

Rigid RobotPose(Setup setup, const Rigid& x, const Rigid& z, const Rigid& cam_from_target) {
  if (setup == Setup::kEyeInHand) return z * cam_from_target.inverse() * x.inverse();
  return x * cam_from_target * z.inverse();
}

// ---------------------------------------------------------------------------
// Poses

std::vector<PoseSample> SamplePoses(const GeneratorOptions& o, int count) {
  // The sampler aims at the middle of a chessboard's inner corners and keeps
  // the poses that see all of them (pinhole). For coded boards it gets a
  // stand-in chessboard whose corners span the printed pattern, in a frame
  // shifted so that the two centres meet.
  SceneSpec scene;
  scene.seed = o.seed;
  scene.num_views = count;
  Rigid target_from_standin = Rigid::Identity();
  if (o.board.type == BoardType::kChessboard) {
    scene.board = o.board;
  } else {
    const auto [x0, y0, x1, y1] = PatternExtent(o.board);
    const double p = Pitch(o.board);
    BoardSpec standin;
    standin.type = BoardType::kChessboard;
    standin.square_size = p;
    standin.cols = std::max(2, static_cast<int>(std::ceil((x1 - x0) / p - 1e-9)) + 1);
    standin.rows = std::max(2, static_cast<int>(std::ceil((y1 - y0) / p - 1e-9)) + 1);
    target_from_standin.translation() = Vec3(0.5 * (x0 + x1) - 0.5 * (standin.cols - 1) * p,
                                             0.5 * (y0 + y1) - 0.5 * (standin.rows - 1) * p, 0.0);
    scene.board = standin;
  }
  scene.camera.K = o.camera.K;
  scene.camera.width = o.camera.width;
  scene.camera.height = o.camera.height;
  scene.min_distance = o.min_distance;
  scene.max_distance = o.max_distance;
  scene.max_tilt_deg = o.max_tilt_deg;
  scene.max_roll_deg = o.max_roll_deg;
  if (o.setup == Setup::kEyeInHand) {
    scene.tool_from_cam = o.x;
    scene.base_from_target = o.z * target_from_standin;
  }
  std::vector<PoseSample> out;
  for (const View& v : MakeSyntheticProblem(scene).views) {
    PoseSample s;
    s.cam_from_target = v.cam_from_target * target_from_standin.inverse();
    // Eye-in-hand: the sampler's own robot pose, Z * target_from_cam * inv(X).
    s.base_from_tool = o.setup == Setup::kEyeInHand
                           ? v.base_from_tool
                           : RobotPose(o.setup, o.x, o.z, s.cam_from_target);
    out.push_back(s);
  }
  return out;
}

Rigid CamFromTarget(Setup setup, const Rigid& x, const Rigid& z, const Rigid& base_from_tool) {
  return setup == Setup::kEyeInHand ? x.inverse() * base_from_tool.inverse() * z
                                    : x.inverse() * base_from_tool * z;
}

// ---------------------------------------------------------------------------
// Occlusion

std::vector<int> HiddenCorners(const BoardSpec& board, const std::vector<Vec2>& polygon) {
  std::vector<int> hidden;
  for (int id = 0; id < board.NumCorners(); ++id) {
    const Vec3 p = board.CornerPoint(id);
    if (InsideConvexPolygon(polygon, p.head<2>())) hidden.push_back(id);
  }
  return hidden;
}

Occluder SampleOccluder(const BoardSpec& board, uint64_t seed) {
  Uniform uni(seed);
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;  // the corners' bounding box
  for (int id = 0; id < board.NumCorners(); ++id) {
    const Vec3 p = board.CornerPoint(id);
    x0 = std::min(x0, p.x());
    y0 = std::min(y0, p.y());
    x1 = std::max(x1, p.x());
    y1 = std::max(y1, p.y());
  }
  const double pitch = Pitch(board);
  const double w = x1 - x0 + pitch, h = y1 - y0 + pitch;
  const int n = board.NumCorners();
  Occluder best;
  for (int attempt = 0; attempt < 1000; ++attempt) {
    const Vec2 centre(x0 + uni.Next() * (x1 - x0), y0 + uni.Next() * (y1 - y0));
    const double a = 0.5 * uni.In(0.25, 0.5) * w, b = 0.5 * uni.In(0.25, 0.6) * h;
    const double angle = Rad(uni.In(-60.0, 60.0));
    const Vec2 u(std::cos(angle), std::sin(angle)), v(-std::sin(angle), std::cos(angle));
    Occluder o;
    o.polygon = {centre - a * u - b * v, centre + a * u - b * v, centre + a * u + b * v,
                 centre - a * u + b * v};
    o.grey = std::round(uni.In(60.0, 190.0));
    const double hidden = static_cast<double>(HiddenCorners(board, o.polygon).size()) / n;
    best = o;
    if (hidden >= 0.1 && hidden <= 0.35) break;
  }
  return best;
}

// ---------------------------------------------------------------------------
// Views

namespace {

// The views' candidates in the sampler's order; the first views do not
// depend on how many are asked for, so the result depends on the options
// only. Given robot poses are the candidates themselves, every one a view.
std::vector<PoseSample> Candidates(const GeneratorOptions& o) {
  if (o.robot_poses.empty()) return SamplePoses(o, 200 * o.views);
  std::vector<PoseSample> candidates;
  for (const Rigid& base_from_tool : o.robot_poses) {
    candidates.push_back({CamFromTarget(o.setup, o.x, o.z, base_from_tool), base_from_tool});
  }
  return candidates;
}

// The middle of the board's pattern (target frame): what the progress
// lines' distance is measured to.
Vec3 PatternCentre(const BoardSpec& board) {
  if (board.type == BoardType::kChessboard) {
    return Vec3(0.5 * (board.cols - 1) * board.square_size,
                0.5 * (board.rows - 1) * board.square_size, 0.0);
  }
  const auto [x0, y0, x1, y1] = PatternExtent(board);
  return Vec3(0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.0);
}

// The `index`-th view, at candidate `c`: its noise and occluder drawn from
// the candidate's seeds, the board's corners under the card into `hidden`.
GeneratedView RenderView(const GeneratorOptions& o, const BoardPattern& pattern,
                         const PoseSample& pose, size_t c, size_t index, std::vector<int>* hidden) {
  GeneratedView view;
  view.candidate = c;
  view.cam_from_target = pose.cam_from_target;
  view.base_from_tool = pose.base_from_tool;
  view.reported_base_from_tool = pose.base_from_tool;
  if (!o.robot_noise.IsZero()) {
    NoiseRng rng(RobotNoiseSeed(o.seed, c));
    view.reported_base_from_tool = o.robot_noise.Draw(&rng) * pose.base_from_tool;
  }
  RenderOptions render = o.render;
  render.noise_seed = ViewSeed(o.seed, c);
  render.occluder.clear();
  // Views index * f .. (index + 1) * f crossing an integer are occluded:
  // floor(views * f) of them, spread evenly.
  hidden->clear();
  if (o.occlusion > 0 && std::floor((index + 1) * o.occlusion) > std::floor(index * o.occlusion)) {
    const Occluder occ = SampleOccluder(o.board, OccluderSeed(o.seed, c));
    view.occluder = occ.polygon;
    render.occluder = occ.polygon;
    render.occluder_grey = occ.grey;
    *hidden = HiddenCorners(o.board, occ.polygon);
  }
  view.image = RenderPattern(o.camera, pattern, pose.cam_from_target, render);
  return view;
}

// Reads a chessboard view back (ChessboardDetectionError) into `view`;
// "" when found, else why not.
std::string CheckChessboardView(const GeneratorOptions& o, GeneratedView* view) {
  const double err =
      ChessboardDetectionError(view->image, o.camera, o.board, view->cam_from_target);
  view->detection_error = err;
  view->corners_detected = err < 0 ? 0 : o.board.NumCorners();
  return err < 0 ? "cv::findChessboardCorners did not find the board" : "";
}

// Reads a coded board's view back with the project's detector into `view`,
// counting the corners found under the card (`hidden`) into `hidden_seen`;
// "" when read as it should be, else why not.
std::string CheckCodedView(const GeneratorOptions& o, Detector& detector,
                           const std::vector<int>& hidden, GeneratedView* view, int* hidden_seen) {
  const Detection d = detector.Detect(view->image, o.board, DetectorOptions());
  const std::set<int> hidden_set(hidden.begin(), hidden.end());
  double worst = 0.0;
  for (size_t k = 0; k < d.ids.size(); ++k) {
    Vec2 truth;
    o.camera.Project(view->cam_from_target * o.board.CornerPoint(d.ids[k]), &truth);
    worst = std::max(worst, (d.pixels[k] - truth).norm());
    *hidden_seen += static_cast<int>(hidden_set.count(d.ids[k]));
  }
  view->detection_error = d.found ? worst : -1.0;
  view->corners_detected = static_cast<int>(d.ids.size());
  const int expected = o.board.NumCorners() - static_cast<int>(hidden.size());
  if (!d.found) {
    return std::string("the ") + BoardTypeName(o.board.type) +
           " detector found no board: " + d.reason;
  }
  if (view->occluder.empty() && view->corners_detected != expected) {
    return "only " + std::to_string(view->corners_detected) + " of " + std::to_string(expected) +
           " corners detected";
  }
  return "";
}

// The progress line's note on a checked view: its detection error and, for
// coded boards, the corners found (and found under the card).
std::string CheckNote(const GeneratorOptions& o, const GeneratedView& view, int hidden_seen) {
  std::string note = ", detection max error " + Fixed(view.detection_error, 3) + " px";
  if (o.board.type != BoardType::kChessboard) {
    note += " (" + std::to_string(view.corners_detected) + " of " +
            std::to_string(o.board.NumCorners()) + " corners";
    // An AprilTag whose border is mostly in view still gives the corner
    // under the card's tip (where its sides meet): accurate, so kept.
    if (hidden_seen > 0) note += ", " + std::to_string(hidden_seen) + " of them under the card";
    note += ")";
  }
  return note;
}

// The check of a rendered view: "" when it reads back as it should (the
// note for its progress line into `note`), else why not.
std::string CheckView(const GeneratorOptions& o, Detector* detector, const std::vector<int>& hidden,
                      GeneratedView* view, std::string* note) {
  int hidden_seen = 0;  // detected corners under the occluder
  std::string fail = o.board.type == BoardType::kChessboard
                         ? CheckChessboardView(o, view)
                         : CheckCodedView(o, *detector, hidden, view, &hidden_seen);
  if (fail.empty() && view->detection_error > o.check_tolerance_px) {
    fail = "corners detected " + Num(view->detection_error) + " px from the truth";
  }
  if (fail.empty()) *note = CheckNote(o, *view, hidden_seen);
  return fail;
}

// The progress line of a kept view.
std::string ViewLine(const GeneratedView& view, const Vec3& centre, const std::string& note) {
  const Rigid target_from_cam = view.cam_from_target.inverse();
  const double distance = (target_from_cam.translation() - centre).norm();
  const double tilt = Deg(std::acos(std::abs(target_from_cam.rotation()(2, 2))));
  return view.image_name + ": distance " + Fixed(distance, 3) + " m, tilt " + Fixed(tilt, 1) +
         " deg" + note + "\n";
}

// Why fewer views than `wanted` were made.
std::string ShortfallError(const GeneratedDataset& out, int wanted) {
  return "found only " + std::to_string(out.views.size()) + " of " + std::to_string(wanted) +
         " views that show the whole board (" + std::to_string(out.skipped_visibility) +
         " poses left part of it outside the image, " + std::to_string(out.skipped_detection) +
         " failed detection); widen --min-distance/--max-distance or lower --edge-margin";
}

}  // namespace

GeneratedDataset GenerateDataset(const GeneratorOptions& o, std::ostream* log) {
  if (const std::string why = o.Check(); !why.empty()) throw std::invalid_argument(why);
  GeneratedDataset out;
  const BoardPattern pattern = BoardPattern::Make(o.board, o.render);
  const bool given = !o.robot_poses.empty();
  const std::vector<PoseSample> candidates = Candidates(o);
  const int wanted = given ? static_cast<int>(candidates.size()) : o.views;
  const auto given_error = [&](size_t c, const std::string& why) {
    out.error = "robot pose " + std::to_string(c + 1) + " of " + std::to_string(candidates.size()) +
                ": " + why;
  };
  std::unique_ptr<Detector> detector;
  if (o.check && o.board.type != BoardType::kChessboard) {
    detector = DetectorRegistry().Create(BoardTypeName(o.board.type));
  }
  const Vec3 centre = PatternCentre(o.board);
  std::vector<int> hidden;
  for (size_t c = 0; c < candidates.size(); ++c) {
    if (static_cast<int>(out.views.size()) == wanted) break;
    const PoseSample& pose = candidates[c];
    if (!BoardFullyVisible(o.camera, o.board, pose.cam_from_target, o.edge_margin)) {
      ++out.skipped_visibility;
      if (given) {
        given_error(c, "the camera does not see the whole board at least " + Num(o.edge_margin) +
                           " px inside the image (--edge-margin); move the pose, or check the "
                           "file's --pose-format and units");
        return out;
      }
      continue;
    }
    const size_t index = out.views.size();
    GeneratedView view = RenderView(o, pattern, pose, c, index, &hidden);
    std::string note;
    if (o.check) {
      if (const std::string fail = CheckView(o, detector.get(), hidden, &view, &note);
          !fail.empty()) {
        ++out.skipped_detection;
        if (given) {
          given_error(c, "the rendered view fails the check: " + fail);
          return out;
        }
        if (log) *log << "  skipped a view: " << fail << "\n";
        continue;
      }
    }
    if (!view.occluder.empty()) {
      note += ", occluded (" + std::to_string(hidden.size()) + " corners hidden)";
    }
    char file[32];
    std::snprintf(file, sizeof(file), "im_%02d.png", static_cast<int>(index) + 1);
    view.image_name = file;
    if (log) *log << ViewLine(view, centre, note);
    out.views.push_back(std::move(view));
  }
  if (static_cast<int>(out.views.size()) < wanted) out.error = ShortfallError(out, wanted);
  return out;
}

// ---------------------------------------------------------------------------
// make_dataset's command line

BoardSpec BoardRequest::Make() const {
  BoardSpec b;
  b.type = type;
  switch (type) {
    case BoardType::kChessboard:
      b.cols = cols ? cols : 9;
      b.rows = rows ? rows : 6;
      b.square_size = square > 0 ? square : 0.03;
      break;
    case BoardType::kCharuco:
      b.cols = cols ? cols : 7;
      b.rows = rows ? rows : 5;
      b.square_size = square > 0 ? square : 0.04;
      b.marker_size = marker > 0 ? marker : 0.75 * b.square_size;
      b.dictionary = dictionary;
      break;
    case BoardType::kAprilTag:
      b.cols = cols ? cols : 4;
      b.rows = rows ? rows : 3;
      b.family = family;
      b.tag_size = tag_size > 0 ? tag_size : 0.05;
      b.first_id = first_id;
      b.tag_spacing = tag_spacing;
      if (b.tag_spacing < 0) {
        b.tag_spacing = 0.3 * b.tag_size;
        for (const CodeSet& set : AprilTagFamilies()) {
          if (set.name != b.family) continue;
          const double min_spacing = MinTagSpacing(b.family, b.tag_size);
          if (b.tag_spacing < min_spacing) b.tag_spacing = min_spacing + 0.1 * b.tag_size;
        }
      }
      break;
  }
  return b;
}

std::string CameraRequest::Check() const {
  if (dist.size() != 4 && dist.size() != 5) {
    return "--dist takes 4 or 5 comma-separated numbers: k1,k2,p1,p2[,k3]";
  }
  if (!(fx > 0) || fy < 0) return "--fx (and --fy) must be positive";
  return "";
}

Camera CameraRequest::Make() const {
  std::vector<double> k(5, 0.0);  // k3 = 0 when 4 are given
  for (size_t i = 0; i < dist.size() && i < k.size(); ++i) k[i] = dist[i];
  return Camera::Make(width, height, fx, fy > 0 ? fy : fx, cx >= 0 ? cx : 0.5 * width,
                      cy >= 0 ? cy : 0.5 * height, k);
}

}  // namespace rwhe
