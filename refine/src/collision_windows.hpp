#pragma once
// The refine's collision constraint d(t) >= margin at the distance's minima, as constraints that
// follow the iterate: CollisionWindows. Private to aerom::refine (refine.cpp); tests/test_refine.cpp
// checks its rows against dense samples and its gradients against central differences.
//
// As TorqueWindows does for the torques: t in [0, T] is cut into equal windows, and per group and
// window there is one row
//     g = bound - min_window d_group(t; x),   bound = margin (1 + tightening),
// where a group is a pair of bodies (the smallest distance of their shapes' pairs) or a body and
// an obstacle, so that the rows do not grow with the number of shapes. The window's minimum comes
// from kSamplesPerWindow + 1 samples, then Brent on every local minimum of the samples within
// reach (polishSampledMinima, cost/sampled_minimum.hpp), the least kept. At the
// minimizer t* the gradient is -dd/dx (Danskin), from the nearest points (collision.hpp):
//   self pair:      dd/dx = dd/dq W0(u*), the decision basis of q at u* = t*/T;
//   obstacle pair:  dd/dx = dd/dq W0(u*) + dd/dtheta Theta(t*) + dd/dp_B dp_B/dx(t*), the base
//                   pose's derivatives from basePoseJacobians (cost.hpp, Magnus6). With another
//                   fixed-step method (a case whose integrator is rk4, lie or magnus4) they are
//                   left out: the row keeps its exact value, its gradient holds the base still.
// The base pose of obstacle pairs at a sample comes from the problem's fixed-step integrator
// landing on every sample, and between samples from one step of it from the sample before.
// A group whose samples all stay beyond kFarFactor * bound is far from binding: it is not polished,
// its row is bound - (that bounding distance), negative, with a zero gradient (inactive in SLSQP's
// QP), which keeps an evaluation's cost to the groups that matter. A pair's bound at a sample may
// come from its lower bound at that sample in the evaluation before, less how far its shapes have
// moved since (DistanceAnchors, collision.hpp), which moves only such a far row's negative value:
// every distance within reach is FCL's.
// The PlanningProblem is borrowed: it must outlive the CollisionWindows.
#include "aerom/cost/sampled_minimum.hpp"

#include "window_rows.hpp"

namespace aerom::detail {

class CollisionWindows final : public WindowRows {
 public:
  static constexpr int kSamplesPerWindow = 8;
  static constexpr double kFarFactor = 3.0;

  // The groups are the collision model's (CollisionModel::pairGroups): a pair of bodies, or a body
  // and an obstacle, each with its pairs of shapes.
  CollisionWindows(const PlanningProblem& p, int windows, double tightening)
      : WindowRows(p, windows, tightening), groups_(p.collision ? &p.collision->pairGroups() : nullptr) {
    if (groups_)
      for (const Group& g : *groups_) obstacles_ = obstacles_ || g.body_b < 0;
  }

  // Rows: per group (in the order of their first pair), per window.
  int size() const override { return groups_ ? windows_ * static_cast<int>(groups_->size()) : 0; }
  std::vector<double> tolerances() const override {
    return std::vector<double>(size(), 0.5 * tightening_ * p_.collision_margin);
  }
  std::vector<double> relaxations() const override { return std::vector<double>(size(), 0.0); }  // kept
  std::vector<double> certifiedRelaxations(const LimitCertificate&) const override { return relaxations(); }

 private:
  using Group = CollisionModel::PairGroup;

  double bound() const { return p_.collision_margin * (1 + tightening_); }

