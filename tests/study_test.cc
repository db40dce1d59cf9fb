// The noisy study (rwhe/study.h, tools/study): the noise each trial draws,
// determinism across threads and shards, and failed trials counted rather
// than averaged.
#include "rwhe/study.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "rwhe/sim/synthetic.h"
#include "rwhe/solver.h"
#include "test_util.h"

namespace {

// Fails when the first robot pose's noisy x (in micrometres) is odd, so that
// about half the noisy trials fail; otherwise answers with the truth's X
// perturbed by that pose's noise.
class FlakySolver final : public rwhe::Solver {
 public:
  rwhe::SolverTraits Traits() const override {
    rwhe::SolverTraits t;
    t.formulation = rwhe::Formulation::kAXXB;
    return t;
  }
  void Solve(const rwhe::SolverOptions&, const rwhe::Problem& problem, rwhe::Estimate* estimate,
             rwhe::SolverSummary* summary) const override {
    const double um = problem.views[0].base_from_tool.translation().x() * 1e6;
    if (static_cast<long long>(std::floor(um)) % 2 != 0) {
      summary->success = false;
      summary->message = "flaky: odd micrometre";
      return;
    }
    estimate->tool_from_cam = rwhe::DefaultToolFromCam();
    summary->success = true;
    summary->message = "ok";
  }
};
RWHE_REGISTER_SOLVER(FlakySolver, "test.flaky");

rwhe::Problem Scene(int views = 10) {
  rwhe::SceneSpec spec;
  spec.num_views = views;
  spec.seed = 7;
  return rwhe::MakeSyntheticProblem(spec);
}

rwhe::GroundTruth Truth() {
  rwhe::GroundTruth t;
  t.tool_from_cam = rwhe::DefaultToolFromCam();
  t.base_from_target = rwhe::DefaultBaseFromTarget();
  return t;
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST_CASE("study: a noise-free trial reproduces the clean problem", "[study]") {
  const rwhe::Problem clean = Scene();
  rwhe::StudyOptions o;
  rwhe::NoiseRng rng(1);
  const rwhe::Problem p = rwhe::NoisyProblem(clean, 0.0, o, &rng);
  for (size_t i = 0; i < clean.views.size(); ++i) {
    CHECK(p.views[i].base_from_tool.isApprox(clean.views[i].base_from_tool, 1e-15));
    // PnP on exact pixels gives the pose the pixels came from.
    CHECK(p.views[i].cam_from_target.isApprox(clean.views[i].cam_from_target, 1e-7));
  }
}

TEST_CASE("study: pixel noise has the asked sigma, and robot noise is N * base_from_tool",
          "[study]") {
  rwhe::Problem clean = Scene(30);
  // A lens with distortion, and the raw corners it would have detected.
  clean.camera->dist = {-0.1, 0.02, 0.001, -0.0005};
  for (rwhe::View& v : clean.views) {
    v.raw_pixels.clear();
    for (const rwhe::Vec3& p : v.target_points) {
      rwhe::Vec2 raw;
      REQUIRE(clean.camera->Project(v.cam_from_target * p, &raw));
      v.raw_pixels.push_back(raw);
    }
  }
  rwhe::StudyOptions o;
  rwhe::NoiseRng rng(3);
  const rwhe::Problem p = rwhe::NoisyProblem(clean, 0.5, o, &rng);
  double sum = 0.0, sum2 = 0.0;
  int n = 0;
  for (size_t i = 0; i < clean.views.size(); ++i) {
    for (size_t k = 0; k < clean.views[i].pixels.size(); ++k) {
      const rwhe::Vec2 d = p.views[i].pixels[k] - clean.views[i].pixels[k];
      for (int c = 0; c < 2; ++c, ++n) sum += d[c], sum2 += d[c] * d[c];
      // The raw corner is the noisy pixel, distorted again.
      rwhe::Vec2 back;
      const rwhe::Mat3& K = clean.camera->K;
      const rwhe::Vec2 raw = p.views[i].raw_pixels[k];
      REQUIRE(clean.camera->Undistort(
          rwhe::Vec2((raw.x() - K(0, 2)) / K(0, 0), (raw.y() - K(1, 2)) / K(1, 1)), &back));
      CHECK((rwhe::Vec2(K(0, 0) * back.x() + K(0, 2), K(1, 1) * back.y() + K(1, 2)) -
             p.views[i].pixels[k])
                .norm() < 1e-6);
    }
  }
  const double mean = sum / n, sigma = std::sqrt(sum2 / n - mean * mean);
  CHECK(std::abs(mean) < 5 * 0.5 / std::sqrt(n));
  CHECK(sigma == Approx(0.5).epsilon(0.05));

  // Robot noise on the left: N_i = noisy * inv(clean) has the model's angles.
  o.robot_noise.rot_sigma_deg = rwhe::Vec3(0.0, 0.0, 0.0);
  o.robot_noise.rot_mean_deg = rwhe::Vec3(0.5, 0.0, 0.0);  // yaw only
  o.robot_noise.trans_mean_m = rwhe::Vec3(0.001, 0.0, 0.0);
  const rwhe::Problem r = rwhe::NoisyProblem(clean, 0.0, o, &rng);
  for (size_t i = 0; i < clean.views.size(); ++i) {
    const rwhe::Rigid n_i = r.views[i].base_from_tool * clean.views[i].base_from_tool.inverse();
    const rwhe::Vec3 ypr = rwhe::YawPitchRollFromRotation(n_i.linear());
    CHECK(rwhe::Deg(ypr[0]) == Approx(0.5).epsilon(1e-9));
    CHECK(std::abs(ypr[1]) < 1e-12);
    CHECK((n_i.translation() - rwhe::Vec3(0.001, 0, 0)).norm() < 1e-12);
  }
  // On the tool side: inv(clean) * noisy.
  o.noise_side = rwhe::NoiseSide::kTool;
  const rwhe::Problem s = rwhe::NoisyProblem(clean, 0.0, o, &rng);
  const rwhe::Rigid n_0 = clean.views[0].base_from_tool.inverse() * s.views[0].base_from_tool;
  CHECK(rwhe::Deg(rwhe::YawPitchRollFromRotation(n_0.linear())[0]) == Approx(0.5).epsilon(1e-9));
}

namespace {

// The sum of squared reprojection errors of a view's pixels at a pose.
double ReprojectionCost(const rwhe::View& v, const rwhe::Mat3& K, const rwhe::Rigid& pose) {
  double cost = 0;
  for (size_t k = 0; k < v.target_points.size(); ++k) {
    const rwhe::Vec3 h = K * (pose * v.target_points[k]);
    cost += (v.pixels[k] - h.head<2>() / h.z()).squaredNorm();
  }
  return cost;
}

}  // namespace

TEST_CASE("study: a noisy view's PnP ends where OpenCV's IPPE + LM does, lower", "[study]") {
  // The trials refine each pose by Gauss-Newton from the clean one. OpenCV's
  // solvePnP (IPPE) + solvePnPRefineLM stops at FLT_EPSILON steps: the two
  // poses agree to its precision, and ours never costs more.
  const rwhe::Problem clean = Scene(30);
  rwhe::StudyOptions o;
  o.robot_noise = rwhe::RobotPoseNoise::Study();
  double worst_angle = 0, worst_mm = 0;
  for (const double sigma : {0.25, 1.0, 3.0}) {
    rwhe::NoiseRng rng(11);
    const rwhe::Problem p = rwhe::NoisyProblem(clean, sigma, o, &rng);
    for (size_t i = 0; i < p.views.size(); ++i) {
      const rwhe::View& v = p.views[i];
      const rwhe::Mat3& K = p.camera->K;
      rwhe::Rigid cv_pose;
      REQUIRE(rwhe::PoseFromPixels(v.target_points, v.pixels, K, &cv_pose));
      // Moved by the noise, by much more than the agreement asked below.
      CHECK(rwhe::GeodesicAngle(v.cam_from_target.linear(),
                                clean.views[i].cam_from_target.linear()) > 1e-5);
      const double ours = ReprojectionCost(v, K, v.cam_from_target);
      CHECK(ours <= ReprojectionCost(v, K, cv_pose) * (1 + 1e-13));
      worst_angle =
          std::max(worst_angle, rwhe::GeodesicAngle(v.cam_from_target.linear(), cv_pose.linear()));
      worst_mm = std::max(worst_mm,
                          1e3 * (v.cam_from_target.translation() - cv_pose.translation()).norm());
    }
  }
  CHECK(worst_angle < 1e-6);
  CHECK(worst_mm < 1e-4);
}

TEST_CASE("study: the same seed gives the same numbers on 1 and 2 threads", "[study]") {
  const rwhe::Problem clean = Scene();
  rwhe::StudyOptions o;
  o.methods = {"opencv.park", "opencv.shah", "ceres.rp1"};
  o.trials = 6;
  o.pixel_sigmas = {0.0, 0.5};
  o.robot_noise = rwhe::RobotPoseNoise::Study();
  o.threads = 1;
  const rwhe::StudyRun one = rwhe::RunStudy(clean, Truth(), o);
  o.threads = 2;
  const rwhe::StudyRun two = rwhe::RunStudy(clean, Truth(), o);
  REQUIRE(one.samples.size() == 2);
  for (size_t l = 0; l < 2; ++l) {
    for (const std::string& m : o.methods) {
      const auto& a = one.samples[l].at(m);
      const auto& b = two.samples[l].at(m);
      REQUIRE(a.size() == 6);
      REQUIRE(b.size() == 6);
      for (size_t t = 0; t < a.size(); ++t) {
        CHECK(a[t].trial == static_cast<int>(t));
        CHECK(a[t].ok);
        CHECK(SameBits(a[t].metrics.e_at_mm, b[t].metrics.e_at_mm));
        CHECK(SameBits(a[t].metrics.rrmse_px, b[t].metrics.rrmse_px));
      }
    }
  }
  // Noise makes the errors grow with the pixel sigma.
  CHECK(rwhe::Summarize(one.samples[1].at("ceres.rp1")).rrmse_px.mean >
        rwhe::Summarize(one.samples[0].at("ceres.rp1")).rrmse_px.mean);
}

TEST_CASE("study: a method that fails in some trials is counted, not averaged", "[study]") {
  const rwhe::Problem clean = Scene();
  rwhe::StudyOptions o;
  o.methods = {"test.flaky"};
  o.trials = 40;
  o.robot_noise = rwhe::RobotPoseNoise::Study();
  const rwhe::StudyRun run = rwhe::RunStudy(clean, Truth(), o);
  const auto& outcomes = run.samples[0].at("test.flaky");
  int failed = 0;
  std::vector<double> e_at;
  for (const rwhe::TrialOutcome& t : outcomes) {
    if (t.ok) {
      e_at.push_back(t.metrics.e_at_mm);
    } else {
      ++failed;
      CHECK(std::isnan(t.metrics.e_at_mm));
    }
  }
  REQUIRE(failed > 5);
  REQUIRE(failed < 35);
  const rwhe::StudySummary s = rwhe::Summarize(outcomes);
  CHECK(s.failed == failed);
  CHECK(s.ok == 40 - failed);
  CHECK(s.failures.at("failed: flaky: odd micrometre") == failed);
  CHECK(s.e_at_mm.n == s.ok);
  // The answer is the truth's X: e_at is 0 for every ok trial, and no failed
  // trial enters the mean as a number.
  CHECK(s.e_at_mm.mean == Approx(0.0).margin(1e-9));
}

TEST_CASE("study: statistics are type-7 quantiles, NaN left out", "[study]") {
  const rwhe::Stat s = rwhe::Statistics({4, 1, 3, 2, rwhe::kNaN, 5});
  CHECK(s.n == 5);
  CHECK(s.mean == Approx(3));
  CHECK(s.median == Approx(3));
  CHECK(s.std == Approx(std::sqrt(2.5)));
  CHECK(s.p5 == Approx(1.2));
  CHECK(s.p95 == Approx(4.8));
  CHECK(rwhe::Statistics({}).n == 0);
}

TEST_CASE("study tool: 3 shards merged are the bytes of one run, on 1 or 2 threads",
          "[study][cli]") {
  const std::string dir = rwhe_test::TempDir("study_shards");
  const std::string base = "--dataset " + std::string(RWHE_SOURCE_DIR) +
                           "/datasets/sim_franka/dataset.yaml --trials 5 --pixel-sigma 0,0.5 "
                           "--methods opencv.park,ceres.rp1,test.none --quiet";
  // An unknown method is refused before any work, naming the known ones.
  rwhe_test::ToolRun r = rwhe_test::RunTool(RWHE_STUDY, base);
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("unknown solver 'test.none'"));
  const std::string args = base.substr(0, base.find(",test.none")) + " --quiet";
  // An output that cannot be written is refused before the trials run.
  r = rwhe_test::RunTool(RWHE_STUDY, args + " --json " + dir + "/no/such/folder/x.json");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("does not exist; create it first"));
  CHECK(rwhe_test::CountLines(r.err) == 1);
  r = rwhe_test::RunTool(RWHE_STUDY, "--dataset " + std::string(RWHE_SOURCE_DIR) +
                                         "/datasets/sim_franka/dataset.yaml --pixel-sigma 0,nan");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("'nan' is not a pixel sigma"));
  r = rwhe_test::RunTool(
      RWHE_STUDY, args + " --threads 1 --json " + dir + "/one.json --csv " + dir + "/one.csv");
  REQUIRE(r.code == 0);
  r = rwhe_test::RunTool(RWHE_STUDY, args + " --threads 2 --json " + dir + "/two.json");
  REQUIRE(r.code == 0);
  const std::string one = rwhe_test::ReadFile(dir + "/one.json");
  CHECK(one == rwhe_test::ReadFile(dir + "/two.json"));
  for (int k = 1; k <= 3; ++k) {
    r = rwhe_test::RunTool(RWHE_STUDY, args + " --shard " + std::to_string(k) + "/3 --json " + dir +
                                           "/s" + std::to_string(k) + ".json");
    REQUIRE(r.code == 0);
  }
  r = rwhe_test::RunTool(RWHE_STUDY, "merge " + dir + "/s1.json " + dir + "/s3.json " + dir +
                                         "/s2.json --quiet --json " + dir + "/merged.json");
  REQUIRE(r.code == 0);
  CHECK(rwhe_test::ReadFile(dir + "/merged.json") == one);
  // Two of three shards: refused, naming the fix.
  r = rwhe_test::RunTool(RWHE_STUDY, "merge " + dir + "/s1.json " + dir + "/s2.json --quiet");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("pass every shard of one run once"));

  const nlohmann::json j = nlohmann::json::parse(one);
  CHECK(j.at("trials") == 5);
  CHECK(j.at("levels").size() == 2);
  const nlohmann::json& rp1 = j.at("levels").at(1).at("methods").at("ceres.rp1");
  CHECK(rp1.at("ok") == 5);
  CHECK(rp1.at("failed") == 0);
  for (const char* key : {"e_rR_deg", "e_rt_mm", "rrmse_px", "e_aR_deg", "e_at_mm"}) {
    for (const char* stat : {"mean", "median", "std", "p95"}) {
      CHECK(rp1.at(key).at(stat).is_number());
    }
  }
  CHECK(j.at("robot_noise").at("rot_sigma_deg").at(0) == Approx(0.0177));
  // 1 header line and 2 levels x 2 methods.
  CHECK(rwhe_test::CountLines(rwhe_test::ReadFile(dir + "/one.csv")) == 5);
}

