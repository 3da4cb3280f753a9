"""The side-by-side closed-loop table (slipguard/sim/compare.py): its rules and its table on a
few runs (the full table is make reproduce's step 3)."""
from __future__ import annotations

import pytest

from slipguard.sim import compare
from slipguard.sim.driver import TrackingDriver
from slipguard.sim.runs import run_scenario


def test_scenario_verdict_rules():
    base = {"run": "initiation-ccw", "spun_out": False, "drift_held_s": 3.0, "max_V": 8.0}
    assert compare.scenario_verdict(base, 7.0) == ""
    assert compare.scenario_verdict(dict(base, spun_out=True), 7.0) == "spun"
    assert compare.scenario_verdict(dict(base, drift_held_s=1.9), 7.0).startswith("drift held")
    assert compare.scenario_verdict(dict(base, max_V=10.5), 7.0).startswith("V ")
    # the transition is judged on the spin alone
    assert compare.scenario_verdict(dict(base, run="transition-cw", drift_held_s=0.0), 7.0) == ""


@pytest.mark.slow
def test_families_and_a_few_runs_in_the_table():
    fams = compare.families()
    assert [f.name for f in fams] == ["paper", "one-step", "look-ahead"]
    assert fams[2].fixed.variant == "backup" and fams[1].fixed.variant == "bounded"
    assert fams[2].friction_aware.scheduled.prefix == fams[2].scheduled.prefix
    # the fast driver's transition: the one-step filter spins it, the look-ahead filter keeps it
    fast = TrackingDriver(T_steer=0.05, T_torque=0.05)
    _, one_step = run_scenario(fams[1].fixed, "transition", driver=fast)
    _, backup = run_scenario(fams[2].fixed, "transition", driver=fast)
    assert one_step["spun_out"] and not backup["spun_out"]
    runs = {"scenarios": [dict(one_step, filter="one-step", driver_T=0.05, verdict="spun"),
                          dict(backup, filter="look-ahead", driver_T=0.05, verdict="")],
            "figure8": [], "drift": compare.drift_rows([fams[2]])}
    lines = compare.summary_lines(runs)
    assert lines[2].startswith("| one-step | 1 of 1: transition-ccw T=0.05 (spun)")
    assert lines[3].startswith("| look-ahead | 0 of 1 |")
    drift = [r for r in runs["drift"] if r["filter"].startswith("look-ahead")]
    assert {r["filter"] for r in drift} == {"look-ahead", "look-ahead-told", "look-ahead-fa"}
    assert not any(r["spun_out"] for r in drift)
