// A solver built outside the tree and loaded at run time, to prove that
// `calibrate --plugin librwhe_test_plugin.so` registers a method:
//   calibrate --dataset ... --plugin librwhe_test_plugin.so --methods test.external_park
// Park-Martin's closed form (Kabsch on motion axes, then linear translation),
// written with core helpers only.
#include "rwhe/solver.h"

#include <Eigen/SVD>

namespace {

class ExternalParkSolver : public rwhe::Solver {
 public:
  rwhe::SolverTraits Traits() const override { return rwhe::SolverTraits(); }
  void Solve(const rwhe::SolverOptions&, const rwhe::Problem& problem,
             rwhe::Estimate* estimate, rwhe::SolverSummary* summary) const override {
    const auto motions = rwhe::ConsecutiveMotions(problem);
    if (motions.size() < 2) {
      summary->success = false;
      summary->message = "needs at least 3 views";
      return;
    }
    rwhe::Mat3 m = rwhe::Mat3::Zero();
    Eigen::MatrixXd c(3 * motions.size(), 3);
    Eigen::VectorXd d(3 * motions.size());
    for (const auto& mo : motions) {
      m += rwhe::AxisAngleFromRotation(mo.tool_j_from_tool_i.linear()) *
           rwhe::AxisAngleFromRotation(mo.cam_j_from_cam_i.linear()).transpose();
    }
    const rwhe::Mat3 r = rwhe::NearestRotation(m);
    for (size_t k = 0; k < motions.size(); ++k) {
      const auto& mo = motions[k];
      c.block<3, 3>(3 * k, 0) = mo.tool_j_from_tool_i.linear() - rwhe::Mat3::Identity();
      d.segment<3>(3 * k) = r * mo.cam_j_from_cam_i.translation() - mo.tool_j_from_tool_i.translation();
    }
    const rwhe::Vec3 t = c.colPivHouseholderQr().solve(d);
    estimate->tool_from_cam = rwhe::MakeRigid(r, t);
    estimate->base_from_target.reset();
    summary->success = true;
    summary->message = "external test plugin";
  }
};

}  // namespace

RWHE_REGISTER_SOLVER(ExternalParkSolver, "test.external_park");
