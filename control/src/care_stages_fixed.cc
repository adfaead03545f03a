// The CARE solver's cold stages for the controller's fixed workspace: the input checks, the
// robust path (ordered QZ of the Hamiltonian pencil), the stabilising check by
// the closed-loop eigenvalues and the diagnosis of a failed solve (PBH).
// Compiled here, once (see the note above the declarations in care_impl.h).
#include "care_impl.h"

namespace trms {
namespace care_detail {
template Outcome Validate(FixedWorkspace62&, const CareOptions&);
template Outcome SchurSolve(FixedWorkspace62&, const CareOptions&);
template Outcome CheckClosedLoopEigenvalues(FixedWorkspace62&);
template Outcome Diagnose(FixedWorkspace62&, Outcome);
}  // namespace care_detail
}  // namespace trms
