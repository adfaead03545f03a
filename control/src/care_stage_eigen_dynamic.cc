// The CARE solver's eigenvalue-based stages for the dynamic workspace: the stabilising check
// by the closed-loop eigenvalues and the diagnosis of a failed solve (the PBH
// stabilisability test, complex SVDs). Compiled here, once (see the note
// above the declarations in care_impl.h).
#include "care_impl.h"

namespace trms {
namespace care_detail {
template Outcome CheckClosedLoopEigenvalues(DynamicWorkspace&);
template Outcome Diagnose(DynamicWorkspace&, Outcome);
}  // namespace care_detail
}  // namespace trms
