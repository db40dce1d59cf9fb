// The problem's own helpers (rwhe/problem.h): the perturbation convention of
// the error bars, consecutive motions, Z as the chordal mean of A_i X B_i,
// and the names of the uncertainty sources. (metrics_test.cc checks A_ij X =
// X B_ij on a generated scene; scenarios/board_scale_fit_test.cc checks
// ScaleBoard.)
#include "rwhe/problem.h"

#include <catch2/catch.hpp>
#include <string>

#include "rwhe/sim/synthetic.h"
#include "test_util.h"

using namespace rwhe;
using rwhe_test::RigidNear;

TEST_CASE("PerturbationOf: dtheta and dt of R = R_c Exp(dtheta), t = t_c + dt", "[problem]") {
  const Rigid center =
      MakeRigid(RotationFromAxisAngle(Vec3(0.4, -1.1, 0.7)), Vec3(0.25, -0.5, 1.25));
  const Vec3 dtheta(0.01, -0.02, 0.015);
  const Vec3 dt(0.003, 0.001, -0.002);
  const Rigid t =
      MakeRigid(center.linear() * RotationFromAxisAngle(dtheta), center.translation() + dt);
  const Vec6 d = PerturbationOf(center, t);
  CHECK((d.head<3>() - dtheta).norm() < 1e-12);
  CHECK((d.tail<3>() - dt).norm() < 1e-12);
  // About the center's own axes, not the parent's: a turn applied on the
  // left (in the parent frame) shows as the same turn seen from the center.
  const Rigid left =
      MakeRigid(RotationFromAxisAngle(dtheta) * center.linear(), center.translation());
  CHECK((PerturbationOf(center, left).head<3>() - center.linear().transpose() * dtheta).norm() <
        1e-12);
  CHECK(PerturbationOf(center, center).norm() < 1e-14);
  CHECK(std::string(UncertaintySourceName(UncertaintySource::kJacobian)) == "jacobian");
  CHECK(std::string(UncertaintySourceName(UncertaintySource::kJackknife)) == "jackknife");
}

TEST_CASE("ConsecutiveMotions: A_ij = inv(A_j) A_i and B_ij = B_j inv(B_i) of each next pair",
          "[problem]") {
  SceneSpec spec;
  spec.num_views = 5;
  const Problem p = MakeSyntheticProblem(spec);
  const std::vector<Motion> motions = ConsecutiveMotions(p);
  REQUIRE(motions.size() == 4);
  for (size_t k = 0; k < motions.size(); ++k) {
    INFO("motion " << k);
    const Motion& m = motions[k];
    CHECK(m.i == static_cast<int>(k));
    CHECK(m.j == static_cast<int>(k + 1));
    const View& vi = p.views[k];
    const View& vj = p.views[k + 1];
    // A_ij carries tool_i to tool_j: A_j A_ij = A_i; B_ij B_i = B_j.
    CHECK_THAT(vj.base_from_tool * m.tool_j_from_tool_i,
               RigidNear(vi.base_from_tool, 1e-12, 1e-12));
    CHECK_THAT(m.cam_j_from_cam_i * vi.cam_from_target,
               RigidNear(vj.cam_from_target, 1e-12, 1e-12));
  }
  Problem one = p;
  one.views.resize(1);
  CHECK(ConsecutiveMotions(one).empty());
  CHECK(ConsecutiveMotions(Problem()).empty());
}

TEST_CASE("AverageBaseFromTarget: the chordal mean of A_i X B_i", "[problem]") {
  const Rigid x = MakeRigid(RotationFromAxisAngle(Vec3(0.2, 0.1, -0.3)), Vec3(0.05, 0.0, 0.1));
  const Rigid z = MakeRigid(RotationFromAxisAngle(Vec3(3.0, 0.2, 0.1)), Vec3(0.9, -0.1, 0.02));
  const Rigid a0 = MakeRigid(RotationFromAxisAngle(Vec3(0.1, 0.5, 0.2)), Vec3(0.4, 0.1, 0.6));
  const Rigid a1 = MakeRigid(RotationFromAxisAngle(Vec3(-0.3, 0.2, 0.4)), Vec3(0.5, -0.2, 0.5));
  // Two views whose A_i X B_i are Z turned by +-2 deg about its x axis and
  // moved by +-3 mm: the mean is Z (the rotations' sum projects back onto
  // Z's, the translations cancel).
  const Rigid plus = MakeRigid(RotationFromAxisAngle(Vec3(Rad(2.0), 0, 0)), Vec3(0.003, 0, 0));
  const Rigid minus = MakeRigid(RotationFromAxisAngle(Vec3(-Rad(2.0), 0, 0)), Vec3(-0.003, 0, 0));
  Problem p;
  p.views.resize(2);
  p.views[0].base_from_tool = a0;
  p.views[0].cam_from_target = x.inverse() * a0.inverse() * z * plus;
  p.views[1].base_from_tool = a1;
  p.views[1].cam_from_target = x.inverse() * a1.inverse() * z * minus;
  CHECK_THAT(AverageBaseFromTarget(p, x), RigidNear(z, 1e-12, 1e-12));
  // One view: its own A X B.
  p.views.resize(1);
  CHECK_THAT(AverageBaseFromTarget(p, x), RigidNear(z * plus, 1e-12, 1e-12));
}
