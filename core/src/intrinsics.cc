// The camera stages of PrepareProblem (prepare.h): Zhang's method with its
// uncertainty, a known camera checked against the views, far-corner
// rejection, and per-view PnP.
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <iomanip>
#include <opencv2/calib3d.hpp>
#include <optional>
#include <sstream>

#include "rwhe/prepare.h"
#include "text.h"

namespace rwhe {

namespace {

std::vector<cv::Point3f> ToCv(const std::vector<Vec3>& pts) {
  std::vector<cv::Point3f> out;
  for (const Vec3& p : pts) out.emplace_back(p.x(), p.y(), p.z());
  return out;
}

std::vector<cv::Point2f> ToCv(const std::vector<Vec2>& pts) {
  std::vector<cv::Point2f> out;
  for (const Vec2& p : pts) out.emplace_back(p.x(), p.y());
  return out;
}

cv::Matx33d ToCv(const Mat3& k) {
  cv::Matx33d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = k(r, c);
  return m;
}

// PnP through the full camera (distortion included) on the raw corners.
bool RawPose(const BoardView& bv, const Camera& camera, cv::Mat* rvec, cv::Mat* tvec) {
  const std::vector<cv::Point3f> object = ToCv(bv.target_points);
  const std::vector<cv::Point2f> image = ToCv(bv.raw_pixels);
  if (!cv::solvePnP(object, image, ToCv(camera.K), camera.dist, *rvec, *tvec, false,
                    cv::SOLVEPNP_IPPE)) {
    return false;
  }
  cv::solvePnPRefineLM(object, image, ToCv(camera.K), camera.dist, *rvec, *tvec);
  return cv::checkRange(*rvec) && cv::checkRange(*tvec);
}

// Reprojection error of each corner of each view through `camera` at the
// given poses.
std::vector<std::vector<double>> CornerErrors(const std::vector<BoardView>& views,
                                              const Camera& camera,
                                              const std::vector<cv::Mat>& rvecs,
                                              const std::vector<cv::Mat>& tvecs) {
  std::vector<std::vector<double>> errors(views.size());
  for (size_t v = 0; v < views.size(); ++v) {
    std::vector<cv::Point2f> projected;
    cv::projectPoints(ToCv(views[v].target_points), rvecs[v], tvecs[v], ToCv(camera.K), camera.dist,
                      projected);
    for (size_t k = 0; k < projected.size(); ++k) {
      errors[v].push_back(cv::norm(
          projected[k] - cv::Point2f(views[v].raw_pixels[k].x(), views[v].raw_pixels[k].y())));
    }
  }
  return errors;
}

double Rms(const std::vector<std::vector<double>>& errors) {
  double sum = 0;
  size_t n = 0;
  for (const auto& view : errors)
    for (double e : view) sum += e * e, ++n;
  return n ? std::sqrt(sum / n) : kNaN;
}

// Each view's pose through `camera`; views where PnP fails get a NaN pose
// (their corners then count as far).
void RawPoses(const std::vector<BoardView>& views, const Camera& camera,
              std::vector<cv::Mat>* rvecs, std::vector<cv::Mat>* tvecs) {
  rvecs->assign(views.size(), cv::Mat());
  tvecs->assign(views.size(), cv::Mat());
  for (size_t v = 0; v < views.size(); ++v) {
    cv::Mat r, t;
    if (!RawPose(views[v], camera, &r, &t)) {
      r = cv::Mat(3, 1, CV_64F, cv::Scalar(0));
      t = cv::Mat(3, 1, CV_64F, cv::Scalar(kNaN));
    }
    (*rvecs)[v] = r;
    (*tvecs)[v] = t;
  }
}

// What makes a Zhang estimate weak (CameraCalibration::weaknesses). The
// limits are set so that the study's datasets and the shipped ones pass
// (measured values in the tests) and a few-view or one-tag set does not.
std::vector<std::string> Weaknesses(const CameraCalibration& cal,
                                    const std::vector<BoardView>& views) {
  std::vector<std::string> out;
  const Camera& c = cal.camera;
  const double diag = std::hypot(c.width, c.height);
  if (cal.views < 10) out.push_back("only " + std::to_string(cal.views) + " views");
  const double off = std::hypot(c.cx() - 0.5 * (c.width - 1), c.cy() - 0.5 * (c.height - 1));
  if (off > 0.05 * diag) {
    out.push_back("principal point " + FixedText(off, 0) + " px from the image centre");
  }
  const std::vector<double>& s = cal.stddev;
  if (s.size() >= 9) {
    const double pp_sigma = std::max(s[2], s[3]);
    if (pp_sigma > 0.005 * diag) {
      out.push_back("principal point poorly determined (sigma " + FixedText(pp_sigma, 1) + " px)");
    }
    if (std::max(s[0], s[1]) > 0.01 * c.fx()) {
      out.push_back("focal length poorly determined (sigma " + FixedText(std::max(s[0], s[1]), 1) +
                    " px)");
    }
    // A distortion term the views cannot support: not significant (under two
    // sigmas) yet, at its sigma, moving the outermost corner seen by more
    // than a pixel.
    double reach = 0;  // normalised radius of the outermost corner
    for (const BoardView& v : views)
      for (const Vec2& p : v.raw_pixels)
        reach = std::max(reach, std::hypot((p.x() - c.cx()) / c.fx(), (p.y() - c.cy()) / c.fy()));
    const double r = reach, r2 = r * r;
    const double effect[5] = {r * r2, r * r2 * r2, 2 * r2, 2 * r2, r * r2 * r2 * r2};
    for (int k = 0; k < 5; ++k) {
      const double value = k < static_cast<int>(c.dist.size()) ? c.dist[k] : 0.0;
      const double px = c.fx() * s[4 + k] * effect[k];
      if (std::abs(value) < 2 * s[4 + k] && px > 1.0) {
        out.push_back(IntrinsicNames()[4 + k] + " = " + FixedText(value, 3) + " +- " +
                      FixedText(s[4 + k], 3) +
                      " is not supported by the views (its sigma moves the "
                      "outermost corners by " +
                      FixedText(px, 1) + " px)");
      }
    }
  }
  return out;
}

// The Gauss-Newton covariance of Zhang's fit for the intrinsics (fx fy cx
// cy and the distortion: k1 k2 p1 p2 k3, or the rational model's 8 terms
// when the camera has them), with the views' poses marginalised (Schur
// complement):
//   S = U - sum_i W_i V_i^-1 W_i^T,  Cov = sigma^2 S^-1,
// U, W_i, V_i the intrinsics, cross and pose blocks of J^T J, sigma^2 the
// residual variance. n x n row-major (n = 9 or 12); empty when a block is
// singular.
std::vector<double> IntrinsicsCovariance(const std::vector<BoardView>& views, const Camera& camera,
                                         const std::vector<cv::Mat>& rvecs,
                                         const std::vector<cv::Mat>& tvecs) {
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  std::vector<double> dist = camera.dist;
  dist.resize(dist.size() > 5 ? 8 : 5, 0.0);
  const int n_par = 4 + static_cast<int>(dist.size());
  Eigen::MatrixXd schur = Eigen::MatrixXd::Zero(n_par, n_par);
  double rss = 0;
  size_t residuals = 0;
  for (size_t v = 0; v < views.size(); ++v) {
    std::vector<cv::Point2d> projected;
    cv::Mat jac;  // 2n x (3 rot, 3 t, 2 f, 2 c, 5 or 8 dist)
    std::vector<cv::Point3d> object;
    for (const Vec3& p : views[v].target_points) object.emplace_back(p.x(), p.y(), p.z());
    cv::projectPoints(object, rvecs[v], tvecs[v], ToCv(camera.K), dist, projected, jac);
    const int n = static_cast<int>(projected.size());
    Eigen::MatrixXd jp(2 * n, 6), jc(2 * n, n_par);
    for (int r = 0; r < 2 * n; ++r) {
      for (int c = 0; c < 6; ++c) jp(r, c) = jac.at<double>(r, c);
      for (int c = 0; c < n_par; ++c) jc(r, c) = jac.at<double>(r, 6 + c);
    }
    for (int k = 0; k < n; ++k) {
      rss += std::pow(projected[k].x - views[v].raw_pixels[k].x(), 2) +
             std::pow(projected[k].y - views[v].raw_pixels[k].y(), 2);
    }
    residuals += 2 * n;
    const Mat6 vv = jp.transpose() * jp;
    const Eigen::MatrixXd w = jc.transpose() * jp;
    Eigen::LDLT<Mat6> ldlt(vv);
    if (ldlt.info() != Eigen::Success) return {};
    schur += jc.transpose() * jc - w * ldlt.solve(w.transpose());
  }
  const double dof = static_cast<double>(residuals) - n_par - 6.0 * views.size();
  if (dof <= 0) return {};
  Eigen::FullPivLU<Eigen::MatrixXd> lu(schur);
  if (!lu.isInvertible()) return {};
  const Eigen::MatrixXd cov = (rss / dof) * lu.inverse();
  if (!cov.allFinite()) return {};
  std::vector<double> out(n_par * n_par);
  for (int r = 0; r < n_par; ++r)
    for (int c = 0; c < n_par; ++c) out[r * n_par + c] = cov(r, c);
  return out;
}

// Zhang's refinement as cv::calibrateCamera (OpenCV 4.6) runs it, with the
// normal equations solved through their Schur complement instead of as one
// dense system. OpenCV's Levenberg-Marquardt (CvLevMarq) solves the damped
// normal equations of the intrinsics and every view's pose at once, a
// (6n + 9)^2 matrix by LU: cubic in the views (10 s and +75 MB at 300
// views). The views' poses couple only through the intrinsics, so with
// U the intrinsics' block of J^T J, V_i view i's pose block and W_i their
// cross block, the step is
//   (U - sum_i W_i V_i^-1 W_i^T) d_c = g_c - sum_i W_i V_i^-1 g_i,
//   d_i = V_i^-1 (g_i - W_i^T d_c),
// linear in the views. Everything else is OpenCV's: the start (its
// closed-form K, cv::initCameraMatrix2D, and each view's pose by
// cvFindExtrinsicCameraParams2, which is solvePnP's ITERATIVE method), its
// projection and Jacobian (cv::projectPoints), its damping (the diagonal
// times 1 + 10^l, l from -3, up one per rejected step up to 16, down one per
// iteration) and its stop (30 iterations, or a step below DBL_EPSILON of the
// parameters), so that the result is calibrateCamera's to rounding.
struct ZhangFit {
  cv::Matx33d K;
  std::vector<double> dist;
  std::vector<cv::Mat> rvecs, tvecs;  // 3x1 CV_64F, per view
  double rms_px = kNaN;
};

struct ZhangModel {
  // Start from `guess` (CALIB_USE_INTRINSIC_GUESS) instead of the closed form.
  std::optional<Camera> guess;
  bool rational = false;   // k1 k2 p1 p2 k3 k4 k5 k6 (CALIB_RATIONAL_MODEL)
  bool fix_k2_k3 = false;  // k2 = k3 = 0 (CALIB_FIX_K2 | CALIB_FIX_K3, no guess)
};

class ZhangProblem {
 public:
  ZhangProblem(const std::vector<BoardView>& views, int width, int height, const ZhangModel& model)
      : width_(width), height_(height), model_(model) {
    for (size_t v = 0; v < views.size(); ++v) {
      const BoardView& bv = views[v];
      if (bv.target_points.size() < 4) {
        CV_Error_(cv::Error::StsOutOfRange,
                  ("The number of points in the view #%d is < 4", static_cast<int>(v)));
      }
      // As calibrateCamera reads them: the corners as floats (as they were
      // passed to it), widened to double. (Through float buffers: GCC 12 at
      // -O2 folds a double -> float -> double round trip in registers away.)
      const cv::Mat object32 = cv::Mat(ToCv(bv.target_points), true);
      const cv::Mat image32 = cv::Mat(ToCv(bv.raw_pixels), true);
      cv::Mat object, image;
      object32.convertTo(object, CV_64F);
      image32.convertTo(image, CV_64F);
      objects32_.push_back(object32);
      images32_.push_back(image32);
      objects_.push_back(object);
      images_.push_back(image);
      points_ += object.rows;
    }
    n_dist_ = model.rational ? 8 : 5;
    n_intr_ = 4 + n_dist_;
    for (int j = 0; j < n_intr_; ++j) {
      if (model.fix_k2_k3 && (j == 5 || j == 8)) continue;
      free_.push_back(j);
    }
  }

