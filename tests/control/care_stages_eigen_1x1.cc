// The eigenvalue check and the failure diagnosis of the test-only
// FixedCareSolver<1, 1> (see care_instances.h).
#include "care_instances.h"

namespace trms {
namespace care_detail {
TRMS_CARE_EIGEN_STAGES(, 1, 1);
}  // namespace care_detail
}  // namespace trms
