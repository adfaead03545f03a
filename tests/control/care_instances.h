// The test-only fixed-size CARE solvers FixedCareSolver<1, 1>
// (care_instances.cc) and <2, 1> (care_instances_2x1.cc). As for the
// library's <6, 2> (see the note on the cold stages in care_impl.h), the
// cold stages of each workspace compile in units of their own,
// care_stages_{schur,eigen}_{1x1,2x1}.cc: in one unit with the class, the
// <2, 1> solver took 56.7 s and 1517 MiB of compiler memory (issue 11's limit
// is 60 s and 1.5 GB per unit); split, the six units build in parallel.
#pragma once

#include "care_impl.h"

namespace trms {
namespace care_detail {

// The cold stages of Workspace<N, M>, in two groups as in the library's
// stage units: PREFIX `extern` declares them (below), empty instantiates them
// (care_stages_*.cc).
#define TRMS_CARE_SCHUR_STAGES(PREFIX, N, M)                             \
  PREFIX template Outcome Validate(Workspace<N, M>&, const CareOptions&); \
  PREFIX template Outcome SchurSolve(Workspace<N, M>&, const CareOptions&)
#define TRMS_CARE_EIGEN_STAGES(PREFIX, N, M)                          \
  PREFIX template Outcome CheckClosedLoopEigenvalues(Workspace<N, M>&); \
  PREFIX template Outcome Diagnose(Workspace<N, M>&, Outcome)

TRMS_CARE_SCHUR_STAGES(extern, 1, 1);
TRMS_CARE_EIGEN_STAGES(extern, 1, 1);
TRMS_CARE_SCHUR_STAGES(extern, 2, 1);
TRMS_CARE_EIGEN_STAGES(extern, 2, 1);

}  // namespace care_detail
}  // namespace trms
