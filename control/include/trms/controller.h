// The common interface of the toolkit's controllers (the adaptive RH-LQR of
// rh_lqr.h and the hover-LQR baseline of lqr_hover.h), so the closed loop,
// `trms validate` and the tuner treat them alike.
//
// A controller runs at the sample time delta: at t_k = k delta it is given the
// measured full state x(t_k), the reference w(t_k) and w(t_{k-1}) (w(0) at the
// first sample) and returns the input applied on [t_k, t_{k+1}) (zero-order
// hold). Step() never allocates and records its own wall time and events.
// With a state estimator (controller key `estimator`, estimator.h) a rig's
// measurement of only some channels goes to StepMeasured(), which runs Step()
// on the estimate x^ (also allocation-free).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "trms/controller_config.h"
#include "trms/estimator.h"
#include "trms/model.h"
#include "trms/parameters.h"
#include "trms/reference.h"

namespace trms {

// Events of one sample (bit flags of StepInfo::events).
enum ControllerEvent : uint32_t {
  kEventRescale = 1u << 0,       // step 6 raised R at least once (StepInfo::rescales times)
  kEventSaturated = 1u << 1,     // u was clipped onto U
  kEventSingularF = 1u << 2,     // step 3: F singular, the previous input was held
  kEventCareFallback = 1u << 3,  // the warm CARE path fell back to the robust one
  kEventCareFailure = 1u << 4,   // no stabilising CARE solution: the previous input was held
  kEventModelFailure = 1u << 5,  // the model is not defined at x: the previous input was held
  kEventStartup = 1u << 6,       // the held input was the start-up input (no regular sample yet)
};
constexpr int kNumControllerEvents = 7;
const char* ControllerEventName(int bit);  // "rescale", "saturated", "singular_f", ...
// "rescale:3|saturated" (rescale with its count), "" when no event.
std::string FormatEvents(uint32_t events, int rescales);

// What one Step() did.
struct StepInfo {
  uint32_t events = 0;
  int rescales = 0;            // step-6 repetitions this sample
  int care_solves = 0;         // CARE solutions computed this sample (step 5 and its repetitions)
  int newton_iterations = 0;   // Newton-Kleinman iterations of those solutions, summed
  double elapsed_s = 0;        // wall time of Step() [s] (steady_clock)
  Eigen::Vector2d R_diag = Eigen::Vector2d::Zero();  // diagonal of R used for u (after step 6)
  double R_scale = 1;          // s in R = s R0 used for u
  InputVector u_unsaturated = InputVector::Zero();   // u before the clip onto U
};

// Totals since Reset().
struct EventCounts {
  long samples = 0;
  long rescales = 0;           // step-6 repetitions, summed
  long rescaled_samples = 0;   // samples with at least one repetition
  long saturations = 0;        // samples with u clipped onto U
  long singular_f = 0;         // samples held because F was singular
  long care_fallbacks = 0;
  long care_failures = 0;
  long model_failures = 0;
  void Add(const StepInfo& s);
};

class Controller {
 public:
  virtual ~Controller() = default;
  virtual ControllerType type() const = 0;
  const char* name() const { return ControllerTypeName(type()); }

  // Back to the state before the first sample (docs/model.md step 1).
  virtual void Reset() = 0;

  // One sample at time t [s]: x the measured state, w_now = w(t),
  // w_prev = w(t - delta) (w(0) at t = 0), `ref` the reference with its
  // derivatives for the trajectory-aware target (reference.h; RunClosedLoop
  // passes Scenario::ReferenceTrajectory(t, config().reference_filter)). Only
  // rh_lqr with `reference_mode: trajectory` reads `ref`; the paper's
  // algorithm and the baseline use w_now and w_prev. Returns u within
  // [u_min, u_max].
  virtual InputVector Step(double t, const StateVector& x, const OutputVector& w_now,
                           const OutputVector& w_prev, const ReferenceSample& ref) = 0;
  // The same with ref = {w_now, 0, 0} (a reference whose derivatives are
  // unknown: the trajectory-aware target then has zero rates).
  InputVector Step(double t, const StateVector& x, const OutputVector& w_now,
                   const OutputVector& w_prev) {
    ReferenceSample ref;
    ref.w = w_now;
    return Step(t, x, w_now, w_prev, ref);
  }

  // With a state estimator (config().estimator, attached by MakeController):
  // one sample from the measurement y of the measured channels (in
  // config().estimator.measured's order): the EKF corrects its prediction
  // with y, Step above runs on the estimate x^, and the EKF predicts x^ over
  // the sample with the returned u held. last_step().elapsed_s includes the
  // EKF's time. TRMS_DEMANDs has_estimator() and y's size.
  InputVector StepMeasured(double t, const MeasurementVector& y, const OutputVector& w_now,
                           const OutputVector& w_prev, const ReferenceSample& ref);
  bool has_estimator() const { return estimator_.has_value(); }
  const Ekf& estimator() const { return *estimator_; }
  // Reset() and the estimator's estimate to x0 (d^ = 0).
  void ResetWithEstimate(const StateVector& x0);
  // Attaches config().estimator for the model (MakeController does); no-op
  // when its type is none.
  void AttachEstimator(const Parameters& model);

  const StepInfo& last_step() const { return last_; }
  const EventCounts& counts() const { return counts_; }
  const ControllerConfig& config() const { return config_; }
  double delta() const { return config_.delta; }

 protected:
  explicit Controller(const ControllerConfig& config) : config_(config) {}
  // Clips u onto U; returns true when it had to.
  bool Saturate(InputVector* u) const;
  ControllerConfig config_;
  StepInfo last_;
  EventCounts counts_;
  std::optional<Ekf> estimator_;
};

// The controller of config.type for the model with parameters `model`.
// Throws InputError when the config is invalid or the model has no hover
// equilibrium (both controllers need it: see rh_lqr.h, lqr_hover.h). With
// config.estimator (type ekf) the controller has its EKF attached.
std::unique_ptr<Controller> MakeController(const ControllerConfig& config, const Parameters& model);

}  // namespace trms
