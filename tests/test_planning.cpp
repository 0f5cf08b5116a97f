// Tests of aerom::planning in-process: the case parser (defaults, overrides, refusals), the plan
// report, and the trajectory.json round trip (plan -> simulate, cost).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>

#include "aerom/planning.hpp"
#include "test_support.hpp"

namespace aerom {
namespace {

namespace fs = std::filesystem;

std::string smallCase() { return "robot: " + test::paperRobotPath() + "\n" + test::kSmallCase; }

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

TEST(Planning, CaseFromTextTakesTheStructDefaults) {
  const PlanningCase c = parsePlanningCase(smallCase(), "small.yaml", "/");
  EXPECT_EQ(c.name, "small");
  EXPECT_EQ(c.robot->nq(), 6);
  // The problems share the one model; refine gets its own discretization.
  EXPECT_EQ(c.search_problem.robot.get(), c.robot.get());
  EXPECT_EQ(c.refine_problem.robot.get(), c.robot.get());
  EXPECT_EQ(c.search_problem.integrator.steps, 20);
  EXPECT_EQ(c.refine_problem.integrator.steps, 30);
  EXPECT_EQ(c.refine_problem.quadrature.panels, 6);
  // Fields the case leaves out take RefineOptions' own defaults.
  const RefineOptions defaults;
  EXPECT_EQ(c.options.refine.max_evaluations, defaults.max_evaluations);
  EXPECT_EQ(c.options.refine.exchange_rounds, defaults.exchange_rounds);
  EXPECT_EQ(c.options.refine.constraint_tolerance, defaults.constraint_tolerance);
  EXPECT_NEAR(c.search_problem.limits.qdot_max[0], 10 * M_PI / 180, 1e-16);
}

TEST(Planning, OverridesReplaceTheCaseValues) {
  CaseOverrides o;
  o.threads = 3;
  o.seed = 42;
  o.algorithm = "pso";
  const PlanningCase c = parsePlanningCase(smallCase(), "small.yaml", "/", o);
  EXPECT_EQ(c.options.search.common().threads, 3);
  EXPECT_EQ(c.options.refine.threads, 3);
  EXPECT_EQ(c.options.search.common().seed, 42u);
  EXPECT_EQ(c.options.search.name(), "pso");
  ASSERT_NE(c.options.search.extract<Pso>(), nullptr);
  EXPECT_EQ(c.options.search.extract<Pso>()->options.particles, 6);
  o.algorithm = "annealing";
  try {
    parsePlanningCase(smallCase(), "small.yaml", "/", o);
    FAIL() << "an unknown algorithm must be refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("annealing"), std::string::npos) << e.what();
  }
}

TEST(Planning, IntegersOutsideTheirRangeAreRefusedNotWrapped) {
  // 4294967298 = 2^32 + 2 used to run with 2 particles.
  for (const auto& [from, to, field] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"  particles: 6", "  particles: 4294967298", "search.particles: out of range"},
           {"  iterations: 15", "  iterations: 4294967297", "search.iterations: out of range"},
           {"  steps: 30", "  steps: -4294967295", "refine.steps: out of range"},
           {"  threads: 1", "  threads: 99999999999999999999", "search.threads: out of range"}}) {
    try {
      parsePlanningCase(replaced(smallCase(), from, to), "small.yaml", "/");
      ADD_FAILURE() << to << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("small.yaml: " + field), std::string::npos) << e.what();
    }
  }
}

