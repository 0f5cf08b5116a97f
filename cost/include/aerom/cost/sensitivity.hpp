// aerom/cost/sensitivity.hpp: CVODES forward sensitivities of the base-pose ODE and of Gamma_1.
//
// For parameters p (the Bezier control points P_ij, or each body's mass and principal moments of
// inertia), CVODES integrates the state y = (quaternion, position) of base_pose.hpp with Gamma_1
// appended, Gamma_1' = g(y), and
//     s_k' = (df/dy) s_k + df/dp_k,        s_k(0) = 0            (CVodeSensInit1, staggered)
//     d/dt dGamma_1/dp_k = (dg/dy) s_k                             (the appended state's row)
// (Gamma_1 is a state, not a CVODES quadrature: SUNDIALS 6.4's quadrature sensitivities are wrong
// under Adams, aerom/integrators/cvode_support.hpp) with g the Gamma_1 integrand in a differentiable norm (the paper norm has no derivative at zero
// deviation): squared ||M1 e||^2 (default; polynomial in e, the refine step's form) or smooth
// sqrt(||M1 e||^2 + eps^2) (whose derivative turns over within |M1 e| ~ eps, near t = 0). df/dy and dg/dy come from automatic differentiation of the
// right-hand side (ceres::Jet); df/dp = (df/dtwist)(dtwist/dp), with dtwist/dp from Jets through
// the base twist map: over (q, qdot) for control points (q, qdot are linear in P), over the model's
// mass and principal moments for physical parameters. No finite differences inside.
//
// Outputs (rows): final base position p(T) (m, 3), the rotation vector log(R(T)) of the final
// attitude (rad, 3), Gamma_1 (1). Principal moments: I = Q diag(l1, l2, l3) Q^T with the axes Q of
// the loaded tensor held fixed; sensitivities per kg and per kg m^2.
#pragma once

#include <string>
#include <vector>

#include <ceres/cost_function.h>

#include "aerom/cost.hpp"

namespace aerom {

struct SensitivityRequest {
  enum class Wrt { ControlPoints, Inertia };
  Wrt wrt = Wrt::ControlPoints;
  BaseMode mode = BaseMode::Free;
  BasePose<double> initial;
  BasePose<double> reference;                  // Gamma_1 reference
  Eigen::Matrix<double, 6, 1> M1 = (Eigen::Matrix<double, 6, 1>() << 1, 1, 1, 1, 1, 1).finished();
  NormKind norm = NormKind::Squared;           // Squared or Smooth
  double smooth_eps = 1e-6;
  // CvodeAdams or CvodeBdf; rtol/atol also for the sensitivities (the defaults of `aerom
  // sensitivity` and aerom.sensitivity: the reference tolerances, rtol 1e-12, atol 1e-14).
  IntegratorSettings cvode = referenceIntegratorSettings();
};

/// The parameter sets' names, one spelling for the CLI (`--wrt`) and Python (`wrt=`):
/// "control-points" and "inertia". wrtFromName throws std::invalid_argument naming both.
std::vector<std::string> sensitivityWrtNames();
SensitivityRequest::Wrt wrtFromName(const std::string& name);

struct SensitivityResult {
  std::vector<std::string> outputs;     // px, py, pz, rx, ry, rz, gamma1
  std::vector<std::string> parameters;  // P<i>_<j> (joint i, point j), or <link>.mass / <link>.I1..I3
  Eigen::VectorXd values;               // outputs at the nominal parameters
  Eigen::MatrixXd jacobian;             // d output / d parameter
  IntegrationStats stats;
};

/// One CVODES solve with forward sensitivities (double). Throws IntegrationError on failure.
SensitivityResult cvodesSensitivities(const RobotModel& model, const BezierTrajectory<double>& trajectory,
                                      const SensitivityRequest& request);

/// The same outputs without sensitivities (a plain CVODE solve of the same state, Gamma_1
/// appended), for finite differences and timing.
Eigen::VectorXd sensitivityOutputs(const RobotModel& model, const BezierTrajectory<double>& trajectory,
                                   const SensitivityRequest& request);

/// The same outputs by an independent, fixed-step computation: RK4 with `steps` steps (even) and
/// Simpson's rule for Gamma_1 on its nodes. A smooth map of the parameters (no adaptive steps), so
/// its finite differences check the sensitivities cleanly.
Eigen::VectorXd fixedStepOutputs(const RobotModel& model, const BezierTrajectory<double>& trajectory,
                                 const SensitivityRequest& request, int steps);

/// The CVODES sensitivities as a ceres::CostFunction with an analytic Jacobian: one parameter
/// block, the control points row-major (P_10..P_1m, P_20, ...; n (m+1) values), and the seven
/// outputs above as residuals. Inside autodiff functors use it through
/// ceres::DynamicCostFunctionToFunctor. Model and request are copied; degree and T are fixed.
class BasePoseSensitivityCost : public ceres::CostFunction {
 public:
  BasePoseSensitivityCost(const RobotModel& model, int degree, double T, SensitivityRequest request);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  RobotModel model_;
  int degree_;
  double T_;
  SensitivityRequest request_;
};

/// The model with one parameter (in cvodesSensitivities' column order) moved by delta.
RobotModel perturbedModel(const RobotModel& model, int parameter, double delta);

}  // namespace aerom
