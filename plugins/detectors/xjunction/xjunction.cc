#include "xjunction.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <opencv2/core/utility.hpp>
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

// The 2 x 4 products of columns a0, a1 with b[0..3] over len values (a
// multiple of kTileLanes) into sums[2][4][kTileLanes], or = for the first
// block: 8 accumulators, 6 loads for 8 multiply-adds (a dot product at a
// time loads 2 for 1). With GCC's vector types, which keep the 8 in
// registers (as plain arrays the compiler spills them); on kuka_1 the
// kernel takes 0.85x the time of AccumulateDot's J^T J.
constexpr int kTileLanes = 8;
#if defined(__GNUC__)
typedef float Lanes8 __attribute__((vector_size(32), aligned(4), may_alias));
#define LOAD8(p) (*reinterpret_cast<const Lanes8*>(p))
inline void AccumulateTile(const float* a0, const float* a1, const float (*b)[kBlock], int len,
                           bool first, float (*sums)[4][kTileLanes]) {
  Lanes8 s00, s01, s02, s03, s10, s11, s12, s13;
  if (first) {
    s00 = s01 = s02 = s03 = s10 = s11 = s12 = s13 = Lanes8{0, 0, 0, 0, 0, 0, 0, 0};
  } else {
    s00 = LOAD8(sums[0][0]), s01 = LOAD8(sums[0][1]), s02 = LOAD8(sums[0][2]),
    s03 = LOAD8(sums[0][3]);
    s10 = LOAD8(sums[1][0]), s11 = LOAD8(sums[1][1]), s12 = LOAD8(sums[1][2]),
    s13 = LOAD8(sums[1][3]);
  }
  for (int i = 0; i < len; i += kTileLanes) {
    const Lanes8 x0 = LOAD8(a0 + i), x1 = LOAD8(a1 + i);
    const Lanes8 b0 = LOAD8(b[0] + i), b1 = LOAD8(b[1] + i), b2 = LOAD8(b[2] + i),
                 b3 = LOAD8(b[3] + i);
    s00 += x0 * b0, s01 += x0 * b1, s02 += x0 * b2, s03 += x0 * b3;
    s10 += x1 * b0, s11 += x1 * b1, s12 += x1 * b2, s13 += x1 * b3;
  }
  *reinterpret_cast<Lanes8*>(sums[0][0]) = s00;
  *reinterpret_cast<Lanes8*>(sums[0][1]) = s01;
  *reinterpret_cast<Lanes8*>(sums[0][2]) = s02;
  *reinterpret_cast<Lanes8*>(sums[0][3]) = s03;
  *reinterpret_cast<Lanes8*>(sums[1][0]) = s10;
  *reinterpret_cast<Lanes8*>(sums[1][1]) = s11;
  *reinterpret_cast<Lanes8*>(sums[1][2]) = s12;
  *reinterpret_cast<Lanes8*>(sums[1][3]) = s13;
}
#undef LOAD8
#else
inline void AccumulateTile(const float* a0, const float* a1, const float (*b)[kBlock], int len,
                           bool first, float (*sums)[4][kTileLanes]) {
  const float* a[2] = {a0, a1};
  for (int r = 0; r < 2; ++r) {
    for (int j = 0; j < 4; ++j) {
      float* s = sums[r][j];
      for (int q = 0; q < kTileLanes; ++q) s[q] = first ? 0.0f : s[q];
      for (int i = 0; i < len; i += kTileLanes) {
        for (int q = 0; q < kTileLanes; ++q) s[q] += a[r][i + q] * b[j][i + q];
      }
    }
  }
}
#endif

