// aerom/refine.hpp: polish search candidates with Ceres, and the planner (search -> refine).
//
// Refinement solves, for each start x0 (the search's best distinct candidates, plus the straight
// line), the bound-constrained least-squares problem (ceres::Problem, Levenberg-Marquardt, dense QR)
//     min_x  sum_k || sqrt(g w_k) M e(t_k) ||^2 + rho/2 || h(x) + lambda/rho ||^2 + w_lim/2 sum_j viol_j(x)^2
//     s.t.   q_min <= P(x) <= q_max (control points: the convex hull keeps q(t) inside),
// i.e. Gamma_1 and Gamma_2 in the *squared* norm (Gauss-Legendre nodes t_k, weights w_k, term
// weight g), the smooth form the refine step uses: the paper norm is not differentiable at zero
// deviation, and the squared form gives Gauss-Newton its natural residual vectors e(t_k);
// h(x) are the equality constraints (dq of Eq. 18 in the paper formulation; the
// final base attitude, and optionally position, when the case constrains them); viol_j are the
// hull terms max(0, |c_j| - limit) of the velocity and acceleration limits over the control points
// of q' and q'' (a smooth squared exterior penalty), with the limits shrunk by limit_margin so a
// converged penalty solution respects the true ones. The multipliers lambda follow the augmented
// Lagrangian update lambda <- lambda + rho h(x) between Ceres solves, rho grows when ||h|| does
// not fall by 4x, until ||h|| <= constraint_tolerance or outer_iterations run out. If it stalls, a
// feasibility phase (h and the limit terms, the objective scaled by 1e-4 as a tie-breaker) walks
// the constraint down with Levenberg-Marquardt's trust region before the projection. Jacobians: automatic differentiation through the
// fixed-step integrator (ceres::DynamicAutoDiffCostFunction).
// After the last solve a minimum-norm Gauss-Newton projection puts h(x) at rounding level. The
// unrefined starts compete with the refined ones, and the best is kept in this order: h satisfied
// first, then within the limits, then the lowest objective in the problem's own norm (e.g. the
// paper norm) if feasible, else the smallest ||h||. So refinement never returns worse than the
// search found, and an unreachable target is reported as the best reached within the limits.
#pragma once

#include <string>
#include <vector>

#include "aerom/cost.hpp"
#include "aerom/search.hpp"

namespace aerom {

struct RefineOptions {
  bool enabled = true;
  int candidates = 3;              // how many search candidates to polish (plus the straight line)
  int max_iterations = 50;         // Ceres iterations per solve
  int outer_iterations = 10;       // augmented Lagrangian updates
  double rho0 = 1e4;               // initial penalty on h (h in rad or m)
  double rho_growth = 10.0;
  double constraint_tolerance = 1e-14;  // ||h|| (rad, m) accepted as satisfied
  double limit_weight = 1e8;       // w_lim, on violations in rad/s and rad/s^2
  double limit_margin = 1e-3;      // refine against limits * (1 - margin)
  double function_tolerance = 1e-14, gradient_tolerance = 1e-14, parameter_tolerance = 1e-14;
  bool constrain_base_attitude = false;   // h includes log(R_des^T R(T))
  bool constrain_base_position = false;   // h includes p(T) - p_des
};

struct RefinedCandidate {
  Eigen::VectorXd start, x;
  double initial_cost = 0, final_cost = 0;  // Ceres cost (1/2 sum r^2) of the first and last solve
  int iterations = 0;                       // Ceres iterations, all outer steps
  int outer_iterations = 0;
  std::string termination;                  // Ceres termination type of the last solve
  double constraint_norm = 0;               // ||h(x)||
  double objective = 0;                     // Gamma in the problem's norm
  double violation = 0;                     // as the search's fitness measures it
  double limit_violation = 0;               // violation of the true limits by the exact extrema, summed
};

struct RefineResult {
  RefinedCandidate best;
  std::vector<RefinedCandidate> all;
};

/// `problem` gives the objective, norm and limits; `fitness` measures violation for the choice of
/// the best; `starts` are decision vectors.
RefineResult refineCandidates(const PlanningProblem& problem, const FitnessSettings& fitness,
                              const std::vector<Eigen::VectorXd>& starts, const RefineOptions& options);

/// Box of the decision vector: limits on control points intersected with a box of half-width
/// `half_width` (rad) around the straight-line decision.
SearchBounds decisionBounds(const PlanningProblem& problem, double half_width);

struct PlanOptions {
  enum class Algorithm { Hpso, Pso, Ga } algorithm = Algorithm::Hpso;
  HpsoOptions hpso;
  PsoOptions pso;
  GaOptions ga;
  FitnessSettings fitness;
  double search_half_width = 0.5;   // rad around the straight line
  bool seed_straight_line = true;   // put the straight line into the initial swarm
  RefineOptions refine;
  PlanningProblem* refine_problem = nullptr;  // optional finer problem for refine (default: search's)
};

struct PlanResult {
  SearchResult search;
  RefineResult refine;
  Eigen::VectorXd x;                 // the final decision vector
  double search_seconds = 0, refine_seconds = 0;
};

PlanResult plan(const PlanningProblem& search_problem, const PlanOptions& options);

}  // namespace aerom
