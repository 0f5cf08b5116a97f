// How often FCL 0.7's GJK distance is not the distance, and whether collision.cpp's certificate
// catches it (docs/collision.md, "GJK's gap is certified"). FCL alone, not aerom: for random and
// axis-aligned placements of boxes, cylinders, capsules and spheres, the slab lower bound along
// each answer's own normal against the answer, for libccd, then (where that is off by more than
// the tolerance) GST_INDEP, then both on the second shape turned by 1e-7 rad.
// Usage: build/bench/bench_fcl_certificate [tolerance_m ...]   (default 1e-6 1e-7 1e-8 1e-9)
#include <fcl/narrowphase/detail/convexity_based_algorithm/minkowski_diff.h>
#include <fcl/narrowphase/distance.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <vector>

namespace {

using Shape = std::shared_ptr<fcl::CollisionGeometryd>;

double slabGap(const fcl::CollisionGeometryd& a, const fcl::Transform3d& fa, const fcl::CollisionGeometryd& b,
               const fcl::Transform3d& fb, const Eigen::Vector3d& n) {
  const auto support = [](const fcl::CollisionGeometryd& s, const fcl::Transform3d& T, const Eigen::Vector3d& d) {
    const Eigen::Vector3d local = T.linear().transpose() * d;
    return Eigen::Vector3d(T * fcl::detail::getSupport<double>(static_cast<const fcl::ShapeBased*>(&s), local));
  };
  return n.dot(support(b, fb, -n)) - n.dot(support(a, fa, n));
}

// The answer minus its lower bound (m; within rounding of 0 or above), or NaN where the shapes
// overlap or touch.
double excess(const Shape& a, const fcl::Transform3d& fa, const Shape& b, const fcl::Transform3d& fb,
              fcl::GJKSolverType solver, bool turned, double* distance) {
  fcl::Transform3d query = fb;
  if (turned) query.linear() = fb.linear() * Eigen::AngleAxisd(1e-7, Eigen::Vector3d(0.48, 0.6, 0.64)).toRotationMatrix();
  fcl::DistanceRequestd request;
  request.enable_nearest_points = true;
  request.gjk_solver_type = solver;
  request.distance_tolerance = 1e-10;
  fcl::DistanceResultd result;
  fcl::distance(a.get(), fa, b.get(), query, request, result);
  *distance = result.min_distance;
  if (!(result.min_distance > 1e-6)) return std::nan("");
  // A turned answer's point of b, carried back onto b as given: both points on the shapes.
  const Eigen::Vector3d pb = fb * (query.inverse() * result.nearest_points[1]);
  const Eigen::Vector3d ab = pb - result.nearest_points[0];
  const double upper = turned ? ab.norm() : result.min_distance;
  return upper - slabGap(*a, fa, *b, fb, ab.normalized());
}

// Uniform on SO(3) from this file's generator (Eigen's UnitRandom draws from std::rand).
Eigen::Matrix3d randomRotation(std::mt19937& rng) {
  std::normal_distribution<double> normal;
  Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
  return q.normalized().toRotationMatrix();
}

Eigen::Matrix3d quarterTurns(std::mt19937& rng) {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  for (int axis = 0; axis < 3; ++axis)
    R = R * Eigen::AngleAxisd((rng() % 4) * M_PI / 2, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
  return R;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> tolerances;
  for (int i = 1; i < argc; ++i) tolerances.push_back(std::atof(argv[i]));
  if (tolerances.empty()) tolerances = {1e-6, 1e-7, 1e-8, 1e-9};
  const std::vector<Shape> shapes = {std::make_shared<fcl::Boxd>(0.3, 0.2, 0.1), std::make_shared<fcl::Cylinderd>(0.04, 0.3),
                                     std::make_shared<fcl::Capsuled>(0.03, 0.2), std::make_shared<fcl::Sphered>(0.05),
                                     std::make_shared<fcl::Boxd>(1, 1, 1)};
  const char* names[] = {"box", "cylinder", "capsule", "sphere", "unit box"};
  const char* placements[] = {"random", "axis-aligned, unturned", "axis-aligned, quarter turns"};
  std::printf("| tolerance m | placements | libccd certified | largest libccd excess m | then GST_INDEP | then turned libccd | then turned GST_INDEP | none |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (const double tol : tolerances) {
    long total = 0, by[5] = {0, 0, 0, 0, 0};
    double worst = 0;
    for (size_t i = 0; i < shapes.size(); ++i)
      for (size_t j = i; j < shapes.size(); ++j)
        for (int mode = 0; mode < 3; ++mode) {
          std::mt19937 rng(5 + 97 * i + 13 * j + mode);
          std::uniform_real_distribution<double> uniform(-1, 1);
          for (int k = 0; k < 20000; ++k) {
            fcl::Transform3d fa = fcl::Transform3d::Identity(), fb = fcl::Transform3d::Identity();
            if (mode == 0) {
              fa.linear() = randomRotation(rng);
              fb.linear() = randomRotation(rng);
            } else if (mode == 2) {
              fa.linear() = quarterTurns(rng);
              fb.linear() = quarterTurns(rng);
            }
            fb.translation() = Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng)) * (k % 2 ? 0.5 : 3.0);
            if (mode > 0)
              for (int c = 0; c < 3; ++c)
                if (rng() % 2) fb.translation()[c] = 0;
            double d = 0;
            const double first = excess(shapes[i], fa, shapes[j], fb, fcl::GST_LIBCCD, false, &d);
            if (std::isnan(first)) continue;  // overlapping or touching
            ++total;
            worst = std::max(worst, first);
            int attempt = 0;
            double e = first;
            const fcl::GJKSolverType solvers[] = {fcl::GST_LIBCCD, fcl::GST_INDEP, fcl::GST_LIBCCD, fcl::GST_INDEP};
            while (e > tol && ++attempt < 4) {
              double di = 0;
              const double ei = excess(shapes[i], fa, shapes[j], fb, solvers[attempt], attempt >= 2, &di);
              if (!std::isnan(ei)) e = ei;
            }
            ++by[e > tol ? 4 : attempt];
            if (e > tol && by[4] <= 3)  // the first three of each tolerance
              std::printf("uncertified: %s / %s (%s), libccd %.9g m, excess %.3g m after all four; b at (%.17g, %.17g, %.17g)\n",
                          names[i], names[j], placements[mode], d, e, fb.translation().x(), fb.translation().y(),
                          fb.translation().z());
          }
        }
    std::printf("| %g | %ld | %ld | %.3g | %ld | %ld | %ld | %ld |\n", tol, total, by[0], worst, by[1], by[2], by[3], by[4]);
  }
  std::printf("\nshapes: box 0.3 x 0.2 x 0.1, cylinder r 0.04 l 0.3, capsule r 0.03 l 0.2, sphere r 0.05, unit box; every pair,\n"
              "%s; 20000 placements each, the second shape's centre within 0.5 or 3 m\n", "random, axis-aligned unturned and axis-aligned with quarter turns");
  return 0;
}
