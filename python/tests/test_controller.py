import csv
import math

import numpy as np
import pytest

import trms
from conftest import data, run_cli


def python_closed_loop(model_path, config, scenario_path):
    """The closed loop of control/src/closed_loop.cc written in Python: the
    plant (Dormand-Prince, the closed loop's tolerances) advanced one sample
    at a time with the scenario's d(t), the controller stepped at t_k = k delta
    on the plant state with w(t_k) and its derivatives (the trajectory-aware
    target's reference)."""
    model = trms.load_params(model_path)
    sc = trms.load_scenario(scenario_path)
    plant_params = sc.plant_from(sc.plant if sc.plant is not None else model)
    c = trms.Controller(model=model, controller=config)
    c.reset()
    plant = trms.Plant(plant_params)
    plant.reset(sc.initial_state(plant_params))
    n = math.floor(sc.duration / c.delta + 1e-9)
    xs, us = [], []
    for k in range(n + 1):
        t = k * c.delta
        x = plant.x
        w, w_dot, w_ddot = sc.reference_trajectory(t, c.config.reference_filter)
        u = c.step(t, x, w, w_dot, w_ddot)
        xs.append(x)
        us.append(u)
        if k == n:
            break
        plant.advance((k + 1) * c.delta, u, d=sc)
    return np.array(xs), np.array(us), c


def read_traces(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    h = rows[0]
    body = rows[1:]
    col = lambda names: np.array([[float(r[h.index(n)]) for n in names] for r in body])
    return col(trms.state_names()), col(["tau_m", "tau_t"]), col(["t"])[:, 0]


@pytest.fixture(scope="module")
def cli_traces(tmp_path_factory):
    out = tmp_path_factory.mktemp("validate") / "fig4"
    run_cli("validate", "--model", data("params/table1.yaml"), "--controller",
            data("controllers/default.yaml"), "--scenario", data("scenarios/fig4.yaml"),
            "--out", out, "--no-plots", "--quiet", "--threads", "1")
    return out


@pytest.mark.parametrize("controller_type", ["rh_lqr", "lqr_hover"])
def test_python_loop_equals_the_cpp_loop_on_fig4(cli_traces, controller_type):
    cfg = trms.load_controller(data("controllers/default.yaml"))
    cfg.type = controller_type
    x, u, c = python_closed_loop(data("params/table1.yaml"), cfg, data("scenarios/fig4.yaml"))
    cx, cu, ct = read_traces(cli_traces / f"traces_fig4_{controller_type}.csv")
    assert x.shape == cx.shape == (6001, 6)
    assert ct[-1] == 60.0
    # trms validate's traces (round-trip decimal): the C++ closed loop.
    assert np.max(np.abs(x - cx)) <= 1e-9
    assert np.max(np.abs(u - cu)) <= 1e-9
    # And the library loop bound directly: the same numbers, bit for bit.
    r = trms.closed_loop(data("scenarios/fig4.yaml"), c)
    assert r["status"] == "success"
    np.testing.assert_array_equal(r["x"], x)
    np.testing.assert_array_equal(r["u"], u)
    print(f"{controller_type}: max |x_py - x_cli| = {np.max(np.abs(x - cx)):.3g}, "
          f"max |u_py - u_cli| = {np.max(np.abs(u - cu)):.3g}")


def test_step_info_and_reset(table1, default_controller):
    c = trms.Controller(model=table1, controller=default_controller)
    hover = trms.equilibrium(table1)["x"]
    assert np.array_equal(c.info["x_hat"], hover)
    assert c.type == "rh_lqr" and c.delta == 0.01
    x0 = np.zeros(6)
    c.reset(x0=x0)
    assert np.array_equal(c.info["x_hat"], x0)
    u = c.step(0.0, x0, [0.0, 0.0])
    assert u.shape == (2,)
    info = c.info
    assert "startup" in info["events"]
    assert np.all(u >= info["u_min"]) and np.all(u <= info["u_max"])
    y = hover.copy()
    u1 = c.step(0.01, y, np.array([0.1, 0.2]))
    info = c.info
    assert set(info) >= {"R_scale", "R_diag", "saturated", "care_iterations", "care_solves",
                         "rescales", "x_hat", "counts", "events"}
    assert info["care_solves"] >= 1 and info["care_iterations"] >= 0
    assert np.array_equal(info["x_hat"], y)
    assert info["counts"]["samples"] == 2
    assert info["saturated"] == ("saturated" in info["events"])
    # reset: the same inputs again.
    c.reset(x0=x0)
    assert np.array_equal(c.step(0.0, x0, [0.0, 0.0]), u)
    assert np.array_equal(c.step(0.01, y, [0.1, 0.2]), u1)


def test_controller_from_objects(default_controller):
    p = trms.nominal_params()
    cfg = trms.ControllerConfig()
    cfg.Q = [1, 1, 0.1, 0.1, 1e-4, 1e-4]
    c = trms.Controller(model=p, controller=cfg)
    assert np.array_equal(c.config.Q, np.diag([1, 1, 0.1, 0.1, 1e-4, 1e-4]))
    loaded = trms.load_controller(default_controller)
    assert loaded.validate() == ""
    assert loaded.type == "rh_lqr"


@pytest.mark.parametrize("y,w,message", [
    (np.zeros(2), [0, 0], r"full state, shape \(6,\)"),
    (np.zeros((6, 1)), [0, 0], r"full state"),
    ([0, 0, np.nan, 0, 0, 0], [0, 0], r"y: entry \[2\] is nan"),
    (np.zeros(6), [0, 0, 0], r"w: expected shape \(2,\)"),
    (np.zeros(6), [np.inf, 0], r"w: entry \[0\] is inf"),
    ("abc", [0, 0], "y: expected an array of numbers"),
])
def test_step_bad_input(table1, default_controller, y, w, message):
    c = trms.Controller(model=table1, controller=default_controller)
    with pytest.raises(ValueError, match=message):
        c.step(0.0, y, w)
    with pytest.raises(ValueError, match="t: not a finite"):
        c.step(math.nan, np.zeros(6), [0, 0])


def test_controller_bad_files(tmp_path, table1, default_controller):
    bad = tmp_path / "c.yaml"
    bad.write_text(open(default_controller).read().replace("mu:", "mu_typo:"))
    with pytest.raises(ValueError, match="mu_typo"):
        trms.Controller(model=table1, controller=str(bad))
    cfg = trms.ControllerConfig()
    cfg.mu = 1.5
    with pytest.raises(ValueError, match="mu"):
        trms.Controller(model=table1, controller=cfg)
    with pytest.raises(ValueError, match="controller: expected"):
        trms.Controller(model=table1, controller=42)
    with pytest.raises(TypeError):
        trms.Controller(table1, default_controller)  # keyword-only
    with pytest.raises(ValueError):
        cfg.Q = np.zeros((3, 3))
