// trms.ControllerConfig, trms.Controller (one sample at a time from Python)
// and trms.closed_loop (the library's closed loop, trms::RunClosedLoop).
#include <memory>

#include <pybind11/stl.h>

#include "bindings.h"
#include "trms/closed_loop.h"
#include "trms/controller.h"
#include "trms/errors.h"
#include "trms/rh_lqr.h"
#include "trms/scenario.h"

namespace trms::py_bind {

namespace {

template <int R, int C>
py::array_t<double> MatrixToArray(const Eigen::Matrix<double, R, C>& m) {
  py::array_t<double> a({static_cast<py::ssize_t>(R), static_cast<py::ssize_t>(C)});
  for (int i = 0; i < R; ++i) {
    for (int j = 0; j < C; ++j) a.mutable_at(i, j) = m(i, j);
  }
  return a;
}

// A matrix from an (n, n) array, or its diagonal from an (n,) array.
template <int N>
Eigen::Matrix<double, N, N> MatrixOf(py::handle h, const std::string& what) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(h);
  if (!a) PyErr_Clear();
  Eigen::Matrix<double, N, N> m = Eigen::Matrix<double, N, N>::Zero();
  if (a && a.ndim() == 1) {
    const std::vector<double> v = FiniteVector(h, what, N);
    for (int i = 0; i < N; ++i) m(i, i) = v[i];
    return m;
  }
  const std::vector<double> v = FiniteMatrix(h, what, N, N, nullptr);
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < N; ++j) m(i, j) = v[i * N + j];
  }
  return m;
}

ControllerConfig ConfigOf(py::handle h, const std::string& what) {
  if (py::isinstance<ControllerConfig>(h)) {
    const ControllerConfig c = h.cast<ControllerConfig>();
    std::string why;
    if (!c.IsValid(&why)) ThrowValueError(what + ": " + why);
    return c;
  }
  if (IsPath(h)) return LoadControllerConfig(PathOf(h, what));
  ThrowValueError(what + ": expected trms.ControllerConfig or a controller file path, got " +
                  std::string(py::str(py::type::of(h).attr("__name__"))));
}

// ControllerConfig.estimator as a dict with the controller file's keys
// (type, measured, process_noise, measurement_noise, initial_std,
// quantization as {"step": {channel: size}} when any), names as in the file.
py::dict EstimatorToDict(const EstimatorConfig& e) {
  py::dict d;
  d["type"] = EstimatorTypeName(e.type);
  py::list measured;
  for (int i : e.measured) measured.append(StateName(i));
  d["measured"] = measured;
  py::dict pn, mn, is;
  for (int i = 0; i < kNz; ++i) {
    pn[AugmentedStateName(i)] = e.process_noise(i);
    is[AugmentedStateName(i)] = e.initial_std(i);
  }
  for (int i : e.measured) mn[StateName(i)] = e.measurement_noise(i);
  d["process_noise"] = pn;
  d["measurement_noise"] = mn;
  d["initial_std"] = is;
  py::dict qs;
  for (int i : e.measured) {
    if (e.quantization_step(i) > 0) qs[StateName(i)] = e.quantization_step(i);
  }
  if (py::len(qs) > 0) {
    py::dict q;
    q["step"] = qs;
    d["quantization"] = q;
  }
  if (e.disturbance_model != DisturbanceModel::kRandomWalk) {
    d["disturbance_model"] = DisturbanceModelName(e.disturbance_model);
    py::dict w;
    for (int j = 0; j < kNd; ++j) w[DisturbanceName(j)] = e.disturbance_rate_noise(j);
    d["disturbance_rate_noise"] = w;
  }
  return d;
}

// Index of `name` among the first `n` augmented states, or ValueError naming
// the key and the value.
int AugmentedIndex(const std::string& name, int n, const std::string& key) {
  for (int i = 0; i < n; ++i) {
    if (name == AugmentedStateName(i)) return i;
  }
  ThrowValueError("estimator." + key + ": unknown channel '" + name + "'");
}

