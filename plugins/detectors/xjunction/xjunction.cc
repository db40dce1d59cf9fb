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

// From this |u| on, erf(u) is +-1 to double precision (erfc(6) = 2e-17) and
// exp(-u^2) < 3e-16: the profile is flat there.
constexpr double kSaturated = 6.0;

struct ErfGauss {
  double erf;    // erf(u)
  double gauss;  // exp(-u^2): erf'(u) = 2/sqrt(pi) exp(-u^2)
};

// erf(u) from the exp(-u^2) its derivative needs anyway:
//   erf(u) = 1 - exp(-u^2) t P(t),  t = 1 / (1 + 0.3 u),  u >= 0,
// odd in u; P of degree 7, fitted (minimax on [0, 6]) to erfc(u) exp(u^2) / t
// and evaluated by Estrin's scheme (short dependency chains). Within 1e-10 of
// std::erf everywhere, far below the 8-bit data's quantisation (4e-3 of full
// scale); one exp and one division, where std::erf takes up to two exps of
// its own, and none where it saturates.
inline ErfGauss ErfAndGauss(double u) {
  const double a = std::abs(u);
  if (a >= kSaturated) return {std::copysign(1.0, u), 0.0};
  const double gauss = std::exp(-a * a);
  const double t = 1.0 / (1.0 + 0.3 * a), t2 = t * t;
  const double p = (0.18476394396070428 + 0.006928728972960616 * t) +
                   t2 * (0.90017724797170817 - 1.7526847169371782 * t) +
                   t2 * t2 *
                       ((3.1159336826217365 - 2.7964380057329334 * t) +
                        t2 * (1.6587436926823156 - 0.31742457344125918 * t));
  return {std::copysign(1.0 - gauss * t * p, u), gauss};
}

// The samples are taken kBlock at a time: first their Jacobian rows and
// residuals, stored as columns of kBlock values, then the block's share of
// J^T J and J^T r as dot products of those columns.
constexpr int kBlock = 64;

// sum_i a[i] b[i] over one block, as four interleaved partial sums: SIMD
// lanes without reassociation, so the compiler vectorises it as it stands.
double BlockDot(const double* a, const double* b) {
  double s[4] = {0, 0, 0, 0};
  for (int i = 0; i < kBlock; i += 4) {
    for (int q = 0; q < 4; ++q) s[q] += a[i + q] * b[i + q];
  }
  return (s[0] + s[1]) + (s[2] + s[3]);
}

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
  // A block's columns: 0-10 its rows of J, kParams its residuals.
  double block[kParams + 1][kBlock];
  // The upper half of [J r]^T [J r] but for r^T r: J^T J, and J^T r in the
  // last column.
  double h[kParams][kParams + 1] = {};
  const int n = static_cast<int>(samples.size());
  for (int first = 0; first < n; first += kBlock) {
    const int count = std::min(kBlock, n - first);
    for (int i = 0; i < count; ++i) {
      const Sample& p = samples[first + i];
      const double dx = p.x - cx, dy = p.y - cy;
      const double d1 = -s1 * dx + c1 * dy, d2 = -s2 * dx + c2 * dy;
      const ErfGauss f1 = ErfAndGauss(d1 * inv_s), f2 = ErfAndGauss(d2 * inv_s);
      const double e1 = f1.erf, e2 = f2.erf;
      const double a = a0 * (1.0 + hx * dx + hy * dy);  // the contrast at p
      const double r = m + gx * dx + gy * dy + a * e1 * e2 - p.v;
      cost += r * r;
      if (!jtj) continue;
      // d e_k / d d_k = 2/sqrt(pi) exp(-u_k^2) / s.
      const double g1 = kTwoOverSqrtPi * f1.gauss * inv_s;
      const double g2 = kTwoOverSqrtPi * f2.gauss * inv_s;
      const double de1 = a * g1 * e2, de2 = a * e1 * g2;  // d r / d d_k
      const double e12 = e1 * e2;
      block[0][i] = -gx - a0 * hx * e12 + de1 * s1 + de2 * s2;  // d d_k / d cx = s_k
      block[1][i] = -gy - a0 * hy * e12 - de1 * c1 - de2 * c2;  // d d_k / d cy = -c_k
      block[2][i] = de1 * (-c1 * dx - s1 * dy);
      block[3][i] = de2 * (-c2 * dx - s2 * dy);
      block[4][i] = -(de1 * d1 + de2 * d2);  // d d_k/s / d log s = -d_k / s
      block[5][i] = 1.0;
      block[6][i] = (1.0 + hx * dx + hy * dy) * e12;
      block[7][i] = dx;
      block[8][i] = dy;
      block[9][i] = a0 * dx * e12;
      block[10][i] = a0 * dy * e12;
      block[kParams][i] = r;
    }
    if (!jtj) continue;
    for (int k = 0; k <= kParams; ++k) std::fill(block[k] + count, block[k] + kBlock, 0.0);
    for (int k = 0; k < kParams; ++k) {
      for (int l = k; l <= kParams; ++l) h[k][l] += BlockDot(block[k], block[l]);
    }
  }
  if (jtj) {
    for (int k = 0; k < kParams; ++k) {
      for (int l = k; l < kParams; ++l) (*jtj)(k, l) = (*jtj)(l, k) = h[k][l];
      (*jtr)(k) = h[k][kParams];
    }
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
  samples.reserve(static_cast<size_t>((x1 - x0 + 1) * (y1 - y0 + 1)));
  for (int y = y0; y <= y1; ++y) {
    const uchar* row = gray8.ptr<uchar>(y);
    for (int x = x0; x <= x1; ++x) {
      if ((x - start.x) * (x - start.x) + (y - start.y) * (y - start.y) <= radius * radius) {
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
      const Eigen::Vector4d row(
          1.0, ErfAndGauss(-s1 * dx + c1 * dy).erf * ErfAndGauss(-s2 * dx + c2 * dy).erf, dx, dy);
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
    // The Jacobian comes with the candidate (steps are rarely rejected),
    // but for the last step: accepted, it ends the fit.
    const bool last = step.head<2>().norm() < 1e-5;  // px
    MatP candidate_jtj;
    VecP candidate_jtr;
    const double candidate_cost =
        Evaluate(samples, candidate, last ? nullptr : &candidate_jtj, &candidate_jtr);
    if (candidate_cost < cost) {
      theta = candidate;
      converged = last;
      cost = candidate_cost;
      if (!last) {
        jtj = candidate_jtj;
        jtr = candidate_jtr;
      }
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
  // The tone curve: the least mean misfit over every step-th corner. Those
  // corners keep their fits through the chosen curve.
  const int step = std::max(1, n / 12);
  double best_misfit = 1e300;
  std::optional<ToneCurve> best;
  std::vector<XJunctionFit> fits(n), trial(n);
  for (double gamma : {1.0, 1.5, 2.2, 2.8}) {
    const ToneCurve tone = GammaCurve(gamma);
    double misfit = 0;
    int fitted = 0;
    for (int k = 0; k < n; k += step) {
      trial[k] = fit(tone, k);
      if (!trial[k].ok) continue;
      misfit += trial[k].relative_rms * trial[k].relative_rms;
      ++fitted;
    }
    if (fitted > 0 && misfit / fitted < best_misfit) {
      best_misfit = misfit / fitted;
      best = tone;
      std::swap(fits, trial);
    }
  }
  if (!best) return 0;
  cv::parallel_for_(cv::Range(0, n), [&](const cv::Range& range) {
    for (int k = range.start; k < range.end; ++k) {
      if (k % step != 0) fits[k] = fit(*best, k);
    }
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
