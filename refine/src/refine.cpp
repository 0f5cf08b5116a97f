#include "aerom/refine.hpp"

#include <ceres/ceres.h>

#include <chrono>
#include <memory>
#include <cmath>

namespace aerom {
namespace {

constexpr double kDeg = 180.0 / M_PI;

bool paperFormulation(const PlanningProblem& p) { return p.formulation.kind() == BezierFormulation::Kind::Paper; }

int constraintSize(const PlanningProblem& p, const RefineOptions& o) {
  return (paperFormulation(p) ? p.model.nq() : 0) + (o.constrain_base_attitude ? 3 : 0) +
         (o.constrain_base_position ? 3 : 0);
}

template <typename S>
void constraints(const PlanningProblem& p, const RefineOptions& o, const CostTerms<S>& t, S* h) {
  int k = 0;
  if (paperFormulation(p))
    for (int i = 0; i < t.dq.size(); ++i) h[k++] = t.dq[i];
  if (o.constrain_base_attitude)
    for (int i = 3; i < 6; ++i) h[k++] = t.base_error[i];
  if (o.constrain_base_position)
    for (int i = 0; i < 3; ++i) h[k++] = t.base_error[i];
}

// h(x) in double (empty when the problem has no equality constraints).
Eigen::VectorXd constraintVector(const PlanningProblem& p, const RefineOptions& o, const Eigen::VectorXd& x) {
  Eigen::VectorXd h(constraintSize(p, o));
  if (h.size() > 0) constraints(p, o, evaluateCostTerms(p, x.data()), h.data());
  return h;
}

// All residuals of the refine problem for fixed multipliers (see the header).
struct RefineResidual {
  RefineResidual(const PlanningProblem& p, const RefineOptions& o, const Eigen::VectorXd& lambda, double rho,
                 int node_terms, int limit_terms, double objective_scale = 1.0)
      : p_(p), o_(o), model_jet_(p.model.cast<CostJet>()), lambda_(lambda), rho_(rho), nodes_(node_terms),
        limits_(limit_terms), objective_scale_(objective_scale) {}

  int residuals() const { return nodes_ + static_cast<int>(lambda_.size()) + limits_; }

  template <typename T>
  bool operator()(T const* const* x, T* r) const {
    using std::sqrt;
    CostTerms<T> t;
    if constexpr (std::is_same_v<T, double>)
      t = evaluateCostTerms<double>(p_, p_.model, x[0]);
    else
      t = evaluateCostTerms<T>(p_, model_jet_, x[0]);
    int k = 0;
    // 1/2 sum r^2 = Gamma (squared norm), scaled down in the feasibility phase.
    for (const T& e : t.node_residuals) r[k++] = T(std::sqrt(2.0) * objective_scale_) * e;
    std::vector<T> h(lambda_.size());
    constraints(p_, o_, t, h.data());
    const double sr = std::sqrt(rho_);
    for (size_t i = 0; i < h.size(); ++i) r[k++] = sr * (h[i] + T(lambda_[i] / rho_));
    // Velocity and acceleration limits: a squared penalty on each hull term max(0, |c| - limit).
    const double sw = std::sqrt(o_.limit_weight);
    for (const T& v : t.limit_terms) r[k++] = sw * v;
    return true;
  }

