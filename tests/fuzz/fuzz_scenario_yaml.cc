// Scenario files (scenario.h, signal.h); a scenario naming a plant file loads it
// relative to the scratch file's folder, which the fuzzer does not control.
#include "fuzz_common.h"
#include "trms/scenario.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return trms::fuzz::RunOne(data, size, ".yaml",
                            [](const std::string& p) { trms::LoadScenario(p); });
}
