#include "xjunction.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <optional>
#include <cmath>
#include <vector>

namespace rwhe {
namespace {

// Parameters: corner (x, y), line angles a1 a2 (line k runs along
// (cos a_k, sin a_k)), log blur, offset m, contrast A, shading gx gy of the
// offset and hx hy of the contrast:
//   v = m + g . d + A (1 + h . d) erf(d1 / s) erf(d2 / s),  d = p - c.
constexpr int kParams = 11;
using VecP = Eigen::Matrix<double, kParams, 1>;
using MatP = Eigen::Matrix<double, kParams, kParams>;

struct Sample {
  double x, y, v;
};

// Sum of squared residuals at theta; with J, also J^T J and J^T r.
double Evaluate(const std::vector<Sample>& samples, const VecP& theta, MatP* jtj, VecP* jtr) {
  const double cx = theta(0), cy = theta(1);
  const double s1 = std::sin(theta(2)), c1 = std::cos(theta(2));
  const double s2 = std::sin(theta(3)), c2 = std::cos(theta(3));
  const double inv_s = std::exp(-theta(4));
  const double m = theta(5), a0 = theta(6), gx = theta(7), gy = theta(8);
  const double hx = theta(9), hy = theta(10);
  constexpr double kTwoOverSqrtPi = 1.1283791670955126;
  double cost = 0;
  // The Jacobian's rows and the residuals, for one product at the end.
  Eigen::Matrix<double, Eigen::Dynamic, kParams> jacobian;
  Eigen::VectorXd residuals;
  if (jtj) {
    jacobian.resize(static_cast<Eigen::Index>(samples.size()), kParams);
    residuals.resize(static_cast<Eigen::Index>(samples.size()));
  }
  Eigen::Index row = 0;
  for (const Sample& p : samples) {
    const double dx = p.x - cx, dy = p.y - cy;
    const double d1 = -s1 * dx + c1 * dy, d2 = -s2 * dx + c2 * dy;
    const double u1 = d1 * inv_s, u2 = d2 * inv_s;
    const double e1 = std::erf(u1), e2 = std::erf(u2);
    const double a = a0 * (1.0 + hx * dx + hy * dy);  // the contrast at p
    const double r = m + gx * dx + gy * dy + a * e1 * e2 - p.v;
    cost += r * r;
    if (!jtj) continue;
    // d e_k / d d_k = 2/sqrt(pi) exp(-u_k^2) / s.
    const double g1 = kTwoOverSqrtPi * std::exp(-u1 * u1) * inv_s;
    const double g2 = kTwoOverSqrtPi * std::exp(-u2 * u2) * inv_s;
    const double de1 = a * g1 * e2, de2 = a * e1 * g2;  // d r / d d_k
    const double e12 = e1 * e2;
    auto j = jacobian.row(row);
    residuals(row++) = r;
    j(0) = -gx - a0 * hx * e12 + de1 * s1 + de2 * s2;  // d d_k / d cx = s_k
    j(1) = -gy - a0 * hy * e12 - de1 * c1 - de2 * c2;  // d d_k / d cy = -c_k
    j(2) = de1 * (-c1 * dx - s1 * dy);
    j(3) = de2 * (-c2 * dx - s2 * dy);
    j(4) = -(de1 * d1 + de2 * d2);  // d d_k/s / d log s = -d_k / s
    j(5) = 1.0;
    j(6) = (1.0 + hx * dx + hy * dy) * e12;
    j(7) = dx;
    j(8) = dy;
    j(9) = a0 * dx * e12;
    j(10) = a0 * dy * e12;
  }
  if (jtj) {
    jtj->noalias() = jacobian.transpose() * jacobian;
    jtr->noalias() = jacobian.transpose() * residuals;
  }
  return cost;
}

}  // namespace

ToneCurve GammaCurve(double gamma) {
  ToneCurve curve;
  for (int v = 0; v < 256; ++v) curve[v] = std::pow(v / 255.0, gamma);
  return curve;
}

XJunctionFit FitXJunction(const cv::Mat& gray8, const ToneCurve& tone, const cv::Point2d& start,
                          const cv::Point2d& dir1, const cv::Point2d& dir2, double radius) {
  XJunctionFit fit;
  CV_Assert(gray8.type() == CV_8UC1);
  const int x0 = static_cast<int>(std::floor(start.x - radius));
  const int x1 = static_cast<int>(std::ceil(start.x + radius));
  const int y0 = static_cast<int>(std::floor(start.y - radius));
  const int y1 = static_cast<int>(std::ceil(start.y + radius));
  if (radius < 2 || x0 < 0 || y0 < 0 || x1 >= gray8.cols || y1 >= gray8.rows) return fit;
  std::vector<Sample> samples;
  for (int y = y0; y <= y1; ++y) {
    const uchar* row = gray8.ptr<uchar>(y);
    for (int x = x0; x <= x1; ++x) {
      if (std::hypot(x - start.x, y - start.y) <= radius) {
        samples.push_back({double(x), double(y), tone[row[x]]});
      }
    }
  }

  // Start: the given corner and lines, blur 1 px, the photometric terms by
  // linear least squares for that geometry.
  VecP theta;
  theta << start.x, start.y, std::atan2(dir1.y, dir1.x), std::atan2(dir2.y, dir2.x), 0.0, 0, 0, 0,
      0, 0, 0;
  {
    Eigen::Matrix4d ata = Eigen::Matrix4d::Zero();
    Eigen::Vector4d atb = Eigen::Vector4d::Zero();
    const double s1 = std::sin(theta(2)), c1 = std::cos(theta(2));
    const double s2 = std::sin(theta(3)), c2 = std::cos(theta(3));
    for (const Sample& p : samples) {
      const double dx = p.x - start.x, dy = p.y - start.y;
      const Eigen::Vector4d row(1.0, std::erf(-s1 * dx + c1 * dy) * std::erf(-s2 * dx + c2 * dy),
                                dx, dy);
      ata += row * row.transpose();
      atb += p.v * row;
    }
    const Eigen::Vector4d photo = ata.ldlt().solve(atb);
    if (!photo.allFinite() || photo(1) == 0) return fit;
    theta.segment<4>(5) = photo;
  }

  // Levenberg-Marquardt on the 11 parameters, analytic Jacobian.
  MatP jtj;
  VecP jtr;
  double cost = Evaluate(samples, theta, &jtj, &jtr);
  double lambda = 1e-3;
  bool converged = false;
  for (fit.iterations = 0; fit.iterations < 50 && !converged; ++fit.iterations) {
    MatP damped = jtj;
    damped.diagonal() *= 1.0 + lambda;
    const VecP step = damped.ldlt().solve(-jtr);
    if (!step.allFinite()) return fit;
    const VecP candidate = theta + step;
    // The Jacobian comes with the candidate: steps are rarely rejected.
    MatP candidate_jtj;
    VecP candidate_jtr;
    const double candidate_cost = Evaluate(samples, candidate, &candidate_jtj, &candidate_jtr);
    if (candidate_cost < cost) {
      theta = candidate;
      converged = step.head<2>().norm() < 1e-5;  // px
      cost = candidate_cost;
      jtj = candidate_jtj;
      jtr = candidate_jtr;
      lambda = std::max(lambda * 0.1, 1e-9);
    } else {
      lambda *= 10;
      converged = lambda > 1e8;  // no descent left: theta is a minimum
    }
  }
  fit.corner = cv::Point2d(theta(0), theta(1));
  fit.blur = std::exp(theta(4));
  fit.contrast = std::abs(theta(6));
  fit.relative_rms = fit.contrast > 0 ? std::sqrt(cost / samples.size()) / fit.contrast : 0;
  // A contrast under a thousandth of full scale (about a grey level) is no
  // junction: on a flat patch the misfit vanishes with the contrast.
  fit.ok = converged && theta.allFinite() && fit.contrast > 1e-3 &&
           std::hypot(theta(0) - start.x, theta(1) - start.y) <= 0.25 * radius &&
           fit.blur > 0.05 && fit.blur < radius && fit.relative_rms < 0.2;
  return fit;
}

int RefineXJunctions(const cv::Mat& gray8, const std::vector<XJunctionStart>& starts,
                     std::vector<cv::Point2f>* corners) {
  CV_Assert(starts.size() == corners->size());
  if (gray8.type() != CV_8UC1) return 0;  // the tone curves are tabulated for 8 bits
  const int n = static_cast<int>(corners->size());
  const auto fit = [&](const ToneCurve& tone, int k) {
    return starts[k].radius > 0 ? FitXJunction(gray8, tone, (*corners)[k], starts[k].dir1,
                                               starts[k].dir2, starts[k].radius)
                                : XJunctionFit();
  };
  const int step = std::max(1, n / 12);
  double best_misfit = 1e300;
  std::optional<ToneCurve> best;
  for (double gamma : {1.0, 1.5, 2.2, 2.8}) {
    const ToneCurve tone = GammaCurve(gamma);
    double misfit = 0;
    int fitted = 0;
    for (int k = 0; k < n; k += step) {
      const XJunctionFit f = fit(tone, k);
      if (!f.ok) continue;
      misfit += f.relative_rms * f.relative_rms;
      ++fitted;
    }
    if (fitted > 0 && misfit / fitted < best_misfit) {
      best_misfit = misfit / fitted;
      best = tone;
    }
  }
  if (!best) return 0;
  std::vector<XJunctionFit> fits(n);
  cv::parallel_for_(cv::Range(0, n), [&](const cv::Range& range) {
    for (int k = range.start; k < range.end; ++k) fits[k] = fit(*best, k);
  });
  int refined = 0;
  for (int k = 0; k < n; ++k) {
    if (!fits[k].ok) continue;
    (*corners)[k] = cv::Point2f(fits[k].corner);
    ++refined;
  }
  return refined;
}

}  // namespace rwhe