  const PlanningProblem& p_;
  const RefineOptions& o_;
  RobotModelTpl<CostJet> model_jet_;
  Eigen::VectorXd lambda_;
  double rho_;
  int nodes_, limits_;
  double objective_scale_;
};

// h(x) alone, for the final projection.
struct ConstraintResidual {
  ConstraintResidual(const PlanningProblem& p, const RefineOptions& o) : p_(p), o_(o), model_jet_(p.model.cast<CostJet>()) {}
  template <typename T>
  bool operator()(T const* const* x, T* h) const {
    CostTerms<T> t;
    if constexpr (std::is_same_v<T, double>)
      t = evaluateCostTerms<double>(p_, p_.model, x[0]);
    else
      t = evaluateCostTerms<T>(p_, model_jet_, x[0]);
    constraints(p_, o_, t, h);
    return true;
  }
  const PlanningProblem& p_;
  const RefineOptions& o_;
  RobotModelTpl<CostJet> model_jet_;
};

// Gauss-Newton with minimum-norm steps onto h(x) = 0: converges quadratically from the augmented
// Lagrangian's near-feasible point and moves x by O(|h|), so the objective changes by O(|h| |grad|).
// (Ceres' relative tolerances stop the least-squares solves once rho |h|^2 is negligible next to
// the objective, long before |h| reaches rounding level.)
void projectOntoConstraints(const PlanningProblem& p, const RefineOptions& o, const SearchBounds& box,
                            Eigen::VectorXd& x) {
  const int m = constraintSize(p, o);
  if (m == 0) return;
  auto* cf = new ceres::DynamicAutoDiffCostFunction<ConstraintResidual, 4>(new ConstraintResidual(p, o));
  cf->AddParameterBlock(static_cast<int>(x.size()));
  cf->SetNumResiduals(m);
  std::unique_ptr<ceres::CostFunction> owner(cf);
  Eigen::VectorXd h(m);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> J(m, x.size());
  for (int it = 0; it < 30; ++it) {
    const double* params[] = {x.data()};
    double* jac[] = {J.data()};
    if (!cf->Evaluate(params, h.data(), jac)) return;
    if (h.norm() == 0) return;
    const Eigen::VectorXd step = -J.completeOrthogonalDecomposition().solve(h);
    // Backtracking: full Gauss-Newton steps near the solution, shorter ones further away.
    bool improved = false;
    for (double a = 1.0; a > 1e-6 && !improved; a *= 0.5) {
      Eigen::VectorXd next = x + a * step;
      for (int d = 0; d < x.size(); ++d) next[d] = std::clamp(next[d], box.lower[d], box.upper[d]);
      Eigen::VectorXd hn(m);
      const double* pn[] = {next.data()};
      if (!cf->Evaluate(pn, hn.data(), nullptr)) return;
      if (hn.norm() < h.norm()) {
        x = next;
        improved = true;
      }
    }
    if (!improved) return;  // rounding level (or a bound blocks the way)
  }
}

// Violation of the true limits by the exact extrema of q, qdot, qddot (the hull used inside the
// optimization is conservative, and can be far above the curve for large swings).
double exactLimitViolation(const PlanningProblem& p, const Eigen::VectorXd& x) {
  const BezierTrajectory<double> c(p.formulation.controlPoints(x.data()), p.T);
  double v = 0;
  for (int i = 0; i < c.joints(); ++i) {
    const auto b = c.exactBounds(i);
    v += std::max(0.0, p.limits.q_min[i] - b.q.lo) + std::max(0.0, b.q.hi - p.limits.q_max[i]);
    v += std::max(0.0, b.qdot.absMax() - p.limits.qdot_max[i]);
    v += std::max(0.0, b.qddot.absMax() - p.limits.qddot_max[i]);
  }
  return v;
}

// Objective, violation, exact limit violation and ||h|| of a candidate, in the original problem.
void measure(const PlanningProblem& original, const FitnessSettings& fitness, const RefineOptions& o,
             RefinedCandidate& c) {
  const Fitness f = evaluateFitness(original, fitness, c.x.data());
  c.objective = f.objective;
  c.violation = f.violation;
  c.limit_violation = exactLimitViolation(original, c.x);
  c.constraint_norm = constraintVector(original, o, c.x).norm();
}

RefinedCandidate refineOne(const PlanningProblem& original, const PlanningProblem& smooth,
                           const FitnessSettings& fitness, const Eigen::VectorXd& start, const RefineOptions& o,
                           const SearchBounds& box) {
  RefinedCandidate c;
  c.start = start;
  c.x = start;
  c.termination = "NOT_RUN (equalities fix every variable: projection only)";
  for (int d = 0; d < c.x.size(); ++d) c.x[d] = std::clamp(c.x[d], box.lower[d], box.upper[d]);
  const int m = constraintSize(smooth, o);
  Eigen::VectorXd lambda = Eigen::VectorXd::Zero(m);
  double rho = o.rho0;
  const CostTerms<double> t0 = evaluateCostTerms(smooth, c.x.data());
  const int nodes = static_cast<int>(t0.node_residuals.size());
  const int limit_terms = static_cast<int>(t0.limit_terms.size());
  double last_h = std::numeric_limits<double>::infinity();
  // When the equalities fix every variable (the paper formulation: h = dq = x - qf), the feasible
  // set is a point and only the projection below is needed.
  const bool determined = m >= static_cast<int>(c.x.size());
  auto solve = [&](const Eigen::VectorXd& lam, double r, double objective_scale, int iterations) {
    auto* functor = new RefineResidual(smooth, o, lam, r, nodes, limit_terms, objective_scale);
    auto* cost = new ceres::DynamicAutoDiffCostFunction<RefineResidual, 4>(functor);
    cost->AddParameterBlock(static_cast<int>(c.x.size()));
    cost->SetNumResiduals(functor->residuals());
    ceres::Problem problem;
    problem.AddResidualBlock(cost, nullptr, c.x.data());
    for (int d = 0; d < c.x.size(); ++d) {
      problem.SetParameterLowerBound(c.x.data(), d, box.lower[d]);
      problem.SetParameterUpperBound(c.x.data(), d, box.upper[d]);
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = iterations;
    so.function_tolerance = o.function_tolerance;
    so.gradient_tolerance = o.gradient_tolerance;
    so.parameter_tolerance = o.parameter_tolerance;
    so.logging_type = ceres::SILENT;
    so.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    c.iterations += static_cast<int>(summary.iterations.size());
    c.termination = ceres::TerminationTypeToString(summary.termination_type);
    return summary;
  };
  for (int outer = 0; outer < (determined ? 0 : o.outer_iterations); ++outer) {
    const ceres::Solver::Summary summary = solve(lambda, rho, 1.0, o.max_iterations);
    if (outer == 0) c.initial_cost = summary.initial_cost;
    c.final_cost = summary.final_cost;
    c.outer_iterations = outer + 1;
    if (m == 0) break;
    const Eigen::VectorXd h = constraintVector(smooth, o, c.x);
    const double norm = h.norm();
    c.constraint_norm = norm;
    if (norm <= o.constraint_tolerance) break;
    lambda += rho * h;
    if (norm > 0.25 * last_h) rho *= o.rho_growth;
    last_h = norm;
  }
  // Feasibility phase when the augmented Lagrangian stalled: the constraints and the limit penalty
  // with the objective scaled by 1e-4 (a tie-breaker), so that Levenberg-Marquardt's trust region
  // walks the nonlinear constraint down; then the projection finishes it.
  if (!determined && m > 0 && c.constraint_norm > o.constraint_tolerance) {
    solve(Eigen::VectorXd::Zero(m), 1e6, 1e-4, 4 * o.max_iterations);
    c.termination += " (after feasibility phase)";
  }
  projectOntoConstraints(smooth, o, box, c.x);
  measure(original, fitness, o, c);
  return c;
}

}  // namespace

SearchBounds decisionBounds(const PlanningProblem& p, double half_width) {
  const int n = p.model.nq();
  const Eigen::VectorXd mid = p.formulation.straightLineDecision();
  SearchBounds b{mid.array() - half_width, mid.array() + half_width};
  const int per = p.formulation.decisionSize() / n;
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < per; ++k) {
      const int d = i * per + k;
      b.lower[d] = std::max(b.lower[d], p.limits.q_min[i]);
      b.upper[d] = std::min(b.upper[d], p.limits.q_max[i]);
    }
  b.validate();
  return b;
}

RefineResult refineCandidates(const PlanningProblem& problem, const FitnessSettings& fitness,
                              const std::vector<Eigen::VectorXd>& starts, const RefineOptions& o) {
  if (starts.empty()) throw std::invalid_argument("refine: no start point");
  PlanningProblem smooth = problem;
  smooth.norm = NormKind::Squared;
  smooth.limits.qdot_max *= 1 - o.limit_margin;
  smooth.limits.qddot_max *= 1 - o.limit_margin;
  if (!isFixedStep(smooth.integrator.kind)) smooth.integrator.kind = IntegratorKind::Rk4;  // autodiff: templated path
  const SearchBounds box = decisionBounds(problem, std::numeric_limits<double>::infinity());
  RefineResult res;
  std::vector<Eigen::VectorXd> distinct;
  for (const auto& s : starts) {
    bool seen = false;
    for (const auto& d : distinct) seen = seen || (s - d).norm() <= 1e-12 * (1 + s.norm());
    if (!seen) distinct.push_back(s);
  }
  for (const auto& s : distinct) res.all.push_back(refineOne(problem, smooth, fitness, s, o, box));
  // The unrefined starts compete too (see the header).
  for (const auto& s : distinct) {
    RefinedCandidate c;
    c.start = c.x = s;
    c.termination = "UNREFINED (search candidate)";
    measure(problem, fitness, o, c);
    res.all.push_back(c);
  }
  const double tol = std::max(o.constraint_tolerance, 1e-12);
  auto key = [&](const RefinedCandidate& c) {
    const bool feasible = c.constraint_norm <= 1e3 * tol;
    return std::make_tuple(!feasible, c.limit_violation > 0, feasible ? c.objective : c.constraint_norm, c.violation);
  };
  res.best = *std::min_element(res.all.begin(), res.all.end(),
                               [&](const RefinedCandidate& a, const RefinedCandidate& b) { return key(a) < key(b); });
  return res;
}

PlanResult plan(const PlanningProblem& p, const PlanOptions& o) {
  p.validate();
  PlanResult out;
  const SearchBounds box = decisionBounds(p, o.search_half_width);
  const Objective f = [&](const double* x, int) {
    const Fitness v = evaluateFitness(p, o.fitness, x);
    return Score{v.objective, v.violation};
  };
  const Eigen::VectorXd line = p.formulation.straightLineDecision();
  const auto t0 = std::chrono::steady_clock::now();
  switch (o.algorithm) {
    case PlanOptions::Algorithm::Hpso: {
      HpsoOptions h = o.hpso;
      if (o.seed_straight_line) h.initial.insert(h.initial.begin(), line);
      out.search = runHpso(f, box, h);
      break;
    }
    case PlanOptions::Algorithm::Pso: {
      PsoOptions s = o.pso;
      if (o.seed_straight_line) s.initial.insert(s.initial.begin(), line);
      out.search = runPso(f, box, s);
      break;
    }
    case PlanOptions::Algorithm::Ga: {
      GaOptions g = o.ga;
      if (o.seed_straight_line) g.initial.insert(g.initial.begin(), line);
      out.search = runGa(f, box, g);
      break;
    }
  }
  const auto t1 = std::chrono::steady_clock::now();
  out.search_seconds = std::chrono::duration<double>(t1 - t0).count();
  out.x = out.search.best.x;
  if (o.refine.enabled) {
    std::vector<Eigen::VectorXd> starts;
    for (const auto& c : out.search.top) {
      if (static_cast<int>(starts.size()) >= o.refine.candidates) break;
      starts.push_back(c.x);
    }
    starts.push_back(line);
    const PlanningProblem& rp = o.refine_problem ? *o.refine_problem : p;
    out.refine = refineCandidates(rp, o.fitness, starts, o.refine);
    out.x = out.refine.best.x;
    out.refine_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  }
  return out;
}

}  // namespace aerom
