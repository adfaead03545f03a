// Scalar time signals of the scenario files: references w(t) [rad] and
// disturbance torques d(t) [N m]. A signal is a sum of terms; in YAML it is a
// list of maps, each with a `type` key, or a bare number (a constant):
//
//   alpha_v:
//     - {type: sine, amplitude: 0.2, period: 20}
//     - {type: step, amplitude: 0.05, time: 30}
//   d_h: 0
//
// Terms (t in s; `phase` in rad; missing optional keys are 0):
//   constant  value                          v
//   step      amplitude, time                amplitude * [t >= time]
//   sine      amplitude, period [, phase, offset]
//                                            offset + amplitude sin(2 pi t / period + phase)
//   square    amplitude, period [, phase, offset]
//                                            offset + amplitude * (+1 if frac(t / period +
//                                            phase / (2 pi)) < 1/2, else -1): the sign of the
//                                            sine with the same period and phase, +1 from the
//                                            first half period on
//   pulse     amplitude, start, width        amplitude * [start <= t < start + width]
//   csv       file [, interpolation]         a table with the header `t,value` (t strictly
//                                            increasing, at least one row; the path is relative to
//                                            the scenario file). interpolation: `linear` (default)
//                                            joins the points by straight lines, `zoh` holds each
//                                            value until the next row's time. Before the first row
//                                            the first value holds, after the last row the last.
// Intervals are half-open [start, end), so a pulse on [15, 17) ends exactly at
// 17 s. Evaluation allocates nothing (the closed loop calls it inside the
// integrator's right-hand side).
//
// Derivatives (Eval, for the trajectory-aware target of rh_lqr.h): a signal
// and its first two time derivatives, with a prefilter time constant tau >= 0
// for the terms that jump. Constants and sines are smooth: their value and
// derivatives are analytic (tau plays no part). Every jump of J at a time
// T > 0 (steps, both edges of a pulse, the switches of a square wave, the rows
// of a `zoh` table) passes through the critically damped second-order
// prefilter 1/(tau s + 1)^2, started at rest on the signal's value at t = 0
// (jumps at T <= 0 have settled). With sigma = (t - T)/tau its response is,
// in closed form, for t >= T:
//   value  J [1 - (1 + sigma) e^-sigma],  rate  J sigma e^-sigma / tau,
//   second derivative  J (1 - sigma) e^-sigma / tau^2
// (nothing before T; jumps more than 40 tau ago are taken as settled, and a
// square wave sums at most its 10000 latest switches). tau = 0: the raw
// value, derivatives 0. A `linear` table's derivative is the slope of the
// segment containing t (0 before the first and after the last row), its
// second derivative 0.
#pragma once

#include <string>
#include <vector>

namespace trms {

enum class SignalTermType { kConstant, kStep, kSine, kSquare, kPulse, kCsv };
const char* SignalTermTypeName(SignalTermType t);  // "constant", "step", ...

struct SignalTerm {
  SignalTermType type = SignalTermType::kConstant;
  double value = 0;      // constant
  double amplitude = 0;  // step, sine, square, pulse
  double time = 0;       // step [s]
  double period = 1;     // sine, square [s], > 0
  double phase = 0;      // sine, square [rad]
  double offset = 0;     // sine, square
  double start = 0;      // pulse [s]
  double width = 0;      // pulse [s], > 0
  // csv: the table and how to join its points.
  std::string file;
  bool linear = true;    // false: zero-order hold
  std::vector<double> table_t, table_v;

  double operator()(double t) const;
  // out[0..2]: the (prefiltered) value and its first two derivatives at t.
  void Eval(double t, double tau, double out[3]) const;
};

class Signal {
 public:
  Signal() = default;
  explicit Signal(std::vector<SignalTerm> terms) : terms_(std::move(terms)) {}
  double operator()(double t) const;  // the sum of the terms; 0 with no terms
  // The sum of the terms' Eval: value, rate, second derivative.
  void Eval(double t, double tau, double out[3]) const;
  const std::vector<SignalTerm>& terms() const { return terms_; }
  bool empty() const { return terms_.empty(); }

 private:
  std::vector<SignalTerm> terms_;
};

// Signals are read from scenario files by LoadScenario (scenario.h), which
// reports every error of a term with file:line: unknown term types, unknown,
// missing or non-numeric keys, period or width <= 0, and csv files that cannot
// be read, lack the t,value header, have non-numeric, non-finite or ragged
// rows, or non-increasing times.

}  // namespace trms
