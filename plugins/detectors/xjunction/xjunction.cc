#include "xjunction.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <opencv2/core/utility.hpp>
#include <optional>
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

// The disc's pixels, structure of arrays: x and y relative to the
// reference pixel (the start rounded), small integers and so exact in
// float, and the values through the tone curve; padded with zero pixels
// to a multiple of kLanes.
constexpr int kLanes = 16;
struct Disc {
  int n = 0;       // pixels
  int padded = 0;  // n rounded up to a multiple of kLanes
  std::vector<float> x, y, v;
};

// The model at one theta in the kernel's float terms: the corner relative
// to the reference pixel, the lines' sines and cosines, 1 / s.
struct Model {
  float cx, cy, s1, c1, s2, c2, inv_s, m, a0, gx, gy, hx, hy;
};

// The kernel's passes: [J r]^T [J r] (J^T J, J^T r and the cost r^T r);
// [J r]^T r alone (J^T r and the cost); the start's linear least squares,
// [1 e1e2 dx dy v]^T [1 e1e2 dx dy v] at the model's geometry.
enum class Pass { kNormal, kGradient, kPhotometric };
constexpr int kColumns = kParams + 1;

// The samples are taken kBlock at a time: first their Jacobian rows and
// residuals, stored as columns of kBlock floats, then the block's share of
// the products as dot products of those columns, into kLanes partial sums
// per product (float; added up in double at the end). Every loop is
// branch-free over plain arrays, so the compiler vectorises it as it stands.
constexpr int kBlock = 256;

// sums[q] += sum_j a[j kLanes + q] b[j kLanes + q] over len (a multiple of
// kLanes) values, or = for the first block: SIMD lanes without
// reassociation.
inline void AccumulateDot(const float* a, const float* b, int len, bool first, float* sums) {
  float s[kLanes];
  for (int q = 0; q < kLanes; ++q) s[q] = first ? 0.0f : sums[q];
  for (int i = 0; i < len; i += kLanes) {
    for (int q = 0; q < kLanes; ++q) s[q] += a[i + q] * b[i + q];
  }
  for (int q = 0; q < kLanes; ++q) sums[q] = s[q];
}

// erf(u) from the exp(-u^2) its derivative needs anyway:
//   erf(u) = 1 - exp(-u^2) t P(t),  t = 1 / (1 + 0.3 u),  u >= 0,
// odd in u; P of degree 7, fitted (minimax on [0, 6]) to erfc(u) exp(u^2) / t
// and evaluated by Estrin's scheme. Within 1e-10 of std::erf in exact
// arithmetic; in float within a few 1e-7, far below the 8-bit data's
// quantisation (4e-3 of full scale). |u| is clamped at 9, where erf is 1 and
// exp(-u^2) 7e-36 in float (still a normal number, so no branch is needed).
// exp by 2^k exp(r), |r| <= ln 2 / 2, r's series to degree 6 (relative error
// 1.2e-7).
inline void ErfAndGauss(float u, float* erf, float* gauss) {
  const float a = std::min(std::abs(u), 9.0f);
  const float x = -a * a;  // in [-81, 0]
  constexpr float kLog2e = 1.44269504f, kLn2Hi = 0.693145752f, kLn2Lo = 1.42860677e-06f;
  constexpr float kRound = 12582912.0f;  // 1.5 * 2^23: adding it rounds to an integer
  const float k = (x * kLog2e + kRound) - kRound;
  const float r = (x - k * kLn2Hi) - k * kLn2Lo;
  const float r2 = r * r;
  const float series =
      (1.0f + r) +
      r2 * ((0.5f + r * (1.0f / 6)) + r2 * ((1.0f / 24 + r * (1.0f / 120)) + r2 * (1.0f / 720)));
  const std::int32_t bits = (static_cast<std::int32_t>(k) + 127) << 23;
  float scale;
  std::memcpy(&scale, &bits, sizeof scale);
  const float g = scale * series;
  const float t = 1.0f / (1.0f + 0.3f * a), t2 = t * t;
  const float p =
      (0.184763944f + 0.00692872897f * t) + t2 * (0.900177248f - 1.75268472f * t) +
      t2 * t2 * ((3.11593368f - 2.79643801f * t) + t2 * (1.65874369f - 0.317424573f * t));
  const float e = 1.0f - g * t * p;
  *erf = std::copysign(e, u);
  *gauss = g;
}

