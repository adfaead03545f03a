#!/usr/bin/env python3
"""A lower bound on the tracking RMSE any controller can reach on a scenario's
reference steps, within the controller file's input bounds.

After a step of amplitude A at t0 the error on that axis is at least
A - D(tau), where D(tau) is the farthest the angle can have moved tau seconds
later. D is taken from the model started at the equilibrium of the reference
just before the step (the loop settled), with the step's own input at its
bound and the other input held at its lower bound, its equilibrium value or
its upper bound (the largest of the three; the running maximum over time).
That is the bang-bang push of a rotor whose speed has to build up: for a beam
driven by two spinning-up rotors nothing moves the angle faster, though a
time-varying use of the coupling is not searched, so the figure is a bound of
the model under these inputs, not a proof over every input signal.
The RMSE bound sums these errors over the scenario's window after the
transient (the samples before each step count as zero error).

    PYTHONPATH=build/python /usr/bin/python3 examples/step_rmse_bound.py \\
        --model data/params/table1.yaml --controller data/controllers/default.yaml \\
        --scenario data/scenarios/rest_start.yaml [--json]
"""
import argparse
import json
import sys

import numpy as np

import trms

JUMP = 0.01  # [rad] in one sample: a step (a sine of 0.2 rad at 8 s moves 1.6e-3)


def find_steps(scenario, delta):
    """(t0, axis, amplitude, w_before) for every jump of the reference."""
    t = np.arange(0.0, scenario.duration + delta / 2, delta)
    w = np.array([scenario.reference(tk) for tk in t])
    steps = []
    for k in range(1, t.size):
        for axis in (0, 1):
            jump = w[k, axis] - w[k - 1, axis]
            if abs(jump) > JUMP:
                steps.append((t[k], axis, jump, w[k - 1].copy()))
    return steps


def reach(params, controller, axis, amplitude, w_before, horizon, delta):
    """D(tau) on the grid 0, delta, ... horizon: the farthest displacement."""
    eq = trms.equilibrium(params, float(w_before[0]), float(w_before[1]))
    if not eq["converged"]:
        raise ValueError(f"no equilibrium at the reference {w_before} before the step")
    x0, u0 = eq["x"], eq["u"]
    t = np.arange(0.0, horizon + delta / 2, delta)
    other = 1 - axis
    best = np.full(t.size, -np.inf)
    for u_other in (controller.u_min[other], u0[other], controller.u_max[other]):
        u = np.zeros((t.size, 2))
        u[:, axis] = controller.u_max[axis] if amplitude > 0 else controller.u_min[axis]
        u[:, other] = u_other
        x = trms.simulate(params, t, u, x0)
        best = np.maximum(best, (x[:, axis] - x0[axis]) * np.sign(amplitude))
    return np.maximum.accumulate(best)


def bound(params, controller, scenario):
    delta = controller.delta
    steps = find_steps(scenario, delta)
    n_window = int(round((scenario.duration - scenario.transient) / delta)) + 1
    sums = [0.0, 0.0]
    rows = []
    for i, (t0, axis, amp, w_before) in enumerate(steps):
        # The step's error lasts until the next step on the same axis or the end.
        later = [s[0] for s in steps[i + 1:] if s[1] == axis]
        t_end = later[0] if later else scenario.duration
        D = reach(params, controller, axis, amp, w_before, t_end - t0, delta)
        e = np.maximum(0.0, abs(amp) - D)
        tau = np.arange(D.size) * delta
        in_window = (t0 + tau >= scenario.transient - 1e-9) & (t0 + tau < t_end - 1e-9)
        sums[axis] += float(np.sum(e[in_window] ** 2))
        reached = np.nonzero(e <= 0)[0]
        rows.append({"time": t0, "channel": trms.state_names()[axis], "amplitude": amp,
                     "earliest_arrival_s": float(reached[0] * delta) if reached.size else None})
    rmse = {name: float(np.sqrt(sums[a] / n_window)) for a, name in enumerate(("alpha_v", "alpha_h"))}
    return {"scenario": scenario.name, "steps": rows, "rmse_after_transient_bound": rmse}


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", required=True, help="model parameters (YAML)")
    ap.add_argument("--controller", required=True, help="controller file: its u_min, u_max, delta")
    ap.add_argument("--scenario", required=True, help="scenario with step references (YAML)")
    ap.add_argument("--json", action="store_true", help="print the result as JSON")
    a = ap.parse_args(argv)
    try:
        result = bound(trms.load_params(a.model), trms.load_controller(a.controller),
                       trms.load_scenario(a.scenario))
    except ValueError as e:
        print(f"step_rmse_bound: error: {e}", file=sys.stderr)
        return 2
    if a.json:
        print(json.dumps(result, indent=2))
        return 0
    if not result["steps"]:
        print(f"{result['scenario']}: no step in the reference (jumps > {JUMP} rad in a sample)")
    for s in result["steps"]:
        arrival = s["earliest_arrival_s"]
        print(f"{result['scenario']}: {s['channel']} step {s['amplitude']:+.3g} rad at {s['time']:g} s: "
              + (f"reached {arrival:.2f} s later at the earliest" if arrival is not None
                 else "not reachable before the next step"))
    b = result["rmse_after_transient_bound"]
    print(f"rmse_after_transient >= {b['alpha_v']:.4g} (alpha_v), {b['alpha_h']:.4g} (alpha_h) rad "
          "for any controller within these input bounds")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
