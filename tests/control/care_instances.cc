// Test-only instantiation of the fixed-size CARE solver for the scalar case:
// the library ships the controller's <6, 2> (control/src/care_fixed.cc);
// the CARE tests also check <1, 1> and <2, 1> (care_instances_2x1.cc), each in
// a translation unit of its own so that they compile in parallel.
#include "care_instances.h"

namespace trms {
template class FixedCareSolver<1, 1>;
}  // namespace trms