// One pass over the disc's pixels (see Pass). out: the upper triangle of
// the pass's product matrix, row-major (kColumns x kColumns for kNormal,
// of which kGradient fills the last column; 5 x 5 for kPhotometric).
// Cloned for x86-64-v3 (AVX2, FMA) where the compiler can, the clone
// picked at load time: 8 float lanes instead of SSE2's 4 (on kuka_1 the
// fits take 0.45x the time of the SSE2 code).
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
__attribute__((target_clones("arch=x86-64-v3", "default")))
#endif
void Kernel(Pass pass, const Model& p, const Disc& disc, double* out) {
  constexpr float kTwoOverSqrtPi = 1.12837917f;
  alignas(64) float col[kColumns][kBlock];
  const int columns = pass == Pass::kPhotometric ? 5 : kColumns;
  // The partial sums of the products k <= l, in that order.
  alignas(64) float sums[kColumns * (kColumns + 1) / 2][kLanes];
  const int padded = disc.padded;
  const float* __restrict xs = disc.x.data();
  const float* __restrict ys = disc.y.data();
  const float* __restrict vs = disc.v.data();
  for (int first = 0; first < padded; first += kBlock) {
    const int len = std::min(kBlock, padded - first);
    const float* __restrict x = xs + first;
    const float* __restrict y = ys + first;
    const float* __restrict v = vs + first;
    if (pass == Pass::kPhotometric) {
      for (int i = 0; i < len; ++i) {
        const float dx = x[i] - p.cx, dy = y[i] - p.cy;
        float e1, e2, g1, g2;
        ErfAndGauss((-p.s1 * dx + p.c1 * dy) * p.inv_s, &e1, &g1);
        ErfAndGauss((-p.s2 * dx + p.c2 * dy) * p.inv_s, &e2, &g2);
        col[0][i] = 1.0f;
        col[1][i] = e1 * e2;
        col[2][i] = dx;
        col[3][i] = dy;
        col[4][i] = v[i];
      }
    } else {
      for (int i = 0; i < len; ++i) {
        const float dx = x[i] - p.cx, dy = y[i] - p.cy;
        const float d1 = -p.s1 * dx + p.c1 * dy, d2 = -p.s2 * dx + p.c2 * dy;
        float e1, e2, g1, g2;
        ErfAndGauss(d1 * p.inv_s, &e1, &g1);
        ErfAndGauss(d2 * p.inv_s, &e2, &g2);
        const float shade = 1.0f + p.hx * dx + p.hy * dy;
        const float a = p.a0 * shade;  // the contrast at the pixel
        const float e12 = e1 * e2;
        col[kParams][i] = p.m + p.gx * dx + p.gy * dy + a * e12 - v[i];
        // d e_k / d d_k = 2/sqrt(pi) exp(-u_k^2) / s.
        const float de1 = a * (kTwoOverSqrtPi * p.inv_s) * g1 * e2;  // d r / d d_k
        const float de2 = a * (kTwoOverSqrtPi * p.inv_s) * g2 * e1;
        col[0][i] = -p.gx - p.a0 * p.hx * e12 + de1 * p.s1 + de2 * p.s2;  // d d_k / d cx = s_k
        col[1][i] = -p.gy - p.a0 * p.hy * e12 - de1 * p.c1 - de2 * p.c2;  // d d_k / d cy = -c_k
        col[2][i] = de1 * (-p.c1 * dx - p.s1 * dy);
        col[3][i] = de2 * (-p.c2 * dx - p.s2 * dy);
        col[4][i] = -(de1 * d1 + de2 * d2);  // d d_k/s / d log s = -d_k / s
        col[5][i] = 1.0f;
        col[6][i] = shade * e12;
        col[7][i] = dx;
        col[8][i] = dy;
        col[9][i] = p.a0 * dx * e12;
        col[10][i] = p.a0 * dy * e12;
      }
    }
    // The padding's pixels add nothing.
    const int valid = std::max(0, std::min(len, disc.n - first));
    for (int k = 0; k < columns; ++k) std::fill(col[k] + valid, col[k] + len, 0.0f);
    if (pass == Pass::kGradient) {
      for (int k = 0; k < kColumns; ++k)
        AccumulateDot(col[k], col[kParams], len, first == 0, sums[k]);
      continue;
    }
    for (int k = 0, pair = 0; k < columns; ++k) {
      for (int l = k; l < columns; ++l)
        AccumulateDot(col[k], col[l], len, first == 0, sums[pair++]);
    }
  }
  if (pass == Pass::kGradient) {
    for (int k = 0; k < kColumns; ++k) {
      double sum = 0;
      for (int q = 0; q < kLanes; ++q) sum += sums[k][q];
      out[k * kColumns + kParams] = sum;
    }
    return;
  }
  for (int k = 0, pair = 0; k < columns; ++k) {
    for (int l = k; l < columns; ++l, ++pair) {
      double sum = 0;
      for (int q = 0; q < kLanes; ++q) sum += sums[pair][q];
      out[k * columns + l] = sum;
    }
  }
}

