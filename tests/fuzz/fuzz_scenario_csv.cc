// The csv terms of scenario files (`{type: csv, file: F}`, signal.h): the
// table reader on arbitrary bytes. Beyond "only InputError", an accepted table
// must satisfy what the closed loop relies on: at least one row, finite
// numbers, strictly increasing times.
#include <cmath>

#include "fuzz_common.h"
#include "trms/io.h"
#include "trms/scenario.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return trms::fuzz::RunOne(data, size, ".csv", [](const std::string& p) {
    trms::SignalTerm term;
    term.type = trms::SignalTermType::kCsv;
    term.file = p;
    trms::ParseSignalCsvTable(trms::ReadFile(p), p, &term);
    if (term.table_t.empty() || term.table_t.size() != term.table_v.size()) std::abort();
    for (size_t i = 0; i < term.table_t.size(); ++i) {
      if (!std::isfinite(term.table_t[i]) || !std::isfinite(term.table_v[i])) std::abort();
      if (i > 0 && !(term.table_t[i] > term.table_t[i - 1])) std::abort();
    }
    // Evaluating the term anywhere (before, inside, after the table) is finite.
    for (double t : {-1e9, term.table_t.front(), 0.5 * (term.table_t.front() + term.table_t.back()),
                     term.table_t.back(), 1e9}) {
      if (!std::isfinite(term(t))) std::abort();
    }
  });
}