  // OpenCV's start: the intrinsics (closed form or the guess) and each
  // view's pose through them.
  void Start(Eigen::VectorXd* params) const {
    const int n = static_cast<int>(objects_.size());
    params->setZero(n_intr_ + 6 * n);
    cv::Mat K;
    if (model_.guess) {
      const Camera& g = *model_.guess;
      if (!(g.fx() > 0) || !(g.fy() > 0)) {
        CV_Error(cv::Error::StsOutOfRange, "Focal length (fx and fy) must be positive");
      }
      if (!(g.cx() >= 0 && g.cx() < width_ && g.cy() >= 0 && g.cy() < height_)) {
        CV_Error(cv::Error::StsOutOfRange, "Principal point must be within the image");
      }
      (*params)(0) = g.fx();
      (*params)(1) = g.fy();
      (*params)(2) = g.cx();
      (*params)(3) = g.cy();
      for (int k = 0; k < n_dist_ && k < static_cast<int>(g.dist.size()); ++k) {
        (*params)(4 + k) = g.dist[k];
      }
    } else {
      double mean = 0, sq = 0;
      for (const cv::Mat& o : objects_)
        for (int k = 0; k < o.rows; ++k) mean += o.at<cv::Point3d>(k).z;
      mean /= points_;
      for (const cv::Mat& o : objects_)
        for (int k = 0; k < o.rows; ++k) sq += std::pow(o.at<cv::Point3d>(k).z - mean, 2);
      if (std::abs(mean) > 1e-5 || std::sqrt(sq / points_) > 1e-5) {
        CV_Error(cv::Error::StsBadArg,
                 "For non-planar calibration rigs the initial intrinsic matrix must be specified");
      }
      const cv::Mat k0 =
          cv::initCameraMatrix2D(objects32_, images32_, cv::Size(width_, height_), 0.0);
      (*params)(0) = k0.at<double>(0, 0);
      (*params)(1) = k0.at<double>(1, 1);
      (*params)(2) = k0.at<double>(0, 2);
      (*params)(3) = k0.at<double>(1, 2);
    }
    const cv::Mat k_mat = CameraMatrix(*params);
    const cv::Mat dist = Distortion(*params);
    for (int v = 0; v < n; ++v) {
      cv::Mat r, t;
      cv::solvePnP(objects_[v], images_[v], k_mat, dist, r, t, false, cv::SOLVEPNP_ITERATIVE);
      for (int k = 0; k < 3; ++k) {
        (*params)(n_intr_ + 6 * v + k) = r.at<double>(k);
        (*params)(n_intr_ + 6 * v + 3 + k) = t.at<double>(k);
      }
    }
  }

