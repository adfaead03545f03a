// The CARE solver's input checks and robust path (ordered QZ of the
// Hamiltonian pencil) for the dynamic workspace, compiled here once (see the note
// above the declarations in care_impl.h).
#include "care_impl.h"

namespace trms {
namespace care_detail {
template Outcome Validate(DynamicWorkspace&, const CareOptions&);
template Outcome SchurSolve(DynamicWorkspace&, const CareOptions&);
}  // namespace care_detail
}  // namespace trms