// The inverse of EstimatorToDict: None or {"type": "none"} is no estimator;
// keys left out keep their defaults; unknown keys are a ValueError.
EstimatorConfig EstimatorFromDict(py::handle h) {
  EstimatorConfig e;
  if (h.is_none()) return e;
  if (!py::isinstance<py::dict>(h)) ThrowValueError("estimator: expected a dict or None");
  const py::dict d = h.cast<py::dict>();
  for (const auto& [k, v] : d) {
    const std::string key = py::str(k);
    if (key == "type") {
      const std::string t = py::str(v);
      if (t == "none") e.type = EstimatorType::kNone;
      else if (t == "ekf") e.type = EstimatorType::kEkf;
      else ThrowValueError("estimator.type: '" + t + "' (expected none or ekf)");
    } else if (key == "measured") {
      for (const auto& c : v) e.measured.push_back(AugmentedIndex(py::str(c), kNx, key));
    } else if (key == "process_noise" || key == "measurement_noise" || key == "initial_std") {
      if (!py::isinstance<py::dict>(v)) ThrowValueError("estimator." + key + ": expected a dict");
      for (const auto& [ck, cv] : v.cast<py::dict>()) {
        const std::string name = py::str(ck);
        const double x = FiniteNumber(cv, "estimator." + key + "." + name);
        if (key == "measurement_noise") e.measurement_noise(AugmentedIndex(name, kNx, key)) = x;
        else if (key == "process_noise") e.process_noise(AugmentedIndex(name, kNz, key)) = x;
        else e.initial_std(AugmentedIndex(name, kNz, key)) = x;
      }
    } else if (key == "quantization") {
      // {"step": {channel: size}} (EstimatorToDict's form) or {"counts_per_rev": N}.
      if (!py::isinstance<py::dict>(v)) ThrowValueError("estimator.quantization: expected a dict");
      for (const auto& [qk, qv] : v.cast<py::dict>()) {
        const std::string qkey = py::str(qk);
        if (qkey == "counts_per_rev") {
          const double n = FiniteNumber(qv, "estimator.quantization.counts_per_rev");
          if (!(n >= 1)) ThrowValueError("estimator.quantization.counts_per_rev: must be >= 1");
          e.quantization_step(kAlphaV) = e.quantization_step(kAlphaH) = 2.0 * 3.141592653589793 / n;
        } else if (qkey == "step") {
          if (!py::isinstance<py::dict>(qv)) ThrowValueError("estimator.quantization.step: expected a dict");
          for (const auto& [ck, cv] : qv.cast<py::dict>()) {
            const std::string name = py::str(ck);
            e.quantization_step(AugmentedIndex(name, kNx, "quantization.step")) =
                FiniteNumber(cv, "estimator.quantization.step." + name);
          }
        } else {
          ThrowValueError("estimator.quantization: unknown key '" + qkey +
                          "' (expected counts_per_rev or step)");
        }
      }
    } else if (key == "disturbance_model") {
      const std::string m = py::str(v);
      if (m == "random_walk") e.disturbance_model = DisturbanceModel::kRandomWalk;
      else if (m == "integrated_random_walk") e.disturbance_model = DisturbanceModel::kIntegratedRandomWalk;
      else ThrowValueError("estimator.disturbance_model: '" + m +
                           "' (expected random_walk or integrated_random_walk)");
    } else if (key == "disturbance_rate_noise") {
      if (!py::isinstance<py::dict>(v)) ThrowValueError("estimator.disturbance_rate_noise: expected a dict");
      for (const auto& [ck, cv] : v.cast<py::dict>()) {
        const std::string name = py::str(ck);
        int j = -1;
        for (int k = 0; k < kNd; ++k) {
          if (name == DisturbanceName(k)) j = k;
        }
        if (j < 0) ThrowValueError("estimator.disturbance_rate_noise: unknown channel '" + name + "'");
        e.disturbance_rate_noise(j) = FiniteNumber(cv, "estimator.disturbance_rate_noise." + name);
      }
    } else {
      ThrowValueError("estimator: unknown key '" + key +
                      "' (expected type, measured, process_noise, measurement_noise, initial_std, "
                      "quantization, disturbance_model, disturbance_rate_noise)");
    }
  }
  // The rate noise's own domain here (the other keys are checked where the
  // controller is built): it belongs to the integrated random walk only.
  for (int j = 0; j < kNd; ++j) {
    const double w = e.disturbance_rate_noise(j);
    const std::string key = std::string("estimator.disturbance_rate_noise.") + DisturbanceName(j);
    if (!(w >= 0)) ThrowValueError(key + ": must be >= 0");
    if (w != 0 && e.disturbance_model != DisturbanceModel::kIntegratedRandomWalk) {
      ThrowValueError(key + ": only with disturbance_model: integrated_random_walk");
    }
  }
  return e;
}

