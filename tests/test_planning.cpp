// Tests of aerom::planning in-process: the case parser (defaults, overrides, refusals), the plan
// report, and the trajectory.json round trip (plan -> simulate, cost).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "aerom/planning.hpp"
#include "aerom/refine/limit_scale.hpp"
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
  // The inputs echo every field as used, the defaults of a section the case leaves out too
  // (summary.json's inputs; plot_case.py read inputs.base and failed on a case without one).
  const nlohmann::json level = {{"position_m", {0.0, 0.0, 0.0}}, {"rpy_deg", {0.0, 0.0, 0.0}}};
  const nlohmann::json base = {{"initial", level},
                               {"desired", nullptr},
                               {"reference", "initial"},
                               {"constrain_attitude", false},
                               {"constrain_position", false}};
  EXPECT_EQ(c.echo["base"], base);
  const PlanningCase partial = parsePlanningCase(smallCase() + "base: {desired: {rpy_deg: [0, 0, 5]}}\n", "p.yaml", "/");
  EXPECT_EQ(partial.echo["base"]["initial"], level);
  EXPECT_EQ(partial.echo["base"]["desired"], nlohmann::json({{"position_m", {0.0, 0.0, 0.0}}, {"rpy_deg", {0.0, 0.0, 5.0}}}));
  EXPECT_EQ(partial.echo["base"]["reference"], "initial");
}

// gravity_m_s2 (mode fixed): into both problems, echoed, and its absence warned about where a
// fixed base has torque limits (they would leave the arm's weight out).
TEST(Planning, GravityIsAFixedBaseFieldAndItsAbsenceIsWarnedWithTorqueLimits) {
  const std::string fixed = replaced(smallCase(), "mode: free", "mode: fixed");
  const std::string limited = replaced(fixed, "qdot_max_deg_s: 10", "qdot_max_deg_s: 10\n  torque_max_Nm: 500");
  const PlanningCase without = parsePlanningCase(limited, "w.yaml", "/");
  ASSERT_EQ(without.case_warnings.size(), 1u);
  EXPECT_NE(without.case_warnings[0].find("w.yaml: limits.torque_max_Nm: mode fixed without gravity_m_s2"),
            std::string::npos)
      << without.case_warnings[0];
  EXPECT_TRUE(without.echo["gravity_m_s2"].is_null());
  const PlanningCase with =
      parsePlanningCase(replaced(limited, "mode: fixed", "mode: fixed\ngravity_m_s2: [0, 0.5, -9.8]"), "g.yaml", "/");
  EXPECT_TRUE(with.case_warnings.empty());
  EXPECT_EQ(with.refine_problem.gravity, Vec3<double>(0, 0.5, -9.8));
  EXPECT_EQ(with.search_problem.gravity, Vec3<double>(0, 0.5, -9.8));
  EXPECT_EQ(with.echo["gravity_m_s2"], nlohmann::json({0, 0.5, -9.8}));
  EXPECT_TRUE(parsePlanningCase(fixed, "f.yaml", "/").case_warnings.empty());  // no torque limits: no warning
  // At rest at q0 and q^f the torques are the weight's: a limit below them is named, per end.
  const PlanningCase weak = parsePlanningCase(
      replaced(replaced(limited, "mode: fixed", "mode: fixed\ngravity_m_s2: [0, 0, -9.8]"), "torque_max_Nm: 500",
               "torque_max_Nm: [null, 5, null, null, null, null]"),
      "weak.yaml", "/");
  ASSERT_EQ(weak.case_warnings.size(), 2u);
  EXPECT_NE(weak.case_warnings[0].find("weak.yaml: limits.torque_max_Nm: joint 'joint2' (joint 2) needs "), std::string::npos)
      << weak.case_warnings[0];
  EXPECT_NE(weak.case_warnings[0].find(" N m at rest at q0_deg (the arm's weight, gravity_m_s2), above its limit 5: no "
                                       "motion can respect it"),
            std::string::npos)
      << weak.case_warnings[0];
  EXPECT_NE(weak.case_warnings[1].find("at rest at qf_deg"), std::string::npos) << weak.case_warnings[1];
}

// limits.q_deg: left out or `robot`, the URDF's ranges (+-170 deg on the paper robot); null, as
// torque_max_Nm's null, no position limits; a null in min or max opens that side of one joint.
// Before, null was taken as left out: the URDF's ranges, and q^f beyond them refused.
TEST(Planning, NullPositionLimitsOpenTheJointRanges) {
  const std::string beyond = replaced(smallCase(), "qf_deg: [-10, -20, 0, 0, 0, -40]", "qf_deg: [200, -20, 0, 0, 0, -40]");
  try {
    parsePlanningCase(beyond, "robot.yaml", "/");
    ADD_FAILURE() << "q^f beyond the URDF's range was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("robot.yaml: qf_deg: joint 1: 200 deg outside the limits"), std::string::npos) << e.what();
  }
  const double inf = std::numeric_limits<double>::infinity();
  const PlanningCase open = parsePlanningCase(replaced(beyond, "limits:\n", "limits:\n  q_deg: null\n"), "open.yaml", "/");
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(open.refine_problem.limits.q_min[i], -inf) << i;
    EXPECT_EQ(open.refine_problem.limits.q_max[i], inf) << i;
    EXPECT_EQ(open.search_problem.limits.q_max[i], inf) << i;
  }
  EXPECT_EQ(open.echo["limits"]["q_max_deg"], nlohmann::json::array({nullptr, nullptr, nullptr, nullptr, nullptr, nullptr}));
  const PlanningCase one = parsePlanningCase(
      replaced(beyond, "limits:\n",
               "limits:\n  q_deg: {min: [-170, -170, -170, -170, -170, -170], max: [null, 170, 170, 170, 170, 170]}\n"),
      "one.yaml", "/");
  EXPECT_EQ(one.refine_problem.limits.q_max[0], inf);
  EXPECT_NEAR(one.refine_problem.limits.q_min[0], -170 * M_PI / 180, 1e-15);
  EXPECT_NEAR(one.refine_problem.limits.q_max[1], 170 * M_PI / 180, 1e-15);
  EXPECT_EQ(one.echo["limits"]["q_max_deg"][0], nullptr);
  try {
    parsePlanningCase(replaced(smallCase(), "limits:\n", "limits:\n  q_deg: {min: [-170, x, -170, -170, -170, -170], max: [170, 170, 170, 170, 170, 170]}\n"),
                      "bad.yaml", "/");
    ADD_FAILURE() << "a text item in q_deg.min was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml: limits.q_deg.min: item 1: expected a number or null"), std::string::npos)
        << e.what();
  }
}

// A case with only its required fields takes every default from the option structs, and its
// echo (summary.json inputs) says so: each default lives in one place, which the case file, the
// CLI (whose plan has no defaults of its own) and Python (the same parser) share.
TEST(Planning, MinimalCaseTakesAndEchoesEveryStructDefault) {
  const std::string text = "robot: " + test::paperRobotPath() +
                           "\nmode: free\nq0_deg: [5, -10, 10, 20, -10, -20]\nqf_deg: [-10, -20, 0, 0, 0, -40]\n"
                           "T_s: 20\nlimits: {qdot_max_deg_s: 10, qddot_max_deg_s2: 5}\n";
  const PlanningCase c = parsePlanningCase(text, "minimal.yaml", "/");
  const nlohmann::json& e = c.echo;
  // The search problem: PlanningProblem's discretization, IntegratorSettings' CVODE tolerances.
  const PlanningProblem plain(c.robot, c.search_problem.formulation, c.search_problem.T);
  const IntegratorSettings integrator;
  EXPECT_EQ(c.search_problem.integrator.kind, plain.integrator.kind);
  EXPECT_EQ(c.search_problem.integrator.steps, plain.integrator.steps);
  EXPECT_EQ(c.search_problem.quadrature.panels, plain.quadrature.panels);
  EXPECT_EQ(c.search_problem.quadrature.points, plain.quadrature.points);
  EXPECT_EQ(e["integrator"]["method"], integratorName(plain.integrator.kind));
  EXPECT_EQ(e["integrator"]["steps"], plain.integrator.steps);
  EXPECT_EQ(e["integrator"]["quadrature_panels"], plain.quadrature.panels);
  EXPECT_EQ(e["integrator"]["rtol"], integrator.rtol);
  EXPECT_EQ(e["integrator"]["atol"], integrator.atol);
  // The search: HPSO with HpsoOptions' and SearchCommon's defaults (paper formulation).
  const HpsoOptions hpso;
  const SearchCommon common;
  EXPECT_EQ(e["search"]["algorithm"], "hpso");
  EXPECT_EQ(e["search"]["particles"], hpso.particles);
  EXPECT_EQ(e["search"]["iterations"], hpso.iterations);
  EXPECT_EQ(e["search"]["k_max"], common.k_max);
  EXPECT_EQ(e["search"]["stall_tolerance"], common.stall_tolerance);
  EXPECT_EQ(e["search"]["seed"], common.seed);
  EXPECT_EQ(e["search"]["threads"], common.threads);
  EXPECT_EQ(e["search"]["w0"], hpso.w0);
  EXPECT_EQ(e["search"]["pm"], hpso.pm);
  EXPECT_TRUE(e["search"]["epsilon"].is_null());
  EXPECT_EQ(e["trajectory"]["search_half_width_deg"], kDefaultSearchHalfWidthDeg);
  EXPECT_EQ(c.options.search_half_width, PlanOptions{}.search_half_width);
  // The fitness: FitnessSettings' weights.
  const FitnessSettings fitness;
  EXPECT_EQ(c.options.fitness.w_dq, fitness.w_dq);
  EXPECT_EQ(c.options.fitness.w_limits, fitness.w_limits);
  EXPECT_EQ(c.options.fitness.w_collision, fitness.w_collision);
  EXPECT_EQ(e["constraints"]["w_dq_per_deg"], fitness.w_dq);
  EXPECT_EQ(e["constraints"]["w_limits"], fitness.w_limits);
  // The refine: RefineOptions' own, field for field (the echo is written from the options read).
  const RefineOptions r;
  const nlohmann::json want = {{"candidates", r.candidates},
                               {"late_starts", r.late_starts},
                               {"random_starts", r.random_starts},
                               {"random_start_scale_deg", r.random_start_scale * kDegPerRad},
                               {"reach_starts", r.reach_starts},
                               {"reach_start_scale_deg", r.reach_start_scale * kDegPerRad},
                               {"max_evaluations", r.max_evaluations},
                               {"exchange_rounds", r.exchange_rounds},
                               {"least_excess", r.least_excess},
                               {"limit_windows", r.limit_windows},
                               {"constraint_tolerance", r.constraint_tolerance},
                               {"accuracy_check", r.accuracy_check},
                               {"accuracy_tolerance", r.accuracy_tolerance},
                               {"accuracy_gamma_rtol", r.accuracy_gamma_rtol},
                               {"accuracy_rounds", r.accuracy_rounds}};
  for (const auto& [k, v] : want.items()) EXPECT_EQ(e["refine"][k], v) << k;
  EXPECT_EQ(c.options.refine.random_start_scale, r.random_start_scale);
  EXPECT_EQ(e["refine"]["steps"], c.refine_problem.integrator.steps);
  EXPECT_EQ(e["refine"]["quadrature_panels"], c.refine_problem.quadrature.panels);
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

// An integer written with an exponent or a point is its value (1e3 is 1000 particles); one that no
// double holds exactly, or outside the field's range, is refused as out of range, never rounded.
TEST(Planning, IntegersWithAnExponentAreTheirValueAndRangeChecked) {
  const auto particles = [](const std::string& text) {
    return parsePlanningCase(replaced(smallCase(), "particles: 6", "particles: " + text), "i.yaml", "/")
        .echo["search"]["particles"]
        .get<long long>();
  };
  EXPECT_EQ(particles("1e3"), 1000);
  EXPECT_EQ(particles("12.0"), 12);
  const auto refused = [&](const std::string& text, const std::string& why) {
    try {
      particles(text);
      ADD_FAILURE() << text << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("i.yaml: search.particles: " + why), std::string::npos) << e.what();
    }
  };
  refused("1e6", "out of range (1 to 100000)");
  refused("1e300", "out of range (1 to 100000)");
  refused("-1e2", "out of range (1 to 100000)");
  refused("1.25e1", "expected an integer");  // 12.5
  const auto seed = [](const std::string& text) {
    return parsePlanningCase(replaced(smallCase(), "particles: 6", "particles: 6\n  seed: " + text), "s.yaml", "/")
        .echo["search"]["seed"]
        .get<long long>();
  };
  EXPECT_EQ(seed("9007199254740993"), 9007199254740993LL);  // written out: exact beyond 2^53
  EXPECT_EQ(seed("2e15"), 2000000000000000LL);
  EXPECT_THROW(seed("1e19"), InputError);  // beyond 2^53 with an exponent: no exact integer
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

// Case 2's q0 and an end-effector pose target 0.48 m away (examples/case4-ee.yaml), small.
std::string endEffectorCase(const std::string& formulation = "paper", const std::string& target =
                                "{position_m: [1.05, 0.20, -0.90], rpy_deg: [165, -15, 50]}") {
  return "robot: " + test::paperRobotPath() + R"(
name: ee
mode: free
q0_deg: [5, -10, 10, 20, -10, -20]
T_s: 20
end_effector:
  frame: tool0
  target: )" + target + R"(
  constrain: pose
limits: {qdot_max_deg_s: 10, qddot_max_deg_s2: 5}
trajectory: {formulation: )" + formulation + R"(}
search: {particles: 8, iterations: 20, threads: 1}
integrator: {steps: 20, quadrature_panels: 5}
refine: {candidates: 1, late_starts: 0, random_starts: 0, steps: 40, quadrature_panels: 8}
)";
}

