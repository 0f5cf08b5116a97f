#include "aerom/integrators/cvode_support.hpp"

#include <cstdlib>

namespace aerom::detail {

void packPose(const BasePose<double>& pose, double* y) {
  y[0] = pose.attitude.w();
  y[1] = pose.attitude.x();
  y[2] = pose.attitude.y();
  y[3] = pose.attitude.z();
  for (int i = 0; i < 3; ++i) y[4 + i] = pose.position[i];
}

BasePose<double> unpackPose(const double* y) {
  BasePose<double> x;
  x.attitude = Eigen::Quaterniond(y[0], y[1], y[2], y[3]);
  x.position = Vec3<double>(y[4], y[5], y[6]);
  return x;
}

namespace {
// CVodeGetReturnFlagName returns a malloc'ed string the caller must free.
std::string flagName(int flag) {
  char* name = CVodeGetReturnFlagName(flag);
  std::string out = name ? name : "unknown flag";
  std::free(name);
  return out;
}
}  // namespace

template <typename P>
P CvodeSolver::checked(P p, const char* what) const {
  if (!p) throw IntegrationError(label_ + " " + what + " failed: out of memory");
  return p;
}

void CvodeSolver::errorHandler(int code, const char* module, const char* function, char* msg, void* self) {
  static_cast<CvodeSolver*>(self)->error_ = std::string(module) + "::" + function + " (flag " + std::to_string(code) +
                                            " " + flagName(code) + "): " + msg;
}

void CvodeSolver::check(int flag, const char* what) const {
  if (flag < 0)
    throw IntegrationError(label_ + " " + what + " failed: " + (error_.empty() ? flagName(flag) : error_));
}

CvodeSolver::CvodeSolver(const BasePose<double>& initial, std::string label, int extra_states)
    : label_(std::move(label)), size_(7 + extra_states) {
  if (extra_states < 0) throw IntegrationError(label_ + ": extra_states must be >= 0");
  if (SUNContext_Create(nullptr, &ctx_) != 0) throw IntegrationError(label_ + " SUNContext_Create failed");
  y_ = checked(N_VNew_Serial(size_, ctx_), "N_VNew_Serial");
  N_VConst(0.0, y_);
  packPose(initial, N_VGetArrayPointer(y_));
}

CvodeSolver::~CvodeSolver() {
  if (mem_) CVodeFree(&mem_);
  if (NLS_) SUNNonlinSolFree(NLS_);
  if (LS_) SUNLinSolFree(LS_);
  if (A_) SUNMatDestroy(A_);
  if (yS_) N_VDestroyVectorArray(yS_, ns_);
  if (work_) N_VDestroy(work_);
  if (yQ_) N_VDestroy(yQ_);
  if (y_) N_VDestroy(y_);
  if (ctx_) SUNContext_Free(&ctx_);
}

void CvodeSolver::create(IntegratorKind kind, CVRhsFn rhs, void* user_data, double rtol, double atol, long max_steps,
                         double stop_time) {
  if (kind != IntegratorKind::CvodeAdams && kind != IntegratorKind::CvodeBdf)
    throw IntegrationError(label_ + ": needs cvode-adams or cvode-bdf");
  if (!(rtol > 0) || !(atol > 0)) throw IntegrationError(label_ + ": rtol and atol must be > 0");
  if (max_steps < 1) throw IntegrationError(label_ + ": max_steps must be >= 1");
  mem_ = checked(CVodeCreate(kind == IntegratorKind::CvodeBdf ? CV_BDF : CV_ADAMS, ctx_), "CVodeCreate");
  check(CVodeSetErrHandlerFn(mem_, &CvodeSolver::errorHandler, this), "SetErrHandlerFn");
  check(CVodeInit(mem_, rhs, 0.0, y_), "Init");
  check(CVodeSetUserData(mem_, user_data), "SetUserData");
  check(CVodeSStolerances(mem_, rtol, atol), "SStolerances");
  check(CVodeSetMaxNumSteps(mem_, max_steps), "SetMaxNumSteps");
  check(CVodeSetStopTime(mem_, stop_time), "SetStopTime");
}

void CvodeSolver::denseNewton(CVLsJacFn jacobian) {
  A_ = checked(SUNDenseMatrix(size_, size_, ctx_), "SUNDenseMatrix");
  LS_ = checked(SUNLinSol_Dense(y_, A_, ctx_), "SUNLinSol_Dense");
  check(CVodeSetLinearSolver(mem_, LS_, A_), "SetLinearSolver");
  check(CVodeSetJacFn(mem_, jacobian), "SetJacFn");
}

void CvodeSolver::fixedPoint() {
  NLS_ = checked(SUNNonlinSol_FixedPoint(y_, 0, ctx_), "SUNNonlinSol_FixedPoint");
  check(CVodeSetNonlinearSolver(mem_, NLS_), "SetNonlinearSolver");
}

void CvodeSolver::quadratures(CVQuadRhsFn rhs, int count, double rtol, double atol) {
  yQ_ = checked(N_VNew_Serial(count, ctx_), "N_VNew_Serial (quadratures)");
  N_VConst(0.0, yQ_);
  check(CVodeQuadInit(mem_, rhs, yQ_), "QuadInit");
  check(CVodeQuadSStolerances(mem_, rtol, atol), "QuadSStolerances");
  check(CVodeSetQuadErrCon(mem_, SUNTRUE), "SetQuadErrCon");
}

void CvodeSolver::sensitivities(int count, CVSensRhs1Fn rhs) {
  ns_ = count;
  yS_ = checked(N_VCloneVectorArray(count, y_), "N_VCloneVectorArray");
  for (int k = 0; k < count; ++k) N_VConst(0.0, yS_[k]);
  check(CVodeSensInit1(mem_, count, CV_STAGGERED, rhs, yS_), "SensInit1");
  check(CVodeSensEEtolerances(mem_), "SensEEtolerances");
  check(CVodeSetSensErrCon(mem_, SUNTRUE), "SetSensErrCon");
}

N_Vector CvodeSolver::workVector(int size) {
  if (work_) N_VDestroy(work_);
  work_ = checked(N_VNew_Serial(size, ctx_), "N_VNew_Serial (work)");
  return work_;
}

IntegrationStats CvodeSolver::counters() const {
  IntegrationStats s;
  long v = 0;
  check(CVodeGetNumSteps(mem_, &v), "GetNumSteps");
  s.steps = v;
  check(CVodeGetNumRhsEvals(mem_, &v), "GetNumRhsEvals");
  s.rhs_evaluations = v;
  check(CVodeGetNumErrTestFails(mem_, &v), "GetNumErrTestFails");
  s.error_test_failures = v;
  check(CVodeGetNumNonlinSolvConvFails(mem_, &v), "GetNumNonlinSolvConvFails");
  s.nonlinear_failures = v;
  if (LS_) {
    check(CVodeGetNumJacEvals(mem_, &v), "GetNumJacEvals");
    s.jacobian_evaluations = v;
  }
  return s;
}

}  // namespace aerom::detail
