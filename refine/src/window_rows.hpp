#pragma once
// What the refine's window constraints share (limit_windows.hpp, torque_windows.hpp,
// collision_windows.hpp): rows
// g(x) <= 0 with their Jacobian, computed together at one x and cached, since NLopt asks for the
// values and the rows at the same point and the progress record for the values again. Private to
// aerom::refine. The PlanningProblem is borrowed: it must outlive the rows.
#include "aerom/cost.hpp"
#include "aerom/refine.hpp"

#include <algorithm>
#include <vector>

namespace aerom::detail {

class WindowRows {
 public:
  virtual ~WindowRows() = default;
  virtual int size() const = 0;
  // NLopt's tolerance per row (a row may exceed its tightened bound by up to this).
  virtual std::vector<double> tolerances() const = 0;
  // Per row, how far its bound moves, in the row's units, when the actuator limits are raised by
  // the fraction e (the least-excess solve, refine.cpp: g(x) - e r <= 0): the velocity,
  // acceleration or torque limit (raised to (1 + e) times itself); 0 for a geometric row, which is
  // kept (a position limit, the joint's range; the collision margin).
  virtual std::vector<double> relaxations() const = 0;
  // Per row, how far its bound moves, in the row's units, when each actuator limit is raised by its
  // own factor e_i in `c` (relaxations() times the factor of the row's joint and limit; 0 for a
  // geometric row). `c`'s per-joint factors must be filled (an unattainable certificate's).
  virtual std::vector<double> certifiedRelaxations(const LimitCertificate& c) const = 0;
  int windows() const { return windows_; }

  // g (size()) and, when jac is not null, its rows (size() x n, row-major; columns past the
  // decision vector, such as an epigraph variable, are zero).
  void evaluate(const double* x, double* g, double* jac, int n) const {
    const int nx = p_.decisionSize();
    if (!(cached_ && std::equal(x, x + nx, x_.data()))) {
      g_.assign(size(), 0.0);
      J_.assign(static_cast<size_t>(size()) * nx, 0.0);
      compute(x, g_.data(), J_.data());
      x_.assign(x, x + nx);
      cached_ = true;
    }
    std::copy(g_.begin(), g_.end(), g);
    if (jac)
      for (int r = 0; r < size(); ++r) {
        std::copy(J_.data() + static_cast<size_t>(r) * nx, J_.data() + static_cast<size_t>(r + 1) * nx,
                  jac + static_cast<size_t>(r) * n);
        std::fill(jac + static_cast<size_t>(r) * n + nx, jac + static_cast<size_t>(r + 1) * n, 0.0);
      }
  }
  // The largest row (0 without rows).
  double maxExcess(const Eigen::VectorXd& x) const {
    if (size() == 0) return 0.0;
    std::vector<double> g(size());
    evaluate(x.data(), g.data(), nullptr, 0);
    return *std::max_element(g.begin(), g.end());
  }

 protected:
  WindowRows(const PlanningProblem& p, int windows, double tightening) : p_(p), windows_(windows), tightening_(tightening) {}
  // Fills g (size()) and J (size() x decisionSize(), row-major, zeroed) at x.
  virtual void compute(const double* x, double* g, double* J) const = 0;
  void invalidate() { cached_ = false; }

  const PlanningProblem& p_;
  const int windows_;
  const double tightening_;

 private:
  mutable bool cached_ = false;
  mutable std::vector<double> x_, g_, J_;
};

}  // namespace aerom::detail