py::list EventNames(uint32_t events) {
  py::list l;
  for (int b = 0; b < kNumControllerEvents; ++b) {
    if (events & (1u << b)) l.append(ControllerEventName(b));
  }
  return l;
}

py::dict CountsToDict(const EventCounts& c) {
  py::dict d;
  d["samples"] = c.samples;
  d["rescales"] = c.rescales;
  d["rescaled_samples"] = c.rescaled_samples;
  d["saturations"] = c.saturations;
  d["singular_f"] = c.singular_f;
  d["care_fallbacks"] = c.care_fallbacks;
  d["care_failures"] = c.care_failures;
  d["model_failures"] = c.model_failures;
  return d;
}

// trms.Controller: the controller of a controller file for a model, stepped
// by the caller. It keeps w(t - delta) itself (w(0) at the first sample after
// reset), as the closed loop does. Without an estimator y is the full
// measured state and x_hat (info) the state the last step used; with one
// (controller key `estimator`) y holds the estimator's measured channels in
// their order and x_hat is the EKF's estimate (reset's x0, else the model's
// hover, before the first step).
class PyController {
 public:
  PyController(py::handle model, py::handle controller) {
    model_ = ParamsOf(model, "model");
    config_ = ConfigOf(controller, "controller");
    source_ = IsPath(controller) ? PathOf(controller, "controller") : std::string("controller");
    try {
      controller_ = MakeController(config_, model_);
    } catch (const InputError& e) {
      throw InputError(source_ + ": " + e.what());
    }
    const Equilibrium hover = ComputeEquilibrium(model_, 0, 0);
    hover_ = hover.x;
    Reset(py::none());
  }

  void Reset(py::handle x0) {
    const StateVector x = x0.is_none() ? hover_ : StateOf(x0, "x0");
    controller_->ResetWithEstimate(x);
    x_hat_ = x;
    first_ = true;
    w_prev_.setZero();
  }

  // The expected shape of y, e.g. "(2,) (alpha_v, alpha_h)".
  std::string ExpectedY() const {
    const bool est = controller_->has_estimator();
    const std::vector<int>& m = config_.estimator.measured;
    const size_t n = est ? m.size() : static_cast<size_t>(kNx);
    std::string names;
    for (size_t j = 0; j < n; ++j) names += (j ? ", " : "") + std::string(StateName(est ? m[j] : static_cast<int>(j)));
    return "shape (" + std::to_string(n) + ",) (" + names + ")";
  }

