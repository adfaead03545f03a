// trms.identify, trms.tune, trms.validate: the stages of the CLI (apps/stages.h,
// the very code `trms identify|tune|validate` runs) with their flags as
// keyword arguments (--max-iterations -> max_iterations), returning the
// report the CLI writes (report.json, TUNE.json) as a dict. Outputs the caller
// does not ask for (out=, report=, plots=) go to a temporary folder that is
// removed. Errors raise ValueError with the CLI's message (flags named as on
// the command line); the GIL is released while a stage runs.
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include <pybind11/stl.h>

#include "bindings.h"
#include "cli_util.h"
#include "commands.h"
#include "stages.h"
#include "trms/controller_config.h"
#include "trms/errors.h"
#include "trms/io.h"
#include "trms/scenario.h"
#include "trms/tuning_report.h"
#include "trms/validation_report.h"

namespace trms::py_bind {

namespace {

std::string TypeName(py::handle h) { return py::str(py::type::of(h).attr("__name__")); }

// The keyword options of one stage: each getter consumes its key; Finish()
// rejects the ones no getter asked for.
class Options {
 public:
  Options(const std::string& stage, py::dict d) : stage_(stage), d_(std::move(d)) {}

  bool Has(const char* key) {
    known_.insert(key);
    return d_.contains(key) && !d_[key].is_none();
  }
  void Get(const char* key, std::string* out) {
    if (!Has(key)) return;
    py::handle v = d_[key];
    if (IsPath(v)) *out = PathOf(v, key);
    else Fail(key, "a str", v);
  }
  // A str, or a sequence of str joined by commas ("a1,a2").
  void GetList(const char* key, std::string* out) {
    if (!Has(key)) return;
    py::handle v = d_[key];
    if (py::isinstance<py::str>(v)) {
      *out = v.cast<std::string>();
      return;
    }
    std::string joined;
    for (py::handle e : Sequence(key, v)) {
      if (!py::isinstance<py::str>(e)) Fail(key, "a str or a list of str", v);
      joined += (joined.empty() ? "" : ",") + e.cast<std::string>();
    }
    *out = joined;
  }
  // A str (one item) or a sequence of str (repeated flag).
  void GetRepeated(const char* key, std::vector<std::string>* out) {
    if (!Has(key)) return;
    py::handle v = d_[key];
    if (IsPath(v)) {
      *out = {PathOf(v, key)};
      return;
    }
    out->clear();
    for (py::handle e : Sequence(key, v)) {
      if (!IsPath(e)) Fail(key, "a str or a list of str", v);
      out->push_back(PathOf(e, key));
    }
  }
  void Get(const char* key, double* out) {
    if (!Has(key)) return;
    py::handle v = d_[key];
    if (py::isinstance<py::bool_>(v) || !(py::isinstance<py::float_>(v) || py::isinstance<py::int_>(v))) {
      Fail(key, "a number", v);
    }
    *out = v.cast<double>();
  }
  // A number, written as the flag's text, or a str (a word such as "auto").
  void GetNumberOrWord(const char* key, std::string* out) {
    if (!Has(key)) return;
    py::handle v = d_[key];
    if (py::isinstance<py::str>(v)) {
      *out = v.cast<std::string>();
      return;
    }
    double x = 0;
    Get(key, &x);
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", x);
    *out = buf;
  }
  template <typename Int>
  void GetInt(const char* key, Int* out) {
    if (!Has(key)) return;
    py::handle v = d_[key];
    if (py::isinstance<py::bool_>(v) || !py::isinstance<py::int_>(v)) Fail(key, "an int", v);
    try {
      *out = v.cast<Int>();
    } catch (const py::cast_error&) {
      ThrowValueError(stage_ + ": " + key + "=" + std::string(py::repr(v)) + ": out of range");
    }
  }
  void Get(const char* key, bool* out) {
    if (!Has(key)) return;
    py::handle v = d_[key];
    if (!py::isinstance<py::bool_>(v)) Fail(key, "a bool", v);
    *out = v.cast<bool>();
  }
  void Finish() const {
    for (auto item : d_) {
      const std::string k = py::str(item.first);
      if (!known_.count(k)) {
        std::string list;
        for (const std::string& n : known_) list += (list.empty() ? "" : ", ") + n;
        ThrowValueError(stage_ + ": unknown option '" + k + "' (known: " + list + ")");
      }
    }
  }

