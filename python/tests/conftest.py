"""Shared fixtures: the source tree and the CLI of the same build (CTest sets
TRMS_SOURCE_DIR and TRMS_BINARY; defaults: this checkout and build/bin/trms)."""
import json
import os
import subprocess
from pathlib import Path

import pytest

SOURCE = Path(os.environ.get("TRMS_SOURCE_DIR", Path(__file__).resolve().parents[2]))
BINARY = Path(os.environ.get("TRMS_BINARY", SOURCE / "build" / "bin" / "trms"))

# Report fields that measure time (wall clock), never equal between two runs.
TIMING_KEYS = {"seconds", "analysis_seconds", "covariance_seconds", "wall_time_s",
               "wall_seconds", "step_time_s", "elapsed_s"}


def data(rel):
    return str(SOURCE / "data" / rel)


def run_cli(*args, check=True):
    """Runs build/bin/trms; returns the CompletedProcess (text)."""
    p = subprocess.run([str(BINARY), *map(str, args)], capture_output=True, text=True)
    if check and p.returncode not in (0, 1):
        raise AssertionError(f"trms {' '.join(map(str, args))}: exit {p.returncode}\n{p.stderr}")
    return p


def cli_error(*args):
    """The message the CLI prints for bad input (exit 2), without 'trms: error: '."""
    p = run_cli(*args, check=False)
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    line = p.stderr.strip().splitlines()[-1]
    assert line.startswith("trms: error: "), line
    return line[len("trms: error: "):]


def without_timing(obj):
    if isinstance(obj, dict):
        return {k: without_timing(v) for k, v in obj.items() if k not in TIMING_KEYS}
    if isinstance(obj, list):
        return [without_timing(v) for v in obj]
    return obj


# The fit report's covariance-derived fields. Ceres computes the covariance
# by SPARSE_QR (SuiteSparseQR on the system BLAS), and its rounding depends on
# the process's history: measured, trms.identify called five times in one
# process on train_multisine.csv gave two distinct covariances, up to 4.4e-12
# apart (relative, at near-zero correlations), standard errors up to 3.4e-15,
# while the CLI (a fresh process every run) gave one. The estimates and every
# other field are bitwise equal, so only these fields get a tolerance.
COVARIANCE_KEYS = {"covariance", "correlation"}
STD_ERROR_KEYS = {"std_error", "ci95"}


def _same(a, b, path, scale_tol):
    if isinstance(a, dict) and isinstance(b, dict):
        assert a.keys() == b.keys(), path
        for k in a:
            if k in COVARIANCE_KEYS:
                _same(a[k], b[k], f"{path}.{k}", 1e-10)
            elif k in STD_ERROR_KEYS:
                _same(a[k], b[k], f"{path}.{k}", 1e-13)
            else:
                _same(a[k], b[k], f"{path}.{k}", scale_tol)
    elif isinstance(a, list) and isinstance(b, list):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{path}[{i}]", scale_tol)
    elif scale_tol and isinstance(a, float) and isinstance(b, float):
        assert abs(a - b) <= scale_tol * max(abs(a), abs(b), 1e-300), (path, a, b)
    else:
        assert a == b, (path, a, b)


def assert_same_fit_report(py, cli):
    """py == cli without the timing fields; the covariance, the correlation
    (1e-10 relative to their entry) and the standard errors and intervals
    (1e-13) within the covariance's rounding, every other field exactly."""
    _same(without_timing(py), without_timing(cli), "report", 0.0)


def load_json(path):
    with open(path) as f:
        return json.load(f)


@pytest.fixture
def table1():
    return data("params/table1.yaml")


@pytest.fixture
def default_controller():
    return data("controllers/default.yaml")
