"""trms.Controller with a state estimator (controller key `estimator`): y of
the measured channels, reset(x0) starting the EKF, info's x_hat, bad input as
ValueError; and examples/closed_loop_with_your_plant.py as a smoke test."""
import importlib.util
import math

import numpy as np
import pytest

import trms
from conftest import SOURCE, data


@pytest.fixture
def ekf():
    return trms.Controller(model=data("params/table1.yaml"),
                           controller=data("controllers/encoders.yaml"))


def test_reset_starts_the_estimate_from_x0_or_hover(ekf):
    hover = np.array(ekf.info["x_hat"])
    assert hover[4] > 50 and hover[5] != 0       # the hover's rotor speeds
    assert ekf.info["measured"] == ["alpha_v", "alpha_h"]
    x0 = np.array([0.1, -0.2, 0, 0, 0, 0])
    ekf.reset(x0=x0)
    np.testing.assert_array_equal(ekf.info["x_hat"], x0)
    ekf.reset()
    np.testing.assert_array_equal(ekf.info["x_hat"], hover)


def test_step_takes_the_measured_channels_and_estimates_the_rest(ekf):
    """A measured pitch above the estimate pulls x_hat's pitch up (and its
    rate, through the filter's correlation); the unmeasured channels come from
    the model's prediction (info's x_hat_next)."""
    ekf.reset(x0=np.zeros(6))
    w = np.zeros(2)
    u = ekf.step(0.0, np.array([0.01, 0.0]), w)
    assert u.shape == (2,) and np.all(np.isfinite(u))
    x_hat = ekf.info["x_hat"]
    assert 0 < x_hat[0] < 0.01
    assert ekf.info["x_hat_next"].shape == (6,)
    assert ekf.info["d_hat"].shape == (2,)
    for k in range(1, 50):
        ekf.step(k * ekf.delta, np.array([0.01, 0.0]), w)
    assert abs(ekf.info["x_hat"][0] - 0.01) < 2e-3


def test_bad_measurements_are_value_errors(ekf):
    w = np.zeros(2)
    with pytest.raises(ValueError, match=r"y: expected the estimator's measured channels, "
                                         r"shape \(2,\) \(alpha_v, alpha_h\), got shape \(6,\)"):
        ekf.step(0.0, np.zeros(6), w)
    with pytest.raises(ValueError, match=r"shape \(2,\).*got shape \(2, 1\)"):
        ekf.step(0.0, np.zeros((2, 1)), w)
    with pytest.raises(ValueError, match="y"):
        ekf.step(0.0, np.array([math.nan, 0.0]), w)
    with pytest.raises(ValueError, match="y: expected an array of numbers"):
        ekf.step(0.0, "angles", w)
    full = trms.Controller(model=data("params/table1.yaml"),
                           controller=data("controllers/default.yaml"))
    with pytest.raises(ValueError, match=r"the full state, shape \(6,\)"):
        full.step(0.0, np.zeros(2), w)
    # The controller survives: a good sample after the bad ones.
    assert np.all(np.isfinite(ekf.step(0.0, np.zeros(2), w)))


def test_unknown_estimator_keys_are_errors(tmp_path):
    text = open(data("controllers/encoders.yaml")).read().replace(
        "  type: ekf\n", "  type: ekf\n  gain: 3\n")
    bad = tmp_path / "bad.yaml"
    bad.write_text(text)
    with pytest.raises(ValueError, match="gain"):
        trms.Controller(model=data("params/table1.yaml"), controller=str(bad))


