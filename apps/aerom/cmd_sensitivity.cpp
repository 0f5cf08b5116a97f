// `aerom sensitivity`: CVODES forward sensitivities of the final base pose and of Gamma_1, checked
// against central finite differences.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "aerom/cost.hpp"
#include "aerom/cost/sensitivity.hpp"
#include "aerom/kinematics.hpp"
#include "commands.hpp"
#include "io.hpp"

namespace aerom::app {
namespace {

// Defaults: SensitivityRequest's (cost/sensitivity.hpp), as in Python.
struct SensArgs {
  std::string robot, trajectory, wrt = sensitivityWrtNames()[0], integrator = integratorName(SensitivityRequest{}.cvode.kind), out,
              norm = "squared", mode;
  std::vector<std::string> lock;  // --lock
  double rtol = SensitivityRequest{}.cvode.rtol, atol = SensitivityRequest{}.cvode.atol, fd_step = 1e-3;
  double min_digits = 4;  // the check fails below this many significant digits
};

void sensitivity(const SensArgs& a) {
  const RobotModel model = loadRobotUrdfFile(a.robot, lockedOptions(a.lock)).model;
  const TrajectoryFile tf = readTrajectoryFile(a.trajectory, model.nq());
  SensitivityRequest r;
  r.wrt = wrtFromName(a.wrt);
  // --mode, else the file's (a plan records it), else free, as `aerom simulate` takes it. A held
  // base does not move: its outputs are constant and every sensitivity is zero.
  r.mode = !a.mode.empty() ? baseModeFromName(a.mode) : tf.mode.value_or(BaseMode::Free);
  r.initial = r.reference = tf.base_initial;
  r.norm = normFromName(a.norm);
  const double k = paperAngleWeight();
  r.M1 << 1, 1, 1, k, k, k;
  r.cvode.kind = integratorFromName(a.integrator);
  r.cvode.rtol = a.rtol;
  r.cvode.atol = a.atol;
  r.cvode.max_steps = 1000000;

  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  const SensitivityResult s = cvodesSensitivities(model, tf.trajectory, r);
  const double sens_ms = std::chrono::duration<double, std::milli>(clock::now() - t0).count();
  const auto t1 = clock::now();
  const Eigen::VectorXd plain = sensitivityOutputs(model, tf.trajectory, r);
  const double plain_ms = std::chrono::duration<double, std::milli>(clock::now() - t1).count();

  // Central differences, Richardson-extrapolated: D = (4 D(h/2) - D(h)) / 3, truncation O(h^4).
  // Relative steps: --fd-step for control points (default 1e-3), 1e-3 of each value for the
  // physical parameters.
  const int P = static_cast<int>(s.parameters.size());
  Eigen::MatrixXd fd(7, P);
  const Eigen::MatrixXd& C = tf.trajectory.controlPoints();
  // Differences of an independent fixed-step computation of the same outputs (RK4 at 2000 steps,
  // Simpson's rule for Gamma_1): a smooth map of the parameters, error ~1e-13, no adaptive steps.
  auto outputsAt = [&](int p, double delta) -> Eigen::VectorXd {
    if (r.wrt == SensitivityRequest::Wrt::ControlPoints) {
      Eigen::MatrixXd Cp = C;
      Cp(p / C.cols(), p % C.cols()) += delta;
      return fixedStepOutputs(model, BezierTrajectory<double>(Cp, tf.trajectory.duration()), r, 2000);
    }
    return fixedStepOutputs(perturbedModel(model, p, delta), tf.trajectory, r, 2000);
  };
  for (int p = 0; p < P; ++p) {
    double h;
    if (r.wrt == SensitivityRequest::Wrt::ControlPoints) {
      h = a.fd_step * std::max(1.0, std::abs(C(p / C.cols(), p % C.cols())));
    } else {
      const int body = p / 4, kk = p % 4;
      const BodyInertia<double>& b = body == 0 ? model.base : model.links[body - 1];
      h = 1e-3 * std::abs(kk == 0 ? b.mass : principalMoments(b.inertia)[kk - 1]);
    }
    const Eigen::VectorXd d1 = (outputsAt(p, h) - outputsAt(p, -h)) / (2 * h);
    const Eigen::VectorXd d2 = (outputsAt(p, h / 2) - outputsAt(p, -h / 2)) / h;
    fd.col(p) = (4 * d2 - d1) / 3;
  }
  std::ostringstream mat, cmp;
  mat << "output";
  for (const auto& n : s.parameters) mat << ',' << n;
  mat << '\n';
  cmp << "output,parameter,cvodes,finite_difference,abs_diff,rel_diff\n";
  const double scale = s.jacobian.cwiseAbs().maxCoeff();
  double worst_digits = 17;
  std::string worst_entry = "none";
  for (int o = 0; o < 7; ++o) {
    mat << s.outputs[o];
    const double row_scale = s.jacobian.row(o).cwiseAbs().maxCoeff();
    for (int p = 0; p < P; ++p) {
      const double x = s.jacobian(o, p), y = fd(o, p);
      mat << ',' << formatDouble(x);
      const double d = std::abs(x - y), m = std::max(std::abs(x), std::abs(y));
      const double rel = m > 0 ? d / m : 0.0;
      cmp << s.outputs[o] << ',' << s.parameters[p] << ',' << formatDouble(x) << ',' << formatDouble(y) << ','
          << formatDouble(d) << ',' << formatDouble(rel) << '\n';
      // Significant digits of each entry, relative to the entry, floored at 1e-2 of its row's
      // largest entry (an entry far below its row is limited by the row's absolute accuracy).
      const double ref = std::max(m, 1e-2 * row_scale);
      if (ref > 1e-14 * scale && d > 0 && -std::log10(d / ref) < worst_digits) {
        worst_digits = -std::log10(d / ref);
        worst_entry = s.outputs[o] + " by " + s.parameters[p];
      }
    }
    mat << '\n';
  }
  nlohmann::json summary = {{"robot", a.robot}, {"lock_joints", a.lock}, {"trajectory", a.trajectory},
                            {"mode", baseModeName(r.mode)}, {"wrt", a.wrt},
                            {"integrator", a.integrator}, {"gamma1_norm", a.norm}, {"rtol", a.rtol}, {"atol", a.atol},
                            {"fd_relative_step", a.fd_step}, {"outputs", s.outputs}, {"parameters", s.parameters},
                            {"values", std::vector<double>(s.values.data(), s.values.data() + 7)},
                            {"plain_values_match", (s.values - plain).cwiseAbs().maxCoeff()},
                            {"sensitivity_solve_ms", sens_ms}, {"plain_solve_ms", plain_ms},
                            {"min_significant_digits_vs_fd", worst_digits}, {"worst_entry_vs_fd", worst_entry},
                            {"min_digits_required", a.min_digits}, {"check_passed", worst_digits >= a.min_digits},
                            {"steps", s.stats.steps}};
  OutputDir out(a.out);
  out.add("sensitivity.csv", mat.str());
  out.add("fd_check.csv", cmp.str());
  out.add("summary.json", summary.dump(2) + "\n");
  out.commit();
  // Where both are zero (a held base) there are no digits to count.
  char agreement[96];
  if (scale == 0 && fd.cwiseAbs().maxCoeff() == 0)
    std::snprintf(agreement, sizeof agreement, "every entry 0, as the central differences");
  else
    std::snprintf(agreement, sizeof agreement, "agreement with central differences: >= %.1f significant digits",
                  worst_digits);
  std::printf("sensitivity: %d outputs x %d parameters (%s, base %s); CVODES solve %.2f ms, plain solve %.2f ms; %s -> %s\n",
              7, P, a.wrt.c_str(), baseModeName(r.mode), sens_ms, plain_ms, agreement,
              a.out.c_str());
  // A failed check is a result, not bad input: the files stay for inspection (summary.json says
  // check_passed: false), and the exit status is non-zero so that no script takes them as good.
  if (worst_digits < a.min_digits) {
    char msg[160];
    std::snprintf(msg, sizeof msg, "%.1f significant digits (worst: ", worst_digits);
    throw std::runtime_error(a.out + ": sensitivity check failed: CVODES and the central differences agree to only " +
                             msg + worst_entry + "), below --min-digits " + formatDouble(a.min_digits) +
                             "; the sensitivities are not to be trusted at these settings (fd_check.csv has every entry)");
  }
}

}  // namespace

void registerSensitivityCommand(CLI::App& app) {
  static SensArgs a;
  auto* c = app.add_subcommand("sensitivity",
                               "CVODES forward sensitivities of the final base pose and Gamma_1, vs finite differences");
  c->add_option("--robot", a.robot, "robot URDF")->required();
  addLockOption(c, a.lock);
  c->add_option("--trajectory", a.trajectory, "TRAJ.json")->required();
  c->add_option("--wrt", a.wrt, "control-points | inertia (each body's mass and principal moments)")
      ->check(CLI::IsMember(sensitivityWrtNames()));
  c->add_option("--mode", a.mode, "free | fixed (default: the trajectory file's mode, else free)")
      ->check(CLI::IsMember({"free", "fixed"}));
  c->add_option("--norm", a.norm, "Gamma_1 norm: squared (default) | smooth")->check(CLI::IsMember({"squared", "smooth"}));
  c->add_option("--integrator", a.integrator, "a CVODE method")->check(CLI::IsMember(integratorNames(true)));
  c->add_option("--rtol", a.rtol, "relative tolerance (state, quadrature, sensitivities)")->check(CLI::PositiveNumber);
  c->add_option("--atol", a.atol, "absolute tolerance")->check(CLI::PositiveNumber);
  c->add_option("--min-digits", a.min_digits, "the check fails (exit 1) below this many significant digits, in [0, 17] (default 4)")
      ->check(CLI::Range(0.0, 17.0));
  c->add_option("--fd-step", a.fd_step, "relative step of the finite-difference check (control points), in (0, 0.1]")
      ->check(CLI::Validator(
          [](const std::string& text) {
            double v = 0;
            try {
              v = std::stod(text);
            } catch (const std::exception&) {
              return std::string("not a number: ") + text;
            }
            return std::isfinite(v) && v > 0 && v <= 0.1 ? std::string() : "must be finite, > 0 and <= 0.1: " + text;
          },
          "FD_STEP"));
  c->add_option("--out", a.out, "output folder (sensitivity.csv, fd_check.csv, summary.json)")->required();
  c->callback([] { sensitivity(a); });
}

}  // namespace aerom::app
