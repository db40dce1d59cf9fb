// Motion consistency: for a rigid X, every relative motion of the tool and
// of the camera is the same screw seen from two frames, A_ij X = X B_ij, so
// their rotation angles agree, and so do their pitches (the translation
// along the rotation axis, d = t . axis: conjugation moves the axis but not
// the angle or the slide along it). A view whose pairs break that with most
// other views has a robot pose that does not belong to its image (misaligned
// files, a flipped detection); PrepareProblem names it and fixes or drops it.
// A view off by a few centimetres changes the pitch only along each motion's
// axis; the loop-residual rule (DropLoopOutliers) catches it instead.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "rwhe/detect_views.h"
#include "rwhe/problem.h"

namespace rwhe {

struct ConsistencyOptions {
  // |angle(A_ij) - angle(B_ij)| above this counts as a broken pair.
  double angle_tol_deg = 1.0;
  // Pitches are compared for motions rotating more than this (the axis, and
  // so d, is undefined for a pure translation).
  double pitch_min_angle_deg = 5.0;
  // |d(A_ij) - d(B_ij)| above pitch_tol_m + pitch_tol_rel * |t(B_ij)| breaks
  // the pair (the camera's translation noise grows with its motion and its
  // distance to the board). Measured on 8 datasets, see consistency.cc.
  double pitch_tol_m = 0.003;
  double pitch_tol_rel = 0.01;
  // CountBrokenPairs: axis-angle misfit to one common R_X, relative part.
  double axis_tol_rel = 0.05;
  // Loop-residual rule: a view whose |A_i X B_i - Z| exceeds loop_sigmas
  // robust sigmas (median + MAD over the views) and the floor is dropped.
  bool check_loop = true;
  double loop_sigmas = 6.0;
  double loop_floor_m = 0.008;
  double loop_floor_deg = 0.5;
  // The camera's translations are multiplied by this before every check
  // (the pairs' pitches, the X of EstimateToolFromCam, the loop residuals),
  // so that views are judged as if the board's size were right: 1 / the
  // factor of FitCameraScale when the board's scale is off, 1 otherwise.
  double camera_scale = 1.0;
};

// The screw of a rigid motion: rotation angle (rad, [0, pi]), unit axis (any
// unit vector for angle 0) and pitch d = translation . axis (metres).
struct Screw {
  double angle = 0.0;
  Vec3 axis = Vec3::UnitZ();
  double pitch = 0.0;
};
Screw ScrewOf(const Rigid& motion);

// The two invariants of the motion between views i and j:
// A_ij = inv(A_j) A_i against B_ij = B_j inv(B_i).
struct PairCheck {
  double angle_a = 0.0, angle_b = 0.0;  // rad
  double pitch_a = 0.0, pitch_b = 0.0;  // m
  double translation_b = 0.0;           // |t(B_ij)|, m
  bool pitch_compared = false;          // both angles above pitch_min_angle_deg
  double pitch_tol = 0.0;               // m, the tolerance applied
  bool angle_broken = false;
  bool pitch_broken = false;
  bool Broken() const { return angle_broken || pitch_broken; }
};
PairCheck CheckPair(const View& vi, const View& vj, const ConsistencyOptions& options);

// Share of the other kept views with which view v breaks either invariant.
double BrokenFraction(const Problem& problem, const std::vector<bool>& kept, size_t v,
                      const ConsistencyOptions& options);
// Share of all pairs i < j of the problem's views that break: either
// invariant, or the map of the camera's rotation axis onto the tool's by one
// common R_X fitted to all pairs (|alpha_A - R_X alpha_B| of the axis-angle
// vectors over angle_tol_deg + axis_tol_rel * angle). Inverted robot poses
// keep both invariants and break only this. angle_broken: of them, those that
// break the angle.
struct PairCount {
  int pairs = 0;
  int broken = 0;
  int angle_broken = 0;
  double Fraction() const { return pairs ? static_cast<double>(broken) / pairs : 0.0; }
};
PairCount CountBrokenPairs(const Problem& problem, const ConsistencyOptions& options);

// Indices of views that break the invariants with more than half of the others.
struct ConsistencyReport {
  std::vector<int> bad_views;
  std::vector<double> bad_fraction;  // per bad view: share of its pairs that break
};
ConsistencyReport CheckMotionConsistency(const Problem& problem, double tol_deg);
ConsistencyReport CheckMotionConsistency(const Problem& problem, const ConsistencyOptions& options);

// Repeatedly takes the view that breaks the invariants with the largest
// share (over half) of the others; `alternative(v, &view)` may offer another
// reading of view v (the corner order reversed), kept when it fits, with
// `alternative_note` in `corrected`. Otherwise the view is dropped with the
// reason. Removes the dropped views from `problem`.
using AlternativeView = std::function<bool(size_t v, View* alternative)>;
void EnforceConsistency(Problem* problem, const ConsistencyOptions& options,
                        const AlternativeView& alternative, const std::string& alternative_note,
                        std::vector<DroppedView>* dropped, std::vector<CorrectedView>* corrected);

// A closed-form X from all pairs of views rotating more than 5 degrees that
// keep both invariants: rotation by Procrustes on the screw axes (axis_A =
// R_X axis_B, weighted by the angle), translation by linear least squares
// (R_A - I) t_X = R_X t_B - t_A. Returns false when fewer than two motions
// with non-parallel axes remain.
bool EstimateToolFromCam(const Problem& problem, const ConsistencyOptions& options,
                         Rigid* tool_from_cam);

// Per view: how far A_i X B_i is from Z (the chordal average of them all),
// translation at the centre of the view's board corners (the board origin
// for pose-only data), metres, and rotation, rad.
struct LoopResiduals {
  std::vector<double> translation;
  std::vector<double> rotation;
};
// camera_scale: as ConsistencyOptions::camera_scale (the board's corners
// and the camera's translations scaled by it).
LoopResiduals ComputeLoopResiduals(const Problem& problem, const Rigid& tool_from_cam,
                                   double camera_scale = 1.0);

// The loop-residual rule (options.check_loop): X from EstimateToolFromCam,
// Z by the chordal average; drops the view with the largest residual over
// max(floor, median + loop_sigmas * 1.4826 MAD) in translation or rotation,
// then solves again and repeats while one is found (at most a quarter of
// the views). Removes the dropped views from `problem`.
void DropLoopOutliers(Problem* problem, const ConsistencyOptions& options,
                      std::vector<DroppedView>* dropped);

// The board's scale as the motions see it. For a rigid X the camera's
// translations are the robot's seen from another frame: with the board's
// size wrong by a factor f (a square_size mistyped, a board printed at the
// wrong scale) every camera translation is f times the truth, so along each
// motion's screw axis pitch(B_ij) = f pitch(A_ij), and in full
// (R_A - I) t_X + t_A = R_X t_B / f. The fit: R_X by Kabsch on the motions'
// rotation axes (scale-free), a robust start from the pitches (the weighted
// median of pitch(B) / pitch(A), weights |pitch(A)| over the pitch
// tolerance), then (t_X, 1 / f) by least squares on the pairs whose pitches
// agree at that start, twice. Its 1-sigma is the jackknife over the views
// (the pairs share views and are not independent). Pairs turning less than
// pitch_min_angle_deg or more than 170 deg, or whose angles disagree, are
// not used. Unobservable when every motion orbits one point (the distance
// to it trades against the scale): the sigma then says so.
//   Example: sim_franka with square_size 0.045 (1.8 x 0.025): factor 1.80,
//   square_size / factor = 0.0250.
struct ScaleFit {
  bool valid = false;   // at least 3 views and 6 pairs with pitches to fit
  double factor = 1.0;  // f: the camera's translations are f times the robot's
  double sigma = kNaN;  // 1-sigma of f
  int pairs = 0;        // pairs whose pitches were compared
  int agree = 0;        // of them, pitches agreeing (within the tolerance) at f
  int agree_given = 0;  // of them, pitches agreeing at f = 1
  // t_X (eye-in-hand form) fitted with f and with f = 1: how far the board's
  // scale moves X's translation, metres.
  double x_shift_m = kNaN;
};
ScaleFit FitCameraScale(const Problem& problem, const ConsistencyOptions& options);

// Throws InputError (naming `source`) when the robot's rotations cannot
// determine X: fewer than two motions rotating about non-parallel axes.
void CheckMotionNotDegenerate(const Problem& problem, const std::string& source);

}  // namespace rwhe
