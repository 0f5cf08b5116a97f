// Parses a case file with the installed aerom and prints the straight line's Gamma_1.
#include <cstdio>

#include "aerom/planning.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer CASE.yaml\n");
    return 2;
  }
  const aerom::PlanningCase c = aerom::loadPlanningCase(argv[1]);
  const Eigen::VectorXd x = c.refine_problem.formulation.straightLineDecision();
  const aerom::CostTerms<double> t = aerom::evaluateCostTerms(c.refine_problem, x.data());
  std::printf("%s %.12g\n", c.name.c_str(), t.gamma1);
  return t.gamma1 > 0 ? 0 : 1;
}
