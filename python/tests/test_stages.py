"""trms.identify, trms.validate, trms.tune return the CLI's reports."""
import numpy as np
import pytest

import trms
from conftest import assert_same_fit_report, cli_error, data, load_json, run_cli, without_timing


def test_validate_dict_equals_the_cli_report(tmp_path, table1, default_controller):
    scenarios = [data("scenarios/fig4.yaml"), data("scenarios/mismatch15.yaml")]
    run_cli("validate", "--model", table1, "--controller", default_controller,
            *sum((["--scenario", s] for s in scenarios), []), "--out", tmp_path / "cli",
            "--no-plots", "--quiet", "--threads", "2")
    cli = load_json(tmp_path / "cli" / "report.json")
    py = trms.validate(table1, default_controller, scenarios, threads=2)
    assert without_timing(py) == without_timing(cli)
    assert py["all_passed"] == cli["all_passed"]
    assert "wall_time_s" in py  # the timing fields are there, only not compared


def test_validate_from_objects_and_out(tmp_path, default_controller):
    p = trms.load_params(data("params/table1.yaml"))
    cfg = trms.load_controller(default_controller)
    py = trms.validate(p, cfg, data("scenarios/fig4.yaml"), out=str(tmp_path / "v"), threads=1)
    assert (tmp_path / "v" / "report.json").exists()
    on_disk = load_json(tmp_path / "v" / "report.json")
    assert py == on_disk


def test_tune_dict_equals_the_cli_report(tmp_path, table1, default_controller):
    args = dict(budget=20, population=10, seed=3, threads=2)
    run_cli("tune", "--model", table1, "--controller", default_controller,
            "--scenario", data("scenarios/fig4.yaml"), "--budget", 20, "--population", 10,
            "--seed", 3, "--threads", 2, "--out", tmp_path / "tuned.yaml",
            "--report", tmp_path / "tune.json", "--quiet")
    cli = load_json(tmp_path / "tune.json")
    py = trms.tune(table1, default_controller, [data("scenarios/fig4.yaml")],
                   out=str(tmp_path / "py.yaml"), **args)
    assert without_timing(py) == without_timing(cli)
    assert py["evaluations"] == 20
    assert (tmp_path / "py.yaml").read_text() == (tmp_path / "tuned.yaml").read_text()


def test_identify_result_equals_the_cli_report(tmp_path, table1):
    logs = [data("logs/train_multisine.csv")]
    held_out = [data("logs/validate_chirp.csv")]
    p = run_cli("identify", "--params", table1, "--log", logs[0], "--validate", held_out[0],
                "--out", tmp_path / "fit.yaml", "--report", tmp_path / "report.json", "--quiet")
    assert p.returncode == 0
    cli = load_json(tmp_path / "report.json")
    r = trms.identify(logs, table1, validate=held_out)
    assert_same_fit_report(r.report, cli)
    assert r.ok and r.exit_code == 0 and r.report["status"] == "ok"
    fitted = trms.load_params(tmp_path / "fit.yaml")
    assert r.estimates == fitted
    for name, entry in cli["parameters"].items():
        assert r.estimates[name] == entry["estimate"]
        assert r.std_errors[name] == pytest.approx(entry["std_error"], rel=1e-13)
    assert r.std_errors["a1"] > 0 and r.std_errors["lm"] == 0  # free / held
    assert "a1" in r.summary


def test_failed_fit_returns_the_clis_failed_report(tmp_path, table1):
    # Five free parameters from Table I end far from the logs: the CLI exits 1
    # with "status": "failed"; Python returns the same report with ok False.
    log = data("logs/train_multisine.csv")
    p = run_cli("identify", "--params", table1, "--log", log, "--free", "a1,b1,b2,kfv,Bv",
                "--max-iterations", 30, "--out", tmp_path / "fit.yaml",
                "--report", tmp_path / "report.json", "--quiet")
    assert p.returncode == 1 and not (tmp_path / "fit.yaml").exists()
    cli = load_json(tmp_path / "report.json")
    r = trms.identify(log, table1, free=["a1", "b1", "b2", "kfv", "Bv"], max_iterations=30)
    assert not r.ok and r.exit_code == 1 and r.report["status"] == "failed"
    assert_same_fit_report(r.report, cli)
    assert r.message == cli["message"] and "--segment" in r.message