  // Levenberg-Marquardt from `params` (Start's); returns the sum of squared
  // residuals at the result.
  double Refine(Eigen::VectorXd* params) {
    int lambda_lg10 = -3;
    double err = Evaluate(*params, true);
    for (int iter = 0;;) {
      const Eigen::VectorXd prev = *params;
      const double prev_err = err;
      Step(prev, lambda_lg10, params);
      err = Evaluate(*params, false);
      while (err > prev_err && ++lambda_lg10 <= 16) {
        Step(prev, lambda_lg10, params);
        err = Evaluate(*params, false);
      }
      lambda_lg10 = std::max(lambda_lg10 - 1, -16);
      if (++iter >= 30 || (*params - prev).norm() < DBL_EPSILON * prev.norm()) return err;
      err = Evaluate(*params, true);
    }
  }

  ZhangFit Result(const Eigen::VectorXd& params, double err) const {
    ZhangFit fit;
    fit.K = cv::Matx33d(params(0), 0, params(2), 0, params(1), params(3), 0, 0, 1);
    fit.dist.assign(params.data() + 4, params.data() + n_intr_);
    for (size_t v = 0; v < objects_.size(); ++v) {
      const int at = n_intr_ + 6 * static_cast<int>(v);
      fit.rvecs.push_back((cv::Mat_<double>(3, 1) << params(at), params(at + 1), params(at + 2)));
      fit.tvecs.push_back(
          (cv::Mat_<double>(3, 1) << params(at + 3), params(at + 4), params(at + 5)));
    }
    fit.rms_px = std::sqrt(err / points_);
    return fit;
  }

