#include "aerom/refine.hpp"
#include "aerom/refine/limit_scale.hpp"

#include "aerom/search/parallel.hpp"
#include "limit_windows.hpp"
#include "collision_windows.hpp"
#include "torque_windows.hpp"
#include "cycle_watch.hpp"
#include "smooth_variables.hpp"

#include <ceres/ceres.h>
#include <nlopt.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <cmath>
#include <exception>
#include <memory>
#include <optional>
#include <cstdio>
#include <tuple>

namespace aerom {
namespace {

using detail::LimitKind;
using detail::LimitWindows;
using detail::CollisionWindows;
using detail::TorqueWindows;
using detail::WindowRows;

// |h| (rad, m) below which the equalities count as within reach of a projection or a re-solve.
constexpr double kNearFeasible = 1e-4;

// A re-solve round (refineGeneral) that leaves the excess over the limits and path rows above this
// factor of the round before's, and the objective not lower by kRoundObjectiveRtol relative, made
// no progress: the rounds end.
constexpr double kRoundExcessFactor = 0.99;
constexpr double kRoundObjectiveRtol = 1e-9;
// Nor does a round start once the rounds of this run (the objective, or the closest approach) have
// used kRunEvaluationsFactor times max_evaluations: SLSQP then crawls, each round a little further
// (docs/refine.md).
constexpr int kRunEvaluationsFactor = 3;
// The least-excess solve's relative tolerance on its objective, the excess factor e.
constexpr double kLeastExcessFtolRel = 1e-6;

using Clock = std::chrono::steady_clock;

bool paperFormulation(const PlanningProblem& p) { return p.formulation.kind() == BezierFormulation::Kind::Paper; }
// The paper formulation with q^f given: dq = 0 fixes every variable (a projection, no NLP).
bool fixedByEndPoint(const PlanningProblem& p) { return paperFormulation(p) && !p.formulation.freeEnd(); }


bool peakObjective(const RefineOptions& o) { return o.objective == RefineOptions::Objective::PeakAttitude; }

int nodeCount(const PlanningProblem& p) { return p.quadrature.panels * p.quadrature.points; }

// The layout of h(x), in one place: row(Dq, i) for dq[i], row(Base, i) for base_error[i],
// row(EndEffector, i) for ee_error[i] (i: 0-2 position, 3-5 attitude).
enum class Row { Dq, Base, EndEffector };
template <typename RowFn>
void forEachConstraintRow(const PlanningProblem& p, const RefineOptions& o, RowFn&& row) {
  if (fixedByEndPoint(p))
    for (int i = 0; i < p.model().nq(); ++i) row(Row::Dq, i);
  if (o.constrain_base_attitude)
    for (int i = 3; i < 6; ++i) row(Row::Base, i);
  if (o.constrain_base_position)
    for (int i = 0; i < 3; ++i) row(Row::Base, i);
  if (o.constrain_end_effector_position)
    for (int i = 0; i < 3; ++i) row(Row::EndEffector, i);
  if (o.constrain_end_effector_attitude)
    for (int i = 3; i < 6; ++i) row(Row::EndEffector, i);
}

template <typename S>
void constraints(const PlanningProblem& p, const RefineOptions& o, const CostTerms<S>& t, S* h) {
  int k = 0;
  forEachConstraintRow(p, o, [&](Row r, int i) {
    h[k++] = r == Row::Dq ? t.dq[i] : r == Row::Base ? t.base_error[i] : t.ee_error[i];
  });
}

// |log(R(0)^T R(t_k))|^2 in deg^2 at each quadrature node.
template <typename S>
void nodeAttitudes(const PlanningProblem& p, const CostTerms<S>& t, S* out) {
  const Mat3<S> R0T = p.base_initial.attitude.normalized().toRotationMatrix().transpose().template cast<S>();
  for (size_t k = 0; k < t.node_poses.size(); ++k) {
    const Vec3<S> phi = logSO3<S>(Mat3<S>(R0T * t.node_poses[k].attitude.normalized().toRotationMatrix()));
    out[k] = S(kDegPerRad * kDegPerRad) * phi.squaredNorm();
  }
}

// The NLP's smooth functions from the cost terms: [Gamma, h, node attitudes^2 (PeakAttitude only)].
template <typename S>
void nlpValues(const PlanningProblem& p, const RefineOptions& o, const CostTerms<S>& t, S* r) {
  r[0] = t.objective();
  constraints(p, o, t, r + 1);
  if (peakObjective(o)) nodeAttitudes(p, t, r + 1 + refineConstraintCount(p, o));
}

// The same in one pass from x, for Ceres' Jets.
struct NlpFunctor : CostFunctorBase {
  NlpFunctor(const PlanningProblem& p, const RefineOptions& o)
      : CostFunctorBase(p), o_(o), m_(refineConstraintCount(p, o)), nodes_(peakObjective(o) ? nodeCount(p) : 0) {}
  int outputs() const { return 1 + m_ + nodes_; }
  template <typename T>
  bool operator()(T const* const* x, T* r) const {
    nlpValues(problem_, o_, terms(x), r);
    return true;
  }
  const RefineOptions& o_;
  int m_, nodes_;
};

std::unique_ptr<ceres::CostFunction> nlpCostFunction(const PlanningProblem& p, const RefineOptions& o) {
  auto* functor = new NlpFunctor(p, o);
  auto* cf = new ceres::DynamicAutoDiffCostFunction<NlpFunctor, 4>(functor);
  cf->AddParameterBlock(p.decisionSize());
  cf->SetNumResiduals(functor->outputs());
  return std::unique_ptr<ceres::CostFunction>(cf);
}

RefineFunctions evaluateFunctions(const ceres::CostFunction& cf, const Eigen::VectorXd& x, bool jacobian) {
  RefineFunctions out;
  out.values.resize(cf.num_residuals());
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> J(cf.num_residuals(), x.size());
  const double* params[] = {x.data()};
  double* jac[] = {J.data()};
  if (!cf.Evaluate(params, out.values.data(), jacobian ? jac : nullptr))
    throw std::runtime_error("refine: evaluation of the NLP functions failed");
  if (jacobian) out.jacobian = J;
  return out;
}

const RefineFunctions& checkFinite(const RefineFunctions& f) {
  if (!f.values.allFinite() || !f.jacobian.allFinite())
    throw std::runtime_error("refine: the NLP functions or their Jacobian are not finite");
  return f;
}

// The NLP functions from the tangent propagation (cost.hpp): the same rows as NlpFunctor, from the
// cost terms at x (evaluateCostTerms in double).
RefineFunctions tangentFunctions(const PlanningProblem& p, const RefineOptions& o, const Eigen::VectorXd& x,
                                 CostTerms<double> terms_at_x) {
  const CostJacobians cj = evaluateCostJacobians(p, x.data(), std::move(terms_at_x));
  const int m = refineConstraintCount(p, o), nodes = peakObjective(o) ? nodeCount(p) : 0, nx = p.decisionSize();
  RefineFunctions out;
  out.values.resize(1 + m + nodes);
  out.jacobian.resize(1 + m + nodes, nx);
  out.values[0] = cj.terms.objective();
  out.jacobian.row(0) = cj.objective;
  constraints(p, o, cj.terms, out.values.data() + 1);
  int k = 1;
  forEachConstraintRow(p, o, [&](Row r, int i) {
    out.jacobian.row(k++) = r == Row::Dq ? cj.dq.row(i) : r == Row::Base ? cj.base_error.row(i) : cj.ee_error.row(i);
  });
  for (int j = 0; j < nodes; ++j, ++k) {
    const Vec3<double>& phi = cj.node_rotation[j];
    out.values[k] = kDegPerRad * kDegPerRad * phi.squaredNorm();
    out.jacobian.row(k) = 2 * kDegPerRad * kDegPerRad * phi.transpose() * cj.node_rotation_jacobian[j];
  }
  return out;
}

// The NLP functions at x, their Jacobian too when asked: by the tangent propagation where
// `tangent` (costJacobiansAvailable), else by the Jets of `cf` (nlpCostFunction); the values alone
// in double (the same numbers either way: NlpFunctor runs nlpValues on evaluateCostTerms<double>).
// `terms` (tangent only; may be null): the cost terms at x kept from a values-only call, which a
// Jacobian call at the same x then takes instead of computing them again (NLopt's SLSQP evaluates
// a point its line search backtracked to for its values alone, and asks for the Jacobian there once
// it accepts it; a full step it evaluates with its gradient at once).
// Unchecked: the callers decide what must be finite.
RefineFunctions nlpFunctions(const PlanningProblem& p, const RefineOptions& o, const ceres::CostFunction& cf,
                             bool tangent, const Eigen::VectorXd& x, bool jacobian,
                             std::optional<CostTerms<double>>* terms = nullptr) {
  if (!tangent) return evaluateFunctions(cf, x, jacobian);
  if (jacobian) {
    if (terms && *terms) {
      CostTerms<double> t = std::move(**terms);
      terms->reset();
      return tangentFunctions(p, o, x, std::move(t));
    }
    return tangentFunctions(p, o, x, evaluateCostTerms<double>(p, p.model(), x.data()));
  }
  CostTerms<double> t = evaluateCostTerms<double>(p, p.model(), x.data());
  RefineFunctions out;
  out.values.resize(cf.num_residuals());
  nlpValues(p, o, t, out.values.data());
  if (terms) *terms = std::move(t);
  return out;
}

// ---- One start through SLSQP ----

class NlpSolver {
 public:
  // cancel (may be null): once true, every solve stops at its next evaluation (FORCED_STOP); the
  // caller discards what it then returns (a speculative continuation that lost, below).
  NlpSolver(const PlanningProblem& p, const RefineOptions& o, int candidate, int candidates,
            const std::atomic<bool>* cancel = nullptr)
      : p_(p), o_(o), cf_(nlpCostFunction(p, o)), m_(refineConstraintCount(p, o)),
        nodes_(peakObjective(o) ? nodeCount(p) : 0), nx_(p.decisionSize()), candidate_(candidate),
        candidates_(candidates), tangent_(costJacobiansAvailable(p)), cancel_(cancel) {
    if (o.variables == RefineOptions::Variables::Smooth) smooth_.emplace(p.formulation);  // general (refineCandidates)
  }

  // Objective: min f s.t. h = 0 and the rows. ClosestApproach: min |h|_deg^2 s.t. the rows.
  // LeastExcess: min e over (x, e), e >= 0, s.t. every row relaxed by e (g(x) - e r <= 0,
  // WindowRows::relaxations): the velocity, acceleration and torque limits raised to (1 + e) times
  // themselves, the joint ranges and the collision margin kept; no equalities. e = 0 is a motion
  // within the limits; a positive optimum, the least factor by which the actuators' are exceeded.
  // With raised limits (setRaisedLimits) the rows are relaxed from the raised levels: e = 0 is a
  // motion within each limit's certified factor, a positive e the least excess beyond them.
  enum class Mode { Objective, ClosestApproach, LeastExcess };

  // The solves with each actuator limit raised to (1 + e_i) times itself, e_i its own factor in
  // `raise` (WindowRows::certifiedRelaxations: a constant shift of each row); null (default): the
  // limits themselves. Borrowed: it must outlive the solves.
  void setRaisedLimits(const LimitCertificate* raise) { raise_ = raise; }

