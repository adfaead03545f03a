#include "trms/controller.h"

#include <chrono>

#include "trms/errors.h"
#include "trms/lqr_hover.h"
#include "trms/rh_lqr.h"

namespace trms {

namespace {
constexpr const char* kEventNames[kNumControllerEvents] = {
    "rescale", "saturated", "singular_f", "care_fallback", "care_failure", "model_failure",
    "startup"};
}

const char* ControllerEventName(int bit) {
  TRMS_DEMAND(bit >= 0 && bit < kNumControllerEvents);
  return kEventNames[bit];
}

std::string FormatEvents(uint32_t events, int rescales) {
  std::string out;
  for (int b = 0; b < kNumControllerEvents; ++b) {
    if (!(events & (1u << b))) continue;
    if (!out.empty()) out += '|';
    out += kEventNames[b];
    if ((1u << b) == kEventRescale) out += ":" + std::to_string(rescales);
  }
  return out;
}

void EventCounts::Add(const StepInfo& s) {
  ++samples;
  rescales += s.rescales;
  if (s.rescales > 0) ++rescaled_samples;
  if (s.events & kEventSaturated) ++saturations;
  if (s.events & kEventSingularF) ++singular_f;
  if (s.events & kEventCareFallback) ++care_fallbacks;
  if (s.events & kEventCareFailure) ++care_failures;
  if (s.events & kEventModelFailure) ++model_failures;
}

bool Controller::Saturate(InputVector* u) const {
  const InputVector clipped = u->cwiseMax(config_.u_min).cwiseMin(config_.u_max);
  const bool changed = clipped != *u;
  *u = clipped;
  return changed;
}

void Controller::AttachEstimator(const Parameters& model) {
  if (!config_.estimator.enabled()) return;
  estimator_.emplace(config_.estimator, model, config_.delta);
}

void Controller::ResetWithEstimate(const StateVector& x0) {
  Reset();
  if (estimator_) estimator_->Reset(x0);
}

InputVector Controller::StepMeasured(double t, const MeasurementVector& y,
                                     const OutputVector& w_now, const OutputVector& w_prev,
                                     const ReferenceSample& ref) {
  TRMS_DEMAND(estimator_.has_value());
  const auto start = std::chrono::steady_clock::now();
  estimator_->Update(y);
  const InputVector u = Step(t, estimator_->x_hat(), w_now, w_prev, ref);
  estimator_->Predict(u);
  last_.elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return u;
}

std::unique_ptr<Controller> MakeController(const ControllerConfig& config, const Parameters& model) {
  std::unique_ptr<Controller> c;
  switch (config.type) {
    case ControllerType::kRhLqr: c = std::make_unique<RhLqr>(config, model); break;
    case ControllerType::kLqrHover: c = std::make_unique<LqrHover>(config, model); break;
  }
  TRMS_DEMAND(c != nullptr);
  c->AttachEstimator(model);
  return c;
}

}  // namespace trms
