// Identification reports as `trms validate --report-from` and `trms tune
// --robust` read them (plant_sampler.h), then one draw from what loads.
#include "fuzz_common.h"
#include "trms/plant_sampler.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return trms::fuzz::RunOne(data, size, ".json", [](const std::string& p) {
    const trms::PlantDistribution d = trms::LoadPlantDistribution(p);
    (void)trms::DrawPlant(d, 1, 0);
  });
}
