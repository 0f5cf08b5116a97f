// `aerom simulate`: integrate the base pose along a given Bezier trajectory.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "aerom/kinematics.hpp"
#include "commands.hpp"
#include "io.hpp"

namespace aerom::app {
namespace {

// Defaults: IntegratorSettings' (integrators/base_pose.hpp) and kSimulateSamples, as in Python.
struct SimulateArgs {
  std::string robot, trajectory, integrator = integratorName(IntegratorSettings{}.kind), mode, out;
  std::vector<std::string> lock;  // --lock
  double rtol = IntegratorSettings{}.rtol, atol = IntegratorSettings{}.atol;
  int steps = IntegratorSettings{}.steps;
  long max_steps = IntegratorSettings{}.max_steps;
  int samples = kSimulateSamples;
  bool fixed_point = IntegratorSettings{}.cvode_fixed_point;
};

void simulate(const SimulateArgs& a) {
  const RobotModel model = loadRobotUrdfFile(a.robot, lockedOptions(a.lock)).model;
  const TrajectoryFile tf = readTrajectoryFile(a.trajectory, model.nq());
  IntegratorSettings s;
  s.kind = integratorFromName(a.integrator);
  s.rtol = a.rtol;
  s.atol = a.atol;
  s.steps = a.steps;
  s.max_steps = a.max_steps;
  s.cvode_fixed_point = a.fixed_point;
  // --mode, else the file's (a plan records it), else free.
  const BaseMode mode = !a.mode.empty() ? baseModeFromName(a.mode) : tf.mode.value_or(BaseMode::Free);
  if (mode == BaseMode::Free && !tf.gravity.isZero(0))
    throw InputError(a.trajectory + ": gravity_m_s2: needs mode fixed, and --mode free was given (" +
                     kFreeBaseGravityReason + ")");
  const double T = tf.trajectory.duration();
  std::vector<double> samples(a.samples);
  for (int k = 0; k < a.samples; ++k) samples[k] = T * k / (a.samples - 1);
  samples.back() = T;

  const auto t0 = std::chrono::steady_clock::now();
  const BasePoseSolution sol = [&] {
    try {
      return integrateBasePose(model, tf.trajectory, mode, tf.base_initial, s, samples);
    } catch (const IntegrationError& e) {
      throw InputError(a.trajectory + ": the base-pose integration failed (check T, the control points and the "
                       "--rtol/--atol/--max-steps settings): " + e.what());
    }
  }();
  const double wall_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  const DriftMeasures drift = driftMeasures(model, tf.trajectory, sol);

  // The robot's joint limits at the exact extrema of q(t) (bernsteinRange): simulating a path that
  // leaves them is allowed (a study may want it) but never silent.
  nlohmann::json joint_limits = nlohmann::json::array();
  bool respected = true;
  for (int i = 0; i < model.nq(); ++i) {
    const auto range = tf.trajectory.exactBounds(i).q;
    const auto& j = model.joints[i];
    const bool inside = range.lo >= j.lower && range.hi <= j.upper;
    respected = respected && inside;
    joint_limits.push_back({{"joint", i + 1}, {"name", j.name}, {"range_deg", {range.lo * kDegPerRad, range.hi * kDegPerRad}},
                            {"limits_deg", {j.lower * kDegPerRad, j.upper * kDegPerRad}}, {"respected", inside}});
    if (!inside)
      std::fprintf(stderr, "aerom: warning: %s: joint %d ('%s') leaves its limits [%.6g, %.6g] deg: q ranges over [%.6g, %.6g] deg\n",
                   a.trajectory.c_str(), i + 1, j.name.c_str(), j.lower * kDegPerRad, j.upper * kDegPerRad, range.lo * kDegPerRad,
                   range.hi * kDegPerRad);
  }

  nlohmann::json summary = {
      {"robot", a.robot},
      {"lock_joints", a.lock},
      {"trajectory", a.trajectory},
      {"mode", baseModeName(mode)},
      {"gravity_m_s2", {tf.gravity.x(), tf.gravity.y(), tf.gravity.z()}},
      {"integrator", integratorName(s.kind)},
      {"settings", s.kind != IntegratorKind::CvodeAdams && s.kind != IntegratorKind::CvodeBdf
                       ? nlohmann::json{{"steps", s.steps}}
                       : nlohmann::json{{"rtol", s.rtol},
                                        {"atol", s.atol},
                                        {"max_steps", s.max_steps},
                                        {"nonlinear_solver", s.cvode_fixed_point ? "fixed-point" : "newton-dense-ad"}}},
      {"T_s", T},
      {"degree", tf.trajectory.degree()},
      {"base_initial", poseJson(tf.base_initial)},
      {"base_final", poseJson(sol.pose.back())},
      {"counters",
       {{"steps", sol.stats.steps},
        {"twist_evaluations", sol.stats.twist_evaluations},
        {"rhs_evaluations", sol.stats.rhs_evaluations},
        {"jacobian_evaluations", sol.stats.jacobian_evaluations},
        {"error_test_failures", sol.stats.error_test_failures},
        {"nonlinear_failures", sol.stats.nonlinear_failures}}},
      {"drift",
       {{"system_com_m", mode == BaseMode::Free ? nlohmann::json(drift.com_drift) : nlohmann::json(nullptr)},
        {"quaternion_norm", drift.quaternion_norm_drift}}},
      {"wall_time_us", wall_us},
      {"samples", sol.time.size()},
      {"joint_limits", {{"respected", respected}, {"joints", joint_limits}}}};
  OutputDir out(a.out);
  out.add("trajectory.csv", trajectoryCsv(model, tf.trajectory, sol, mode, tf.gravityInBase()));
  out.add("summary.json", summary.dump(2) + "\n");
  out.commit();
  const auto& f = summary["base_final"];
  std::cout << "simulate: " << integratorName(s.kind) << ", " << sol.stats.twist_evaluations
            << " twist evaluations, final base rpy (deg) " << f["rpy_deg"].dump() << ", position (m) "
            << f["position_m"].dump() << ", CoM drift " << drift.com_drift << " m -> " << a.out << "\n";
}

}  // namespace

void registerSimulateCommand(CLI::App& app) {
  static SimulateArgs a;
  auto* c = app.add_subcommand("simulate", "Integrate the base pose along a Bezier joint trajectory");
  c->add_option("--robot", a.robot, "robot URDF")->required();
  addLockOption(c, a.lock);
  c->add_option("--trajectory", a.trajectory, "TRAJ.json (docs/file-formats.md)")->required();
  c->add_option("--integrator", a.integrator, "one of the integrators (docs/model.md)")
      ->check(CLI::IsMember(integratorNames()));
  c->add_option("--rtol", a.rtol, "CVODE relative tolerance")->check(CLI::PositiveNumber);
  c->add_option("--atol", a.atol, "CVODE absolute tolerance")->check(CLI::PositiveNumber);
  // Ranges, not PositiveNumber: an integer beyond the type's range is saturated by the
  // conversion, and only a range check refuses it (IntegratorSettings::IsValid's caps).
  c->add_option("--max-steps", a.max_steps, "CVODE maximum internal steps (1..1e9)")->check(CLI::Range(1L, 1000000000L));
  c->add_flag("--cvode-fixed-point", a.fixed_point,
              "CVODE: fixed-point iteration instead of Newton with the dense AD Jacobian");
  // 1e6 steps: about 25 s and a 700 MB trajectory.csv (one row per step node), the most a run
  // is allowed to cost.
  c->add_option("--steps", a.steps, "fixed-step methods: steps over [0, T] (1..1e6; one CSV row each)")
      ->check(CLI::Range(1, kMaxFixedSteps));
  c->add_option("--samples", a.samples, "CVODE: output samples, uniform over [0, T] (fixed-step: step nodes)")
      ->check(CLI::Range(2, 1000000));
  c->add_option("--mode", a.mode, "free | fixed (default: the trajectory file's mode, else free)")
      ->check(CLI::IsMember({"free", "fixed"}));
  c->add_option("--out", a.out, "output folder (trajectory.csv, summary.json)")->required();
  c->callback([] { simulate(a); });
}

}  // namespace aerom::app
