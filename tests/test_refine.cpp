// Tests of aerom::refine and `aerom plan`: end-to-end planning of small cases, exact end
// conditions, and bad case files.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "aerom/refine.hpp"
#include "test_support.hpp"

namespace aerom {
namespace {

namespace fs = std::filesystem;
constexpr double kDeg = M_PI / 180.0;

class PlanCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("aerom_plan_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string writeCase(const std::string& body) {
    const fs::path p = dir_ / "case.yaml";
    std::ofstream(p) << "robot: " << test::paperRobotPath() << "\n" << body;
    return p.string();
  }
  static nlohmann::json readJson(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return nlohmann::json::parse(s.str());
  }
  fs::path dir_;
};

// Paper case 2 inputs with a tiny swarm: a whole plan in well under a second.
const std::string kSmallCase = R"(name: small
mode: free
q0_deg: [5, -10, 10, 20, -10, -20]
qf_deg: [-10, -20, 0, 0, 0, -40]
T_s: 20
limits:
  qdot_max_deg_s: 10
  qddot_max_deg_s2: 5
search:
  particles: 6
  iterations: 15
  threads: 1
integrator:
  steps: 20
  quadrature_panels: 5
refine:
  candidates: 1
  steps: 30
  quadrature_panels: 6
)";

TEST_F(PlanCli, SmallCaseEndToEnd) {
  const std::string c = writeCase(kSmallCase);
  const fs::path out = dir_ / "out";
  const auto r = test::runAerom("plan " + c + " --out " + out.string() + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"summary.json", "trajectory.csv", "convergence.csv"}) EXPECT_TRUE(fs::exists(out / f)) << f;
  const auto s = readJson(out / "summary.json");
  EXPECT_EQ(s["case"], "small");
  EXPECT_EQ(s["formulation"], "paper");
  EXPECT_EQ(s["degree"], 5);
  // Paper formulation: refine lands exactly on q_f (dq = x - q_f = 0 in floating point); the
  // requirement is |dq| < 1e-12 deg.
  for (const auto& v : s["dq_deg"]) EXPECT_LT(std::abs(v.get<double>()), 1e-12);
  // Zero end velocities and accelerations, exactly (P3 = P4 = P5).
  for (const auto& v : s["qdot_final_deg_s"]) EXPECT_EQ(v.get<double>(), 0.0);
  for (const auto& v : s["qddot_final_deg_s2"]) EXPECT_EQ(v.get<double>(), 0.0);
  EXPECT_TRUE(s["limits"]["respected"].get<bool>());
  EXPECT_GT(s["cost"]["gamma1"].get<double>(), 0.0);
  EXPECT_GT(s["cost"]["gamma2"].get<double>(), 0.0);
  EXPECT_EQ(s["search"]["evaluations"].get<long>(), 6L * 16);
  // The base really moved (free-floating), and the reported integration kept the CoM fixed.
  EXPECT_GT(s["base_disturbance"]["peak_attitude_deg"].get<double>(), 0.1);
  EXPECT_LT(s["report_integration"]["system_com_drift_m"].get<double>(), 1e-9);
}

