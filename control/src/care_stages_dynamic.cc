// The CARE solver's cold stages for the dynamic workspace: the input checks, the
// robust path (ordered QZ of the Hamiltonian pencil), the stabilising check by
// the closed-loop eigenvalues and the diagnosis of a failed solve (PBH).
// Compiled here, once (see the note above the declarations in care_impl.h).
#include "care_impl.h"

namespace trms {
namespace care_detail {
template Outcome Validate(DynamicWorkspace&, const CareOptions&);
template Outcome SchurSolve(DynamicWorkspace&, const CareOptions&);
template Outcome CheckClosedLoopEigenvalues(DynamicWorkspace&);
template Outcome Diagnose(DynamicWorkspace&, Outcome);
}  // namespace care_detail
}  // namespace trms
