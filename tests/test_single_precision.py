"""The float builds against their double builds over valid inputs: the one-step filter's
(slipguard_bounded_f32_) within the stated bound everywhere, the default look-ahead filter's
(slipguard_f32_, a 20-stage rollout with its sensitivities) within the same bound."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import random_states
from slipguard import Status
from slipguard import _generated as G
from slipguard.bindings.filter import info_dtype
from slipguard.bindings.library import bounded_prefix
from slipguard.codegen.status import ACTIVE_RECOVERY

# Stated bounds on |u_float - u_double| / max(|u_double|, floor): the worst case comes from
# states with a saturated front tire, where L_gL_f h's steering entry is a small difference
# of large terms (~1e-6) and float keeps only two or three of its digits.
FLOOR = np.array([1e-3, 1.0])  # rad/s, N m/s
WORST_BOUND = 0.02
P999_BOUND = 1e-4

# The backup float build (slipguard_f32_, a 20-stage rollout with its sensitivities) meets the
# same bounds (measured on the 40 000 states below, seeds 5 and 17: every state decided alike
# (pass / binding / recovery), worst relative |du| 0.43 %, 99.9 % below 2.2e-5, |h_f - h_d|
# at most 1.4e-6 where h_d > -1; with the 1.5 s, 30-stage rollout before: 0.43 %, 1.7e-5, 3.0e-6). With a rollout steering loop too stiff for RK4 near r = 0
# ([backup] eps_delta 0.1) 0.45 % of the states are decided differently, with answers up to
# 1e3 times apart.
BACKUP_H_ATOL = 1e-5  # |h_f - h_d| where h_d > -1


def _float_batch(prefix, X, U):
    """The float build ``prefix``: (u, info) as numpy, info with the fields of its C struct."""
    ffi, lib = G.ffi, G.lib
    Xf, Uf = np.ascontiguousarray(X, np.float32), np.ascontiguousarray(U, np.float32)
    out = np.zeros((len(X), 2), np.float32)
    info = np.zeros(len(X), dtype=info_dtype(ffi, f"{prefix}info"))
    getattr(lib, f"{prefix}filter_step_batch")(
        len(X), ffi.from_buffer("float[]", Xf), ffi.from_buffer("float[]", Uf),
        ffi.from_buffer("float[]", out), ffi.cast(f"{prefix}info *", ffi.from_buffer(info)))
    return out, info


def _compare(f, prefix, n, seed):
    rng = np.random.default_rng(seed)
    X = random_states(rng, n, f)
    X[:, 4] = np.clip(X[:, 4], 0.0, 858.0)
    U = np.column_stack([rng.uniform(-8, 8, n), rng.uniform(-4e4, 4e4, n)])
    # compare on the same (float-rounded) inputs
    X, U = X.astype(np.float32).astype(float), U.astype(np.float32).astype(float)
    u_d, info_d = f.step_batch(X, U)
    u_f, info_f = _float_batch(prefix, X, U)
    assert np.all(info_d["status"] == Status.OK) and np.all(info_f["status"] == Status.OK)
    rel = np.abs(u_f - u_d) / np.maximum(np.abs(u_d), FLOOR)
    print(f"{prefix} vs double: worst relative |du| {rel.max(axis=0)}, "
          f"99.9 % {np.quantile(rel, 0.999, axis=0)}, 99 % {np.quantile(rel, 0.99, axis=0)}")
    return rel, info_d, info_f


def test_float_build_matches_double_within_stated_bound(bounded_filter):
    rel, info_d, info_f = _compare(bounded_filter, bounded_prefix() + "f32_", 100_000, 5)
    assert np.array_equal(info_d["active"], info_f["active"])  # exact: integer
    assert rel.max() <= WORST_BOUND
    assert np.quantile(rel, 0.999) <= P999_BOUND


@pytest.mark.slow
def test_backup_float_build_against_double_within_stated_bound(default_filter):
    assert default_filter.variant == "backup"
    rel, info_d, info_f = _compare(default_filter, "slipguard_f32_", 40_000, 5)
    h_d, h_f = info_d["h"], info_f["h"]
    assert np.abs(h_f - h_d)[h_d > -1.0].max() <= BACKUP_H_ATOL
    assert np.array_equal(info_d["active"], info_f["active"])  # exact: integer
    for kind in (0, 1, ACTIVE_RECOVERY):  # every decision is represented
        assert (info_d["active"] == kind).sum() > 100
    assert rel.max() <= WORST_BOUND
    assert np.quantile(rel, 0.999) <= P999_BOUND


@pytest.mark.parametrize("prefix", ["slipguard_f32_", bounded_prefix() + "f32_"])
def test_float_build_same_statuses_on_bad_input(prefix):
    X = np.array([[np.nan, 0, 7, 0, 0], [0, 0, 0.5, 0, 0], [0, 1.6, 7, 0, 0], [0, 0, 7, 0, 3e3]])
    U = np.zeros((4, 2))
    _, info = _float_batch(prefix, X, U)
    assert list(info["status"]) == [Status.ERR_STATE_NONFINITE, Status.ERR_SPEED_LOW,
                                    Status.ERR_SIDESLIP_RANGE, Status.ERR_STATE_RANGE]
