"""trms: identification, adaptive RH-LQR control, tuning and validation of the
Twin Rotor MIMO System, from Python (bindings of the C++ libraries; README
"Use from Python").

    params = trms.load_params("data/params/table1.yaml")     # dict-like, SI units
    x = trms.simulate(params, t, u, x0)                      # (len(t), 6) states
    fit = trms.identify(["data/logs/train_multisine.csv"], params)
    fit.estimates, fit.std_errors, fit.report                # report: the CLI's report.json
    c = trms.Controller(model=params, controller="data/controllers/default.yaml")
    u = c.step(t, y, w)                                      # y: the full state (6)
    trms.validate(...), trms.tune(...)                       # the CLI's report dicts

Bad input raises ValueError with the message the CLI prints.
"""
from dataclasses import dataclass, field
from typing import Any, Dict, Optional

from ._trms import (  # noqa: F401
    Controller,
    ControllerConfig,
    Params,
    Plant,
    Scenario,
    UnknownKeyError,
    closed_loop,
    equilibrium,
    input_names,
    load_controller,
    load_params,
    load_scenario,
    nominal_params,
    save_controller,
    save_params,
    simulate,
    state_names,
    tune,
    validate,
)
from . import _trms

__all__ = [
    "Controller", "ControllerConfig", "IdentifyResult", "Params", "Plant", "Scenario",
    "UnknownKeyError", "closed_loop", "equilibrium", "identify", "input_names",
    "load_controller", "load_params", "load_scenario", "nominal_params", "save_controller",
    "save_params", "simulate", "state_names", "tune", "validate",
]


@dataclass
class IdentifyResult:
    """What trms.identify returns: the fitted parameters, their standard errors
    and the report (the dict of `trms identify --report`'s JSON)."""

    ok: bool                   # converged, valid, every free run succeeded (CLI exit 0)
    exit_code: int             # the CLI's: 0, or 1 for a failed fit
    message: str               # why not ok
    estimates: Params          # the fitted set (fixed parameters at their start value)
    report: Dict[str, Any]     # == json.load(open(REPORT.json)) of the CLI
    summary: str               # the CLI's stdout summary
    std_errors: Dict[str, Optional[float]] = field(init=False)  # None: not determined

    def __post_init__(self):
        self.std_errors = {name: entry.get("std_error")
                           for name, entry in self.report.get("parameters", {}).items()}


def identify(logs, params, validate=(), **options) -> IdentifyResult:
    """`trms identify` (apps/stages.h RunIdentify) on the training logs (paths)
    from the starting parameters (Params or a path), with held-out logs
    `validate`. Options are the CLI's flags: free, fix, first_stage_fix,
    bound, segment, loose_continuity (a ratio, 0 or "auto", as --loose-continuity),
    substeps, threads, max_iterations, loss, loss_scale, linear_solver, noise,
    channels, fit_offsets (["alpha_v", "alpha_h"]: per-log encoder offsets,
    report["offsets"]), fit_speed_scale (["omega_m", "omega_t"]: rotor speeds
    in arbitrary units, one scale per channel, report["speed_scale"]), init ("params" or "auto"),
    init_smoothing (seconds or "auto", as --init-smoothing), auto_fix, auto_fix_rounds,
    identifiability_threshold, x0_window, prediction_horizon (seconds, as
    --prediction-horizon), residual_lags, quantization ({"alpha_v": 0.00307}
    or "alpha_v=0.00307,...": the encoder step per channel, as
    --quantization), map (the columns of .mat logs, as --map), out (FIT.yaml; default: a temporary file), report, plots, quiet
    (True). A log may be a CSV or a MATLAB .mat file."""
    r = _trms._identify(logs, params, list(validate) if not isinstance(validate, str)
                        else [validate], dict(options))
    return IdentifyResult(**r)
