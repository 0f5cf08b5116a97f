// aerom/integrators/cvode_support.hpp: the SUNDIALS CVODE/CVODES set-up shared by the base-pose
// integration (base_pose.cpp) and the forward sensitivities (cost/src/sensitivity.cpp), written
// once. Not included by aerom/integrators.hpp: only code that drives CVODE itself needs it.
//
// Who owns what: CvodeSolver owns the SUNContext, the state vector y (7: quaternion w x y z, then
// the base CoM position, inertial; then any extra states the caller integrates with it, zero at
// t = 0), every vector, matrix, linear and nonlinear solver it creates,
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
  /// A context and the state vector, set to `initial` and `extra_states` zeros after it. `label`
  /// prefixes errors ("CVODE").
  CvodeSolver(const BasePose<double>& initial, std::string label, int extra_states = 0);
  ~CvodeSolver();
  CvodeSolver(const CvodeSolver&) = delete;
  CvodeSolver& operator=(const CvodeSolver&) = delete;

  /// CVodeCreate (Adams or BDF) and CVodeInit at t = 0 with the tolerances, step limit and stop time.
  void create(IntegratorKind kind, CVRhsFn rhs, void* user_data, double rtol, double atol, long max_steps,
              double stop_time);
  /// Newton iteration with a dense linear solver (the state's size, square) and the given Jacobian.
  void denseNewton(CVLsJacFn jacobian);
  /// Fixed-point (functional) iteration.
  void fixedPoint();
  /// `count` quadratures (zero at t = 0) in the error control.
  void quadratures(CVQuadRhsFn rhs, int count, double rtol, double atol);
  /// Forward sensitivities of the state (staggered, zero initial values), in the error control
  /// with CVODE's estimated tolerances. No sensitivities of quadratures: SUNDIALS 6.4's Adams
  /// method leaves them wrong. On an order change its cvAdjustAdams zeroes (or adjusts) the new
  /// history column of zn, znQ and znS but not of znQS, which then holds whatever the heap held:
  /// valgrind's "uninitialised value" in N_VWrmsNorm, and runs that differ, or fail the error test,
  /// with what was freed before (glibc's MALLOC_PERTURB_ makes it fail every time). BDF handles
  /// znQS. An integral whose sensitivities are wanted is integrated as an extra state instead.
  void sensitivities(int count, CVSensRhs1Fn rhs);

  /// Throws IntegrationError if flag < 0.
  void check(int flag, const char* what) const;
  /// Every counter, each Get call checked.
  IntegrationStats counters() const;

  void* mem() const { return mem_; }
  N_Vector y() const { return y_; }
  N_Vector quadratureVector() const { return yQ_; }
  N_Vector* sensitivityVectors() const { return yS_; }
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
  int ns_ = 0;
  int size_ = 7;  // the state's entries
  SUNMatrix A_ = nullptr;
  SUNLinearSolver LS_ = nullptr;
  SUNNonlinearSolver NLS_ = nullptr;
  void* mem_ = nullptr;
};

/// The 7-vector state <-> pose (quaternion as integrated, not normalized).
void packPose(const BasePose<double>& pose, double* y);
BasePose<double> unpackPose(const double* y);

}  // namespace aerom::detail
