// Ceres' own log lines (through glog) in trms's programs.
#pragma once

namespace trms {

// Ceres logs through glog, and before glog is initialised every line goes to
// stderr. Its projected line search (a bounded fit) logs ERROR lines such as
// "polynomial.cc: Failed to extract eigenvalues from companion matrix" on a
// degenerate interpolation it then handles by bisection: the fit's outcome
// and every failure are in its summary, which trms reports; the line tells a
// user nothing they can act on. Raises glog's threshold to FATAL, unless the
// user chose one (the environment variable GLOG_minloglevel, which glog reads
// as the default: GLOG_minloglevel=0 shows every line). Call once at the
// start of a program (the CLI, the Python module).
void QuietSolverLogging();

}  // namespace trms
