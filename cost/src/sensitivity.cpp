#include "aerom/cost/sensitivity.hpp"

#include <ceres/jet.h>
#include "aerom/integrators/cvode_support.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "aerom/cost.hpp"
#include "cost_terms_impl.hpp"

namespace aerom {
namespace {

constexpr int kMaxJointsForSensitivity = 8;
using TwistJet = ceres::Jet<double, 2 * kMaxJointsForSensitivity>;  // over (q, qdot)
using BodyJet = ceres::Jet<double, 4>;                              // over (mass, I1, I2, I3)
using StateJet = ceres::Jet<double, 7>;                             // over the ODE state
using TwistInJet = ceres::Jet<double, 6>;                           // over the twist

// Gamma_1 integrand for state y, with the cost layer's pose error.
template <typename S>
S gamma1Integrand(const S* y, const SensitivityRequest& r) {
  BasePose<S> x;
  x.attitude = Eigen::Quaternion<S>(y[0], y[1], y[2], y[3]);
  x.position = Vec3<S>(y[4], y[5], y[6]);
  const Eigen::Matrix<S, 6, 1> e =
      detail::poseError(x, r.reference.position, r.reference.attitude.normalized().toRotationMatrix());
  return weightedNorm(e.data(), r.M1.data(), 6, r.norm == NormKind::Paper ? NormKind::Smooth : r.norm, r.smooth_eps);
}

// dg/d(pose) at the pose y.
Eigen::Matrix<double, 7, 1> gamma1Gradient(const double* y, const SensitivityRequest& r) {
  StateJet yj[7];
  for (int i = 0; i < 7; ++i) yj[i] = StateJet(y[i], i);
  return gamma1Integrand(yj, r).v;
}

struct Principal {
  Mat3<double> axes;
  Vec3<double> moments;
};

Principal principal(const Mat3<double>& I) {
  Eigen::SelfAdjointEigenSolver<Mat3<double>> es(I);
  return Principal{es.eigenvectors(), es.eigenvalues()};
}

BodyInertia<BodyJet> seededBody(const BodyInertia<double>& b) {
  BodyInertia<BodyJet> out = b.cast<BodyJet>();
  out.mass = BodyJet(b.mass, 0);
  const Principal p = principal(b.inertia);
  Mat3<BodyJet> D = Mat3<BodyJet>::Zero();
  for (int k = 0; k < 3; ++k) D(k, k) = BodyJet(p.moments[k], 1 + k);
  out.inertia = p.axes.cast<BodyJet>() * D * p.axes.transpose().cast<BodyJet>();
  return out;
}

class SensitivityProblem {
 public:
  SensitivityProblem(const RobotModel& m, const BezierTrajectory<double>& c, const SensitivityRequest& r,
                     bool sensitivities)
      : model_(m), traj_(c), req_(r), data_(m), q_(m.nq()), qd_(m.nq()), sensitivities_(sensitivities) {
    const int n = m.nq();
    if (r.wrt == SensitivityRequest::Wrt::ControlPoints) {
      if (n > kMaxJointsForSensitivity) throw std::invalid_argument("sensitivities: at most 8 joints");
      model_twist_ = std::make_unique<RobotModelTpl<TwistJet>>(m.cast<TwistJet>());
      data_twist_ = std::make_unique<KinematicsDataTpl<TwistJet>>(*model_twist_);
      params_ = n * (c.degree() + 1);
    } else {
      for (int b = 0; b <= n; ++b) {
        RobotModelTpl<BodyJet> mj = m.cast<BodyJet>();
        if (b == 0)
          mj.base = seededBody(m.base);
        else
          mj.links[b - 1] = seededBody(m.links[b - 1]);
        body_models_.push_back(std::move(mj));
      }
      data_body_ = std::make_unique<KinematicsDataTpl<BodyJet>>(m.nq());
      params_ = 4 * (n + 1);
    }
    dtwist_.resize(6, params_);
  }
  int parameters() const { return params_; }

