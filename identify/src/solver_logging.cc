#include "trms/solver_logging.h"

#include <cstdlib>

#include <glog/logging.h>

namespace trms {

void QuietSolverLogging() {
  if (std::getenv("GLOG_minloglevel") != nullptr) return;  // the user's choice
  FLAGS_minloglevel = google::GLOG_FATAL;
}

}  // namespace trms
