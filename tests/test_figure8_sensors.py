"""``studies.figure8_sensors``: the figure-8 emulation with perfect sensors is the same car and
script with nothing added to what the filter measures, and the study prints a row per filter."""
from __future__ import annotations

import re

import numpy as np
import pytest

from slipguard.bindings.filter import SafetyFilter
from slipguard.sim.experiment import MismatchedCar, run_experiment
from studies.figure8_sensors import CLEAN_CAR, main


def test_clean_car_is_the_mismatched_car_without_noise():
    car = MismatchedCar()
    assert (CLEAN_CAR.mu, CLEAN_CAR.h_cg, CLEAN_CAR.T_delta, CLEAN_CAR.T_tau,
            CLEAN_CAR.tau_range) == (car.mu, car.h_cg, car.T_delta,  # exact: parsed
                                     car.T_tau, car.tau_range)
    assert CLEAN_CAR.noise.std == (0.0,) * 5  # exact: structural-zero (no noise)
    assert car.noise.std != (0.0,) * 5  # exact: parsed (the figure-8's noise)


@pytest.mark.slow
def test_clean_figure8_measures_the_true_state_and_the_study_prints_each_filter(capsys):
    f = SafetyFilter()
    clean, _ = run_experiment(f, car=CLEAN_CAR, seed=10000)
    assert np.array_equal(clean.x_meas[:, :3], clean.x[:, :3])  # exact: pass-through
    noisy, _ = run_experiment(f, seed=10000)
    assert not np.allclose(noisy.x_meas[:, :3], noisy.x[:, :3])
    main(["--families", "look-ahead"])
    rows = [line for line in capsys.readouterr().out.splitlines()
            if re.match(r"^\| look-ahead(-told|-fa)? \|", line)]
    assert len(rows) == 3
    assert all(re.search(r"\| (spun|\d of 5) \| \d+\.\d %, \d+, ", row) for row in rows)


@pytest.mark.slow
def test_the_study_behind_a_smoothing_host_on_a_noisy_seed(capsys):
    main(["--families", "look-ahead", "--smooth", "0.02", "--seeds", "10000-10000"])
    rows = [line for line in capsys.readouterr().out.splitlines()
            if line.startswith("| look-ahead")]
    assert len(rows) == 3 and all("(smoothed 0.02 s)" in row for row in rows)
    assert all(re.search(r"\| [01] of 1, [01] spun; \d+\.\d %, \d+, ", row) for row in rows)
