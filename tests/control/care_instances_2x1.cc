// Test-only instantiation of the fixed-size CARE solver for two states and
// one input (see care_instances.cc).
#include "care_instances.h"

namespace trms {
template class FixedCareSolver<2, 1>;
}  // namespace trms