@pytest.mark.parametrize("call,flags", [
    (lambda t, c: trms.validate(t, c, data("scenarios/fig4.yaml"), threads=-1),
     ["validate", "--threads", "-1"]),
    (lambda t, c: trms.tune(t, c, data("scenarios/fig4.yaml"), budget=3),
     ["tune", "--budget", "3"]),
    (lambda t, c: trms.identify(data("logs/train_prbs.csv"), t, fix="a1,nonsense"),
     ["identify", "--fix", "a1,nonsense"]),
    (lambda t, c: trms.identify(data("logs/train_prbs.csv"), t, loss="square"),
     ["identify", "--loss", "square"]),
    (lambda t, c: trms.identify(data("logs/train_prbs.csv"), t, fit_offsets=["alpha_v", "omega_m"]),
     ["identify", "--fit-offsets", "alpha_v,omega_m"]),
    (lambda t, c: trms.identify(data("logs/train_prbs.csv"), t, fit_speed_scale=["omega_m", "alpha_v"]),
     ["identify", "--fit-speed-scale", "omega_m,alpha_v"]),
    (lambda t, c: trms.identify(data("logs/train_prbs.csv"), t, quantization={"alpha_v": -1}),
     ["identify", "--quantization", "alpha_v=-1"]),
    (lambda t, c: trms.identify(data("logs/train_prbs.csv"), t, quantization="nonsense=0.003"),
     ["identify", "--quantization", "nonsense=0.003"]),
    (lambda t, c: trms.identify(data("logs/train_prbs.csv"), t, prediction_horizon=-1),
     ["identify", "--prediction-horizon", "-1"]),
    (lambda t, c: trms.identify(data("logs/train_prbs.csv"), t, residual_lags=0),
     ["identify", "--residual-lags", "0"]),
    (lambda t, c: trms.identify(data("logs/train_prbs.csv"), t, init_smoothing=0),
     ["identify", "--init-smoothing", "0"]),
    (lambda t, c: trms.identify(data("logs/train_prbs.csv"), t, init_smoothing="wide"),
     ["identify", "--init-smoothing", "wide"]),
    (lambda t, c: trms.identify(data("logs/train_prbs.csv"), t, loose_continuity=2),
     ["identify", "--loose-continuity", "2"]),
    (lambda t, c: trms.identify(data("logs/train_prbs.csv"), t, loose_continuity="loose"),
     ["identify", "--loose-continuity", "loose"]),
    (lambda t, c: trms.validate(t, c, data("scenarios/fig4.yaml"), estimator=c),
     ["validate", "--estimator", "CONTROLLER"]),
])
def test_bad_options_raise_the_clis_message(tmp_path, table1, default_controller, call, flags):
    with pytest.raises(ValueError) as e:
        call(table1, default_controller)
    stage = flags[0]
    if stage == "identify":
        base = ["identify", "--params", table1, "--log", data("logs/train_prbs.csv"),
                "--out", tmp_path / "f.yaml"]
    else:
        base = [stage, "--model", table1, "--controller", default_controller,
                "--scenario", data("scenarios/fig4.yaml"), "--out",
                tmp_path / ("v" if stage == "validate" else "t.yaml")]
    rest = [default_controller if f == "CONTROLLER" else f for f in flags[1:]]
    assert str(e.value) == cli_error(*base, *rest)


def test_validate_with_an_estimator_equals_the_cli_report(tmp_path, table1, default_controller):
    scenario = data("scenarios/encoders.yaml")
    encoders = data("controllers/encoders.yaml")
    run_cli("validate", "--model", table1, "--controller", default_controller,
            "--estimator", encoders, "--scenario", scenario, "--out", tmp_path / "cli",
            "--no-plots", "--quiet", "--threads", "1")
    cli = load_json(tmp_path / "cli" / "report.json")
    assert cli["estimator"] == encoders
    py = trms.validate(table1, default_controller, scenario, estimator=encoders, threads=1)
    assert without_timing(py) == without_timing(cli)
    # From a ControllerConfig object: the same loops (the file is a temporary copy).
    cfg = trms.load_controller(encoders)
    from_object = trms.validate(table1, default_controller, scenario, estimator=cfg, threads=1)
    assert without_timing(from_object["scenarios"]) == without_timing(py["scenarios"])