  // One SLSQP solve from x (updated in place) with the current limit rows. Returns NLopt's status.
  // `path_rows`: the constraints along the path other than the joint limits (torques, collisions).
  nlopt_result solve(Eigen::VectorXd& x, Mode mode, const LimitWindows& limits,
                     const std::vector<const WindowRows*>& path_rows, const SearchBounds& box) {
    if (cancelled()) return NLOPT_FORCED_STOP;
    mode_ = mode;
    limits_ = &limits;
    path_rows_.clear();
    for (const WindowRows* rows : path_rows)
      if (rows->size() > 0)
        path_rows_.push_back({this, rows, rows->relaxations(), rows->tolerances(),
                              raise_ ? rows->certifiedRelaxations(*raise_) : std::vector<double>{}});
    limit_relaxations_ = limits.relaxations();
    limit_shifts_ = raise_ ? limits.certifiedRelaxations(*raise_) : std::vector<double>{};
    limit_tolerances_ = limits.tolerances();
    least_factor_ = HUGE_VAL;
    const bool epigraph = mode == Mode::Objective && nodes_ > 0;
    const bool excess = mode == Mode::LeastExcess;
    const int nz = nx_ + (epigraph || excess ? 1 : 0);
    std::unique_ptr<std::remove_pointer_t<nlopt_opt>, decltype(&nlopt_destroy)> opt(
        nlopt_create(NLOPT_LD_SLSQP, static_cast<unsigned>(nz)), &nlopt_destroy);
    if (!opt) throw std::runtime_error("refine: nlopt_create(SLSQP) failed");
    opt_ = opt.get();
    error_ = nullptr;
    cycling_ = false;
    cycle_watch_.reset();
    std::vector<double> z(nz), lb(nz), ub(nz);
    for (int d = 0; d < nx_; ++d) {
      z[d] = std::clamp(x[d], box.lower[d], box.upper[d]);
      lb[d] = box.lower[d];
      ub[d] = box.upper[d];
    }
    if (smooth_) {  // the general formulation has no box
      const Eigen::VectorXd zx = smooth_->toZ(x.data());
      for (int d = 0; d < nx_; ++d) z[d] = zx[d];
    }
    if (epigraph) {
      const RefineFunctions& v = checkFinite(at(x, false));
      z[nx_] = 1.05 * v.values.tail(nodes_).maxCoeff() + 1e-12;
      lb[nx_] = 0;
      ub[nx_] = HUGE_VAL;
    }
    if (excess) {
      // e from the start: the least that relaxes every row with room to move (5 %), 0 where they
      // hold. The geometric rows (positions, collisions), without a relaxation, stay as they are.
      z[nx_] = 1.05 * rowFactor(x.data(), false);
      lb[nx_] = 0;
      ub[nx_] = HUGE_VAL;
    }
    check(nlopt_set_lower_bounds(opt.get(), lb.data()), "set_lower_bounds");
    check(nlopt_set_upper_bounds(opt.get(), ub.data()), "set_upper_bounds");
    check(nlopt_set_min_objective(opt.get(), &NlpSolver::objective, this), "set_min_objective");
    if (mode == Mode::Objective && m_ > 0) {
      const std::vector<double> tol(m_, 0.1 * o_.constraint_tolerance);
      check(nlopt_add_equality_mconstraint(opt.get(), m_, &NlpSolver::constraint<&NlpSolver::equalitiesImpl>, this, tol.data()),
            "add_equality_mconstraint");
    }
    if (limits.size() > 0) {
      // NLopt keeps the best point whose constraints hold within tol: a row's excess over its
      // tightened bound up to the tightening itself still holds the true limit.
      const std::vector<double> tol = limits.tolerances();
      check(nlopt_add_inequality_mconstraint(opt.get(), static_cast<unsigned>(limits.size()), &NlpSolver::constraint<&NlpSolver::limitsImpl>, this,
                                             tol.data()),
            "add_inequality_mconstraint");
    }
    for (PathRows& rows : path_rows_) {
      const std::vector<double> tol = rows.rows->tolerances();
      check(nlopt_add_inequality_mconstraint(opt.get(), static_cast<unsigned>(rows.rows->size()), &NlpSolver::pathConstraint,
                                             &rows, tol.data()),
            "add_inequality_mconstraint (path rows)");
    }
    if (epigraph) {
      const std::vector<double> tol(nodes_, 0.0);
      check(nlopt_add_inequality_mconstraint(opt.get(), nodes_, &NlpSolver::constraint<&NlpSolver::peaksImpl>, this, tol.data()),
            "add_inequality_mconstraint (peak)");
    }
    check(nlopt_set_xtol_rel(opt.get(), o_.xtol_rel), "set_xtol_rel");
    // The least excess is wanted to a few digits (it ranks motions over the limits, or reaches 0,
    // its bound, and stops there): at ftol_rel 1e-12 it crawled for thousands of evaluations.
    const double ftol_rel = excess ? std::max(o_.ftol_rel, kLeastExcessFtolRel) : o_.ftol_rel;
    check(nlopt_set_ftol_rel(opt.get(), ftol_rel), "set_ftol_rel");
    check(nlopt_set_maxeval(opt.get(), o_.max_evaluations), "set_maxeval");
    double f = 0;
    const nlopt_result r = nlopt_optimize(opt.get(), z.data(), &f);
    if (error_) std::rethrow_exception(error_);
    // NLopt returns the best point it saw; on failure codes z is the last iterate: both are
    // re-measured by the caller.
    x = xOf(z.data());
    // The least-excess solve's answer is the x of least rowFactor it evaluated. NLopt's is the
    // least e among the points whose rows held at their own e, often the start itself where SLSQP
    // stopped on ftol at an iterate its nonlinear (torque) rows had left infeasible.
    if (excess && least_factor_ < rowFactor(x.data())) x = least_x_;
    evaluations_ += evals_in_solve_;
    evals_in_solve_ = 0;
    return r;
  }

  const RefineFunctions& at(const Eigen::VectorXd& x, bool jacobian) {
    const bool same_x = cached_ && x.size() == cached_x_.size() && x == cached_x_;
    if (!(same_x && (has_jacobian_ || !jacobian))) {
      if (!same_x) cached_terms_.reset();
      cached_f_ = nlpFunctions(p_, o_, *cf_, tangent_, x, jacobian, &cached_terms_);
      cached_x_ = x;
      cached_ = true;
      has_jacobian_ = jacobian;
    }
    return cached_f_;
  }
  int evaluations() const { return evaluations_; }
  // The last solve was stopped as cycling (CycleWatch; it returned NLOPT_FORCED_STOP, x at NLopt's
  // best point so far).
  bool cycling() const { return cycling_; }
  std::vector<RefineProgress>& history() { return history_; }
  bool cancelled() const { return cancel_ && cancel_->load(std::memory_order_relaxed); }