  // Twist at t and its derivative with respect to the parameters (cached per t).
  void twistAt(double t) {
    if (t == cached_t_) return;
    cached_t_ = t;
    traj_.evaluate(t, &q_, &qd_);
    twist_ = baseTwist(model_, data_, q_, qd_, req_.mode);
    dtwist_.setZero();
    if (req_.mode == BaseMode::Fixed || !sensitivities_) return;
    const int n = model_.nq();
    if (req_.wrt == SensitivityRequest::Wrt::ControlPoints) {
      VecX<TwistJet> qj(n), qdj(n);
      for (int i = 0; i < n; ++i) {
        qj[i] = TwistJet(q_[i], i);
        qdj[i] = TwistJet(qd_[i], kMaxJointsForSensitivity + i);
      }
      const BaseTwist<TwistJet> tj = baseTwist(*model_twist_, *data_twist_, qj, qdj);
      // q_i = sum_j b_{j,m}(u) P_ij, qdot_i = (m/T) sum_j (b_{j-1,m-1}(u) - b_{j,m-1}(u)) P_ij.
      const int m = traj_.degree();
      const double T = traj_.duration(), u = std::clamp(t / T, 0.0, 1.0);
      double b[kMaxBezierDegree + 1], bd[kMaxBezierDegree + 1];
      detail::bernsteinBasis(m, u, b);
      detail::bernsteinBasis(m - 1, u, bd);
      for (int r = 0; r < 6; ++r) {
        const TwistJet& c = r < 3 ? tj.angular[r] : tj.linear[r - 3];
        for (int i = 0; i < n; ++i)
          for (int j = 0; j <= m; ++j) {
            const double dqd = (m / T) * ((j >= 1 ? bd[j - 1] : 0.0) - (j <= m - 1 ? bd[j] : 0.0));
            dtwist_(r, i * (m + 1) + j) = c.v[i] * b[j] + c.v[kMaxJointsForSensitivity + i] * dqd;
          }
      }
    } else {
      for (int body = 0; body <= n; ++body) {
        const BaseTwist<BodyJet> tj = baseTwist(body_models_[body], *data_body_, q_, qd_);
        for (int r = 0; r < 6; ++r) {
          const BodyJet& c = r < 3 ? tj.angular[r] : tj.linear[r - 3];
          for (int k = 0; k < 4; ++k) dtwist_(r, 4 * body + k) = c.v[k];
        }
      }
    }
  }

  void f(double t, const double* y, double* ydot) {
    twistAt(t);
    detail::poseRhs<double, double>(y, twist_.angular, twist_.linear, ydot);
  }
  // The Jacobians and dg/d(pose) at (t, y), kept for the next call at the same point: CVODES asks
  // for each parameter's sensitivity right-hand side in turn at one (t, y).
  struct Linearization {
    Eigen::Matrix<double, 7, 7> Jy;
    Eigen::Matrix<double, 7, 6> Jw;
    Eigen::Matrix<double, 7, 1> dg;
  };
  const Linearization& linearizationAt(double t, const double* y) {
    if (!(lin_valid_ && t == lin_t_ && std::equal(y, y + 7, lin_y_))) {
      jacobians(t, y, lin_.Jy, lin_.Jw);
      lin_.dg = gamma1Gradient(y, req_);
      lin_t_ = t;
      std::copy(y, y + 7, lin_y_);
      lin_valid_ = true;
    }
    return lin_;
  }
  const Eigen::MatrixXd& dtwist() const { return dtwist_; }
  const SensitivityRequest& request() const { return req_; }

 private:
  // Jacobians at (t, y): J_y (7x7) and J_twist (7x6).
  void jacobians(double t, const double* y, Eigen::Matrix<double, 7, 7>& Jy, Eigen::Matrix<double, 7, 6>& Jw) {
    twistAt(t);
    StateJet yj[7], fj[7];
    for (int i = 0; i < 7; ++i) yj[i] = StateJet(y[i], i);
    detail::poseRhs<StateJet, double>(yj, twist_.angular, twist_.linear, fj);
    for (int r = 0; r < 7; ++r) Jy.row(r) = fj[r].v.transpose();
    Vec3<TwistInJet> wj, vj;
    for (int i = 0; i < 3; ++i) {
      wj[i] = TwistInJet(twist_.angular[i], i);
      vj[i] = TwistInJet(twist_.linear[i], 3 + i);
    }
    TwistInJet gj[7];
    detail::poseRhs<double, TwistInJet>(y, wj, vj, gj);
    for (int r = 0; r < 7; ++r) Jw.row(r) = gj[r].v.transpose();
  }

