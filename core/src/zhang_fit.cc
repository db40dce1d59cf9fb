// FitZhang and IntrinsicsCovariance (zhang_fit.h).
#include "zhang_fit.h"

#include <Eigen/Dense>
#include <cfloat>
#include <cmath>
#include <opencv2/calib3d.hpp>

#include "cv_points.h"

namespace rwhe {

namespace {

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

}  // namespace

ZhangFit FitZhang(const std::vector<BoardView>& views, int width, int height,
                  const ZhangModel& model) {
  ZhangProblem problem(views, width, height, model);
  Eigen::VectorXd params;
  problem.Start(&params);
  const double err = problem.Refine(&params);
  return problem.Result(params, err);
}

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

}  // namespace rwhe
