// Test-only instantiations of the fixed-size CARE solver: the library ships
// the controller's <6, 2> (control/src/care_fixed.cc); care_test.cc also
// checks the scalar and the 2-state cases.
#include "care_impl.h"

namespace trms {
template class FixedCareSolver<1, 1>;
template class FixedCareSolver<2, 1>;
}  // namespace trms