 private:
  static void check(nlopt_result r, const char* what) {
    if (r < 0) throw std::runtime_error(std::string("refine: nlopt_") + what + " failed: " + nlopt_result_to_string(r));
  }
  const RefineFunctions& atZ(const double* z, bool jacobian) {
    return at(xOf(z), jacobian);
  }
  // The decision x at NLopt's variables z (the first nx_; an epigraph or excess variable follows).
  Eigen::VectorXd xOf(const double* z) const {
    return smooth_ ? smooth_->toX(z) : Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(z, nx_));
  }
  // Rows of derivatives in x (count, stride n), in place to NLopt's variables.
  void rowsToZ(double* rows, int count, int n) const {
    if (smooth_) smooth_->rowsToZ(rows, count, n);
  }
  // NLopt callbacks: an exception must not cross NLopt's C frames. It is stored, NLopt is told to
  // stop (nlopt_force_stop), and solve() rethrows it.
  void fail() {
    if (!error_) error_ = std::current_exception();
    nlopt_force_stop(opt_);
  }
  static double objective(unsigned n, const double* z, double* grad, void* data) {
    auto* self = static_cast<NlpSolver*>(data);
    try {
      return self->objectiveImpl(n, z, grad);
    } catch (...) {
      self->fail();
      return HUGE_VAL;
    }
  }
  using ConstraintImpl = void (NlpSolver::*)(unsigned m, double* result, unsigned n, const double* z, double* grad);
  template <ConstraintImpl F>
  static void constraint(unsigned m, double* result, unsigned n, const double* z, double* grad, void* data) {
    auto* self = static_cast<NlpSolver*>(data);
    try {
      (self->*F)(m, result, n, z, grad);
    } catch (...) {
      std::fill(result, result + m, 0.0);
      self->fail();
    }
  }
  double objectiveImpl(unsigned n, const double* z, double* grad) {
    if (cancelled()) nlopt_force_stop(opt_);
    const Eigen::VectorXd x = xOf(z);  // once: the functions, the least excess and the record use it
    const RefineFunctions& v = at(x, grad != nullptr);
    if (grad) std::fill(grad, grad + n, 0.0);
    // z itself too: an objective that does not depend on x (Gamma_1 alone of a fixed base, which
    // does not move) stays finite at a NaN step of SLSQP's, whose rows would then be evaluated
    // there (NLopt evaluates the constraints only where the objective is finite).
    if (!v.values.allFinite() || !v.jacobian.allFinite() || !Eigen::Map<const Eigen::VectorXd>(z, n).allFinite()) {
      // A point where the functions or their Jacobian are not finite: a step far out (the general
      // formulation has no box), where log(R_des^T R(T)) reaches pi and its derivative is
      // singular, or products overflow. The start point itself is an error (checkFinite); any
      // later one is refused: HUGE_VAL makes NLopt 2.7's SLSQP skip the constraints there, keep
      // its best point, and shorten the step (its line search sees no decrease). Counted, not
      // recorded (the history holds finite numbers only), not given to the CycleWatch.
      if (evals_in_solve_ == 0) checkFinite(v);
      ++evals_in_solve_;
      return HUGE_VAL;
    }
    ++evals_in_solve_;
    double f;
    if (mode_ == Mode::LeastExcess) {
      f = z[nx_];
      if (grad) grad[nx_] = 1.0;
      const double e = rowFactor(x.data());
      if (e < least_factor_) {
        least_factor_ = e;
        least_x_ = x;
      }
    } else if (mode_ == Mode::ClosestApproach) {
      const Eigen::VectorXd h = v.values.segment(1, m_) * kDegPerRad;
      f = h.squaredNorm();
      if (grad) {
        const Eigen::VectorXd g = 2 * kDegPerRad * v.jacobian.middleRows(1, m_).transpose() * h;
        for (int d = 0; d < nx_; ++d) grad[d] = g[d];
      }
    } else if (nodes_ > 0) {
      f = z[nx_];
      if (grad) grad[nx_] = 1.0;
    } else {
      f = v.values[0];
      if (grad)
        for (int d = 0; d < nx_; ++d) grad[d] = v.jacobian(0, d);
    }
    if (grad) rowsToZ(grad, 1, static_cast<int>(n));
    // The record of this evaluation: the refine objective at x (not the epigraph variable, not
    // the closest approach's |h|^2) and the largest violation of the equalities and sampled rows.
    RefineProgress pr;
    pr.candidate = candidate_;
    pr.candidates = candidates_;
    pr.phase = mode_ == Mode::Objective ? "solve" : mode_ == Mode::ClosestApproach ? "closest approach" : "least excess";
    pr.evaluation = evaluations_ + evals_in_solve_;
    pr.objective = nodes_ > 0 ? std::sqrt(std::max(0.0, v.values.tail(nodes_).maxCoeff())) : v.values[0];
    double viol = m_ > 0 ? v.values.segment(1, m_).norm() : 0.0;
    viol = std::max(viol, limits_->maxExcess(x));
    for (const PathRows& rows : path_rows_) viol = std::max(viol, rows.rows->maxExcess(x));
    pr.constraint_violation = viol;
    if (o_.progress) o_.progress(pr);
    history_.push_back(std::move(pr));
    if (cycle_watch_.add(f) && !cycling_) {
      cycling_ = true;
      nlopt_force_stop(opt_);
    }
    return f;
  }
  // NLopt asks for the equalities and the peak rows only where the objective was finite.
  void equalitiesImpl(unsigned m, double* result, unsigned n, const double* z, double* grad) {
    const RefineFunctions& v = checkFinite(atZ(z, grad != nullptr));
    for (unsigned i = 0; i < m; ++i) {
      result[i] = v.values[1 + i];
      if (grad)
        for (unsigned d = 0; d < n; ++d) grad[i * n + d] = static_cast<int>(d) < nx_ ? v.jacobian(1 + i, d) : 0.0;
    }
    rowsToZ(grad, static_cast<int>(m), static_cast<int>(n));
  }
  void limitsImpl(unsigned m, double* result, unsigned n, const double* z, double* grad) {
    const Eigen::VectorXd x = xOf(z);
    limits_->evaluate(x.data(), result, grad, static_cast<int>(n));
    rowsToZ(grad, static_cast<int>(m), static_cast<int>(n));
    relax(limit_relaxations_, limit_shifts_, m, result, n, z, grad);
  }
  // The least e >= 0 at which x itself keeps every relaxed row, max_k (g_k(x) - shift_k) / r_k over
  // the rows with a relaxation (shift: the raised limits', setRaisedLimits); with `geometric`,
  // HUGE_VAL where a geometric row, which has none, exceeds its NLopt tolerance. The rows are
  // cached (WindowRows::evaluate): NLopt's call for them at z costs nothing more.
  double rowFactor(const double* z, bool geometric = true) const {
    double e = 0;
    const auto scan = [&](const WindowRows& rows, const std::vector<double>& relax, const std::vector<double>& shift,
                          const std::vector<double>& tol) {
      std::vector<double> g(rows.size());
      rows.evaluate(z, g.data(), nullptr, 0);
      if (!shift.empty())
        for (int k = 0; k < rows.size(); ++k) g[k] -= shift[k];
      for (int k = 0; k < rows.size(); ++k)
        e = relax[k] > 0 ? std::max(e, g[k] / relax[k]) : geometric && g[k] > tol[k] ? HUGE_VAL : e;
    };
    scan(*limits_, limit_relaxations_, limit_shifts_, limit_tolerances_);
    for (const PathRows& rows : path_rows_) scan(*rows.rows, rows.relax, rows.shift, rows.tol);
    return e;
  }
  // With raised limits (setRaisedLimits) every row is g(x) - shift, a constant shift; the
  // least-excess solve's rows are then relaxed by e r, whose derivative in e is -r.
  void relax(const std::vector<double>& r, const std::vector<double>& shift, unsigned m, double* result, unsigned n,
             const double* z, double* grad) const {
    if (!shift.empty())
      for (unsigned k = 0; k < m; ++k) result[k] -= shift[k];
    if (mode_ != Mode::LeastExcess) return;
    for (unsigned k = 0; k < m; ++k) {
      result[k] -= z[nx_] * r[k];
      if (grad) grad[k * n + nx_] = -r[k];
    }
  }
  struct PathRows {
    NlpSolver* solver;
    const WindowRows* rows;
    std::vector<double> relax, tol;  // rows->relaxations(), rows->tolerances()
    std::vector<double> shift;       // rows->certifiedRelaxations(raise_), empty without raised limits
  };
  static void pathConstraint(unsigned m, double* result, unsigned n, const double* z, double* grad, void* data) {
    const auto* self = static_cast<PathRows*>(data);
    try {
      const Eigen::VectorXd x = self->solver->xOf(z);
      self->rows->evaluate(x.data(), result, grad, static_cast<int>(n));
      self->solver->rowsToZ(grad, static_cast<int>(m), static_cast<int>(n));
      self->solver->relax(self->relax, self->shift, m, result, n, z, grad);
    } catch (...) {
      std::fill(result, result + m, 0.0);
      self->solver->fail();
    }
  }
  void peaksImpl(unsigned m, double* result, unsigned n, const double* z, double* grad) {
    const RefineFunctions& v = checkFinite(atZ(z, grad != nullptr));
    const int off = 1 + m_;
    for (unsigned k = 0; k < m; ++k) {
      result[k] = v.values[off + k] - z[nx_];
      if (grad) {
        for (int d = 0; d < nx_; ++d) grad[k * n + d] = v.jacobian(off + k, d);
        grad[k * n + nx_] = -1.0;
      }
    }
    rowsToZ(grad, static_cast<int>(m), static_cast<int>(n));
  }

  const PlanningProblem& p_;
  const RefineOptions& o_;
  std::unique_ptr<ceres::CostFunction> cf_;
  int m_, nodes_, nx_, candidate_, candidates_;
  bool tangent_;
  const std::atomic<bool>* cancel_;
  Mode mode_ = Mode::Objective;
  const LimitWindows* limits_ = nullptr;
  std::vector<double> limit_relaxations_, limit_tolerances_, limit_shifts_;
  std::vector<PathRows> path_rows_;
  double least_factor_ = HUGE_VAL;  // the least-excess solve's least rowFactor so far, at least_x_
  const LimitCertificate* raise_ = nullptr;  // setRaisedLimits
  Eigen::VectorXd least_x_;
  std::optional<detail::SmoothVariables> smooth_;  // RefineOptions::Variables::Smooth: x = T z
  bool cached_ = false, has_jacobian_ = false;
  Eigen::VectorXd cached_x_;
  RefineFunctions cached_f_;
  std::optional<CostTerms<double>> cached_terms_;  // the cost terms at cached_x_ until a Jacobian there takes them
  int evaluations_ = 0, evals_in_solve_ = 0;
  std::vector<RefineProgress> history_;
  std::exception_ptr error_;
  nlopt_opt opt_ = nullptr;
  bool cycling_ = false;
  detail::CycleWatch cycle_watch_;
};


// How far the path constraints beyond the joint limits are exceeded at their extrema: the
// torques' (torqueLimitExcess, N m) plus the collision margin's shortfall at the distance's
// windowed minima (m; CollisionWindows without tightening). 0: all hold.
double pathExcess(const PlanningProblem& p, const RefineOptions& o, const BezierTrajectory<double>& traj,
                  const Eigen::VectorXd& x) {
  double excess = torqueLimitExcess(p.model(), traj, p.mode, p.limits, p.gravityInBase());
  if (p.collision) excess += std::max(0.0, CollisionWindows(p, limitWindowCount(o, p.formulation), 0.0).maxExcess(x));
  return excess;
}

// How far a motion is from its limits, as two relative excesses (RefinedCandidate): the
// geometric one, the largest position excess relative to the joint's range and collision
// shortfall relative to the margin (at the windowed minima, as pathExcess); and the actuators',
// the least e by which the velocity, acceleration and torque limits would have to be raised, to
// (1 + e) times themselves, for the motion to keep them. Both 0 exactly where the exact limits and
// pathExcess are. Also how far the actuator limits are exceeded beyond their own certified factors
// e_i in `certified` (the largest e - e_i, relative to the limit; the largest e without it), and
// whether each is kept raised to its factor, to kCertifiedExcessRtol (e <= e_i + that (1 + e_i)).
// How far over one limit a peak is, relative to the limit: -margin / limit where margin = limit -
// peak < 0 and the limit is finite and positive, else 0.
double excessOver(double margin, double limit) {
  return margin < 0 && limit > 0 && std::isfinite(limit) ? -margin / limit : 0.0;
}
struct ExcessFactors {
  double geometric = 0, actuator = 0;
  double beyond_certified = 0;
  bool within_certified = true;
};
ExcessFactors excessFactors(const PlanningProblem& p, const RefineOptions& o, const BezierTrajectory<double>& traj,
                            const Eigen::VectorXd& x, const LimitCertificate* certified = nullptr) {
  const JointLimits& L = p.limits;
  ExcessFactors e;
  const auto over = [](double& to, double margin, double scale) { to = std::max(to, excessOver(margin, scale)); };
  // An actuator limit's excess, and how far beyond its certified factor c.
  const auto actuator = [&](double margin, double scale, double c) {
    const double f = excessOver(margin, scale);
    if (!(f > 0)) return;
    e.actuator = std::max(e.actuator, f);
    e.beyond_certified = std::max(e.beyond_certified, f - c);
    if (f > c + kCertifiedExcessRtol * (1 + c)) e.within_certified = false;
  };
  for (const JointLimitMargins& j : exactLimitMargins(traj, L).joints) {
    const int i = j.joint;
    over(e.geometric, j.margin_q_low, L.q_max[i] - L.q_min[i]);
    over(e.geometric, j.margin_q_high, L.q_max[i] - L.q_min[i]);
    const double c = certified ? certified->velocity_acceleration_excess[i] : 0.0;
    actuator(j.margin_qdot, L.qdot_max[i], c);
    actuator(j.margin_qddot, L.qddot_max[i], c);
  }
  if (L.hasTorqueLimits()) {
    const std::vector<TorquePeak> peaks = torquePeaks(p.model(), traj, p.mode, p.gravityInBase());
    for (size_t i = 0; i < peaks.size(); ++i)
      actuator(L.torque_max[i] - peaks[i].peak_abs, L.torque_max[i], certified ? certified->torque_excess[i] : 0.0);
  }
  if (p.collision)
    over(e.geometric, -CollisionWindows(p, limitWindowCount(o, p.formulation), 0.0).maxExcess(x), p.collision_margin);
  return e;
}

// The joint torques at rest at q0 and at a given q^f, where every motion is at rest (the Bezier
// formulations pin qdot and qddot to 0 at both ends); none without torque limits.
std::vector<VecX<double>> restTorques(const PlanningProblem& p) {
  std::vector<VecX<double>> out;
  if (!p.limits.hasTorqueLimits()) return out;
  const BezierFormulation& f = p.formulation;
  const VecX<double> rest = VecX<double>::Zero(f.joints());
  for (const bool end : {false, true})
    if (!(end && f.freeEnd()))
      out.push_back(jointTorques(p.model(), end ? f.qf() : f.q0(), rest, rest, p.mode, p.gravityInBase()).tau);
  return out;
}

// The paper formulation's one motion to a given q^f (fixedByEndPoint): the quintic, P0 = P1 = P2 =
// q0 and P3 = P4 = P5 = q^f.
BezierTrajectory<double> quintic(const PlanningProblem& p) {
  return BezierTrajectory<double>(p.formulation.controlPoints(p.formulation.straightLineDecision().data()), p.T);
}

// Whether the quintic's exact torque peak is over some joint's limit (by more than 1e-12 of it, the
// relative margin of the T checks below). The case warns of each such joint (case_file.cpp).
bool quinticTorquesOverLimits(const PlanningProblem& p) {
  if (!fixedByEndPoint(p) || !p.limits.hasTorqueLimits()) return false;
  const std::vector<TorquePeak> peaks = torquePeaks(p.model(), quintic(p), p.mode, p.gravityInBase());
  for (size_t i = 0; i < peaks.size(); ++i)
    if (peaks[i].peak_abs > p.limits.torque_max[i] * (1 + 1e-12)) return true;
  return false;
}

// Whether no motion of the problem can respect its limits, whatever a solve does: a torque limit
// below the torque at rest at q0, or at a given q^f (every motion is at rest there: the Bezier
// formulations pin qdot and qddot to 0 at both ends), or, with q^f given, a T shorter than the least
// rest-to-rest time (minimumRestToRestTime) or, in the paper formulation, than the quintic's
// (minimumDuration), or there a torque peak of the quintic over its limit, or a joint whose
// velocity and acceleration limits no curve of the formulation's degree keeps (leastLimitScales).
// The case warns of each (case_file.cpp).
bool limitsUnattainable(const PlanningProblem& p) {
  const BezierFormulation& f = p.formulation;
  if (!f.freeEnd() &&
      p.T < minimumRestToRestTime(f.q0(), f.qf(), p.limits.qdot_max, p.limits.qddot_max) * (1 - 1e-12))
    return true;
  // The paper formulation's one motion to a given q^f, the quintic (Eq. 20 gives its least T), and
  // its torque peaks.
  if (fixedByEndPoint(p) &&
      (p.T < minimumDuration(quintic(p), p.limits.qdot_max, p.limits.qddot_max) * (1 - 1e-12) ||
       quinticTorquesOverLimits(p)))
    return true;
  for (const JointLimitScale& s : leastLimitScales(f, p.T, p.limits))
    if (s.unattainable()) return true;
  for (const VecX<double>& tau : restTorques(p))
    for (int i = 0; i < tau.size(); ++i)
      if (std::abs(tau[i]) > p.limits.torque_max[i]) return true;
  return false;
}

// The problem's LimitCertificate: limitsUnattainable and, where it holds, per joint the least
// factor every motion exceeds each actuator limit by: the degree check's lower bound less 1 where
// above 1, for the joint's velocity and acceleration limits together (its linear programs run
// until their bounds meet: the factor is then the least to their accuracy, not merely above 0),
// and the torques at rest at the pinned ends over their limits; in the paper formulation with q^f
// given, the quintic's own excess over each limit.
LimitCertificate limitCertificate(const PlanningProblem& p, bool unattainable) {
  LimitCertificate e;
  e.unattainable = unattainable;
  if (!unattainable) return e;
  const int n = p.formulation.joints();
  e.velocity_acceleration_excess.assign(n, 0.0);
  e.torque_excess.assign(n, 0.0);
  if (fixedByEndPoint(p)) {
    // One motion, the quintic: what it exceeds each limit by is what every motion does.
    const BezierTrajectory<double> traj = quintic(p);
    for (const JointLimitMargins& j : exactLimitMargins(traj, p.limits).joints)
      e.velocity_acceleration_excess[j.joint] = std::max(excessOver(j.margin_qdot, p.limits.qdot_max[j.joint]),
                                                         excessOver(j.margin_qddot, p.limits.qddot_max[j.joint]));
    if (p.limits.hasTorqueLimits()) {
      const std::vector<TorquePeak> peaks = torquePeaks(p.model(), traj, p.mode, p.gravityInBase());
      for (int i = 0; i < n; ++i)
        e.torque_excess[i] = excessOver(p.limits.torque_max[i] - peaks[i].peak_abs, p.limits.torque_max[i]);
    }
    return e;
  }
  for (const JointLimitScale& s : leastLimitScales(p.formulation, p.T, p.limits, kLimitScaleSamples, true))
    if (s.unattainable()) e.velocity_acceleration_excess[s.joint] = s.lower - 1;
  for (const VecX<double>& tau : restTorques(p))
    for (int i = 0; i < tau.size(); ++i)
      e.torque_excess[i] = std::max(e.torque_excess[i], std::abs(tau[i]) / p.limits.torque_max[i] - 1);
  return e;
}

// What the certificates say of one refine's problem, limitsUnattainable and limitCertificate (the
// discretizations the accuracy check doubles leave both as they are), each computed once, by the
// first of the starts' threads to need it: the linear programs of the factors run only where the
// limits are unattainable and a candidate exceeds them, or the refine reports them.
class LimitCertificates {
 public:
  explicit LimitCertificates(const PlanningProblem& p) : p_(p) {}
  bool unattainable() const {
    std::call_once(unattainable_once_, [this] { unattainable_ = limitsUnattainable(p_); });
    return unattainable_;
  }
  // limitCertificate: its factors filled where unattainable().
  const LimitCertificate& certificate() const {
    std::call_once(certificate_once_, [this] {
      certificate_ = limitCertificate(p_, unattainable());
      for (const std::vector<double>* v : {&certificate_.velocity_acceleration_excess, &certificate_.torque_excess})
        for (double e : *v) least_ = std::max(least_, e);
    });
    return certificate_;
  }
  // The largest of the factors: the least factor every motion exceeds its actuator limits by.
  double leastExcess() const {
    certificate();
    return least_;
  }