TEST_CASE("study tool: CS_synthetic_3 gives the same bytes on 1 and 2 threads", "[study][cli]") {
  if (!rwhe_test::RequireShared("CS_synthetic_3")) return;
  // The study's own dataset: its PnP once depended on the heap addresses of
  // the points (OpenCV's SIMD rounding), and so on the thread of a trial.
  const std::string dir = rwhe_test::TempDir("study_threads_cs3");
  const std::string args = "--dataset " + rwhe_test::SharedDataset("CS_synthetic_3") +
                           " --trials 4 --pixel-sigma 0.5 --methods opencv.park,ceres.zc1 --quiet";
  for (const char* t : {"1", "2"}) {
    REQUIRE(rwhe_test::RunTool(RWHE_STUDY,
                               args + " --threads " + t + " --json " + dir + "/t" + t + ".json")
                .code == 0);
  }
  CHECK(rwhe_test::ReadFile(dir + "/t1.json") == rwhe_test::ReadFile(dir + "/t2.json"));
}

TEST_CASE("study: the error of a trial is the truth as a perturbation of the estimate", "[study]") {
  const rwhe::Rigid est = rwhe::DefaultToolFromCam();
  const rwhe::Vec3 theta(0.001, -0.002, 0.003);
  const rwhe::Rigid truth = rwhe::MakeRigid(est.linear() * rwhe::RotationFromAxisAngle(theta),
                                            est.translation() + rwhe::Vec3(0.001, 0, -0.002));
  const rwhe::Vec6 d = rwhe::ErrorDegMm(est, truth);
  for (int k = 0; k < 3; ++k) CHECK(d[k] == Approx(rwhe::Deg(theta[k])).epsilon(1e-9));
  CHECK(d[3] == Approx(1.0).epsilon(1e-9));
  CHECK(std::abs(d[4]) < 1e-9);
  CHECK(d[5] == Approx(-2.0).epsilon(1e-9));

  // Two trials with error bars, one without, one failed: n = 2.
  std::vector<rwhe::TrialOutcome> t(4);
  for (rwhe::TrialOutcome& o : t) o.ok = true;
  t[0].tool_from_cam = rwhe::ErrorAndSigma{rwhe::Vec6::Constant(1.0), rwhe::Vec6::Constant(1.0)};
  t[1].tool_from_cam = rwhe::ErrorAndSigma{rwhe::Vec6::Constant(-3.0), rwhe::Vec6::Constant(1.0)};
  t[3].ok = false;
  t[3].tool_from_cam = t[0].tool_from_cam;
  const rwhe::UncertaintyCheck c = rwhe::CheckUncertainty(t, rwhe::Unknown::kToolFromCam);
  CHECK(c.n == 2);
  CHECK(c.predicted_sigma[0] == Approx(1.0));
  CHECK(c.empirical_sigma[0] == Approx(std::sqrt(8.0)));  // mean -1: (4 + 4) / 1
  CHECK(c.empirical_rms[0] == Approx(std::sqrt(5.0)));
  CHECK(c.coverage95 == Approx(0.5));  // |1| < 1.96, not |-3|
  CHECK(rwhe::CheckUncertainty(t, rwhe::Unknown::kBaseFromTarget).n == 0);
}

