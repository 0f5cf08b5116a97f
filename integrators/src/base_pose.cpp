#include "aerom/integrators/base_pose.hpp"

#include <ceres/jet.h>

#include "aerom/integrators/cvode_support.hpp"

#include <cmath>
#include <memory>

namespace aerom {

namespace {
// The one table of integrator names (the case file, the CLI and Python all take theirs from it).
constexpr std::pair<IntegratorKind, const char*> kIntegratorNames[] = {
    {IntegratorKind::CvodeAdams, "cvode-adams"}, {IntegratorKind::CvodeBdf, "cvode-bdf"},
    {IntegratorKind::Rk4, "rk4"},                {IntegratorKind::LieRkmk4, "lie"},
    {IntegratorKind::Magnus4, "magnus4"},        {IntegratorKind::Magnus6, "magnus6"}};
}  // namespace

std::vector<std::string> integratorNames(bool cvode_only) {
  std::vector<std::string> out;
  for (const auto& [kind, name] : kIntegratorNames)
    if (!cvode_only || kind == IntegratorKind::CvodeAdams || kind == IntegratorKind::CvodeBdf) out.push_back(name);
  return out;
}

IntegratorKind integratorFromName(const std::string& name) {
  for (const auto& [kind, n] : kIntegratorNames)
    if (name == n) return kind;
  std::string all;
  for (const auto& n : integratorNames()) all += (all.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown integrator '" + name + "' (" + all + ")");
}

std::string integratorName(IntegratorKind k) {
  for (const auto& [kind, n] : kIntegratorNames)
    if (kind == k) return n;
  return "?";
}

IntegratorSettings referenceIntegratorSettings() {
  IntegratorSettings s;
  s.kind = IntegratorKind::CvodeAdams;
  s.rtol = 1e-12;
  s.atol = 1e-14;
  s.max_steps = 1000000;
  return s;
}

bool IntegratorSettings::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (steps < 1 || steps > 10000000) return fail("integrator.steps: must be in 1..10000000");
  // CVODE refuses a relative tolerance near the unit roundoff (CV_TOO_MUCH_ACC at t = 0).
  if (!(rtol >= 1e-15 && rtol < 1)) return fail("integrator.rtol: must be in [1e-15, 1)");
  if (!(atol > 0) || !std::isfinite(atol)) return fail("integrator.atol: must be > 0 and finite");
  if (max_steps < 1 || max_steps > 1000000000) return fail("integrator.max_steps: must be in 1..1000000000");
  return true;
}

namespace {

struct CvodeProblem {
  BaseTwistSignal<double>* signal = nullptr;
  const RunningIntegral* running = nullptr;
  // CVODE calls the Jacobian at the (t, y) of its last right-hand side: reuse that twist.
  double cached_t = std::nan("");
  BaseTwist<double> cached;

