"""Summaries of a run: the paper's intervention figures, safety and drift measures."""
from __future__ import annotations

from typing import Callable

import numpy as np

from .loop import SPIN_BETA, Log
from .policy import default_yardstick

DRIFT_BETA = 0.3  # rad: |beta| at or above this counts as drifting
H_TOLERANCE = 0.02  # min h >= -H_TOLERANCE counts as staying in the set (docs/results.md, "Simulation")


def longest_run(mask: np.ndarray, dt: float) -> float:
    """Longest stretch of consecutive True, in seconds."""
    best = run = 0
    for m in mask:
        run = run + 1 if m else 0
        best = max(best, run)
    return best * dt


def transitions(beta, threshold: float = DRIFT_BETA) -> int:
    """Drift transitions: how many times beta changes sign between excursions with
    |beta| >= threshold on both sides (the alternations between excursions beta >= threshold
    and beta <= -threshold). Crossings that do not reach the threshold on the other side, and
    the first excursion, do not count; a figure-8 of six drifts counts five."""
    beta = np.asarray(beta, float)
    side = np.where(beta >= threshold, 1, np.where(beta <= -threshold, -1, 0))
    side = side[side != 0]
    return int(np.count_nonzero(side[1:] != side[:-1]))


def summarize(log: Log, h_of: Callable[[np.ndarray], float] | None,
              steering_ratio: float | None = None, dt: float | None = None,
              h_values: np.ndarray | None = None) -> dict:
    """Per-run figures. h_of(x) is the reference barrier evaluated on the true state (or give
    its values along the run, h_values, when the reference changes with time). The handwheel
    figures use ``steering_ratio`` or, by default, the ratio the run's driver used (the car's,
    ``log.meta["steering_ratio"]``)."""
    dt = log.meta["dt"] if dt is None else dt  # the run's period [s]
    if steering_ratio is None:
        steering_ratio = log.meta.get("steering_ratio")
        if steering_ratio is None:
            raise ValueError("summarize: no steering ratio given and none in log.meta")
    x = log.x
    h = np.asarray(h_values) if h_values is not None else np.array([h_of(xi) for xi in x])
    beta = x[:, 1]
    # filter - driver, as in the paper's figures: what the car was commanded against what the
    # driver commanded (its model run on itself, so its own lag is not counted as the filter's).
    d_steer = (log.cmd[:, 0] - log.driver_cmd[:, 0]) * steering_ratio  # handwheel rad
    d_torque = log.cmd[:, 1] - log.driver_cmd[:, 1]  # N m
    k_tau = int(np.argmin(d_torque))
    k_steer = int(np.argmax(np.abs(d_steer)))
    spun = bool(log.stopped or np.max(np.abs(beta)) >= SPIN_BETA)
    filtered = bool(np.any(np.isfinite(log.h)))
    if not filtered:  # no filter, no intervention (what differs is sensor noise)
        d_steer, d_torque = np.zeros_like(d_steer), np.zeros_like(d_torque)
        k_tau = k_steer = 0
    return {
        "duration_s": round(float(len(x) * dt), 3),
        "min_h": float(h.min()),
        "h0": float(h[0]),
        # the filter's own barrier (its d_margin), as it reported it on the measured state
        "min_filter_h": float(np.nanmin(log.h)) if filtered else float("nan"),
        "max_abs_beta": float(np.max(np.abs(beta))),
        "spun_out": spun,
        "left_set": bool(h.min() < -H_TOLERANCE),
        "max_V": float(x[:, 2].max()),
        "final_state": [float(v) for v in x[-1]],
        "drift_held_s": longest_run(np.abs(beta) >= DRIFT_BETA, dt),
        "transitions": transitions(beta),
        "max_torque_reduction_Nm": float(max(0.0, -d_torque[k_tau])),
        "torque_reduction_at_beta": float(beta[k_tau]),
        "max_steer_augmentation_hw_rad": float(d_steer[k_steer]),
        "steer_augmentation_at_beta": float(beta[k_steer]),
        "mean_abs_steer_diff_hw_rad": float(np.mean(np.abs(d_steer))),
        "mean_abs_torque_diff_Nm": float(np.mean(np.abs(d_torque))),
        "max_abs_torque_diff_Nm": float(np.max(np.abs(d_torque))),
        "active_fraction": float(np.mean(log.active)) if filtered else 0.0,
        "mean_step_us": float(np.mean(log.step_ns) / 1e3) if filtered else float("nan"),
        "max_step_us": float(np.max(log.step_ns) / 1e3) if filtered else float("nan"),
        **_intervention_columns(log),
    }