 private:
  const PlanningProblem& p_;
  mutable std::once_flag unattainable_once_, certificate_once_;
  mutable bool unattainable_ = false;
  mutable LimitCertificate certificate_;
  mutable double least_ = 0;
};

// What candidateKey ranks a candidate by: the exact limits' and path rows' excess and its relative
// factors (and whether that is the certified least), |h|, the refine objective, and whether it is
// feasible.
void measureRefineTerms(const PlanningProblem& p, const RefineOptions& o, const LimitCertificates& certificates,
                        RefinedCandidate& c) {
  const BezierTrajectory<double> traj(p.formulation.controlPoints(c.x.data()), p.T);
  c.limit_violation = exactLimitViolation(traj, p.limits) + pathExcess(p, o, traj, c.x);
  const LimitCertificate* certified =
      c.limit_violation > 0 && certificates.leastExcess() > 0 ? &certificates.certificate() : nullptr;
  const ExcessFactors e = c.limit_violation > 0 ? excessFactors(p, o, traj, c.x, certified) : ExcessFactors{};
  c.geometric_excess = e.geometric;
  c.limit_excess_factor = e.actuator;
  c.least_possible_excess = certified && e.geometric == 0 && e.actuator > 0 && e.within_certified;
  c.excess_beyond_certified = e.beyond_certified;
  c.constraint_norm = refineConstraints(p, o, c.x).norm();
  c.objective = refineObjective(p, o, c.x);
  c.feasible = c.constraint_norm <= o.constraint_tolerance && c.limit_violation == 0;
}

// The order of candidates: feasible first, then within the limits, then by the objective (feasible)
// or |h| (not), then by how far the geometry (ranges, collision margin) and then the actuator
// limits are exceeded, relative to themselves, beyond what the certificates say every motion
// exceeds them by (excess_beyond_certified; the candidates at the certified least excess first,
// as one: within kCertifiedExcessRtol the factors differ by the solves' tolerances and rounding
// alone), then the objective, then the summed excess. The winner is the least, the first of
// equals. Where every candidate exceeds a limit and none has equalities, the plan is so the one
// nearest to respecting them (before, the lowest objective: a start 46 times over the limits of
// the least exceeding one, on a random case), and among those as little over as any motion can
// be, the lowest objective (before, an unrefined search point, Gamma 477.8 against a refined
// start's 302.8, whose factor was 1e-15 lower, on a random case).
std::tuple<bool, bool, double, double, bool, double, double, double> candidateKey(const RefinedCandidate& c) {
  return std::make_tuple(!c.feasible, c.limit_violation > 0, c.feasible ? c.objective : c.constraint_norm,
                         c.geometric_excess, !c.least_possible_excess,
                         c.least_possible_excess ? 0.0 : c.excess_beyond_certified, c.objective, c.limit_violation);
}

// Objective, |h|, exact limits and the search violation of a candidate.
void measure(const PlanningProblem& p, const FitnessSettings& fitness, const RefineOptions& o,
             const LimitCertificates& certificates, RefinedCandidate& c) {
  const Fitness f = evaluateFitness(p, fitness, c.x.data());
  c.gamma = f.objective;
  c.violation = f.violation;
  c.steps = p.integrator.steps;
  c.panels = p.quadrature.panels;
  measureRefineTerms(p, o, certificates, c);
  if (!std::isfinite(c.gamma) || !std::isfinite(c.constraint_norm) || !std::isfinite(c.objective)) {
    char values[160];
    std::snprintf(values, sizeof values, "cost %.6g, refine objective %.6g, constraint norm %.6g", c.gamma,
                  c.objective, c.constraint_norm);
    throw RefineNonFiniteError("refine: candidate '" + c.label + "': not finite: " + values);
  }
}

void projectOntoConstraints(const PlanningProblem& p, const RefineOptions& o, const SearchBounds& box,
                            RefinedCandidate& c);

// Appends records to the candidate's history, numbered on from its last evaluation.
void appendHistory(RefinedCandidate& c, std::vector<RefineProgress>& records) {
  for (RefineProgress& r : records) {
    r.evaluation = static_cast<int>(c.history.size()) + 1;
    c.history.push_back(std::move(r));
  }
  records.clear();
}

// The general formulation: SLSQP with exchange steps; closest approach when h cannot be met.
void refineGeneral(const PlanningProblem& p, const RefineOptions& o, const LimitCertificates& certificates,
                   const SearchBounds& box, int index, int count, RefinedCandidate& c,
                   const std::atomic<bool>* cancel = nullptr) {
  NlpSolver solver(p, o, index, count, cancel);
  const int windows = limitWindowCount(o, p.formulation);
  LimitWindows limits(p, c.x, windows, o.limit_tightening);
  const TorqueWindows torques(p, windows, o.limit_tightening);
  const CollisionWindows collisions(p, windows, o.limit_tightening);
  const int m = refineConstraintCount(p, o);
  auto h_norm = [&] { return m > 0 ? refineConstraints(p, o, c.x).norm() : 0.0; };
  const bool unattainable = certificates.unattainable();
  // A solve meets the exact extrema of the curves it constrains (to SLSQP's tolerance, inside the
  // tightening). Rounds after the first: a position limit the start was far from and the solve
  // crossed gets its curve; a solve that stopped with a constraint still violated (SLSQP 2.7 may
  // stop on ftol/xtol at an infeasible iterate) goes on from there, unless it did not move,
  // unless this round and the one before both ran into max_evaluations or were stopped as
  // cycling (CycleWatch), or unless this round improved on the one before neither the excess over
  // the limits and path rows (by kRoundExcessFactor) nor the objective: further rounds only
  // repeat that. The rounds of one run stop after kRunEvaluationsFactor x max_evaluations.
  auto run = [&](NlpSolver::Mode mode) {
    bool capped_before = false;
    double excess_before = HUGE_VAL, objective_before = HUGE_VAL;
    const int evaluations_before = solver.evaluations();
    for (int round = 0; round <= o.exchange_rounds; ++round) {
      const Eigen::VectorXd before = c.x;
      const nlopt_result status = solver.solve(c.x, mode, limits, {&torques, &collisions}, box);
      c.status = solver.cycling() ? "CYCLING" : nlopt_result_to_string(status);
      ++c.solves;
      if (solver.cancelled()) break;
      const bool capped = status == NLOPT_MAXEVAL_REACHED || solver.cycling();
      // SLSQP ended with the equalities far from met: they are out of reach from here (the
      // linearized constraints are inconsistent), and more rounds only repeat that; the closest
      // approach follows.
      if (mode == NlpSolver::Mode::Objective && h_norm() > kNearFeasible) break;
      const BezierTrajectory<double> traj(p.formulation.controlPoints(c.x.data()), p.T);
      const LimitMargins lm = exactLimitMargins(traj, p.limits);
      const double path_excess = pathExcess(p, o, traj, c.x);
      if (lm.respected() && path_excess == 0) break;
      // The rounds exist to remove an excess: one that no motion avoids ends them at once (a
      // torque limit below the arm's weight at rest: eight starts of 1100-3300 evaluations, 90 s,
      // on a random 8-joint case, every one ending 68.3 over). The least-excess solve's rounds
      // go on while they lower it (by kRoundExcessFactor). With the certified limits raised
      // (setRaisedLimits) the rounds end likewise: on seed 13060 of bench/random_cases.py, going on
      // while a motion exceeded the raised limits (by 4e-6 to 1e-3 relative) took 8-18 solves per
      // start, 18 s, and none came within them.
      const bool least = mode == NlpSolver::Mode::LeastExcess;
      if (unattainable && !least) break;
      // What this round left: the exact limits' and path rows' excess (the least-excess solve's:
      // its factor), and the solve's objective.
      const double excess = least ? excessFactors(p, o, traj, c.x).actuator : lm.violation + path_excess;
      const double objective = mode == NlpSolver::Mode::Objective         ? refineObjective(p, o, c.x)
                               : mode == NlpSolver::Mode::ClosestApproach ? h_norm()
                                                                          : excess;
      const bool stalled = round > 0 && excess > kRoundExcessFactor * excess_before &&
                           objective >= objective_before - kRoundObjectiveRtol * std::abs(objective_before);
      excess_before = excess;
      objective_before = objective;
      int added = 0;
      for (const auto& j : lm.joints)
        if ((j.margin_q_low < 0 || j.margin_q_high < 0) && !limits.has(j.joint, LimitKind::Q)) {
          limits.add(j.joint, LimitKind::Q);
          ++added;
        }
      const bool spent = solver.evaluations() - evaluations_before >= kRunEvaluationsFactor * o.max_evaluations;
      if (added == 0 && (c.x == before || (capped && capped_before) || stalled || spent)) break;
      capped_before = capped;
    }
    appendHistory(c, solver.history());
  };
  int extra_evaluations = 0;
  // Near h = 0: a Gauss-Newton projection moves x by O(|h|); kept only if the limits still hold.
  const auto polish = [&] {
    const double h_solved = h_norm();
    if (!(h_solved > o.constraint_tolerance && h_solved < kNearFeasible)) return;
    RefinedCandidate projected = c;
    projected.evaluations = 0;
    projectOntoConstraints(p, o, box, projected);
    extra_evaluations += projected.evaluations;
    c.history = std::move(projected.history);  // its evaluations happened, kept or not
    const BezierTrajectory<double> traj(p.formulation.controlPoints(projected.x.data()), p.T);
    if (exactLimitViolation(traj, p.limits) == 0 && pathExcess(p, o, traj, projected.x) == 0 &&
        refineConstraints(p, o, projected.x).norm() < h_solved) {
      c.x = projected.x;
      c.status += " + PROJECTED";
    }
  };
  if (m > p.decisionSize()) {
    // More equalities than decision values (a pose target in the paper formulation, whose decision
    // is q(T) alone, on an arm of fewer than six joints): SLSQP takes at most as many equalities as
    // variables, and h = 0 is generically out of reach. The closest approach is the solve; where it
    // meets h = 0 all the same (a target the arm can reach, such as one its own motion made), the
    // projection polishes it, and no freedom is left for the objective.
    run(NlpSolver::Mode::ClosestApproach);
    if (solver.cancelled()) return;
    c.status += " (closest approach: " + std::to_string(m) + " equalities, " + std::to_string(p.decisionSize()) +
                " decision values)";
    polish();
    c.closest_approach = h_norm() > o.constraint_tolerance;
    c.evaluations = solver.evaluations() + extra_evaluations;
    c.limit_rows = limits.size();
    return;
  }
  const auto optimize = [&] {
    run(NlpSolver::Mode::Objective);
    if (solver.cancelled()) return;  // the caller drops c
    polish();
    if (h_norm() > o.constraint_tolerance) {
      run(NlpSolver::Mode::ClosestApproach);
      c.status += " (closest approach)";
      c.closest_approach = true;
      if (h_norm() <= kNearFeasible) {
        // The equalities were within reach after all (the first solve stopped early): minimize the
        // objective again from the feasible point.
        const std::string approach = c.status;
        run(NlpSolver::Mode::Objective);
        c.closest_approach = h_norm() > o.constraint_tolerance;
        c.status = approach + ", then " + c.status;
      }
    }
  };
  // This start's point x as the batch will rank it (candidateKey).
  const auto measured = [&](const Eigen::VectorXd& x) {
    RefinedCandidate k;
    k.x = x;
    measureRefineTerms(p, o, certificates, k);
    return k;
  };
  // Where the certificates give a least factor of excess (the degree's linear programs, a torque
  // at rest over its limit), every motion exceeds those limits by their factors at least: the
  // objective is minimized with each limit raised to its own certified factor (with room for the
  // rows' tightening: half of kCertifiedExcessRtol), the others kept, among the motions least over
  // them. Under the limits themselves no iterate keeps them, and SLSQP crawls or stops where the
  // excess does: hex3 under its own weight took 826-1000 evaluations per start to Gamma
  // 219.2-243.0 there, and takes 56-77 to 142.3-204.8 at the raised limits (docs/refine.md).
  const bool raise = o.least_excess && unattainable && certificates.leastExcess() > 0;
  LimitCertificate raised;
  if (raise) {
    raised = certificates.certificate();
    for (std::vector<double>* v : {&raised.velocity_acceleration_excess, &raised.torque_excess})
      for (double& e : *v)
        if (e > 0) e += 0.5 * kCertifiedExcessRtol * (1 + e);
  }
  const auto optimizeRaised = [&] {
    solver.setRaisedLimits(&raised);
    optimize();
    solver.setRaisedLimits(nullptr);
    c.status += " (at the least excess)";
  };
  if (raise)
    optimizeRaised();
  else
    optimize();
  if (solver.cancelled()) return;
  // Still over the limits or path rows, where a motion within them may exist: the rounds above
  // minimize the objective, and where it hardly changes while a row is exceeded (an objective
  // that is 0 for every motion, Gamma_1 of a fixed base, stopped SLSQP on ftol at every start of
  // a random 8-joint case, 17-78 evaluations each, 0.1-0.6 N m over its torque limit) they stop
  // at the excess. The least-excess solve minimizes the excess itself; from a motion within the
  // limits, or at the certified least excess, the objective is minimized again. Kept only where
  // it ranks better than what the rounds left (candidateKey's order). A start already at the
  // certified least excess is not solved for it: no motion is over by less.
  // With certified factors the least-excess solve is relaxed from the raised limits: it minimizes
  // the excess beyond them (excess_beyond_certified, by which candidateKey ranks), and 0 is a motion
  // at the certified least excess. A raised solve that ended a little over its raised rows (SLSQP
  // stopped on ftol outside the thin set a limit at its least factor leaves) is so brought within
  // them; from there the objective at the raised limits again.
  const RefinedCandidate first = measured(c.x);
  if (o.least_excess && first.limit_violation > 0 && !first.least_possible_excess) {
    const std::string first_status = c.status;
    const bool first_approach = c.closest_approach;
    if (raise) solver.setRaisedLimits(&raised);
    run(NlpSolver::Mode::LeastExcess);
    solver.setRaisedLimits(nullptr);
    if (solver.cancelled()) return;
    std::string status =
        first_status + ", then " + c.status + (raise ? " (least excess beyond the certified)" : " (least excess)");
    const RefinedCandidate least = measured(c.x);
    if (least.limit_violation == 0 || (raise && least.geometric_excess == 0 && least.least_possible_excess)) {
      c.closest_approach = false;
      if (least.limit_violation == 0)
        optimize();
      else
        optimizeRaised();
      if (solver.cancelled()) return;
      status += ", then " + c.status;
    } else {
      c.closest_approach = m > 0 && h_norm() > o.constraint_tolerance;
    }
    if (candidateKey(measured(c.x)) < candidateKey(first)) {
      c.status = status;
    } else {
      c.x = first.x;
      c.status = first_status + " (a least-excess solve ranked no better)";
      c.closest_approach = first_approach;
    }
  }
  c.evaluations = solver.evaluations() + extra_evaluations;
  c.limit_rows = limits.size();
}

// Gauss-Newton with minimum-norm steps onto h(x) = 0 (backtracking), to rounding level. The NLP's
// own functions (rows [Gamma, h, ...]) and Jacobian, as the SLSQP solve evaluates them: the tangent
// propagation where available, Jets otherwise.
void projectOntoConstraints(const PlanningProblem& p, const RefineOptions& o, const SearchBounds& box,
                            RefinedCandidate& c) {
  const int m = refineConstraintCount(p, o);
  c.status = "PROJECTED";
  if (m == 0) return;
  const std::unique_ptr<ceres::CostFunction> cf = nlpCostFunction(p, o);
  const bool tangent = costJacobiansAvailable(p);
  auto record = [&](const RefineFunctions& f) {
    RefineProgress pr;
    pr.phase = "projection";
    pr.objective = peakObjective(o) ? refineObjective(p, o, c.x) : f.values[0];
    pr.constraint_violation = f.values.segment(1, m).norm();
    std::vector<RefineProgress> one{pr};
    appendHistory(c, one);
  };
  // r holds the functions at the current x: from the first evaluation, then from the line search's
  // accepted point, so the Jacobian (the costly part) is computed only where a step follows. A
  // step is taken only from finite functions and Jacobian (checkFinite, as SLSQP's evaluations); a
  // trial point whose h is not finite fails the comparison and is not taken. `terms` keeps the
  // cost terms of r's evaluation for the Jacobian at the same point (nlpFunctions).
  const auto evaluate = [&](const Eigen::VectorXd& x, bool jacobian, std::optional<CostTerms<double>>* terms) {
    ++c.evaluations;
    RefineFunctions f = nlpFunctions(p, o, *cf, tangent, x, jacobian, terms);
    if (jacobian) checkFinite(f);
    return f;
  };
  std::optional<CostTerms<double>> terms;
  RefineFunctions r = evaluate(c.x, false, &terms);
  for (int it = 0; it < 30; ++it) {
    record(r);
    const Eigen::VectorXd h = r.values.segment(1, m);
    if (h.norm() == 0) return;
    const RefineFunctions f = evaluate(c.x, true, &terms);
    const Eigen::VectorXd step = -f.jacobian.middleRows(1, m).completeOrthogonalDecomposition().solve(h);
    bool improved = false;
    for (double a = 1.0; a > 1e-6 && !improved; a *= 0.5) {
      Eigen::VectorXd next = c.x + a * step;
      for (int d = 0; d < next.size(); ++d) next[d] = std::clamp(next[d], box.lower[d], box.upper[d]);
      std::optional<CostTerms<double>> trial_terms;
      RefineFunctions rn = evaluate(next, false, &trial_terms);
      if (rn.values.segment(1, m).norm() < h.norm()) {
        c.x = next;
        r = std::move(rn);
        terms = std::move(trial_terms);
        improved = true;
      }
    }
    if (!improved) return;  // rounding level (or a bound blocks the way)
  }
}

struct Start {
  std::string label;
  Eigen::VectorXd x;
};

std::vector<Start> structuredStarts(const PlanningProblem& p, const RefineOptions& o,
                                    const std::vector<Eigen::VectorXd>& search_starts) {
  std::vector<Start> starts;
  auto same = [](const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return (a - b).norm() <= 1e-12 * (1 + b.norm()); };
  auto add = [&](std::string label, const Eigen::VectorXd& x) {
    for (const auto& s : starts)
      if (same(s.x, x)) return false;
    starts.push_back({std::move(label), x});
    return true;
  };
  const Eigen::VectorXd line = p.formulation.straightLineDecision();
  // `candidates` distinct search starts: the search is seeded with the straight line, and a short
  // search often keeps it as its best; that one is refined as the straight line, and the next
  // ranked search point takes its place (labels keep the search's rank).
  int taken = 0;
  for (size_t k = 0; k < search_starts.size() && taken < o.candidates; ++k) {
    if (o.straight_line && same(search_starts[k], line)) continue;
    if (add("search #" + std::to_string(k + 1), search_starts[k])) ++taken;
  }
  if (o.straight_line) add("straight line", line);
  // The caller's starts, last (with none, the starts are what they were without the option).
  const auto addGiven = [&] {
    for (const RefineOptions::GivenStart& g : o.given_starts) {
      if (g.x.size() != p.decisionSize() || !g.x.allFinite())
        throw std::invalid_argument("refine: given start '" + g.label + "': expected " + std::to_string(p.decisionSize()) +
                                    " finite decision values, got " + std::to_string(g.x.size()));
      add(g.label, g.x);
    }
  };
  if (paperFormulation(p)) {  // x = q(T): no path shape to vary
    addGiven();
    return starts;
  }
  for (int k = 1; k <= o.late_starts; ++k) {
    const double a = static_cast<double>(k) / (o.late_starts + 1);
    char label[32];
    std::snprintf(label, sizeof label, "late u=%.2f", a);
    add(label, fitDecision(p.formulation, [a](double u) {
          const double v = std::clamp((u - a) / (1 - a), 0.0, 1.0);
          return v * v * v * (10 - 15 * v + 6 * v * v);
        }));
  }
  for (int k = 1; k <= o.random_starts; ++k) {
    std::mt19937_64 rng = makeStream(o.seed, static_cast<std::uint64_t>(k));
    Eigen::VectorXd x = line;
    for (int d = 0; d < x.size(); ++d) x[d] += o.random_start_scale * standardNormal(rng);
    add("random #" + std::to_string(k), x);
  }
  addGiven();
  return starts;
}

// Reach starts (RefineOptions::reach_starts), where no start met a free end's target within the
// limits: the starts' q(T) lie near one guess (the fixed-base inverse kinematics of the target),
// and a target the free base's drift moves can need another branch of the arm's inverse
// kinematics, which none of them reaches within the limits. Each is the straight line to
// q(T) = guess + N(0, reach_start_scale^2) per joint, within the joint range, on its own random
// stream (after the random starts').
std::vector<Start> reachStarts(const PlanningProblem& p, const RefineOptions& o) {
  std::vector<Start> out;
  const BezierFormulation& f = p.formulation;
  if (!f.freeEnd() || o.reach_starts == 0 || refineConstraintCount(p, o) == 0) return out;
  constexpr std::uint64_t kReachStreams = std::uint64_t{1} << 32;
  for (int k = 1; k <= o.reach_starts; ++k) {
    std::mt19937_64 rng = makeStream(o.seed, kReachStreams + static_cast<std::uint64_t>(k));
    Eigen::VectorXd q_end = f.qf();
    for (int i = 0; i < q_end.size(); ++i)
      q_end[i] = std::clamp(q_end[i] + o.reach_start_scale * standardNormal(rng), p.limits.q_min[i], p.limits.q_max[i]);
    const BezierFormulation line = f.kind() == BezierFormulation::Kind::Paper
                                       ? BezierFormulation::paper(f.q0(), q_end, true)
                                       : BezierFormulation::general(f.q0(), q_end, f.degree(), true);
    out.push_back({"reach #" + std::to_string(k), line.straightLineDecision()});
  }
  return out;
}

// The refine objective and |h| of x by the reference integration (CVODE, the plan report's):
// Gamma by its error-controlled quadrature; the peak attitude (PeakAttitude, deg) over samples
// every kReferenceClearanceStep (1 ms: referenceClearanceTimes), where the refine's own is over
// the quadrature nodes only.
std::pair<double, double> referenceMeasure(const PlanningProblem& p, const RefineOptions& o, const Eigen::VectorXd& x) {
  PlanningProblem reference = p;
  reference.integrator = referenceIntegratorSettings();
  const CostTerms<double> t = evaluateCostTerms(reference, x.data());
  Eigen::VectorXd h(refineConstraintCount(p, o));
  if (h.size() > 0) constraints(p, o, t, h.data());
  if (!peakObjective(o)) return {t.objective(), h.norm()};
  double peak = 0;
  if (p.mode != BaseMode::Fixed) {
    const BezierTrajectory<double> traj(p.formulation.controlPoints(x.data()), p.T);
    const std::vector<double> times = referenceClearanceTimes(p.T);
    const BasePoseSolution s = integrateBasePose(p.model(), traj, p.mode, p.base_initial, reference.integrator, times);
    const Mat3<double> R0T = p.base_initial.attitude.normalized().toRotationMatrix().transpose();
    for (const BasePose<double>& pose : s.pose)
      peak = std::max(peak, logSO3<double>(Mat3<double>(R0T * pose.attitude.normalized().toRotationMatrix())).norm());
  }
  return {kDegPerRad * peak, h.norm()};
}

// The least objective difference the accuracy check compares relatively: what a base pose off by
// accuracy_tolerance (rad, m) all along [0, T] changes Gamma by at most (||M (e + d)|| - ||M e||
// <= max|M| |d|, with the joints' term likewise; with PeakAttitude, the tolerance in deg). Below
// it the relative test could never hold: a plan that keeps the base still has Gamma at round-off
// (6.5e-14 by CVODE, 1.1e-13 by the refine's discretization), and was doubled four times to 192
// steps and reported as not passed.
double objectiveFloor(const PlanningProblem& p, const RefineOptions& o) {
  if (peakObjective(o)) return kDegPerRad * o.accuracy_tolerance;
  const double joints = p.M2.size() > 0 ? p.gamma2_weight * p.M2.cwiseAbs().maxCoeff() : 0.0;
  return p.T * (p.gamma1_weight * p.M1.cwiseAbs().maxCoeff() + joints) * o.accuracy_tolerance;
}

// RefineOptions::accuracy_check: measure the best by the reference integration; while it
// disagrees with the refine's discretization, double the steps and panels and continue the
// solve from the best (a continuation: the limits are exact whatever the discretization, so only
// the integrated terms move). With a collision constraint the best is also measured at 1 ms;
// while a distance there is below the margin, the windows are doubled and the solve continues
// likewise. The paper formulation's projection (x fixed by dq = 0) is measured only: there is
// nothing to continue.
AccuracyCheck ensureAccuracy(const PlanningProblem& p, const FitnessSettings& fitness, const RefineOptions& o,
                             const LimitCertificates& certificates, const SearchBounds& box, RefinedCandidate& best,
                             int index, int count, const std::atomic<bool>* cancel = nullptr) {
  AccuracyCheck a;
  a.checked = true;
  PlanningProblem current = p;
  RefineOptions current_options = o;
  double near_miss_before = HUGE_VAL;
  for (;;) {
    if (cancel && cancel->load(std::memory_order_relaxed)) return a;  // the caller drops a and best
    a.steps = current.integrator.steps;
    a.panels = current.quadrature.panels;
    a.windows = limitWindowCount(current_options, current.formulation);
    a.objective_discrete = refineObjective(current, current_options, best.x);
    const auto [objective, h] = referenceMeasure(current, current_options, best.x);
    a.objective_reference = objective;
    a.constraint_norm_reference = h;
    // A closest approach within the limits that misses h = 0 by little may miss it by the
    // discretization alone: with more equalities than decision values (a target made by the arm's
    // own motion, in the paper formulation) no decision absorbs the discretization's error. It is
    // continued too, while each round at least halves its miss by the reference integration.
    const bool near_miss = !best.feasible && best.closest_approach && best.limit_violation == 0 &&
                           best.constraint_norm < kNearFeasible && h < 0.5 * near_miss_before;
    near_miss_before = h;
    const bool h_ok = best.feasible ? h <= o.accuracy_tolerance : !near_miss;
    const bool gamma_ok = std::abs(a.objective_discrete - objective) <=
                          o.accuracy_gamma_rtol * std::max(std::abs(objective), objectiveFloor(p, o));
    a.clearance_reference = referenceClearance(current, best.x).distance;
    // The clearance counts for every best; finer windows are tried for a feasible one only (an
    // infeasible best is reported as such, and more rows would not make it feasible).
    const bool clearance_ok = !(a.clearance_reference < current.collision_margin);
    a.passed = h_ok && gamma_ok && clearance_ok;
    const bool refine_integration = !(h_ok && gamma_ok), refine_windows = !clearance_ok && best.feasible;
    const long next_steps = (refine_integration ? 2L : 1L) * current.integrator.steps,
               next_panels = (refine_integration ? 2L : 1L) * current.quadrature.panels,
               next_windows = (refine_windows ? 2L : 1L) * a.windows;
    if (!(refine_integration || refine_windows) || a.rounds >= o.accuracy_rounds || !best.refined || fixedByEndPoint(p) ||
        next_steps > kMaxFixedSteps || next_panels > kMaxFixedSteps || next_windows > kMaxLimitWindows)
      return a;
    current.integrator.steps = static_cast<int>(next_steps);
    current.quadrature.panels = static_cast<int>(next_panels);
    current_options.limit_windows = static_cast<int>(next_windows);
    ++a.rounds;
    RefinedCandidate c = best;
    const int evaluations = c.evaluations;
    const std::string status = c.status;
    refineGeneral(current, current_options, certificates, box, index, count, c, cancel);
    c.evaluations += evaluations;
    c.status = status + ", then " + c.status + " at " + std::to_string(next_steps) + " steps";
    if (refine_windows) c.status += ", " + std::to_string(next_windows) + " windows";
    measure(current, fitness, current_options, certificates, c);
    if (best.feasible && !c.feasible) {
      // The continuation lost feasibility (SLSQP stalled on the finer discretization or rows). The
      // plan it started from misses h = 0 there by the discretizations' difference alone: a
      // Gauss-Newton projection (x moves by O(|h|)) is kept where it meets h = 0 within the exact
      // limits and path rows; else that plan stays, measured as it is. Without equalities there is
      // nothing to project (the limits are exact at any discretization): the plan stays.
      if (refineConstraintCount(current, current_options) == 0) return a;
      RefinedCandidate projected = best;
      projected.history = c.history;  // the continuation's evaluations happened
      projected.evaluations = 0;
      projectOntoConstraints(current, current_options, box, projected);
      const int projection_evaluations = projected.evaluations;
      measure(current, fitness, current_options, certificates, projected);
      if (!projected.feasible) return a;
      projected.evaluations = c.evaluations + projection_evaluations;
      projected.status = c.status + " (infeasible), then the plan before it PROJECTED at " + std::to_string(next_steps) + " steps";
      c = std::move(projected);
    }
    // A near miss continued is kept only where it came closer.
    if (near_miss && !c.feasible && !(referenceMeasure(current, current_options, c.x).second < h)) return a;
    best = std::move(c);
  }
}

}  // namespace