def test_controller_config_estimator_as_a_dict():
    """ControllerConfig.estimator reads and writes the file's keys: a
    full-state config given encoders.yaml's estimator steps like the file."""
    enc = trms.load_controller(data("controllers/encoders.yaml"))
    est = enc.estimator
    assert est["type"] == "ekf" and est["measured"] == ["alpha_v", "alpha_h"]
    assert est["measurement_noise"] == {"alpha_v": 1e-4, "alpha_h": 1e-4}
    q = 2 * math.pi / 2048
    assert est["quantization"] == {"step": {"alpha_v": q, "alpha_h": q}}
    assert set(est["process_noise"]) == {"alpha_v", "alpha_h", "dalpha_v", "dalpha_h",
                                         "omega_m", "omega_t", "d_v", "d_h"}
    full = trms.load_controller(data("controllers/default.yaml"))
    assert full.estimator["type"] == "none"
    full.estimator = est
    a = trms.Controller(model=data("params/table1.yaml"), controller=full)
    b = trms.Controller(model=data("params/table1.yaml"),
                        controller=data("controllers/encoders.yaml"))
    assert a.info["measured"] == ["alpha_v", "alpha_h"]
    w = np.array([0.1, 0.2])
    for k in range(5):
        y = np.array([0.001 * k, -0.002 * k])
        np.testing.assert_array_equal(a.step(k * 0.01, y, w), b.step(k * 0.01, y, w))
    full.estimator = None
    assert full.estimator["type"] == "none"
    with pytest.raises(ValueError, match="estimator: unknown key 'gain'"):
        full.estimator = {"type": "ekf", "gain": 3}
    with pytest.raises(ValueError, match="estimator.measured: unknown channel 'beta'"):
        full.estimator = {"type": "ekf", "measured": ["beta"]}
    with pytest.raises(ValueError, match="estimator.type: 'ukf'"):
        full.estimator = {"type": "ukf"}
    with pytest.raises(ValueError, match="measurement_noise.alpha_v"):
        full.estimator = {"measurement_noise": {"alpha_v": math.nan}}
    with pytest.raises(ValueError, match="estimator.quantization: unknown key 'bits'"):
        full.estimator = {"type": "ekf", "quantization": {"bits": 11}}
    full.estimator = {**est, "quantization": {"counts_per_rev": 2048}}
    assert full.estimator["quantization"] == est["quantization"]
    # The disturbance model (default random_walk: no keys in the dict).
    assert est["disturbance_model"] == "integrated_random_walk"
    assert est["disturbance_rate_noise"] == {"d_v": 0.003, "d_h": 0.0015}
    rw = {k: v for k, v in est.items() if not k.startswith("disturbance_")}
    full.estimator = rw
    assert "disturbance_model" not in full.estimator
    full.estimator = {**rw, "disturbance_model": "integrated_random_walk",
                      "disturbance_rate_noise": {"d_v": 0.01}}
    assert full.estimator["disturbance_rate_noise"] == {"d_v": 0.01, "d_h": 0.0}
    with pytest.raises(ValueError, match="estimator.disturbance_model: 'sine'"):
        full.estimator = {**rw, "disturbance_model": "sine"}
    with pytest.raises(ValueError, match="estimator.disturbance_rate_noise.d_v"):
        full.estimator = {**rw, "disturbance_rate_noise": {"d_v": 0.01}}


def test_the_closed_loop_with_your_plant_example_runs():
    spec = importlib.util.spec_from_file_location(
        "closed_loop_with_your_plant", SOURCE / "examples" / "closed_loop_with_your_plant.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    rmse, est = example.run(duration=4.0)
    assert np.all(np.isfinite(rmse)) and np.all(np.isfinite(est))
    # 4 s from rest: the transient's tail, yet the angles within a few degrees
    # and the estimate of the angles within a few encoder steps.
    assert rmse[0] < 0.1 and rmse[1] < 0.2
    assert est[0] < 5 * 2 * math.pi / 2048 and est[1] < 5 * 2 * math.pi / 2048


def test_closed_loop_returns_the_estimate():
    """trms.closed_loop with an estimator returns x_hat beside x: the
    estimate of the quantised angles within one encoder step of the plant's."""
    c = trms.Controller(model=data("params/table1.yaml"),
                        controller=data("controllers/encoders.yaml"))
    r = trms.closed_loop(data("scenarios/encoders.yaml"), c)
    assert r["status"] == "success"
    assert r["x_hat"].shape == r["x"].shape
    after = r["t"] >= 10
    err = np.sqrt(np.mean((r["x_hat"][after, :2] - r["x"][after, :2]) ** 2, axis=0))
    assert np.all(err > 0) and np.all(err < 2 * math.pi / 2048)
    full = trms.Controller(model=data("params/table1.yaml"),
                           controller=data("controllers/default.yaml"))
    assert "x_hat" not in trms.closed_loop(data("scenarios/fig4.yaml"), full)