  // w_dot, w_ddot: the reference's derivatives [rad/s, rad/s^2] for the
  // trajectory-aware target (`reference_mode: trajectory`); None = 0, a
  // reference whose derivatives are unknown (Scenario.reference_trajectory
  // gives them for a scenario, as the closed loop passes them).
  py::array_t<double> Step(double t, py::handle y_in, py::handle w_in, py::handle w_dot_in,
                           py::handle w_ddot_in) {
    if (!std::isfinite(t)) ThrowValueError("t: not a finite number");
    const bool est = controller_->has_estimator();
    const long n = est ? static_cast<long>(config_.estimator.measured.size()) : kNx;
    auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(y_in);
    if (!a) PyErr_Clear();
    // Not an array of numbers at all: FiniteVector's message below.
    if (a && !(a.ndim() == 1 && a.shape(0) == n)) {
      std::string got = "shape (";
      for (py::ssize_t d = 0; d < a.ndim(); ++d) got += (d ? ", " : "") + std::to_string(a.shape(d));
      got += a.ndim() == 1 ? ",)" : ")";
      ThrowValueError(std::string("y: expected ") +
                      (est ? "the estimator's measured channels, " : "the full state, ") +
                      ExpectedY() + ", got " + got);
    }
    const std::vector<double> yv = FiniteVector(y_in, "y", n);
    const OutputVector w = PairOf(w_in, "w");
    ReferenceSample ref;
    ref.w = w;
    if (!w_dot_in.is_none()) ref.w_dot = PairOf(w_dot_in, "w_dot");
    if (!w_ddot_in.is_none()) ref.w_ddot = PairOf(w_ddot_in, "w_ddot");
    InputVector u;
    if (est) {
      MeasurementVector y(n);
      for (long j = 0; j < n; ++j) y(j) = yv[static_cast<size_t>(j)];
      u = controller_->StepMeasured(t, y, w, first_ ? w : w_prev_, ref);
      // The estimate the step used (before the prediction to the next sample).
      x_hat_ = controller_->estimator().x_hat_updated();
    } else {
      const StateVector y = Eigen::Map<const StateVector>(yv.data());
      u = controller_->Step(t, y, w, first_ ? w : w_prev_, ref);
      x_hat_ = y;
    }
    w_prev_ = w;
    first_ = false;
    return ToArray(u.data(), kNu);
  }

  py::dict Info() const {
    const StepInfo& s = controller_->last_step();
    py::dict d;
    d["R_scale"] = s.R_scale;
    d["R_diag"] = ToArray(s.R_diag.data(), 2);
    d["saturated"] = (s.events & kEventSaturated) != 0;
    d["u_unsaturated"] = ToArray(s.u_unsaturated.data(), kNu);
    d["u_min"] = ToArray(config_.u_min.data(), kNu);
    d["u_max"] = ToArray(config_.u_max.data(), kNu);
    d["rescales"] = s.rescales;
    d["care_solves"] = s.care_solves;
    d["care_iterations"] = s.newton_iterations;
    d["events"] = EventNames(s.events);
    d["elapsed_s"] = s.elapsed_s;
    d["x_hat"] = ToArray(x_hat_.data(), kNx);
    if (controller_->has_estimator()) {
      const StateVector next = controller_->estimator().x_hat();
      d["x_hat_next"] = ToArray(next.data(), kNx);  // predicted for the next sample
      const DisturbanceVector dh = controller_->estimator().d_hat();
      d["d_hat"] = ToArray(dh.data(), kNd);
      py::list m;
      for (int i : config_.estimator.measured) m.append(StateName(i));
      d["measured"] = m;
    }
    if (const auto* rh = dynamic_cast<const RhLqr*>(controller_.get())) {
      d["R_scale_next"] = rh->R_scale();
    }
    d["counts"] = CountsToDict(controller_->counts());
    return d;
  }

  Controller& controller() { return *controller_; }
  const Parameters& model() const { return model_; }
  const ControllerConfig& config() const { return config_; }

 private:
  Parameters model_;
  ControllerConfig config_;
  std::string source_;
  std::unique_ptr<Controller> controller_;
  StateVector hover_ = StateVector::Zero();
  StateVector x_hat_ = StateVector::Zero();
  OutputVector w_prev_ = OutputVector::Zero();
  bool first_ = true;
};

