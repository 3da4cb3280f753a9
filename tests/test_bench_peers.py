"""make bench-peers' QP is the filter's (never its timings): DAQP and OSQP, given it, answer the
shipped filter's output. The filter is the one-step ECBF filter (SafetyFilter.bounded(), the one
bench_peers runs: its peers are written for that QP). Skipped without the optional peers extra (pyproject.toml). CBFpy's side
(its JAX terms, its answers) is checked by the bench's own agreement table, not here: its jit
compiles cost over 5 s."""
from __future__ import annotations

import numpy as np
import pytest

for _name in ("osqp", "daqp", "cbfpy", "qpax", "jax"):
    pytest.importorskip(_name)

from slipguard import bench, bench_peers, reference  # noqa: E402


@pytest.fixture(scope="module")
def states(bounded_filter):
    X, U = bench.bench_states(bounded_filter, 12, seed=3)
    u, info = bounded_filter.step_batch(X, U)
    return X, U, np.column_stack([u, info["slack"]]), info["active"] == 1


def _rel(got, shipped, f):
    w = np.array([f.gains["w_delta"], f.gains["w_tau"], f.gains["w_eps"]])
    return np.abs(got - shipped) / (np.abs(shipped) + np.sqrt(w[0] / w))


def test_daqp_and_osqp_solve_the_filters_qp(bounded_filter, states):
    X, U, shipped, active = states
    assert active.any() and (~active).any()
    problems = [reference.clarabel_problem(bounded_filter, x, u) for x, u in zip(X, U)]
    daqp = np.array([np.append(*back(bench_peers.daqp_solve(bench_peers.daqp_problem(p))))
                     for p, back in problems])
    assert _rel(daqp, shipped, bounded_filter).max() < 1e-6
    osqp_once = np.array([np.append(*back(bench_peers.osqp_solve(p))) for p, back in problems])
    warm = bench_peers.OsqpUpdated(problems[0][0])
    osqp_warm = np.array([np.append(*back(warm(warm.item(p)))) for p, back in problems])
    for got in (osqp_once, osqp_warm):  # OSQP's default tolerances are 1e-3
        assert _rel(got, shipped, bounded_filter).max() < 0.3
