// leastLimitScales: one linear program per joint, by GLPK (limit_scale.hpp gives the program).
#include "aerom/refine/limit_scale.hpp"

#include <glpk.h>

#include <Eigen/QR>

#include <cmath>
#include <stdexcept>
#include <string>

namespace aerom {

bool JointLimitScale::unattainable() const { return lower > 1 + kLimitScaleTolerance; }

namespace {

// A GLPK problem freed on every path, and the thread's GLPK environment with it: GLPK keeps one per
// thread (thread-local), which a worker thread that ends would otherwise leave allocated.
struct GlpkProblem {
  glp_prob* lp = glp_create_prob();
  GlpkProblem() = default;
  GlpkProblem(const GlpkProblem&) = delete;
  GlpkProblem& operator=(const GlpkProblem&) = delete;
  ~GlpkProblem() {
    glp_delete_prob(lp);
    glp_free_env();
  }
};

// One row of the LP: |a . z - beta| <= s.
struct LpRow {
  Eigen::VectorXd a;
  double beta;
};

// The LP min s s.t. |a_r . z - beta_r| <= s over (z, s), by GLPK's dual simplex from the standard
// basis (every row basic, z and s nonbasic at 0), which is dual feasible: the objective's one
// coefficient, s's 1, is >= 0. Returns whether it solved; the optimum in `value`, its z in `z`.
bool solveLp(const std::vector<LpRow>& rows, double& value, Eigen::VectorXd& z) {
  const int per = static_cast<int>(rows.front().a.size());
  glp_term_out(GLP_OFF);
  GlpkProblem prob;
  glp_prob* lp = prob.lp;
  glp_set_obj_dir(lp, GLP_MIN);
  glp_add_cols(lp, per + 1);
  for (int k = 1; k <= per; ++k) glp_set_col_bnds(lp, k, GLP_FR, 0.0, 0.0);
  glp_set_col_bnds(lp, per + 1, GLP_LO, 0.0, 0.0);
  glp_set_obj_coef(lp, per + 1, 1.0);
  glp_add_rows(lp, 2 * static_cast<int>(rows.size()));
  std::vector<int> ia(1), ja(1);
  std::vector<double> ar(1);
  int row = 0;
  for (const LpRow& r : rows) {
    for (const double sign : {+1.0, -1.0}) {
      ++row;
      glp_set_row_bnds(lp, row, GLP_UP, 0.0, sign * r.beta);
      for (int k = 0; k < per; ++k) {
        ia.push_back(row);
        ja.push_back(k + 1);
        ar.push_back(sign * r.a[k]);
      }
      ia.push_back(row);
      ja.push_back(per + 1);
      ar.push_back(-1.0);
    }
  }
  glp_load_matrix(lp, static_cast<int>(ia.size()) - 1, ia.data(), ja.data(), ar.data());
  glp_smcp parm;
  glp_init_smcp(&parm);
  parm.msg_lev = GLP_MSG_OFF;
  parm.meth = GLP_DUALP;
  glp_std_basis(lp);
  const int rc = glp_simplex(lp, &parm);
  if (rc != 0 || glp_get_status(lp) != GLP_OPT) return false;
  value = glp_get_obj_val(lp);
  z.resize(per);
  for (int k = 0; k < per; ++k) z[k] = glp_get_col_prim(lp, k + 1);
  return std::isfinite(value) && z.allFinite();
}

// Joint i's rows in x (its decision entries): a = w / limit, beta = -c_i / limit at (u, d).
LpRow jointRow(const BezierFormulation& f, double T, int i, const double limit[3], double u, int d) {
  const DecisionBasis b = f.basis(T, d, u);
  return {b.w / limit[d], -b.c[i] / limit[d]};
}

// The exchange rounds: the LP on K uniform samples of each limited derivative, then on those and
// the places where its curve peaks, until the curve's exact peaks (an upper bound) are within
// kLimitScaleExchangeRtol of the LP's optimum, or a round fails or stalls. The LP is solved in the
// variables z = R x, with Q R the QR factorization of the first round's rows: its rows are then
// orthonormal columns' entries, where those in x, Bernstein weights of a degree up to 24, are
// conditioned like 2^m and defeat a double simplex from degree 16 on.
JointLimitScale solveJoint(const BezierFormulation& f, double T, const JointLimits& L, int i, int samples, bool tight) {
  const int per = f.pointsPerJoint();
  const double limit[3] = {HUGE_VAL, L.qdot_max.size() ? L.qdot_max[i] : HUGE_VAL,
                           L.qddot_max.size() ? L.qddot_max[i] : HUGE_VAL};
  JointLimitScale out;
  out.joint = i;
  out.upper = HUGE_VAL;
  // The curve of the joint's entries xi, the other joints' left at the straight line (irrelevant).
  Eigen::VectorXd x = f.straightLineDecision();
  // A curve's exact peaks |qdot|, |qddot| (index d) and where they are; the lowest factor so far
  // and its curve's peaks kept in `out` (the straight line is a curve too).
  struct Peaks {
    double abs[3] = {0, 0, 0}, u[3] = {0, 0, 0};
  };
  auto measure = [&](const Eigen::VectorXd& xi) {
    x.segment(i * per, per) = xi;
    const auto bounds = BezierTrajectory<double>(f.controlPoints(x.data()), T).exactBounds(i);
    Peaks p;
    const Interval* range[3] = {nullptr, &bounds.qdot, &bounds.qddot};
    double upper = 0;
    for (int d = 1; d <= 2; ++d)
      if (std::isfinite(limit[d])) {
        p.abs[d] = range[d]->absMax();
        p.u[d] = range[d]->uAbsMax();
        upper = std::max(upper, p.abs[d] / limit[d]);
      }
    if (upper < out.upper) {
      out.upper = upper;
      out.peak_qdot = p.abs[1];
      out.peak_qddot = p.abs[2];
    }
    return p;
  };
  measure(Eigen::VectorXd(x.segment(i * per, per)));  // the straight line: where it keeps the limits, no LP
  auto decided = [&] { return !tight && (out.upper <= 1 || out.unattainable()); };
  if (decided()) return out;
  // At least 2 per samples, so that the first rows have full rank (each free control point moves
  // the curve's derivatives: their Bernstein weights at per distinct u are independent), and more
  // than interpolation can zero.
  const int first = std::max(samples, 2 * per);
  std::vector<LpRow> rows;
  for (int k = 1; k <= first; ++k)
    for (int d = 1; d <= 2; ++d)
      if (std::isfinite(limit[d])) rows.push_back(jointRow(f, T, i, limit, static_cast<double>(k) / (first + 1), d));
  Eigen::MatrixXd A(rows.size(), per);
  for (size_t r = 0; r < rows.size(); ++r) A.row(r) = rows[r].a.transpose();
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
  const Eigen::MatrixXd R = qr.matrixQR().topRows(per).triangularView<Eigen::Upper>();
  // Not expected (full rank above), but a singular R would make z meaningless: no bound then.
  const double diagonal = R.diagonal().cwiseAbs().maxCoeff();
  const bool full_rank = R.diagonal().cwiseAbs().minCoeff() > 1e-12 * diagonal;
  // a . x = (R^-T a) . z
  auto toZ = [&](LpRow r) {
    r.a = R.transpose().triangularView<Eigen::Lower>().solve(r.a);
    return r;
  };
  if (!full_rank) return out;
  for (LpRow& r : rows) r = toZ(r);
  Eigen::VectorXd z;
  for (int round = 0; round < kLimitScaleExchangeRounds; ++round) {
    double value = 0;
    if (!solveLp(rows, value, z)) break;
    const double lower_before = out.lower, upper_before = out.upper;
    out.lower = std::max(out.lower, value);
    const Peaks p = measure(R.triangularView<Eigen::Upper>().solve(z));
    if (decided() || out.upper - out.lower <= kLimitScaleExchangeRtol * out.upper) break;
    // Stalled at the LP's accuracy: neither bound moved.
    if (round > 0 && out.lower <= lower_before && out.upper >= upper_before) break;
    for (int d = 1; d <= 2; ++d)
      if (std::isfinite(limit[d]) && p.abs[d] / limit[d] > value) rows.push_back(toZ(jointRow(f, T, i, limit, p.u[d], d)));
  }
  return out;
}

}  // namespace

std::vector<JointLimitScale> leastLimitScales(const BezierFormulation& f, double T, const JointLimits& L, int samples,
                                              bool tight) {
  if (samples < 2 || samples > 100000)
    throw std::invalid_argument("leastLimitScales: samples must be in [2, 100000], got " + std::to_string(samples));
  if (!(T > 0) || !std::isfinite(T)) throw std::invalid_argument("leastLimitScales: T must be > 0 and finite");
  const int n = f.joints();
  auto sized = [n](const Eigen::VectorXd& v) { return v.size() == 0 || v.size() == n; };
  if (!sized(L.qdot_max) || !sized(L.qddot_max))
    throw std::invalid_argument("leastLimitScales: the limits need one entry per joint (" + std::to_string(n) + ")");
  std::vector<JointLimitScale> out;
  if (f.kind() != BezierFormulation::Kind::General || f.freeEnd()) return out;
  for (int i = 0; i < n; ++i) {
    const bool limited = (L.qdot_max.size() && std::isfinite(L.qdot_max[i])) ||
                         (L.qddot_max.size() && std::isfinite(L.qddot_max[i]));
    if (limited) out.push_back(solveJoint(f, T, L, i, samples, tight));
  }
  return out;
}

}  // namespace aerom