py::dict ClosedLoop(py::handle scenario_in, PyController& c, py::handle plant_in, bool accurate) {
  Scenario scenario;
  if (py::isinstance<Scenario>(scenario_in)) {
    scenario = scenario_in.cast<Scenario>();
  } else {
    scenario = LoadScenario(PathOf(scenario_in, "scenario"));
  }
  CheckScenarioSteps(scenario, c.config().delta, "controller");
  const Parameters plant =
      plant_in.is_none() ? scenario.PlantFrom(scenario.plant ? *scenario.plant : c.model())
                         : scenario.PlantFrom(ParamsOf(plant_in, "plant"));
  ClosedLoopOptions o;
  if (accurate) o.simulator = ClosedLoopOptions::HighAccuracySimulatorOptions();
  ClosedLoopResult r;
  {
    py::gil_scoped_release release;
    r = RunClosedLoop(scenario, plant, c.controller(), o);
  }
  c.Reset(py::none());
  const size_t n = r.size();
  py::array_t<double> t(static_cast<py::ssize_t>(n));
  py::array_t<double> w({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(2)});
  py::array_t<double> u({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(2)});
  py::array_t<double> d({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(2)});
  py::array_t<double> R({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(2)});
  py::list events;
  for (size_t k = 0; k < n; ++k) {
    t.mutable_at(k) = r.t[k];
    for (int i = 0; i < 2; ++i) {
      w.mutable_at(k, i) = r.w[k](i);
      u.mutable_at(k, i) = r.u[k](i);
      d.mutable_at(k, i) = r.d[k](i);
      R.mutable_at(k, i) = r.R[k](i);
    }
    events.append(FormatEvents(r.events[k], r.rescales[k]));
  }
  py::dict out;
  out["scenario"] = r.scenario;
  out["controller"] = r.controller;
  out["status"] = ClosedLoopStatusName(r.status);
  out["message"] = r.message;
  out["t"] = t;
  out["w"] = w;
  out["x"] = ToArray2(r.x);
  out["u"] = u;
  out["d"] = d;
  out["R"] = R;
  out["events"] = events;
  out["counts"] = CountsToDict(r.counts);
  // With an estimator: x^ at every sample (the estimate the controller used).
  if (!r.x_hat.empty()) out["x_hat"] = ToArray2(r.x_hat);
  return out;
}

}  // namespace