def _intervention_columns(log: Log) -> dict:
    """A run's intervention figures against the default's yardstick (``sim.policy``)."""
    policy, weights = default_yardstick()
    sums = intervention_sums(log, policy, weights)
    spun = bool(log.stopped or np.max(np.abs(log.x[:, 1])) >= SPIN_BETA)
    figures = intervention_figures([sums], [spun])
    return {"takeover": figures["takeover"], "takeover_switches": sums["switches"],
            "switches_per_s": figures["switches_per_s"],
            "steer_roughness": figures["steer_roughness"],
            "torque_roughness": figures["torque_roughness"],
            "angle_jitter_rad": figures["angle_jitter_rad"],
            "mean_correction": figures["mean_correction"],
            "iv_sums": sums}


# ---- Intervention: what a driver feels of the filter ------------------------------------------
# Definitions (the request is u_des as the filter receives it; W the QP's weights):
#   takeover   a live step with blend >= TAKEOVER_BLEND, or a correction at least
#              TAKEOVER_SHARE of the way (in W's norm) from the request to the recovery policy
#              u_b: ||W^1/2 (u - u_des)|| >= 0.5 ||W^1/2 (u_b - u_des)|| with u != u_des, so a
#              law cannot pass by stopping just short of u_b. A step where only the actuator
#              box changed the request (the barrier inactive: info.clipped) is not a takeover.
#   switches   entries into and exits from takeover, per second of live time;
#   roughness  sum |du| / sum |du_des| between consecutive live steps (steering rate, torque
#              rate), pooled over the unspun episodes of a table;
#   jitter     RMS of the second difference of the commanded road-wheel angle [rad/period^2];
#   correction mean ||W^1/2 (u - u_des)|| over live steps [W^1/2 units: rad/s at w_delta = 1].
TAKEOVER_BLEND = 0.9
TAKEOVER_SHARE = 0.5
# the sums a table pools (each run contributes its own); the figures are their ratios
INTERVENTION_SUMS = ("live_steps", "live_s", "takeover_steps", "switches", "steer_rate_change",
                     "steer_rate_change_des", "torque_rate_change", "torque_rate_change_des",
                     "jitter_sq", "jitter_n", "correction_sum")


def live_steps(x: np.ndarray) -> int:
    """The steps before the car first reaches |beta| >= SPIN_BETA (all of them if it never
    does): the ones a driver of a car that has not spun feels."""
    spun = np.flatnonzero(np.abs(x[:, 1]) >= SPIN_BETA)
    return int(spun[0]) if spun.size else len(x)


def takeover_mask(u, u_des, u_b, blend, clipped, weights) -> np.ndarray:
    """The takeover indicator per step (see the definitions above); weights (w_delta, w_tau)."""
    w_half = np.sqrt(np.asarray(weights, float))
    corr = np.linalg.norm((u - u_des) * w_half, axis=1)
    reach = np.linalg.norm((u_b - u_des) * w_half, axis=1)
    by_share = (corr > 0.0) & (corr >= TAKEOVER_SHARE * reach) & ~np.asarray(clipped, bool)
    return (np.asarray(blend) >= TAKEOVER_BLEND) | by_share