  const BaseTwist<double>& twistAt(double t) {
    if (!(t == cached_t)) {
      cached = (*signal)(t);
      cached_t = t;
    }
    return cached;
  }
};

int cvRhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
  auto* p = static_cast<CvodeProblem*>(user);
  const BaseTwist<double> tw = p->twistAt(t);
  detail::poseRhs<double, double>(N_VGetArrayPointer(y), tw.angular, tw.linear, N_VGetArrayPointer(ydot));
  return 0;
}

int cvQuad(sunrealtype t, N_Vector y, N_Vector yQdot, void* user) {
  auto* p = static_cast<CvodeProblem*>(user);
  const double* v = N_VGetArrayPointer(y);
  BasePose<double> x;
  x.attitude = Eigen::Quaterniond(v[0], v[1], v[2], v[3]);
  x.position = Vec3<double>(v[4], v[5], v[6]);
  p->running->integrand(t, x, N_VGetArrayPointer(yQdot));
  return 0;
}

int cvJac(sunrealtype t, N_Vector y, N_Vector, SUNMatrix J, void* user, N_Vector, N_Vector, N_Vector) {
  auto* p = static_cast<CvodeProblem*>(user);
  using Jet = ceres::Jet<double, 7>;
  const double* yv = N_VGetArrayPointer(y);
  Jet yj[7], fj[7];
  for (int i = 0; i < 7; ++i) yj[i] = Jet(yv[i], i);
  const BaseTwist<double>& tw = p->twistAt(t);
  detail::poseRhs<Jet, double>(yj, tw.angular, tw.linear, fj);
  for (int r = 0; r < 7; ++r)
    for (int c = 0; c < 7; ++c) SM_ELEMENT_D(J, r, c) = fj[r].v[c];
  return 0;
}

BasePoseSolution integrateCvode(BaseTwistSignal<double>& signal, const BasePose<double>& initial,
                                const IntegratorSettings& s, const std::vector<double>& samples,
                                const RunningIntegral* running) {
  const double T = signal.trajectory().duration();
  for (size_t k = 0; k < samples.size(); ++k) {
    if (!(samples[k] >= 0 && samples[k] <= T) || (k > 0 && !(samples[k] > samples[k - 1])))
      throw IntegrationError("CVODE: sample times must increase strictly within [0, T]");
  }
  CvodeProblem problem;
  problem.signal = &signal;
  problem.running = running && running->size > 0 ? running : nullptr;
  detail::CvodeSolver cv(initial, "CVODE");
  cv.create(s.kind, cvRhs, &problem, s.rtol, s.atol, s.max_steps, T);
  if (s.cvode_fixed_point)
    cv.fixedPoint();
  else
    cv.denseNewton(cvJac);
  if (problem.running) cv.quadratures(cvQuad, problem.running->size, s.rtol, s.atol);
  const N_Vector dky = cv.workVector(7);
  auto check = [&](int flag, const char* what) { cv.check(flag, what); };

  BasePoseSolution sol;
  size_t next = 0;
  while (next < samples.size() && samples[next] <= 0.0) {
    sol.time.push_back(samples[next]);
    sol.pose.push_back(initial);
    ++next;
  }
  double t = 0.0;
  // max_steps bounds the whole trajectory (CVODE's own limit is per call of CVode).
  long total_steps = 0;
  while (next < samples.size()) {
    check(CVode(cv.mem(), T, cv.y(), &t, CV_ONE_STEP), "step");
    if (++total_steps > s.max_steps)
      throw IntegrationError("CVODE: more than max_steps = " + std::to_string(s.max_steps) +
                             " steps before t = T (CV_TOO_MUCH_WORK)");
    while (next < samples.size() && samples[next] <= t) {
      check(CVodeGetDky(cv.mem(), samples[next], 0, dky), "GetDky");
      sol.time.push_back(samples[next]);
      sol.pose.push_back(detail::unpackPose(N_VGetArrayPointer(dky)));
      ++next;
    }
    if (t >= T) break;
  }
  if (problem.running) {
    // Continue to T if the last sample was earlier, then read the quadratures at T.
    while (t < T) {
      check(CVode(cv.mem(), T, cv.y(), &t, CV_ONE_STEP), "step");
      if (++total_steps > s.max_steps)
        throw IntegrationError("CVODE: more than max_steps = " + std::to_string(s.max_steps) +
                               " steps before t = T (CV_TOO_MUCH_WORK)");
    }
    double tq = 0;
    check(CVodeGetQuad(cv.mem(), &tq, cv.quadratureVector()), "GetQuad");
    const double* q = N_VGetArrayPointer(cv.quadratureVector());
    sol.integrals.assign(q, q + problem.running->size);
  }
  sol.stats = cv.counters();
  return sol;
}

}  // namespace

BasePoseSolution integrateBasePose(const RobotModel& model, const BezierTrajectory<double>& trajectory,
                                   BaseMode mode, const BasePose<double>& initial,
                                   const IntegratorSettings& settings, const std::vector<double>& sample_times,
                                   const RunningIntegral* running) {
  std::string why;
  if (!settings.IsValid(&why)) throw IntegrationError(why);
  BaseTwistSignal<double> signal(model, trajectory, mode);
  const bool cvode = !isFixedStep(settings.kind);
  if (running && running->size > 0 && !cvode)
    throw IntegrationError("a RunningIntegral needs a CVODE integrator (fixed-step paths use Gauss-Legendre)");
  BasePoseSolution sol;
  if (!cvode) {
    sol.pose = integrateFixedStep(signal, initial, settings.kind, settings.steps);
    const double h = trajectory.duration() / settings.steps;
    for (int k = 0; k <= settings.steps; ++k) sol.time.push_back(k * h);
    sol.stats.steps = mode == BaseMode::Fixed ? 0 : settings.steps;
    sol.stats.rhs_evaluations =
        (settings.kind == IntegratorKind::Magnus4 ? 2 : settings.kind == IntegratorKind::Magnus6 ? 3 : 4) * sol.stats.steps;
  } else if (mode == BaseMode::Fixed && !(running && running->size > 0)) {
    for (double t : sample_times) {
      sol.time.push_back(t);
      sol.pose.push_back(initial);
    }
  } else {
    // In fixed mode the twist is zero and CVODE only carries the quadratures.
    sol = integrateCvode(signal, initial, settings, sample_times, running);
  }
  sol.stats.twist_evaluations = signal.evaluations();
  return sol;
}

DriftMeasures driftMeasures(const RobotModel& model, const BezierTrajectory<double>& trajectory,
                            const BasePoseSolution& solution) {
  DriftMeasures d;
  KinematicsData data(model);
  VecX<double> q(model.nq());
  Vec3<double> rg0 = Vec3<double>::Zero();
  for (size_t k = 0; k < solution.time.size(); ++k) {
    trajectory.evaluate(solution.time[k], &q);
    forwardKinematics(model, data, q);
    const auto& x = solution.pose[k];
    const Vec3<double> rg = x.position + x.attitude.normalized().toRotationMatrix() * data.system_com;
    if (k == 0) rg0 = rg;
    d.com_drift = std::max(d.com_drift, (rg - rg0).norm());
    d.quaternion_norm_drift = std::max(d.quaternion_norm_drift, std::abs(x.attitude.norm() - 1.0));
  }
  return d;
}

}  // namespace aerom
