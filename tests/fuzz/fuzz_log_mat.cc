// The MAT-file log reader (trms/mat_log.h) on arbitrary bytes, with and
// without a column mapping. Parsing the MAT container itself is libmatio's
// (and HDF5's for v7.3); the harness checks that trms turns whatever matio
// returns into a Log or an InputError.
#include "fuzz_common.h"
#include "trms/mat_log.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return trms::fuzz::RunOne(data, size, ".mat", [size](const std::string& p) {
    trms::LogReadOptions o;
    o.require_state = (size % 2) == 0;
    const trms::MatColumnMap map =
        (size % 3) == 0 ? trms::MatColumnMap()
                        : trms::ParseMatColumnMap("t=simin:1,tau_m=simin:2,tau_t=simin:3,"
                                                  "alpha_v=yout:1,alpha_h=yout.signals(2).values");
    trms::ReadMatLog(p, map, o);
  });
}