def intervention_sums(log: Log, policy, weights, dt: float | None = None) -> dict:
    """One run's contribution to the intervention figures: the sums of INTERVENTION_SUMS over
    its live steps. ``policy(x)`` is u_b (``sim.policy.RecoveryPolicy``), evaluated on the
    state the filter was handed; ``weights`` (w_delta, w_tau) the QP's."""
    dt = log.meta["dt"] if dt is None else dt
    n = live_steps(log.x)
    u, u_des = log.u[:n], log.u_des[:n]
    mask = takeover_mask(u, u_des, policy(log.x_filter[:n]), log.blend[:n], log.clipped[:n],
                         weights)
    du, dud = np.abs(np.diff(u, axis=0)), np.abs(np.diff(u_des, axis=0))
    d2 = np.diff(log.cmd[:n, 0], 2)
    w_half = np.sqrt(np.asarray(weights, float))
    return {"live_steps": n, "live_s": n * dt, "takeover_steps": int(mask.sum()),
            "switches": int(np.count_nonzero(mask[1:] != mask[:-1])),
            "steer_rate_change": float(du[:, 0].sum()),
            "steer_rate_change_des": float(dud[:, 0].sum()),
            "torque_rate_change": float(du[:, 1].sum()),
            "torque_rate_change_des": float(dud[:, 1].sum()),
            "jitter_sq": float(np.sum(d2 * d2)), "jitter_n": int(d2.size),
            "correction_sum": float(np.linalg.norm((u - u_des) * w_half, axis=1).sum())}


def _ratio(num: float, den: float) -> float:
    return num / den if den > 0 else float("nan")


def intervention_figures(sums: list[dict], spun: list[bool] | None = None) -> dict:
    """The intervention figures of a set of runs: takeover share and switches per second over
    all their live steps; roughness, jitter and mean correction over the unspun runs
    (``spun[i]`` True leaves run i out of those)."""
    spun = [False] * len(sums) if spun is None else list(spun)
    total = {k: sum(s[k] for s in sums) for k in INTERVENTION_SUMS}
    kept = {k: sum(s[k] for s, bad in zip(sums, spun) if not bad) for k in INTERVENTION_SUMS}
    return {"takeover": _ratio(total["takeover_steps"], total["live_steps"]),
            "switches_per_s": _ratio(total["switches"], total["live_s"]),
            "steer_roughness": _ratio(kept["steer_rate_change"], kept["steer_rate_change_des"]),
            "torque_roughness": _ratio(kept["torque_rate_change"],
                                       kept["torque_rate_change_des"]),
            "angle_jitter_rad": float(np.sqrt(_ratio(kept["jitter_sq"], kept["jitter_n"]))),
            "mean_correction": _ratio(kept["correction_sum"], kept["live_steps"]),
            "live_s": total["live_s"]}


def intervention(log: Log, policy, weights, dt: float | None = None) -> dict:
    """The intervention figures of one run (its own sums, see ``intervention_figures``)."""
    spun = bool(log.stopped or np.max(np.abs(log.x[:, 1])) >= SPIN_BETA)
    return intervention_figures([intervention_sums(log, policy, weights, dt)], [spun])


def path_jump(f, a, b, n: int, u_des, weights) -> tuple[float, int]:
    """Continuity along a path: the largest change of ``f``'s command (W^1/2 norm) between
    neighbouring points of the straight path from state a to state b sampled at n points, and
    how many of them blend (0 < blend < 1). A continuous law's largest change falls as 1/n; a
    jump's does not. Points whose status is not OK are refused (ValueError)."""
    P = np.asarray(a, float) + np.linspace(0.0, 1.0, n)[:, None] * (np.asarray(b, float)
                                                                   - np.asarray(a, float))
    u, info = f.step_batch(P, np.tile(np.asarray(u_des, float), (n, 1)))
    if np.any(info["status"] != 0):
        raise ValueError("path_jump: the path leaves the states the filter judges")
    steps = np.linalg.norm(np.diff(u, axis=0) * np.sqrt(np.asarray(weights, float)), axis=1)
    return float(steps.max()), int(np.count_nonzero((info["blend"] > 0) & (info["blend"] < 1)))


def crossing_endpoints(judge, rng: np.random.Generator, inside: float, outside: float):
    """Two random states in the range of runs (|r| <= 1.2 rad/s, |beta| <= 0.8 rad, V 5-9 m/s,
    |delta| <= 0.5 rad, tau 0-800 N m): one with ``judge``'s barrier above ``inside``, one below
    ``outside`` (the ends of a ``path_jump`` path across the blend)."""
    def draw(keep):
        while True:
            x = np.array([rng.uniform(-1.2, 1.2), rng.uniform(-0.8, 0.8), rng.uniform(5.0, 9.0),
                          rng.uniform(-0.5, 0.5), rng.uniform(0.0, 800.0)])
            if keep(judge.terms(x)[0]):
                return x
    return draw(lambda h: h > inside), draw(lambda h: h < outside)