TEST(Planning, DuplicateKeysAreRefused) {
  // YAML: a repeated field and a repeated section (yaml-cpp keeps both; neither may win silently).
  for (const auto& [text, field] : std::vector<std::pair<std::string, std::string>>{
           {smallCase() + "T_s: 30\n", "small.yaml: T_s: duplicate key"},
           {replaced(smallCase(), "search:\n", "search:\n  seed: 3\n  seed: 4\n"), "small.yaml: search.seed: duplicate key"},
           {smallCase() + "search:\n  particles: 8\n", "small.yaml: search: duplicate key"}}) {
    try {
      parsePlanningCase(text, "small.yaml", "/");
      ADD_FAILURE() << field << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
  // JSON (TRAJ.json): at the top and inside base_initial; the same key in two different objects
  // is fine.
  const std::string cp = R"("degree": 1, "control_points": [[0, 1]])";
  EXPECT_THROW(parseTrajectoryJson(R"({"T": 1, "T": 2, )" + cp + "}", "t.json", 1), InputError);
  try {
    parseTrajectoryJson(R"({"T": 1, )" + cp + R"(, "base_initial": {"rpy_deg": [0, 0, 0], "rpy_deg": [1, 0, 0]}})",
                        "t.json", 1);
    ADD_FAILURE() << "a duplicate inside base_initial was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("t.json: rpy_deg: duplicate key"), std::string::npos) << e.what();
  }
  const TrajectoryFile ok = parseTrajectoryJson(
      R"({"T": 1, )" + cp + R"(, "base_initial": {"position_m": [0, 0, 1], "rpy_deg": [0, 0, 0]}})", "t.json", 1);
  EXPECT_EQ(ok.base_initial.position.z(), 1.0);
}

TEST(Planning, ANameThatIsNotUtf8IsRefusedBeforeThePlan) {
  try {
    // The raw byte 0xE9 (Latin-1 e-acute) alone is not UTF-8.
    parsePlanningCase(replaced(smallCase(), "name: small", "name: caf\xE9"), "small.yaml", "/");
    ADD_FAILURE() << "an invalid UTF-8 name was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("small.yaml: name: not valid UTF-8"), std::string::npos) << e.what();
  }
}

TEST(Planning, ACaseFileThatIsAFolderIsAClearError) {
  const fs::path dir = fs::temp_directory_path() / ("aerom_planning_folder_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  try {
    loadPlanningCase(dir.string());
    ADD_FAILURE() << "a folder was read as a case file";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("is a folder"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

TEST(Planning, PlanReportAndTrajectoryJsonRoundTrip) {
  const PlanningCase c = parsePlanningCase(smallCase(), "small.yaml", "/");
  const PlanReport r = planCase(c);
  EXPECT_EQ(r.summary["case"], "small");
  EXPECT_TRUE(r.summary["limits"]["respected"].get<bool>());
  EXPECT_EQ(r.solution.time.size(), 401u);
  EXPECT_NE(r.brief().find("small: Gamma = "), std::string::npos);
  // trajectory.json carries the plan bit for bit (17 significant digits).
  BasePose<double> start;
  start.position = Vec3<double>(0.1, -0.2, 0.3);
  const std::string text = trajectoryFileJson(r.trajectory, start);
  const TrajectoryFile back = parseTrajectoryJson(text, "trajectory.json", 6);
  EXPECT_EQ(back.trajectory.controlPoints(), r.trajectory.controlPoints());
  EXPECT_EQ(back.trajectory.duration(), r.trajectory.duration());
  EXPECT_EQ(back.base_initial.position, start.position);
}

TEST(Planning, PlanOutputFeedsSimulateAndCost) {
  const fs::path dir = fs::temp_directory_path() / ("aerom_planning_cli_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path case_file = dir / "small.yaml";
  std::ofstream(case_file) << smallCase();
  const auto p = test::runAerom("plan " + case_file.string() + " --out " + (dir / "plan").string() + " --quiet");
  ASSERT_EQ(p.exit_code, 0) << p.output;
  const std::string traj = (dir / "plan" / "trajectory.json").string();
  const auto s = test::runAerom("simulate --robot " + test::paperRobotPath() + " --trajectory " + traj + " --out " +
                                (dir / "sim").string());
  EXPECT_EQ(s.exit_code, 0) << s.output;
  EXPECT_TRUE(fs::exists(dir / "sim" / "trajectory.csv"));
  const auto k = test::runAerom("cost --trajectory " + traj + " --case " + case_file.string());
  EXPECT_EQ(k.exit_code, 0) << k.output;
  EXPECT_NE(k.output.find("Gamma_1"), std::string::npos) << k.output;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace aerom
