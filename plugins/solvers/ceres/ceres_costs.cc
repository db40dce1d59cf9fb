// The non-template cost factories of ceres_costs.h, compiled once here:
// defined in the header, their AutoDiffCostFunction and
// CornerReprojectionCost instantiations were compiled again in every file
// that includes it (about 9 s of CPU each).
#include "ceres_costs.h"

#include <utility>

namespace rwhe {
namespace ceres_costs {

ceres::CostFunction* NewZc2OriginCost(const Rigid& base_from_tool, const Rigid& cam_from_target,
                                      bool scaled) {
  if (scaled) {
    using Cost = BoardScaled<Zc2OriginCost>;
    return new ceres::AutoDiffCostFunction<Cost, 3, 1, 4, 3, 3>(
        new Cost{{base_from_tool, cam_from_target}});
  }
  return new ceres::AutoDiffCostFunction<Zc2OriginCost, 3, 4, 3, 3>(
      new Zc2OriginCost(base_from_tool, cam_from_target));
}

ceres::CostFunction* NewMotionReprojectionCost(const Mat3& K, const Rigid& tool_j_from_tool_i,
                                               Corners corners, bool fit_board_scale) {
  return new CornerReprojectionCost<MotionReprojectionCost>(
      MotionReprojectionCost(K, tool_j_from_tool_i, std::move(corners)), fit_board_scale);
}

ceres::CostFunction* NewViewReprojectionCost(const Mat3& K, const Rigid& base_from_tool,
                                             Corners corners, bool log_cosh, bool fit_board_scale) {
  return new CornerReprojectionCost<ViewReprojectionCost>(
      ViewReprojectionCost(K, base_from_tool, std::move(corners), log_cosh), fit_board_scale);
}

ceres::CostFunction* NewNoisyRobotReprojectionCost(const Mat3& K, const Rigid& base_from_tool,
                                                   Corners corners, bool inverse, double sigma_px,
                                                   bool fit_board_scale) {
  return new CornerReprojectionCost<NoisyRobotReprojectionCost>(
      NoisyRobotReprojectionCost(K, base_from_tool, std::move(corners), inverse, sigma_px),
      fit_board_scale);
}

ceres::CostFunction* NewRobotNoisePrior(const Eigen::Matrix<double, 6, 1>& mean,
                                        const Eigen::Matrix<double, 6, 1>& inv_sigma) {
  return new ceres::AutoDiffCostFunction<RobotNoisePrior, 6, 6>(
      new RobotNoisePrior(mean, inv_sigma));
}

ceres::CostFunction* NewViewCameraReprojectionCost(const CameraModel& model,
                                                   const Rigid& base_from_tool, Corners corners,
                                                   bool fit_board_scale) {
  return new CornerReprojectionCost<ViewCameraReprojectionCost>(
      ViewCameraReprojectionCost(model, base_from_tool, std::move(corners)), fit_board_scale);
}

}  // namespace ceres_costs
}  // namespace rwhe
