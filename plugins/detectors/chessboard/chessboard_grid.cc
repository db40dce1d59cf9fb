#include "chessboard_grid.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <opencv2/imgproc.hpp>
#include <utility>

#ifdef GRID_PROFILE
#include <chrono>
#include <cstdio>
#define PROF_T0 auto prof_t0 = std::chrono::steady_clock::now()
#define PROF(what)                                                                            \
  do {                                                                                        \
    std::fprintf(                                                                             \
        stderr, "%s %.1f ms\n", what,                                                         \
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - prof_t0) \
            .count());                                                                        \
    prof_t0 = std::chrono::steady_clock::now();                                               \
  } while (0)
#else
#define PROF_T0
#define PROF(what)
#endif

namespace rwhe {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kWorkingSide = 1024;    // long side of the working copy, px
constexpr double kSigma = 1.5;           // smoothing before the second derivatives, px
constexpr int kRing = 24;                // samples on the test circle
constexpr double kRingRadius = 4.0;      // px at the working scale
constexpr double kMinContrast = 16;      // grey levels between the ring's dark and light
constexpr int kMaxCandidates = 6000;     // the strongest saddles kept
constexpr double kStepTolerance = 0.3;   // of the step, for the predicted next corner
constexpr double kLineTolerance = 0.94;  // |cos| between a step and a corner's line

struct Candidate {
  cv::Point2f p;
  float response = 0;
  float contrast = 0;
  cv::Point2f line[2];  // unit directions of the two board lines through it
};

float Bilinear(const cv::Mat& img, float x, float y) {
  x = std::clamp(x, 0.f, static_cast<float>(img.cols - 1));
  y = std::clamp(y, 0.f, static_cast<float>(img.rows - 1));
  const int x0 = std::min(static_cast<int>(x), img.cols - 2);
  const int y0 = std::min(static_cast<int>(y), img.rows - 2);
  const float fx = x - x0, fy = y - y0;
  const float* r0 = img.ptr<float>(y0);
  const float* r1 = img.ptr<float>(y0 + 1);
  return (1 - fy) * ((1 - fx) * r0[x0] + fx * r0[x0 + 1]) +
         fy * ((1 - fx) * r1[x0] + fx * r1[x0 + 1]);
}

// The grey levels on a circle around p: an X-corner of a chessboard shows
// four sectors, dark and light in turn, with the opposite sectors alike
// (vertical angles between two lines through p, whatever the perspective).
// L- and T-shaped corners (a board's outer corners and edges) show two.
bool RingTest(const cv::Mat& img, Candidate* c) {
  float v[kRing];
  float lo = 1e30f, hi = -1e30f;
  for (int k = 0; k < kRing; ++k) {
    const double a = 2 * kPi * k / kRing;
    v[k] = Bilinear(img, c->p.x + static_cast<float>(kRingRadius * std::cos(a)),
                    c->p.y + static_cast<float>(kRingRadius * std::sin(a)));
    lo = std::min(lo, v[k]);
    hi = std::max(hi, v[k]);
  }
  if (hi - lo < kMinContrast) return false;
  // Samples clearly light (+1) or dark (-1), 0 near the middle grey.
  const float mid = 0.5f * (lo + hi), margin = 0.15f * (hi - lo);
  int label[kRing];
  for (int k = 0; k < kRing; ++k) label[k] = v[k] > mid + margin ? 1 : v[k] < mid - margin ? -1 : 0;
  int disagree = 0;
  for (int k = 0; k < kRing / 2; ++k) disagree += label[k] * label[k + kRing / 2] < 0;
  if (disagree > 1) return false;
  // Runs of labelled samples around the circle; a transition between runs
  // is placed where the grey level crosses the middle.
  // Start at the first sample of a run, so that every run is counted whole.
  int last_label = 0;
  for (int k = kRing - 1; k >= 0 && last_label == 0; --k) last_label = label[k];
  int first = 0;
  while (first < kRing && (label[first] == 0 || label[first] == last_label)) {
    if (label[first] != 0) last_label = label[first];
    ++first;
  }
  if (first == kRing) return false;  // one grey level all round
  double at[4];
  int n = 0, run = 1, shortest = kRing, prev = first;
  for (int step = 1; step <= kRing; ++step) {
    const int k = (first + step) % kRing;
    if (label[k] == 0) continue;
    if (label[k] == label[prev]) {
      if (step < kRing) ++run;
      prev = k;
      continue;
    }
    if (n == 4) return false;
    shortest = std::min(shortest, run);
    run = 1;
    double crossing = prev + 0.5;
    for (int j = prev; j != k; j = (j + 1) % kRing) {
      const int j1 = (j + 1) % kRing;
      if ((v[j] - mid) * (v[j1] - mid) <= 0 && v[j] != v[j1]) {
        crossing = j + (mid - v[j]) / (v[j1] - v[j]);
        break;
      }
    }
    at[n++] = 2 * kPi * crossing / kRing;
    prev = k;
  }
  if (n != 4 || shortest < 2) return false;
  // Transitions 0 and 2 lie on one line, 1 and 3 on the other: the mean of
  // their doubled angles gives each line's direction.
  for (int l = 0; l < 2; ++l) {
    const double x = std::cos(2 * at[l]) + std::cos(2 * at[l + 2]);
    const double y = std::sin(2 * at[l]) + std::sin(2 * at[l + 2]);
    const double a = 0.5 * std::atan2(y, x);
    c->line[l] = cv::Point2f(static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)));
  }
  c->contrast = hi - lo;
  return true;
}