 private:
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  cv::Mat CameraMatrix(const Eigen::VectorXd& p) const {
    return (cv::Mat_<double>(3, 3) << p(0), 0, p(2), 0, p(1), p(3), 0, 0, 1);
  }
  cv::Mat Distortion(const Eigen::VectorXd& p) const {
    cv::Mat d(n_dist_, 1, CV_64F);
    for (int k = 0; k < n_dist_; ++k) d.at<double>(k) = p(4 + k);
    return d;
  }

  // The squared residuals at `p`; with `jacobian`, the blocks of J^T J and
  // J^T e (the free intrinsics only).
  double Evaluate(const Eigen::VectorXd& p, bool jacobian) {
    const int n = static_cast<int>(objects_.size());
    const int m = static_cast<int>(free_.size());
    const cv::Mat k_mat = CameraMatrix(p), dist = Distortion(p);
    if (jacobian) {
      u_.setZero(m, m);
      gc_.setZero(m);
      w_.resize(n);
      v_.resize(n);
      gp_.resize(n);
    }
    double err = 0;
    cv::Mat projected, jac;
    for (int v = 0; v < n; ++v) {
      const int at = n_intr_ + 6 * v;
      const cv::Mat r = (cv::Mat_<double>(3, 1) << p(at), p(at + 1), p(at + 2));
      const cv::Mat t = (cv::Mat_<double>(3, 1) << p(at + 3), p(at + 4), p(at + 5));
      if (jacobian) {
        cv::projectPoints(objects_[v], r, t, k_mat, dist, projected, jac);
      } else {
        cv::projectPoints(objects_[v], r, t, k_mat, dist, projected);
      }
      const int rows = 2 * objects_[v].rows;
      const Eigen::Map<const Eigen::VectorXd> seen(images_[v].ptr<double>(), rows);
      const Eigen::VectorXd e =
          Eigen::Map<const Eigen::VectorXd>(projected.ptr<double>(), rows) - seen;
      err += e.squaredNorm();
      if (!jacobian) continue;
      // jac: 2n x (3 rotation, 3 translation, fx fy, cx cy, distortion).
      const Eigen::Map<const RowMajor> full(jac.ptr<double>(), rows, jac.cols);
      Eigen::MatrixXd ji(rows, m);
      for (int c = 0; c < m; ++c) ji.col(c) = full.col(6 + free_[c]);
      const Eigen::Matrix<double, Eigen::Dynamic, 6> je = full.leftCols<6>();
      u_.noalias() += ji.transpose() * ji;
      gc_.noalias() += ji.transpose() * e;
      w_[v].noalias() = ji.transpose() * je;
      v_[v].noalias() = je.transpose() * je;
      gp_[v].noalias() = je.transpose() * e;
    }
    return err;
  }