TEST(Planning, EndEffectorTargetIsMetAndAgreesWithForwardKinematicsOnTheIntegratedBase) {
  for (const std::string form : {"paper", "general"}) {
    const PlanningCase c = parsePlanningCase(endEffectorCase(form), "ee.yaml", "/");
    ASSERT_TRUE(c.end_effector);
    EXPECT_TRUE(c.refine_problem.formulation.freeEnd());
    const PlanReport r = planCase(c);
    const PlanSummary& s = r.summary;
    ASSERT_TRUE(s.refine && s.end_effector && s.end_effector->naive) << form;
    ASSERT_EQ(s.refine->verdict, "reached") << form;
    // Independently: CVODE Adams (rtol 1e-12) on the reported trajectory, then forward kinematics
    // at q(T) on the integrated base pose; it must agree with the summary and meet the target to
    // the integration error (Magnus6 on 40+ steps of the refine vs CVODE: ~1e-10 here).
    IntegratorSettings cvode;
    cvode.kind = IntegratorKind::CvodeAdams;
    cvode.rtol = 1e-12;
    cvode.atol = 1e-14;
    const BasePoseSolution sol = integrateBasePose(*c.robot, r.trajectory, BaseMode::Free, c.refine_problem.base_initial,
                                                   cvode, {0.0, c.refine_problem.T});
    Eigen::VectorXd qT(6);
    r.trajectory.evaluate(c.refine_problem.T, &qT);
    KinematicsData data(*c.robot);
    forwardKinematics(*c.robot, data, qT);
    const Mat3<double> Rb = sol.pose.back().attitude.normalized().toRotationMatrix();
    const Vec3<double> pe = sol.pose.back().position + Rb * data.end_effector.t;
    const EndEffectorFinal& fin = s.end_effector->final;
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(fin.position_m[i], pe[i], 1e-12) << form;
    EXPECT_LT((pe - c.end_effector->target.t).norm(), 1e-8) << form;
    const double att = logSO3<double>(Mat3<double>(c.end_effector->target.R.transpose() * Rb * data.end_effector.R)).norm();
    EXPECT_LT(att, 1e-8) << form;
    // The equalities on the refine's own discretization: to the stated tolerance.
    EXPECT_LE(s.refine->best.constraint_norm, c.options.refine.constraint_tolerance) << form;
    EXPECT_TRUE(s.limits.respected) << form;
    // The naive baseline misses by the base drift (centimetres here), the plan does not.
    const double naive = s.end_effector->naive->final.position_error_m;
    EXPECT_GT(naive, 1e-3) << form;
    EXPECT_LT(s.end_effector->target["naive_ik_residual"].get<double>(), 1e-9);  // reachable on a fixed base
    // summary.json is generated from the typed report, under the keys docs/file-formats.md names.
    const nlohmann::json j = s.toJson();
    EXPECT_EQ(j["case"].get<std::string>(), s.case_name);
    EXPECT_EQ(j["cost"]["total"].get<double>(), s.cost.total);
    EXPECT_EQ(j["cost"]["integrator"]["method"], "cvode-adams");
    EXPECT_EQ(j["refine"]["verdict"].get<std::string>(), s.refine->verdict);
    EXPECT_EQ(j["end_effector"]["final"], fin.toJson());
    EXPECT_EQ(j["end_effector"]["naive"]["final"]["position_error_m"].get<double>(), naive);
    EXPECT_EQ(j["end_effector"]["frame"], s.end_effector->target["frame"]);
    EXPECT_EQ(j["wall_time_s"]["total"].get<double>(), s.wall_time_s.total);
    EXPECT_NE(s.brief().find("naive baseline: "), std::string::npos) << s.brief();
  }
}

TEST(Planning, APoseTargetForAFrameMidArmIsReached) {
  // tests/data/odd6.urdf's camera (fixed to link 3) as the end effector, its target the pose the
  // straight line from q0 to these angles leaves it in (the base's pose depends on the path, not
  // its timing, so the rest-to-rest straight line within the limits reaches it too): the plan is
  // reached, measured by CVODE on the written trajectory and the camera's own placement.
  const std::string robot = std::string(AEROM_SOURCE_DIR) + "/tests/data/odd6.urdf";
  const VecX<double> q0 = test::deg({10, -20, 30, 0, 15, -10}), qf = test::deg({-40, 35, -25, 120, -30, 45});
  RobotLoadOptions camera;
  camera.end_effector = "camera";
  const RobotModel m = loadRobotUrdfFile(robot, camera).model;
  IntegratorSettings cvode = referenceIntegratorSettings();
  const double T = 6;
  Eigen::MatrixXd P(6, 9);
  for (int k = 0; k <= 8; ++k) P.col(k) = q0 + (qf - q0) * (k / 8.0);
  const BasePoseSolution line = integrateBasePose(m, BezierTrajectory<double>(P, T), BaseMode::Free, BasePose<double>(),
                                                  cvode, {0.0, T});
  KinematicsData d(m);
  forwardKinematics(m, d, qf);
  const Mat3<double> Rb = line.pose.back().attitude.normalized().toRotationMatrix();
  const Vec3<double> target_p = line.pose.back().position + Rb * d.end_effector.t;
  const Vec3<double> target_rpy = rpyFromRotation<double>(Mat3<double>(Rb * d.end_effector.R)) * kDegPerRad;
  char target[256];
  std::snprintf(target, sizeof target, "{position_m: [%.17g, %.17g, %.17g], rpy_deg: [%.17g, %.17g, %.17g]}",
                target_p.x(), target_p.y(), target_p.z(), target_rpy.x(), target_rpy.y(), target_rpy.z());
  const std::string text = "robot: " + robot +
                           "\nmode: free\nq0_deg: [10, -20, 30, 0, 15, -10]\nT_s: 6\n"
                           "end_effector: {frame: camera, constrain: pose, naive_baseline: false, target: " +
                           target +
                           "}\nlimits: {q_deg: robot, qdot_max_deg_s: robot, qddot_max_deg_s2: 40}\n"
                           "trajectory: {formulation: general, degree: 8}\nsearch: {threads: 2}\n"
                           // The straight line alone (it starts on the target's path): the other
                           // starts made this plan 1.4 s, and 102 s under the sanitizers.
                           "refine: {candidates: 0, late_starts: 0, random_starts: 0}\n";
  const PlanningCase c = parsePlanningCase(text, "camera.yaml", "/");
  EXPECT_EQ(c.robot->endEffectorBody(), 3);
  const PlanReport r = planCase(c);
  ASSERT_TRUE(r.summary.refine);
  EXPECT_EQ(r.summary.refine->verdict, "reached");
  const BasePoseSolution sol =
      integrateBasePose(m, r.trajectory, BaseMode::Free, BasePose<double>(), cvode, {0.0, T});
  Eigen::VectorXd qT(6);
  r.trajectory.evaluate(T, &qT);
  forwardKinematics(m, d, qT);
  const Mat3<double> R = sol.pose.back().attitude.normalized().toRotationMatrix();
  EXPECT_LT((sol.pose.back().position + R * d.end_effector.t - target_p).norm(), 1e-9);
  EXPECT_LT(logSO3<double>(Mat3<double>(rotationFromRpy<double>(Vec3<double>(target_rpy * kRadPerDeg)).transpose() * R *
                                        d.end_effector.R))
                .norm(),
            1e-8 * kRadPerDeg);
  EXPECT_TRUE(r.summary.limits.respected);
}

TEST(Planning, InverseKinematicsReturnsTheAnglesNearestTheStart) {
  // bench/quad7's pose out of reach, within joint 6's +-720 deg: the least-squares solve, pulled
  // towards the unreachable pose, turns joint 6 more than a full turn from the start (-441.6 deg
  // from 0). The same pose 360 deg back is what a motion from q0 should aim at.
  const RobotModel m = loadRobotUrdfFile(test::sourcePath("bench/quad7/quad7.urdf")).model;
  constexpr double kPi = EIGEN_PI;
  JointLimits limits;
  limits.q_min.resize(7);
  limits.q_max.resize(7);
  for (int i = 0; i < 7; ++i) {
    limits.q_min[i] = (i == 5 ? -720 : -90) * kRadPerDeg;
    limits.q_max[i] = (i == 5 ? 720 : 90) * kRadPerDeg;
  }
  Placement<double> target;
  target.t = Vec3<double>(0.9, 0.4, -0.3);
  target.R = rotationFromRpy<double>(Vec3<double>(180, 0, 45) * kRadPerDeg);
  const Eigen::VectorXd q0 = test::deg({0, 20, -10, 30, 10, 0, -20});
  double residual = 0;
  const Eigen::VectorXd q = fixedBaseInverseKinematics(m, BasePose<double>{}, target, true, limits, q0, &residual);
  for (int i = 0; i < 7; ++i) {
    EXPECT_GE(q[i], limits.q_min[i]);
    EXPECT_LE(q[i], limits.q_max[i]);
    // Nearest the start: no whole turn back towards q0 stays within the limits.
    if (std::abs(q[i] - q0[i]) > kPi) {
      EXPECT_TRUE(q[i] - 2 * kPi * std::copysign(1.0, q[i] - q0[i]) < limits.q_min[i] ||
                  q[i] - 2 * kPi * std::copysign(1.0, q[i] - q0[i]) > limits.q_max[i]) << "joint " << i;
    }
  }
  EXPECT_LT(std::abs(q[5] - q0[5]), kPi);
  // The residual reported is the one of the angles returned (forward kinematics on a fixed base).
  KinematicsData data(m);
  forwardKinematics(m, data, q);
  Eigen::Matrix<double, 6, 1> r;
  r.head<3>() = data.end_effector.t - target.t;
  r.tail<3>() = logSO3<double>(Mat3<double>(target.R.transpose() * data.end_effector.R));
  EXPECT_NEAR(residual, r.norm(), 1e-12);
  EXPECT_GT(residual, 0.5);  // out of reach indeed
}

// An 8 deg yaw re-orientation (q^f = q0) on tests/data/hex3.urdf, a robot aerom was not tuned on;
// the tests add the integrator and the refine's settings.
std::string hex3Reorientation() {
  return "robot: " + test::sourcePath("tests/data/hex3.urdf") + R"(
mode: free
q0_deg: [0, 10, 0]
qf_deg: [0, 10, 0]
T_s: 5
base:
  desired: {position_m: [0, 0, 0], rpy_deg: [0, 0, 8]}
  constrain_attitude: true
limits: {q_deg: robot, qdot_max_deg_s: 120, qddot_max_deg_s2: 200}
trajectory: {formulation: general, degree: 10}
cost: {gamma1: 1, gamma2: 0}
)";
}

// A 5 s general-formulation case (degree 8) of hex3 (tests/data: a 2 kg body, a 3-joint arm) with
// the given fields, and its plan.
std::pair<PlanningCase, PlanReport> planHex3(const std::string& fields) {
  const std::string text = "robot: " + test::sourcePath("tests/data/hex3.urdf") +
                           "\nmode: free\nT_s: 5\ntrajectory: {formulation: general, degree: 8}\n" + fields;
  PlanningCase c = parsePlanningCase(text, "hex3.yaml", "/");
  PlanReport r = planCase(c);
  return {std::move(c), std::move(r)};
}

TEST(Planning, AStillPlanPassesTheAccuracyCheckAtRoundOff) {
  // q^f = q0 and no target: the plan keeps the base still, Gamma at round-off both ways (on a
  // 7-joint arm, 6.5e-14 by CVODE and 1.1e-13 by the refine's discretization; here hex3). Compared
  // relatively alone they never agreed: four doublings to 192 steps, and the check reported as not
  // passed (this test fails so without the floor). The floor is what a pose off by
  // accuracy_tolerance all along [0, T] makes of Gamma.
  const auto [c, r] = planHex3(R"(q0_deg: [10, 20, -30]
qf_deg: [10, 20, -30]
limits: {q_deg: robot, qdot_max_deg_s: 60, qddot_max_deg_s2: 60}
refine: {candidates: 0, late_starts: 0, random_starts: 0}
)");
  ASSERT_TRUE(r.summary.refine);
  const AccuracyCheck& a = r.summary.refine->accuracy;
  EXPECT_LT(a.objective_reference, 1e-10);  // the base does not move
  EXPECT_TRUE(a.passed);
  EXPECT_EQ(a.rounds, 0);
  EXPECT_EQ(a.steps, c.refine_problem.integrator.steps);
}

