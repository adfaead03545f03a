// The input checks and the robust (Schur) path of the test-only
// FixedCareSolver<1, 1> (see care_instances.h).
#include "care_instances.h"

namespace trms {
namespace care_detail {
TRMS_CARE_SCHUR_STAGES(, 1, 1);
}  // namespace care_detail
}  // namespace trms