Model MakeModel(const VecP& theta, const cv::Point2d& reference) {
  Model p;
  p.cx = static_cast<float>(theta(0) - reference.x);
  p.cy = static_cast<float>(theta(1) - reference.y);
  p.s1 = static_cast<float>(std::sin(theta(2)));
  p.c1 = static_cast<float>(std::cos(theta(2)));
  p.s2 = static_cast<float>(std::sin(theta(3)));
  p.c2 = static_cast<float>(std::cos(theta(3)));
  p.inv_s = static_cast<float>(std::exp(-theta(4)));
  p.m = static_cast<float>(theta(5));
  p.a0 = static_cast<float>(theta(6));
  p.gx = static_cast<float>(theta(7));
  p.gy = static_cast<float>(theta(8));
  p.hx = static_cast<float>(theta(9));
  p.hy = static_cast<float>(theta(10));
  return p;
}

constexpr int kHessianSteps = 2;

// Solves a x = b by Cholesky's factorisation of a symmetric positive
// definite a (its lower triangle is read); false when a is not.
// Written out for the 11 x 11 normal equations, where Eigen's LLT spends
// more time in its general blocks than in the arithmetic.
bool CholeskySolve(const MatP& a, const VecP& b, VecP* x) {
  double l[kParams][kParams];
  for (int j = 0; j < kParams; ++j) {
    double d = a(j, j);
    for (int k = 0; k < j; ++k) d -= l[j][k] * l[j][k];
    if (!(d > 0)) return false;
    l[j][j] = std::sqrt(d);
    for (int i = j + 1; i < kParams; ++i) {
      double s = a(i, j);
      for (int k = 0; k < j; ++k) s -= l[i][k] * l[j][k];
      l[i][j] = s / l[j][j];
    }
  }
  double y[kParams];
  for (int i = 0; i < kParams; ++i) {
    double s = b(i);
    for (int k = 0; k < i; ++k) s -= l[i][k] * y[k];
    y[i] = s / l[i][i];
  }
  for (int i = kParams - 1; i >= 0; --i) {
    double s = y[i];
    for (int k = i + 1; k < kParams; ++k) s -= l[k][i] * (*x)(k);
    (*x)(i) = s / l[i][i];
  }
  return true;
}

