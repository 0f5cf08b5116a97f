// End-effector targets: the fixed-base inverse kinematics of the naive baseline, the report of
// the end effector at T, and the baseline case.
#include <ceres/ceres.h>

#include <cmath>
#include <random>

#include "aerom/planning.hpp"

namespace aerom {
namespace {


// Residual [p_e - p_t (m); log(R_t^T R_e) (rad)] with the base held at `base`.
struct FixedBaseEndEffectorResidual {
  FixedBaseEndEffectorResidual(const RobotModel& m, const BasePose<double>& base, const Placement<double>& target,
                               bool with_attitude)
      : model_(m.cast<ceres::Jet<double, 4>>()), model_d_(m), base_(base), target_(target), attitude_(with_attitude) {}
  template <typename T>
  bool operator()(T const* const* x, T* r) const {
    const RobotModelTpl<T>& model = modelFor<T>();
    KinematicsDataTpl<T> data(model);
    const VecX<T> q = Eigen::Map<const VecX<T>>(x[0], model.nq());
    forwardKinematics(model, data, q);
    const Mat3<double> Rb = base_.attitude.normalized().toRotationMatrix();
    const Vec3<T> pe = base_.position.cast<T>() + Rb.cast<T>() * data.end_effector.t;
    for (int i = 0; i < 3; ++i) r[i] = pe[i] - T(target_.t[i]);
    if (attitude_) {
      const Vec3<T> e = logSO3<T>(Mat3<T>(Mat3<T>((target_.R.transpose() * Rb).cast<T>()) * data.end_effector.R));
      for (int i = 0; i < 3; ++i) r[3 + i] = e[i];
    }
    return true;
  }
  template <typename T>
  const RobotModelTpl<T>& modelFor() const {
    if constexpr (std::is_same_v<T, double>) return model_d_;
    else return model_;
  }
  RobotModelTpl<ceres::Jet<double, 4>> model_;
  const RobotModel& model_d_;
  BasePose<double> base_;
  Placement<double> target_;
  bool attitude_;
};

}  // namespace

std::string constrainName(EndEffectorTarget::Constrain c) {
  return c == EndEffectorTarget::Constrain::None ? "none" : c == EndEffectorTarget::Constrain::Position ? "position" : "pose";
}

Eigen::VectorXd fixedBaseInverseKinematics(const RobotModel& model, const BasePose<double>& base,
                                           const Placement<double>& target, bool with_attitude,
                                           const JointLimits& limits, const Eigen::VectorXd& q_start, double* residual) {
  const int n = model.nq();
  if (q_start.size() != n || limits.q_min.size() != n || limits.q_max.size() != n)
    throw std::invalid_argument("fixedBaseInverseKinematics: q_start and the limits need the model's nq entries");
  const int residuals = with_attitude ? 6 : 3;
  std::mt19937_64 rng(20221025);
  std::normal_distribution<double> normal(0.0, 0.5);
  Eigen::VectorXd best = q_start;
  double best_norm = HUGE_VAL;
  for (int start = 0; start < 9; ++start) {
    Eigen::VectorXd q = q_start;
    if (start > 0)
      for (int i = 0; i < n; ++i) q[i] += normal(rng);
    for (int i = 0; i < n; ++i) q[i] = std::clamp(q[i], limits.q_min[i], limits.q_max[i]);
    ceres::Problem problem;
    auto* cf = new ceres::DynamicAutoDiffCostFunction<FixedBaseEndEffectorResidual, 4>(
        new FixedBaseEndEffectorResidual(model, base, target, with_attitude));
    cf->AddParameterBlock(n);
    cf->SetNumResiduals(residuals);
    problem.AddResidualBlock(cf, nullptr, q.data());
    for (int i = 0; i < n; ++i) {
      problem.SetParameterLowerBound(q.data(), i, limits.q_min[i]);
      problem.SetParameterUpperBound(q.data(), i, limits.q_max[i]);
    }
    ceres::Solver::Options opts;
    opts.max_num_iterations = 200;
    opts.function_tolerance = 1e-16;
    opts.gradient_tolerance = 1e-16;
    opts.parameter_tolerance = 1e-14;
    opts.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(opts, &problem, &summary);
    const double norm = std::sqrt(2 * summary.final_cost);
    if (std::isfinite(norm) && norm < best_norm) {
      best_norm = norm;
      best = q;
    }
  }
  // The equivalent angle nearest the start, within the limits.
  constexpr double kTurn = 2 * EIGEN_PI;
  bool turned = false;
  for (int i = 0; i < n; ++i) {
    const double turns = std::round((best[i] - q_start[i]) / kTurn);
    if (turns == 0) continue;
    for (const double k : {turns, turns - 1, turns + 1}) {
      const double wrapped = best[i] - k * kTurn;
      if (wrapped >= limits.q_min[i] && wrapped <= limits.q_max[i] &&
          std::abs(wrapped - q_start[i]) < std::abs(best[i] - q_start[i])) {
        best[i] = wrapped;
        turned = true;
        break;
      }
    }
  }
  if (turned && std::isfinite(best_norm)) {
    // The residual of the angles returned: the same pose, to rounding.
    const FixedBaseEndEffectorResidual r(model, base, target, with_attitude);
    double res[6];
    const double* params[] = {best.data()};
    r(params, res);
    best_norm = Eigen::Map<const Eigen::VectorXd>(res, residuals).norm();
  }
  if (residual) *residual = best_norm;
  return best;
}

EndEffectorFinal endEffectorFinal(const RobotModel& model, const EndEffectorTarget& ee, const Eigen::VectorXd& q_final,
                                  const BasePose<double>& base_final) {
  KinematicsData data(model);
  forwardKinematics(model, data, q_final);
  const Mat3<double> Rb = base_final.attitude.normalized().toRotationMatrix();
  const Vec3<double> pe = base_final.position + Rb * data.end_effector.t;
  const Mat3<double> Re = Rb * data.end_effector.R;
  const Vec3<double> rpy = rpyFromRotation<double>(Re) * kDegPerRad;
  const double att = logSO3<double>(Mat3<double>(ee.target.R.transpose() * Re)).norm() * kDegPerRad;
  const double pos = (pe - ee.target.t).norm();
  if (!pe.allFinite() || !std::isfinite(att)) throw std::runtime_error("end effector: the final pose is not finite");
  return EndEffectorFinal{pe, rpy, pos, ee.has_attitude ? std::optional<double>(att) : std::nullopt};
}

PlanningCase naiveBaselineCase(const PlanningCase& c) {
  if (!c.end_effector) throw std::invalid_argument("naiveBaselineCase: the case has no end-effector target");
  PlanningCase b = c;
  b.name = c.name + " (naive baseline)";
  const EndEffectorTarget& ee = *c.end_effector;
  for (PlanningProblem* p : {&b.search_problem, &b.refine_problem}) {
    const BezierFormulation& f = p->formulation;
    p->formulation = f.kind() == BezierFormulation::Kind::Paper ? BezierFormulation::paper(f.q0(), ee.naive_qf)
                                                                : BezierFormulation::general(f.q0(), ee.naive_qf, f.degree());
  }
  b.options.fitness.w_ee_angle = 0;
  b.options.fitness.w_ee_position = 0;
  b.options.refine.constrain_end_effector_position = false;
  b.options.refine.constrain_end_effector_attitude = false;
  b.options.refine.progress = nullptr;
  b.options.search.common().progress = nullptr;
  b.end_effector->constrain = EndEffectorTarget::Constrain::None;
  return b;
}

}  // namespace aerom
