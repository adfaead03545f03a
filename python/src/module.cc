// trms._trms: parameters, simulation (trms.simulate, trms.Plant), scenarios.
// The controller and the stages (identify, tune, validate) are in control.cc
// and stages.cc.
#include <memory>

#include <pybind11/stl.h>

#include "bindings.h"
#include "trms/errors.h"
#include "trms/excitation.h"
#include "trms/experiment.h"
#include "trms/io.h"
#include "trms/solver_logging.h"
#include "trms/closed_loop.h"
#include "trms/scenario.h"
#include "trms/simulator.h"

namespace trms::py_bind {

namespace {

int IndexOrThrow(const std::string& name) {
  const int i = ParameterIndexOf(name);
  if (i < 0) {
    std::string known;
    for (const ParameterInfo& p : ParameterTable()) known += std::string(known.empty() ? "" : ", ") + p.name;
    ThrowUnknownKey("unknown parameter '" + name + "' (known: " + known + ")");
  }
  return i;
}

// The parameters of p's model: a torque-input, symmetric set has no kum, kut
// or *_neg (p.structure, parameters.h), so the mapping shows exactly the keys
// of its file.
std::vector<int> ActiveIndices(const Parameters& p) {
  std::vector<int> v;
  for (int i = 0; i < kNumParameters; ++i) {
    if (p.structure.IsActive(i)) v.push_back(i);
  }
  return v;
}

// The index of a parameter p's model uses; a known parameter the model does
// not use is a KeyError naming the model's input kind.
int ActiveIndexOrThrow(const Parameters& p, const std::string& name) {
  const int i = IndexOrThrow(name);
  if (!p.structure.IsActive(i)) {
    ThrowUnknownKey("parameter '" + name + "' is not part of this model (input: " +
                    InputKindName(p.structure.input) +
                    (p.structure.Asymmetric() ? ", asymmetric propellers" : ", symmetric propellers") +
                    "); load a parameter file that has it");
  }
  return i;
}

py::list Keys(const Parameters& p) {
  py::list l;
  for (int i : ActiveIndices(p)) l.append(py::str(ParameterTable()[i].name));
  return l;
}

py::dict ToDict(const Parameters& p) {
  py::dict d;
  for (int i : ActiveIndices(p)) d[py::str(ParameterTable()[i].name)] = p[i];
  return d;
}

void Update(Parameters* p, const py::dict& values) {
  for (auto item : values) {
    if (!py::isinstance<py::str>(item.first)) ThrowValueError("Params: keys must be parameter names (str)");
    const std::string name = item.first.cast<std::string>();
    (*p)[ActiveIndexOrThrow(*p, name)] = FiniteNumber(item.second, name);
  }
}

SimulatorOptions SimulatorOptionsOf(const std::string& method, double rtol, double atol) {
  SimulatorOptions o;
  if (method == "adams") {
    o.method = SimulatorOptions::Method::kAdams;
  } else if (method == "bdf") {
    o.method = SimulatorOptions::Method::kBdf;
  } else if (method == "dormand_prince") {
    o.method = SimulatorOptions::Method::kDormandPrince;
  } else {
    ThrowValueError("method: '" + method + "' (expected adams, bdf or dormand_prince)");
  }
  o.rtol = rtol;
  o.atol = atol;
  std::string why;
  if (!o.IsValid(&why)) ThrowValueError(why);
  return o;
}

// trms.simulate: the CLI's `trms simulate` (SimulateExperiment) on arrays.
py::array_t<double> SimulateArrays(py::handle params, py::handle t_in, py::handle u_in,
                                   py::handle x0_in, py::handle noise, uint64_t seed,
                                   py::handle d_in, const std::string& method, double rtol,
                                   double atol) {
  const Parameters p = ParamsOf(params, "params");
  const std::vector<double> t = FiniteVector(t_in, "t", -1);
  const size_t n = t.size();
  if (n < 2) ThrowValueError("t: at least 2 samples are needed, got " + std::to_string(n));
  for (size_t k = 1; k < n; ++k) {
    if (!(t[k] > t[k - 1])) {
      ThrowValueError("t: not strictly increasing at index " + std::to_string(k) + " (" +
                      FormatDouble(t[k - 1]) + " then " + FormatDouble(t[k]) + ")");
    }
  }
  long rows = 0;
  const std::vector<double> u = FiniteMatrix(u_in, "u", -1, kNu, &rows);
  if (rows != static_cast<long>(n) && rows != static_cast<long>(n) - 1) {
    ThrowValueError("u: expected " + std::to_string(n) + " (or " + std::to_string(n - 1) +
                    ") rows, one per sample of t, got " + std::to_string(rows));
  }
  StateVector x0;
  if (x0_in.is_none()) {
    const Equilibrium hover = ComputeEquilibrium(p, 0, 0);
    if (!hover.converged) ThrowValueError("params: no hover equilibrium (x0=None needs one)");
    x0 = hover.x;
  } else {
    x0 = StateOf(x0_in, "x0");
  }
  Log inputs;
  inputs.source = "trms.simulate";
  inputs.t = t;
  for (size_t k = 0; k < n; ++k) {
    const size_t r = std::min(k, static_cast<size_t>(rows) - 1);
    inputs.u.push_back(InputVector(u[2 * r], u[2 * r + 1]));
  }
  if (!d_in.is_none()) {
    long drows = 0;
    const std::vector<double> d = FiniteMatrix(d_in, "d", -1, kNd, &drows);
    if (drows != static_cast<long>(n) && drows != static_cast<long>(n) - 1) {
      ThrowValueError("d: expected " + std::to_string(n) + " (or " + std::to_string(n - 1) +
                      ") rows, got " + std::to_string(drows));
    }
    inputs.has_disturbance = true;
    for (size_t k = 0; k < n; ++k) {
      const size_t r = std::min(k, static_cast<size_t>(drows) - 1);
      inputs.d.push_back(DisturbanceVector(d[2 * r], d[2 * r + 1]));
    }
  }
  ExperimentOptions xo;
  xo.simulator = SimulatorOptionsOf(method, rtol, atol);
  if (!noise.is_none()) {
    const double level = FiniteNumber(noise, "noise");
    if (!(level >= 0 && level <= 1e3)) ThrowValueError("noise: " + FormatDouble(level) + ": must be in [0, 1000]");
    xo.noise_sigma = level;
  }
  xo.noise_seed = seed;
  Log log;
  {
    py::gil_scoped_release release;
    log = SimulateExperiment(p, x0, inputs, xo);
  }
  return ToArray2(log.x);
}

// trms.Plant: one trms::Simulator, advanced a sample at a time by the caller.
class Plant {
 public:
  Plant(py::handle params, const std::string& method, double rtol, double atol)
      : sim_(std::make_unique<Simulator>(ParamsOf(params, "params"),
                                         SimulatorOptionsOf(method, rtol, atol))) {}
  void Reset(py::handle x0, double t0) {
    if (!std::isfinite(t0)) ThrowValueError("t0: not a finite number");
    sim_->Reset(t0, StateOf(x0, "x0"));
  }
  py::array_t<double> Advance(double t1, py::handle u_in, py::handle d_in) {
    if (!(std::isfinite(t1) && t1 > sim_->time())) {
      ThrowValueError("t1: " + FormatDouble(t1) + " must be finite and > the plant's time " +
                      FormatDouble(sim_->time()));
    }
    const InputVector u = PairOf(u_in, "u");
    DisturbanceFn d;
    const Scenario* scenario = nullptr;
    DisturbanceVector d_const = DisturbanceVector::Zero();
    if (!d_in.is_none()) {
      if (py::isinstance<Scenario>(d_in)) {
        scenario = d_in.cast<const Scenario*>();
        d = [scenario](double t) { return scenario->Disturbance(t); };
      } else {
        d_const = PairOf(d_in, "d");
        d = [d_const](double) { return d_const; };
      }
    }
    AdvanceOutcome o;
    {
      py::gil_scoped_release release;
      o = sim_->Advance(t1, u, d);
    }
    if (!o.ok()) {
      throw std::runtime_error(std::string("plant: ") + SimStatusName(o.status) + " at t = " +
                               FormatDouble(o.t) + " s: " + o.message);
    }
    return State();
  }
  py::array_t<double> State() const { return ToArray(sim_->state().data(), kNx); }
  double Time() const { return sim_->time(); }
  long Steps() const { return sim_->total_steps(); }