TEST_CASE("study: Park's jackknife error bars agree with the Monte-Carlo spread under pixel noise",
          "[study][uncertainty]") {
  // 24 generated views, 0.5 px of pixel noise, exact robot poses, 50 trials.
  // With fewer views the leave-one-view-out jackknife overstates the spread
  // (measured: Park's X and Z by up to 1.3-1.6x with 8 or 12 views, up to
  // 1.4x for Z with 20, within 1.3x from 24 on), as the delete-one jackknife
  // does when each view weighs much in the fit.
  const rwhe::Problem clean = Scene(24);
  rwhe::StudyOptions o;
  o.methods = {"opencv.park", "ceres.rp1"};
  o.trials = 50;
  o.pixel_sigmas = {0.5};
  o.uncertainty = true;
  o.threads = 2;
  const rwhe::StudyRun run = rwhe::RunStudy(clean, Truth(), o);
  // Park has no error bars of its own: every trial has the jackknife, for X
  // and for its chordal-average Z.
  for (const char* unknown : {"X", "Z"}) {
    INFO("opencv.park " << unknown);
    const rwhe::UncertaintyCheck c = rwhe::CheckUncertainty(
        run.samples[0].at("opencv.park"),
        unknown[0] == 'X' ? rwhe::Unknown::kToolFromCam : rwhe::Unknown::kBaseFromTarget);
    REQUIRE(c.n == 50);
    for (int k = 0; k < 6; ++k) {
      INFO("component " << k << ": predicted " << c.predicted_sigma[k] << ", empirical "
                        << c.empirical_sigma[k]);
      CHECK(c.predicted_sigma[k] / c.empirical_sigma[k] == Approx(1.0).margin(0.3));
    }
    INFO("coverage " << c.coverage95);
    CHECK(c.coverage95 >= 0.90);
    CHECK(c.coverage95 <= 0.99);
  }
  for (const rwhe::TrialOutcome& t : run.samples[0].at("opencv.park")) {
    CHECK(t.tool_from_cam->source == rwhe::UncertaintySource::kJackknife);
    CHECK(t.base_from_target->source == rwhe::UncertaintySource::kJackknife);
  }
  // rp1: its own (Jacobian) error bars when it gives them, else the
  // jackknife; either must agree with the spread.
  for (const rwhe::Unknown unknown :
       {rwhe::Unknown::kToolFromCam, rwhe::Unknown::kBaseFromTarget}) {
    const rwhe::UncertaintyCheck rp1 =
        rwhe::CheckUncertainty(run.samples[0].at("ceres.rp1"), unknown);
    if (rp1.n == 0) continue;
    INFO("ceres.rp1 " << (unknown == rwhe::Unknown::kToolFromCam ? "X" : "Z") << ", "
                      << (rp1.sources.count(rwhe::UncertaintySource::kJacobian)
                              ? rp1.sources.at(rwhe::UncertaintySource::kJacobian)
                              : 0)
                      << " trials with Jacobian bars");
    for (int k = 0; k < 6; ++k) {
      INFO("component " << k << ": predicted " << rp1.predicted_sigma[k] << ", empirical "
                        << rp1.empirical_sigma[k]);
      CHECK(rp1.predicted_sigma[k] / rp1.empirical_sigma[k] == Approx(1.0).margin(0.3));
    }
    INFO("coverage " << rp1.coverage95);
    CHECK(rp1.coverage95 >= 0.90);
    CHECK(rp1.coverage95 <= 0.99);
  }
}