double Cos(const cv::Point2f& a, const cv::Point2f& b) {
  return (a.x * b.x + a.y * b.y) / (std::hypot(a.x, a.y) * std::hypot(b.x, b.y) + 1e-12);
}

// True when `step` runs along one of c's lines.
bool AlongLine(const Candidate& c, const cv::Point2f& step) {
  return std::abs(Cos(step, c.line[0])) > kLineTolerance ||
         std::abs(Cos(step, c.line[1])) > kLineTolerance;
}

// Candidates in square buckets, for the nearest one to a point.
class Buckets {
 public:
  Buckets(const std::vector<Candidate>& cands, cv::Size size, float cell)
      : cands_(cands), cell_(cell) {
    nx_ = static_cast<int>(size.width / cell) + 1;
    ny_ = static_cast<int>(size.height / cell) + 1;
    grid_.resize(static_cast<size_t>(nx_) * ny_);
    for (size_t i = 0; i < cands.size(); ++i)
      grid_[Index(cands[i].p)].push_back(static_cast<int>(i));
  }
  // The candidate nearest q within `radius`, or -1.
  int Nearest(const cv::Point2f& q, float radius) const {
    const int x0 = std::max(0, static_cast<int>((q.x - radius) / cell_));
    const int x1 = std::min(nx_ - 1, static_cast<int>((q.x + radius) / cell_));
    const int y0 = std::max(0, static_cast<int>((q.y - radius) / cell_));
    const int y1 = std::min(ny_ - 1, static_cast<int>((q.y + radius) / cell_));
    int best = -1;
    float best_d = radius;
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        for (int i : grid_[static_cast<size_t>(y) * nx_ + x]) {
          const float d = static_cast<float>(cv::norm(cands_[i].p - q));
          if (d <= best_d) {
            best_d = d;
            best = i;
          }
        }
      }
    }
    return best;
  }

 private:
  size_t Index(const cv::Point2f& p) const {
    const int x = std::clamp(static_cast<int>(p.x / cell_), 0, nx_ - 1);
    const int y = std::clamp(static_cast<int>(p.y / cell_), 0, ny_ - 1);
    return static_cast<size_t>(y) * nx_ + x;
  }
  const std::vector<Candidate>& cands_;
  float cell_;
  int nx_ = 0, ny_ = 0;
  std::vector<std::vector<int>> grid_;
};