  // params = prev - the damped Gauss-Newton step (OpenCV: the diagonal of
  // J^T J times 1 + 10^lambda_lg10); no step when the system is singular
  // (cv::solve's zero solution).
  void Step(const Eigen::VectorXd& prev, int lambda_lg10, Eigen::VectorXd* params) const {
    const int n = static_cast<int>(objects_.size());
    const double scale = 1.0 + std::exp(lambda_lg10 * std::log(10.0));
    Eigen::MatrixXd s = u_;
    s.diagonal() *= scale;
    Eigen::VectorXd rhs = gc_;
    std::vector<Eigen::PartialPivLU<Mat6>> lu(n);
    bool ok = true;
    for (int v = 0; v < n && ok; ++v) {
      Mat6 vd = v_[v];
      vd.diagonal() *= scale;
      lu[v].compute(vd);
      const double det = lu[v].determinant();
      ok = std::isfinite(det) && det != 0.0;
      if (!ok) break;
      const Eigen::Matrix<double, 6, Eigen::Dynamic> y = lu[v].solve(w_[v].transpose());
      s.noalias() -= w_[v] * y;
      rhs.noalias() -= y.transpose() * gp_[v];
    }
    Eigen::VectorXd dc;
    if (ok) {
      const Eigen::PartialPivLU<Eigen::MatrixXd> lu_s(s);
      const double det = lu_s.determinant();
      ok = std::isfinite(det) && det != 0.0;
      if (ok) dc = lu_s.solve(rhs);
    }
    *params = prev;
    if (!ok || !dc.allFinite()) return;
    for (size_t c = 0; c < free_.size(); ++c) (*params)(free_[c]) -= dc(c);
    for (int v = 0; v < n; ++v) {
      const Vec6 dp = lu[v].solve(gp_[v] - w_[v].transpose() * dc);
      params->segment<6>(n_intr_ + 6 * v) -= dp;
    }
  }