// erf(u) from the exp(-u^2) its derivative needs anyway:
//   erf(u) = 1 - exp(-u^2) t P(t),  t = 1 / (1 + 0.3 u),  u >= 0,
// odd in u; P of degree 7, fitted (minimax on [0, 6]) to erfc(u) exp(u^2) / t
// and evaluated by Estrin's scheme. Within 1e-10 of std::erf in exact
// arithmetic; in float within a few 1e-7, far below the 8-bit data's
// quantisation (4e-3 of full scale). |u| is clamped at 9, where erf is 1 and
// exp(-u^2) 7e-36 in float (still a normal number, so no branch is needed).
// exp by 2^k exp(r), |r| <= ln 2 / 2, r's series to degree 6 (relative error
// 1.2e-7).
inline float Gauss(float a) {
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
  return scale * series;
}

// erfc(a) exp(a^2) for a >= 0 from t = 1 / (1 + 0.3 a).
inline float ErfcScaled(float t) {
  const float t2 = t * t;
  const float p =
      (0.184763944f + 0.00692872897f * t) + t2 * (0.900177248f - 1.75268472f * t) +
      t2 * t2 * ((3.11593368f - 2.79643801f * t) + t2 * (1.65874369f - 0.317424573f * t));
  return t * p;
}

// erf and exp(-u^2) at the two lines' u1 and u2 at once: both t from one
// division, t1 = (1 + 0.3 a2) / ((1 + 0.3 a1)(1 + 0.3 a2)) and likewise t2
// (a few float ulps where a division each gives half of one; the divisions
// were the kernel's costliest instructions).
inline void ErfAndGauss2(float u1, float u2, float* erf1, float* gauss1, float* erf2,
                         float* gauss2) {
  const float a1 = std::min(std::abs(u1), 9.0f), a2 = std::min(std::abs(u2), 9.0f);
  const float q1 = 1.0f + 0.3f * a1, q2 = 1.0f + 0.3f * a2;
  const float inv = 1.0f / (q1 * q2);
  const float g1 = Gauss(a1), g2 = Gauss(a2);
  *erf1 = std::copysign(1.0f - g1 * ErfcScaled(inv * q2), u1);
  *erf2 = std::copysign(1.0f - g2 * ErfcScaled(inv * q1), u2);
  *gauss1 = g1;
  *gauss2 = g2;
}

// The kernel's steps below are inlined into each of its clones (a call
// would leave them compiled for the default target).
#if defined(__GNUC__)
#define RWHE_KERNEL_STEP inline __attribute__((always_inline))
#else
#define RWHE_KERNEL_STEP inline
#endif

// Columns of the photometric pass for len pixels: 1, e1 e2, dx, dy, v.
RWHE_KERNEL_STEP void PhotometricColumns(const Model& p, const float* __restrict x,
                                         const float* __restrict y, const float* __restrict v,
                                         int len, float (*col)[kBlock]) {
  for (int i = 0; i < len; ++i) {
    const float dx = x[i] - p.cx, dy = y[i] - p.cy;
    float e1, e2, g1, g2;
    ErfAndGauss2((-p.s1 * dx + p.c1 * dy) * p.inv_s, (-p.s2 * dx + p.c2 * dy) * p.inv_s, &e1, &g1,
                 &e2, &g2);
    col[0][i] = 1.0f;
    col[1][i] = e1 * e2;
    col[2][i] = dx;
    col[3][i] = dy;
    col[4][i] = v[i];
  }
}