TEST(Planning, AStartAtTheObjectivesLowerBoundEndsTheBatchUnsolved) {
  // A still plan (q^f = q0, no target) with the default starts: the straight line keeps the base
  // still, within every limit, at Gamma within the accuracy check's floor of 0, which no motion
  // goes below. It is the optimum, and no start is solved, that one included: before, SLSQP's
  // steps off the paper norm's kink crawled to the evaluation cap (both starts of case2-general's
  // set-up with q^f = q0: 1000 evaluations each, 0.6 s).
  const std::string still = R"(q0_deg: [10, 20, -30]
qf_deg: [10, 20, -30]
limits: {q_deg: robot, qdot_max_deg_s: 60, qddot_max_deg_s2: 60}
)";
  const auto [c, r] = planHex3(still);
  ASSERT_TRUE(r.summary.refine);
  const RefineReport& refine = *r.summary.refine;
  EXPECT_EQ(refine.verdict, "within the limits");
  EXPECT_EQ(refine.winner, "straight line");
  EXPECT_EQ(refine.best.status, "AT_LOWER_BOUND");
  EXPECT_TRUE(refine.accuracy.passed);
  EXPECT_LT(refine.accuracy.objective_reference, 1e-10);
  int not_solved = 0;
  for (const RefinedCandidate& k : refine.candidates) {
    if (k.status == "UNREFINED" || k.label == "straight line") continue;
    EXPECT_EQ(k.status, "NOT_SOLVED (straight line is at the lower bound)") << k.label;
    EXPECT_FALSE(k.refined) << k.label;
    EXPECT_EQ(k.evaluations, 0) << k.label;
    ++not_solved;
  }
  EXPECT_GE(not_solved, 2);  // the search's start, the late and the random ones
  // Where no start is there, every start is solved as before: a motion of 1 deg (Gamma far above
  // the floor), and the smooth norm, whose still motion has Gamma = T eps (gamma_1 + gamma_2) =
  // 1e-5 against the floor's 1.1e-7: not at the bound, though no motion is lower. (Two starts, a few
  // evaluations each: solved is what counts, and the sanitizer job runs this too.)
  const std::string few = "refine: {candidates: 1, late_starts: 0, random_starts: 0, max_evaluations: 5, "
                          "accuracy_check: false}\n";
  for (const std::string& fields :
       {std::string(R"(q0_deg: [10, 20, -30]
qf_deg: [11, 20, -30]
limits: {q_deg: robot, qdot_max_deg_s: 60, qddot_max_deg_s2: 60}
)") + few,
        still + "cost: {norm: smooth}\n" + few}) {
    const auto [cm, rm] = planHex3(fields);
    ASSERT_TRUE(rm.summary.refine);
    for (const RefinedCandidate& k : rm.summary.refine->candidates) {
      if (k.status == "UNREFINED") continue;
      EXPECT_TRUE(k.refined) << k.label;
      EXPECT_GT(k.evaluations, 0) << k.label << ": " << k.status;
      EXPECT_EQ(k.status.find("LOWER_BOUND"), std::string::npos) << k.label << ": " << k.status;
    }
  }
}

TEST(Planning, AStartOnAPositionLimitIsRefinedWithinIt) {
  // q0 on joint 2's upper position limit: the refine's bound, tightened by limit_tightening, lay
  // past q0, where every x pins the curve, so no start could meet the first window's row: here
  // all three starts ended infeasible (3642, 103 and 1594 evaluations) and the plan was the
  // unrefined search's, Gamma 254.08. The first window's bound is relaxed to q0, with no
  // tolerance beyond the true limit, and its row is the divided one (limit_windows.hpp), whose
  // gradient does not vanish at the pinned end: every start ends feasible on its tolerances
  // (Gamma 142.957; with the relaxed bound alone they ran to the evaluation cap).
  const auto [c, r] = planHex3(R"(q0_deg: [0, 60, 0]
qf_deg: [30, 20, 10]
limits:
  q_deg: {min: [-100, -60, -100], max: [100, 60, 100]}
  qdot_max_deg_s: 60
  qddot_max_deg_s2: 60
refine: {candidates: 0, late_starts: 0, random_starts: 2}
)");
  ASSERT_TRUE(r.summary.refine);
  int refined = 0;
  for (const RefinedCandidate& cand : r.summary.refine->candidates) {
    if (!cand.refined) continue;
    ++refined;
    EXPECT_TRUE(cand.feasible) << cand.label << ": " << cand.status;
    EXPECT_EQ(cand.status.find("MAXEVAL"), std::string::npos) << cand.label << ": " << cand.status;
  }
  EXPECT_EQ(refined, 3);
  EXPECT_TRUE(r.summary.refine->best.refined) << r.summary.refine->winner;
  EXPECT_TRUE(r.summary.limits.respected);
  EXPECT_LE(r.summary.limits.joints[1].q_range_deg[1], 60.0);  // the exact peak, within the true limit
}

// The issue's "reached" for an end-effector pose target: the verdict, the CVODE-measured miss of the
// written trajectory within 1e-9 m and 1e-8 deg, and the exact limits respected.
void expectPoseTargetReached(const PlanReport& r) {
  ASSERT_TRUE(r.summary.refine && r.summary.end_effector);
  EXPECT_EQ(r.summary.refine->verdict, "reached");
  EXPECT_LE(r.summary.end_effector->final.position_error_m, 1e-9);
  ASSERT_TRUE(r.summary.end_effector->final.attitude_error_deg);
  EXPECT_LE(*r.summary.end_effector->final.attitude_error_deg, 1e-8);
  EXPECT_TRUE(r.summary.limits.respected);
}

TEST(Planning, APoseTargetWithMoreEqualitiesThanDecisionsIsReachedWhereTheArmReachesIt) {
  // The paper formulation decides q(T) alone: 3 values on hex3 (a 2 kg body, a 3-joint arm) for a
  // pose target's 6 equalities. NLopt's SLSQP takes no more equalities than variables (the plan
  // ended "refine: nlopt_add_equality_mconstraint failed: INVALID_ARGS"); the closest approach is
  // the solve. A target made by the arm's own motion (the quintic to q^f, integrated by CVODE) is
  // met: at the refine's discretization (2 steps here, coarse on purpose) only to its error,
  // which no decision absorbs, so the accuracy check continues the near miss at finer steps
  // (before, "not reached within the limits").
  const std::string robot = test::sourcePath("tests/data/hex3.urdf");
  const double T = 2;
  const PlanningCase made = parsePlanningCase("robot: " + robot + R"(
mode: free
q0_deg: [10, -20, 30]
qf_deg: [130, 80, -100]
T_s: 2
limits: {q_deg: robot, qdot_max_deg_s: 200, qddot_max_deg_s2: 400}
trajectory: {formulation: paper}
)",
                                              "hex3-made.yaml", "/");
  const RobotModel& m = *made.robot;
  const BezierFormulation& f = made.refine_problem.formulation;
  const BezierTrajectory<double> motion(f.controlPoints(f.straightLineDecision().data()), T);
  const BasePoseSolution sol = integrateBasePose(m, motion, BaseMode::Free, BasePose<double>(),
                                                 referenceIntegratorSettings(), {0.0, T});
  KinematicsData data(m);
  forwardKinematics(m, data, f.qf());
  const Mat3<double> Rb = sol.pose.back().attitude.normalized().toRotationMatrix();
  const Vec3<double> pe = sol.pose.back().position + Rb * data.end_effector.t;
  const Vec3<double> rpy = rpyFromRotation<double>(Mat3<double>(Rb * data.end_effector.R)) * kDegPerRad;
  std::ostringstream t;
  t.precision(17);
  t << "robot: " << robot << R"(
mode: free
q0_deg: [10, -20, 30]
T_s: 2
end_effector:
  target: {position_m: [)" << pe.x() << ", " << pe.y() << ", " << pe.z() << "], rpy_deg: [" << rpy.x() << ", "
    << rpy.y() << ", " << rpy.z() << R"(]}
  constrain: pose
  naive_baseline: false
limits: {q_deg: robot, qdot_max_deg_s: 200, qddot_max_deg_s2: 400}
trajectory: {formulation: paper}
refine: {steps: 2, quadrature_panels: 2}
)";
  const PlanningCase c = parsePlanningCase(t.str(), "hex3-own-pose.yaml", "/");
  ASSERT_EQ(c.case_warnings.size(), 1u);
  EXPECT_NE(c.case_warnings[0].find("6 equalities at T (6 of the end-effector pose) and 3 decision values"),
            std::string::npos)
      << c.case_warnings[0];
  const PlanReport r = planCase(c);
  expectPoseTargetReached(r);
  ASSERT_TRUE(r.summary.refine);
  EXPECT_GE(r.summary.refine->accuracy.rounds, 1);  // the near miss at 2 steps, continued
  EXPECT_LE(r.summary.refine->accuracy.constraint_norm_reference, c.options.refine.accuracy_tolerance);
}

TEST(Planning, AFreeEndOnAnotherBranchIsReachedFromAReachStart) {
  // tests/data/rand7.urdf (a generated 7-joint arm on an 8 kg body) with a pose target its own
  // quintic motion made, within the limits: the paper formulation's starts (the search's and the
  // straight line, all to q(T) near the fixed-base inverse kinematics of the target) all end in one
  // closest approach, 4.3 mm off against joint 4's acceleration limit, and the plan was "not
  // reached within the limits". The reach starts, straight lines to seeded q(T), meet it.
  const std::string text = "robot: " + test::sourcePath("tests/data/rand7.urdf") + R"(
mode: free
q0_deg: [24.165, -16.461, -12.895, 37.77, -15.86, -16.178, -24.784]
T_s: 12
end_effector:
  frame: tool
  target: {position_m: [0.22876588871371223, 0.13917336896286536, -1.1337518650163991], rpy_deg: [-21.472674452580062, 2.0111756750221437, 95.49722295684718]}
  constrain: pose
  naive_baseline: false
limits: {q_deg: robot, qdot_max_deg_s: 20, qddot_max_deg_s2: 2}
trajectory: {formulation: paper}
search: {seed: 236, threads: 2}
)";
  const PlanningCase c = parsePlanningCase(text, "rand7-pose.yaml", "/");
  const PlanReport r = planCase(c);
  expectPoseTargetReached(r);
  ASSERT_TRUE(r.summary.refine);
  const RefineReport& refine = *r.summary.refine;
  EXPECT_EQ(refine.best.label.rfind("reach #", 0), 0u) << refine.best.label;
  int first_batch = 0, reach = 0;
  for (const RefinedCandidate& k : refine.candidates) {
    if (!k.refined) continue;
    if (k.label.rfind("reach #", 0) == 0) {
      ++reach;
    } else {
      ++first_batch;
      EXPECT_FALSE(k.feasible) << k.label;  // why the reach starts ran
    }
  }
  EXPECT_EQ(reach, c.options.refine.reach_starts);
  EXPECT_GT(first_batch, 0);
}

// hex3 in the paper formulation, joint 1 turning 40 deg in T_s within 100 deg/s and 2 deg/s^2, and
// the torque limits `torque_max_Nm` (none if empty): one motion, the quintic.
PlanningCase hex3QuinticCase(const std::string& T_s, const std::string& torque_max_Nm = "") {
  const std::string torque = torque_max_Nm.empty() ? "" : ", torque_max_Nm: " + torque_max_Nm;
  return parsePlanningCase("robot: " + test::sourcePath("tests/data/hex3.urdf") + R"(
mode: free
q0_deg: [0, 10, 0]
qf_deg: [40, 10, 0]
T_s: )" + T_s + R"(
limits: {q_deg: robot, qdot_max_deg_s: 100, qddot_max_deg_s2: 2)" + torque + R"(}
trajectory: {formulation: paper}
search: {iterations: 20}
)",
                           "hex3-quintic.yaml", "/");
}

TEST(Planning, AQuinticTooFastForTheLimitsIsMetNotReachedAndWarnedOf) {
  // The paper formulation's one motion to a given q^f is the quintic. Joint 1 of hex3 turns 40 deg
  // in T = 10 s within 2 deg/s^2: a rest-to-rest motion can (8.94 s at least), the quintic cannot
  // (Eq. 20: sqrt(5.7735 x 40 / 2) = 10.75 s). The case warns of it, and the plan meets q^f with
  // the limits exceeded: its verdict said "not reached".
  const auto caseOf = [](const std::string& T_s) { return hex3QuinticCase(T_s); };
  const PlanningCase c = caseOf("10");
  ASSERT_EQ(c.case_warnings.size(), 1u);
  EXPECT_NE(c.case_warnings[0].find("T_s: 10 s is shorter than the 10.74"), std::string::npos) << c.case_warnings[0];
  EXPECT_NE(c.case_warnings[0].find("(Eq. 20, T_s: eq20)"), std::string::npos) << c.case_warnings[0];
  const PlanReport r = planCase(c);
  ASSERT_TRUE(r.summary.refine);
  EXPECT_EQ(r.summary.refine->verdict, "met, limits not respected");
  EXPECT_FALSE(r.summary.limits.respected);
  EXPECT_LE(r.summary.refine->best.constraint_norm, c.options.refine.constraint_tolerance);
  // The plan's typed certificate says what the warning says (summary.json
  // refine.limits_certificate), and, the quintic being the one motion, what it exceeds each limit
  // by: joint 1's peak acceleration (10 / sqrt(3)) 40 deg / T^2 = 2.3094 deg/s^2 against 2, the
  // others not moving. The plan is that motion, so none is less over.
  const LimitCertificate& cert = r.summary.refine->certificate;
  EXPECT_TRUE(cert.unattainable);
  ASSERT_EQ(cert.velocity_acceleration_excess.size(), 3u);
  EXPECT_NEAR(cert.velocity_acceleration_excess[0], 10 / std::sqrt(3.0) * 0.4 / 2 - 1, 1e-12);
  EXPECT_EQ(cert.velocity_acceleration_excess[1], 0.0);
  EXPECT_EQ(cert.velocity_acceleration_excess[2], 0.0);
  EXPECT_TRUE(r.summary.refine->best.least_possible_excess);
  EXPECT_NE(r.summary.brief().find("and no motion is less over (certified)"), std::string::npos) << r.summary.brief();
  // Above Eq. 20's time the quintic respects them, and there is no warning.
  const PlanningCase slower = caseOf("11");
  EXPECT_TRUE(slower.case_warnings.empty());
  const PlanReport rs = planCase(slower);
  EXPECT_EQ(rs.summary.refine->verdict, "reached");
  EXPECT_FALSE(rs.summary.refine->certificate.unattainable);
  EXPECT_TRUE(rs.summary.refine->certificate.velocity_acceleration_excess.empty());
}