 private:
  py::list Sequence(const char* key, py::handle v) {
    if (!py::isinstance<py::sequence>(v)) Fail(key, "a str or a list of str", v);
    return py::list(py::reinterpret_borrow<py::object>(v));
  }
  [[noreturn]] void Fail(const char* key, const char* expected, py::handle v) const {
    ThrowValueError(stage_ + ": " + key + ": expected " + expected + ", got " + TypeName(v));
  }
  std::string stage_;
  py::dict d_;
  std::set<std::string> known_;
};

// A parameter file path, or a Params object written into `tmp`.
std::string ParamsPath(py::handle h, const char* what, const TempDir& tmp) {
  if (IsPath(h)) return PathOf(h, what);
  const Parameters p = ParamsOf(h, what);
  const std::string path = tmp.File(std::string(what) + ".yaml");
  SaveParameters(path, p);
  return path;
}

std::string ControllerPath(py::handle h, const char* what, const TempDir& tmp) {
  if (IsPath(h)) return PathOf(h, what);
  if (!py::isinstance<ControllerConfig>(h)) {
    ThrowValueError(std::string(what) + ": expected a controller file path or trms.ControllerConfig, got " +
                    TypeName(h));
  }
  const ControllerConfig c = h.cast<ControllerConfig>();
  std::string why;
  if (!c.IsValid(&why)) ThrowValueError(std::string(what) + ": " + why);
  const std::string path = tmp.File(std::string(what) + ".yaml");
  SaveControllerConfig(path, c);
  return path;
}

std::vector<std::string> PathList(py::handle h, const char* what) {
  auto one = [&](py::handle e) {
    if (py::isinstance<Scenario>(e)) return e.cast<const Scenario&>().source;
    return PathOf(e, what);
  };
  if (IsPath(h) || py::isinstance<Scenario>(h)) return {one(h)};
  if (!py::isinstance<py::sequence>(h)) {
    ThrowValueError(std::string(what) + ": expected a path or a list of paths, got " + TypeName(h));
  }
  std::vector<std::string> out;
  for (py::handle e : py::list(py::reinterpret_borrow<py::object>(h))) out.push_back(one(e));
  return out;
}

// "noise": a level (number), "CHANNEL=SIGMA[,...]" (str), a dict channel ->
// sigma, or a list of those, as the repeatable --noise. "quantization" takes
// the same forms but a bare number (its steps are per channel, as
// --quantization CHANNEL=STEP).
std::vector<std::string> ChannelItems(py::handle v, const std::string& what, bool number_ok) {
  std::vector<std::string> out;
  const bool number =
      py::isinstance<py::float_>(v) || (py::isinstance<py::int_>(v) && !py::isinstance<py::bool_>(v));
  if (number && number_ok) {
    out.push_back(FormatDouble(v.cast<double>()));
  } else if (py::isinstance<py::str>(v)) {
    out.push_back(v.cast<std::string>());
  } else if (py::isinstance<py::dict>(v)) {
    std::string item;
    for (auto kv : v.cast<py::dict>()) {
      item += (item.empty() ? "" : ",") + std::string(py::str(kv.first)) + "=" +
              FormatDouble(FiniteNumber(kv.second, what.c_str()));
    }
    out.push_back(item);
  } else if (!number && py::isinstance<py::sequence>(v)) {
    for (py::handle e : py::list(py::reinterpret_borrow<py::object>(v))) {
      for (const std::string& s : ChannelItems(e, what, number_ok)) out.push_back(s);
    }
  } else {
    ThrowValueError("identify: " + what + ": expected " + (number_ok ? "a number, " : "") + "'CHANNEL=" +
                    (number_ok ? "SIGMA" : "STEP") + "', a dict or a list, got " + TypeName(v));
  }
  return out;
}

// Runs a stage without the GIL; bad input becomes ValueError with the CLI's
// message (app::ErrorMessage: library fields named by their flags).
template <typename F>
int RunStage(F&& f) {
  std::string error;
  bool input_error = false;
  int rc = 0;
  {
    py::gil_scoped_release release;
    try {
      rc = f();
    } catch (const InputError& e) {
      error = app::ErrorMessage(e);
      input_error = true;
    } catch (const std::exception& e) {
      error = app::ErrorMessage(e);
    }
  }
  if (input_error) ThrowValueError(error);
  if (!error.empty()) throw std::runtime_error(error);
  return rc;
}

py::dict Identify(py::handle logs, py::handle params, py::handle validate, py::dict kwargs) {
  TempDir tmp;
  app::IdentifyArgs a;
  a.params = ParamsPath(params, "params", tmp);
  a.logs = PathList(logs, "logs");
  if (!validate.is_none()) a.validate = PathList(validate, "validate");
  a.quiet = true;
  Options o("identify", kwargs);
  o.GetList("free", &a.free);
  o.GetList("fix", &a.fix);
  o.GetList("first_stage_fix", &a.first_stage_fix);
  o.GetRepeated("bound", &a.bounds);
  o.Get("segment", &a.segment);
  o.GetNumberOrWord("loose_continuity", &a.loose_continuity);
  o.GetInt("substeps", &a.substeps);
  o.GetInt("threads", &a.threads);
  o.GetInt("max_iterations", &a.max_iterations);
  o.Get("loss", &a.loss);
  o.Get("loss_scale", &a.loss_scale);
  o.Get("linear_solver", &a.linear_solver);
  if (o.Has("noise")) a.noise = ChannelItems(kwargs["noise"], "noise", true);
  if (o.Has("quantization")) {
    a.quantization = ChannelItems(kwargs["quantization"], "quantization", false);
  }
  o.GetList("channels", &a.channels);
  o.GetList("fit_offsets", &a.fit_offsets);
  o.GetList("fit_speed_scale", &a.fit_speed_scale);
  o.Get("init", &a.init);
  o.GetNumberOrWord("init_smoothing", &a.init_smoothing);
  o.Get("auto_fix", &a.auto_fix);
  o.GetInt("auto_fix_rounds", &a.auto_fix_rounds);
  o.Get("identifiability_threshold", &a.threshold);
  o.Get("x0_window", &a.x0_window);
  o.Get("prediction_horizon", &a.prediction_horizon);
  o.GetInt("residual_lags", &a.residual_lags);
  o.Get("map", &a.map);
  o.Get("out", &a.out);
  o.Get("report", &a.report);
  o.Get("plots", &a.plots);
  o.Get("quiet", &a.quiet);
  o.Finish();
  if (a.logs.empty()) ThrowValueError("identify: no training log (logs=[...])");
  if (a.out.empty()) a.out = tmp.File("fit.yaml");
  if (a.report.empty()) a.report = tmp.File("report.json");
  std::ostringstream text;
  IdentifyResult result;
  const int rc = RunStage([&] { return app::RunIdentify(a, text, &result); });
  py::dict out;
  out["ok"] = result.ok;
  out["exit_code"] = rc;
  out["message"] = result.message;
  out["estimates"] = result.fit.estimate;
  out["summary"] = text.str();
  out["report"] = JsonToPython(nlohmann::json::parse(ReadFile(a.report)));
  return out;
}

py::dict Validate(py::handle model, py::handle controller, py::handle scenarios, py::dict kwargs) {
  TempDir tmp;
  app::ValidateArgs a;
  a.model = ParamsPath(model, "model", tmp);
  a.controller = ControllerPath(controller, "controller", tmp);
  a.scenarios = PathList(scenarios, "scenarios");
  a.quiet = true;
  a.no_plots = true;
  bool plots = false;
  Options o("validate", kwargs);
  if (o.Has("plant")) a.plant = ParamsPath(kwargs["plant"], "plant", tmp);
  if (o.Has("baseline")) a.baseline = ControllerPath(kwargs["baseline"], "baseline", tmp);
  o.GetInt("monte_carlo", &a.monte_carlo);
  o.Get("report_from", &a.report_from);
  o.GetInt("seed", &a.seed);
  o.GetInt("threads", &a.threads);
  o.Get("out", &a.out);
  o.Get("plots", &plots);
  o.Get("accurate", &a.accurate);
  if (o.Has("estimator")) a.estimator = ControllerPath(kwargs["estimator"], "estimator", tmp);
  o.Get("recorded", &a.recorded);
  o.Get("map", &a.map);
  o.Get("quiet", &a.quiet);
  o.Finish();
  a.no_plots = !plots;
  if (a.out.empty()) a.out = tmp.File("validate");
  std::ostringstream text;
  ValidationReport report;
  const int rc = RunStage([&] { return app::RunValidate(a, text, &report); });
  if (report.controller_source.empty()) {
    // RunValidate stopped before any closed loop (the controller's LQR has no
    // stabilising CARE solution): a failed verdict without a report.
    throw std::runtime_error("validate: " + a.controller +
                             ": the controller cannot be built (verdict FAIL, no report)");
  }
  nlohmann::json j = ValidationReportToJson(report);
  if (!a.recorded.empty()) {
    // The recorded run's section (and its verdict) as report.json has them.
    const nlohmann::json on_disk = nlohmann::json::parse(ReadFile(a.out + "/report.json"));
    j["recorded"] = on_disk.at("recorded");
    j["all_passed"] = on_disk.at("all_passed");
  }
  py::dict d = JsonToPython(j);
  (void)rc;
  return d;
}

py::dict Tune(py::handle model, py::handle controller, py::handle scenarios, py::dict kwargs) {
  TempDir tmp;
  app::TuneArgs a;
  a.model = ParamsPath(model, "model", tmp);
  a.controller = ControllerPath(controller, "controller", tmp);
  a.scenarios = PathList(scenarios, "scenarios");
  a.quiet = true;
  Options o("tune", kwargs);
  o.GetInt("budget", &a.budget);
  o.Get("time_limit", &a.time_limit);
  o.GetInt("threads", &a.threads);
  o.GetInt("seed", &a.seed);
  o.GetInt("robust", &a.robust);
  o.Get("robust_stat", &a.robust_stat);
  o.Get("nominal", &a.nominal);
  o.Get("report_from", &a.report_from);
  o.Get("cost", &a.cost);
  o.Get("effort_weight", &a.effort_weight);
  o.GetInt("population", &a.population);
  o.Get("sigma0", &a.sigma0);
  o.GetInt("restarts", &a.restarts);
  o.GetList("q_min", &a.q_min);
  o.GetList("q_max", &a.q_max);
  o.GetList("r_min", &a.r_min);
  o.GetList("r_max", &a.r_max);
  o.GetList("mu_range", &a.mu_range);
  o.GetList("gamma_range", &a.gamma_range);
  o.Get("out", &a.out);
  o.Get("report", &a.report);
  o.Get("plots", &a.plots);
  o.Get("quiet", &a.quiet);
  o.Finish();
  if (a.out.empty()) a.out = tmp.File("tuned.yaml");
  std::ostringstream text;
  TuningResult result;
  RunStage([&] { return app::RunTune(a, text, &result); });
  return JsonToPython(TuningResultToJson(result));
}

}  // namespace

void BindStages(py::module_& m) {
  m.def("_identify", &Identify, py::arg("logs"), py::arg("params"), py::arg("validate"),
        py::arg("options"));
  m.def("validate", [](py::handle model, py::handle controller, py::handle scenarios, py::kwargs kw) {
          return Validate(model, controller, scenarios, kw);
        }, py::arg("model"), py::arg("controller"), py::arg("scenarios"),
        "`trms validate` (apps/stages.h RunValidate): the dict of its report.json. Options "
        "are its flags: plant, baseline, monte_carlo, report_from, seed, threads, accurate, "
        "estimator (a controller file or ControllerConfig whose `estimator` runs on measured "
        "scenarios, as --estimator), recorded (a log, CSV or .mat, of the controller on the rig: the dict's `recorded`), "
        "map (its .mat columns), out (the folder; default: a temporary one), plots (False), "
        "quiet (True).");
  m.def("tune", [](py::handle model, py::handle controller, py::handle scenarios, py::kwargs kw) {
          return Tune(model, controller, scenarios, kw);
        }, py::arg("model"), py::arg("controller"), py::arg("scenarios"),
        "`trms tune` (apps/stages.h RunTune): the dict of its TUNE.json (--report). Options "
        "are its flags: budget, time_limit, threads, seed, robust, robust_stat, nominal, report_from, "
        "cost, effort_weight, population, sigma0, restarts, q_min, q_max, r_min, r_max, "
        "mu_range, gamma_range, out (the tuned controller file; default: a temporary one), "
        "report, plots, quiet (True).");
}

}  // namespace trms::py_bind