// Columns of the least-squares passes for len pixels: the Jacobian's
// kParams, then the residual.
RWHE_KERNEL_STEP void JacobianColumns(const Model& p, const float* __restrict x,
                                      const float* __restrict y, const float* __restrict v, int len,
                                      float (*col)[kBlock]) {
  constexpr float kTwoOverSqrtPi = 1.12837917f;
  for (int i = 0; i < len; ++i) {
    const float dx = x[i] - p.cx, dy = y[i] - p.cy;
    const float d1 = -p.s1 * dx + p.c1 * dy, d2 = -p.s2 * dx + p.c2 * dy;
    float e1, e2, g1, g2;
    ErfAndGauss2(d1 * p.inv_s, d2 * p.inv_s, &e1, &g1, &e2, &g2);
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

// The partial sums of one pass (Kernel's), each product's lanes added up
// in double into out.
RWHE_KERNEL_STEP void AddUpLanes(Pass pass, int columns, const float (*sums)[kLanes],
                                 const float (*tile_sums)[kColumns / 4][2][4][kTileLanes],
                                 double* out) {
  if (pass == Pass::kNormal) {
    for (int k = 0; k < kColumns; ++k) {
      for (int l = k; l < kColumns; ++l) {
        const float* lanes = tile_sums[k / 2][l / 4][k % 2][l % 4];
        double sum = 0;
        for (int q = 0; q < kTileLanes; ++q) sum += lanes[q];
        out[k * kColumns + l] = sum;
      }
    }
    return;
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
  alignas(64) float col[kColumns][kBlock];
  const int columns = pass == Pass::kPhotometric ? 5 : kColumns;
  // The partial sums of the products k <= l, in that order.
  alignas(64) float sums[kColumns * (kColumns + 1) / 2][kLanes];
  alignas(64) float tile_sums[kColumns / 2][kColumns / 4][2][4][kTileLanes];
  const int padded = disc.padded;
  for (int first = 0; first < padded; first += kBlock) {
    const int len = std::min(kBlock, padded - first);
    const float* x = disc.x.data() + first;
    const float* y = disc.y.data() + first;
    const float* v = disc.v.data() + first;
    if (pass == Pass::kPhotometric) {
      PhotometricColumns(p, x, y, v, len, col);
    } else {
      JacobianColumns(p, x, y, v, len, col);
    }
    // The padding's pixels add nothing.
    const int valid = std::max(0, std::min(len, disc.n - first));
    for (int k = 0; k < columns; ++k) std::fill(col[k] + valid, col[k] + len, 0.0f);
    if (pass == Pass::kGradient) {
      for (int k = 0; k < kColumns; ++k)
        AccumulateDot(col[k], col[kParams], len, first == 0, sums[k]);
      continue;
    }
    if (pass == Pass::kNormal) {
      for (int r = 0; r < kColumns; r += 2) {
        for (int c = r / 4 * 4; c < kColumns; c += 4) {
          AccumulateTile(col[r], col[r + 1], col + c, len, first == 0, tile_sums[r / 2][c / 4]);
        }
      }
      continue;
    }
    for (int k = 0, pair = 0; k < columns; ++k) {
      for (int l = k; l < columns; ++l)
        AccumulateDot(col[k], col[l], len, first == 0, sums[pair++]);
    }
  }
  AddUpLanes(pass, columns, sums, tile_sums, out);
}
#undef RWHE_KERNEL_STEP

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

constexpr int kHessianSteps = 1;
constexpr double kHessianStep = 0.03;
constexpr double kMaxMixing = 2.0;
constexpr double kStopStep = 3e-4;  // px

// Cholesky's factorisation a = L L^T of a symmetric positive definite a
// (its lower triangle is read), and the solution of a x = b from it; false
// when a is not positive definite. Written out for the 11 x 11 normal
// equations, where Eigen's LLT spends more time in its general blocks than
// in the arithmetic.
struct Cholesky {
  double l[kParams][kParams], inv[kParams];  // inv: 1 / l[j][j]

  bool Factor(const MatP& a) {
    for (int j = 0; j < kParams; ++j) {
      double d = a(j, j);
      for (int k = 0; k < j; ++k) d -= l[j][k] * l[j][k];
      if (!(d > 0)) return false;
      l[j][j] = std::sqrt(d);
      inv[j] = 1.0 / l[j][j];
      for (int i = j + 1; i < kParams; ++i) {
        double s = a(i, j);
        for (int k = 0; k < j; ++k) s -= l[i][k] * l[j][k];
        l[i][j] = s * inv[j];
      }
    }
    return true;
  }

  void Solve(const VecP& b, VecP* x) const {
    double y[kParams];
    for (int i = 0; i < kParams; ++i) {
      double s = b(i);
      for (int k = 0; k < i; ++k) s -= l[i][k] * y[k];
      y[i] = s * inv[i];
    }
    for (int i = kParams - 1; i >= 0; --i) {
      double s = y[i];
      for (int k = i + 1; k < kParams; ++k) s -= l[k][i] * (*x)(k);
      (*x)(i) = s * inv[i];
    }
  }
};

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

namespace {

// A tone curve in the kernel's floats.
using ToneTable = std::array<float, 256>;
ToneTable Table(const ToneCurve& tone) {
  ToneTable table;
  for (int v = 0; v < 256; ++v) table[v] = static_cast<float>(tone[v]);
  return table;
}

// Where a fit starts: the corner, the lines' angles, the blur.
struct Start {
  cv::Point2d corner;
  double angle1, angle2, blur;
};

// A fit and its lines' angles.
struct Fitted {
  XJunctionFit fit;
  double angle1 = 0, angle2 = 0;
};

// The pixels of the disc of radius about start, through the tone curve,
// into disc (relative to reference, padded to kLanes). False when the
// disc's box leaves the image or the radius is under 2 px.
bool GatherDisc(const cv::Mat& gray8, const ToneTable& tone, const cv::Point2d& start,
                double radius, const cv::Point2d& reference, Disc* disc) {
  const int x0 = static_cast<int>(std::floor(start.x - radius));
  const int x1 = static_cast<int>(std::ceil(start.x + radius));
  const int y0 = static_cast<int>(std::floor(start.y - radius));
  const int y1 = static_cast<int>(std::ceil(start.y + radius));
  if (radius < 2 || x0 < 0 || y0 < 0 || x1 >= gray8.cols || y1 >= gray8.rows) return false;
  const size_t box = static_cast<size_t>((x1 - x0 + 1) * (y1 - y0 + 1)) + kLanes;
  if (disc->x.size() < box) {
    disc->x.resize(box);
    disc->y.resize(box);
    disc->v.resize(box);
  }
  float* const xs = disc->x.data();
  float* const ys = disc->y.data();
  float* const vs = disc->v.data();
  // Each row's span of the disc: from the square root, then the exact test
  // at its two ends (the pixels between pass it too), so that no pixel of
  // the box is tested (the test and the conversions of the tone curve's
  // doubles to float were a fifth of the fit's time outside the kernel).
  const double r2 = radius * radius;
  thread_local std::vector<std::array<int, 2>> span;
  span.resize(static_cast<size_t>(y1 - y0 + 1));
  int n = 0;
  for (int y = y0; y <= y1; ++y) {
    std::array<int, 2>& ends = span[y - y0];
    const double dy2 = (y - start.y) * (y - start.y);
    ends[0] = 1;
    ends[1] = 0;
    if (dy2 > r2) continue;
    const double w = std::sqrt(r2 - dy2);
    int xa = std::max(x0, static_cast<int>(std::floor(start.x - w)));
    int xb = std::min(x1, static_cast<int>(std::ceil(start.x + w)));
    while (xa <= xb && (xa - start.x) * (xa - start.x) + dy2 > r2) ++xa;
    while (xb >= xa && (xb - start.x) * (xb - start.x) + dy2 > r2) --xb;
    ends[0] = xa;
    ends[1] = xb;
  }
  for (int y = y0; y <= y1; ++y) {
    const int xa = span[y - y0][0], xb = span[y - y0][1];
    const uchar* row = gray8.ptr<uchar>(y);
    const float fy = static_cast<float>(y - reference.y);
    for (int x = xa; x <= xb; ++x) {
      xs[n] = static_cast<float>(x - reference.x);
      ys[n] = fy;
      vs[n] = tone[row[x]];
      ++n;
    }
  }
  disc->n = n;
  disc->padded = (n + kLanes - 1) / kLanes * kLanes;
  std::fill(xs + n, xs + disc->padded, 0.0f);
  std::fill(ys + n, ys + disc->padded, 0.0f);
  std::fill(vs + n, vs + disc->padded, 0.0f);
  return true;
}

// The start's parameters: from's corner, lines and blur, the photometric
// terms (offset, contrast, offset shading) by linear least squares for that
// geometry. False when they are not finite or the contrast is zero.
bool StartParameters(const Disc& disc, const cv::Point2d& reference, const Start& from,
                     VecP* theta) {
  *theta << from.corner.x, from.corner.y, from.angle1, from.angle2, std::log(from.blur), 0, 0, 0, 0,
      0, 0;
  double h[5 * 5];
  Kernel(Pass::kPhotometric, MakeModel(*theta, reference), disc, h);
  Eigen::Matrix4d ata;
  Eigen::Vector4d atb;
  for (int k = 0; k < 4; ++k) {
    for (int l = k; l < 4; ++l) ata(k, l) = ata(l, k) = h[k * 5 + l];
    atb(k) = h[k * 5 + 4];
  }
  const Eigen::Vector4d photo = ata.ldlt().solve(atb);
  if (!photo.allFinite() || photo(1) == 0) return false;
  theta->segment<4>(5) = photo;
  return true;
}

// The step solved from the last accepted one (Anderson's mixing, see
// Minimise): raw minus gamma times the change of the step and of theta
// since the last, gamma the least-squares fit of the step by the step's
// change, in J^T J's metric; within +-kMaxMixing of it (else raw as it is).
VecP MixedStep(const MatP& jtj, const VecP& raw, const VecP& last_raw, const VecP& last_taken) {
  const VecP change = raw - last_raw;
  const VecP metric_change = jtj * change;
  const double norm2 = change.dot(metric_change);
  if (norm2 > 0) {
    const double gamma = metric_change.dot(raw) / norm2;
    if (std::abs(gamma) < kMaxMixing) return raw - gamma * (last_taken + change);
  }
  return raw;
}

// How Minimise ended: converged, or failed (a J^T J that cannot be
// factored, a step that is not finite) or out of iterations.
struct Minimised {
  bool converged = false;
  bool failed = false;
  double cost = 0;
  int iterations = 0;
};

// Levenberg-Marquardt on the 11 parameters from theta, analytic Jacobian.
// J^T J is evaluated at the start, after the first kHessianSteps steps and
// after any step that moves the corner or the blur by more than
// kHessianStep (px, log blur), and kept otherwise: the fixed point, J^T r =
// 0, is the same, and J^T r alone costs 12 products per pixel instead of 78
// (about half the time of a pass with J^T J). Near the end the steps shrink
// linearly, by a factor of 0.2-0.45 each, often alternating in sign (the
// misfit's curvature, which Gauss-Newton leaves out: a fresh J^T J at every
// step takes as many), and such a sequence is extrapolated (MixedStep); a
// step that moves the corner by less than kStopStep ends the fit. On kuka_1
// the fits take 4.2 steps on average, 2.25 passes with J^T J and 2.0
// without (they took 6.3 steps, 3.1 and 3.7 passes, with a threshold of
// 0.01 for J^T J, two first steps with it, no extrapolation and a stop at
// 1e-5 px); the corners move by at most 0.0016 px (rms 8e-5 px). (The
// blur's rule keeps the fits on sharp renders, whose blur shrinks far below
// a pixel over many steps, on the same path: without it the worst corner of
// render_test's sharp chessboard views ends 0.072 px from the truth instead
// of 0.063.)
Minimised Minimise(const Disc& disc, const cv::Point2d& reference, VecP* theta) {
  Minimised out;
  MatP jtj;
  VecP jtr;
  double cost = Evaluate(disc, reference, *theta, &jtj, &jtr);
  double lambda = 1e-3;
  Cholesky cholesky;
  bool factored = false;
  // The last accepted step: as solved (raw) and as taken.
  bool history = false;
  VecP last_raw = VecP::Zero(), last_taken = VecP::Zero();
  for (out.iterations = 0; out.iterations < 50 && !out.converged; ++out.iterations) {
    // Damped, J^T J is positive definite unless a parameter has no effect
    // at all (then the fit fails). Its factorisation is kept with J^T J
    // while the steps are accepted (lambda only falls then, from 1e-4 of
    // the diagonal: the step is as good).
    if (!factored) {
      MatP damped = jtj;
      damped.diagonal() *= 1.0 + lambda;
      if (!cholesky.Factor(damped)) {
        out.failed = true;
        return out;
      }
      factored = true;
    }
    VecP raw;
    cholesky.Solve(-jtr, &raw);
    if (!raw.allFinite()) {
      out.failed = true;
      return out;
    }
    const bool small = raw.head<2>().norm() <= kHessianStep && std::abs(raw(4)) <= kHessianStep;
    const VecP step = history && small ? MixedStep(jtj, raw, last_raw, last_taken) : raw;
    const VecP candidate = *theta + step;
    // A step that moves the corner by less than kStopStep ends the fit: it
    // is taken as it is, without evaluating the model there (the cost,
    // known to float precision, no longer tells such steps apart). J^T r
    // comes with every other candidate (steps are rarely rejected).
    if (step.head<2>().norm() < kStopStep) {
      *theta = candidate;
      out.converged = true;
      ++out.iterations;
      break;
    }
    MatP candidate_jtj;
    VecP candidate_jtr;
    const bool hessian = out.iterations < kHessianSteps || !small;
    const double candidate_cost =
        Evaluate(disc, reference, candidate, hessian ? &candidate_jtj : nullptr, &candidate_jtr);
    // Summed in float, the cost is known to about 1e-6 of itself: a step
    // that raises it by less than 1e-5 is no worse.
    if (candidate_cost < cost * (1 + 1e-5)) {
      history = true;
      last_raw = raw;
      last_taken = step;
      *theta = candidate;
      cost = candidate_cost;
      if (hessian) {
        jtj = candidate_jtj;
        factored = false;
      }
      jtr = candidate_jtr;
      lambda = std::max(lambda * 0.1, 1e-9);
    } else {
      history = false;
      lambda *= 10;
      factored = false;
      out.converged = lambda > 1e8;  // no descent left: theta is a minimum
    }
  }
  out.cost = cost;
  return out;
}

// FitXJunction's fit of the disc of radius about start (the disc, and the
// quarter radius the corner may move, are start's), its iterations started
// from from.
Fitted Fit(const cv::Mat& gray8, const ToneTable& tone, const cv::Point2d& start, const Start& from,
           double radius) {
  Fitted fitted;
  XJunctionFit& fit = fitted.fit;
  CV_Assert(gray8.type() == CV_8UC1);
  // A thread's buffers grow to the largest disc it has fitted and stay.
  thread_local Disc disc;
  const cv::Point2d reference(std::round(start.x), std::round(start.y));
  if (!GatherDisc(gray8, tone, start, radius, reference, &disc)) return fitted;
  VecP theta;
  if (!StartParameters(disc, reference, from, &theta)) return fitted;
  const Minimised end = Minimise(disc, reference, &theta);
  fit.iterations = end.iterations;
  if (end.failed) return fitted;
  fit.corner = cv::Point2d(theta(0), theta(1));
  fit.blur = std::exp(theta(4));
  fit.contrast = std::abs(theta(6));
  fit.relative_rms = fit.contrast > 0 ? std::sqrt(end.cost / disc.n) / fit.contrast : 0;
  // A contrast under a thousandth of full scale (about a grey level) is no
  // junction: on a flat patch the misfit vanishes with the contrast.
  fit.ok = end.converged && theta.allFinite() && fit.contrast > 1e-3 &&
           std::hypot(theta(0) - start.x, theta(1) - start.y) <= 0.25 * radius && fit.blur > 0.05 &&
           fit.blur < radius && fit.relative_rms < 0.2;
  fitted.angle1 = theta(2);
  fitted.angle2 = theta(3);
  return fitted;
}

}  // namespace

XJunctionFit FitXJunction(const cv::Mat& gray8, const ToneCurve& tone, const cv::Point2d& start,
                          const cv::Point2d& dir1, const cv::Point2d& dir2, double radius) {
  return Fit(gray8, Table(tone), start,
             {start, std::atan2(dir1.y, dir1.x), std::atan2(dir2.y, dir2.x), 1.0}, radius)
      .fit;
}

int RefineXJunctions(const cv::Mat& gray8, const std::vector<XJunctionStart>& starts,
                     std::vector<cv::Point2f>* corners) {
  CV_Assert(starts.size() == corners->size());
  if (gray8.type() != CV_8UC1) return 0;  // the tone curves are tabulated for 8 bits
  const int n = static_cast<int>(corners->size());
  const auto cold = [&](int k, double blur) {
    const XJunctionStart& s = starts[k];
    const cv::Point2d corner((*corners)[k]);
    return Start{corner, std::atan2(s.dir1.y, s.dir1.x), std::atan2(s.dir2.y, s.dir2.x), blur};
  };
  const auto fit = [&](const ToneTable& tone, int k, const Start& from) {
    return starts[k].radius > 0
               ? Fit(gray8, tone, cv::Point2d((*corners)[k]), from, starts[k].radius)
               : Fitted();
  };
  // The tone curve: the least mean misfit over every step-th corner. Those
  // corners keep their fits through the chosen curve. They are fitted
  // through 2.2 first, from their starts, and through the other curves
  // from those fits (the same fixed points, in fewer steps).
  const int step = std::max(1, n / 12);
  constexpr double kGammas[] = {1.0, 1.5, 2.2, 2.8};
  constexpr int kFirst = 2;
  std::vector<Fitted> trial[4];
  double misfit[4];
  int fitted[4];
  for (int g : {kFirst, 0, 1, 3}) {
    const ToneTable tone = Table(GammaCurve(kGammas[g]));
    trial[g].resize(n);
    misfit[g] = 0;
    fitted[g] = 0;
    for (int k = 0; k < n; k += step) {
      const Fitted& first = trial[kFirst][k];
      trial[g][k] = fit(tone, k,
                        g != kFirst && first.fit.ok
                            ? Start{first.fit.corner, first.angle1, first.angle2, first.fit.blur}
                            : cold(k, 1.0));
      const XJunctionFit& f = trial[g][k].fit;
      if (!f.ok) continue;
      misfit[g] += f.relative_rms * f.relative_rms;
      ++fitted[g];
    }
  }
  int best = -1;
  double best_misfit = 1e300;
  for (int g = 0; g < 4; ++g) {
    if (fitted[g] > 0 && misfit[g] / fitted[g] < best_misfit) {
      best_misfit = misfit[g] / fitted[g];
      best = g;
    }
  }
  if (best < 0) return 0;
  std::vector<XJunctionFit> fits(n);
  std::vector<double> blurs;
  for (int k = 0; k < n; k += step) {
    fits[k] = trial[best][k].fit;
    if (fits[k].ok) blurs.push_back(fits[k].blur);
  }
  // The samples keep their fits when those started from their own starts
  // (a warm start may stop elsewhere on a flat cost: on kuka_3 one corner
  // 0.003 px away); through another curve they are fitted again.
  const bool keep_samples = best == kFirst;
  // The other corners' fits start from the median blur of those (instead of
  // 1 px: on CS_synthetic_3, whose renders are sharp, a tenth less work).
  double blur = 1.0;
  if (!blurs.empty()) {
    std::nth_element(blurs.begin(), blurs.begin() + blurs.size() / 2, blurs.end());
    blur = blurs[blurs.size() / 2];
  }
  const ToneTable tone = Table(GammaCurve(kGammas[best]));
  cv::parallel_for_(cv::Range(0, n), [&](const cv::Range& range) {
    for (int k = range.start; k < range.end; ++k) {
      if (!keep_samples || k % step != 0) fits[k] = fit(tone, k, cold(k, blur)).fit;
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