void BindControl(py::module_& m) {
  py::class_<ControllerConfig>(m, "ControllerConfig",
                               "A controller file (data/controllers/default.yaml's keys)")
      .def(py::init([]() { return DefaultControllerConfig(); }))
      .def_property("type", [](const ControllerConfig& c) { return std::string(ControllerTypeName(c.type)); },
                    [](ControllerConfig& c, const std::string& t) {
                      if (t == "rh_lqr") c.type = ControllerType::kRhLqr;
                      else if (t == "lqr_hover") c.type = ControllerType::kLqrHover;
                      else ThrowValueError("type: '" + t + "' (expected rh_lqr or lqr_hover)");
                    })
      .def_property("delta", [](const ControllerConfig& c) { return c.delta; },
                    [](ControllerConfig& c, py::handle v) { c.delta = FiniteNumber(v, "delta"); })
      .def_property("Q", [](const ControllerConfig& c) { return MatrixToArray(c.Q); },
                    [](ControllerConfig& c, py::handle v) { c.Q = MatrixOf<kNx>(v, "Q"); })
      .def_property("R", [](const ControllerConfig& c) { return MatrixToArray(c.R); },
                    [](ControllerConfig& c, py::handle v) { c.R = MatrixOf<kNu>(v, "R"); })
      .def_property("mu", [](const ControllerConfig& c) { return c.mu; },
                    [](ControllerConfig& c, py::handle v) { c.mu = FiniteNumber(v, "mu"); })
      .def_property("gamma", [](const ControllerConfig& c) { return c.gamma; },
                    [](ControllerConfig& c, py::handle v) { c.gamma = FiniteNumber(v, "gamma"); })
      .def_property("R_min", [](const ControllerConfig& c) { return c.R_min; },
                    [](ControllerConfig& c, py::handle v) { c.R_min = FiniteNumber(v, "R_min"); })
      .def_property("R_max", [](const ControllerConfig& c) { return c.R_max; },
                    [](ControllerConfig& c, py::handle v) { c.R_max = FiniteNumber(v, "R_max"); })
      .def_readwrite("max_rescale", &ControllerConfig::max_rescale)
      .def_property("u_min", [](const ControllerConfig& c) { return ToArray(c.u_min.data(), kNu); },
                    [](ControllerConfig& c, py::handle v) { c.u_min = PairOf(v, "u_min"); })
      .def_property("u_max", [](const ControllerConfig& c) { return ToArray(c.u_max.data(), kNu); },
                    [](ControllerConfig& c, py::handle v) { c.u_max = PairOf(v, "u_max"); })
      .def_property("rcond_min", [](const ControllerConfig& c) { return c.rcond_min; },
                    [](ControllerConfig& c, py::handle v) { c.rcond_min = FiniteNumber(v, "rcond_min"); })
      .def_property("reference_mode",
                    [](const ControllerConfig& c) { return std::string(ReferenceModeName(c.reference_mode)); },
                    [](ControllerConfig& c, const std::string& m) {
                      if (m == "paper") c.reference_mode = ReferenceMode::kPaper;
                      else if (m == "trajectory") c.reference_mode = ReferenceMode::kTrajectory;
                      else ThrowValueError("reference_mode: '" + m + "' (expected paper or trajectory)");
                    })
      .def_property("reference_filter", [](const ControllerConfig& c) { return c.reference_filter; },
                    [](ControllerConfig& c, double v) { c.reference_filter = v; })
      .def_property("c_hat_filter", [](const ControllerConfig& c) { return c.c_hat_filter; },
                    [](ControllerConfig& c, py::handle v) { c.c_hat_filter = FiniteNumber(v, "c_hat_filter"); })
      .def_property("estimator", [](const ControllerConfig& c) { return EstimatorToDict(c.estimator); },
                    [](ControllerConfig& c, py::handle v) { c.estimator = EstimatorFromDict(v); },
                    "The state estimator as a dict of the controller file's keys (type none|ekf, "
                    "measured, process_noise, measurement_noise, initial_std); None: none")
      .def("validate", [](const ControllerConfig& c) {
        std::string why;
        return c.IsValid(&why) ? std::string() : why;
      }, "The first problem of the settings, '' when valid")
      .def("copy", [](const ControllerConfig& c) { return c; });
  m.def("load_controller", [](py::handle path) { return LoadControllerConfig(PathOf(path, "path")); },
        py::arg("path"));
  m.def("save_controller", [](py::handle path, py::handle config, std::vector<std::string> header) {
          const std::string where = PathOf(path, "path");
          SaveControllerConfig(where, ConfigOf(config, "config"), header);
        }, py::arg("path"), py::arg("config"), py::arg("header") = std::vector<std::string>());

  py::class_<PyController>(m, "Controller",
                           "The controller of a controller file (rh_lqr or lqr_hover) for a "
                           "model; step() it once per sample time delta.")
      .def(py::init<py::handle, py::handle>(), py::kw_only(), py::arg("model"),
           py::arg("controller"))
      .def("reset", &PyController::Reset, py::arg("x0") = py::none(),
           "Back to the state before the first sample; x_hat starts from x0, else the "
           "model's hover equilibrium")
      .def("step", &PyController::Step, py::arg("t"), py::arg("y"), py::arg("w"),
           py::arg("w_dot") = py::none(), py::arg("w_ddot") = py::none(),
           "One sample at time t: y the measured full state (6), or with an estimator "
           "(controller key estimator) its measured channels in their order, w the reference "
           "(alpha_v, alpha_h) [rad], w_dot and w_ddot its derivatives [rad/s, rad/s^2] "
           "(None: 0; only the trajectory-aware target, reference_mode 'trajectory', reads "
           "them). Returns u = (u_m, u_t) in the model's input units, applied until the next "
           "sample")
      .def_property_readonly("info", &PyController::Info)
      .def_property_readonly("delta", [](const PyController& c) { return c.config().delta; })
      .def_property_readonly("type", [](const PyController& c) {
        return std::string(ControllerTypeName(c.config().type));
      })
      .def_property_readonly("config", [](const PyController& c) { return c.config(); })
      .def_property_readonly("model", [](const PyController& c) { return c.model(); });

  m.def("closed_loop", &ClosedLoop, py::arg("scenario"), py::arg("controller"),
        py::arg("plant") = py::none(), py::arg("accurate") = false,
        "The library's closed loop (trms::RunClosedLoop, as trms validate runs it) of a "
        "scenario (path or Scenario) with a trms.Controller; plant: the plant parameters "
        "(default: the scenario's plant, else the controller's model, times plant_scale). "
        "Returns a dict of arrays t, w, x, u, d, R, events and status, message, counts.");
}

}  // namespace trms::py_bind