TEST_F(PlanCli, BadCaseFilesNameTheFieldAndLeaveNothing) {
  struct Bad {
    std::string edit_from, edit_to, field;
  };
  const std::vector<Bad> cases = {
      {"mode: free\n", "", "mode: missing"},
      {"T_s: 20", "T_s: 0", "T_s: must be > 0"},
      {"T_s: 20", "T_s: -1", "T_s: must be > 0"},
      {"T_s: 20", "T_s: twenty", "T_s: expected a number"},
      {"q0_deg: [5, -10, 10, 20, -10, -20]", "q0_deg: [5, -10, 10, 20, -10, 175]", "q0_deg: joint 6 outside the limits"},
      {"q0_deg: [5, -10, 10, 20, -10, -20]", "q0_deg: [5, -10, 10]", "q0_deg: expected a list of 6 numbers"},
      {"  particles: 6", "  particles: six", "search.particles: expected an integer"},
      {"  particles: 6", "  particle: 6", "search.particle: unknown key"},
      {"name: small", "name: small\ncolour: blue", "colour: unknown key"},
      {"  qdot_max_deg_s: 10", "  qdot_max_deg_s: -10", "limits.qdot_max_deg_s: must be > 0"},
      {"mode: free", "mode: floating", "mode: 'floating' is not one of"},
  };
  for (const auto& b : cases) {
    std::string body = kSmallCase;
    const auto pos = body.find(b.edit_from);
    ASSERT_NE(pos, std::string::npos) << b.edit_from;
    body.replace(pos, b.edit_from.size(), b.edit_to);
    const std::string c = writeCase(body);
    const fs::path out = dir_ / "out";
    const auto r = test::runAerom("plan " + c + " --out " + out.string() + " --quiet");
    EXPECT_NE(r.exit_code, 0) << b.field;
    EXPECT_NE(r.output.find(c), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(b.field), std::string::npos) << "want '" << b.field << "' in: " << r.output;
    EXPECT_FALSE(fs::exists(out)) << "a failed plan must leave nothing: " << b.field;
  }
}

TEST_F(PlanCli, CostCommandPrintsEveryTerm) {
  const std::string c = writeCase(kSmallCase);
  const auto r = test::runAerom("cost --trajectory " + test::sourcePath("examples/trajectories/case2_quintic.json") +
                                " --case " + c);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* term : {"Gamma_1", "Gamma_2", "Gamma ", "dq (deg)", "dchi_b", "limits", "fitness"})
    EXPECT_NE(r.output.find(term), std::string::npos) << term;
}

TEST(Refine, PaperFormulationLandsExactlyOnTheEndPoint) {
  const RobotModel m = test::paperRobot();
  Eigen::VectorXd q0(6), qf(6);
  q0 << 0, 30, 30, 20, 50, 30;
  qf << 10, 0, 60, 10, 30, 20;
  PlanningProblem p(m, BezierFormulation::paper(q0 * kDeg, qf * kDeg), 20.0);
  p.mode = BaseMode::Fixed;
  p.gamma1_weight = 0;
  Eigen::VectorXd start = qf * kDeg;
  start[0] += 0.3 * kDeg;
  start[4] -= 0.2 * kDeg;
  const RefineResult r = refineCandidates(p, FitnessSettings{}, {start}, RefineOptions{});
  EXPECT_EQ(r.best.x, qf * kDeg);
  EXPECT_EQ(r.best.constraint_norm, 0.0);
}

TEST(Refine, GeneralFormulationReducesTheObjectiveWithinTheLimits) {
  // Case 2 motion, degree 7, objective Gamma_1 only: refine from the straight line must lower it
  // (in the paper norm, although it minimizes the squared form), keep the ends pinned and the hull
  // inside the limits.
  const RobotModel m = test::paperRobot();
  Eigen::VectorXd q0(6), qf(6);
  q0 << 5, -10, 10, 20, -10, -20;
  qf << -10, -20, 0, 0, 0, -40;
  PlanningProblem p(m, BezierFormulation::general(q0 * kDeg, qf * kDeg, 7), 20.0);
  p.gamma2_weight = 0;
  p.integrator.steps = 20;
  p.quadrature.panels = 5;
  p.limits.qdot_max = Eigen::VectorXd::Constant(6, 10 * kDeg);
  p.limits.qddot_max = Eigen::VectorXd::Constant(6, 5 * kDeg);
  const Eigen::VectorXd line = p.formulation.straightLineDecision();
  RefineOptions o;
  o.max_iterations = 30;
  const RefineResult r = refineCandidates(p, FitnessSettings{}, {line}, o);
  const double before = evaluateCostTerms(p, line.data()).gamma1;
  const CostTerms<double> after = evaluateCostTerms(p, r.best.x.data());
  EXPECT_LT(after.gamma1, before - 1.0);  // ~76 -> ~73.6 in 30 iterations; 1.0 is far above rounding
  EXPECT_EQ(after.dq, Eigen::VectorXd::Zero(6));
  EXPECT_LE(after.limit_violation.sum(), 0.0);
}

}  // namespace
}  // namespace aerom