  // Distances of every pair at t (or of one group's), with the base pose (R, p_B).
  void distancesAt(const BezierTrajectory<double>& traj, double t, const BasePose<double>& pose, CollisionData& data,
                   const Group* group = nullptr, DistanceAnchors* anchors = nullptr) const {
    VecX<double> q(p_.model().nq());
    traj.evaluate(t, &q);
    computeDistances(p_.model(), *p_.collision, data, q, basePlacement(pose), kFarFactor * bound(),
                     group ? &group->pairs : nullptr, anchors);
  }
  static double groupDistance(const Group& g, const CollisionData& data, int* which = nullptr) {
    double best = HUGE_VAL;
    for (int k : g.pairs)
      if (data.pairs[k].distance < best) {
        best = data.pairs[k].distance;
        if (which) *which = k;
      }
    return best;
  }

  void compute(const double* x, double* g, double* J) const override {
    if (!groups_) return;  // no collision model: no rows
    const int nx = p_.decisionSize(), per = p_.formulation.pointsPerJoint(), n = p_.model().nq();
    const BezierTrajectory<double> traj(p_.formulation.controlPoints(x), p_.T);
    const int samples = windows_ * kSamplesPerWindow;
    std::vector<double> times(samples + 1);
    for (int k = 0; k <= samples; ++k) times[k] = k == samples ? p_.T : p_.T * k / samples;
    BaseTwistSignal<double> twist(p_.model(), traj, p_.mode);
    const bool moving = obstacles_ && p_.mode != BaseMode::Fixed;
    std::vector<BasePose<double>> poses(times.size(), p_.base_initial);
    Vec3<double> rg = Vec3<double>::Zero();
    if (moving) {
      poses = integrateFixedStepThrough(twist, p_.base_initial, p_.integrator.kind, times, p_.T / p_.integrator.steps);
      rg = systemCom(twist, 0.0, p_.base_initial);
    }
    // The pose at any t: one step from the sample at or before it.
    const auto poseAt = [&](double t) {
      const int k = std::clamp(static_cast<int>(std::floor(t / p_.T * samples)), 0, samples);
      BasePose<double> pose = poses[k];
      if (moving && t > times[k]) fixedStep(twist, p_.integrator.kind, times[k], t - times[k], rg, pose);
      return pose;
    };
    // Self pairs do not depend on the base pose: only obstacle groups integrate to their times.
    const auto poseOf = [&](const Group& g, double t) { return g.body_b < 0 ? poseAt(t) : p_.base_initial; };
    CollisionData data(p_.model(), *p_.collision);
    const std::vector<Group>& groups_of = *groups_;
    const int groups = static_cast<int>(groups_of.size());
    std::vector<double> sampled(static_cast<size_t>(groups) * (samples + 1));  // group-major
    // Each sample's pairs are bounded also by their lower bounds at the same sample in the
    // evaluation before (DistanceAnchors; x moves little from one iterate to the next): a pair that
    // stays beyond the reach kFarFactor * bound needs no FCL query, and one within it is computed
    // as before.
    anchors_.resize(samples + 1);
    for (int k = 0; k <= samples; ++k) {
      distancesAt(traj, times[k], poses[k], data, nullptr, &anchors_[k]);
      for (int gi = 0; gi < groups; ++gi) sampled[static_cast<size_t>(gi) * (samples + 1) + k] = groupDistance(groups_of[gi], data);
    }
    struct Minimum {
      int row, pair;
      double t;
    };
    std::vector<Minimum> polished;
    for (int gi = 0; gi < groups; ++gi) {
      const double* d = sampled.data() + static_cast<size_t>(gi) * (samples + 1);
      for (int w = 0; w < windows_; ++w) {
        const int row = gi * windows_ + w, k0 = w * kSamplesPerWindow, k1 = (w + 1) * kSamplesPerWindow;
        // The row is the least of the window's polished minima, every sample that is a local
        // minimum of the samples within reach of the bound (sampled_minimum.hpp).
        const double sampled_min = *std::min_element(d + k0, d + k1 + 1);
        g[row] = bound() - sampled_min;
        if (sampled_min > kFarFactor * bound()) continue;  // far from binding: no gradient
        double best = HUGE_VAL, best_t = 0;
        int best_pair = -1;
        // The group's distance at t and its pair. Brent's probes are kept, so that the minimum it
        // returns (one of them) is not computed again.
        struct Probe {
          double t, value;
          int pair;
          bool bound_only;
        };
        const auto probeAt = [&](double t) {
          distancesAt(traj, t, poseOf(groups_of[gi], t), data, &groups_of[gi]);
          Probe at{t, 0.0, -1, false};
          at.value = groupDistance(groups_of[gi], data, &at.pair);
          at.bound_only = at.pair >= 0 && data.pairs[at.pair].bound_only;
          return at;
        };
        std::vector<Probe> probes;
        polishSampledMinima(
            times.data(), d, k0, k1, 60,
            [&](double t) {
              probes.push_back(probeAt(t));
              return probes.back().value;
            },
            [&](int k) { return d[k] <= kFarFactor * bound(); },
            [&](double t, double) {
              // The pair at t, and its exact distance (a bound-only pair cannot hold the row).
              const auto probe = std::find_if(probes.rbegin(), probes.rend(), [&](const Probe& p) { return p.t == t; });
              const Probe at = probe != probes.rend() ? *probe : probeAt(t);
              if (at.value < best && at.pair >= 0 && !at.bound_only) {
                best = at.value;
                best_t = t;
                best_pair = at.pair;
              }
            });
        if (best_pair < 0) continue;  // every minimum a bound only: the sampled row, no gradient
        g[row] = bound() - best;
        polished.push_back({row, best_pair, best_t});
      }
    }
    // Gradients at the minimizers; obstacle rows need the base pose's derivatives there.
    std::vector<double> obstacle_times;
    for (const Minimum& m : polished)
      if (p_.collision->pairs()[m.pair].obstacle) obstacle_times.push_back(m.t);
    std::sort(obstacle_times.begin(), obstacle_times.end());
    obstacle_times.erase(std::unique(obstacle_times.begin(), obstacle_times.end()), obstacle_times.end());
    const std::vector<BasePoseJacobian> base =
        obstacle_times.empty() || !costJacobiansAvailable(p_) ? std::vector<BasePoseJacobian>{}
                                                              : basePoseJacobians(p_, x, obstacle_times);
    for (const Minimum& m : polished) {
      const bool obstacle = p_.collision->pairs()[m.pair].obstacle;
      // Self pairs ignore the pose; an obstacle row takes it from its derivatives' integration.
      BasePose<double> pose = p_.base_initial;
      const BasePoseJacobian* bj = nullptr;
      if (obstacle && !base.empty()) {
        const size_t at = std::lower_bound(obstacle_times.begin(), obstacle_times.end(), m.t) - obstacle_times.begin();
        bj = &base[at];
        pose = bj->pose;
      } else if (obstacle) {
        pose = poseAt(m.t);
      }
      const std::vector<int> one{m.pair};
      VecX<double> q(n);
      traj.evaluate(m.t, &q);
      computeDistances(p_.model(), *p_.collision, data, q, basePlacement(pose), kFarFactor * bound(), &one);
      if (data.pairs[m.pair].bound_only) continue;
      const DistanceGradient dg = distanceGradient(p_.model(), *p_.collision, data, m.pair, basePlacement(pose));
      const DecisionBasis b0 = p_.formulation.basis(p_.T, 0, std::clamp(m.t / p_.T, 0.0, 1.0));
      double* row = J + static_cast<size_t>(m.row) * nx;
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < per; ++k) row[j * per + k] = -dg.dq[j] * b0.w[k];
      if (bj) {
        const Eigen::RowVectorXd base_part = dg.dtheta * bj->attitude + dg.dposition * bj->position;
        for (int d = 0; d < nx; ++d) row[d] -= base_part[d];
      }
    }
  }

  const std::vector<Group>* groups_;  // the collision model's; null without one
  bool obstacles_ = false;
  mutable std::vector<DistanceAnchors> anchors_;  // per sample, from the evaluations before
};

}  // namespace aerom::detail