TEST(Planning, AQuinticOverItsTorqueLimitIsWarnedOfAndCertified) {
  // The same quintic within its velocity and acceleration limits (T = 11 s), with joint 1's torque
  // limit between the torque at rest (0: a free base, no gravity) and the quintic's peak: no motion
  // of the paper formulation, which has that one, keeps it. The case says so, the certificate gives
  // the quintic's own factor, and the plan, that motion, is the least over.
  const auto caseOf = [](const std::string& torque) { return hex3QuinticCase("11", torque); };
  const PlanReport loose = planCase(caseOf("[100, 100, 100]"));
  ASSERT_TRUE(loose.summary.refine);
  EXPECT_EQ(loose.summary.refine->verdict, "reached");
  const double peak = loose.summary.joint_torques.exact_peak_abs_Nm.at(0);
  ASSERT_GT(peak, 0.0);
  // Below the peak: 0.9 of it.
  std::ostringstream limit;
  limit.precision(17);
  limit << 0.9 * peak;
  const PlanningCase c = caseOf("[" + limit.str() + ", 100, 100]");
  ASSERT_EQ(c.case_warnings.size(), 1u);
  EXPECT_NE(c.case_warnings[0].find("joint 'j1' (joint 1): the paper formulation's one motion to qf_deg, the quintic, "
                                    "peaks at"),
            std::string::npos)
      << c.case_warnings[0];
  const PlanReport r = planCase(c);
  ASSERT_TRUE(r.summary.refine);
  EXPECT_EQ(r.summary.refine->verdict, "met, limits not respected");
  const LimitCertificate& cert = r.summary.refine->certificate;
  EXPECT_TRUE(cert.unattainable);
  ASSERT_EQ(cert.torque_excess.size(), 3u);
  EXPECT_NEAR(cert.torque_excess[0], 1 / 0.9 - 1, 1e-9);
  EXPECT_EQ(cert.torque_excess[1], 0.0);
  EXPECT_EQ(cert.velocity_acceleration_excess, std::vector<double>(3, 0.0));
  EXPECT_TRUE(r.summary.refine->best.least_possible_excess);
  // The plan is the same motion as the one within its torque limits.
  EXPECT_NEAR(r.summary.joint_torques.exact_peak_abs_Nm.at(0), peak, 1e-12 * peak);
}

TEST(Planning, AStartJustOverItsCertifiedLimitsIsBroughtWithinThem) {
  // A generated arm (tests/data/random17057.yaml) whose joints 2 and 4 no curve of the degree keeps
  // within their limits, on a fixed base whose objective is 0 for every motion. Before the
  // least-excess solve was relaxed from the raised limits, every start stopped on ftol (24-33
  // evaluations) 1.1e-4 to 1.1e-3 beyond the certified factors, and the plan was not at the least
  // excess. The relaxed solve brings it within every certified factor.
  const PlanningCase c = loadPlanningCase(test::sourcePath("tests/data/random17057.yaml"));
  const PlanReport r = planCase(c);
  ASSERT_TRUE(r.summary.refine);
  const RefineReport& refine = *r.summary.refine;
  const LimitCertificate& cert = refine.certificate;
  ASSERT_TRUE(cert.unattainable);
  ASSERT_EQ(cert.velocity_acceleration_excess.size(), 6u);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(cert.velocity_acceleration_excess[i] > 0, i == 1 || i == 3) << i;
  EXPECT_TRUE(refine.best.least_possible_excess);
  EXPECT_NE(r.summary.brief().find("and no motion is less over (certified)"), std::string::npos) << r.summary.brief();
  // Every joint within its certified factor (kCertifiedExcessRtol), and the two certified ones at
  // it: the linear program's bound is a lower bound (to its own accuracy, 1e-7).
  for (const JointLimitReport& j : r.summary.limits.joints) {
    const double e = cert.velocity_acceleration_excess[j.joint - 1];
    const double factor = std::max(j.peak_qdot_over_limit, j.peak_qddot_over_limit);
    EXPECT_LE(factor, 1 + e + kCertifiedExcessRtol * (1 + e)) << j.joint;
    if (e > 0) {
      EXPECT_GE(factor, 1 + e - 1e-6) << j.joint;
    }
  }
}

TEST(Planning, WithEveryStartOverTheLimitsThePlanIsTheLeastOver) {
  // Joint 1 of hex3 turns 40 deg in 4.6 s within 10 deg/s and 20 deg/s^2: a rest-to-rest motion
  // can (4.5 s at least), a degree-8 curve cannot (the case says so: leastLimitScales), and every
  // start ends over the limits. The plan is the start nearest to respecting them; it was the one
  // with the lowest objective (random #1, 13 times over the least exceeding start's). Each start
  // is solved for its least excess (refine.least_excess), and the least factor the plan exceeds
  // the limits by is the linear program's, found by another method (an LP per joint against
  // SLSQP on every joint's window maxima at once). Among the starts at that factor, the plan is
  // the one of least objective.
  const PlanningCase c = loadPlanningCase(test::sourcePath("tests/data/hex3-too-fast.yaml"));
  // Not its duration alone (a rest-to-rest motion can), but its degree rules out every motion.
  ASSERT_EQ(c.case_warnings.size(), 1u);
  EXPECT_NE(c.case_warnings[0].find("joint 'j1' (joint 1): no curve of trajectory.degree 8 from q0_deg to qf_deg in "
                                    "T_s = 4.5999999999999996 s"),
            std::string::npos)
      << c.case_warnings[0];
  const std::vector<JointLimitScale> scales = leastLimitScales(c.refine_problem.formulation, 4.6, c.refine_problem.limits);
  ASSERT_EQ(scales.size(), 3u);
  EXPECT_TRUE(scales[0].unattainable());
  EXPECT_FALSE(scales[1].unattainable());
  EXPECT_FALSE(scales[2].unattainable());
  const PlanReport r = planCase(c);
  // No plan beats the certificate: the plan's joint 1 peaks over the limits by at least its factor.
  const nlohmann::json joint1 = r.summary.toJson()["limits"]["joints"][0];
  EXPECT_GE(std::max(joint1["peak_qdot_over_limit"].get<double>(), joint1["peak_qddot_over_limit"].get<double>()),
            scales[0].lower * (1 - 1e-12));
  ASSERT_TRUE(r.summary.refine);
  const RefineReport& refine = *r.summary.refine;
  EXPECT_EQ(refine.verdict, "limits not respected");
  EXPECT_FALSE(r.summary.limits.respected);
  double least_objective = HUGE_VAL;
  for (const RefinedCandidate& k : refine.candidates) {
    EXPECT_GT(k.limit_violation, 0) << k.label;
    EXPECT_GT(k.limit_excess_factor, 0) << k.label;
    if (k.least_possible_excess) least_objective = std::min(least_objective, k.objective);
  }
  EXPECT_TRUE(refine.best.least_possible_excess);
  EXPECT_EQ(refine.best.objective, least_objective);
  // Only joint 1 is certified: joints 2 and 3 keep their own limits, to kCertifiedExcessRtol (the
  // least-excess solve alone let them go to 1.14 and 1.19 times theirs, every limit raised by
  // joint 1's factor).
  for (int j : {1, 2}) {
    const nlohmann::json joint = r.summary.toJson()["limits"]["joints"][j];
    EXPECT_LE(joint["peak_qdot_over_limit"].get<double>(), 1 + kCertifiedExcessRtol) << joint.dump();
    EXPECT_LE(joint["peak_qddot_over_limit"].get<double>(), 1 + kCertifiedExcessRtol) << joint.dump();
  }
  EXPECT_LE(refine.best.excess_beyond_certified, kCertifiedExcessRtol * (1 + refine.best.limit_excess_factor));
  // The plan exceeds them by the certified least factor: the LP's lower bound (its two bounds
  // meet to 1e-5 relative, limit_scale.hpp), to kCertifiedExcessRtol (1e-6 relative), within
  // which the objective is minimized again.
  const std::vector<JointLimitScale> tight =
      leastLimitScales(c.refine_problem.formulation, 4.6, c.refine_problem.limits, kLimitScaleSamples, true);
  const double factor = 1 + refine.best.limit_excess_factor;
  EXPECT_GE(factor, tight[0].lower * (1 - 1e-12));
  EXPECT_LE(factor, tight[0].lower * (1 + kCertifiedExcessRtol)) << tight[0].upper;
  // The typed certificate (summary.json refine.limits_certificate): joint 1's factor, the others 0.
  EXPECT_TRUE(refine.certificate.unattainable);
  EXPECT_EQ(refine.certificate.velocity_acceleration_excess, (std::vector<double>{tight[0].lower - 1, 0.0, 0.0}));
  EXPECT_EQ(refine.certificate.torque_excess, std::vector<double>(3, 0.0));
  EXPECT_NE(r.summary.brief().find("limits not respected (winner: " + refine.winner +
                                   "), its velocity, acceleration or torque peaks up to 1.198 times their limits, "
                                   "and no motion is less over (certified)"),
            std::string::npos)
      << r.summary.brief();
  // Without that solve the plan was the least over among starts minimizing Gamma.
  std::ifstream in(test::sourcePath("tests/data/hex3-too-fast.yaml"));
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const PlanningCase without = parsePlanningCase(text + "refine: {least_excess: false}\n",
                                                 "hex3-too-fast.yaml", test::sourcePath("tests/data"));
  const PlanReport rw = planCase(without);
  ASSERT_TRUE(rw.summary.refine);
  EXPECT_GT(1 + rw.summary.refine->best.limit_excess_factor, tight[0].upper * 1.01);
}

TEST(Planning, TheBriefSaysWhetherACertificateExplainsAPlanOverItsLimitsOrMargin) {
  // Over the limits by the least factor any motion needs, over limits no motion keeps, or over
  // them with neither known: then it is the starts that failed, and the brief says what to try.
  PlanSummary s;
  s.case_name = "c";
  s.refine.emplace();
  s.refine->verdict = "limits not respected";
  s.refine->best.limit_excess_factor = 0.5;
  const std::string uncertified = "1.5 times their limits; no start kept them, and no check of the case says that "
                                  "no motion can: more starts (refine.random_starts) may find one that does";
  EXPECT_NE(s.brief().find(uncertified), std::string::npos) << s.brief();
  s.refine->certificate.unattainable = true;
  EXPECT_NE(s.brief().find("1.5 times their limits, and no motion keeps them (certified: the case's warnings)"),
            std::string::npos)
      << s.brief();
  s.refine->best.least_possible_excess = true;
  EXPECT_NE(s.brief().find("1.5 times their limits, and no motion is less over (certified)"), std::string::npos)
      << s.brief();
  EXPECT_EQ(s.brief().find("no start kept"), std::string::npos) << s.brief();
  // A clearance below the margin is never certified (a start or held end within it is refused).
  s.collision.emplace();
  s.collision->margin_m = 0.02;
  s.collision->minimum.distance_m = 0.01;
  EXPECT_NE(s.brief().find("clearance 0.01 m (below the collision margin; no start kept it, and no check of the case "
                           "says that no motion can: more starts (refine.random_starts) may find one that does)"),
            std::string::npos)
      << s.brief();
  s.collision->minimum.distance_m = 0.02;
  EXPECT_NE(s.brief().find("clearance 0.02 m, "), std::string::npos) << s.brief();
  s.refine.reset();  // no refine: nothing was started
  s.collision->minimum.distance_m = 0.01;
  EXPECT_NE(s.brief().find("clearance 0.01 m (below the collision margin), "), std::string::npos) << s.brief();

  // A plan that says so, and that the hint is honest for: its one start, cut to one evaluation,
  // ends over the limits no certificate explains (the quintic straight line peaks at 1.875 x 20 /
  // 3 = 12.5 deg/s against 10), and the same start left to converge keeps them.
  const std::string text = R"(robot: robots/zhao2022_aerom.urdf
mode: free
q0_deg: [0, 0, 0, 0, 0, 0]
qf_deg: [20, 0, 0, 0, 0, 0]
T_s: 3
limits: {qdot_max_deg_s: 10, qddot_max_deg_s2: 100}
trajectory: {formulation: general, degree: 8}
search: {iterations: 1, threads: 2}
)";
  const PlanReport cut = planCase(parsePlanningCase(
      text + "refine: {candidates: 0, late_starts: 0, random_starts: 0, max_evaluations: 1, accuracy_check: false}\n",
      "one-joint-fast.yaml", test::sourcePath("examples")));
  ASSERT_TRUE(cut.summary.refine);
  EXPECT_EQ(cut.summary.refine->verdict, "limits not respected");
  EXPECT_FALSE(cut.summary.refine->certificate.unattainable);
  EXPECT_NE(cut.summary.brief().find(uncertified.substr(uncertified.find(';'))), std::string::npos)
      << cut.summary.brief();
  const PlanReport whole = planCase(parsePlanningCase(
      text + "refine: {candidates: 0, late_starts: 0, random_starts: 0}\n", "one-joint-fast.yaml",
      test::sourcePath("examples")));
  ASSERT_TRUE(whole.summary.refine);
  EXPECT_EQ(whole.summary.refine->verdict, "within the limits");
}

