#include "rwhe/sim/synthetic.h"

#include <cmath>
#include <random>

namespace rwhe {

SceneSpec::SceneSpec() {
  board.type = BoardType::kChessboard;
  board.cols = 9;
  board.rows = 6;
  board.square_size = 0.03;
  tool_from_cam = DefaultToolFromCam();
  base_from_target = DefaultBaseFromTarget();
  camera.K << 1000, 0, 640, 0, 1000, 480, 0, 0, 1;
  camera.width = 1280;
  camera.height = 960;
}

Rigid DefaultToolFromCam() {
  const Mat3 r = RotationFromAxisAngle(Vec3(0.1, -0.2, 1.4));
  return MakeRigid(r, Vec3(0.05, -0.03, 0.09));
}

Rigid DefaultBaseFromTarget() {
  const Mat3 r = RotationFromAxisAngle(Vec3(2.9, 0.3, -0.2));
  return MakeRigid(r, Vec3(0.8, 0.1, 0.05));
}

Rigid TargetFromCamLookAt(const Vec3& eye, const Vec3& target_point, double roll) {
  const Vec3 z = (target_point - eye).normalized();
  Vec3 helper = std::abs(z.y()) < 0.9 ? Vec3(0, 1, 0) : Vec3(1, 0, 0);
  const Vec3 x = helper.cross(z).normalized();
  const Vec3 y = z.cross(x);
  Mat3 r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = z;
  r = r * Eigen::AngleAxisd(roll, Vec3::UnitZ()).toRotationMatrix();
  return MakeRigid(r, eye);
}

namespace {

bool Project(const Camera& cam, const Vec3& p_cam, Vec2* px) {
  if (p_cam.z() <= 1e-6) return false;
  const Vec3 h = cam.K * p_cam;
  *px = h.head<2>() / h.z();
  return px->x() >= 0 && px->y() >= 0 && px->x() < cam.width && px->y() < cam.height;
}

}  // namespace

Problem MakeSyntheticProblem(const SceneSpec& spec) {
  std::mt19937_64 rng(spec.seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const Vec3 centre(0.5 * (spec.board.cols - 1) * spec.board.square_size,
                    0.5 * (spec.board.rows - 1) * spec.board.square_size, 0.0);
  Problem problem;
  problem.camera = spec.camera;
  int attempts = 0;
  while (static_cast<int>(problem.views.size()) < spec.num_views) {
    if (++attempts > 100000) break;  // spec cannot be met; caller checks size
    const double tilt = Rad(spec.max_tilt_deg) * std::sqrt(uni(rng));
    const double azimuth = 2 * kPi * uni(rng);
    const double dist = spec.min_distance + (spec.max_distance - spec.min_distance) * uni(rng);
    // Cameras sit on the -z side of the board (target z points away from them).
    const Vec3 eye = centre + dist * Vec3(std::sin(tilt) * std::cos(azimuth),
                                          std::sin(tilt) * std::sin(azimuth), -std::cos(tilt));
    const Vec3 aim = centre + Vec3(0.3 * (uni(rng) - 0.5), 0.3 * (uni(rng) - 0.5), 0) *
                                  spec.board.square_size * spec.board.cols;
    const double roll = Rad(spec.max_roll_deg) * (2 * uni(rng) - 1);
    const Rigid target_from_cam = TargetFromCamLookAt(eye, aim, roll);
    View v;
    v.cam_from_target = target_from_cam.inverse();
    v.base_from_tool = spec.base_from_target * target_from_cam * spec.tool_from_cam.inverse();
    bool all_inside = true;
    for (int id = 0; id < spec.board.NumCorners(); ++id) {
      const Vec3 p = spec.board.CornerPoint(id);
      Vec2 px;
      if (!Project(spec.camera, v.cam_from_target * p, &px)) {
        all_inside = false;
        break;
      }
      px += spec.pixel_noise * Vec2(gauss(rng), gauss(rng));
      v.corner_ids.push_back(id);
      v.target_points.push_back(p);
      v.pixels.push_back(px);
    }
    if (!all_inside) continue;
    v.name = "synthetic " + std::to_string(problem.views.size() + 1);
    problem.views.push_back(std::move(v));
  }
  return problem;
}

}  // namespace rwhe
