// `trms care` problem files (care_io.h), then the solver on what parses: any
// n, m a file may give, so a hostile size must be rejected, not allocated.
#include "fuzz_common.h"
#include "trms/care.h"
#include "trms/care_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return trms::fuzz::RunOne(data, size, ".json", [](const std::string& p) {
    const trms::CareProblem problem = trms::LoadCareProblem(p);
    if (problem.A.rows() <= 12) {
      const trms::CareResult r = trms::SolveCare(problem.A, problem.B, problem.Q, problem.R);
      (void)r;
    }
  });
}