int refineConstraintCount(const PlanningProblem& p, const RefineOptions& o) {
  return (fixedByEndPoint(p) ? p.model().nq() : 0) + (o.constrain_base_attitude ? 3 : 0) +
         (o.constrain_base_position ? 3 : 0) + (o.constrain_end_effector_position ? 3 : 0) +
         (o.constrain_end_effector_attitude ? 3 : 0);
}

bool variablesSuit(const RefineOptions& o, const BezierFormulation& f, std::string* error) {
  if (o.variables == RefineOptions::Variables::Smooth && f.kind() != BezierFormulation::Kind::General) {
    if (error)
      *error = "refine.variables: smooth needs the general formulation (trajectory.formulation: general); the paper "
               "formulation's one control point per joint is its variable";
    return false;
  }
  return true;
}

bool RefineOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (candidates < 0) return fail("refine.candidates: must be >= 0");
  if (late_starts < 0) return fail("refine.late_starts: must be >= 0");
  if (random_starts < 0) return fail("refine.random_starts: must be >= 0");
  if (reach_starts < 0) return fail("refine.reach_starts: must be >= 0");
  if (!(reach_start_scale >= 0) || !std::isfinite(reach_start_scale))
    return fail("refine.reach_start_scale: must be finite and >= 0");
  if (!(random_start_scale >= 0) || !std::isfinite(random_start_scale))
    return fail("refine.random_start_scale: must be finite and >= 0");
  if (max_evaluations < 1) return fail("refine.max_evaluations: must be >= 1");
  if (exchange_rounds < 0) return fail("refine.exchange_rounds: must be >= 0");
  if (limit_windows < 0 || limit_windows > kMaxLimitWindows)
    return fail("refine.limit_windows: must be in [0, " + std::to_string(kMaxLimitWindows) + "] (0: automatic)");
  if (!(constraint_tolerance > 0) || !std::isfinite(constraint_tolerance))
    return fail("refine.constraint_tolerance: must be finite and > 0");
  if (!(xtol_rel >= 0) || !(ftol_rel >= 0) || !std::isfinite(xtol_rel) || !std::isfinite(ftol_rel))
    return fail("refine.xtol_rel/ftol_rel: must be finite and >= 0");
  if (!(limit_tightening >= 0 && limit_tightening < 0.5)) return fail("refine.limit_tightening: must be in [0, 0.5)");
  if (threads < 1) return fail("refine.threads: must be >= 1");
  if (!(accuracy_tolerance > 0) || !std::isfinite(accuracy_tolerance))
    return fail("refine.accuracy_tolerance: must be finite and > 0");
  if (!(accuracy_gamma_rtol > 0) || !std::isfinite(accuracy_gamma_rtol))
    return fail("refine.accuracy_gamma_rtol: must be finite and > 0");
  if (accuracy_rounds < 0 || accuracy_rounds > 10) return fail("refine.accuracy_rounds: must be in [0, 10]");
  return true;
}

