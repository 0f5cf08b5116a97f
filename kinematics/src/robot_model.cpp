// Model edits and the scale check (robot_model.hpp).
#include "aerom/kinematics/robot_model.hpp"

#include <Eigen/Eigenvalues>

#include "format.hpp"

namespace aerom {

using detail::fmt;

Vec3<double> principalMoments(const Mat3<double>& inertia) {
  Eigen::SelfAdjointEigenSolver<Mat3<double>> es(inertia, Eigen::EigenvaluesOnly);
  return es.eigenvalues();
}

double reachBound(const RobotModel& m) {
  double reach = m.link_to_end_effector.t.norm();
  for (std::size_t i = 0; i < m.joints.size(); ++i) reach += m.joints[i].parent_to_joint.t.norm() + m.links[i].com.norm();
  return reach;
}

std::string scaleProblem(const RobotModel& m) {
  const double reach = reachBound(m);
  double inertia = m.base.inertia.norm();
  for (const auto& link : m.links) inertia += link.inertia.norm();
  const double mass = m.totalMass();
  if (std::isfinite(reach) && std::isfinite(mass) && std::isfinite(inertia + mass * reach * reach)) return "";
  return "too large for doubles: total mass " + fmt(mass) + " kg, reach bound " + fmt(reach) +
         " m (the sum of the chain's offsets), so positions or inertias can overflow";
}

namespace {

RobotModel checked(RobotModel m, const char* what) {
  const std::string problem = scaleProblem(m);
  if (!problem.empty()) throw std::invalid_argument(std::string(what) + ": the robot would be " + problem);
  return m;
}

}  // namespace

RobotModel withPayload(const RobotModel& model, double mass) {
  if (!(mass >= 0) || !std::isfinite(mass)) throw std::invalid_argument("withPayload: mass must be finite and >= 0");
  if (model.links.empty()) throw std::invalid_argument("withPayload: the model has no links");
  RobotModel out = model;
  BodyInertia<double>& b = out.links[static_cast<size_t>(model.endEffectorBody() - 1)];
  const Vec3<double> pe = model.link_to_end_effector.t;
  const double total = b.mass + mass;
  const Vec3<double> com = (b.mass * b.com + mass * pe) / total;
  auto shift = [](double m, const Vec3<double>& d) {
    return Mat3<double>(m * (d.squaredNorm() * Mat3<double>::Identity() - d * d.transpose()));
  };
  b.inertia = b.inertia + shift(b.mass, b.com - com) + shift(mass, pe - com);
  b.com = com;
  b.mass = total;
  return checked(std::move(out), "withPayload");
}

RobotModel withBody(const RobotModel& model, int index, const BodyChange& change) {
  if (index < 0 || index > model.nq())
    throw std::invalid_argument("withBody: index must be 0 (base) .. " + std::to_string(model.nq()) + ", got " +
                                std::to_string(index));
  RobotModel out = model;
  BodyInertia<double>& b = index == 0 ? out.base : out.links[index - 1];
  if (change.mass) {
    if (!(*change.mass > 0) || !std::isfinite(*change.mass))
      throw std::invalid_argument("withBody: mass must be > 0 and finite, got " + fmt(*change.mass));
    b.mass = *change.mass;
  }
  if (change.com) {
    if (index == 0) throw std::invalid_argument("withBody: com: the base CoM is the origin of frame B by definition");
    if (!change.com->allFinite()) throw std::invalid_argument("withBody: com: not finite");
    b.com = *change.com;
  }
  if (change.inertia) {
    const Mat3<double>& I = *change.inertia;
    if (!I.allFinite() || (I - I.transpose()).cwiseAbs().maxCoeff() > 1e-12 * I.cwiseAbs().maxCoeff())
      throw std::invalid_argument("withBody: inertia must be finite and symmetric");
    const double smallest = principalMoments(I)(0);
    if (!(smallest > 0))
      throw std::invalid_argument("withBody: inertia must be positive definite (smallest principal moment " +
                                  fmt(smallest) + " kg m^2)");
    b.inertia = I;
  }
  return checked(std::move(out), "withBody");
}

}  // namespace aerom
