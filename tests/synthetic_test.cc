// The synthetic scenes with a known answer (rwhe/sim/synthetic.h).
#include "rwhe/sim/synthetic.h"

#include <catch2/catch.hpp>

#include "rwhe/problem.h"
#include "rwhe/rigid.h"
#include "test_util.h"

using namespace rwhe;
using rwhe_test::RigidNear;

TEST_CASE("synthetic scene closes the loop A X B = Z", "[core][synthetic]") {
  SceneSpec spec;
  spec.num_views = 10;
  const Problem p = MakeSyntheticProblem(spec);
  REQUIRE(p.views.size() == 10);
  for (const View& v : p.views) {
    const Rigid z = v.base_from_tool * spec.tool_from_cam * v.cam_from_target;
    CHECK_THAT(z, RigidNear(spec.base_from_target, 1e-12, 1e-12));
    CHECK(v.pixels.size() == static_cast<size_t>(spec.board.NumCorners()));
  }
  // Relative motions satisfy A_ij X = X B_ij.
  for (const Motion& m : ConsecutiveMotions(p)) {
    const Rigid lhs = m.tool_j_from_tool_i * spec.tool_from_cam;
    const Rigid rhs = spec.tool_from_cam * m.cam_j_from_cam_i;
    CHECK_THAT(lhs, RigidNear(rhs, 1e-12, 1e-12));
  }
  CHECK_THAT(AverageBaseFromTarget(p, spec.tool_from_cam),
             RigidNear(spec.base_from_target, 1e-12, 1e-12));
}
