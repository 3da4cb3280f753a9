"""The gain search's criteria and the held-out evaluation's arithmetic (no search is run)."""
from __future__ import annotations

import pytest

from studies.gain_search import (GAIN_KEYS, HELD_OUT_SEED, PLATEAU_STEP, SEARCH_SEEDS,
                                 figure8_failure, plateau_grid, scenario_failure)


def _run(**changes):
    s = {"spun_out": False, "h0": 0.5, "min_h": 0.2, "drift_held_s": 5.0, "max_V": 9.0,
         "transitions": 5}
    s.update(changes)
    return s


def test_search_says_why_a_run_failed():
    assert scenario_failure(_run()) == ""
    assert scenario_failure(_run(spun_out=True)) == "spun"
    assert scenario_failure(_run(h0=-0.85, min_h=-0.9)) == ""  # starts outside: no spin is all
    assert scenario_failure(_run(min_h=-0.05)).startswith("left the set")
    assert scenario_failure(_run(drift_held_s=1.0)).startswith("no drift")
    assert scenario_failure(_run(max_V=10.6)).startswith("too fast")
    assert figure8_failure(_run()) == ""
    assert figure8_failure(_run(spun_out=True, transitions=1)) == "spun"
    assert figure8_failure(_run(transitions=3)) == "3 of 5 transitions"
    assert figure8_failure(_run(min_h=-0.1, transitions=4)) == "left the set, 4 of 5 transitions"


def test_held_out_seeds_are_disjoint_from_the_searched_and_tested_ones():
    assert HELD_OUT_SEED >= 10_000 > max(SEARCH_SEEDS)


def test_plateau_grid_is_the_centre_and_its_eight_25_percent_neighbours():
    centre = {"alpha0": 0.5, "alpha1": 8.0, "w_tau": 5e-7, "d_margin": 0.35}
    grid = plateau_grid(centre)
    assert PLATEAU_STEP >= 0.25 and len(grid) == 9
    assert grid[0][1] == pytest.approx(tuple(centre[k] for k in GAIN_KEYS))
    expected = {"alpha0": (0.375, 0.625), "alpha1": (6.0, 10.0), "w_tau": (3.75e-7, 6.25e-7),
                "d_margin": (0.2625, 0.4375)}
    for i, key in enumerate(GAIN_KEYS):
        for j, value in enumerate(expected[key]):
            label, point = grid[1 + 2 * i + j]
            assert label.startswith(key)
            # one parameter moved by one step, the other three at the centre
            want = tuple(value if k == key else centre[k] for k in GAIN_KEYS)
            assert point == pytest.approx(want, rel=1e-12)


def test_backup_plateau_grid_moves_one_value_by_a_quarter():
    from studies import backup_plateau

    values = backup_plateau.centre()
    assert values["alpha"] == 5.0 and values["d_margin"] == 0.35  # exact: parsed
    points = backup_plateau.grid(values)
    assert len(points) == 1 + 2 * len(backup_plateau.KEYS)
    for label, point in points[1:]:
        moved = [k for k in backup_plateau.KEYS if point[k] != values[k]]  # exact: parsed
        assert len(moved) == 1, label
        k = moved[0]
        assert point[k] / values[k] in (pytest.approx(0.75), pytest.approx(1.25)), label
