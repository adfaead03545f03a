"""examples/step_rmse_bound.py: the lower bound on a step scenario's RMSE
holds for the controllers trms ships (they cannot beat it), and a scenario
without steps has a zero bound."""
import importlib.util

import pytest

import trms
from conftest import SOURCE, data


@pytest.fixture(scope="module")
def example():
    spec = importlib.util.spec_from_file_location(
        "step_rmse_bound", SOURCE / "examples" / "step_rmse_bound.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_no_controller_beats_the_bound_on_rest_start(example):
    params = trms.load_params(data("params/table1.yaml"))
    controller = trms.load_controller(data("controllers/default.yaml"))
    scenario = trms.load_scenario(data("scenarios/rest_start.yaml"))
    b = example.bound(params, controller, scenario)
    assert [(s["channel"], s["time"]) for s in b["steps"]] == [("alpha_v", 20.0), ("alpha_h", 25.0)]
    for s in b["steps"]:
        assert 0.1 < s["earliest_arrival_s"] < 3.0
    bound = b["rmse_after_transient_bound"]
    assert bound["alpha_v"] > 0.01 and bound["alpha_h"] > 0.01
    report = trms.validate(params, controller, data("scenarios/rest_start.yaml"), threads=1)
    runs = report["scenarios"]["rest_start"]
    for name in ("rh_lqr", "lqr_hover", "rh_lqr_paper"):
        measured = runs[name]["rmse_after_transient"]
        for ch in ("alpha_v", "alpha_h"):
            assert bound[ch] <= measured[ch], (name, ch, bound[ch], measured[ch])


def test_a_scenario_without_steps_has_no_bound(example):
    b = example.bound(trms.load_params(data("params/table1.yaml")),
                      trms.load_controller(data("controllers/default.yaml")),
                      trms.load_scenario(data("scenarios/fig4.yaml")))
    assert b["steps"] == []
    assert b["rmse_after_transient_bound"] == {"alpha_v": 0.0, "alpha_h": 0.0}
