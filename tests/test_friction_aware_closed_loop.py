"""The friction-aware filter in the closed-loop report and in the cost harnesses: the report's
rows and figures (slow), its requirement lines, the mu-estimate figure, and the stateful
friction-aware build counted and timed with the builds it links."""
from __future__ import annotations

import shutil

import numpy as np
import pytest

from slipguard import bench, costs, plots
from slipguard.bindings.filter import SafetyFilter
from slipguard.bindings.friction_aware import FrictionAwareFilter
from slipguard.sim.friction_aware import friction_aware_report, requirement_lines
from slipguard.vehicles.config import GENERATED_DIR

needs_valgrind = pytest.mark.skipif(shutil.which("valgrind") is None, reason="no valgrind")


def test_harness_links_the_friction_aware_build():
    args = costs.harness_args("slipguard_fa_")
    assert "-DSG_FA" in args
    for p in ("slipguard_fa_", "slipguard_est_", "slipguard_sched_"):
        assert str(GENERATED_DIR / f"{p}filter.c") in args
    assert costs.step_name("slipguard_fa_") == "slipguard_fa_step"
    assert costs.step_name("slipguard_est_") == "slipguard_est_step"
    assert costs.step_name("slipguard_sched_") == "slipguard_sched_filter_step"
    assert "-DSG_SCHEDULED" in costs.harness_args("slipguard_sched_")


@needs_valgrind
@pytest.mark.slow
def test_friction_aware_step_counted_stateful():
    X, U = bench.bench_states(SafetyFilter(), 6)
    fa, fa_status = costs.step_counts("slipguard_fa_", X, U)
    # the scheduled step at the friction the friction-aware step used on each row (its cost
    # depends on mu: the rollout's path, and libm's sincos by its argument); the same sequence
    # as count_step.c's: init at the rows' mu (costs.SCHED_MU), ticks 1, 2, ...
    py = FrictionAwareFilter()
    py.reset(mu0=costs.SCHED_MU)
    mu_used = np.array([py.step(x, u)[1].mu_used for x, u in zip(X, U)])
    sched, _ = costs.step_counts("slipguard_sched_", X, U, mu=mu_used)
    est, est_status = costs.step_counts("slipguard_est_", X, U)
    assert len(fa) == len(X)
    assert np.all(fa_status == 0)  # exact: integer
    # the first estimator step starts it (EST_STARTED), the next ones update it: state kept
    assert est_status[0] == 2 and np.all(est_status[1:] == 0)  # exact: integer
    # the friction-aware step runs the estimator and the scheduled filter: more than either,
    # and beyond the two only its friction rule and the copy of the info (measured: 66-68)
    assert np.all(fa > sched) and np.all(fa > est)
    extra = costs.friction_aware_overhead("slipguard_", X, U)
    np.testing.assert_array_equal(extra, fa - sched - est)  # exact: integer
    assert np.all((0 < extra) & (extra < 200)), extra
    bound, _ = costs.step_stack_bound("slipguard_fa_")
    assert bound > costs.step_stack_bound("slipguard_sched_")[0]


@pytest.mark.slow
def test_friction_aware_c_loop_times():
    X, U = bench.bench_states(SafetyFilter(), 50)
    loop = bench.CLoop(X, U, "slipguard_fa_")
    try:
        assert loop.round(1) > 0.0
    finally:
        loop.close()


def test_mu_estimate_figure(tmp_path):
    t = np.arange(100) * 0.005
    trace = np.column_stack([np.full(100, 0.5), np.full(100, 0.05), np.full(100, 0.45),
                             np.ones(100), np.zeros(100)])
    path = tmp_path / "mu.png"
    plots.mu_estimate(t, trace, np.full(100, 0.6), "test", path)
    assert path.stat().st_size > 1000


def _row(run, spun=False, held=5.0, vmax=8.0, beta=0.6):
    return {"run": run, "filter": "friction-aware", "spun_out": spun, "drift_held_s": held,
            "max_V": vmax, "max_abs_beta": beta}


def test_requirement_lines():
    lines = requirement_lines([_row("initiation-ccw"), _row("equilibrium-cw", held=1.0),
                               _row("transition-ccw", spun=True, beta=1.5),
                               _row("initiation-cw", vmax=11.0), _row("figure8"),
                               {**_row("transition-cw"), "filter": "one-step"}], v_ref=7.0)
    assert len(lines) == 4
    assert lines[0].endswith(": met") and lines[1].endswith("NOT MET")
    assert lines[2].endswith("NOT MET") and lines[3].endswith("NOT MET")


@pytest.mark.slow
def test_friction_aware_report(tmp_path):
    rows = friction_aware_report(tmp_path)
    by = {(r["run"], r["filter"]) for r in rows}
    for run in ("initiation-ccw", "initiation-cw", "equilibrium-ccw", "equilibrium-cw",
                "transition-ccw", "transition-cw", "figure8", "accelerate-5-to-12",
                "accelerate-scripted", "mu-drop-0.6-to-0.3"):
        assert (run, "friction-aware") in by, run
        assert any(r["run"] == run and r["filter"].startswith("scheduled") for r in rows), run
    assert sum(r["run"] == "initiation-ccw" for r in rows) == 3  # exact: integer
    assert (tmp_path / "mu-drop-0.6-to-0.3-mu.png").exists()
    assert (tmp_path / "figure8-mu.png").exists()
    for r in rows:
        if r["filter"] == "friction-aware" and r["run"].startswith(("initiation", "equil")):
            assert r["drift_held_s"] >= 2.0 and r["max_V"] < 1.5 * 7.0 and not r["spun_out"]
