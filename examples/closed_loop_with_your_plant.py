#!/usr/bin/env python3
"""Your own plant closed with trms.Controller, sample by sample, as on a rig.

The plant here is not trms's: a TRMS-like helicopter written in numpy (fixed
step RK4 at 1 ms), with parameters a little off the controller's model (thrust
-5 %, pivot friction +20 %, an extra rotor lag) and the disturbance torques of
the paper's Fig. 4. Only what a rig's encoders give reaches the controller:
the two angles quantised to 2048 counts per revolution, every 10 ms. The
controller (data/controllers/encoders.yaml) estimates the full state with its
extended Kalman filter and returns the motor torques.

    PYTHONPATH=build/python /usr/bin/python3 examples/closed_loop_with_your_plant.py [DURATION_S]

Prints the tracking RMSE after a 10 s transient (or the last half of a shorter
run) and the estimator's RMSE of its x_hat vs the plant's state.
"""
import math
import os
import sys

import numpy as np

import trms

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "data")


class MyPlant:
    """The user's plant: x = (alpha_v, alpha_h, dalpha_v, dalpha_h, omega_m,
    omega_t), u = motor torques (tau_m, tau_t) [N m]. Equations of the same
    family as trms's model, written here on their own, with its own numbers."""

    def __init__(self, p):
        self.p = dict(p)
        self.p["kfv"] *= 0.95   # a weaker main rotor than the controller believes
        self.p["kfh"] *= 0.95
        self.p["Bv"] *= 1.2     # more pivot friction
        self.p["Bh"] *= 1.2
        self.x = np.zeros(6)
        self.tau = np.zeros(2)  # motor torque after a 5 ms lag the model does not have

    def rate(self, x, tau, d):
        p = self.p
        av, ah, dv, dh, wm, wt = x
        s, c = math.sin(av), math.cos(av)
        i12 = p["a2"] * s - p["a3"] * c
        i22 = p["a5"] + p["a4"] * c * c
        M = np.array([[p["a1"], i12, 0, p["a6"]],
                      [i12, i22, p["a7"] * c, 0],
                      [0, p["a7"] * c, p["a7"], 0],
                      [p["a6"], 0, 0, p["a6"]]])
        c12 = s * (p["a4"] * dh * c + p["a7"] * wm)
        c21 = -2 * p["a4"] * s * c * dh - p["a7"] * wm * s + (p["a2"] * c + p["a3"] * s) * dv
        c31 = -p["a7"] * dh * s
        wm2, wt2 = wm * abs(wm), wt * abs(wt)
        ratio = p["r_mr"] / (4 * (p["H"] + p["lm"] * s))
        Tm = p["lm"] * p["kfv"] * wm2 / (1 - ratio * ratio)
        rhs = np.array([
            Tm - p["ktt"] * wt2 - p["Bv"] * dv - p["Fv"] * math.tanh(dv / p["eps_f"])
            - p["kg"] * Tm * dh * c + d[0] - (c12 * dh + p["b2"] * s + p["b1"] * c),
            p["lt"] * p["kfh"] * wt2 * c - p["ktm"] * wm2 * c - p["Bh"] * dh
            - p["Fh"] * math.tanh(dh / p["eps_f"]) - p["Cc"] * (ah - p["ah0"]) + d[1] - c21 * dv,
            tau[0] - p["ktv"] * wm2 - p["Bmr"] * wm - c31 * dv,
            tau[1] - p["kth"] * wt2 - p["Btr"] * wt])
        acc = np.linalg.solve(M, rhs)
        return np.array([dv, dh, *acc])

    def advance(self, t, dt, u, h=1e-3):
        """Integrates [t, t + dt] with the input u held (RK4, step h)."""
        n = max(1, round(dt / h))
        h = dt / n
        for i in range(n):
            ti = t + i * h
            self.tau += (h / 0.005) * (np.asarray(u) - self.tau)  # the motor's lag
            d = disturbance(ti + 0.5 * h)
            k1 = self.rate(self.x, self.tau, d)
            k2 = self.rate(self.x + 0.5 * h * k1, self.tau, d)
            k3 = self.rate(self.x + 0.5 * h * k2, self.tau, d)
            k4 = self.rate(self.x + h * k3, self.tau, d)
            self.x = self.x + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)


def reference(t):
    """Fig. 4's references [rad] and their first two derivatives."""
    wv, wh = 2 * math.pi / 20, 2 * math.pi / 30
    w = np.array([0.2 * math.sin(wv * t), 0.5 * math.sin(wh * t)])
    w_dot = np.array([0.2 * wv * math.cos(wv * t), 0.5 * wh * math.cos(wh * t)])
    w_ddot = -np.array([wv * wv, wh * wh]) * w
    return w, w_dot, w_ddot


def disturbance(t):
    return (0.004 * math.sin(2 * math.pi * t / 7), 0.002 * math.sin(2 * math.pi * t / 11 + 1))


def encoders(x, counts=2048):
    """What the rig measures: both angles, quantised to the encoder's counts."""
    q = 2 * math.pi / counts
    return np.round(x[:2] / q) * q


def run(duration=60.0, transient=10.0):
    model = trms.load_params(os.path.join(DATA, "params", "table1.yaml"))
    controller = trms.Controller(model=model,
                                 controller=os.path.join(DATA, "controllers", "encoders.yaml"))
    plant = MyPlant(model)
    plant.x = np.zeros(6)              # level beam, rotors stopped
    controller.reset(x0=plant.x)       # the estimator starts from the known start
    transient = min(transient, duration / 2)
    delta = controller.delta
    errors, estimation = [], []
    for k in range(int(round(duration / delta)) + 1):
        t = k * delta
        w, w_dot, w_ddot = reference(t)
        u = controller.step(t, encoders(plant.x), w, w_dot, w_ddot)
        if t >= transient:
            errors.append(w - plant.x[:2])
            estimation.append(controller.info["x_hat"] - plant.x)
        plant.advance(t, delta, u)
        if not np.all(np.isfinite(plant.x)) or abs(plant.x[0]) > 1.5:
            raise RuntimeError(f"the loop diverged at t = {t:.2f} s")
    rmse = np.sqrt(np.mean(np.square(errors), axis=0))
    est = np.sqrt(np.mean(np.square(estimation), axis=0))
    return rmse, est


if __name__ == "__main__":
    duration = float(sys.argv[1]) if len(sys.argv) > 1 else 60.0
    rmse, est = run(duration)
    print(f"tracking RMSE after transient: alpha_v {rmse[0]:.4g} rad, alpha_h {rmse[1]:.4g} rad")
    print("estimation RMSE (x_hat - x): " +
          ", ".join(f"{n} {v:.3g}" for n, v in zip(trms.state_names(), est)))
