import csv

import numpy as np
import pytest

import trms
from conftest import run_cli


def read_log(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    header = rows[0]
    return header, np.array([[float(v) for v in r] for r in rows[1:]])


def inputs(n=301, dt=0.01):
    t = np.arange(n) * dt
    hover = trms.equilibrium(trms.load_params(
        __import__("conftest").data("params/table1.yaml")))["u"]
    u = np.column_stack([hover[0] + 0.004 * np.sin(2 * np.pi * 0.7 * t),
                         hover[1] + 0.002 * np.sign(np.sin(2 * np.pi * 0.3 * t))])
    return t, u


def write_inputs(path, t, u):
    with open(path, "w") as f:
        f.write("t,tau_m,tau_t\n")
        for k in range(len(t)):
            f.write(f"{t[k]!r},{u[k, 0]!r},{u[k, 1]!r}\n")


@pytest.mark.parametrize("noise,seed", [(None, 0), (0.001, 3)])
def test_simulate_equals_the_cli(tmp_path, table1, noise, seed):
    t, u = inputs()
    x0 = np.array([0.01, -0.02, 0.0, 0.0, 120.0, 150.0])
    write_inputs(tmp_path / "in.csv", t, u)
    args = ["simulate", "--params", table1, "--inputs", tmp_path / "in.csv",
            "--x0", ",".join(repr(v) for v in x0), "--out", tmp_path / "out.csv", "--no-plot",
            "--seed", seed]
    if noise:
        args += ["--noise", noise]
    run_cli(*args)
    header, log = read_log(tmp_path / "out.csv")
    x = trms.simulate(trms.load_params(table1), t, u, x0, noise=noise, seed=seed)
    assert x.shape == (len(t), 6)
    cols = [header.index(n) for n in trms.state_names()]
    # The log holds 13 significant digits.
    np.testing.assert_allclose(x, log[:, cols], rtol=2e-12, atol=1e-15)
    assert np.array_equal(x[0], x0) == (noise is None)


def test_simulate_options(table1):
    t, u = inputs(101)
    p = trms.load_params(table1)
    a = trms.simulate(p, t, u[:-1])          # one input per interval is accepted too
    b = trms.simulate(p, t, u)               # x0=None: the hover
    assert np.array_equal(a, b)
    assert np.array_equal(a[0], trms.equilibrium(p)["x"])
    c = trms.simulate(p, t, u, method="dormand_prince", rtol=1e-10, atol=1e-12)
    assert np.max(np.abs(a - c)) < 1e-5
    d = trms.simulate(p, t, u, d=np.tile([0.001, 0.0], (len(t), 1)))
    assert np.max(np.abs(d[:, 0] - a[:, 0])) > 1e-4


def test_plant_steps_like_simulate(table1):
    p = trms.load_params(table1)
    t, u = inputs(51)
    x = trms.simulate(p, t, u, method="dormand_prince", rtol=1e-7, atol=1e-8)
    plant = trms.Plant(p)
    plant.reset(x[0])
    for k in range(len(t) - 1):
        plant.advance(t[k + 1], u[k])
        np.testing.assert_array_equal(plant.x, x[k + 1])
    assert plant.t == t[-1] and plant.steps > 0


@pytest.mark.parametrize("kwargs,message", [
    (dict(t=[0.0]), "at least 2 samples"),
    (dict(t=[0.0, 0.0, 1.0]), "not strictly increasing"),
    (dict(u=np.zeros((3, 3))), r"u: expected shape \(N, 2\), got \(3, 3\)"),
    (dict(u=np.zeros((7, 2))), "expected 3 \\(or 2\\) rows"),
    (dict(u=[[0, 0], [np.nan, 0], [0, 0]]), r"u: entry \[1, 0\] is nan"),
    (dict(x0=[0, 0, 0]), r"x0: expected shape \(6,\)"),
    (dict(x0=[0, 0, 0, 0, np.inf, 0]), "x0: entry \\[4\\] is inf"),
    (dict(t="abc"), "t: expected an array of numbers"),
    (dict(noise=-1), "noise"),
    (dict(method="euler"), "expected adams, bdf or dormand_prince"),
    (dict(rtol=2.0), "rtol must be in"),
    (dict(params="no/such/file.yaml"), "no/such/file.yaml"),
])
def test_bad_input_raises_value_error(table1, kwargs, message):
    args = dict(params=table1, t=[0.0, 0.01, 0.02], u=np.zeros((3, 2)), x0=np.zeros(6))
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        trms.simulate(**args)


def test_plant_bad_input(table1):
    plant = trms.Plant(table1)
    plant.reset(np.zeros(6))
    with pytest.raises(ValueError, match="t1"):
        plant.advance(0.0, [0, 0])
    with pytest.raises(ValueError, match=r"u: expected shape \(2,\)"):
        plant.advance(0.01, [0, 0, 0])
    with pytest.raises(ValueError, match="method"):
        trms.Plant(table1, method="rk1")
