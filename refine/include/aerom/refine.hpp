// aerom/refine.hpp: refine search candidates into plans, and the planner (search -> refine).
//
// General formulation (x = the interior control points, bezier.hpp): the constrained NLP
//     min_x  f(x)
//     s.t.   h(x) = 0          final base attitude log(R_des^T R(T)) (rad) and/or position
//                              p(T) - p_des (m), when the case constrains them (Eq. 17); the
//                              end-effector pose at T in the inertial frame, position
//                              p_e(T) - p_e,des (m) and/or attitude log(R_e,des^T R_e(T)) (rad)
//                              (Eq. 16, 19), with the base pose at T from the integration
//            g_w(x) <= 0       Eq. (19) at the exact extrema: per joint, derivative (q, qdot, qddot)
//                              and window [a, b] of u, the exact max over the window of
//                              q_i^(d)(u; x) - upper limit and of lower limit - q_i^(d)(u; x)
//            g_tau(x) <= 0     motor torques (limits.torque_max, when given): per joint and window,
//                              the max over the window of +-tau_i(t; x) - torque_max_i, tau the
//                              free-floating inverse dynamics (cost/dynamics.hpp), at its extremum
//                              (samples polished by Brent) with the gradient there (Danskin)
// solved by NLopt's SLSQP (sequential least squares QP, Kraft 1988: equality and inequality
// constraints handled exactly in each QP; docs/refine.md says why SLSQP). f is one of
//   Objective::Cost          Gamma = g1 Gamma_1 + g2 Gamma_2 in the problem's own norm (Eq. 21-23)
//   Objective::PeakAttitude  the peak base attitude deviation from the initial attitude over the
//                            quadrature nodes, as an epigraph: min s s.t. |phi(t_k)|_deg^2 <= s,
//                            phi(t_k) = log(R(0)^T R(t_k)); the report gives sqrt(s) in deg
// Exact limits (local reduction of the semi-infinite constraint, docs/refine.md): q^(d)(u) is
// linear in x at fixed u, so g_w is the linear function w(u*) . x + c(u*) - bound at the window's
// maximizer u* (bernsteinMax: certified), with gradient w(u*) (Danskin); u* follows the iterate,
// so one solve meets the exact extrema, with no sample grid, exchange rounds or margins. The
// bounds are the limits shrunk by limit_tightening (relative), which absorbs SLSQP's constraint
// tolerance, so the true limits hold at the exact extrema (checked after every solve). Position
// limits are constrained for the joints whose start comes within 25 % of the range of one; a
// solve that crosses another joint's position limit adds that curve and solves again.
// Gradients: exact. On Magnus6 (the planner's default) by tangent propagation through the
// discrete method (cost.hpp, evaluateCostJacobians); on the other fixed-step methods by
// forward-mode Jets over x (ceres::DynamicAutoDiffCostFunction, stride 4); the linear rows with
// their constant Jacobian. Never finite differences.
// Equalities: SLSQP may stop on its tolerances slightly off h = 0; a Gauss-Newton projection
// (minimum-norm steps) then lands on h = 0 if that keeps the exact limits.
// Unreachable equalities: when |h| > constraint_tolerance after that, a second solve
// minimizes |h|_deg^2 within the exact limits; the candidate then carries the closest approach.
// Limits not met: a start that ends over the limits or path rows is solved for its least excess,
// min e with the velocity, acceleration and torque limits raised to (1 + e) times themselves (the
// joint ranges and the collision margin kept), and from a motion within them (e = 0) for its
// objective again (RefineOptions::least_excess). Where the certificates give each limit a least
// factor, both solves start from those raised limits: e is then the excess beyond them.
// Paper formulation (x = P_{i,5}) with q^f: dq = 0 fixes every variable, so refine is a
// Gauss-Newton projection onto dq = 0 (Ceres autodiff Jacobian): a least-squares polish. With a
// free end (an end-effector target instead of q^f) x = q(T) is free and SLSQP solves the NLP
// above over it.
//
// Accuracy: the refine's discretization (Magnus6 at problem.integrator.steps, the quadrature
// panels) is checked against the reference integration (CVODE, rtol 1e-12) on the best candidate;
// where they disagree the discretization is doubled and the solve continues from there
// (RefineOptions::accuracy_check, AccuracyCheck). "reached" is decided by the reference.
// Multi-start: the search's top candidates, the straight line, the straight line with its motion
// postponed ("late" starts: hold at q0, then move) and seeded random perturbations of it, refined
// in parallel. Each start is independent and its result is stored by start index, so any thread
// count gives bit-identical results. The unrefined search candidates compete as well. The best:
// equalities met and exact limits respected first, then the lowest objective; among the others,
// within the limits first, then the smallest |h|, then the least geometric_excess and
// limit_excess_factor.
//
// Ownership: the problem is read by const reference for the duration of the call (it shares its
// model, std::shared_ptr<const RobotModel>).
#pragma once

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "aerom/cost.hpp"
#include "aerom/search.hpp"

