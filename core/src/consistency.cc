#include "rwhe/consistency.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace rwhe {

double BrokenFraction(const Problem& p, const std::vector<bool>& kept, size_t v,
                      const ConsistencyOptions& options) {
  const double tol = Rad(options.angle_tol_deg);
  int broken = 0, total = 0;
  for (size_t j = 0; j < p.views.size(); ++j) {
    if (j == v || !kept[j]) continue;
    const double a =
        RotationAngle((p.views[j].base_from_tool.inverse() * p.views[v].base_from_tool).linear());
    const double b =
        RotationAngle((p.views[j].cam_from_target * p.views[v].cam_from_target.inverse()).linear());
    ++total;
    if (std::abs(a - b) > tol) ++broken;
  }
  return total ? static_cast<double>(broken) / total : 0.0;
}

ConsistencyReport CheckMotionConsistency(const Problem& problem, double tol_deg) {
  ConsistencyReport report;
  ConsistencyOptions options;
  options.angle_tol_deg = tol_deg;
  const std::vector<bool> kept(problem.views.size(), true);
  for (size_t v = 0; v < problem.views.size(); ++v) {
    const double f = BrokenFraction(problem, kept, v, options);
    if (f > 0.5) {
      report.bad_views.push_back(static_cast<int>(v));
      report.bad_fraction.push_back(f);
    }
  }
  return report;
}

void EnforceConsistency(Problem* problem, const ConsistencyOptions& options,
                        const AlternativeView& alternative, const std::string& alternative_note,
                        std::vector<DroppedView>* dropped, std::vector<CorrectedView>* corrected) {
  Problem& p = *problem;
  if (p.views.size() < 3) return;
  std::vector<bool> kept(p.views.size(), true);
  for (;;) {
    size_t worst = 0;
    double worst_f = 0;
    for (size_t v = 0; v < p.views.size(); ++v) {
      if (!kept[v]) continue;
      const double f = BrokenFraction(p, kept, v, options);
      if (f > worst_f) worst_f = f, worst = v;
    }
    if (worst_f <= 0.5) break;
    View other;
    bool fixed = false;
    if (alternative && alternative(worst, &other)) {
      std::swap(p.views[worst], other);
      if (BrokenFraction(p, kept, worst, options) <= 0.5) {
        fixed = true;
        corrected->push_back({p.views[worst].name, alternative_note});
      } else {
        std::swap(p.views[worst], other);
      }
    }
    if (!fixed) {
      kept[worst] = false;
      std::ostringstream why;
      why << "breaks motion consistency: the tool and camera rotation angles differ by more "
          << options.angle_tol_deg << " deg for " << static_cast<int>(100 * worst_f + 0.5)
          << "% of its pairs (robot pose not matching the image, or images out of order)";
      dropped->push_back({p.views[worst].name, why.str()});
    }
  }
  std::vector<View> views;
  for (size_t v = 0; v < p.views.size(); ++v)
    if (kept[v]) views.push_back(std::move(p.views[v]));
  p.views = std::move(views);
}

void CheckMotionNotDegenerate(const Problem& p, const std::string& source) {
  std::vector<Vec3> axes;
  for (size_t i = 0; i < p.views.size(); ++i) {
    for (size_t j = i + 1; j < p.views.size(); ++j) {
      const Vec3 aa = AxisAngleFromRotation(
          (p.views[j].base_from_tool.inverse() * p.views[i].base_from_tool).linear());
      if (aa.norm() > Rad(2.0)) axes.push_back(aa.normalized());
    }
  }
  double best = 0;
  for (size_t a = 0; a < axes.size(); ++a)
    for (size_t b = a + 1; b < axes.size(); ++b)
      best = std::max(best, axes[a].cross(axes[b]).norm());
  if (best < std::sin(Rad(5.0))) {
    throw InputError(source +
                     ": degenerate robot motion: the tool poses need rotations of more "
                     "than 2 degrees about at least two non-parallel axes to determine "
                     "tool_from_cam (add poses that tilt the tool about different axes)");
  }
}

}  // namespace rwhe