int limitWindowCount(const RefineOptions& o, const BezierFormulation& f) {
  return o.limit_windows > 0 ? o.limit_windows : std::max(4, f.degree() / 2);
}

std::string objectiveName(RefineOptions::Objective o) {
  return o == RefineOptions::Objective::Cost ? "cost" : "peak_attitude";
}

RefineOptions::Objective objectiveFromName(const std::string& name) {
  if (name == "cost") return RefineOptions::Objective::Cost;
  if (name == "peak_attitude") return RefineOptions::Objective::PeakAttitude;
  throw std::invalid_argument("unknown refine objective '" + name + "' (cost, peak_attitude)");
}
std::string variablesName(RefineOptions::Variables v) {
  return v == RefineOptions::Variables::ControlPoints ? "control_points" : "smooth";
}
RefineOptions::Variables variablesFromName(const std::string& name) {
  if (name == "control_points") return RefineOptions::Variables::ControlPoints;
  if (name == "smooth") return RefineOptions::Variables::Smooth;
  throw std::invalid_argument("unknown refine variables '" + name + "' (control_points, smooth)");
}

Eigen::VectorXd refineConstraints(const PlanningProblem& p, const RefineOptions& o, const Eigen::VectorXd& x) {
  Eigen::VectorXd h(refineConstraintCount(p, o));
  if (h.size() > 0) constraints(p, o, evaluateCostTerms(p, x.data()), h.data());
  return h;
}