namespace aerom {

/// A candidate whose cost, objective, constraint or search fitness is not finite although its
/// inputs are (values too large for doubles: a cost or penalty weight of 1e308). what() names the
/// stage, the candidate where there is one, and the values; the planning layer adds the case file.
class RefineNonFiniteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One progress report from a refine worker (called from worker threads: the callback must be
/// thread-safe).
struct RefineProgress {
  int candidate = 0, candidates = 0;  // 0-based index and count of the refined starts
  std::string phase;                  // "solve" | "closest approach" | "projection"
  int evaluation = 0;                 // NLP evaluations so far in this candidate (1-based)
  double objective = 0;               // the refine objective at the evaluated point (Cost: Gamma;
                                      // PeakAttitude: deg), in every phase
  double constraint_violation = 0;    // max(|h|, largest limit-constraint excess), rad or m or rad/s...
};

struct RefineOptions {
  enum class Objective { Cost, PeakAttitude };
  // The variables SLSQP is given for the general formulation's decision (docs/refine.md, "Smooth
  // variables"): the control points themselves (ControlPoints), or coordinates in which a unit
  // step is a unit of acceleration energy, per joint, x = T z (Smooth: refine/src/
  // smooth_variables.hpp). The same NLP and the same minima; SLSQP's first quasi-Newton model, the
  // identity in its variables, and so its path and the minimum it ends in, differ. Smooth with the
  // paper formulation (one variable per joint, in a box) is refused (variablesSuit).
  enum class Variables { ControlPoints, Smooth };
  bool enabled = true;
  Objective objective = Objective::Cost;
  Variables variables = Variables::ControlPoints;
  int candidates = 3;                  // search candidates refined (best first)
  bool straight_line = true;           // refine the straight line too
  int late_starts = 2;                 // postponed straight lines: motion starts at u = k/(late+1)
  int random_starts = 2;               // straight line + N(0, random_start_scale^2) on each interior point
  double random_start_scale = 0.2;     // rad
  // Where no start meets the target of a free end (q(T) decided: an end-effector target) within the
  // limits, this many more: straight lines to q(T) = its guess + N(0, reach_start_scale^2) per
  // joint, within the joint range, seeded by `seed`; "not reached" then stands on them too
  // (docs/refine.md, "Multi-start").
  int reach_starts = 8;
  double reach_start_scale = 0.5;      // rad
  // Starts the caller gives (an earlier plan's trajectory, another planner's), each a decision
  // vector of the problem's formulation, refined after the others under its own label.
  struct GivenStart {
    std::string label;
    Eigen::VectorXd x;
  };
  std::vector<GivenStart> given_starts;
  std::uint64_t seed = 1;              // random starts
  int max_evaluations = 1000;          // SLSQP evaluations per solve (a cap: solves end on ftol/xtol)
  int exchange_rounds = 8;             // re-solves after the first (a position limit crossed, a stop
                                       // at an infeasible iterate)
  // A start that ends over the limits or path rows is solved again for its least excess: min e
  // with the velocity, acceleration and torque limits raised to (1 + e) times themselves (the
  // joint ranges and the collision margin kept); from a motion within them (e = 0) the objective
  // is minimized again. Over them, the plan is then the least over (RefinedCandidate::
  // limit_excess_factor; docs/refine.md). Where the case certifies that every motion exceeds some
  // limits, the objective is minimized with each of them raised to its certified factor, the
  // others kept, and the least-excess solve minimizes the excess beyond those factors
  // (RefinedCandidate::least_possible_excess, excess_beyond_certified).
  bool least_excess = true;
  // Windows of u per limited curve (the exact maximum over each is one constraint per side);
  // 0: max(4, degree / 2), about one local maximum of qdot per window (docs/refine.md).
  int limit_windows = 0;
  double constraint_tolerance = 1e-11; // |h| (rad, m) accepted as met
  double xtol_rel = 1e-10;             // SLSQP stopping tolerances
  double ftol_rel = 1e-12;
  double limit_tightening = 1e-7;      // the constraints use limit * (1 - this)
  int threads = 1;                     // starts refined in parallel
  bool constrain_base_attitude = false;  // h includes log(R_des^T R(T))
  bool constrain_base_position = false;  // h includes p(T) - p_des
  bool constrain_end_effector_position = false;  // h includes p_e(T) - p_e,des (m), problem.ee_desired
  bool constrain_end_effector_attitude = false;  // h includes log(R_e,des^T R_e(T)) (rad)
  // The accuracy check (docs/refine.md): the best candidate is measured by the reference
  // integration (referenceIntegratorSettings: CVODE Adams, rtol 1e-12). Where its |h| exceeds
  // accuracy_tolerance (a candidate that met h = 0 in the refine's discretization) or its objective
  // differs from the refine's by more than accuracy_gamma_rtol relative (Gamma; with PeakAttitude
  // the peak at 1 ms samples against the one over the nodes; relative to at least what a pose off
  // by accuracy_tolerance all along [0, T] makes of it, T (g1 max|M1| + g2 max|M2|)
  // accuracy_tolerance, so that an objective at round-off compares), the integrator steps and
  // the quadrature panels are doubled and the solve continues from that candidate, at most
  // accuracy_rounds times. "reached" needs the reference |h| within accuracy_tolerance.
  // With a collision constraint, a feasible best is also checked at 1 ms (referenceClearance):
  // where a distance falls below the margin between the windows' minima (the solve's rows hold
  // one minimum per window and pair group), the windows are doubled and the solve continues, in
  // the same rounds.
  bool accuracy_check = true;
  double accuracy_tolerance = 1e-10;   // rad, m: 5.7e-9 deg
  double accuracy_gamma_rtol = 1e-4;
  int accuracy_rounds = 4;
  std::function<void(const RefineProgress&)> progress;  // optional, thread-safe

  /// Ceres-style: false with a reason naming the field when an option is out of range.
  bool IsValid(std::string* error) const;
};

/// The most windows a solve uses (refine.limit_windows, and the accuracy check's doublings).
constexpr int kMaxLimitWindows = 1000;

/// The windows per limited curve that a solve uses: options.limit_windows, or max(4, degree / 2)
/// for 0 (automatic). The limit rows are at most 2 x windows x 3 x joints (two sides, q, qdot and
/// qddot of every joint).
int limitWindowCount(const RefineOptions& options, const BezierFormulation& formulation);

std::string objectiveName(RefineOptions::Objective o);  // "cost" | "peak_attitude"
RefineOptions::Objective objectiveFromName(const std::string& name);
std::string variablesName(RefineOptions::Variables v);  // "control_points" | "smooth"
RefineOptions::Variables variablesFromName(const std::string& name);
/// What RefineOptions::IsValid cannot see: whether the options suit the formulation (Smooth needs
/// the general one). False with a reason naming the case-file field; refineCandidates throws it,
/// and the case parser reports it.
bool variablesSuit(const RefineOptions& options, const BezierFormulation& formulation, std::string* error);

/// An actuator limit's excess factor e within this of its certified least one F (relative to the
/// limit raised by it: e <= F + this (1 + F)) is F itself (RefinedCandidate::least_possible_excess):
/// no motion is over by less, and the objective decides among such candidates. Above the
/// least-excess solve's tolerance on e (1e-6 relative), so that its starts ending there count.
constexpr double kCertifiedExcessRtol = 1e-6;

struct RefinedCandidate {
  std::string label;                   // "search #1", "straight line", "late u=0.33", "random #1"
  Eigen::VectorXd start, x;
  bool refined = false;                // false: the start itself, measured (it competes too)
  std::string status;                  // NLopt status of the last solve ("XTOL_REACHED", ...), or
                                       // "CYCLING" (stopped by the refine: docs/refine.md, "Solver")
  int evaluations = 0;                 // NLP evaluations (all solves)
  int solves = 0;                      // SLSQP runs (exchange rounds and closest approach included)
  int limit_rows = 0;                  // limit constraints (window maxima, two sides) at the end
  bool closest_approach = false;       // the equalities could not be met: |h| minimized instead
  double constraint_norm = 0;          // |h(x)|
  double objective = 0;                // the refine objective (Cost: Gamma; PeakAttitude: deg)
  double gamma = 0;                    // Gamma in the problem's norm
  int steps = 0, panels = 0;           // the discretization objective and gamma are measured in
                                       // (the refine's; finer for a candidate the accuracy check
                                       // continued, so candidates compare only at equal steps)
  double violation = 0;                // the search fitness' violation of x
  double limit_violation = 0;          // exact extrema over the true limits, summed, plus the torque
                                       // peaks over torque_max (N m) (0 = respected)
  // Candidates over the limits rank by these (limit_violation adds rad, rad/s, rad/s^2, N m, m):
  double geometric_excess = 0;         // the largest position excess relative to the joint's range
                                       // and collision shortfall relative to the margin; 0: they hold
  double limit_excess_factor = 0;      // the least e by which the velocity, acceleration and torque
                                       // limits would have to be raised, to (1 + e) times
                                       // themselves, for x to keep them; 0: they hold
  double excess_beyond_certified = 0;  // the largest actuator excess factor beyond the limit's
                                       // certified one (e - e_i, relative to the limit): how far
                                       // the motion is over where some motion is not;
                                       // limit_excess_factor where nothing is certified
  bool least_possible_excess = false;  // over the actuator limits (not the geometry) only where
                                       // every motion is, by no more: each limit within its own
                                       // certified factor (the joint's degree check, its torque at
                                       // rest over the limit; 0 where none), to kCertifiedExcessRtol
  bool feasible = false;               // |h| <= constraint_tolerance and limit_violation == 0
  double seconds = 0;
  std::vector<RefineProgress> history; // one record per objective evaluation, in order (the
                                       // projection's per Gauss-Newton iterate)
};

/// The best candidate measured by the reference integration, and the discretization it was
/// solved at in the end (RefineOptions::accuracy_check).
struct AccuracyCheck {
  bool checked = false;               // false: accuracy_check off, or the refine disabled
  bool passed = false;                // |h| (a reached candidate) and Gamma within the tolerances,
                                      // and the clearance at least the margin (with collisions)
  int rounds = 0;                     // doublings of the discretization (each a continued solve)
  int steps = 0, panels = 0;          // the refine discretization of the final solve
  double objective_discrete = 0;      // the refine objective in that discretization: Gamma, or
                                      // (PeakAttitude) the peak attitude over its nodes, deg
  double objective_reference = 0;     // the same by the reference integration: Gamma by CVODE
                                      // quadrature, or the peak attitude at 1 ms samples, deg
  double constraint_norm_reference = 0;  // |h| by the reference integration
  int windows = 0;                    // the limit, torque and collision windows of the final solve
  // With a collision constraint: the smallest distance at 1 ms with the reference base pose
  // (referenceClearance, m); +inf without one.
  double clearance_reference = std::numeric_limits<double>::infinity();
};

/// What the certificates say of a problem's limits (docs/refine.md): whether no motion of the
/// formulation keeps them (a T shorter than any rest-to-rest motion needs, or than the paper
/// formulation's one motion to q^f, the quintic, needs; a torque peak of that quintic over its
/// limit; a joint whose velocity and acceleration limits no curve of the degree keeps, by a linear
/// program; a torque at rest at a pinned end over its limit: the case warns of each), and per joint
/// the least factor e every motion exceeds its velocity and acceleration limits (together) and its
/// torque limit by, to (1 + e) times them (0 where nothing is certified; empty where the limits are
/// not unattainable). With the quintic the problem's one motion, its own factors.
struct LimitCertificate {
  bool unattainable = false;
  std::vector<double> velocity_acceleration_excess, torque_excess;
};

struct RefineResult {
  RefinedCandidate best;
  AccuracyCheck accuracy;
  LimitCertificate certificate;
  std::vector<RefinedCandidate> all;   // refined starts, then the unrefined ones
  bool reached = false;                // best.feasible
  int equality_constraints = 0;
  // The best is a refined candidate that beats the search's best (measured the same way):
  // feasible where the search's is not, or equally feasible with a lower objective (feasible)
  // or a smaller |h| (infeasible).
  bool improved_on_search = false;
  // "reached" | "not reached within the limits" | "met, limits not respected" (h = 0 in the
  // refine's discretization, a limit or path row exceeded) | "not reached" (with equalities), or
  // "within the limits" | "limits not respected" (without).
  std::string verdict;
};

/// `problem` gives the objective, norm and limits; `fitness` the search violation that is reported;
/// `search_starts` are decision vectors (labelled "search #k"); the structured starts are added here.
RefineResult refineCandidates(const PlanningProblem& problem, const FitnessSettings& fitness,
                              const std::vector<Eigen::VectorXd>& search_starts, const RefineOptions& options);

/// Box of the decision vector: limits on control points intersected with a box of half-width
/// `half_width` (rad) around the straight-line decision. With an infinite half-width (the
/// refine's box) a continuous joint's entries stay infinite; otherwise the box is validated
/// (finite, lower < upper: what a search needs).
SearchBounds decisionBounds(const PlanningProblem& problem, double half_width);

/// How many equality constraints h(x) the refine imposes (the size of refineConstraints).
int refineConstraintCount(const PlanningProblem& problem, const RefineOptions& options);
/// The equality constraints h(x) of the refine (empty when there are none): dq in the paper
/// formulation, then the final base attitude and position when constrained.
Eigen::VectorXd refineConstraints(const PlanningProblem& problem, const RefineOptions& options,
                                  const Eigen::VectorXd& x);

/// The refine objective of x in double (Cost: Gamma; PeakAttitude: peak over nodes, deg).
double refineObjective(const PlanningProblem& problem, const RefineOptions& options, const Eigen::VectorXd& x);

/// The NLP functions with their exact Jacobians: rows [Gamma, h(x), |phi(t_k)|_deg^2 per node
/// (PeakAttitude only)]. Two exact ways, the same numbers to rounding: tangent propagation through
/// Magnus6 (evaluateCostJacobians, the default where costJacobiansAvailable) or forward-mode Jets
/// over x in chunks of 4 (ceres::DynamicAutoDiffCostFunction, any fixed-step method).
enum class RefineDerivatives { Automatic, Tangent, Jets };
struct RefineFunctions {
  Eigen::VectorXd values;
  Eigen::MatrixXd jacobian;  // values.size() x x.size()
};
RefineFunctions evaluateRefineFunctions(const PlanningProblem& problem, const RefineOptions& options,
                                        const Eigen::VectorXd& x,
                                        RefineDerivatives how = RefineDerivatives::Automatic);

/// A decision that follows q(u) = q0 + (qf - q0) s(u) as closely as the formulation allows (least
/// squares on the interior points), s given on u in [0, 1] with s(0) = 0 and s(1) = 1.
Eigen::VectorXd fitDecision(const BezierFormulation& formulation, const std::function<double(double)>& s);

/// The search's box around the straight line by default, in degrees as the case file gives it
/// (trajectory.search_half_width_deg).
constexpr double kDefaultSearchHalfWidthDeg = 30.0;

struct PlanOptions {
  SearchAlgorithm search = Hpso{};  // any algorithm behind search.hpp's one interface
  FitnessSettings fitness;
  double search_half_width = kDefaultSearchHalfWidthDeg * kRadPerDeg;  // rad around the straight line
  bool seed_straight_line = true;   // put the straight line into the initial swarm
  RefineOptions refine;
};

struct PlanResult {
  SearchResult search;
  RefineResult refine;
  Eigen::VectorXd x;                 // the final decision vector
  double search_seconds = 0, refine_seconds = 0;
};

/// Search on `search_problem`, then refine on `refine_problem` (the same robot and formulation,
/// usually a finer discretization; the one-problem form refines on the search's).
PlanResult plan(const PlanningProblem& search_problem, const PlanningProblem& refine_problem, const PlanOptions& options);
PlanResult plan(const PlanningProblem& problem, const PlanOptions& options);

}  // namespace aerom