  int width_, height_;
  ZhangModel model_;
  std::vector<cv::Mat> objects32_, images32_;  // per view, CV_32FC3 / CV_32FC2 (n x 1)
  std::vector<cv::Mat> objects_, images_;      // the same in CV_64FC3 / CV_64FC2
  int points_ = 0;
  int n_dist_ = 5, n_intr_ = 9;
  std::vector<int> free_;  // the intrinsics that move, indices into fx .. k6
  Eigen::MatrixXd u_;
  Eigen::VectorXd gc_;
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, 6>> w_;
  std::vector<Mat6> v_;
  std::vector<Vec6> gp_;
};

// The fit of `model` to the views from OpenCV's start.
ZhangFit FitZhang(const std::vector<BoardView>& views, int width, int height,
                  const ZhangModel& model) {
  ZhangProblem problem(views, width, height, model);
  Eigen::VectorXd params;
  problem.Start(&params);
  const double err = problem.Refine(&params);
  return problem.Result(params, err);
}

}  // namespace

const std::vector<std::string>& IntrinsicNames() {
  static const std::vector<std::string> names{"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
  return names;
}

CameraCalibration CalibrateFromViews(const std::vector<BoardView>& views, int width, int height,
                                     const std::string& source_for_errors) {
  CameraCalibration cal;
  cal.views = static_cast<int>(views.size());
  cal.estimated = true;
  cal.source = "Zhang's method over " + std::to_string(views.size()) + " views";
  // calibrateCamera's fit (flags 0: k1 k2 p1 p2 k3), linear in the views
  // (FitZhang). IntrinsicsCovariance below marginalises the poses view by
  // view, where calibrateCamera's stdDeviations would invert the normal
  // matrix of all of them.
  const ZhangFit fit = FitZhang(views, width, height, ZhangModel());
  cal.rms_px = fit.rms_px;
  cal.camera.width = width;
  cal.camera.height = height;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) cal.camera.K(r, c) = fit.K(r, c);
  cal.camera.dist = fit.dist;
  if (!cal.camera.K.allFinite() || !std::isfinite(cal.rms_px)) {
    throw InputError(source_for_errors + ": camera calibration failed (non-finite result)");
  }
  // Views that leave an intrinsic undetermined (one small board, few
  // views) leave the covariance singular: say so, and keep no covariance
  // to propagate.
  cal.covariance = IntrinsicsCovariance(views, cal.camera, fit.rvecs, fit.tvecs);
  for (size_t k = 0; k < 9 && cal.covariance.size() == 81; ++k) {
    cal.stddev.push_back(std::sqrt(cal.covariance[k * 9 + k]));
  }
  if (cal.covariance.empty()) {
    cal.weaknesses.push_back(
        "the views do not determine all the intrinsics (their standard "
        "deviations are undefined)");
  }
  std::vector<std::string> weak = Weaknesses(cal, views);
  cal.weaknesses.insert(cal.weaknesses.begin(), weak.begin(), weak.end());
  if (!cal.weaknesses.empty()) {
    // calibrateCamera with CALIB_FIX_K2 | CALIB_FIX_K3 (and no guess: k2 = k3 = 0).
    ZhangModel reduced_model;
    reduced_model.fix_k2_k3 = true;
    const ZhangFit r = FitZhang(views, width, height, reduced_model);
    Camera reduced = cal.camera;
    for (int i = 0; i < 3; ++i)
      for (int c = 0; c < 3; ++c) reduced.K(i, c) = r.K(i, c);
    reduced.dist = r.dist;
    if (std::isfinite(r.rms_px) && reduced.CheckModel().empty()) cal.reduced = reduced;
  }
  return cal;
}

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

}  // namespace

