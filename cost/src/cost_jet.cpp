// The Jet instantiation of the cost terms, alone in its translation unit (it is the slow one to compile).
#include "cost_terms_impl.hpp"

namespace aerom {
template CostTerms<CostJet> evaluateCostTerms<CostJet>(const PlanningProblem&, const RobotModelTpl<CostJet>&,
                                                       const CostJet*);
}