double refineObjective(const PlanningProblem& p, const RefineOptions& o, const Eigen::VectorXd& x) {
  if (!peakObjective(o)) return evaluateCostTerms(p, x.data()).objective();
  const CostTerms<double> t = evaluateCostTerms<double>(p, p.model(), x.data());
  std::vector<double> a(t.node_poses.size());
  nodeAttitudes(p, t, a.data());
  return a.empty() ? 0.0 : std::sqrt(*std::max_element(a.begin(), a.end()));
}

RefineFunctions evaluateRefineFunctions(const PlanningProblem& p, const RefineOptions& o, const Eigen::VectorXd& x,
                                        RefineDerivatives how) {
  if (x.size() != p.decisionSize())
    throw std::invalid_argument("evaluateRefineFunctions: x has " + std::to_string(x.size()) + " entries, expected " +
                                std::to_string(p.decisionSize()));
  const bool tangent = how == RefineDerivatives::Tangent || (how == RefineDerivatives::Automatic && costJacobiansAvailable(p));
  RefineFunctions f = nlpFunctions(p, o, *nlpCostFunction(p, o), tangent, x, true);
  checkFinite(f);
  return f;
}

Eigen::VectorXd fitDecision(const BezierFormulation& f, const std::function<double(double)>& s) {
  if (f.kind() == BezierFormulation::Kind::Paper) return f.straightLineDecision();
  const int m = f.degree(), per = m - 5, stride = f.pointsPerJoint(), n = f.joints(), samples = 8 * m;
  // Least squares over the interior points, one joint at a time (the basis is the same for each).
  Eigen::MatrixXd B(samples, per);
  Eigen::VectorXd pinned_s(samples), target_s(samples);  // in the normalized coordinate s
  double b[kMaxBezierDegree + 1];
  for (int k = 0; k < samples; ++k) {
    const double u = (k + 0.5) / samples;
    detail::bernsteinBasis(m, u, b);
    for (int j = 0; j < per; ++j) B(k, j) = b[3 + j];
    pinned_s[k] = b[m - 2] + b[m - 1] + b[m];  // pinned points: s = 0 at P0..P2, s = 1 at P_{m-2}..P_m
    target_s[k] = s(u);
  }
  const Eigen::VectorXd coeff = B.colPivHouseholderQr().solve(target_s - pinned_s);
  Eigen::VectorXd x(f.decisionSize());
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < per; ++j) x[i * stride + j] = f.q0()[i] + (f.qf()[i] - f.q0()[i]) * coeff[j];
    if (f.freeEnd()) x[i * stride + per] = f.qf()[i];  // the end at its guess
  }
  return x;
}

SearchBounds decisionBounds(const PlanningProblem& p, double half_width) {
  const int n = p.model().nq();
  const Eigen::VectorXd mid = p.formulation.straightLineDecision();
  SearchBounds b{mid.array() - half_width, mid.array() + half_width};
  const int per = p.formulation.decisionSize() / n;
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < per; ++k) {
      const int d = i * per + k;
      b.lower[d] = std::max(b.lower[d], p.limits.q_min[i]);
      b.upper[d] = std::min(b.upper[d], p.limits.q_max[i]);
    }
  if (std::isfinite(half_width)) b.validate();
  return b;
}

