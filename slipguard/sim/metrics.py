"""Summaries of a run: the paper's intervention figures, safety and drift measures."""
from __future__ import annotations

from typing import Callable

import numpy as np

from .loop import SPIN_BETA, Log

DRIFT_BETA = 0.3  # rad: |beta| at or above this counts as drifting
H_TOLERANCE = 0.02  # min h >= -H_TOLERANCE counts as staying in the set (see README)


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
    }
