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


def load_json(path):
    with open(path) as f:
        return json.load(f)


@pytest.fixture
def table1():
    return data("params/table1.yaml")


@pytest.fixture
def default_controller():
    return data("controllers/default.yaml")