TEST(Planning, ALimitNoMotionCanRespectEndsTheRoundsAfterTheFirstSolve) {
  // hex3 under a hovering UAV (fixed base, gravity) with 0.2 N m torque limits: joint 2 needs
  // 0.39 N m at rest at q0, where every motion starts at rest. The re-solve rounds, which exist to
  // remove an excess, could only spend evaluations (3, 5 and 3 solves of the three starts; 90 s
  // on a random 8-joint case): each start now ends after its first solve.
  const std::string text = "robot: " + test::sourcePath("tests/data/hex3.urdf") + R"(
mode: fixed
gravity_m_s2: [0, 0, -9.80665]
q0_deg: [0, 10, 0]
qf_deg: [40, -20, 30]
T_s: 5
limits: {q_deg: robot, qdot_max_deg_s: 120, qddot_max_deg_s2: 200, torque_max_Nm: 0.2}
trajectory: {formulation: general, degree: 8}
)";
  // The objective's rounds alone (least_excess: below).
  const std::string starts = "refine: {candidates: 1, late_starts: 0, random_starts: 1, accuracy_check: false";
  const PlanningCase c = parsePlanningCase(text + starts + ", least_excess: false}\n", "hex3-weight.yaml", "/");
  ASSERT_FALSE(c.case_warnings.empty());
  EXPECT_NE(c.case_warnings[0].find("at rest at q0_deg"), std::string::npos) << c.case_warnings[0];
  const PlanReport r = planCase(c);
  ASSERT_TRUE(r.summary.refine);
  EXPECT_EQ(r.summary.refine->verdict, "limits not respected");
  const PlanningProblem& p = c.refine_problem;
  const Eigen::VectorXd rest = Eigen::VectorXd::Zero(3);
  const Eigen::VectorXd tau = jointTorques(*c.robot, p.formulation.q0(), rest, rest, p.mode, p.gravityInBase()).tau;
  const double at_rest = tau.cwiseAbs().maxCoeff() - 0.2;  // N m over the limit, whatever the motion
  EXPECT_GT(at_rest, 0.18);
  int refined = 0;
  for (const RefinedCandidate& k : r.summary.refine->candidates) {
    if (!k.refined) continue;
    ++refined;
    EXPECT_EQ(k.solves, 1) << k.label;
    EXPECT_GE(k.limit_violation, at_rest * (1 - 1e-12)) << k.label;
  }
  EXPECT_EQ(refined, 3);
  // Each start ends at the factor the torque at rest gives, which no motion is below. With
  // least_excess, each solves the problem with the limits raised to that factor: one solve, at it
  // (the straight line had also left a position excess, 0.0073 of joint 2's range, which is gone),
  // and of a lower objective than the rounds under the limits themselves, which no iterate keeps,
  // left (142.3 against 219.2, in 56 evaluations against 826).
  const PlanReport le = planCase(parsePlanningCase(text + starts + "}\n", "hex3-weight.yaml", "/"));
  ASSERT_TRUE(le.summary.refine);
  EXPECT_EQ(le.summary.refine->verdict, "limits not respected");
  const double at_rest_factor = tau.cwiseAbs().maxCoeff() / 0.2 - 1;
  const auto& before = r.summary.refine->candidates;
  const auto& after = le.summary.refine->candidates;
  ASSERT_EQ(before.size(), after.size());
  for (size_t i = 0; i < after.size(); ++i) {
    if (!after[i].refined) continue;
    EXPECT_NEAR(before[i].limit_excess_factor, at_rest_factor, 1e-6 * at_rest_factor) << before[i].label;
    EXPECT_GE(after[i].limit_excess_factor, at_rest_factor * (1 - 1e-12)) << after[i].label;
    EXPECT_LE(after[i].limit_excess_factor, at_rest_factor + kCertifiedExcessRtol * (1 + at_rest_factor))
        << after[i].label;
    EXPECT_TRUE(after[i].least_possible_excess) << after[i].label;
    EXPECT_EQ(after[i].geometric_excess, 0.0) << after[i].label;
    EXPECT_EQ(after[i].solves, 1) << after[i].label << ": " << after[i].status;
    EXPECT_NE(after[i].status.find("(at the least excess)"), std::string::npos) << after[i].label;
  }
  EXPECT_LT(le.summary.refine->best.objective, r.summary.refine->best.objective);
  // The typed certificate: joint 2's torque at rest, no velocity or acceleration factor.
  const LimitCertificate& certificate = le.summary.refine->certificate;
  EXPECT_TRUE(certificate.unattainable);
  ASSERT_EQ(certificate.torque_excess.size(), 3u);
  EXPECT_DOUBLE_EQ(certificate.torque_excess[1], at_rest_factor);
  EXPECT_EQ(certificate.velocity_acceleration_excess, std::vector<double>(3, 0.0));
}

// hex3 (tests/data) moving from [0, 10, 0] to [40, -20, 30] deg on a fixed base, with Gamma_1
// alone, which is 0 for every motion of a fixed base.
std::string hex3ZeroObjectiveCase(const std::string& T_s, const std::string& limits, int degree) {
  return "robot: " + test::sourcePath("tests/data/hex3.urdf") + "\nmode: fixed\nq0_deg: [0, 10, 0]\n" +
         "qf_deg: [40, -20, 30]\nT_s: " + T_s + "\nlimits: " + limits +
         "\ntrajectory: {formulation: general, degree: " + std::to_string(degree) + "}\ncost: {gamma1: 1, gamma2: 0}\n";
}

TEST(Planning, AStartThatStopsOverTheLimitsIsSolvedForItsLeastExcessAndThenWithinThem) {
  // Gamma_1 alone of a fixed base is 0 for every motion, so SLSQP's ftol holds at once, wherever
  // the torque rows stand: two of hex3's eight starts stopped over its 1.2 mN m torque limits
  // (found with refine.least_excess off). Their least-excess solves reach motions within the
  // limits, from which the objective is minimized again: every start ends within them.
  const std::string text = hex3ZeroObjectiveCase(
      "6", "{q_deg: robot, qdot_max_deg_s: 30, qddot_max_deg_s2: 60, torque_max_Nm: 0.0012}", 8);
  const auto over = [](const PlanReport& r) {
    int n = 0;
    for (const RefinedCandidate& k : r.summary.refine->candidates) n += k.refined && k.limit_violation > 0;
    return n;
  };
  const PlanReport without = planCase(parsePlanningCase(text + "refine: {least_excess: false}\n", "hex3-mNm.yaml", "/"));
  ASSERT_TRUE(without.summary.refine);
  EXPECT_GE(over(without), 1);
  const PlanReport with = planCase(parsePlanningCase(text, "hex3-mNm.yaml", "/"));
  ASSERT_TRUE(with.summary.refine);
  EXPECT_EQ(over(with), 0);
  int continued = 0;
  for (const RefinedCandidate& k : with.summary.refine->candidates)
    continued += k.status.find("(least excess), then ") != std::string::npos;
  EXPECT_GE(continued, 1);
  EXPECT_EQ(with.summary.refine->verdict, "within the limits");
}

TEST(Planning, AnObjectiveThatIsZeroForEveryPathEndsItsSolves) {
  // Gamma_1 alone of a fixed base, which does not move: the objective is 0 whatever x, and SLSQP,
  // over limits a degree-6 curve cannot meet, stepped to NaN control points, where the objective
  // was still finite and the limit windows' branch and bound then never ended (the plan hung:
  // bernsteinMax of NaN coefficients, Bezier.BernsteinMaxOfCoefficientsThatAreNotFiniteIsNaNAtOnce).
  // Since the case certifies those limits out of reach (leastLimitScales), each start ends after
  // its first solve, before such a step: with bernsteinMax's guard taken out this plan no longer
  // hangs, so the guard's own test is the Bezier one; this one keeps the plan's verdict and the
  // case's warnings.
  const std::string text = hex3ZeroObjectiveCase("9", "{q_deg: robot, qdot_max_deg_s: 5, qddot_max_deg_s2: 20}", 6);
  const PlanningCase c = parsePlanningCase(text, "hex3-zero-objective.yaml", "/");
  // The case says so, and that no degree-6 curve keeps any joint's limits.
  ASSERT_EQ(c.case_warnings.size(), 4u);
  for (int j = 0; j < 3; ++j)
    EXPECT_NE(c.case_warnings[j].find("(joint " + std::to_string(j + 1) + "): no curve of trajectory.degree 6"),
              std::string::npos)
        << c.case_warnings[j];
  EXPECT_NE(c.case_warnings[3].find("cost.gamma2: 0 with mode fixed: the base does not move, so the objective is 0"),
            std::string::npos)
      << c.case_warnings[3];
  const PlanReport r = planCase(c);
  ASSERT_TRUE(r.summary.refine);
  EXPECT_EQ(r.summary.refine->verdict, "limits not respected");
  EXPECT_EQ(r.summary.cost.total, 0.0);
  for (const RefinedCandidate& k : r.summary.refine->candidates) EXPECT_TRUE(k.x.allFinite()) << k.label;
  // With a collision constraint the rows at such a step were FCL's, which aborted the process
  // (libccd's GJK asserts on NaN placements): a NaN step is refused before any row is evaluated.
  const PlanningCase with_rows =
      parsePlanningCase(text + "constraints: {collision: {margin_m: 0.01}}\n", "hex3-zero-objective-rows.yaml", "/");
  const PlanReport rr = planCase(with_rows);
  ASSERT_TRUE(rr.summary.refine);
  EXPECT_EQ(rr.summary.refine->verdict, "limits not respected");
}

TEST(Planning, AStepWhereTheFunctionsAreNotFiniteIsRefusedNotFatal) {
  // A re-orientation (8 deg of yaw, q^f = q0) on a robot aerom was not tuned on, refined through
  // RK4 and forward-mode Jets: SLSQP's first identity-Hessian steps land where RK4's Jacobian is
  // not finite (evaluations 128-155 of the straight line's solve, counted by a print made by
  // hand). Those points are refused (SLSQP backtracks), not the end of the plan: before, the first
  // ended it with "refine: the NLP functions or their Jacobian are not finite".
  const std::string text = hex3Reorientation() + R"(integrator: {method: rk4}
refine: {candidates: 0, late_starts: 0, random_starts: 0, accuracy_check: false, max_evaluations: 200}
)";
  const PlanningCase c = parsePlanningCase(text, "hex3-reorient.yaml", "/");
  const PlanReport r = planCase(c);
  ASSERT_TRUE(r.summary.refine);
  const RefinedCandidate& best = r.summary.refine->best;
  EXPECT_EQ(best.label, "straight line");
  EXPECT_GT(best.evaluations, 155);  // it went on past the refused points
  EXPECT_TRUE(best.feasible);
  EXPECT_EQ(r.summary.refine->verdict, "reached");  // in RK4's discretization (no accuracy check)
  ASSERT_FALSE(r.refine_convergence.empty());
  for (const RefineProgress& p : r.refine_convergence) {  // the refused points are not recorded
    EXPECT_TRUE(std::isfinite(p.objective));
    EXPECT_TRUE(std::isfinite(p.constraint_violation));
  }
}

TEST(Planning, ACvodeSearchIsRefinedOnMagnus6AndReachesTheTarget) {
  // The same re-orientation with the search on CVODE: the refine takes Magnus6 (exact tangent
  // gradients, sixth order). On RK4, as before, four doublings of the steps left the plan 3.4e-10
  // rad from the target by the reference integration, "not reached" with default settings.
  const std::string text = hex3Reorientation() + R"(integrator: {method: cvode-adams}
refine: {candidates: 0, late_starts: 0, random_starts: 0}
)";
  const PlanningCase c = parsePlanningCase(text, "hex3-reorient.yaml", "/");
  EXPECT_EQ(c.search_problem.integrator.kind, IntegratorKind::CvodeAdams);
  EXPECT_EQ(c.refine_problem.integrator.kind, IntegratorKind::Magnus6);
  const PlanReport r = planCase(c);
  ASSERT_TRUE(r.summary.refine);
  EXPECT_EQ(r.summary.refine->verdict, "reached");
  EXPECT_LE(r.summary.refine->accuracy.constraint_norm_reference, 1e-10);  // accuracy_tolerance, rad
}