def test_identify_quantization_and_prediction_options(tmp_path, table1):
    log = data("logs/train_prbs.csv")
    flags = ["--quantization", "alpha_v=0.00307,alpha_h=0.00307", "--prediction-horizon", "0.5",
             "--residual-lags", "10", "--max-iterations", "3"]
    run_cli("identify", "--params", table1, "--log", log, *flags, "--out", tmp_path / "fit.yaml",
            "--report", tmp_path / "report.json", "--quiet")
    cli = load_json(tmp_path / "report.json")
    r = trms.identify(log, table1, quantization={"alpha_v": 0.00307, "alpha_h": 0.00307},
                      prediction_horizon=0.5, residual_lags=10, max_iterations=3)
    assert_same_fit_report(r.report, cli)


def test_unknown_and_mistyped_options(table1, default_controller):
    with pytest.raises(ValueError, match="unknown option 'budgett'"):
        trms.tune(table1, default_controller, data("scenarios/fig4.yaml"), budgett=10)
    with pytest.raises(ValueError, match="unknown option 'mpi'"):
        trms.tune(table1, default_controller, data("scenarios/fig4.yaml"), mpi=True)
    with pytest.raises(ValueError, match="budget: expected an int, got str"):
        trms.tune(table1, default_controller, data("scenarios/fig4.yaml"), budget="10")
    with pytest.raises(ValueError, match="unknown option 'segmnt'"):
        trms.identify(data("logs/train_prbs.csv"), table1, segmnt=2)
    with pytest.raises(ValueError, match="no-such.csv"):
        trms.identify(data("logs/no-such.csv"), table1)
    with pytest.raises(ValueError, match="scenarios: expected a path"):
        trms.validate(table1, default_controller, 42)


def test_long_calls_release_the_gil(table1, default_controller):
    # While trms.validate runs in a thread, this thread keeps running Python:
    # with the GIL held for the whole call it could not run at all.
    import threading
    import time

    done = {}
    worker = threading.Thread(target=lambda: done.setdefault(
        "r", trms.validate(table1, default_controller, data("scenarios/fig4.yaml"), threads=1)))
    ticks = 0
    start = time.monotonic()
    worker.start()
    time.sleep(0.05)
    while worker.is_alive():
        ticks += 1
        time.sleep(0.001)
    elapsed = time.monotonic() - start
    worker.join()
    assert done["r"]["all_passed"]
    assert elapsed > 0.3 and ticks > 0.3 * elapsed / 0.002, (ticks, elapsed)


def test_mat_logs_and_a_recorded_run(tmp_path, table1, default_controller):
    """A .mat log through trms.identify, and validate(recorded=...) as the CLI's report."""
    mat = tmp_path / "run.mat"
    p = run_cli("simulate", "--params", table1, "--excitation", "multisine", "--duration", 10,
                "--no-plot", "--out", mat)
    assert p.returncode == 0
    r = trms.identify([str(mat)], table1, free="a1,b1")
    assert r.ok
    assert r.report["logs"]["run.mat"]["origin"] == {
        "format": "mat", "version": "5",
        "variables": {c: c for c in ["t", "tau_m", "tau_t", "alpha_v", "alpha_h", "dalpha_v",
                                     "dalpha_h", "omega_m", "omega_t"]}}
    assert r.estimates["a1"] == pytest.approx(trms.load_params(table1)["a1"], rel=1e-6)
    # The closed loop's own run as the recorded one: no gap.
    scenario = data("scenarios/fig4.yaml")
    run_cli("validate", "--model", table1, "--controller", default_controller, "--scenario",
            scenario, "--out", tmp_path / "sim", "--no-plots", "--quiet")
    traces = (tmp_path / "sim" / "traces_fig4_rh_lqr.csv").read_text().splitlines()
    keep = [0] + list(range(3, 13))  # t, the states, the inputs, d
    (tmp_path / "rig.csv").write_text(
        "\n".join(",".join(row.split(",")[i] for i in keep) for row in traces) + "\n")
    py = trms.validate(table1, default_controller, scenario, recorded=str(tmp_path / "rig.csv"))
    rec = py["recorded"]
    assert rec["rows"] == 6001 and rec["passed"]
    assert all(g == 0 for chans in rec["gap"].values() for g in chans.values())
    with pytest.raises(ValueError, match="leave scenario"):
        (tmp_path / "late.csv").write_text("t,tau_m,tau_t,alpha_v,alpha_h\n0,0,0,0,0\n99,0,0,0,0\n")
        trms.validate(table1, default_controller, scenario, recorded=str(tmp_path / "late.csv"))