TEST_CASE("study tool: --uncertainty adds uncertainty_check, merged shards give the same",
          "[study][cli][uncertainty]") {
  const std::string dir = rwhe_test::TempDir("study_uncertainty");
  const std::string args = "--dataset " + std::string(RWHE_SOURCE_DIR) +
                           "/datasets/sim_franka/dataset.yaml --trials 6 --pixel-sigma 0.5 "
                           "--robot-noise none --methods opencv.park,ceres.rp1 --quiet";
  rwhe_test::ToolRun r =
      rwhe_test::RunTool(RWHE_STUDY, args + " --uncertainty --json " + dir + "/one.json");
  REQUIRE(r.code == 0);
  for (int k = 1; k <= 2; ++k) {
    r = rwhe_test::RunTool(RWHE_STUDY, args + " --uncertainty --shard " + std::to_string(k) +
                                           "/2 --json " + dir + "/s" + std::to_string(k) + ".json");
    REQUIRE(r.code == 0);
  }
  r = rwhe_test::RunTool(RWHE_STUDY, "merge " + dir + "/s2.json " + dir +
                                         "/s1.json --quiet --json " + dir + "/merged.json");
  REQUIRE(r.code == 0);
  const std::string one = rwhe_test::ReadFile(dir + "/one.json");
  CHECK(rwhe_test::ReadFile(dir + "/merged.json") == one);
  // A shard with the check does not merge with one without it.
  r = rwhe_test::RunTool(RWHE_STUDY, args + " --shard 2/2 --json " + dir + "/plain2.json");
  REQUIRE(r.code == 0);
  r = rwhe_test::RunTool(RWHE_STUDY, "merge " + dir + "/s1.json " + dir + "/plain2.json --quiet");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("comes from another run"));
  // --folds needs --uncertainty; 1 or 2 folds give no jackknife.
  r = rwhe_test::RunTool(RWHE_STUDY, args + " --folds 4");
  CHECK(r.code == 2);
  r = rwhe_test::RunTool(RWHE_STUDY, args + " --uncertainty --folds 2");
  CHECK(r.code == 2);
  CHECK_THAT(r.err, Catch::Contains("--folds"));

  nlohmann::json j = nlohmann::json::parse(one);
  const nlohmann::json& park = j.at("levels").at(0).at("methods").at("opencv.park");
  const nlohmann::json& x = park.at("uncertainty_check").at("tool_from_cam");
  CHECK(x.at("n") == 6);
  for (const char* key : {"predicted_sigma", "empirical_sigma", "empirical_rms"}) {
    REQUIRE(x.at(key).size() == 6);
    for (const auto& v : x.at(key)) CHECK(v.is_number());
  }
  CHECK(x.at("coverage95").is_number());
  CHECK(park.at("uncertainty_check").at("base_from_target").at("n") == 6);
  CHECK(x.at("sources").at("jackknife") == 6);

  // Without the flag: no check, and every other number is the same.
  r = rwhe_test::RunTool(RWHE_STUDY, args + " --json " + dir + "/plain.json");
  REQUIRE(r.code == 0);
  const nlohmann::json plain = nlohmann::json::parse(rwhe_test::ReadFile(dir + "/plain.json"));
  CHECK(!plain.contains("uncertainty"));
  j.erase("uncertainty");
  for (auto& level : j.at("levels")) {
    for (auto& [method, m] : level.at("methods").items()) {
      CHECK(!plain.at("levels").at(0).at("methods").at(method).contains("uncertainty_check"));
      m.erase("uncertainty_check");
    }
  }
  CHECK(j == plain);
}