TEST(Planning, ABasePositionTargetIsReachedOnItsSphereOnlyAndElseApproachedExactly) {
  // Zero linear momentum keeps the system CoM r_g still, so p(T) = r_g - R(T) rho_g(q^f): a final
  // base position can be reached only on the sphere of radius |rho_g(q^f)| about r_g, by turning
  // R(T) (docs/model.md). Off it, the closest approach is the distance to the sphere.
  const std::string robot = test::sourcePath("tests/data/hex3.urdf");
  const auto caseWith = [&](const Vec3<double>& p, const std::string& attitude = "rpy_deg: [0, 0, 0]}") {
    std::ostringstream t;
    t.precision(17);
    t << "robot: " << robot << R"(
mode: free
q0_deg: [0, 10, 0]
qf_deg: [40, -20, 30]
T_s: 4
base:
  desired: {position_m: [)" << p.x() << ", " << p.y() << ", " << p.z() << "], " << attitude << R"(
  constrain_position: true
limits: {q_deg: robot, qdot_max_deg_s: 120, qddot_max_deg_s2: 200}
trajectory: {formulation: general, degree: 9}
cost: {gamma1: 1, gamma2: 0}
)";
    return parsePlanningCase(t.str(), "hex3-base-position.yaml", "/");
  };
  const RobotModel m = loadRobotUrdfFile(robot).model;
  const auto rho = [&](const Eigen::VectorXd& q) {
    KinematicsData data(m);
    forwardKinematics(m, data, q);
    computeMomentumMatrices(m, data);
    return Vec3<double>(data.system_com);
  };
  const Vec3<double> rg = rho(test::deg({0, 10, 0}));  // the base starts at the origin, unrotated
  const Vec3<double> rho_f = rho(test::deg({40, -20, 30}));
  const double radius = rho_f.norm();

  const Vec3<double> off(0.003, 0, 0);  // 5.6 mm from the sphere
  const double gap = std::abs((rg - off).norm() - radius);
  ASSERT_GT(gap, 1e-3);
  // The case says so before planning, with the sphere (and the point, with the attitude given).
  const PlanningCase far_case = caseWith(off);
  ASSERT_EQ(far_case.case_warnings.size(), 1u);
  EXPECT_NE(far_case.case_warnings[0].find("base.desired.position_m: with q^f given, a free base ends on the sphere of radius"),
            std::string::npos) << far_case.case_warnings[0];
  char gap_text[32];
  std::snprintf(gap_text, sizeof gap_text, "%.3g m from it", gap);
  EXPECT_NE(far_case.case_warnings[0].find(gap_text), std::string::npos) << far_case.case_warnings[0];
  const PlanReport far = planCase(far_case);
  ASSERT_TRUE(far.summary.refine);
  EXPECT_EQ(far.summary.refine->verdict, "not reached within the limits");
  EXPECT_TRUE(far.summary.refine->best.closest_approach);
  EXPECT_NEAR(far.summary.refine->accuracy.constraint_norm_reference, gap, 1e-10);  // m

  // On the sphere, where the base ends turned by 5 deg about its x axis (the motion can turn it so).
  const Vec3<double> on = rg - rotationFromRpy<double>(Vec3<double>(5, 0, 0) * kRadPerDeg) * rho_f;
  const PlanningCase near_case = caseWith(on);
  EXPECT_TRUE(near_case.case_warnings.empty()) << near_case.case_warnings[0];
  const PlanReport near = planCase(near_case);
  ASSERT_TRUE(near.summary.refine);
  EXPECT_EQ(near.summary.refine->verdict, "reached");
  EXPECT_LE(near.summary.refine->accuracy.constraint_norm_reference, 1e-10);
  // With the final attitude constrained as well the position is one point: there, no warning; 1 mm
  // beside it, one that names the point.
  const std::string turned = "rpy_deg: [5, 0, 0]}\n  constrain_attitude: true";
  EXPECT_TRUE(caseWith(on, turned).case_warnings.empty());
  const std::vector<std::string> beside = caseWith(on + Vec3<double>(0, 0.001, 0), turned).case_warnings;
  ASSERT_EQ(beside.size(), 1u);
  char point[96];
  std::snprintf(point, sizeof point, "ends at [%.6g, %.6g, %.6g] m", on.x(), on.y(), on.z());
  EXPECT_NE(beside[0].find(point), std::string::npos) << beside[0];
  EXPECT_NE(beside[0].find("0.001 m from it: no motion reaches it"), std::string::npos) << beside[0];
}

TEST(Planning, AMeshInAnUnresolvedPackageStopsOnlyWhatNeedsIt) {
  // A URDF from a ROS package, its meshes not on ROS_PACKAGE_PATH, had been refused when it loaded,
  // though a plan needs masses and joints only. Now it loads with a warning; a case with collision
  // constraints, which needs the mesh, is refused naming it and the variable.
  const fs::path dir = fs::temp_directory_path() / ("aerom_planning_package_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ifstream in(test::sourcePath("tests/data/hex3.urdf"));
  std::string urdf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  urdf = replaced(urdf, "<link name=\"l3\">",
                  "<link name=\"l3\"><collision><geometry><mesh filename=\"package://hex3_description/l3.stl\"/>"
                  "</geometry></collision>");
  std::ofstream(dir / "hex3-pkg.urdf") << urdf;
  const char* saved = std::getenv("ROS_PACKAGE_PATH");
  const std::string saved_value = saved ? saved : "";
  unsetenv("ROS_PACKAGE_PATH");
  const std::string plain = "robot: " + (dir / "hex3-pkg.urdf").string() + R"(
mode: free
q0_deg: [0, 10, 0]
qf_deg: [40, -20, 30]
T_s: 4
limits: {q_deg: robot, qdot_max_deg_s: 120, qddot_max_deg_s2: 200}
trajectory: {formulation: general, degree: 8}
)";
  const PlanningCase c = parsePlanningCase(plain, "pkg.yaml", "/");
  ASSERT_EQ(c.robot_warnings.size(), 1u);
  EXPECT_NE(c.robot_warnings[0].find("package 'hex3_description' is in no folder of ROS_PACKAGE_PATH (unset)"),
            std::string::npos) << c.robot_warnings[0];
  try {
    parsePlanningCase(plain + "constraints: {collision: {margin_m: 0.01}}\n", "pkg.yaml", "/");
    ADD_FAILURE() << "a collision case without its mesh was accepted";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("pkg.yaml: robot: collision geometry: collision shape 'l3:mesh#0': mesh "
                        "'package://hex3_description/l3.stl'"), std::string::npos) << what;
    EXPECT_NE(what.find("is in no folder of ROS_PACKAGE_PATH (unset)"), std::string::npos) << what;
  }
  if (saved) setenv("ROS_PACKAGE_PATH", saved_value.c_str(), 1); else unsetenv("ROS_PACKAGE_PATH");
  fs::remove_all(dir);
}

TEST(Planning, ALostContinuationFallsBackToAProjection) {
  // The accuracy check continues the best plan at doubled steps. Here (a 10 deg re-orientation of
  // tests/data/hexa_arm4.urdf at degree 16, the straight line alone) SLSQP's continuation at 96
  // steps ended off h = 0, and the plan stayed at 48 steps, 1.5e-10 rad from the target by CVODE
  // against the 1e-10 of "reached": "not reached by the reference integration". The plan the
  // continuation started from misses h = 0 at 96 steps by the discretizations' difference alone; a
  // Gauss-Newton projection there meets it within the limits, and the check goes on from it.
  const std::string text = "robot: " + test::sourcePath("tests/data/hexa_arm4.urdf") + R"(
mode: free
q0_deg: [0, 20, -30, 10]
qf_deg: [60, -40, 60, -90]
T_s: 100000
base:
  desired: {rpy_deg: [0, 0, 10]}
  reference: desired
  constrain_attitude: true
limits: {q_deg: robot, qdot_max_deg_s: 60, qddot_max_deg_s2: 60}
trajectory: {formulation: general, degree: 16}
refine: {candidates: 0, late_starts: 0, random_starts: 0}
)";
  const PlanningCase c = parsePlanningCase(text, "arm4.yaml", "/");
  const PlanReport r = planCase(c);
  ASSERT_TRUE(r.summary.refine);
  const RefineReport& refine = *r.summary.refine;
  EXPECT_NE(refine.best.status.find("(infeasible), then the plan before it PROJECTED at"), std::string::npos)
      << refine.best.status;
  EXPECT_EQ(refine.verdict, "reached") << refine.best.status;
  EXPECT_TRUE(refine.accuracy.passed);
  EXPECT_LE(refine.accuracy.constraint_norm_reference, c.options.refine.accuracy_tolerance);
  EXPECT_LE(r.summary.base_final_to_desired->attitude_error_deg, 1e-8);
  EXPECT_TRUE(r.summary.limits.respected);
}

TEST(Planning, LockJointsLoadsARobotWithRotorsAndFingers) {
  const std::string text = "robot: " + test::sourcePath("tests/data/quad_rotors_gripper.urdf") + R"(
lock_joints: [rotor_0_joint, rotor_1_joint, rotor_2_joint, rotor_3_joint, finger_left_joint, finger_right_joint]
mode: free
q0_deg: [0, 30]
qf_deg: [40, -20]
T_s: 3
limits: {q_deg: robot, qdot_max_deg_s: 60, qddot_max_deg_s2: 90}
trajectory: {formulation: general, degree: 8}
cost: {gamma1: 1, gamma2: 0}
refine: {candidates: 1, late_starts: 0, random_starts: 0}
)";
  const PlanningCase c = parsePlanningCase(text, "quad.yaml", "/");
  EXPECT_EQ(c.robot->nq(), 2);
  ASSERT_EQ(c.lock_joints.size(), 6u);
  EXPECT_EQ(c.echo["lock_joints"][5], "finger_right_joint");
  const PlanReport r = planCase(c);
  ASSERT_TRUE(r.summary.refine);
  EXPECT_EQ(r.summary.refine->verdict, "within the limits");
  EXPECT_GT(r.summary.cost.gamma1, 0.0);
  // A name that is no joint of the robot: the field is named.
  std::string typo = text;
  typo.replace(typo.find("rotor_3_joint"), 13, "rotor_4_joint");
  try {
    parsePlanningCase(typo, "quad.yaml", "/");
    ADD_FAILURE() << "an unknown locked joint was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("quad.yaml: lock_joints: "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'rotor_4_joint'"), std::string::npos) << e.what();
  }
  // Without it the rotors branch off the base: the robot is refused, and the message says what to do.
  std::string unlocked = text;
  unlocked.erase(unlocked.find("lock_joints:"), unlocked.find("mode:") - unlocked.find("lock_joints:"));
  try {
    parsePlanningCase(unlocked, "quad.yaml", "/");
    ADD_FAILURE() << "a branching robot was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("lock_joints"), std::string::npos) << e.what();
  }
  // Cases without the field echo an empty list.
  EXPECT_TRUE(parsePlanningCase(smallCase(), "small.yaml", "/").echo["lock_joints"].empty());
}

TEST(Planning, Eq20WithoutAMotionIsRefusedNamingTheField) {
  // q^f = q0: Eq. 20 gives 0 s (paper formulation), or 1e-8 s or so where the general
  // formulation's straight line, fitted to the degree, moves by rounding (the plan then failed in
  // the integration, "sample times must increase strictly").
  for (const std::string formulation : {"paper", "general"}) {
    std::string text = replaced(smallCase(), "qf_deg: [-10, -20, 0, 0, 0, -40]", "qf_deg: [5, -10, 10, 20, -10, -20]");
    text = replaced(text, "T_s: 20", "T_s: eq20\ntrajectory: {formulation: " + formulation +
                                         (formulation == "general" ? ", degree: 10}" : "}"));
    try {
      parsePlanningCase(text, "still.yaml", "/");
      ADD_FAILURE() << formulation << ": eq20 without a motion was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("still.yaml: T_s: eq20 gives T = "), std::string::npos) << e.what();
    }
  }
}

TEST(Planning, APeakAttitudePlanIsCheckedAgainstTheReferencePeak) {
  // refine.objective: peak_attitude minimizes the peak over the quadrature nodes. The accuracy
  // check measures the peak at 1 ms samples of the reference integration and refines the nodes
  // until the two agree to accuracy_gamma_rtol; before, it compared nothing (its reference was
  // Gamma, 20.75, beside a node peak of 4.6734 deg; the report's 401 samples see 4.6792).
  const std::string text = "robot: " + test::sourcePath("tests/data/hex3.urdf") + R"(
mode: free
q0_deg: [-60, 20, 30]
qf_deg: [60, -30, 40]
T_s: 3
limits: {q_deg: robot, qdot_max_deg_s: 150, qddot_max_deg_s2: 300}
trajectory: {formulation: general, degree: 8}
cost: {gamma1: 1, gamma2: 0}
refine: {objective: peak_attitude, candidates: 1, late_starts: 0, random_starts: 1}
)";
  const PlanReport r = planCase(parsePlanningCase(text, "hex3-peak.yaml", "/"));
  ASSERT_TRUE(r.summary.refine);
  const AccuracyCheck& a = r.summary.refine->accuracy;
  EXPECT_TRUE(a.passed);
  EXPECT_GT(a.rounds, 0);  // 12 panels miss the peak by more than 1e-4
  EXPECT_LE(std::abs(a.objective_discrete - a.objective_reference), 1e-4 * a.objective_reference);
  EXPECT_EQ(r.summary.refine->best.objective, a.objective_discrete);
  // The report's own integration (CVODE, 401 samples) sees the same peak.
  const double report_peak = r.summary.base_disturbance.peak_attitude_deg;
  EXPECT_NEAR(a.objective_reference, report_peak, 1e-4 * report_peak);
}

