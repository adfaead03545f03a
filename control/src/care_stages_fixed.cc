// The CARE solver's cold stages for the controller's fixed workspace -- the input checks, the
// robust path (ordered QZ of the Hamiltonian pencil), the stabilising check by
// the closed-loop eigenvalues and the diagnosis of a failed solve (PBH) --
// compiled here, once (see the note above TRMS_CARE_COLD_STAGES in care_impl.h).
#include "care_impl.h"

namespace trms {
namespace care_detail {
TRMS_CARE_COLD_STAGES(, FixedWorkspace62);
}  // namespace care_detail
}  // namespace trms
