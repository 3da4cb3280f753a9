"""The switch law (``[backup] law = "switch"``, templates/qp_backup.c.in): the look-ahead
filter that projects the request onto the rate condition L_f h_b + L_g h_b u + alpha h_b >= 0 in
the actuator box (closed form) and commands the recovery policy where that fails. It is the
campaign's side-by-side of the blend law (``fixed-switch``); built here from a copy of the
default vehicle file (codegen + compile: slow). Its QP against Clarabel, its recovery rule
against CasADi's unrolled AD."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import QP_RTOL, random_states
from slipguard import SafetyFilter, Status
from slipguard.sim.variants import switch_variant
from slipguard.codegen.status import ACTIVE_RECOVERY
from slipguard.reference import solve_clarabel
from slipguard.symbolic.backup import policy_function, unrolled_terms
from slipguard.vehicles.backup import load_backup_settings
from slipguard.vehicles.config import envelope_path_for, load_vehicle

pytestmark = pytest.mark.slow
NAMED = np.array([[0.44, -0.44, 6.5, -0.30, 415.0], [0.96, -0.61, 7.0, -0.30, 700.0],
                  [0.15, -0.98, 7.0, -0.50, 700.0]])


@pytest.fixture(scope="module")
def config(tmp_path_factory):
    """What the switch law's fixed build is generated from (its d_margin_fixed)."""
    return load_vehicle(switch_variant(tmp_path_factory.mktemp("switch")),
                        envelope_path_for("marty")).fixed_build()


@pytest.fixture(scope="module")
def backup_filter(config, tmp_path_factory):
    f = SafetyFilter.from_config(config.path, envelope_path=envelope_path_for("marty"),
                                 cache=tmp_path_factory.mktemp("cache"))
    assert f.variant == "backup" and f.backup["law"] == "switch"
    return f


def _box(f, x):
    dt, bounds = f.dt, f.input_bounds
    lo = np.array([(-bounds["delta_max"] - x[3]) / dt, (bounds["tau_lo"] - x[4]) / dt])
    hi = np.array([(bounds["delta_max"] - x[3]) / dt, (bounds["tau_hi"] - x[4]) / dt])
    return lo, hi


def test_qp_matches_clarabel(backup_filter):
    """The closed form on one constraint + box + slack against Clarabel's solve of the same QP."""
    f = backup_filter
    rng = np.random.default_rng(11)
    X = np.vstack([NAMED, random_states(rng, 3200, f)])
    U = np.column_stack([rng.uniform(-8.0, 8.0, len(X)), rng.uniform(-4.0e4, 4.0e4, len(X))])
    _, info = f.step_batch(X, U)
    # half the requests push against the barrier (each rate opposite its L_g h_b entry at
    # full range), so that the constraint binds without being out of reach
    push = -np.sign(np.column_stack([info["lglfh"][:, 0], info["lglfh"][:, 1]])) * [8.0, 4.0e4]
    U[1::2] = push[1::2]
    u_c, info = f.step_batch(X, U)
    # every state the QP answers, and 40 where the filter recovers (for the slack; a slack of
    # 1e12, far outside the set, is beyond Clarabel's conditioning: left out)
    recovering = (info["active"] == ACTIVE_RECOVERY) & (info["slack"] < 1e3)
    keep = (info["active"] != ACTIVE_RECOVERY) | (recovering & (np.cumsum(recovering) <= 40))
    X, U, u_c, info = X[keep], U[keep], u_c[keep], info[keep]
    ok = info["status"] == Status.OK
    ref = np.array([np.append(*solve_clarabel(f, x, u)) for x, u in zip(X[ok], U[ok])])
    got = np.column_stack([u_c[ok], info["slack"][ok]])
    w = np.array([f.gains["w_delta"], f.gains["w_tau"], f.gains["w_eps"]])
    floor = QP_RTOL * np.sqrt(w[0]) / np.sqrt(w)
    bad = np.abs(got - ref) > QP_RTOL * np.abs(ref) + floor
    qp = info["active"][ok] != ACTIVE_RECOVERY  # a recovery row commands the policy instead
    bad[~qp, :2] = False  # ...but reports the QP's slack all the same
    assert ok.sum() > 0.9 * len(X)
    # the constraint binds in a thin layer (a request is at most 8 rad/s): a few dozen rows
    assert qp.sum() > 100 and (info["active"][ok][qp] == 1).sum() >= 25
    assert not bad.any(), np.column_stack([got, ref])[bad.any(axis=1)][:5]



def test_recovery_commands_the_policy_exactly_when_the_constraint_cannot_hold(backup_filter,
                                                                               config):
    """Recovery (active == ACTIVE_RECOVERY) exactly where h_b < 0 or no input of the box meets
    L_f h_b + L_g h_b u + alpha h_b >= 0, judged on CasADi's unrolled AD (not the C's terms);
    its output is CasADi's policy (symbolic/backup.py) in the box, whatever the request."""
    f = backup_filter
    s = load_backup_settings(config)
    terms, policy = unrolled_terms(config), policy_function(config, s)
    rng = np.random.default_rng(12)
    X = np.vstack([NAMED, random_states(rng, 300, f)])
    U = np.column_stack([rng.uniform(-8.0, 8.0, len(X)), rng.uniform(-4.0e4, 4.0e4, len(X))])
    u_c, info = f.step_batch(X, U)
    n_recovery = n_judged = 0
    for x, u, row in zip(X, u_c, info):
        if row["status"] != Status.OK:
            continue
        hb, lfh, _, *lg = np.array(terms(x)).ravel()
        lo, hi = _box(f, x)
        best = lfh + s.alpha * hb + sum(max(a * l, a * h) for a, l, h in zip(lg, lo, hi))
        margin = 1e-6 * (1.0 + abs(lfh) + abs(s.alpha * hb))
        if min(abs(hb), abs(best)) < margin:
            continue  # on the boundary of the rule: rounding may go either way
        n_judged += 1
        recovers = hb < 0 or best < 0
        assert (row["active"] == ACTIVE_RECOVERY) == recovers, (x, hb, best, row["active"])
        if recovers:
            n_recovery += 1
            want = np.clip(np.array(policy(x)).ravel(), lo, hi)
            np.testing.assert_allclose(u, want, rtol=1e-12, atol=1e-9)
            assert row["clipped"] == 0
    assert n_judged > 250 and 50 < n_recovery < n_judged - 50