  const RobotModel& model_;
  const BezierTrajectory<double>& traj_;
  const SensitivityRequest& req_;
  KinematicsData data_;
  VecX<double> q_, qd_;
  std::unique_ptr<RobotModelTpl<TwistJet>> model_twist_;
  std::unique_ptr<KinematicsDataTpl<TwistJet>> data_twist_;
  std::vector<RobotModelTpl<BodyJet>> body_models_;
  std::unique_ptr<KinematicsDataTpl<BodyJet>> data_body_;
  int params_ = 0;
  bool sensitivities_;
  double cached_t_ = std::nan("");
  BaseTwist<double> twist_;
  Eigen::MatrixXd dtwist_;
  Linearization lin_;
  double lin_t_ = 0, lin_y_[7] = {};
  bool lin_valid_ = false;
};

// The CVODES state: the pose (7) and Gamma_1's running integral (the 8th entry, kGamma1), whose
// derivative g(pose) depends on the pose alone. Gamma_1 is a state, not a CVODES quadrature, so
// that its sensitivities are the state's: CVODES' quadrature sensitivities are wrong under Adams
// in SUNDIALS 6.4 (cvode_support.hpp, CvodeSolver::sensitivities).
constexpr int kGamma1 = 7, kStates = 8;

int cvF(sunrealtype t, N_Vector y, N_Vector ydot, void* u) {
  auto* p = static_cast<SensitivityProblem*>(u);
  const double* yv = N_VGetArrayPointer(y);
  double* f = N_VGetArrayPointer(ydot);
  p->f(t, yv, f);
  f[kGamma1] = gamma1Integrand(yv, p->request());
  return 0;
}

// d(ydot)/dy: the pose block, and Gamma_1's row dg/d(pose); nothing depends on Gamma_1 itself.
int cvJ(sunrealtype t, N_Vector y, N_Vector, SUNMatrix J, void* u, N_Vector, N_Vector, N_Vector) {
  const auto& L = static_cast<SensitivityProblem*>(u)->linearizationAt(t, N_VGetArrayPointer(y));
  for (int r = 0; r < kStates; ++r)
    for (int c = 0; c < kStates; ++c)
      SM_ELEMENT_D(J, r, c) = c == kGamma1 ? 0.0 : r == kGamma1 ? L.dg[c] : L.Jy(r, c);
  return 0;
}

int cvFS(int, sunrealtype t, N_Vector y, N_Vector, int is, N_Vector yS, N_Vector ySdot, void* u, N_Vector, N_Vector) {
  auto* p = static_cast<SensitivityProblem*>(u);
  const auto& L = p->linearizationAt(t, N_VGetArrayPointer(y));
  const Eigen::Map<const Eigen::Matrix<double, 7, 1>> s(N_VGetArrayPointer(yS));  // the pose's part
  double* sd = N_VGetArrayPointer(ySdot);
  Eigen::Map<Eigen::Matrix<double, 7, 1>> pose_rate(sd);
  pose_rate = L.Jy * s + L.Jw * p->dtwist().col(is);
  sd[kGamma1] = L.dg.dot(s);
  return 0;
}

std::vector<std::string> outputNames() { return {"px", "py", "pz", "rx", "ry", "rz", "gamma1"}; }

SensitivityResult solve(const RobotModel& model, const BezierTrajectory<double>& traj, const SensitivityRequest& r,
                        bool sensitivities) {
  if (r.cvode.kind != IntegratorKind::CvodeAdams && r.cvode.kind != IntegratorKind::CvodeBdf)
    throw IntegrationError("sensitivities: need cvode-adams or cvode-bdf");
  SensitivityProblem prob(model, traj, r, sensitivities);
  detail::CvodeSolver cv(r.initial, "CVODES", kStates - 7);
  const double T = traj.duration();
  cv.create(r.cvode.kind, cvF, &prob, r.cvode.rtol, r.cvode.atol, r.cvode.max_steps, T);
  cv.denseNewton(cvJ);
  const int Ns = prob.parameters();
  if (sensitivities) cv.sensitivities(Ns, cvFS);
  auto check = [&](int flag, const char* what) { cv.check(flag, what); };
  double t = 0;
  check(CVode(cv.mem(), T, cv.y(), &t, CV_NORMAL), "solve");
  const double* y = N_VGetArrayPointer(cv.y());

  SensitivityResult out;
  out.outputs = outputNames();
  // Outputs and d(outputs)/d(state) at T (the rotation vector through the log map, by Jets).
  StateJet yj[7];
  for (int i = 0; i < 7; ++i) yj[i] = StateJet(y[i], i);
  const Vec3<StateJet> rv = logSO3<StateJet>(Eigen::Quaternion<StateJet>(yj[0], yj[1], yj[2], yj[3]).normalized().toRotationMatrix());
  out.values.resize(7);
  for (int i = 0; i < 3; ++i) {
    out.values[i] = y[4 + i];
    out.values[3 + i] = rv[i].a;
  }
  out.values[6] = y[kGamma1];
  if (sensitivities) {
    check(CVodeGetSens(cv.mem(), &t, cv.sensitivityVectors()), "GetSens");
    out.jacobian.resize(7, Ns);
    for (int k = 0; k < Ns; ++k) {
      const double* sk = N_VGetArrayPointer(cv.sensitivityVectors()[k]);
      const Eigen::Map<const Eigen::Matrix<double, 7, 1>> s(sk);
      for (int i = 0; i < 3; ++i) {
        out.jacobian(i, k) = s[4 + i];
        out.jacobian(3 + i, k) = rv[i].v.dot(s);
      }
      out.jacobian(6, k) = sk[kGamma1];
    }
  }
  const int n = model.nq();
  if (r.wrt == SensitivityRequest::Wrt::ControlPoints) {
    for (int i = 0; i < n; ++i)
      for (int j = 0; j <= traj.degree(); ++j)
        out.parameters.push_back("P" + std::to_string(i + 1) + "_" + std::to_string(j));
  } else {
    for (int b = 0; b <= n; ++b) {
      const std::string name = b == 0 ? model.base_link : model.joints[b - 1].child_link;
      for (const char* s : {".mass", ".I1", ".I2", ".I3"}) out.parameters.push_back(name + s);
    }
  }
  out.stats = cv.counters();
  return out;
}

}  // namespace

SensitivityResult cvodesSensitivities(const RobotModel& model, const BezierTrajectory<double>& trajectory,
                                      const SensitivityRequest& request) {
  return solve(model, trajectory, request, true);
}

Eigen::VectorXd sensitivityOutputs(const RobotModel& model, const BezierTrajectory<double>& trajectory,
                                   const SensitivityRequest& request) {
  return solve(model, trajectory, request, false).values;
}

Eigen::VectorXd fixedStepOutputs(const RobotModel& model, const BezierTrajectory<double>& trajectory,
                                 const SensitivityRequest& r, int steps) {
  if (steps < 2 || steps % 2) throw std::invalid_argument("fixedStepOutputs: steps must be even and >= 2");
  BaseTwistSignal<double> sig(model, trajectory, r.mode);
  const std::vector<BasePose<double>> x = integrateFixedStep<double>(sig, r.initial, IntegratorKind::Rk4, steps);
  double integral = 0;
  for (int k = 0; k <= steps; ++k) {
    const double y[7] = {x[k].attitude.w(), x[k].attitude.x(), x[k].attitude.y(), x[k].attitude.z(),
                         x[k].position.x(), x[k].position.y(), x[k].position.z()};
    const double w = (k == 0 || k == steps) ? 1.0 : (k % 2 ? 4.0 : 2.0);
    integral += w * gamma1Integrand(y, r);
  }
  Eigen::VectorXd out(7);
  out.head<3>() = x.back().position;
  out.segment<3>(3) = logSO3<double>(Mat3<double>(x.back().attitude.normalized().toRotationMatrix()));
  out[6] = integral * trajectory.duration() / steps / 3.0;
  return out;
}

BasePoseSensitivityCost::BasePoseSensitivityCost(const RobotModel& model, int degree, double T,
                                                 SensitivityRequest request)
    : model_(model), degree_(degree), T_(T), request_(std::move(request)) {
  request_.wrt = SensitivityRequest::Wrt::ControlPoints;
  mutable_parameter_block_sizes()->push_back(model.nq() * (degree + 1));
  set_num_residuals(7);
}

bool BasePoseSensitivityCost::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const int n = model_.nq(), cols = degree_ + 1;
  const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> P(parameters[0], n, cols);
  const BezierTrajectory<double> traj(P, T_);
  try {
    if (jacobians && jacobians[0]) {
      const SensitivityResult s = cvodesSensitivities(model_, traj, request_);
      Eigen::Map<Eigen::VectorXd>(residuals, 7) = s.values;
      // Ceres wants row-major (residual, parameter); the result's columns follow P row-major too.
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(jacobians[0], 7, n * cols) =
          s.jacobian;
    } else {
      Eigen::Map<Eigen::VectorXd>(residuals, 7) = sensitivityOutputs(model_, traj, request_);
    }
  } catch (const IntegrationError&) {
    return false;  // Ceres treats a failed evaluation as an invalid step
  }
  return true;
}

RobotModel perturbedModel(const RobotModel& model, int parameter, double delta) {
  RobotModel m = model;
  const int body = parameter / 4, k = parameter % 4;
  if (body > m.nq()) throw std::invalid_argument("perturbedModel: parameter out of range");
  BodyInertia<double>& b = body == 0 ? m.base : m.links[body - 1];
  if (k == 0) {
    b.mass += delta;
  } else {
    const Principal p = principal(b.inertia);
    Vec3<double> l = p.moments;
    l[k - 1] += delta;
    b.inertia = p.axes * l.asDiagonal() * p.axes.transpose();
  }
  return m;
}

std::vector<std::string> sensitivityWrtNames() { return {"control-points", "inertia"}; }

SensitivityRequest::Wrt wrtFromName(const std::string& name) {
  if (name == "control-points") return SensitivityRequest::Wrt::ControlPoints;
  if (name == "inertia") return SensitivityRequest::Wrt::Inertia;
  throw std::invalid_argument("wrt: '" + name + "' is not one of control-points, inertia");
}

}  // namespace aerom
