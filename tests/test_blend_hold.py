"""The friction-aware build's hold on the blend factor (templates/fa_hold.c.in, docs/design.md,
"Intervention law"), against the rule written again here in Python:

- along a noisy closed-loop run (a tuning episode with the campaign's noise, bias and
  latency), every step of ``FrictionAwareFilter`` is the scheduled filter's ``step_floor`` at
  its mu_used and at the floor the rule gives, bit for bit; the blend is never below the
  stateless law's, and the hold decides on a share of the steps (the test can fail);
- once the barrier has been inactive for HOLD_QUIET periods (0.1 s) the request passes bit for
  bit, and the blend reaches 0 by then without a jump;
- ``step_floor`` itself: the blend law at max(its own lambda, the floor), bad floors refused
  with a status.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import slipguard
from slipguard.campaign import DRIVER, EPISODE_SECONDS, draw_episode, episode_plant
from slipguard.codegen.status import FILTERED, Status
from slipguard.sim.driver import phased_ask
from slipguard.sim.loop import simulate
from slipguard.sim.policy import RecoveryPolicy
from slipguard.sim.sensors import SensorPath
from slipguard.vehicles.backup import HOLD_QUIET_SECONDS, blend_hold
from slipguard.vehicles.config import load_vehicle


@pytest.fixture(scope="module")
def fa():
    return slipguard.FrictionAwareFilter()


@pytest.fixture(scope="module")
def hold():
    return blend_hold(load_vehicle())


class Rule:
    """The hold as docs/design.md states it (one call per period, ticks 1, 2, ...)."""

    def __init__(self, hold):
        self.h, self.started, self.tick, self.active_tick = hold, False, 0, 0
        self.blend = self.raw = 0.0

    def floor(self, tick: int) -> float:
        if not self.started or tick <= self.tick or tick - self.active_tick >= self.h.quiet:
            return 0.0
        per = self.h.step if self.tick == self.active_tick else self.h.quiet_step
        return max(0.0, min(self.blend - per * (tick - self.tick), self.raw + self.h.band))

    def after(self, tick: int, status, h_b: float, blend: float, start: float,
              width: float) -> None:
        if status not in FILTERED:
            self.started = False
            return
        if not self.started or h_b < start:
            self.active_tick = tick
        self.started, self.tick, self.blend = True, tick, blend
        self.raw = min(1.0, max(0.0, (start - h_b) / width))


def test_the_hold_numbers(hold):
    dt = load_vehicle().dt
    assert hold.quiet == round(HOLD_QUIET_SECONDS / dt) == 20  # exact: integer
    assert hold.step == pytest.approx(load_vehicle().backup.hold_release * dt, rel=1e-15)
    # one step of `step` and quiet - 1 of `quiet_step` take any blend <= 1 to 0
    assert hold.step + (hold.quiet - 1) * hold.quiet_step >= 1.0


def _noisy_run(fa, seed=3, index=4):
    """A tuning episode run with the friction-aware filter, the campaign's noise, bias and
    latency: the states and requests it was handed."""
    ep = draw_episode(fa, seed, index)
    vehicle = load_vehicle().vehicle
    fa.reset()
    log = simulate(np.array(ep.x0), phased_ask(ep.phases)[0], DRIVER,
                   episode_plant(vehicle, ep), SensorPath(fa, ep.bias, ep.latency),
                   EPISODE_SECONDS, ep.noise, seed=seed * 1_000_003 + index,
                   actuator_state="command")
    return log.x_filter, log.u_des


def test_each_step_is_the_scheduled_filter_at_the_rules_floor(fa, hold):
    X, U = _noisy_run(fa)
    sched = fa.scheduled
    start = sched.backup["blend_start"]
    rule = Rule(hold)
    fa.reset()
    decided = blended = 0
    for k in range(len(X)):
        if not np.all(np.isfinite(X[k])):
            break
        tick = k + 1
        floor = rule.floor(tick)
        u, info = fa.step(X[k], U[k])
        ref_u, ref = sched.step_floor(X[k], U[k], info.mu_used, floor)
        raw_u, raw = sched.step(X[k], U[k], info.mu_used)
        np.testing.assert_array_equal(u, ref_u)  # exact: same-machine, the same C at one floor
        assert info.blend == ref.blend and info.status == ref.status  # exact: same-machine
        assert info.blend >= raw.blend
        assert info.recovery == (info.blend == 1.0)  # exact: pass-through (the policy itself at 1)
        if ref.status == Status.OK:
            assert info.blend >= floor
        decided += floor > raw.blend
        blended += info.blend > 0
        rule.after(tick, ref.status, ref.h, ref.blend, start, start - sched.backup["blend_end"])
    assert blended > 100 and decided > 20, (blended, decided)


def test_request_passes_bit_for_bit_once_quiet(fa, hold):
    """From the policy (a state deep beyond the set) to straight running: the blend falls by
    the rule (the band, then the quiet release), is 0 by the 20th quiet period, and from then on
    the request passes bit for bit."""
    sched = fa.scheduled
    start, end = sched.backup["blend_start"], sched.backup["blend_end"]
    deep = np.array([0.9, -0.75, 8.0, -0.2, 400.0])  # beyond the set: the policy
    calm = np.array([0.05, -0.02, 8.0, 0.0, 100.0])  # straight running: h_b >= start
    u_des = np.array([0.2, 500.0])
    fa.reset()
    rule = Rule(hold)
    tick = 0
    for _ in range(5):
        tick += 1
        _, info = fa.step(deep, u_des)
        rule.after(tick, info.status, info.h, info.blend, start, start - end)
    assert info.blend == 1.0  # exact: pass-through (the policy)
    blends = []
    for j in range(1, 30):
        tick += 1
        want = rule.floor(tick)
        u, info = fa.step(calm, u_des)
        raw_u, raw = sched.step(calm, u_des, info.mu_used)
        assert raw.h >= start and raw.blend == 0.0  # exact: pass-through
        assert info.blend == pytest.approx(want, abs=1e-15)
        rule.after(tick, info.status, info.h, info.blend, start, start - end)
        blends.append(info.blend)
        if j >= hold.quiet:
            np.testing.assert_array_equal(u, raw_u)  # exact: pass-through (the request)
            assert info.blend == 0.0 and info.active == 0  # exact: pass-through (released)
    # the band is on the last period's own blend (1 at the deep state, then 0): one period at
    # 1 - step, then at most the band, then falling by at most the quiet step, reaching 0
    # before the release (no jump there)
    assert blends[0] == pytest.approx(1.0 - hold.step, abs=1e-15)
    assert blends[1] == pytest.approx(min(blends[0] - hold.quiet_step, hold.band), abs=1e-15)
    assert np.all(-np.diff(blends[1:hold.quiet]) <= hold.quiet_step + 1e-15)
    assert blends[hold.quiet - 1] == 0.0  # exact: structural-zero (clamped at 0)


def test_step_floor_is_the_blend_law_at_the_larger_lambda(fa):
    """Against the law computed here: lambda from h_b, the request and the policy (numpy's,
    sim.policy) each kept in the box at mu, the output on the segment between them."""
    sched = fa.scheduled
    rng = np.random.default_rng(7)
    start, end = sched.backup["blend_start"], sched.backup["blend_end"]
    box = sched.input_bounds
    seen = 0
    for _ in range(300):
        x = np.array([rng.uniform(-1, 1), rng.uniform(-0.6, 0.6), rng.uniform(5, 15),
                      rng.uniform(-0.3, 0.3), rng.uniform(0, 450)])
        u_des = np.array([rng.uniform(-2, 2), rng.uniform(-5000, 5000)])
        mu, floor = rng.uniform(0.3, 1.0), rng.uniform(0.0, 1.0)
        raw_u, raw = sched.step(x, u_des, mu)
        if raw.status != Status.OK:
            continue
        u, info = sched.step_floor(x, u_des, mu, floor)
        lam = min(1.0, max(0.0, (start - raw.h) / (start - end)))
        assert raw.blend == pytest.approx(lam, abs=1e-12)
        assert info.blend == pytest.approx(max(lam, floor), abs=1e-12)
        assert info.h == raw.h  # exact: same-machine (the floor does not touch the barrier)
        tau_hi = mu * box["tau_per_mu"]
        lo = np.array([(-box["delta_max"] - x[3]) / sched.dt, (box["tau_lo"] - x[4]) / sched.dt])
        hi = np.array([(box["delta_max"] - x[3]) / sched.dt, (tau_hi - x[4]) / sched.dt])
        policy = replace(RecoveryPolicy.of(sched), tau_hi=tau_hi)
        req, pol = np.clip(u_des, lo, hi), policy(x)
        want = np.clip(req + info.blend * (pol - req), lo, hi)
        np.testing.assert_allclose(u, want, rtol=1e-9, atol=1e-9)
        seen += 0.0 < info.blend < 1.0
    assert seen > 100


@pytest.mark.parametrize("bad", [-0.1, 1.5, math.nan, math.inf])
def test_step_floor_refuses_a_bad_floor(fa, bad):
    sched = fa.scheduled
    x, u_des = np.array([0.3, -0.2, 8.0, 0.0, 200.0]), np.array([0.1, 100.0])
    want_u, want = sched.step(x, u_des, 0.6)
    u, info = sched.step_floor(x, u_des, 0.6, bad)
    assert info.status == Status.ERR_REQUEST_RANGE
    np.testing.assert_array_equal(u, want_u)  # exact: same-machine (taken as 0: the stateless law)
    assert info.blend == want.blend  # exact: same-machine


def test_step_floor_needs_the_blend_law():
    with pytest.raises(ValueError, match="blend law"):
        slipguard.ScheduledFilter.bounded().step_floor(np.zeros(5) + [0, 0, 8, 0, 0], [0, 0],
                                                        0.6, 0.0)