TEST(Planning, ATimeShorterThanTheLimitsAllowIsSaid) {
  // Joint 1 moves 70 deg within 60 deg/s and 90 deg/s^2, at rest at both ends: bang-coast-bang
  // takes 70/60 + 60/90 s (the coast is reached, 70 >= 60^2/90), and no motion takes less.
  const auto caseWith = [](double T) {
    return parsePlanningCase("robot: " + test::sourcePath("tests/data/hex3.urdf") + R"(
mode: free
q0_deg: [-30, 10, 20]
qf_deg: [40, -20, -30]
T_s: )" + std::to_string(T) + R"(
limits: {q_deg: robot, qdot_max_deg_s: 60, qddot_max_deg_s2: 90}
trajectory: {formulation: general, degree: 8}
refine: {candidates: 1, late_starts: 0, random_starts: 0}
)",
                             "short.yaml", "/");
  };
  int joint = -1;
  const double least = minimumRestToRestTime(test::deg({-30, 10, 20}), test::deg({40, -20, -30}),
                                             test::deg({60, 60, 60}), test::deg({90, 90, 90}), &joint);
  EXPECT_NEAR(least, 70.0 / 60 + 60.0 / 90, 1e-15);
  EXPECT_EQ(joint, 0);
  // Short of the coast (|dq| < v^2 / a): 2 sqrt(|dq| / a).
  EXPECT_NEAR(minimumRestToRestTime(test::deg({0}), test::deg({10}), test::deg({60}), test::deg({90})),
              2 * std::sqrt(10.0 / 90), 1e-15);
  const PlanningCase short_case = caseWith(0.5);
  ASSERT_EQ(short_case.case_warnings.size(), 1u);
  EXPECT_NE(short_case.case_warnings[0].find("short.yaml: T_s: 0.5 s is shorter than the 1.83333"), std::string::npos)
      << short_case.case_warnings[0];
  EXPECT_NE(short_case.case_warnings[0].find("needs (joint '"), std::string::npos) << short_case.case_warnings[0];
  const PlanReport r = planCase(short_case);
  EXPECT_FALSE(r.summary.limits.respected);  // as it must be: no plan of 0.5 s can
  EXPECT_EQ(r.summary.toJson()["case_warnings"].size(), 1u);
  // Just above the least time, only a bang-coast-bang profile can: a degree-8 curve cannot, and the
  // case says that instead (leastLimitScales); at twice the least time nothing is said.
  const PlanningCase just_above = caseWith(least * 1.001);
  ASSERT_EQ(just_above.case_warnings.size(), 1u);
  EXPECT_NE(just_above.case_warnings[0].find("joint 1): no curve of trajectory.degree 8"), std::string::npos)
      << just_above.case_warnings[0];
  EXPECT_TRUE(caseWith(least * 2).case_warnings.empty());
  EXPECT_TRUE(parsePlanningCase(smallCase(), "small.yaml", "/").case_warnings.empty());
}

TEST(Planning, RobotLimitsAreTheUrdfVelocityAndEffort) {
  // `robot` takes each joint's <limit velocity> (rad/s) and <limit effort> (N m): hex3's are 2 and
  // 5 for every joint.
  const std::string hex3 = test::sourcePath("tests/data/hex3.urdf");
  const auto caseOn = [](const std::string& robot, const std::string& dir) {
    return parsePlanningCase("robot: " + robot + R"(
mode: free
q0_deg: [-30, 10, 20]
qf_deg: [40, -20, -30]
T_s: 5
limits: {q_deg: robot, qdot_max_deg_s: robot, qddot_max_deg_s2: 90, torque_max_Nm: robot}
trajectory: {formulation: general, degree: 8}
)",
                             "robot-limits.yaml", dir);
  };
  const PlanningCase c = caseOn(hex3, "/");
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(c.refine_problem.limits.qdot_max[i], 2.0);
    EXPECT_EQ(c.refine_problem.limits.torque_max[i], 5.0);
  }
  EXPECT_EQ(c.echo["limits"]["torque_max_Nm"], nlohmann::json({5.0, 5.0, 5.0}));
  // A joint without a rating is named.
  std::ifstream in(hex3);
  std::string urdf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string j2 = R"(upper="1.5" effort="5")";
  urdf.replace(urdf.find(j2), j2.size(), R"(upper="1.5" effort="0")");
  const fs::path dir = fs::temp_directory_path() / ("aerom_robot_limits_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "no_effort.urdf") << urdf;
  try {
    caseOn("no_effort.urdf", dir.string());
    ADD_FAILURE() << "a joint without an effort limit was taken";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("limits.torque_max_Nm: robot: joint 'j2' (joint 2) has no <limit effort>"),
              std::string::npos)
        << e.what();
  }
  fs::remove_all(dir);
}