namespace {

// One batch of starts refined, ranked with the unrefined search points, its winner continued by
// the accuracy check (o.accuracy_check). The starts are numbered first_index.. of total (for the
// progress records).
struct Batch {
  std::vector<RefinedCandidate> refined;    // the batch's starts, in their order
  std::vector<RefinedCandidate> unrefined;  // the unrefined search points it was ranked with
  int w = -1;                               // the winner: refined[w], else unrefined[w - refined.size()]
  AccuracyCheck accuracy;                   // the winner's
  const RefinedCandidate& winner() const {
    const int n = static_cast<int>(refined.size());
    return w < n ? refined[w] : unrefined[w - n];
  }
};

// Whether x keeps every limit and path row, meets the equalities, and has an objective within
// objectiveFloor of 0. Every objective is >= 0 (Gamma's norms, the peak attitude), so no motion is
// lower by more than the floor: a global minimum to the accuracy the check compares. The objective
// first: it is one plain evaluation, and almost every start is far above.
bool atLowerBound(const PlanningProblem& p, const RefineOptions& o, const LimitCertificates& certificates,
                  const Eigen::VectorXd& x) {
  if (!(refineObjective(p, o, x) <= objectiveFloor(p, o))) return false;
  RefinedCandidate k;
  k.x = x;
  measureRefineTerms(p, o, certificates, k);
  return k.feasible;
}

Batch refineBatch(const PlanningProblem& problem, const FitnessSettings& fitness, const RefineOptions& o,
                  const LimitCertificates& certificates, const SearchBounds& box, const std::vector<Start>& starts,
                  int first_index, int total, const std::vector<RefinedCandidate>& unrefined) {
  const int count = static_cast<int>(starts.size());
  std::vector<RefinedCandidate> refined(count);
  const auto clamped = [&](const Eigen::VectorXd& x) {
    Eigen::VectorXd out = x;
    for (int d = 0; d < out.size(); ++d) out[d] = std::clamp(out[d], box.lower[d], box.upper[d]);
    return out;
  };
  // A start at the objective's lower bound (atLowerBound) is the batch's optimum: no start can
  // end below it by more than the accuracy check tells apart, so none is solved, that one
  // included. A plan that keeps the base still (q^f = q0, no target) has one, the straight line,
  // and SLSQP's steps off the paper norm's kink at 0 crawled: both starts of case2-general's
  // set-up with q^f = q0 ran into the 1000-evaluation cap, at Gamma 4e-15 and 2e-10, in 0.6 s.
  int at_bound = -1;
  if (!fixedByEndPoint(problem))
    for (int i = 0; i < count && at_bound < 0; ++i)
      if (atLowerBound(problem, o, certificates, clamped(starts[i].x))) at_bound = i;
  // The winner: the least key, the first of equals, over the refined starts, then the unrefined.
  const auto candidateAt = [&](int k) -> const RefinedCandidate& { return k < count ? refined[k] : unrefined[k - count]; };
  const auto winnerIndex = [&] {
    int w = 0;
    for (int k = 1; k < count + static_cast<int>(unrefined.size()); ++k)
      if (candidateKey(candidateAt(k)) < candidateKey(candidateAt(w))) w = k;
    return w;
  };
  // The starts run in parallel. A thread with no start left, while others still run, continues
  // the best start finished so far through the accuracy check (speculatively: it is the winner's
  // continuation only if that start wins); once every start is in, the continuations of the
  // others are cancelled. The winner's continuation is the same computation from the same
  // candidate whichever thread ran it and whenever, so the plan does not depend on the threads.
  struct Continuation {
    RefinedCandidate candidate;
    AccuracyCheck check;
    std::exception_ptr error;
    std::atomic<bool> cancel{false};
  };
  std::vector<std::unique_ptr<Continuation>> continuation(count);  // the slots: guarded by `mutex`
  std::vector<std::exception_ptr> failed(count);
  std::vector<char> finished(count, 0);
  int finished_count = 0;
  bool any_failed = false;
  std::atomic<int> next_start{0};
  std::mutex mutex;
  std::condition_variable changed;
  const bool speculate = o.accuracy_check && !fixedByEndPoint(problem);
  const int threads = std::min(o.threads, count);
  ThreadPool pool(threads);
  pool.parallelFor(threads, [&](int, int) {
    for (int i; (i = next_start.fetch_add(1)) < count;) {
      try {
        const auto t0 = Clock::now();
        RefinedCandidate c;
        c.label = starts[i].label;
        c.start = c.x = starts[i].x;
        c.x = clamped(c.x);
        c.refined = at_bound < 0 || i == at_bound;
        if (at_bound >= 0)
          c.status = i == at_bound ? "AT_LOWER_BOUND" : "NOT_SOLVED (" + starts[at_bound].label + " is at the lower bound)";
        else if (fixedByEndPoint(problem))
          projectOntoConstraints(problem, o, box, c);
        else
          refineGeneral(problem, o, certificates, box, first_index + i, total, c);
        measure(problem, fitness, o, certificates, c);
        c.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
        refined[i] = std::move(c);
      } catch (...) {
        failed[i] = std::current_exception();
      }
      const std::lock_guard<std::mutex> lock(mutex);
      finished[i] = 1;
      any_failed = any_failed || failed[i];
      // A failed start ends the refine (its error is rethrown): every continuation is cancelled.
      if (++finished_count == count || any_failed) {
        const int w = any_failed ? -1 : winnerIndex();
        for (int k = 0; k < count; ++k)
          if (continuation[k] && k != w) continuation[k]->cancel = true;
      }
      changed.notify_all();
    }
    if (!speculate) return;
    std::unique_lock<std::mutex> lock(mutex);
    while (!any_failed) {
      int pick = -1;
      if (finished_count == count) {
        // Every start is in: the first thread here continues the winner, unless that is running
        // or done already (or the winner is an unrefined search point: continued after the pool).
        pick = winnerIndex();
        if (pick >= count || continuation[pick]) break;
      } else {
        for (int k = 0; k < count; ++k)
          if (finished[k] && (pick < 0 || candidateKey(refined[k]) < candidateKey(refined[pick]))) pick = k;
        if (pick < 0 || continuation[pick]) {
          changed.wait(lock);
          continue;
        }
      }
      continuation[pick] = std::make_unique<Continuation>();
      Continuation& cont = *continuation[pick];
      cont.candidate = refined[pick];
      lock.unlock();
      try {
        cont.check = ensureAccuracy(problem, fitness, o, certificates, box, cont.candidate, first_index + pick, total,
                                    &cont.cancel);
      } catch (...) {
        cont.error = std::current_exception();
      }
      lock.lock();
    }
  });
  for (const std::exception_ptr& e : failed)
    if (e) std::rethrow_exception(e);  // the lowest failing start's, as ThreadPool does
  Batch b;
  b.w = winnerIndex();
  b.refined = std::move(refined);
  b.unrefined = unrefined;
  if (o.accuracy_check) {
    RefinedCandidate& winner = b.w < count ? b.refined[b.w] : b.unrefined[b.w - count];
    if (b.w < count && continuation[b.w]) {
      if (continuation[b.w]->error) std::rethrow_exception(continuation[b.w]->error);
      b.accuracy = continuation[b.w]->check;
      winner = std::move(continuation[b.w]->candidate);
    } else {
      // continues the winner in place (an unrefined search point is measured only)
      b.accuracy =
          ensureAccuracy(problem, fitness, o, certificates, box, winner, first_index + std::min(b.w, count - 1), total);
    }
  }
  return b;
}

}  // namespace

RefineResult refineCandidates(const PlanningProblem& problem, const FitnessSettings& fitness,
                              const std::vector<Eigen::VectorXd>& search_starts, const RefineOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  problem.validate();
  if (!isFixedStep(problem.integrator.kind))
    throw std::invalid_argument("refine: needs a fixed-step integrator (gradients by automatic differentiation)");
  for (const auto& s : search_starts)
    if (s.size() != problem.decisionSize())
      throw std::invalid_argument("refine: a start has " + std::to_string(s.size()) + " entries, expected " +
                                  std::to_string(problem.decisionSize()));
  if ((o.constrain_end_effector_position || o.constrain_end_effector_attitude) && !problem.ee_desired)
    throw std::invalid_argument("refine: an end-effector constraint needs problem.ee_desired");
  if ((o.constrain_base_position || o.constrain_base_attitude) && !problem.base_desired)
    throw std::invalid_argument("refine: a base-pose constraint needs problem.base_desired");
  if (!variablesSuit(o, problem.formulation, &why)) throw std::invalid_argument(why);
  const std::vector<Start> starts = structuredStarts(problem, o, search_starts);
  if (starts.empty()) throw std::invalid_argument("refine: no start point");
  // The solver's box. General formulation: none. The limits are constraints on the curve's exact
  // extrema, control points may leave the joint range while the curve stays inside it, and a box
  // on them (the joint range widened by its span each side, before) clipped SLSQP's first,
  // identity-Hessian steps and steered it to worse optima (case2-general: 14.3256 against
  // 14.2829 without). Paper formulation: x = q(T) within the joint range.
  const int nx = problem.decisionSize();
  const SearchBounds box = paperFormulation(problem)
                               ? decisionBounds(problem, std::numeric_limits<double>::infinity())
                               : SearchBounds{Eigen::VectorXd::Constant(nx, -HUGE_VAL), Eigen::VectorXd::Constant(nx, HUGE_VAL)};
  RefineResult res;
  res.equality_constraints = refineConstraintCount(problem, o);
  const LimitCertificates certificates(problem);
  std::vector<RefinedCandidate> unrefined;
  for (size_t k = 0; k < search_starts.size() && static_cast<int>(k) < std::max(o.candidates, 1); ++k) {
    RefinedCandidate c;
    c.label = "search #" + std::to_string(k + 1) + " (unrefined)";
    c.start = c.x = search_starts[k];
    c.status = "UNREFINED";
    measure(problem, fitness, o, certificates, c);
    unrefined.push_back(c);
  }
  const int first_count = static_cast<int>(starts.size());
  Batch first = refineBatch(problem, fitness, o, certificates, box, starts, 0, first_count, unrefined);
  // Where no start met a free end's target within the limits (no winner is feasible): the reach
  // starts (reachStarts), so that "not reached" stands on them too. The first batch's winner stays the plan unless one of them beats it.
  const std::vector<Start> reach = first.winner().feasible ? std::vector<Start>{} : reachStarts(problem, o);
  Batch second;
  if (!reach.empty())
    second = refineBatch(problem, fitness, o, certificates, box, reach, first_count,
                         first_count + static_cast<int>(reach.size()), {});
  const bool second_wins = !second.refined.empty() && candidateKey(second.winner()) < candidateKey(first.winner());
  const int count = first_count + static_cast<int>(second.refined.size());  // refined starts in res.all
  // res.all: the first batch's starts, the reach starts, then the unrefined search points.
  const int w = second_wins ? first_count + second.w : (first.w < first_count ? first.w : count + first.w - first_count);
  res.accuracy = second_wins ? second.accuracy : first.accuracy;
  res.all = std::move(first.refined);
  res.all.insert(res.all.end(), std::make_move_iterator(second.refined.begin()),
                 std::make_move_iterator(second.refined.end()));
  res.all.insert(res.all.end(), first.unrefined.begin(), first.unrefined.end());
  const auto winner = res.all.begin() + w;
  res.best = *winner;
  res.certificate = certificates.certificate();
  const RefinedCandidate& b = res.best;
  // Reached: h = 0 in the refine's discretization and, when checked, by the reference integration.
  const bool reference_ok = !o.accuracy_check || res.accuracy.constraint_norm_reference <= o.accuracy_tolerance;
  res.reached = b.feasible && reference_ok;
  if (!search_starts.empty()) {
    const RefinedCandidate& sb = res.all[count];  // the unrefined search best
    res.improved_on_search =
        b.refined && (b.feasible > sb.feasible ||
                      (b.feasible == sb.feasible && (b.feasible ? b.objective < sb.objective
                                                                : b.constraint_norm < sb.constraint_norm)));
  }
  if (res.equality_constraints == 0)
    res.verdict = b.feasible ? "within the limits" : "limits not respected";
  else
    res.verdict = res.reached ? "reached"
                  : b.feasible  ? "not reached by the reference integration (met in the refine's discretization only)"
                  : b.limit_violation == 0                     ? "not reached within the limits"
                  : b.constraint_norm <= o.constraint_tolerance ? "met, limits not respected"
                                                                : "not reached";
  return res;
}

PlanResult plan(const PlanningProblem& p, const PlanOptions& o) { return plan(p, p, o); }

PlanResult plan(const PlanningProblem& p, const PlanningProblem& rp, const PlanOptions& o) {
  if (rp.formulation.decisionSize() != p.formulation.decisionSize() || rp.model().nq() != p.model().nq())
    throw std::invalid_argument("plan: the refine problem must have the search problem's joints and decision vector");
  p.validate();
  PlanResult out;
  const SearchBounds box = decisionBounds(p, o.search_half_width);
  const Objective f = [&](const double* x, int) {
    const Fitness v = evaluateFitness(p, o.fitness, x);
    // The decision is finite (within the search box), so a non-finite fitness is an overflow of
    // the weights (a w_ee_position of 1e308): said here, naming the values, not later by the
    // output that cannot hold them.
    if (!std::isfinite(v.objective) || !std::isfinite(v.violation)) {
      char values[120];
      std::snprintf(values, sizeof values, "objective %.6g, violation %.6g", v.objective, v.violation);
      throw RefineNonFiniteError(std::string("search: the fitness of a candidate is not finite: ") + values);
    }
    return Score{v.objective, v.violation};
  };
  const Eigen::VectorXd line = p.formulation.straightLineDecision();
  const auto t0 = Clock::now();
  out.search = o.search.run(f, box, o.seed_straight_line ? std::vector<Eigen::VectorXd>{line} : std::vector<Eigen::VectorXd>{});
  const auto t1 = Clock::now();
  out.search_seconds = std::chrono::duration<double>(t1 - t0).count();
  out.x = out.search.best.x;
  if (o.refine.enabled) {
    std::vector<Eigen::VectorXd> starts;
    for (const auto& c : out.search.top) starts.push_back(c.x);
    if (starts.empty()) starts.push_back(out.search.best.x);
    out.refine = refineCandidates(rp, o.fitness, starts, o.refine);
    out.x = out.refine.best.x;
    out.refine_seconds = std::chrono::duration<double>(Clock::now() - t1).count();
  }
  return out;
}

}  // namespace aerom
