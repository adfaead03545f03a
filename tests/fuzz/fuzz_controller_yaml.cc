// Controller files (controller_config.h) and their optional tuning section (tuning.h).
#include "fuzz_common.h"
#include "trms/controller_config.h"
#include "trms/tuning.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return trms::fuzz::RunOne(data, size, ".yaml", [](const std::string& p) {
    trms::LoadControllerConfig(p);
    trms::TuningBounds b;
    trms::LoadTuningBounds(p, &b);
  });
}
