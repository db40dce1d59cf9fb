// UseKnownCamera and CheckKnownCamera (known_camera.h): a camera the user
// gave, held against the views' reprojection and their own refit.
#include "rwhe/known_camera.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "cv_points.h"
#include "raw_corners.h"
#include "rwhe/errors.h"
#include "text.h"
#include "zhang_fit.h"

namespace rwhe {

CameraCalibration UseKnownCamera(const KnownCamera& known, const std::vector<BoardView>& views) {
  CameraCalibration cal;
  cal.camera = known.camera;
  cal.estimated = false;
  cal.source = known.source;
  cal.notes = known.notes;
  cal.views = static_cast<int>(views.size());
  std::vector<cv::Mat> rvecs, tvecs;
  RawPoses(views, cal.camera, &rvecs, &tvecs);
  cal.rms_px = Rms(CornerErrors(views, cal.camera, rvecs, tvecs));
  // A well-calibrated camera reprojects detected corners to a few tenths of
  // a pixel; a camera of another lens, focus or resolution does not.
  if (!(cal.rms_px <= 1.0)) {
    cal.warnings.push_back("the known camera (" + known.source + ") reprojects the corners with " +
                           FixedText(cal.rms_px, 2) +
                           " px rms through each view's best pose, where a camera calibrated for "
                           "these images gives a few tenths: check that the intrinsics belong to "
                           "this camera, lens and resolution");
  }
  return cal;
}

namespace {

// r_d - r of the radial distortion at the undistorted normalised radius r
// (Camera's model), and its gradient with respect to k1 k2 k3.
double RadialShift(const std::vector<double>& dist, double r, Eigen::Vector3d* grad = nullptr) {
  std::vector<double> radial = dist;  // without p1 p2
  for (size_t k = 2; k < 4 && k < radial.size(); ++k) radial[k] = 0;
  const Camera c = Camera::Make(1, 1, 1, 1, 0, 0, radial);
  const double rd = c.Distort(Vec2(r, 0)).x();
  if (grad) {
    const std::vector<double> d8 = c.Coefficients8();
    const double r2 = r * r;
    const double den = dist.size() > 5 ? 1 + r2 * (d8[5] + r2 * (d8[6] + r2 * d8[7])) : 1.0;
    *grad = Eigen::Vector3d(r * r2, r * r2 * r2, r * r2 * r2 * r2) / den;
  }
  return rd - r;
}

std::string Px(double v) { return FixedText(v, std::abs(v) < 10 ? 2 : 1); }
std::string Sigma(double v) { return FixedText(v, v < 1 ? 2 : 1); }

// The views' own estimate of a given camera: one Zhang fit started from it,
// in its model, and its covariance (fx fy cx cy, then the distortion).
struct Refit {
  Camera camera;
  std::vector<double> covariance;  // n x n row-major; empty: not determined
  bool fitted = false;             // false: the fit failed (camera is the given one)
};

Refit RefitKnownCamera(const std::vector<BoardView>& views, const Camera& given) {
  // One fit, started from the given camera, in its model (the rational one
  // when it has 8 terms, else k1 k2 p1 p2 k3, as CalibrateFromViews):
  // calibrateCamera with CALIB_USE_INTRINSIC_GUESS, linear in the views
  // (FitZhang).
  ZhangModel model;
  model.guess = given;
  model.rational = given.dist.size() > 5;
  ZhangFit fit;
  double rms = kNaN;
  try {
    fit = FitZhang(views, given.width, given.height, model);
    rms = fit.rms_px;
  } catch (const cv::Exception&) {
    rms = kNaN;
  }
  cv::Mat K(fit.K), dist(fit.dist, true);
  if (!std::isfinite(rms)) {
    K = cv::Mat(ToCv(given.K));
    std::vector<double> seed = given.dist;
    seed.resize(model.rational ? 8 : 5, 0.0);
    dist = cv::Mat(seed, true);
  }
  Refit out;
  out.fitted = std::isfinite(rms);
  out.camera = given;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out.camera.K(r, c) = K.at<double>(r, c);
  out.camera.dist.assign(dist.begin<double>(), dist.end<double>());
  if (out.fitted && out.camera.CheckModel().empty()) {
    out.covariance = IntrinsicsCovariance(views, out.camera, fit.rvecs, fit.tvecs);
  }
  return out;
}

// The rule: a quantity contradicts the views when it is both beyond 4 of
// the refit's sigmas and beyond a practical floor (the Gauss-Newton sigma
// sees only the corners' noise, not a detector's bias or the model's
// limits): 1.5% for a focal length, 2% of the image diagonal for the
// principal point, and for the distortion's effect on the image (its
// radial shift of the outermost corner the views saw) 2 px or 0.25% of
// the diagonal.
constexpr double kSigmas = 4.0;

bool Beyond(double given_v, double refit_v, double s, double floor) {
  const double d = std::abs(given_v - refit_v);
  return d > kSigmas * s && d > floor;
}

// The given camera's focal lengths against the refit's; empty when they fit.
std::string FocalFinding(const Camera& given, const Camera& refit, const std::vector<double>& sigma,
                         const std::string& views_give) {
  const bool bad = Beyond(given.fx(), refit.fx(), sigma[0], 0.015 * refit.fx()) ||
                   Beyond(given.fy(), refit.fy(), sigma[1], 0.015 * refit.fy());
  if (!bad) return "";
  const double rel =
      std::max(std::abs(given.fx() / refit.fx() - 1), std::abs(given.fy() / refit.fy() - 1));
  const double z = std::max(std::abs(given.fx() - refit.fx()) / sigma[0],
                            std::abs(given.fy() - refit.fy()) / sigma[1]);
  return "its focal lengths fx " + FixedText(given.fx(), 1) + " fy " + FixedText(given.fy(), 1) +
         " px, " + views_give + "fx " + FixedText(refit.fx(), 1) + " +- " + Sigma(sigma[0]) +
         " fy " + FixedText(refit.fy(), 1) + " +- " + Sigma(sigma[1]) + " px (" +
         FixedText(100 * rel, 1) + "%, " + FixedText(z, 0) + " sigma apart)";
}

// The principal points; empty when they fit.
std::string PrincipalPointFinding(const Camera& given, const Camera& refit,
                                  const std::vector<double>& sigma, const std::string& views_give) {
  const double diag = std::hypot(given.width, given.height);
  const bool bad = Beyond(given.cx(), refit.cx(), sigma[2], 0.02 * diag) ||
                   Beyond(given.cy(), refit.cy(), sigma[3], 0.02 * diag);
  if (!bad) return "";
  return "its principal point (" + FixedText(given.cx(), 1) + ", " + FixedText(given.cy(), 1) +
         ") px, " + views_give + "(" + FixedText(refit.cx(), 1) + " +- " + Sigma(sigma[2]) + ", " +
         FixedText(refit.cy(), 1) + " +- " + Sigma(sigma[3]) + ")";
}

// The distortion at the outermost corner seen (normalised radius through
// the refit), as a radial shift in pixels; its sigma from k1 k2 k3's
// covariance (rows 4, 5, 8). Empty when they fit.
std::string DistortionFinding(const std::vector<BoardView>& views, const Camera& given,
                              const Refit& refit, const std::string& views_give) {
  const Camera& c = refit.camera;
  const size_t n = c.dist.size() + 4;
  double reach = 0;
  for (const BoardView& v : views)
    for (const Vec2& p : v.raw_pixels) {
      Vec3 ray;
      if (c.PixelRay(p, &ray)) reach = std::max(reach, ray.head<2>().norm());
    }
  Eigen::Vector3d grad;
  const double shift_given = given.fx() * RadialShift(given.dist, reach);
  const double shift_refit = c.fx() * RadialShift(c.dist, reach, &grad);
  Eigen::Matrix3d ck;
  const int idx[3] = {4, 5, 8};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) ck(a, b) = refit.covariance[idx[a] * n + idx[b]];
  const double shift_sigma = c.fx() * std::sqrt(std::max(0.0, grad.dot(ck * grad)));
  const double diag = std::hypot(given.width, given.height);
  if (!Beyond(shift_given, shift_refit, shift_sigma, std::max(2.0, 0.0025 * diag))) return "";
  return "its distortion shifts the outermost corners seen (" + FixedText(reach * c.fx(), 0) +
         " px from the principal point) by " + Px(shift_given) + " px, " + views_give +
         Px(shift_refit) + " +- " + Sigma(shift_sigma) + " px";
}

}  // namespace

