// The controller's allocation-free CARE solver, FixedCareSolver<6, 2> (the
// TRMS's 6 states and 2 inputs), in a translation unit of its own so that the
// fixed-size and the dynamic instantiations compile in parallel (care_impl.h
// declares it extern). Another size would be instantiated the same way, with
// its cold stages in units of their own; none is compiled (the tests embed
// small cases in 6-state, 2-input problems).
#include "care_impl.h"

namespace trms {
template class FixedCareSolver<6, 2>;
}  // namespace trms
