import math

import numpy as np
import pytest

import trms
from conftest import cli_error, data


def test_load_is_dict_like_with_units(table1):
    p = trms.load_params(table1)
    names = list(p.keys())
    assert len(p) == len(names) == len(p.units) > 20
    assert names[0] == "a1" and "kfv" in p and "nope" not in p
    assert p.units["a1"] == "kg m^2" and p.unit("Cc") == p.units["Cc"]
    assert dict(p.items()) == p.to_dict()
    assert [p[n] for n in p] == p.values()
    info = p.info("a1")
    assert info["unit"] == "kg m^2" and info["lower"] == 0.0 and info["lower_open"]
    assert p.validate() == []


def test_values_are_the_files(table1):
    p = trms.load_params(table1)
    with open(table1) as f:
        lines = [l.split("#")[0].strip() for l in f]
    file_values = dict(l.split(":", 1) for l in lines if ":" in l)
    assert {k: float(v) for k, v in file_values.items()} == p.to_dict()


def test_save_round_trips(tmp_path, table1):
    p = trms.load_params(table1)
    p["a1"] = 0.0351234567890123
    out = tmp_path / "p.yaml"
    trms.save_params(out, p, header=["written by the test"])
    text = out.read_text()
    assert text.startswith("# written by the test")
    q = trms.load_params(str(out))
    assert q == p and q["a1"] == 0.0351234567890123


def test_params_from_dict_and_nominal():
    p = trms.Params({"a1": 0.04})
    assert p["a1"] == 0.04
    n = trms.nominal_params()
    assert p["b1"] == n["b1"] and p != n
    c = p.copy()
    c["a1"] = 0.05
    assert p["a1"] == 0.04


def test_unknown_key_is_a_value_error_and_a_key_error():
    p = trms.nominal_params()
    with pytest.raises(ValueError, match="unknown parameter 'foo'"):
        p["foo"]
    with pytest.raises(KeyError):
        p["foo"] = 1.0
    with pytest.raises(ValueError, match="unknown parameter"):
        trms.Params({"a1": 0.04, "bogus": 1})
    assert p.get("foo", 7) == 7


def test_non_finite_and_wrong_types_rejected():
    p = trms.nominal_params()
    for bad in (math.nan, math.inf, "x", None, True):
        with pytest.raises(ValueError):
            p["a1"] = bad


def test_invalid_set_is_not_saved(tmp_path):
    p = trms.nominal_params()
    p["a1"] = -1.0
    assert any("a1" in m for m in p.validate())
    with pytest.raises(ValueError, match="a1"):
        trms.save_params(tmp_path / "bad.yaml", p)
    assert not (tmp_path / "bad.yaml").exists()


def test_bad_file_message_is_the_clis(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(open(data("params/table1.yaml")).read() + "extra_key: 1\n")
    with pytest.raises(ValueError) as e:
        trms.load_params(str(bad))
    assert str(e.value) == cli_error("simulate", "--params", bad, "--excitation", "step",
                                     "--duration", "1", "--no-plot", "--out", tmp_path / "o.csv")
    with pytest.raises(ValueError, match="no-such"):
        trms.load_params(tmp_path / "no-such.yaml")


def test_equilibrium(table1):
    e = trms.equilibrium(table1)
    assert e["converged"] and e["x"].shape == (6,) and e["u"].shape == (2,)
    assert np.all(e["x"][:4] == 0) or np.allclose(e["x"][:4], 0, atol=1e-12)


def test_voltage_model_has_its_actuator_and_a_torque_model_has_not(table1, tmp_path):
    v = trms.load_params(data("params/voltage_example.yaml"))
    assert v.input == "voltage" and "kum" in v and "kut" in v
    assert v["kum"] == 0.015 and v.units["kum"] == "N m/V"
    # Exactly the file's keys (its `input:` line aside).
    with open(data("params/voltage_example.yaml")) as f:
        lines = [l.split("#")[0].strip() for l in f]
    keys = {l.split(":", 1)[0] for l in lines if ":" in l} - {"input"}
    assert set(v.keys()) == keys and len(v) == len(keys)
    t = trms.load_params(table1)
    assert t.input == "torque" and "kum" not in t and len(t) == len(v) - 2
    assert t.get("kum") is None
    with pytest.raises(KeyError, match="not part of this model"):
        t["kum"]
    with pytest.raises(ValueError, match="not part of this model"):
        t["kut"] = 0.004
    assert t != v
    out = tmp_path / "v.yaml"
    trms.save_params(out, v)
    assert trms.load_params(str(out)) == v


def test_controller_on_a_voltage_model_gives_volts():
    v = trms.load_params(data("params/voltage_example.yaml"))
    c = trms.Controller(model=v, controller=data("controllers/voltage.yaml"))
    hover = trms.equilibrium(v)
    u = c.step(0.0, hover["x"], (0.1, 0.0))
    info = c.info
    assert list(info["u_min"]) == [-2.0, -2.5] and list(info["u_max"]) == [2.0, 2.5]
    assert np.all(u >= info["u_min"]) and np.all(u <= info["u_max"])
    # The same loop on the torque model gives the same motion: u volts = torque / k.
    t = trms.load_params(data("params/table1.yaml"))
    ct = trms.Controller(model=t, controller=data("controllers/default.yaml"))
    ut = ct.step(0.0, trms.equilibrium(t)["x"], (0.1, 0.0))
    np.testing.assert_allclose(u * [v["kum"], v["kut"]], ut, rtol=1e-9, atol=1e-12)