void CheckKnownCamera(const std::vector<BoardView>& views, bool accept_inconsistent,
                      CameraCalibration* cal) {
  const Camera& given = cal->camera;
  if (views.size() < 3 || given.width <= 0 || given.height <= 0) return;
  const Refit refit = RefitKnownCamera(views, given);
  if (refit.covariance.empty()) {
    cal->notes.push_back(
        "the known camera could not be checked against the views (their refit " +
        std::string(refit.fitted ? "leaves some intrinsics undetermined" : "failed") + ")");
    return;
  }
  const size_t n = refit.camera.dist.size() + 4;
  std::vector<double> sigma;
  for (size_t k = 0; k < n; ++k) sigma.push_back(std::sqrt(refit.covariance[k * n + k]));
  cal->refit = refit.camera;
  cal->refit_stddev = sigma;

  const std::string views_give = "where the " + std::to_string(views.size()) + " views give ";
  std::vector<std::string> found;
  const std::string focal = FocalFinding(given, refit.camera, sigma, views_give);
  if (!focal.empty()) found.push_back(focal);
  const std::string centre = PrincipalPointFinding(given, refit.camera, sigma, views_give);
  if (!centre.empty()) found.push_back(centre);
  // A focal length off already moves the outermost corners: the distortion
  // is judged only with the focal lengths right.
  if (focal.empty()) {
    const std::string distortion = DistortionFinding(views, given, refit, views_give);
    if (!distortion.empty()) found.push_back(distortion);
  }
  if (found.empty()) return;
  std::string what;
  for (size_t i = 0; i < found.size(); ++i) what += (i ? "; and " : "") + found[i];
  const std::string message =
      cal->source + ": the views contradict the known camera: " + what +
      " (Zhang's method refitted to the views, 1-sigma; the limit is " + FixedText(kSigmas, 0) +
      " sigma and 1.5% in f, 2% of the diagonal in the principal point, 2 px in the "
      "distortion): check that the camera file belongs to this camera, lens and resolution, or "
      "remove camera: (or --intrinsics) to let rwhe estimate the intrinsics from the views";
  if (!accept_inconsistent) throw InputError(message);
  cal->warnings.push_back(message + "; going on with the given camera, as asked");
}

}  // namespace rwhe
