"""``python -m slipguard.demo`` (``make demo``): the main job with the default vehicle.

Prints the filter's answer on a handful of named states, then the benchmark table.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from . import bench
from .bindings.filter import SafetyFilter

# (name, x = [r rad/s, beta rad, V m/s, delta rad, tau N m], request [delta_dot, tau_dot])
NAMED_STATES = (
    ("straight, gentle request", [0.0, 0.0, 7.0, 0.0, 100.0], [0.2, 500.0]),
    ("drift equilibrium (paper)", [0.44, -0.44, 7.0, -0.30, 364.0], [0.5, 3000.0]),
    ("deep drift, more torque asked", [0.60, -0.70, 7.0, -0.20, 700.0], [1.0, 20000.0]),
    ("transition start (paper)", [0.15, -0.98, 7.0, 0.10, 800.0], [2.0, 10000.0]),
    ("bad sensor: NaN yaw rate", [float("nan"), 0.0, 7.0, 0.0, 0.0], [0.1, 0.0]),
    ("standstill", [0.0, 0.0, 0.2, 0.0, 0.0], [0.1, 0.0]),
)


def show_named_states(f: SafetyFilter) -> None:
    """One line per named state: request, answer, h and status."""
    print(f"{f!r}")
    print(f"{'state':<32}{'request':>22}{'filtered':>22}{'h':>9}{'active':>8}  status")
    for name, x, u_des in NAMED_STATES:
        u, info = f.step(np.array(x), np.array(u_des))
        req = f"[{u_des[0]:6.2f}, {u_des[1]:8.0f}]"
        got = f"[{u[0]:6.2f}, {u[1]:8.0f}]"
        print(f"{name:<32}{req:>22}{got:>22}{info.h:9.3f}{str(info.active):>8}  "
              f"{info.status.name}")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m slipguard.demo", description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("out"), help="output folder")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    show_named_states(SafetyFilter())
    print()
    bench.run()


if __name__ == "__main__":
    main()