// Sum of squared residuals at theta, and J^T r there; with jtj, J^T J too.
double Evaluate(const Disc& disc, const cv::Point2d& reference, const VecP& theta, MatP* jtj,
                VecP* jtr) {
  double h[kColumns * kColumns];
  Kernel(jtj ? Pass::kNormal : Pass::kGradient, MakeModel(theta, reference), disc, h);
  for (int k = 0; k < kParams; ++k) {
    if (jtj) {
      for (int l = k; l < kParams; ++l) (*jtj)(k, l) = (*jtj)(l, k) = h[k * kColumns + l];
    }
    (*jtr)(k) = h[k * kColumns + kParams];
  }
  return h[kParams * kColumns + kParams];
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
  // A thread's buffers grow to the largest disc it has fitted and stay.
  thread_local Disc disc;
  const size_t box = static_cast<size_t>((x1 - x0 + 1) * (y1 - y0 + 1)) + kLanes;
  if (disc.x.size() < box) {
    disc.x.resize(box);
    disc.y.resize(box);
    disc.v.resize(box);
  }
  float* const xs = disc.x.data();
  float* const ys = disc.y.data();
  float* const vs = disc.v.data();
  const cv::Point2d reference(std::round(start.x), std::round(start.y));
  int n = 0;
  for (int y = y0; y <= y1; ++y) {
    const uchar* row = gray8.ptr<uchar>(y);
    const double dy2 = (y - start.y) * (y - start.y);
    const float fy = static_cast<float>(y - reference.y);
    for (int x = x0; x <= x1; ++x) {
      if ((x - start.x) * (x - start.x) + dy2 <= radius * radius) {
        xs[n] = static_cast<float>(x - reference.x);
        ys[n] = fy;
        vs[n] = static_cast<float>(tone[row[x]]);
        ++n;
      }
    }
  }
  disc.n = n;
  disc.padded = (n + kLanes - 1) / kLanes * kLanes;
  std::fill(xs + n, xs + disc.padded, 0.0f);
  std::fill(ys + n, ys + disc.padded, 0.0f);
  std::fill(vs + n, vs + disc.padded, 0.0f);

  // Start: the given corner and lines, blur 1 px, the photometric terms by
  // linear least squares for that geometry.
  VecP theta;
  theta << start.x, start.y, std::atan2(dir1.y, dir1.x), std::atan2(dir2.y, dir2.x), 0.0, 0, 0, 0,
      0, 0, 0;
  {
    double h[5 * 5];
    Kernel(Pass::kPhotometric, MakeModel(theta, reference), disc, h);
    Eigen::Matrix4d ata;
    Eigen::Vector4d atb;
    for (int k = 0; k < 4; ++k) {
      for (int l = k; l < 4; ++l) ata(k, l) = ata(l, k) = h[k * 5 + l];
      atb(k) = h[k * 5 + 4];
    }
    const Eigen::Vector4d photo = ata.ldlt().solve(atb);
    if (!photo.allFinite() || photo(1) == 0) return fit;
    theta.segment<4>(5) = photo;
  }

  // Levenberg-Marquardt on the 11 parameters, analytic Jacobian. J^T J is
  // evaluated at the start, after the first kHessianSteps steps and after
  // any step that moves the corner by more than 0.01 px or the blur by more
  // than 1%, and kept otherwise: the fixed point, J^T r = 0, is the same,
  // and J^T r alone costs 12 products per pixel instead of 78. On kuka_1
  // the fits take as many steps as with a fresh J^T J at every step, 53% of
  // the evaluations with a kept one. (The blur's rule keeps the fits on
  // sharp renders, whose blur shrinks far below a pixel over many steps, on
  // the same path: without it the worst corner of render_test's sharp
  // chessboard views ends 0.072 px from the truth instead of 0.063.)
  MatP jtj;
  VecP jtr;
  double cost = Evaluate(disc, reference, theta, &jtj, &jtr);
  double lambda = 1e-3;
  bool converged = false;
  for (fit.iterations = 0; fit.iterations < 50 && !converged; ++fit.iterations) {
    MatP damped = jtj;
    damped.diagonal() *= 1.0 + lambda;
    // Damped, J^T J is positive definite unless a parameter has no effect
    // at all (then the fit fails).
    VecP step;
    if (!CholeskySolve(damped, -jtr, &step) || !step.allFinite()) return fit;
    const VecP candidate = theta + step;
    // A step that moves the corner by less than 1e-5 px ends the fit: it is
    // taken as it is, without evaluating the model there (the cost, known
    // to float precision, no longer tells such steps apart). J^T r comes
    // with every other candidate (steps are rarely rejected).
    if (step.head<2>().norm() < 1e-5) {  // px
      theta = candidate;
      converged = true;
      ++fit.iterations;
      break;
    }
    MatP candidate_jtj;
    VecP candidate_jtr;
    const bool hessian =
        fit.iterations < kHessianSteps || step.head<2>().norm() > 0.01 || std::abs(step(4)) > 0.01;
    const double candidate_cost =
        Evaluate(disc, reference, candidate, hessian ? &candidate_jtj : nullptr, &candidate_jtr);
    // Summed in float, the cost is known to about 1e-6 of itself: a step
    // that raises it by less than 1e-5 is no worse.
    if (candidate_cost < cost * (1 + 1e-5)) {
      theta = candidate;
      cost = candidate_cost;
      if (hessian) jtj = candidate_jtj;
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
  fit.relative_rms = fit.contrast > 0 ? std::sqrt(cost / disc.n) / fit.contrast : 0;
  // A contrast under a thousandth of full scale (about a grey level) is no
  // junction: on a flat patch the misfit vanishes with the contrast.
  fit.ok = converged && theta.allFinite() && fit.contrast > 1e-3 &&
           std::hypot(theta(0) - start.x, theta(1) - start.y) <= 0.25 * radius && fit.blur > 0.05 &&
           fit.blur < radius && fit.relative_rms < 0.2;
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
