// The controller's allocation-free CARE solver, FixedCareSolver<6, 2> (the
// TRMS's 6 states and 2 inputs), in a translation unit of its own so that the
// fixed-size and the dynamic instantiations compile in parallel. Other sizes:
// instantiate FixedCareSolver<N, M> the same way (the tests do for <1,1>, <2,1>).
#include "care_impl.h"

namespace trms {
template class FixedCareSolver<6, 2>;
}  // namespace trms
