#include <cmath>
#include <stdexcept>

#include "cost_terms_impl.hpp"

namespace aerom {

template CostTerms<double> evaluateCostTerms<double>(const PlanningProblem&, const RobotModelTpl<double>&,
                                                     const double*);

NormKind normFromName(const std::string& name) {
  if (name == "paper") return NormKind::Paper;
  if (name == "smooth") return NormKind::Smooth;
  if (name == "squared") return NormKind::Squared;
  throw std::invalid_argument("unknown norm '" + name + "' (paper, smooth, squared)");
}

std::string normName(NormKind k) {
  switch (k) {
    case NormKind::Paper: return "paper";
    case NormKind::Smooth: return "smooth";
    case NormKind::Squared: return "squared";
  }
  return "?";
}

double baseAngleTurned(const RobotModel& model, const BezierTrajectory<double>& trajectory, BaseMode mode,
                       int panels) {
  if (panels < 1) throw std::invalid_argument("baseAngleTurned: panels must be >= 1");
  if (mode == BaseMode::Fixed) return 0.0;
  std::vector<double> nodes, weights;
  gaussLegendreNodes(trajectory.duration(), QuadratureSettings{panels, 3}, nodes, weights);
  BaseTwistSignal<double> twist(model, trajectory, mode);
  double turned = 0;
  for (size_t k = 0; k < nodes.size(); ++k) turned += weights[k] * twist(nodes[k]).angular.norm();
  return turned;
}

void gaussLegendreNodes(double T, const QuadratureSettings& q, std::vector<double>& nodes,
                        std::vector<double>& weights) {
  // Nodes and weights on [-1, 1] (Abramowitz & Stegun 25.4.29).
  static const double x1[] = {0.0}, w1[] = {2.0};
  static const double x2[] = {-0.5773502691896257645, 0.5773502691896257645}, w2[] = {1.0, 1.0};
  static const double x3[] = {-0.7745966692414833770, 0.0, 0.7745966692414833770},
                      w3[] = {0.5555555555555555556, 0.8888888888888888889, 0.5555555555555555556};
  static const double x4[] = {-0.8611363115940525752, -0.3399810435848562648, 0.3399810435848562648,
                              0.8611363115940525752},
                      w4[] = {0.3478548451374538574, 0.6521451548625461426, 0.6521451548625461426,
                              0.3478548451374538574};
  static const double x5[] = {-0.9061798459386639928, -0.5384693101056830910, 0.0, 0.5384693101056830910,
                              0.9061798459386639928},
                      w5[] = {0.2369268850561890875, 0.4786286704993664680, 0.5688888888888888889,
                              0.4786286704993664680, 0.2369268850561890875};
  const double* xs[] = {nullptr, x1, x2, x3, x4, x5};
  const double* ws[] = {nullptr, w1, w2, w3, w4, w5};
  if (q.points < 1 || q.points > 5) throw std::invalid_argument("quadrature.points: must be 1..5");
  if (q.panels < 1) throw std::invalid_argument("quadrature.panels: must be >= 1");
  nodes.clear();
  weights.clear();
  const double h = T / q.panels;
  for (int k = 0; k < q.panels; ++k) {
    const double a = k * h;
    for (int j = 0; j < q.points; ++j) {
      nodes.push_back(a + 0.5 * h * (xs[q.points][j] + 1.0));
      weights.push_back(0.5 * h * ws[q.points][j]);
    }
  }
}

PlanningProblem::PlanningProblem(const RobotModel& m, BezierFormulation f, double duration)
    : PlanningProblem(std::make_shared<const RobotModel>(m), std::move(f), duration) {}

PlanningProblem::PlanningProblem(std::shared_ptr<const RobotModel> m, BezierFormulation f, double duration)
    : robot(std::move(m)), formulation(std::move(f)), T(duration) {
  if (!robot) throw std::invalid_argument("PlanningProblem: the robot model is null");
  const int n = robot->nq();
  const double k = paperAngleWeight();
  M1 << 1, 1, 1, k, k, k;
  M2 = Eigen::VectorXd::Constant(n, k);
  limits.q_min.resize(n);
  limits.q_max.resize(n);
  for (int i = 0; i < n; ++i) {
    limits.q_min[i] = robot->joints[i].lower;
    limits.q_max[i] = robot->joints[i].upper;
  }
  limits.qdot_max = Eigen::VectorXd::Constant(n, 0.5);
  limits.qddot_max = Eigen::VectorXd::Constant(n, 0.5);
  // The search's discretization (the defaults of case files, docs/case-files.md): Magnus6, sixth
  // order, landing on Gauss-Legendre panels of 3 points, with steps no longer than the widest node
  // interval so that the steps land on the nodes without extra steps. The general formulation: 12
  // steps and 5 panels, the coarsest that keeps every node interval below T/12. The paper
  // formulation's quintic motions (Eq. 28) make smoother integrands: 6 steps and 3 panels (10
  // Magnus6 steps per evaluation instead of 16) rank its candidates to 9e-8 .. 3e-5 relative.
  integrator.kind = IntegratorKind::Magnus6;
  const bool paper = formulation.kind() == BezierFormulation::Kind::Paper;
  integrator.steps = paper ? 6 : 12;
  quadrature.panels = paper ? 3 : 5;
  quadrature.points = 3;
}

void PlanningProblem::validate() const {
  if (!robot) throw std::invalid_argument("robot: the problem has no robot model");
  const int n = model().nq();
  auto need = [](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument(what);
  };
  need(formulation.joints() == n, "formulation: q0/qf size differs from the robot's joint count");
  need(T > 0 && std::isfinite(T), "T: must be > 0");
  need(M2.size() == n, "M2: one weight per joint");
  need(M1.allFinite() && (M1.array() >= 0).all(), "M1: weights must be finite and >= 0");
  need(M2.allFinite() && (M2.array() >= 0).all(), "M2: weights must be finite and >= 0");
  need(limits.q_min.size() == n && limits.q_max.size() == n, "limits.q: one per joint");
  need(limits.qdot_max.size() == n && limits.qddot_max.size() == n, "limits.qdot/qddot: one per joint");
  need(limits.torque_max.size() == 0 || limits.torque_max.size() == n, "limits.torque_max: empty or one per joint");
  need(!collision || (collision_margin > 0 && std::isfinite(collision_margin)), "collision margin: must be finite and > 0");
  for (int i = 0; i < n; ++i) {
    need(limits.q_min[i] < limits.q_max[i], "limits.q: min must be below max for joint " + std::to_string(i + 1));
    need(limits.qdot_max[i] > 0, "limits.qdot_max: must be > 0");
    need(limits.qddot_max[i] > 0, "limits.qddot_max: must be > 0");
    need(limits.torque_max.size() == 0 || limits.torque_max[i] > 0, "limits.torque_max: must be > 0 (+inf: none)");
  }
  need(integrator.steps >= 1, "integrator.steps: must be >= 1");
  checkGravity(mode, gravity, "PlanningProblem");
}

namespace {

CostTerms<double> evaluateCvode(const PlanningProblem& pr, const double* x) {
  const int n = pr.model().nq();
  const BezierTrajectory<double> traj(pr.formulation.controlPoints(x), pr.T);
  const Mat3<double> R_ref = pr.base_reference.attitude.normalized().toRotationMatrix();
  VecX<double> q(n);
  RunningIntegral running;
  running.size = 2;
  running.integrand = [&](double t, const BasePose<double>& pose, double* g) {
    const Eigen::Matrix<double, 6, 1> e = detail::poseError(pose, pr.base_reference.position, R_ref);
    g[0] = pr.gamma1_weight > 0 ? weightedNorm(e.data(), pr.M1.data(), 6, pr.norm, pr.smooth_eps) : 0.0;
    traj.evaluate(t, &q);
    const VecX<double> d = q - (pr.q_reference ? *pr.q_reference : pr.formulation.q0());
    g[1] = pr.gamma2_weight > 0 ? weightedNorm(d.data(), pr.M2.data(), n, pr.norm, pr.smooth_eps) : 0.0;
  };
  const BasePoseSolution sol =
      integrateBasePose(pr.model(), traj, pr.mode, pr.base_initial, pr.integrator, {pr.T}, &running);
  CostTerms<double> out;
  out.gamma1 = pr.gamma1_weight * sol.integrals[0];
  out.gamma2 = pr.gamma2_weight * sol.integrals[1];
  KinematicsData data(pr.model());
  detail::endTerms(pr, pr.model(), data, traj, sol.pose.back(), out);
  return out;
}

}  // namespace

CostTerms<double> evaluateCostTerms(const PlanningProblem& problem, const double* x) {
  if (problem.integrator.kind == IntegratorKind::CvodeAdams || problem.integrator.kind == IntegratorKind::CvodeBdf)
    return evaluateCvode(problem, x);
  return evaluateCostTerms<double>(problem, problem.model(), x);
}

namespace {
void checkLimitSizes(const BezierTrajectory<double>& c, const JointLimits& L, const char* who) {
  if (L.q_min.size() != c.joints() || L.q_max.size() != c.joints() || L.qdot_max.size() != c.joints() ||
      L.qddot_max.size() != c.joints())
    throw std::invalid_argument(std::string(who) + ": one limit per joint expected");
}
}  // namespace

LimitMargins exactLimitMargins(const BezierTrajectory<double>& c, const JointLimits& L) {
  checkLimitSizes(c, L, "exactLimitMargins");
  LimitMargins out;
  for (int i = 0; i < c.joints(); ++i) {
    const auto b = c.exactBounds(i);
    JointLimitMargins j;
    j.joint = i;
    j.q = b.q;
    j.qdot = b.qdot;
    j.qddot = b.qddot;
    j.margin_q_low = b.q.lo - L.q_min[i];
    j.margin_q_high = L.q_max[i] - b.q.hi;
    j.margin_qdot = L.qdot_max[i] - b.qdot.absMax();
    j.margin_qddot = L.qddot_max[i] - b.qddot.absMax();
    // Each side of each range counts, as in exactLimitViolation (the margins give the worse side).
    out.violation += std::max(0.0, -j.margin_q_low) + std::max(0.0, -j.margin_q_high);
    out.violation += std::max(0.0, b.qdot.hi - L.qdot_max[i]) + std::max(0.0, -b.qdot.lo - L.qdot_max[i]);
    out.violation += std::max(0.0, b.qddot.hi - L.qddot_max[i]) + std::max(0.0, -b.qddot.lo - L.qddot_max[i]);
    out.joints.push_back(j);
  }
  return out;
}

double exactLimitViolation(const BezierTrajectory<double>& c, const JointLimits& L) {
  checkLimitSizes(c, L, "exactLimitViolation");
  const int m = c.degree();
  double v = 0;
  double row[kMaxBezierDegree + 1];
  // Peak of s * C(i, .) above `limit` (bernsteinMax with the limit as floor: the hull certifies).
  auto excess = [&](const Eigen::MatrixXd& C, int i, double s, double limit) {
    const int deg = static_cast<int>(C.cols()) - 1;
    for (int j = 0; j <= deg; ++j) row[j] = s * C(i, j);
    return std::max(0.0, bernsteinMax(row, deg, limit).value - limit);
  };
  for (int i = 0; i < c.joints(); ++i) {
    v += excess(c.controlPoints(), i, 1.0, L.q_max[i]) + excess(c.controlPoints(), i, -1.0, -L.q_min[i]);
    const double T = c.duration();
    v += (excess(c.firstDifferences(), i, 1.0, L.qdot_max[i] * T) +
          excess(c.firstDifferences(), i, -1.0, L.qdot_max[i] * T)) / T;
    if (m >= 2)
      v += (excess(c.secondDifferences(), i, 1.0, L.qddot_max[i] * T * T) +
            excess(c.secondDifferences(), i, -1.0, L.qddot_max[i] * T * T)) / (T * T);
  }
  return v;
}

Fitness evaluateFitness(const PlanningProblem& problem, const FitnessSettings& s, const double* x) {
  const CostTerms<double> t = evaluateCostTerms(problem, x);
  Fitness f;
  f.objective = t.objective();
  const BezierTrajectory<double> traj(problem.formulation.controlPoints(x), problem.T);
  f.violation = s.w_dq * t.dq.norm() * kDegPerRad + s.w_limits * exactLimitViolation(traj, problem.limits);
  if (problem.base_desired)
    f.violation += s.w_base_angle * t.base_error.tail<3>().norm() * kDegPerRad +
                   s.w_base_position * t.base_error.head<3>().norm();
  if (problem.ee_desired)
    f.violation += s.w_ee_angle * t.ee_error.tail<3>().norm() * kDegPerRad + s.w_ee_position * t.ee_error.head<3>().norm();
  if (problem.collision && s.w_collision > 0) {
    std::vector<double> nodes, weights;
    gaussLegendreNodes(problem.T, problem.quadrature, nodes, weights);
    std::vector<BasePose<double>> poses = t.node_poses;
    if (poses.size() != nodes.size() && problem.collision->hasObstaclePairs())  // the CVODE path keeps no nodes
      poses = integrateBasePose(problem.model(), traj, problem.mode, problem.base_initial, problem.integrator, nodes).pose;
    poses.resize(nodes.size(), problem.base_initial);  // self pairs do not read them
    const Clearance c = minimumClearance(problem, traj, nodes, poses, problem.collision_margin);
    f.violation += s.w_collision * std::max(0.0, problem.collision_margin - c.distance);
  }
  return f;
}

Placement<double> basePlacement(const BasePose<double>& pose) {
  return Placement<double>{pose.attitude.normalized().toRotationMatrix(), pose.position};
}

Clearance minimumClearance(const PlanningProblem& p, const BezierTrajectory<double>& traj, const std::vector<double>& times,
                           const std::vector<BasePose<double>>& poses, double exact_below) {
  Clearance best;
  if (!p.collision) return best;
  if (poses.size() != times.size()) throw std::invalid_argument("minimumClearance: one base pose per time");
  CollisionData data(p.model(), *p.collision);  // small beside the distance queries
  VecX<double> q(p.model().nq());
  // The least distance over the samples, the earliest sample of it and its least pair index there
  // (what one pass in order finds). A pair whose bound exceeds the least distance found so far
  // cannot be it, and is not computed: a first pass over every kStride-th sample finds a small
  // distance to compare with, and the pass over every sample bounds each pair also by its lower
  // bound at the sample before less how far its shapes have moved since (DistanceAnchors):
  // between close samples, most pairs need no FCL query.
  constexpr size_t kStride = 32;
  size_t best_sample = 0;
  const auto scan = [&](size_t k, DistanceAnchors* anchors) {
    traj.evaluate(times[k], &q);
    computeDistances(p.model(), *p.collision, data, q, basePlacement(poses[k]), std::min(exact_below, best.distance),
                     nullptr, anchors);
    const auto [d, pair] = minimumDistance(data);
    if (d < best.distance || (d == best.distance && k < best_sample)) {
      best = Clearance{d, pair, times[k]};
      best_sample = k;
    }
  };
  if (times.size() > 2 * kStride)
    for (size_t k = 0; k < times.size(); k += kStride) scan(k, nullptr);
  DistanceAnchors anchors;
  for (size_t k = 0; k < times.size(); ++k) scan(k, &anchors);
  return best;
}

std::vector<double> referenceClearanceTimes(double T) {
  const int samples = static_cast<int>(
      std::min<double>(kMaxReferenceClearanceSamples, std::ceil(T / kReferenceClearanceStep) + 1));
  std::vector<double> times(samples);
  for (int k = 0; k < samples; ++k) times[k] = k + 1 == samples ? T : T * k / (samples - 1);
  return times;
}

Clearance referenceClearance(const PlanningProblem& p, const Eigen::VectorXd& x) {
  if (!p.collision) return {};
  if (x.size() != p.decisionSize()) throw std::invalid_argument("referenceClearance: x has the wrong size");
  const std::vector<double> times = referenceClearanceTimes(p.T);
  const BezierTrajectory<double> traj(p.formulation.controlPoints(x.data()), p.T);
  std::vector<BasePose<double>> poses(times.size(), p.base_initial);
  if (p.collision->hasObstaclePairs() && p.mode == BaseMode::Free)
    poses = integrateBasePose(p.model(), traj, p.mode, p.base_initial, referenceIntegratorSettings(), times).pose;
  return minimumClearance(p, traj, times, poses);
}

}  // namespace aerom
