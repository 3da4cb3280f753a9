"""Filter a logged drive: what slipguard would have commanded at each logged tick.

Input CSV columns (header row required, SI units, one row per control tick):
    t [s], r [rad/s], beta [rad], V [m/s], delta [rad], tau [N m],
    delta_dot_des [rad/s], tau_dot_des [N m/s]
Output CSV columns (the same as examples/ecu's loop program writes):
    t, delta_dot, tau_dot, delta_cmd [rad], tau_cmd [N m], status, h, active
delta_cmd = delta + delta_dot dt; on a status after which the filter had no basis to judge the
command holds the logged angle and torque. active is C's info.active: 0, 1 (the barrier
constraint bound the command) or 2 (ACTIVE_RECOVERY, the look-ahead method: the filter commanded
its recovery policy). The log is open loop: the states are what happened,
the commands are what the filter would have sent.
"""
from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from .codegen.status import ACTIVE_RECOVERY, FILTERED

INPUT_COLUMNS = ("t", "r", "beta", "V", "delta", "tau", "delta_dot_des", "tau_dot_des")
OUTPUT_COLUMNS = ("t", "delta_dot", "tau_dot", "delta_cmd", "tau_cmd", "status", "h", "active")


def read_log(path: Path) -> np.ndarray:
    """The log as an (n, 8) array in INPUT_COLUMNS order; a clear error on a bad file."""
    with open(path, newline="") as fh:
        reader = csv.reader(fh)
        header = [c.strip() for c in next(reader, [])]
        missing = [c for c in INPUT_COLUMNS if c not in header]
        if missing:
            raise ValueError(f"{path}: missing columns {missing} (need {list(INPUT_COLUMNS)})")
        idx = [header.index(c) for c in INPUT_COLUMNS]
        rows = []
        for line_no, row in enumerate(reader, start=2):
            try:
                rows.append([float(row[i]) for i in idx])
            except (ValueError, IndexError):
                raise ValueError(f"{path}:{line_no}: not a row of numbers: {row}") from None
    return np.array(rows).reshape(-1, len(INPUT_COLUMNS))


def filter_log(f, data: np.ndarray) -> np.ndarray:
    """(n, 8) commands in OUTPUT_COLUMNS order for a log in INPUT_COLUMNS order. A stateless
    filter (``SafetyFilter``) answers every row in one C loop; a stateful one
    (``FrictionAwareFilter``: the estimate and the blend's hold) is reset and stepped once per
    row, tick 1, 2, ... (as examples/ecu's ecu_loop_fa does)."""
    X, U = data[:, 1:6], data[:, 6:8]
    if hasattr(f, "reset"):
        u, info = _stepped(f, X, U)
    else:
        u, info = f.step_batch(X, U)
    judged = np.isin(info["status"], [int(s) for s in FILTERED])
    dt = f.dt
    delta_cmd = np.where(judged, X[:, 3] + u[:, 0] * dt, X[:, 3])
    tau_cmd = np.where(judged, X[:, 4] + u[:, 1] * dt, X[:, 4])
    return np.column_stack([data[:, 0], u, delta_cmd, tau_cmd, info["status"], info["h"],
                            info["active"]])


def _stepped(f, X: np.ndarray, U: np.ndarray) -> tuple[np.ndarray, dict]:
    """A stateful filter's answers row by row from a reset: (u, {status, h, active}) with
    active as C's info.active (0, 1, ACTIVE_RECOVERY)."""
    f.reset()
    n = len(X)
    u, status, h, active = np.zeros((n, 2)), np.zeros(n, int), np.zeros(n), np.zeros(n, int)
    for k in range(n):
        u[k], info = f.step(X[k], U[k])
        status[k], h[k] = int(info.status), info.h
        active[k] = ACTIVE_RECOVERY if info.recovery else int(info.active)
    return u, {"status": status, "h": h, "active": active}


def write_commands(path: Path, commands: np.ndarray) -> None:
    """Write the commands CSV (floats in round-trip precision)."""
    with open(path, "w", newline="") as fh:
        fh.write(",".join(OUTPUT_COLUMNS) + "\n")
        for row in commands:
            t, dd, td, dc, tc, status, h, active = (float(v) for v in row)
            fh.write(f"{t!r},{dd!r},{td!r},{dc!r},{tc!r},{int(status)},{h!r},{int(active)}\n")


def write_log(path: Path, log) -> None:
    """Write a simulation Log in the replay input format (measured states, requested rates)."""
    with open(path, "w", newline="") as fh:
        fh.write(",".join(INPUT_COLUMNS) + "\n")
        for t, x, u in zip(log.t, log.x_meas, log.u_des):
            fh.write(",".join(repr(float(v)) for v in (t, *x, *u)) + "\n")