 private:
  std::unique_ptr<Simulator> sim_;
};

}  // namespace

void BindModel(py::module_& m) {
  py::class_<Parameters>(m, "Params",
                         "The TRMS parameter set: a dict-like map name -> value (SI units; "
                         "see .units). Params() is docs/model.md's nominal set; Params(d) "
                         "overrides the names in the dict d.")
      .def(py::init([](py::object values) {
             Parameters p = NominalParameters();
             if (!values.is_none()) {
               if (py::isinstance<Parameters>(values)) return values.cast<Parameters>();
               if (!py::isinstance<py::dict>(values)) ThrowValueError("Params: expected a dict name -> value");
               Update(&p, values.cast<py::dict>());
             }
             return p;
           }),
           py::arg("values") = py::none())
      .def("__getitem__", [](const Parameters& p, const std::string& k) { return p[ActiveIndexOrThrow(p, k)]; })
      .def("__setitem__", [](Parameters& p, const std::string& k, py::handle v) {
        const int i = ActiveIndexOrThrow(p, k);
        p[i] = FiniteNumber(v, k);
      })
      .def("__contains__", [](const Parameters& p, py::handle k) {
        if (!py::isinstance<py::str>(k)) return false;
        const int i = ParameterIndexOf(k.cast<std::string>());
        return i >= 0 && p.structure.IsActive(i);
      })
      .def("__len__", [](const Parameters& p) { return static_cast<int>(ActiveIndices(p).size()); })
      .def("__iter__", [](const Parameters& p) { return Keys(p).attr("__iter__")(); })
      .def("keys", [](const Parameters& p) { return Keys(p); })
      .def("values", [](const Parameters& p) {
        py::list l;
        for (int i : ActiveIndices(p)) l.append(p[i]);
        return l;
      })
      .def("items", [](const Parameters& p) {
        py::list l;
        for (int i : ActiveIndices(p)) l.append(py::make_tuple(ParameterTable()[i].name, p[i]));
        return l;
      })
      .def("get", [](const Parameters& p, const std::string& k, py::object dflt) -> py::object {
        const int i = ParameterIndexOf(k);
        return i < 0 || !p.structure.IsActive(i) ? dflt : py::float_(p[i]);
      }, py::arg("key"), py::arg("default") = py::none())
      .def_property_readonly("input", [](const Parameters& p) {
        return std::string(InputKindName(p.structure.input));
      }, "the model's input kind: 'torque' (u in N m) or 'voltage' (u in V, torque = kum u_m, kut u_t)")
      .def("update", [](Parameters& p, const py::dict& d) { Update(&p, d); })
      .def("to_dict", &ToDict)
      .def("copy", [](const Parameters& p) { return p; })
      .def("__copy__", [](const Parameters& p) { return p; })
      .def("__deepcopy__", [](const Parameters& p, py::handle) { return p; })
      .def("__eq__", [](const Parameters& a, py::handle b) {
        if (!py::isinstance<Parameters>(b)) return false;
        const Parameters& o = b.cast<const Parameters&>();
        if (a.structure != o.structure) return false;
        for (int i : ActiveIndices(a)) {
          if (!(a[i] == o[i])) return false;
        }
        return true;
      })
      .def("__repr__", [](const Parameters& p) {
        std::string s = "trms.Params({";
        bool first = true;
        for (int i : ActiveIndices(p)) {
          s += std::string(first ? "" : ", ") + "'" + ParameterTable()[i].name + "': " + FormatDouble(p[i]);
          first = false;
        }
        return s + "})";
      })
      .def_property_readonly("units", [](const Parameters& p) {
        py::dict d;
        for (int i : ActiveIndices(p)) d[py::str(ParameterTable()[i].name)] = py::str(ParameterTable()[i].unit);
        return d;
      }, "name -> SI unit")
      .def("unit", [](const Parameters&, const std::string& k) {
        return std::string(ParameterTable()[IndexOrThrow(k)].unit);
      })
      .def("info", [](const Parameters&, const std::string& k) {
        const ParameterInfo& i = ParameterTable()[IndexOrThrow(k)];
        py::dict d;
        d["unit"] = i.unit;
        d["nominal"] = i.nominal;
        d["lower"] = i.lower;
        d["upper"] = i.upper;
        d["lower_open"] = i.lower_open;
        d["free_by_default"] = i.free_by_default;
        d["meaning"] = i.meaning;
        return d;
      }, "The parameter's row of docs/model.md's table: unit, nominal, domain, meaning")
      .def("validate", [](const Parameters& p) { return ValidateParameters(p); },
           "The problems of the set (domains, mass matrix SPD, ...); empty when valid");

  m.def("load_params", [](py::handle path) { return LoadParameters(PathOf(path, "path")); },
        py::arg("path"), "Reads a parameter file (YAML, data/params/table1.yaml's schema)");
  m.def("save_params", [](py::handle path, py::handle params, std::vector<std::string> header) {
          const std::string where = PathOf(path, "path");
          const Parameters p = ParamsOf(params, "params");
          SaveParameters(where, p, header);
        }, py::arg("path"), py::arg("params"), py::arg("header") = std::vector<std::string>(),
        "Writes a parameter file atomically (units as comments; header lines as comments)");
  m.def("nominal_params", &NominalParameters, "docs/model.md's nominal parameter set");
  m.def("equilibrium", [](py::handle params, double alpha_v, double alpha_h) {
          const Parameters p = ParamsOf(params, "params");
          const Equilibrium e = ComputeEquilibrium(p, alpha_v, alpha_h);
          py::dict d;
          d["x"] = ToArray(e.x.data(), kNx);
          d["u"] = ToArray(e.u.data(), kNu);
          d["converged"] = e.converged;
          d["residual"] = e.residual;
          return d;
        }, py::arg("params"), py::arg("alpha_v") = 0.0, py::arg("alpha_h") = 0.0,
        "The equilibrium at fixed angles (the hover at 0, 0): dict x, u, converged, residual");
  m.def("state_names", []() {
    std::vector<std::string> v;
    for (int i = 0; i < kNx; ++i) v.push_back(StateName(i));
    return v;
  });
  m.def("input_names", []() {
    std::vector<std::string> v;
    for (int i = 0; i < kNu; ++i) v.push_back(InputName(i));
    return v;
  });

  m.def("simulate", &SimulateArrays, py::arg("params"), py::arg("t"), py::arg("u"),
        py::arg("x0") = py::none(), py::arg("noise") = py::none(), py::arg("seed") = 0,
        py::kw_only(), py::arg("d") = py::none(), py::arg("method") = "adams",
        py::arg("rtol") = 1e-8, py::arg("atol") = 1e-10,
        "States (len(t), 6) of the plant from x0 (None: hover) under the zero-order-hold "
        "inputs u (row k applied on [t[k], t[k+1])), as `trms simulate`: CVODE Adams at "
        "rtol 1e-8, atol 1e-10; noise: the CLI's --noise level (sigma x (1, 1, 10, 10, "
        "100, 100)), seeded by seed; d: optional disturbance torques (len(t), 2)");

  py::class_<Plant>(m, "Plant",
                    "The simulated plant advanced one interval at a time (trms::Simulator). "
                    "The defaults are the closed loop's (Dormand-Prince 5(4), rtol 1e-7, "
                    "atol 1e-8), so a loop written in Python steps the plant as trms "
                    "validate does.")
      .def(py::init<py::handle, const std::string&, double, double>(), py::arg("params"),
           py::arg("method") = "dormand_prince",
           py::arg("rtol") = ClosedLoopOptions::DefaultSimulatorOptions().rtol,
           py::arg("atol") = ClosedLoopOptions::DefaultSimulatorOptions().atol)
      .def("reset", &Plant::Reset, py::arg("x0"), py::arg("t0") = 0.0)
      .def("advance", &Plant::Advance, py::arg("t1"), py::arg("u"), py::arg("d") = py::none(),
           "Integrates to t1 with u held; d: None, 2 constant torques, or a Scenario "
           "(its d(t)). Returns the state at t1; RuntimeError when the integration fails.")
      .def_property_readonly("x", &Plant::State)
      .def_property_readonly("t", &Plant::Time)
      .def_property_readonly("steps", &Plant::Steps);

  py::class_<Scenario>(m, "Scenario", "A scenario file (data/scenarios/*.yaml)")
      .def_readonly("name", &Scenario::name)
      .def_readonly("source", &Scenario::source)
      .def_readonly("duration", &Scenario::duration)
      .def_readonly("transient", &Scenario::transient)
      .def("reference", [](const Scenario& s, double t) {
        const OutputVector w = s.Reference(t);
        return ToArray(w.data(), kNy);
      }, py::arg("t"), "w(t) = (alpha_v, alpha_h) [rad]")
      .def("reference_trajectory", [](const Scenario& s, double t, double tau) {
        const ReferenceSample r = s.ReferenceTrajectory(t, tau);
        return py::make_tuple(ToArray(r.w.data(), kNy), ToArray(r.w_dot.data(), kNy),
                              ToArray(r.w_ddot.data(), kNy));
      }, py::arg("t"), py::arg("tau") = 0.0,
      "(w, w_dot, w_ddot) at t [rad, rad/s, rad/s^2], as the closed loop gives the "
      "controller: analytic for sines, steps and pulses through a critically damped "
      "prefilter of time constant tau [s] (the controller's reference_filter)")
      .def("disturbance", [](const Scenario& s, double t) {
        const DisturbanceVector d = s.Disturbance(t);
        return ToArray(d.data(), kNd);
      }, py::arg("t"), "d(t) = (d_v, d_h) [N m]")
      .def("initial_state", [](const Scenario& s, py::handle p) {
        const StateVector x = s.InitialState(ParamsOf(p, "params"));
        return ToArray(x.data(), kNx);
      }, py::arg("params"))
      .def("plant_from", [](const Scenario& s, py::handle base) {
        return s.PlantFrom(ParamsOf(base, "base"));
      }, py::arg("base"), "The run's plant: the scenario's plant file, else base, times plant_scale")
      .def_property_readonly("plant", [](const Scenario& s) -> py::object {
        if (!s.plant) return py::none();
        return py::cast(*s.plant);
      })
      .def_property_readonly("noise", [](const Scenario& s) -> py::object {
        if (!s.noise.enabled) return py::none();
        py::dict d;
        d["sigma"] = ToArray(s.noise.sigma.data(), kNx);
        d["seed"] = s.noise.seed;
        return d;
      });
  m.def("load_scenario", [](py::handle path) { return LoadScenario(PathOf(path, "path")); },
        py::arg("path"));
}

}  // namespace trms::py_bind

PYBIND11_MODULE(_trms, m) {
  m.doc() = "trms: identification, adaptive RH-LQR control, tuning and validation of the "
            "Twin Rotor MIMO System (C++ library bindings)";
  namespace pb = trms::py_bind;
  trms::QuietSolverLogging();
  pybind11::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const trms::InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
  pb::RegisterUnknownKeyError(m);
  pb::BindModel(m);
  pb::BindControl(m);
  pb::BindStages(m);
}
