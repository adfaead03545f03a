#!/usr/bin/env python3
"""The trms pipeline from Python: identify the model from the shipped logs,
tune the adaptive RH-LQR on it, validate the tuned controller against the
hover-LQR baseline, then run the tuned controller in a loop written here
(trms.Controller + trms.Plant) and plot it when matplotlib is installed.

    PYTHONPATH=build/python /usr/bin/python3 examples/identify_tune_validate.py [OUT_DIR] [BUDGET]
"""
import math
import os
import sys

import numpy as np

import trms

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "data")
out = sys.argv[1] if len(sys.argv) > 1 else "results-python"
budget = int(sys.argv[2]) if len(sys.argv) > 2 else 100
os.makedirs(out, exist_ok=True)

# 1. Identification (the CLI's `trms identify`; the report is its report.json).
fit = trms.identify([os.path.join(DATA, "logs", "train_multisine.csv"),
                     os.path.join(DATA, "logs", "train_prbs.csv")],
                    os.path.join(DATA, "params", "table1.yaml"),
                    validate=[os.path.join(DATA, "logs", "validate_chirp.csv")],
                    out=os.path.join(out, "fit.yaml"), report=os.path.join(out, "report.json"))
print(f"identify: {fit.report['status']}, {fit.report['solver']['iterations']} iterations")
for name in ("a1", "b1", "b2", "kfv", "kfh"):
    print(f"  {name:4s} = {fit.estimates[name]:.6g} +- {fit.std_errors[name]:.2g} "
          f"{fit.estimates.unit(name)}")
held_out = fit.report["fit_percent"]["validate_chirp.csv"]
print("  held-out fit %: " + ", ".join(f"{k} {v:.2f}" for k, v in held_out.items()))

# 2. Tuning on the identified model (the CLI's `trms tune`; TUNE.json's dict).
scenarios = [os.path.join(DATA, "scenarios", s) for s in ("fig4.yaml", "fig5.yaml")]
tuned_path = os.path.join(out, "tuned.yaml")
tune = trms.tune(fit.estimates, os.path.join(DATA, "controllers", "default.yaml"), scenarios,
                 budget=budget, out=tuned_path)
print(f"tune: objective {tune['start_cost']:.6g} -> {tune['best_cost']:.6g} "
      f"in {tune['evaluations']} evaluations")

# 3. Validation of the tuned controller (the CLI's `trms validate`; report.json's dict).
report = trms.validate(fit.estimates, tuned_path, scenarios, out=os.path.join(out, "validate"))
for name, s in report["scenarios"].items():
    for who in (report["controller_type"], "lqr_hover"):
        rmse = s[who]["rmse_after_transient"]
        print(f"validate: {name:5s} {who:9s} rmse after transient "
              f"alpha_v {rmse['alpha_v']:.4g} alpha_h {rmse['alpha_h']:.4g} rad")
print(f"validate: verdict {'PASS' if report['all_passed'] else 'FAIL'}")

# 4. The tuned controller in a loop written in Python, on fig4.
scenario = trms.load_scenario(scenarios[0])
controller = trms.Controller(model=fit.estimates, controller=tuned_path)
plant = trms.Plant(scenario.plant_from(fit.estimates))
plant.reset(scenario.initial_state(fit.estimates))
n = math.floor(scenario.duration / controller.delta + 1e-9)
t = np.arange(n + 1) * controller.delta
tau = controller.config.reference_filter
refs = [scenario.reference_trajectory(tk, tau) for tk in t]  # (w, dw/dt, d2w/dt2)
w = np.array([r[0] for r in refs])
y = np.zeros((n + 1, 2))
for k, tk in enumerate(t):
    y[k] = plant.x[:2]
    # y: the full state (no estimator yet); the reference's derivatives feed
    # the trajectory-aware target
    u = controller.step(tk, plant.x, w[k], refs[k][1], refs[k][2])
    if k < n:
        plant.advance(t[k + 1], u, d=scenario)
after = t >= scenario.transient
rmse = np.sqrt(np.mean((w[after] - y[after]) ** 2, axis=0))
print(f"python loop on fig4: rmse after transient alpha_v {rmse[0]:.4g} alpha_h {rmse[1]:.4g} rad")

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("(matplotlib not installed: no plot)")
else:
    fig, axes = plt.subplots(2, 1, sharex=True)
    for i, name in enumerate(("alpha_v", "alpha_h")):
        axes[i].plot(t, w[:, i], "--", label="reference")
        axes[i].plot(t, y[:, i], label="tuned rh_lqr")
        axes[i].set_ylabel(f"{name} [rad]")
        axes[i].legend()
    axes[1].set_xlabel("t [s]")
    fig.savefig(os.path.join(out, "fig4_python_loop.png"), dpi=120)
    print(f"plot: {os.path.join(out, 'fig4_python_loop.png')}")
