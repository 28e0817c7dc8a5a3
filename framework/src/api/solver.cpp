#include "teflow/api/solver.hpp"

namespace teflow {

Solver::~Solver() = default;

}  // namespace teflow
