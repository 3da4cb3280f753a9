"""The float build (prefix slipguard_f32_) against the double build over valid inputs."""
from __future__ import annotations

import numpy as np

from conftest import random_states
from slipguard import Status
from slipguard import _generated as G

# Stated bounds on |u_float - u_double| / max(|u_double|, floor): the worst case comes from
# states with a saturated front tire, where L_gL_f h's steering entry is a small difference
# of large terms (~1e-6) and float keeps only two or three of its digits.
FLOOR = np.array([1e-3, 1.0])  # rad/s, N m/s
WORST_BOUND = 0.02
P999_BOUND = 1e-4


def _float_batch(X, U):
    ffi, lib = G.ffi, G.lib
    Xf, Uf = np.ascontiguousarray(X, np.float32), np.ascontiguousarray(U, np.float32)
    out = np.zeros((len(X), 2), np.float32)
    info = ffi.new("slipguard_f32_info[]", len(X))
    lib.slipguard_f32_filter_step_batch(len(X), ffi.from_buffer("float[]", Xf),
                                        ffi.from_buffer("float[]", Uf),
                                        ffi.from_buffer("float[]", out), info)
    return out, np.array([info[i].status for i in range(len(X))])


def test_float_build_matches_double_within_stated_bound(default_filter):
    rng = np.random.default_rng(5)
    n = 100_000
    X = random_states(rng, n, default_filter)
    X[:, 4] = np.clip(X[:, 4], 0.0, 858.0)
    U = np.column_stack([rng.uniform(-8, 8, n), rng.uniform(-4e4, 4e4, n)])
    # compare on the same (float-rounded) inputs
    X, U = X.astype(np.float32).astype(float), U.astype(np.float32).astype(float)
    u_d, info = default_filter.step_batch(X, U)
    u_f, status_f = _float_batch(X, U)
    assert np.all(info["status"] == Status.OK) and np.all(status_f == Status.OK)
    rel = np.abs(u_f - u_d) / np.maximum(np.abs(u_d), FLOOR)
    print(f"float vs double: worst relative |du| {rel.max(axis=0)}, "
          f"99.9 % {np.quantile(rel, 0.999, axis=0)}")
    assert rel.max() <= WORST_BOUND
    assert np.quantile(rel, 0.999) <= P999_BOUND


def test_float_build_same_statuses_on_bad_input():
    X = np.array([[np.nan, 0, 7, 0, 0], [0, 0, 0.5, 0, 0], [0, 1.6, 7, 0, 0], [0, 0, 7, 0, 3e3]])
    U = np.zeros((4, 2))
    _, status = _float_batch(X, U)
    assert list(status) == [Status.ERR_STATE_NONFINITE, Status.ERR_SPEED_LOW,
                            Status.ERR_SIDESLIP_RANGE, Status.ERR_STATE_RANGE]
