"""examples/ecu: the plain-Makefile build and its 200 Hz loop program, bit for bit with Python."""
from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from slipguard.config import REPO_ROOT
from slipguard.replay import filter_log, read_log

ECU = REPO_ROOT / "examples" / "ecu"


def test_ecu_loop_matches_python_bit_for_bit(default_filter, tmp_path):
    if shutil.which("make") is None:
        pytest.skip("make not installed")
    build = tmp_path / "build"
    subprocess.run(["make", "-s", "-C", str(ECU), f"BUILD={build}"], check=True)
    out = tmp_path / "commands.csv"
    result = subprocess.run([str(build / "ecu_loop"), str(ECU / "drive.csv"), str(out)],
                            capture_output=True, text=True, check=True)
    assert "ticks" in result.stdout
    c_rows = np.loadtxt(out, delimiter=",", skiprows=1)
    data = read_log(ECU / "drive.csv")
    py_rows = filter_log(default_filter, data)
    assert len(c_rows) == len(data) >= 1000
    # every number identical: the example is built with the extension's flags (-O2
    # -ffp-contract=off), and %.17g / repr both round-trip doubles exactly
    np.testing.assert_array_equal(c_rows, py_rows)  # exact: ecu-replay
    assert py_rows[:, 7].sum() > 0  # the barrier acts somewhere in the shipped drive
