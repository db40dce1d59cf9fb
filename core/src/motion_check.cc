// CheckMotions (motion_check.h): the checks PrepareProblem runs before it
// screens the views.
#include "rwhe/motion_check.h"

#include <cmath>
#include <sstream>
#include <vector>

#include "rwhe/errors.h"
#include "text.h"

namespace rwhe {

namespace {

// "1st", "2nd", "3rd", "4th", ... for the position n (from 1).
std::string Ordinal(size_t n) {
  const size_t mod100 = n % 100, mod10 = n % 10;
  const char* suffix = (mod100 >= 11 && mod100 <= 13) ? "th"
                       : mod10 == 1                   ? "st"
                       : mod10 == 2                   ? "nd"
                       : mod10 == 3                   ? "rd"
                                                      : "th";
  return std::to_string(n) + suffix;
}

// The same pose within rounding (a pose file's line given twice, a PnP on
// the same image).
bool SamePose(const Rigid& a, const Rigid& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff() < 1e-9;
}

// A pair of views whose robot poses, exchanged, make both fit the others:
// their images (or pose lines) are swapped. Looks among the views that
// break with most others; false when none.
bool FindSwap(const Problem& p, const ConsistencyOptions& options, size_t* a, size_t* b) {
  const ConsistencyReport bad = CheckMotionConsistency(p, options);
  if (bad.bad_views.size() < 2 || bad.bad_views.size() > 12) return false;
  const std::vector<bool> kept(p.views.size(), true);
  for (size_t x = 0; x < bad.bad_views.size(); ++x) {
    for (size_t y = x + 1; y < bad.bad_views.size(); ++y) {
      const size_t i = static_cast<size_t>(bad.bad_views[x]);
      const size_t j = static_cast<size_t>(bad.bad_views[y]);
      Problem q = p;
      std::swap(q.views[i].base_from_tool, q.views[j].base_from_tool);
      if (BrokenFraction(q, kept, i, options) <= 0.2 &&
          BrokenFraction(q, kept, j, options) <= 0.2) {
        *a = i;
        *b = j;
        return true;
      }
    }
  }
  return false;
}

// A refusal: InputError, or with accept_inconsistent the warning it becomes.
void Refuse(const MotionCheckOptions& options, const std::string& message, MotionCheck* out) {
  if (!options.accept_inconsistent) throw InputError(message);
  out->warnings.push_back(
      {"inconsistent_accepted", message + " [accepted: --accept-inconsistent]"});
}

// Most pairs broken: the diagnosis refused (accepted: a warning, and no
// view screened), or a board scale to fit or refuse.
void UseDiagnosis(const Diagnosis& d, const MotionCheckOptions& options,
                  const std::string& camera_note, MotionCheck* out) {
  if (d.fix == "board_scale") {
    out->scale = d.scale;
    out->camera_scale = 1.0 / d.scale.factor;
    if (!options.fit_board_scale) Refuse(options, d.message + camera_note, out);
  } else {
    Refuse(options, d.message, out);
    out->skip_screening = true;
    out->warnings.back().message += "; no view was dropped for motion consistency";
  }
}

// The board's scale, on data that mostly agree (DiagnoseMotions fits it
// only for data that do not): off by more than 4 sigma and 1% warns, by
// more than 5% is refused.
void CheckBoardScale(const Dataset& dataset, const Problem& problem,
                     const ConsistencyOptions& consistency, const MotionCheckOptions& options,
                     const std::string& camera_note, MotionCheck* out) {
  out->scale = FitCameraScale(problem, consistency);
  const ScaleFit& s = out->scale;
  const double off = std::abs(s.factor - 1.0);
  if (!(s.valid && off > 4 * s.sigma && off > 0.01)) return;
  out->camera_scale = 1.0 / s.factor;
  if (options.fit_board_scale) return;
  std::ostringstream m;
  m << BoardScaleMessage(dataset, s) << "; at that size X's translation moves by "
    << FixedText(1e3 * s.x_shift_m, 1) << " mm, and " << s.agree << " of " << s.pairs
    << " pairs' pitches agree, against " << s.agree_given << " as given" << camera_note;
  if (off > 0.05) {
    Refuse(options, m.str(), out);
  } else {
    out->warnings.push_back({"board_scale", m.str() + " (the views were screened at that size)"});
  }
}

// How the checks below name a view and the lists it is in.
struct ViewNames {
  ViewNames(const Dataset& dataset, const Problem& problem)
      : problem(problem),
        pose_only(!dataset.HasImages()),
        what(pose_only ? "camera pose" : "image"),
        robot_file(dataset.robot_pose_file.empty() ? "the robot pose file"
                                                   : dataset.robot_pose_file),
        list(pose_only ? dataset.camera_pose_file : "images: in " + dataset.manifest_path) {}
  // "3rd": the view's position in the dataset.
  std::string Position(size_t v) const {
    return Ordinal(static_cast<size_t>(problem.views[v].dataset_index) + 1);
  }
  const Problem& problem;
  bool pose_only;
  std::string what;  // "image" or "camera pose"
  std::string robot_file;
  std::string list;  // where the images (camera poses) are listed
};

// Two views swapped (FindSwap): refused.
void CheckSwap(const Dataset& dataset, const Problem& problem, const ConsistencyOptions& scaled,
               const MotionCheckOptions& options, const ViewNames& names, MotionCheck* out) {
  size_t a = 0, b = 0;
  if (!FindSwap(problem, scaled, &a, &b)) return;
  std::ostringstream m;
  m << dataset.manifest_path << ": " << problem.views[a].name << " and " << problem.views[b].name
    << " look swapped: each fits the other's robot pose (the " << names.Position(a) << " and "
    << names.Position(b) << " poses of " << names.robot_file << "), not its own: exchange them in "
    << names.list << ", or exchange the two lines of " << names.robot_file;
  Refuse(options, m.str(), out);
}

// Views i and j given the same image (camera pose), the same robot pose,
// or both: refused when one of them then breaks consistency (`broken`,
// `odd` the one that breaks), else a warning.
void ReportDuplicate(const Dataset& dataset, const ViewNames& names, size_t i, size_t j,
                     bool same_image, bool same_robot, bool broken, size_t odd,
                     const MotionCheckOptions& options, MotionCheck* out) {
  const View& vi = names.problem.views[i];
  const View& vj = names.problem.views[j];
  const std::string& what = names.what;
  const std::string& list = names.list;
  const std::string pi = names.Position(i), pj = names.Position(j), po = names.Position(odd);
  std::ostringstream m;
  if (same_image && same_robot) {
    m << dataset.manifest_path << ": the " << pi << " and " << pj << " views (" << vi.name << ", "
      << vj.name << ") are the same " << what << " with the same robot pose: "
      << "the view counts twice in every fit: remove one from " << list << " and "
      << names.robot_file;
    out->warnings.push_back({"duplicate_view", m.str()});
  } else if (same_image) {
    m << dataset.manifest_path << ": "
      << (names.pose_only ? "the " + pi + " and " + pj + " camera poses are the same"
                          : vi.name + " is given twice (the " + pi + " and " + pj + " images)")
      << " with different robot poses"
      << (broken
              ? ", and the " + po + " view's robot pose does not fit it: the " + po + " entry of " +
                    list + " should be another " + what + " (the list may be shifted from there)"
              : ": remove the one that is not the " + what + " of its pose");
    if (broken) {
      Refuse(options, m.str(), out);
    } else {
      out->warnings.push_back({"duplicate_view", m.str()});
    }
  } else {
    m << names.robot_file << ": the " << pi << " and " << pj << " robot poses are the same";
    if (broken) {
      m << ", and the " << po << " does not fit its " << what << " ("
        << names.problem.views[odd].name << "): a line was repeated, or the robot did not move "
        << "between two " << what << "s: give each " << what << " the pose it was taken at";
      Refuse(options, m.str(), out);
    } else {
      m << " and so are their " << what << "s: the robot did not move between them, so the "
        << "view counts twice: remove one";
      out->warnings.push_back({"duplicate_view", m.str()});
    }
  }
}

// An image (a camera pose) or a robot pose given for two views.
void CheckDuplicates(const Dataset& dataset, const Problem& problem,
                     const ConsistencyOptions& scaled, const MotionCheckOptions& options,
                     const ViewNames& names, MotionCheck* out) {
  const std::vector<bool> kept(problem.views.size(), true);
  const auto breaks = [&](size_t v) { return BrokenFraction(problem, kept, v, scaled) > 0.5; };
  for (size_t i = 0; i < problem.views.size(); ++i) {
    for (size_t j = i + 1; j < problem.views.size(); ++j) {
      const View& vi = problem.views[i];
      const View& vj = problem.views[j];
      const size_t di = static_cast<size_t>(vi.dataset_index);
      const size_t dj = static_cast<size_t>(vj.dataset_index);
      const bool same_image =
          SamePose(vi.cam_from_target, vj.cam_from_target) ||
          (!names.pose_only && di < dataset.image_files.size() && dj < dataset.image_files.size() &&
           dataset.image_files[di] == dataset.image_files[dj]);
      const bool same_robot = SamePose(vi.base_from_tool, vj.base_from_tool);
      if (!same_image && !same_robot) continue;
      const bool breaks_i = breaks(i), breaks_j = breaks(j);
      const bool broken = breaks_i || breaks_j;
      const size_t odd = breaks_j || !breaks_i ? j : i;
      ReportDuplicate(dataset, names, i, j, same_image, same_robot, broken, odd, options, out);
    }
  }
}

}  // namespace

MotionCheck CheckMotions(const Dataset& dataset, const Problem& problem,
                         const ConsistencyOptions& consistency, const MotionCheckOptions& options) {
  MotionCheck out;
  // A wrong focal length scales the camera's depths as a wrong board size
  // scales its translations.
  const std::string camera_note =
      options.camera_contradicted
          ? "; but the known camera, which the views contradict (see its warning), scales the "
            "camera's translations too: fix the camera first"
          : "";
  const Diagnosis d = DiagnoseMotions(dataset, problem, consistency);
  if (d.inconsistent) {
    UseDiagnosis(d, options, camera_note, &out);
    return out;
  }
  CheckBoardScale(dataset, problem, consistency, options, camera_note, &out);
  ConsistencyOptions scaled = consistency;
  scaled.camera_scale = out.camera_scale;
  const ViewNames names(dataset, problem);
  CheckSwap(dataset, problem, scaled, options, names, &out);
  CheckDuplicates(dataset, problem, scaled, options, names, &out);
  return out;
}

}  // namespace rwhe
