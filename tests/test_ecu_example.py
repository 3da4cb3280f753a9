"""examples/ecu: the plain-Makefile build and its 200 Hz loop program, bit for bit with Python."""
from __future__ import annotations

import re
import shutil
import subprocess

import numpy as np
import pytest

import slipguard
from slipguard import Status
from slipguard.codegen.status import ACTIVE_RECOVERY
from slipguard.replay import filter_log, read_log
from slipguard.vehicles.config import REPO_ROOT

# every test here runs codegen or compiles C: the slow tier (make test, not test-quick)
pytestmark = pytest.mark.slow

ECU = REPO_ROOT / "examples" / "ecu"


@pytest.fixture(scope="module")
def ecu_loop(tmp_path_factory):
    if shutil.which("make") is None:
        pytest.skip("make not installed")
    build = tmp_path_factory.mktemp("ecu") / "build"
    subprocess.run(["make", "-s", "-C", str(ECU), f"BUILD={build}"], check=True)
    return build / "ecu_loop"


def test_ecu_loop_matches_python_bit_for_bit(default_filter, ecu_loop, tmp_path):
    out = tmp_path / "commands.csv"
    result = subprocess.run([str(ecu_loop), str(ECU / "drive.csv"), str(out)],
                            capture_output=True, text=True, check=True)
    assert "4000 ticks" in result.stdout and "0 malformed rows" in result.stdout
    assert result.stderr == ""
    c_rows = np.loadtxt(out, delimiter=",", skiprows=1)
    data = read_log(ECU / "drive.csv")
    py_rows = filter_log(default_filter, data)
    assert len(c_rows) == len(data) >= 1000
    # every number identical: the example is built with the extension's flags (-O2
    # -ffp-contract=off), and %.17g / repr both round-trip doubles exactly
    np.testing.assert_array_equal(c_rows, py_rows)  # exact: ecu-replay
    assert py_rows[:, 7].sum() > 0  # the barrier acts somewhere in the shipped drive


def test_ecu_loop_fa_matches_replay_bit_for_bit(ecu_loop, tmp_path):
    """The friction-aware filter in the same loop (ecu_loop_fa: one caller-owned state, one
    tick per row) against `slipguard replay --filter friction-aware`'s row-by-row steps: the
    estimate and the blend's hold carried along the drive alike."""
    out = tmp_path / "commands-fa.csv"
    result = subprocess.run([str(ecu_loop.parent / "ecu_loop_fa"), str(ECU / "drive.csv"),
                             str(out)], capture_output=True, text=True, check=True)
    assert "4000 ticks" in result.stdout and result.stderr == ""
    c_rows = np.loadtxt(out, delimiter=",", skiprows=1)
    py_rows = filter_log(slipguard.FrictionAwareFilter(), read_log(ECU / "drive.csv"))
    np.testing.assert_array_equal(c_rows, py_rows)  # exact: ecu-replay
    assert (py_rows[:, 7] == ACTIVE_RECOVERY).sum() > 0 and (py_rows[:, 7] == 1).sum() > 0


GOOD_ROW = "0.1,-0.05,7.0,0.02,200.0,0.5,1000.0"


def test_ecu_loop_reports_malformed_rows(default_filter, ecu_loop, tmp_path):
    """A row that is not eight numbers is reported on stderr with its line number, not
    filtered, and the program exits with status 1; every good row is still filtered."""
    rows = [
        "t,r,beta,V,delta,tau,delta_dot_des,tau_dot_des",  # 1: the header, accepted
        f"0.000,{GOOD_ROW}",                                # 2
        "0.005,0.1,abc,7.0,0.02,200.0,0.5,1000.0",          # 3: text in a number's place
        "0.010,0.1,-0.05,7.0,0.02,200.0,0.5",               # 4: a field missing
        f"0.015,{GOOD_ROW},9",                              # 5: a field too many
        "",                                                 # 6: empty
        "0.020,0.1,-0.05,7.0,0.02,,0.5,1000.0",             # 7: an empty field
        f"0.025,{GOOD_ROW}",                                # 8
        "0.030,0.1,-0.05,7.0,0.02,200.0,0.5,1000.0x",       # 9: trailing garbage
        "0.035," + "1" * 600 + ",0,7,0,0,0,0",              # 10: longer than the buffer
        f"nan,{GOOD_ROW.replace('0.5', 'inf')}",            # 11: numbers (bad ones): filtered
        "t,r,beta,V,delta,tau,delta_dot_des,tau_dot_des",  # 12: a header not on line 1
        f"0.040,{GOOD_ROW}",                                # 13
    ]
    drive = tmp_path / "bad.csv"
    drive.write_text("\n".join(rows) + "\n")
    out = tmp_path / "commands.csv"
    result = subprocess.run([str(ecu_loop), str(drive), str(out)], capture_output=True, text=True)
    assert result.returncode == 1
    reported = [int(n) for n in re.findall(r"bad\.csv:(\d+): malformed row", result.stderr)]
    assert reported == [3, 4, 5, 6, 7, 9, 10, 12]
    assert "8 malformed rows" in result.stderr and "8 malformed rows" in result.stdout
    assert "4 ticks" in result.stdout
    c_rows = np.loadtxt(out, delimiter=",", skiprows=1, ndmin=2)
    assert len(c_rows) == 4
    np.testing.assert_array_equal(c_rows[[0, 1, 3], 0], [0.0, 0.025, 0.040])
    u, info = default_filter.step([0.1, -0.05, 7.0, 0.02, 200.0], [0.5, 1000.0])
    np.testing.assert_array_equal(c_rows[0, 1:3], u)
    assert c_rows[2, 5] == Status.ERR_REQUEST_NONFINITE and info.status == Status.OK


def test_ecu_loop_clean_file_exits_zero(ecu_loop, tmp_path):
    drive = tmp_path / "ok.csv"
    drive.write_text(f"0.0,{GOOD_ROW}\n0.005,{GOOD_ROW}")  # no header, no final newline
    result = subprocess.run([str(ecu_loop), str(drive), str(tmp_path / "c.csv")],
                            capture_output=True, text=True)
    assert result.returncode == 0 and result.stderr == "" and "2 ticks" in result.stdout