// The saddle points of the smoothed image (negative Hessian determinant,
// local extrema) that pass the ring test, strongest first.
std::vector<Candidate> FindCandidates(const cv::Mat& img) {
  cv::Mat smooth, dxx, dyy, dxy;
  cv::GaussianBlur(img, smooth, cv::Size(), kSigma);
  cv::Sobel(smooth, dxx, CV_32F, 2, 0, 3);
  cv::Sobel(smooth, dyy, CV_32F, 0, 2, 3);
  cv::Sobel(smooth, dxy, CV_32F, 1, 1, 3);
  cv::Mat saddle = dxy.mul(dxy) - dxx.mul(dyy);  // > 0 at saddles
  cv::Mat peaks;
  cv::dilate(saddle, peaks, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5)));
  double max_value = 0;
  cv::minMaxLoc(saddle, nullptr, &max_value);
  const float floor = static_cast<float>(std::max(1e-3 * max_value, 1e-6));
  std::vector<Candidate> out;
  const int border = static_cast<int>(kRingRadius) + 2;
  for (int y = border; y < img.rows - border; ++y) {
    const float* s = saddle.ptr<float>(y);
    const float* m = peaks.ptr<float>(y);
    for (int x = border; x < img.cols - border; ++x) {
      if (s[x] < floor || s[x] < m[x]) continue;
      // Sub-pixel peak of a parabola through the 3 values along each axis.
      const float sx0 = s[x - 1], sx1 = s[x + 1];
      const float sy0 = saddle.at<float>(y - 1, x), sy1 = saddle.at<float>(y + 1, x);
      const float ddx = sx0 - 2 * s[x] + sx1, ddy = sy0 - 2 * s[x] + sy1;
      Candidate c;
      c.p = cv::Point2f(x + (ddx < 0 ? std::clamp(0.5f * (sx0 - sx1) / ddx, -0.5f, 0.5f) : 0.f),
                        y + (ddy < 0 ? std::clamp(0.5f * (sy0 - sy1) / ddy, -0.5f, 0.5f) : 0.f));
      c.response = s[x];
      out.push_back(c);
    }
  }
  std::sort(out.begin(), out.end(),
            [](const Candidate& a, const Candidate& b) { return a.response > b.response; });
  if (out.size() > kMaxCandidates) out.resize(kMaxCandidates);
  std::vector<Candidate> kept;
  for (Candidate& c : out) {
    const bool pass = RingTest(img, &c);
    if (pass) kept.push_back(c);
  }
  return kept;
}

struct Grid {
  std::map<std::pair<int, int>, int> at;  // (i, j) -> candidate
  cv::Point2f mean_u, mean_v;             // mean steps along +i and +j
  bool clipped = false;                   // a next corner would fall outside the image
};

// Grows a grid from `seed` over unused candidates; marks the ones it takes.
Grid Grow(const std::vector<Candidate>& cands, const Buckets& buckets, cv::Size size, int seed,
          std::vector<int>* owner, int id) {
  Grid grid;
  const Candidate& s = cands[seed];
  // The first step along each line: the nearest candidate in that direction.
  cv::Point2f step[2];
  for (int l = 0; l < 2; ++l) {
    float best = 1e30f;
    for (int sign : {1, -1}) {
      // Search outwards along the line for the nearest corner on it.
      for (float r = 4; r < 200; r *= 1.25f) {
        const cv::Point2f q = s.p + sign * r * s.line[l];
        const int c = buckets.Nearest(q, 0.25f * r);
        if (c < 0 || c == seed) continue;
        const cv::Point2f d = cands[c].p - s.p;
        const float n = static_cast<float>(cv::norm(d));
        if (std::abs(Cos(d, s.line[l])) > kLineTolerance && AlongLine(cands[c], d) && n < best) {
          best = n;
          step[l] = sign > 0 ? d : -d;
        }
        break;
      }
    }
    if (best > 1e29f) return grid;
  }
  struct Node {
    int cand;
    int i, j;
    cv::Point2f u, v;
  };
  std::deque<Node> queue{{seed, 0, 0, step[0], step[1]}};
  grid.at[{0, 0}] = seed;
  (*owner)[seed] = id;
  cv::Point2f sum_u(0, 0), sum_v(0, 0);
  while (!queue.empty()) {
    const Node n = queue.front();
    queue.pop_front();
    sum_u += n.u;
    sum_v += n.v;
    const cv::Point2f p = cands[n.cand].p;
    const std::pair<int, int> dirs[4] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
    for (const auto& [di, dj] : dirs) {
      const std::pair<int, int> key{n.i + di, n.j + dj};
      if (grid.at.count(key)) continue;
      const cv::Point2f d = di != 0 ? static_cast<float>(di) * n.u : static_cast<float>(dj) * n.v;
      const cv::Point2f q = p + d;
      const int c = buckets.Nearest(q, static_cast<float>(kStepTolerance * cv::norm(d)));
      if (c < 0) {
        // Candidates stop kRingRadius + 2 px from the edges.
        const float margin = static_cast<float>(kRingRadius + 2 + kStepTolerance * cv::norm(d));
        if (q.x < margin || q.y < margin || q.x > size.width - 1 - margin ||
            q.y > size.height - 1 - margin) {
          grid.clipped = true;
        }
        continue;
      }
      if ((*owner)[c] >= 0) continue;
      const cv::Point2f actual = cands[c].p - p;
      if (!AlongLine(cands[c], actual) || !AlongLine(cands[n.cand], actual)) continue;
      (*owner)[c] = id;
      grid.at[key] = c;
      Node next{c, key.first, key.second, n.u, n.v};
      if (di != 0) next.u = static_cast<float>(di) * actual;
      if (dj != 0) next.v = static_cast<float>(dj) * actual;
      queue.push_back(next);
    }
  }
  const float count = static_cast<float>(grid.at.size());
  grid.mean_u = sum_u / count;
  grid.mean_v = sum_v / count;
  return grid;
}

