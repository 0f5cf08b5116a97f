// aerom/integrators/cvode_support.hpp: the SUNDIALS CVODE/CVODES set-up shared by the base-pose
// integration (base_pose.cpp) and the forward sensitivities (cost/src/sensitivity.cpp), written
// once. Not included by aerom/integrators.hpp: only code that drives CVODE itself needs it.
//
// Who owns what: CvodeSolver owns the SUNContext, the state vector y (7: quaternion w x y z, then
// the base CoM position, inertial), every vector, matrix, linear and nonlinear solver it creates,
// and the CVODE memory; all are freed in its destructor, in reverse order. Every allocation and
// every SUNDIALS call is checked: a failure throws IntegrationError with CVODE's own message (from
// the error handler) or the return flag's name, and "what" failed.
#pragma once

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <string>

#include "aerom/integrators/base_pose.hpp"

namespace aerom::detail {

class CvodeSolver {
 public:
  /// A context and the state vector, set to `initial`. `label` prefixes errors ("CVODE").
  CvodeSolver(const BasePose<double>& initial, std::string label);
  ~CvodeSolver();
  CvodeSolver(const CvodeSolver&) = delete;
  CvodeSolver& operator=(const CvodeSolver&) = delete;

  /// CVodeCreate (Adams or BDF) and CVodeInit at t = 0 with the tolerances, step limit and stop time.
  void create(IntegratorKind kind, CVRhsFn rhs, void* user_data, double rtol, double atol, long max_steps,
              double stop_time);
  /// Newton iteration with a dense 7 x 7 linear solver and the given Jacobian.
  void denseNewton(CVLsJacFn jacobian);
  /// Fixed-point (functional) iteration.
  void fixedPoint();
  /// `count` quadratures (zero at t = 0) in the error control.
  void quadratures(CVQuadRhsFn rhs, int count, double rtol, double atol);
  /// Forward sensitivities (staggered, zero initial values) and their quadratures, both in the
  /// error control with CVODE's estimated tolerances.
  void sensitivities(int count, CVSensRhs1Fn rhs, CVQuadSensRhsFn quad_rhs);

  /// Throws IntegrationError if flag < 0.
  void check(int flag, const char* what) const;
  /// Every counter, each Get call checked.
  IntegrationStats counters() const;

  void* mem() const { return mem_; }
  N_Vector y() const { return y_; }
  N_Vector quadratureVector() const { return yQ_; }
  N_Vector* sensitivityVectors() const { return yS_; }
  N_Vector* quadratureSensitivityVectors() const { return yQS_; }
  /// A vector of `size` entries owned by the solver (for dense output).
  N_Vector workVector(int size);

 private:
  template <typename P>
  P checked(P p, const char* what) const;
  static void errorHandler(int code, const char* module, const char* function, char* msg, void* self);

  std::string label_;
  std::string error_;  // the last message of CVODE's error handler
  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr, yQ_ = nullptr, work_ = nullptr;
  N_Vector* yS_ = nullptr;
  N_Vector* yQS_ = nullptr;
  int ns_ = 0;
  SUNMatrix A_ = nullptr;
  SUNLinearSolver LS_ = nullptr;
  SUNNonlinearSolver NLS_ = nullptr;
  void* mem_ = nullptr;
};

/// The 7-vector state <-> pose (quaternion as integrated, not normalized).
void packPose(const BasePose<double>& pose, double* y);
BasePose<double> unpackPose(const double* y);

}  // namespace aerom::detail