TEST_CASE("study: what cannot be run is refused before the trials", "[study][errors]") {
  rwhe::StudyOptions o;
  o.methods = {"opencv.park", "ceres.rp1"};
  o.pixel_sigmas = {0.0, 0.5};
  o.trials = 100;
  CHECK(o.Check().empty());
  const double hundred = rwhe::StudyMemoryBytes(o);
  o.trials = 200;
  CHECK(rwhe::StudyMemoryBytes(o) == Approx(2 * hundred).epsilon(1e-9));
  // Inside --trials' range, but no machine holds the outcomes.
  o.trials = 100000000;
  CHECK_THAT(o.Check(), Catch::Contains("100000000 trials x 2 pixel sigmas x 2 methods") &&
                            Catch::Contains("GB") && Catch::Contains("give at most"));
  // Pixel noise on camera poses only: never applied, so refused.
  rwhe::Problem poses = Scene(8);
  poses.camera.reset();
  for (rwhe::View& v : poses.views) v.pixels.clear();
  o.trials = 2;
  CHECK(rwhe::PixelNoiseProblem(Scene(8), o).empty());
  CHECK_THAT(rwhe::PixelNoiseProblem(poses, o), Catch::Contains("pixel sigma of 0.5 px"));
  CHECK_INPUT_ERROR(rwhe::RunStudy(poses, std::nullopt, o), "pixel sigma of 0.5", "images");
  o.pixel_sigmas = {0.0};
  CHECK(rwhe::PixelNoiseProblem(poses, o).empty());
}