// True when the cell's inside is not one flat grey level (beyond the blur
// near its sides): `contrast` is that of the ring tests at its corners.
bool Patterned(const cv::Mat& img, const cv::Point2f q[4], float contrast) {
  float lo = 1e30f, hi = -1e30f;
  for (int a = 1; a < 6; ++a) {
    for (int b = 1; b < 6; ++b) {
      const float s = 0.2f + 0.6f * (a - 1) / 4, t = 0.2f + 0.6f * (b - 1) / 4;
      const cv::Point2f p =
          (1 - s) * (1 - t) * q[0] + s * (1 - t) * q[1] + s * t * q[2] + (1 - s) * t * q[3];
      const float v = Bilinear(img, p.x, p.y);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  return hi - lo > 0.5f * contrast;
}

}  // namespace

ChessboardGrid FindChessboardGrid(const cv::Mat& image) {
  ChessboardGrid result;
  if (image.empty() || image.depth() != CV_8U || image.cols < 16 || image.rows < 16) return result;
  cv::Mat gray = image;
  if (image.channels() == 3) cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  if (image.channels() == 4) cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
  if (gray.channels() != 1) return result;
  // An integer factor: cv::resize's fast path for INTER_AREA.
  const int factor = static_cast<int>(std::ceil(std::max(gray.cols, gray.rows) / kWorkingSide));
  const double scale = 1.0 / factor;
  cv::Mat small;
  if (factor > 1) {
    cv::resize(gray, small, cv::Size(gray.cols / factor, gray.rows / factor), 0, 0, cv::INTER_AREA);
  } else {
    small = gray;
  }
  cv::Mat img;
  small.convertTo(img, CV_32F);

  PROF_T0;
  const std::vector<Candidate> cands = FindCandidates(img);
  PROF("candidates");
#ifdef GRID_PROFILE
  std::fprintf(stderr, "%zu candidates\n", cands.size());
#endif
  if (cands.size() < 4) return result;
  const Buckets buckets(cands, img.size(), 16);
  std::vector<int> owner(cands.size(), -1);
  Grid best;
  for (size_t seed = 0; seed < cands.size(); ++seed) {
    if (owner[seed] >= 0) continue;
    Grid g =
        Grow(cands, buckets, img.size(), static_cast<int>(seed), &owner, static_cast<int>(seed));
    if (g.at.size() > best.at.size()) best = std::move(g);
  }
  PROF("grow");
  if (best.at.size() < 4) return result;

  int i0 = 1 << 30, i1 = -(1 << 30), j0 = i0, j1 = i1;
  for (const auto& [key, c] : best.at) {
    i0 = std::min(i0, key.first);
    i1 = std::max(i1, key.first);
    j0 = std::min(j0, key.second);
    j1 = std::max(j1, key.second);
  }
  const int ni = i1 - i0 + 1, nj = j1 - j0 + 1;
  const bool i_across = std::abs(best.mean_u.x) * cv::norm(best.mean_v) >=
                        std::abs(best.mean_v.x) * cv::norm(best.mean_u);
  result.across = i_across ? ni : nj;
  result.down = i_across ? nj : ni;
  result.corners = static_cast<int>(best.at.size());
  result.clipped = best.clipped;
  for (const auto& [key, c] : best.at) {
    result.pixels.push_back(cands[c].p / static_cast<float>(scale));
    const auto corner = [&](int di, int dj) {
      auto it = best.at.find({key.first + di, key.second + dj});
      return it == best.at.end() ? -1 : it->second;
    };
    const int q1 = corner(1, 0), q2 = corner(1, 1), q3 = corner(0, 1);
    if (q1 < 0 || q2 < 0 || q3 < 0) continue;
    const cv::Point2f q[4] = {cands[c].p, cands[q1].p, cands[q2].p, cands[q3].p};
    const float contrast =
        std::min({cands[c].contrast, cands[q1].contrast, cands[q2].contrast, cands[q3].contrast});
    ++result.cells;
    result.patterned_cells += Patterned(img, q, contrast);
  }
  return result;
}

}  // namespace rwhe