TEST(Planning, TheRefineStartsFromGivenTrajectories) {
  // An earlier plan's trajectory.json as the only start (refine.starts) wins and ends at that
  // plan's optimum: both are measured by CVODE at optima of discretizations that the accuracy
  // check holds within accuracy_gamma_rtol of it. Files of another T or motion are refused.
  const fs::path dir = fs::temp_directory_path() / ("aerom_given_starts_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string general = replaced(smallCase(), "refine:\n  candidates: 1\n",
                                       "trajectory: {formulation: general, degree: 8}\ncost: {gamma1: 1, gamma2: 0}\n"
                                       "refine:\n  candidates: 1\n"
                                       "  late_starts: 0\n  random_starts: 0\n");
  std::ofstream(dir / "first.yaml") << general;
  const PlanningCase first = loadPlanningCase((dir / "first.yaml").string());
  const PlanReport r1 = planCase(first);
  writePlanFolder(first, r1, (dir / "first").string());
  const std::string again = replaced(general, "refine:\n  candidates: 1\n",
                                     "refine:\n  candidates: 0\n  straight_line: false\n  starts: [first/trajectory.json]\n");
  std::ofstream(dir / "again.yaml") << again;
  const PlanningCase c = loadPlanningCase((dir / "again.yaml").string());
  ASSERT_EQ(c.options.refine.given_starts.size(), 1u);
  EXPECT_EQ(c.echo["refine"]["starts"], nlohmann::json({"first/trajectory.json"}));
  const PlanReport r2 = planCase(c);
  ASSERT_TRUE(r2.summary.refine);
  EXPECT_EQ(r2.summary.refine->winner, "given first/trajectory.json");
  EXPECT_TRUE(r2.summary.limits.respected);
  const double g1 = r1.summary.cost.total, g2 = r2.summary.cost.total;
  EXPECT_NEAR(g2, g1, 2 * c.options.refine.accuracy_gamma_rtol * g1);
  const auto refused = [&](const std::string& text, const std::string& fragment) {
    std::ofstream(dir / "bad.yaml") << text;
    try {
      loadPlanningCase((dir / "bad.yaml").string());
      ADD_FAILURE() << "expected an error mentioning '" << fragment << "'";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  refused(replaced(again, "T_s: 20", "T_s: 21"), "bad.yaml: refine.starts: item 0: " + (dir / "first" / "trajectory.json").string() +
                                                    ": T 20 s, the case's T_s is 21");
  refused(replaced(again, "qf_deg: [-10, -20, 0, 0, 0, -40]", "qf_deg: [-10, -20, 0, 0, 0, -41]"),
          "trajectory.json: not of the case's formulation");
  refused(replaced(again, "starts: [first/trajectory.json]", "starts: first/trajectory.json"), "refine.starts: expected a list");
  refused(replaced(again, "starts: [first/trajectory.json]", "starts: [first/none.json]"), "refine.starts: item 0: ");
  fs::remove_all(dir);
}

TEST(Planning, TheNaiveBaselineCanBeLeftOut) {
  std::string text = endEffectorCase();
  const std::string key = "  constrain: pose\n";
  text.replace(text.find(key), key.size(), key + "  naive_baseline: false\n");
  const PlanningCase c = parsePlanningCase(text, "ee.yaml", "/");
  ASSERT_TRUE(c.end_effector);
  EXPECT_FALSE(c.end_effector->naive_baseline);
  const PlanReport r = planCase(c);
  ASSERT_TRUE(r.summary.refine && r.summary.end_effector);
  EXPECT_FALSE(r.summary.end_effector->naive);  // no second plan
  EXPECT_EQ(r.summary.refine->verdict, "reached");
  EXPECT_EQ(r.summary.toJson()["end_effector"].count("naive"), 0u);
  EXPECT_EQ(r.summary.brief().find("naive baseline"), std::string::npos) << r.summary.brief();
  EXPECT_FALSE(r.summary.end_effector->target["naive_baseline"].get<bool>());
  // The default plans it, and says so in the echo.
  EXPECT_TRUE(parsePlanningCase(endEffectorCase(), "ee.yaml", "/").end_effector->naive_baseline);
  // Asked for where there is no plan to a target to compare with: refused, naming the field.
  std::string none = endEffectorCase();
  none.replace(none.find(key), key.size(), "  constrain: none\n  naive_baseline: true\n");
  none.replace(none.find("mode: free"), 10, "mode: free\nqf_deg: [-10, -20, 0, 0, 0, -40]");
  try {
    parsePlanningCase(none, "ee.yaml", "/");
    ADD_FAILURE() << "naive_baseline: true with constrain: none was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("end_effector.naive_baseline"), std::string::npos) << e.what();
  }
}

TEST(Planning, EndEffectorTargetOutOfReachIsReportedWithTheClosestApproach) {
  // 5 m away: no joint path of this arm gets there.
  const PlanningCase c = parsePlanningCase(endEffectorCase("paper", "{position_m: [5, 0, 0], rpy_deg: [0, 0, 0]}"), "ee.yaml", "/");
  const PlanReport r = planCase(c);
  ASSERT_TRUE(r.summary.refine && r.summary.end_effector);
  EXPECT_EQ(r.summary.refine->verdict, "not reached within the limits");
  EXPECT_TRUE(r.summary.refine->best.closest_approach);
  EXPECT_GT(r.summary.end_effector->final.position_error_m, 1.0);
}

TEST(Planning, AnEndEffectorTargetGivenAsAPositionHasNoAttitudeMiss) {
  // Without target.rpy_deg there is no target attitude: none is echoed, reported or weighed, and
  // the naive baseline's inverse kinematics is on the position alone (it had been reported against
  // the identity, a 100-odd degree "miss" of an attitude nobody asked for).
  std::string text = replaced(endEffectorCase("paper", "{position_m: [1.05, 0.20, -0.90]}"), "constrain: pose", "constrain: position");
  const PlanningCase c = parsePlanningCase(text, "ee.yaml", "/");
  ASSERT_TRUE(c.end_effector);
  EXPECT_FALSE(c.end_effector->has_attitude);
  EXPECT_TRUE(c.echo["end_effector"]["target"]["rpy_deg"].is_null()) << c.echo["end_effector"].dump();
  EXPECT_EQ(c.options.fitness.w_ee_angle, 0.0);
  EXPECT_LT(c.end_effector->naive_ik_residual, 1e-6);  // a position only, which this arm reaches
  const PlanReport r = planCase(c);
  ASSERT_TRUE(r.summary.refine && r.summary.end_effector);
  EXPECT_EQ(r.summary.refine->verdict, "reached");
  const EndEffectorReport& e = *r.summary.end_effector;
  EXPECT_FALSE(e.final.attitude_error_deg);
  EXPECT_FALSE(e.ee_error_attitude_deg);
  EXPECT_LT(e.final.position_error_m, 1e-9);
  ASSERT_TRUE(e.naive);
  EXPECT_FALSE(e.naive->final.attitude_error_deg);
  const nlohmann::json j = r.summary.toJson()["end_effector"];
  EXPECT_TRUE(j["final"]["attitude_error_deg"].is_null()) << j.dump();
  EXPECT_TRUE(j["ee_error_refine_discretization"]["attitude_deg"].is_null()) << j.dump();
  EXPECT_TRUE(j["naive"]["final"]["attitude_error_deg"].is_null()) << j.dump();
  const std::string brief = r.summary.brief();
  EXPECT_NE(brief.find(" m from the target"), std::string::npos) << brief;
  EXPECT_EQ(brief.find("deg from the target"), std::string::npos) << brief;
  // With the attitude given, the pose target's miss is there as before.
  const PlanningCase pose = parsePlanningCase(endEffectorCase(), "ee.yaml", "/");
  EXPECT_TRUE(pose.end_effector->has_attitude);
  EXPECT_EQ(pose.echo["end_effector"]["target"]["rpy_deg"].size(), 3u);
  // An attitude weight where there is no attitude to weigh is refused, naming the field.
  for (const auto& [bad, fragment] : std::vector<std::pair<std::string, std::string>>{
           {text + "constraints: {w_ee_angle: 10}\n", "ee.yaml: constraints.w_ee_angle: the end-effector target has no rpy_deg"},
           {smallCase() + "constraints: {w_ee_angle: 1}\n", "constraints.w_ee_angle: the case has no end_effector target"},
           {smallCase() + "constraints: {w_ee_position: 1}\n", "constraints.w_ee_position: the case has no end_effector target"}}) {
    try {
      parsePlanningCase(bad, "ee.yaml", "/");
      ADD_FAILURE() << fragment << ": accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  }
}

TEST(Planning, BadEndEffectorFieldsNameTheField) {
  const std::string good = endEffectorCase();
  for (const auto& [text, field] : std::vector<std::pair<std::string, std::string>>{
           {replaced(good, "constrain: pose", "constrain: orientation"), "ee.yaml: end_effector.constrain: 'orientation' is not one of"},
           {replaced(good, "position_m: [1.05, 0.20, -0.90], ", ""), "ee.yaml: end_effector.target.position_m: missing"},
           {replaced(good, ", rpy_deg: [165, -15, 50]", ""), "ee.yaml: end_effector.target.rpy_deg: missing"},
           {replaced(good, "[1.05, 0.20, -0.90]", "[1.05, 0.20]"), "ee.yaml: end_effector.target.position_m: expected a list of 3"},
           {replaced(good, "frame: tool0", "frame: nowhere"), "ee.yaml: end_effector.frame:"},
           {replaced(good, "frame: tool0", "frame: tool0\n  offset: 1"), "ee.yaml: end_effector.offset: unknown key"},
           {replaced(good, "constrain: pose", "constrain: none"), "ee.yaml: qf_deg: missing"}}) {
    try {
      parsePlanningCase(text, "ee.yaml", "/");
      ADD_FAILURE() << field << ": accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
}

TEST(Planning, PlanReportAndTrajectoryJsonRoundTrip) {
  const PlanningCase c = parsePlanningCase(smallCase(), "small.yaml", "/");
  const PlanReport r = planCase(c);
  EXPECT_EQ(r.summary.case_name, "small");
  EXPECT_TRUE(r.summary.limits.respected);
  EXPECT_EQ(r.solution.time.size(), 401u);
  EXPECT_NE(r.summary.brief().find("small: Gamma = "), std::string::npos);
  // trajectory.json carries the plan bit for bit (17 significant digits).
  BasePose<double> start;
  start.position = Vec3<double>(0.1, -0.2, 0.3);
  const std::string text = trajectoryFileJson(r.trajectory, start, BaseMode::Fixed, Vec3<double>::Zero());
  EXPECT_EQ(text.find("gravity_m_s2"), std::string::npos);  // written only when there is one
  const TrajectoryFile back = parseTrajectoryJson(text, "trajectory.json", 6);
  EXPECT_EQ(back.trajectory.controlPoints(), r.trajectory.controlPoints());
  EXPECT_EQ(back.trajectory.duration(), r.trajectory.duration());
  EXPECT_EQ(back.base_initial.position, start.position);
  ASSERT_TRUE(back.mode.has_value());  // the mode travels with the plan (case 1 is fixed-base)
  EXPECT_EQ(*back.mode, BaseMode::Fixed);
  EXPECT_TRUE(back.gravity.isZero(0));
  // So does the gravity a fixed base's torques hang in, and a free base refuses one.
  const Vec3<double> g(0.5, -0.25, -9.80665);
  const TrajectoryFile with_g =
      parseTrajectoryJson(trajectoryFileJson(r.trajectory, start, BaseMode::Fixed, g), "trajectory.json", 6);
  EXPECT_EQ(with_g.gravity, g);
  try {
    (void)parseTrajectoryJson(trajectoryFileJson(r.trajectory, start, BaseMode::Free, g), "t.json", 6);
    ADD_FAILURE() << "a free trajectory with gravity was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("t.json: gravity_m_s2: needs \"mode\": \"fixed\""), std::string::npos) << e.what();
  }
}

TEST(Planning, ContinuousJointsPlanWithoutPositionLimits) {
  // The paper robot with every joint continuous (no position limit), in the general formulation:
  // the plan runs (it used to stop at "search bounds: coordinate 0 is not finite"), the report
  // says null where a position limit would be, and the velocity and acceleration limits hold.
  std::ifstream in(test::paperRobotPath());
  std::string urdf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string revolute = "type=\"revolute\"";
  for (size_t pos; (pos = urdf.find(revolute)) != std::string::npos;) urdf.replace(pos, revolute.size(), "type=\"continuous\"");
  const fs::path dir = fs::temp_directory_path() / ("aerom_continuous_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path robot = dir / "continuous.urdf";
  std::ofstream(robot) << urdf;
  // Two starts (the search's best and the straight line) and no accuracy check: this test is about
  // the limits, and the check's doublings (three here, from 6 quadrature panels) took minutes
  // under the sanitizers. Refine.AccuracyCheck* and the examples test the check.
  std::string text = "robot: " + robot.string() + "\n" +
                     replaced(test::kSmallCase, "refine:\n  candidates: 1\n",
                              "refine:\n  candidates: 1\n  late_starts: 0\n  random_starts: 0\n  accuracy_check: false\n") +
                     "trajectory: {formulation: general, degree: 8}\n";
  const PlanningCase c = parsePlanningCase(text, "continuous.yaml", "/");
  const PlanReport r = planCase(c);
  fs::remove_all(dir);
  EXPECT_TRUE(r.summary.limits.respected);
  for (const auto& j : r.summary.limits.joints) {
    EXPECT_FALSE(j.margin_q_deg) << j.toJson().dump();
    EXPECT_TRUE(j.toJson()["margin_q_deg"].is_null());  // null in summary.json: no position limit
  }
  EXPECT_TRUE(r.summary.inputs["limits"]["q_min_deg"][0].is_null());
  ASSERT_TRUE(r.summary.refine);
  EXPECT_TRUE(r.summary.refine->best.refined);
}

TEST(Planning, AnIntegratorFailureNamesTheCaseFile) {
  // CVODE cannot meet rtol 1e-15 with atol 1e-300 on this motion: its flag comes back as an
  // InputError naming the case, for the CLI and Python alike.
  const std::string text = replaced(smallCase(), "integrator:\n  steps: 20", "integrator:\n  method: cvode-adams\n  rtol: 1e-15\n  atol: 1e-300\n  steps: 20");
  const PlanningCase c = parsePlanningCase(text, "failing.yaml", "/");
  try {
    planCase(c);
    ADD_FAILURE() << "the plan ran";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("failing.yaml: the base-pose integration failed"), std::string::npos) << e.what();
  }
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
  // `aerom cost` measures the plan as the report does (the reference integration, by default) and
  // says so; its refine and search discretizations give the report's other two costs.
  std::ifstream summary_file(dir / "plan" / "summary.json");
  const nlohmann::json summary = nlohmann::json::parse(summary_file);
  const auto gammaLine = [](double v) {
    char line[64];
    std::snprintf(line, sizeof line, "Gamma       %.12g", v);
    return std::string(line);
  };
  const auto k = test::runAerom("cost --trajectory " + traj + " --case " + case_file.string());
  EXPECT_EQ(k.exit_code, 0) << k.output;
  EXPECT_NE(k.output.find("integration cvode-adams, rtol 1e-12, atol 1e-14 (reference)\n"), std::string::npos) << k.output;
  EXPECT_NE(k.output.find(gammaLine(summary["cost"]["total"].get<double>())), std::string::npos) << k.output;
  const auto refine = test::runAerom("cost --trajectory " + traj + " --case " + case_file.string() + " --integration refine");
  EXPECT_EQ(refine.exit_code, 0) << refine.output;
  const nlohmann::json& used = summary["cost_refine_discretization"]["integrator"];
  ASSERT_EQ(summary["refine"]["accuracy_check"]["rounds"].get<int>(), 0) << "the plan was continued at finer steps";
  EXPECT_NE(refine.output.find("integration magnus6, " + std::to_string(used["steps"].get<int>()) + " steps"),
            std::string::npos)
      << refine.output;
  EXPECT_NE(refine.output.find(gammaLine(summary["cost_refine_discretization"]["total"].get<double>())), std::string::npos)
      << refine.output;
  const auto bad = test::runAerom("cost --trajectory " + traj + " --case " + case_file.string() + " --integration cvode");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.output.find("--integration"), std::string::npos) << bad.output;
  // The plan's own case: no note. A case with another base mode or start: the costs are that
  // case's, and a note says the file recorded another.
  EXPECT_EQ(k.output.find("note:"), std::string::npos) << k.output;
  const fs::path other = dir / "other.yaml";
  std::ofstream(other) << replaced(smallCase(), "mode: free", "mode: fixed\nbase: {initial: {rpy_deg: [0, 0, 3]}}");
  const auto o = test::runAerom("cost --trajectory " + traj + " --case " + other.string());
  EXPECT_EQ(o.exit_code, 0) << o.output;
  EXPECT_NE(o.output.find("aerom: note: " + traj + ": mode: free, the case's is fixed; the costs are the case's"),
            std::string::npos)
      << o.output;
  EXPECT_NE(o.output.find("aerom: note: " + traj + ": base_initial differs from the case's base.initial"),
            std::string::npos)
      << o.output;
  EXPECT_NE(o.output.find("Gamma_1     0\n"), std::string::npos) << o.output;  // a held base does not move
  fs::remove_all(dir);
}

}  // namespace
}  // namespace aerom

namespace aerom {
namespace {

// The smallest distance of a plan's pairs at 1 ms, measured apart from the report: the base pose
// from its own CVODE run at rtol 1e-12 at every sample, every pair whose bounding spheres come
// within 0.1 m computed by FCL (the others are farther than any margin here).
double denseMinimumDistance(const PlanningProblem& p, const BezierTrajectory<double>& traj) {
  const int samples = static_cast<int>(std::lround(p.T / 1e-3)) + 1;
  std::vector<double> times(samples);
  for (int k = 0; k < samples; ++k) times[k] = p.T * k / (samples - 1);
  IntegratorSettings cvode;
  cvode.kind = IntegratorKind::CvodeAdams;
  cvode.rtol = 1e-12;
  cvode.atol = 1e-14;
  cvode.max_steps = 1000000;
  const BasePoseSolution sol = integrateBasePose(p.model(), traj, p.mode, p.base_initial, cvode, times);
  CollisionData data(p.model(), *p.collision);
  Eigen::VectorXd q(p.model().nq());
  double best = HUGE_VAL;
  for (int k = 0; k < samples; ++k) {
    traj.evaluate(times[k], &q);
    const BasePose<double>& pose = sol.pose[k];
    computeDistances(p.model(), *p.collision, data, q,
                     Placement<double>{pose.attitude.normalized().toRotationMatrix(), pose.position}, 0.1);
    best = std::min(best, minimumDistance(data).first);
  }
  return best;
}

// referenceClearance's two passes and anchors (cost.hpp) find what one pass over every sample with
// every pair computed by FCL finds: the same distance, pair and time, on case5-collision's straight
// line (into the post) and on a motion the search box allows.
TEST(Planning, ReferenceClearanceIsTheLeastDistanceOverEverySampleAndPair) {
  const PlanningCase c = loadPlanningCase(test::sourcePath("examples/case5-collision.yaml"));
  const PlanningProblem& p = c.refine_problem;
  ASSERT_TRUE(p.collision);
  Eigen::VectorXd line = p.formulation.straightLineDecision(), other = line;
  for (int d = 0; d < other.size(); ++d) other[d] += 0.2 * std::sin(1.7 * d + 0.3);
  for (const Eigen::VectorXd& x : {line, other}) {
    const Clearance fast = referenceClearance(p, x);
    const std::vector<double> times = referenceClearanceTimes(p.T);
    const BezierTrajectory<double> traj(p.formulation.controlPoints(x.data()), p.T);
    const BasePoseSolution sol = integrateBasePose(p.model(), traj, p.mode, p.base_initial, referenceIntegratorSettings(), times);
    CollisionData data(p.model(), *p.collision);
    Eigen::VectorXd q(p.model().nq());
    Clearance all;
    for (size_t k = 0; k < times.size(); ++k) {
      traj.evaluate(times[k], &q);
      computeDistances(p.model(), *p.collision, data, q, basePlacement(sol.pose[k]));
      const auto [d, pair] = minimumDistance(data);
      if (d < all.distance) all = Clearance{d, pair, times[k]};
    }
    EXPECT_EQ(fast.distance, all.distance);
    EXPECT_EQ(fast.pair, all.pair) << p.collision->pairs()[fast.pair].name << " / " << p.collision->pairs()[all.pair].name;
    EXPECT_EQ(fast.time, all.time);
  }
}

TEST(Planning, CollisionExampleKeepsItsMarginAtDenseSampling) {
  const PlanningCase c = loadPlanningCase(test::sourcePath("examples/case5-collision.yaml"));
  ASSERT_TRUE(c.refine_problem.collision);
  const PlanReport report = planCase(c);
  ASSERT_TRUE(report.summary.collision);
  const CollisionReport& col = *report.summary.collision;
  // The straight line carries the gripper into the post; the plan keeps the margin everywhere.
  EXPECT_LT(col.straight_line.distance_m, 0.0);
  EXPECT_EQ(col.straight_line.pair, "tool0:box#2 / obstacle 'post'");
  const double reported = col.minimum.distance_m;
  const double dense = denseMinimumDistance(c.refine_problem, report.trajectory);
  const BezierTrajectory<double> straight(
      c.refine_problem.formulation.controlPoints(c.refine_problem.formulation.straightLineDecision().data()),
      c.refine_problem.T);
  EXPECT_NEAR(col.straight_line.distance_m, denseMinimumDistance(c.refine_problem, straight), 1e-8);
  std::printf("case5-collision: straight line %.6g m, plan %.9g m (report), %.9g m (dense check), margin %g m\n",
              col.straight_line.distance_m, reported, dense, col.margin_m);
  EXPECT_GE(dense, col.margin_m);
  EXPECT_TRUE(col.respected);
  // The two samplings and base integrations agree to the integration's tolerance times a lever arm.
  EXPECT_NEAR(reported, dense, 1e-8);
}

TEST(Planning, CollisionAccuracyCheckRefinesTheWindowsUntilTheDenseCheckHolds) {
  // case5-collision from the straight line alone: the solve hugs the post over a second or
  // more, and its rows (one minimum per window and pair group) let the distance dip below the
  // margin between them (0.0199204 m at 1 ms with 6 windows, t = 16.86 s, gripper / post). The
  // accuracy check measures the plan at 1 ms, doubles the
  // windows and continues; the plan then keeps the margin at this test's own dense sampling.
  PlanningCase c = loadPlanningCase(test::sourcePath("examples/case5-collision.yaml"));
  c.options.refine.candidates = 0;
  const PlanReport report = planCase(c);
  ASSERT_TRUE(report.summary.refine && report.summary.collision);
  const RefineReport& r = *report.summary.refine;
  EXPECT_EQ(r.winner, "straight line");
  ASSERT_TRUE(r.best.feasible) << r.best.status;
  EXPECT_TRUE(r.accuracy.passed);
  EXPECT_GT(r.accuracy.windows, limitWindowCount(c.options.refine, c.refine_problem.formulation));
  const double dense = denseMinimumDistance(c.refine_problem, report.trajectory);
  std::printf("straight line start: %d windows after %d rounds, plan %.9g m (dense check), margin %g m\n",
              r.accuracy.windows, r.accuracy.rounds, dense, c.refine_problem.collision_margin);
  EXPECT_GE(dense, c.refine_problem.collision_margin);
  EXPECT_NEAR(r.accuracy.clearance_reference, dense, 1e-8);
}

}  // namespace
}  // namespace aerom