TEST_CASE("study tool: pose-only pixel levels, a run too large, malformed JSON: one line",
          "[study][cli][errors]") {
  const std::string dir = rwhe_test::TempDir("study_refused");
  const std::string manifest = rwhe_test::WritePoseOnlyDataset(dir, Scene(8));
  const std::string base = "--dataset " + manifest + " --methods opencv.park --quiet ";
  rwhe_test::ToolRun r = rwhe_test::RunTool(RWHE_STUDY, base + "--trials 2 --pixel-sigma 0,5");
  CHECK(r.code == 2);
  CHECK(rwhe_test::CountLines(r.err) == 1);
  CHECK_THAT(r.err, Catch::Contains("--pixel-sigma 0,5") && Catch::Contains("camera poses only") &&
                        Catch::Contains("--robot-noise"));
  // Not given: pose-only data runs its one level, robot noise alone.
  r = rwhe_test::RunTool(RWHE_STUDY, base + "--trials 2 --json " + dir + "/run.json");
  REQUIRE(r.code == 0);
  const nlohmann::json run = nlohmann::json::parse(rwhe_test::ReadFile(dir + "/run.json"));
  CHECK(run.at("levels").size() == 1);
  r = rwhe_test::RunTool(RWHE_STUDY, base + "--trials 100000000 --pixel-sigma 0");
  CHECK(r.code == 2);
  CHECK(rwhe_test::CountLines(r.err) == 1);
  CHECK_THAT(r.err, Catch::Contains("GB") && Catch::Contains("give at most"));
  std::ofstream(dir + "/not_run.json") << "{\"a\": 1}";
  std::ofstream(dir + "/levels.json") << "{\"levels\": [1, 2]}";
  for (const std::string& args :
       {"plot " + dir + "/not_run.json --plot " + dir + "/p.svg",
        "plot " + dir + "/levels.json --plot " + dir + "/p.svg",
        "merge " + dir + "/not_run.json --quiet", "merge " + dir + "/levels.json --quiet"}) {
    INFO(args);
    r = rwhe_test::RunTool(RWHE_STUDY, args);
    CHECK(r.code == 2);
    CHECK(rwhe_test::CountLines(r.err) == 1);
    CHECK_THAT(r.err, Catch::Contains(dir) && !Catch::Contains("internal error"));
  }
  std::filesystem::remove_all(dir);
}