void CheckKnownCamera(const std::vector<BoardView>& views, bool accept_inconsistent,
                      CameraCalibration* cal) {
  const Camera& given = cal->camera;
  if (views.size() < 3 || given.width <= 0 || given.height <= 0) return;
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
  const std::vector<cv::Mat>& rvecs = fit.rvecs;
  const std::vector<cv::Mat>& tvecs = fit.tvecs;
  cv::Mat K(fit.K), dist(fit.dist, true);
  if (!std::isfinite(rms)) {
    K = cv::Mat(ToCv(given.K));
    std::vector<double> seed = given.dist;
    seed.resize(model.rational ? 8 : 5, 0.0);
    dist = cv::Mat(seed, true);
  }
  Camera refit = given;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) refit.K(r, c) = K.at<double>(r, c);
  refit.dist.assign(dist.begin<double>(), dist.end<double>());
  const std::vector<double> cov = std::isfinite(rms) && refit.CheckModel().empty()
                                      ? IntrinsicsCovariance(views, refit, rvecs, tvecs)
                                      : std::vector<double>();
  if (cov.empty()) {
    cal->notes.push_back(
        "the known camera could not be checked against the views (their refit " +
        std::string(std::isfinite(rms) ? "leaves some intrinsics undetermined" : "failed") + ")");
    return;
  }
  const size_t n = refit.dist.size() + 4;
  std::vector<double> sigma;
  for (size_t k = 0; k < n; ++k) sigma.push_back(std::sqrt(cov[k * n + k]));
  cal->refit = refit;
  cal->refit_stddev = sigma;

  // The rule: a quantity contradicts the views when it is both beyond 4 of
  // the refit's sigmas and beyond a practical floor (the Gauss-Newton sigma
  // sees only the corners' noise, not a detector's bias or the model's
  // limits): 1.5% for a focal length, 2% of the image diagonal for the
  // principal point, and for the distortion's effect on the image (its
  // radial shift of the outermost corner the views saw) 2 px or 0.25% of
  // the diagonal.
  const double kSigmas = 4.0;
  const double diag = std::hypot(given.width, given.height);
  auto beyond = [&](double given_v, double refit_v, double s, double floor) {
    const double d = std::abs(given_v - refit_v);
    return d > kSigmas * s && d > floor;
  };
  const std::string views_give = "where the " + std::to_string(views.size()) + " views give ";
  std::vector<std::string> found;
  const bool f_bad = beyond(given.fx(), refit.fx(), sigma[0], 0.015 * refit.fx()) ||
                     beyond(given.fy(), refit.fy(), sigma[1], 0.015 * refit.fy());
  if (f_bad) {
    const double rel =
        std::max(std::abs(given.fx() / refit.fx() - 1), std::abs(given.fy() / refit.fy() - 1));
    const double z = std::max(std::abs(given.fx() - refit.fx()) / sigma[0],
                              std::abs(given.fy() - refit.fy()) / sigma[1]);
    found.push_back("its focal lengths fx " + FixedText(given.fx(), 1) + " fy " +
                    FixedText(given.fy(), 1) + " px, " + views_give + "fx " +
                    FixedText(refit.fx(), 1) + " +- " + Sigma(sigma[0]) + " fy " +
                    FixedText(refit.fy(), 1) + " +- " + Sigma(sigma[1]) + " px (" +
                    FixedText(100 * rel, 1) + "%, " + FixedText(z, 0) + " sigma apart)");
  }
  const bool c_bad = beyond(given.cx(), refit.cx(), sigma[2], 0.02 * diag) ||
                     beyond(given.cy(), refit.cy(), sigma[3], 0.02 * diag);
  if (c_bad) {
    found.push_back("its principal point (" + FixedText(given.cx(), 1) + ", " +
                    FixedText(given.cy(), 1) + ") px, " + views_give + "(" +
                    FixedText(refit.cx(), 1) + " +- " + Sigma(sigma[2]) + ", " +
                    FixedText(refit.cy(), 1) + " +- " + Sigma(sigma[3]) + ")");
  }
  // The distortion at the outermost corner seen (normalised radius through
  // the refit), as a radial shift in pixels; its sigma from k1 k2 k3's
  // covariance (rows 4, 5, 8).
  double reach = 0;
  for (const BoardView& v : views)
    for (const Vec2& p : v.raw_pixels) {
      Vec3 ray;
      if (refit.PixelRay(p, &ray)) reach = std::max(reach, ray.head<2>().norm());
    }
  Eigen::Vector3d grad;
  const double shift_given = given.fx() * RadialShift(given.dist, reach);
  const double shift_refit = refit.fx() * RadialShift(refit.dist, reach, &grad);
  Eigen::Matrix3d ck;
  const int idx[3] = {4, 5, 8};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) ck(a, b) = cov[idx[a] * n + idx[b]];
  const double shift_sigma = refit.fx() * std::sqrt(std::max(0.0, grad.dot(ck * grad)));
  if (!f_bad && beyond(shift_given, shift_refit, shift_sigma, std::max(2.0, 0.0025 * diag))) {
    found.push_back("its distortion shifts the outermost corners seen (" +
                    FixedText(reach * refit.fx(), 0) + " px from the principal point) by " +
                    Px(shift_given) + " px, " + views_give + Px(shift_refit) + " +- " +
                    Sigma(shift_sigma) + " px");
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

bool RejectFarCorners(const Dataset& dataset, const Camera& camera, std::vector<BoardView>* views,
                      std::vector<DroppedView>* dropped, std::vector<CorrectedView>* corrected) {
  std::vector<cv::Mat> rvecs, tvecs;
  RawPoses(*views, camera, &rvecs, &tvecs);
  const std::vector<std::vector<double>> errors = CornerErrors(*views, camera, rvecs, tvecs);
  std::vector<double> all;
  for (const auto& view : errors)
    for (double e : view)
      if (std::isfinite(e)) all.push_back(e);
  if (all.empty()) return false;
  std::nth_element(all.begin(), all.begin() + all.size() / 2, all.end());
  const double sigma = 1.4826 * all[all.size() / 2] / std::sqrt(2.0);  // per axis
  const double limit_px = std::max(1.0, 10.0 * sigma);
  bool removed = false;
  std::vector<BoardView> kept_views;
  for (size_t v = 0; v < views->size(); ++v) {
    const BoardView& bv = (*views)[v];
    BoardView kept{bv.index, {}, {}, {}};
    double worst = 0;
    for (size_t k = 0; k < errors[v].size(); ++k) {
      if (!(errors[v][k] <= limit_px)) {
        worst = std::max(worst, errors[v][k]);
        continue;
      }
      kept.ids.push_back(bv.ids[k]);
      kept.raw_pixels.push_back(bv.raw_pixels[k]);
      kept.target_points.push_back(bv.target_points[k]);
    }
    if (kept.ids.size() < bv.ids.size()) {
      removed = true;
      std::ostringstream what;
      what << (bv.ids.size() - kept.ids.size()) << " corner(s) rejected: up to " << std::fixed
           << std::setprecision(1) << worst << " px from the calibrated camera's reprojection "
           << "(limit " << std::setprecision(2) << limit_px << " px)";
      if (kept.ids.size() < 4) {
        dropped->push_back({dataset.ViewName(bv.index), what.str() + "; fewer than 4 left"});
        continue;
      }
      corrected->push_back({dataset.ViewName(bv.index), what.str()});
    }
    kept_views.push_back(std::move(kept));
  }
  *views = std::move(kept_views);
  return removed;
}

bool PoseFromPixels(const std::vector<Vec3>& target_points, const std::vector<Vec2>& pixels,
                    const Mat3& K, Rigid* cam_from_target) {
  if (target_points.size() < 4 || target_points.size() != pixels.size()) return false;
  // Copied into cv::Mat buffers, which OpenCV allocates 64-byte aligned:
  // its SIMD loops round differently with the start address of the data, and
  // a std::vector's varies with the heap (and the thread), which moved the
  // study's results between thread counts.
  const cv::Mat object = cv::Mat(ToCv(target_points), true).reshape(3);
  const cv::Mat image = cv::Mat(ToCv(pixels), true).reshape(2);
  cv::Mat rvec, tvec;
  const cv::Mat no_dist;
  if (!cv::solvePnP(object, image, ToCv(K), no_dist, rvec, tvec, false, cv::SOLVEPNP_IPPE)) {
    return false;
  }
  cv::solvePnPRefineLM(object, image, ToCv(K), no_dist, rvec, tvec);
  const Vec3 aa(rvec.at<double>(0), rvec.at<double>(1), rvec.at<double>(2));
  const Vec3 t(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  if (!aa.allFinite() || !t.allFinite()) return false;
  *cam_from_target = MakeRigid(RotationFromAxisAngle(aa), t);
  return true;
}

bool ViewPose(const BoardView& bv, const Camera& camera, View* view) {
  std::vector<cv::Point2f> undist;
  cv::undistortPoints(ToCv(bv.raw_pixels), undist, ToCv(camera.K), camera.dist, cv::noArray(),
                      ToCv(camera.K));
  std::vector<Vec2> pixels;
  for (const cv::Point2f& p : undist) pixels.emplace_back(p.x, p.y);
  if (!PoseFromPixels(bv.target_points, pixels, camera.K, &view->cam_from_target)) return false;
  view->corner_ids = bv.ids;
  view->target_points = bv.target_points;
  view->pixels = pixels;
  view->raw_pixels = bv.raw_pixels;
  return true;
}

BoardView ReverseCornerOrder(const BoardView& bv) {
  BoardView flipped = bv;
  std::reverse(flipped.raw_pixels.begin(), flipped.raw_pixels.end());
  return flipped;
}

Problem WithCamera(const Problem& problem, const Camera& camera) {
  Problem out = problem;
  out.camera = camera;
  for (View& v : out.views) {
    if (v.raw_pixels.empty()) continue;
    std::vector<cv::Point2f> undist;
    cv::undistortPoints(ToCv(v.raw_pixels), undist, ToCv(camera.K), camera.dist, cv::noArray(),
                        ToCv(camera.K));
    for (size_t k = 0; k < undist.size(); ++k) v.pixels[k] = Vec2(undist[k].x, undist[k].y);
  }
  return out;
}

}  // namespace rwhe
