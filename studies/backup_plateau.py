"""``python -m studies.backup_plateau``: is the default (backup-set) filter's point on a plateau?

The friction-aware filter's target: "every +-1-step neighbour of the chosen point passes the
nominal scenarios too, on a grid whose steps are >= 25 % of each value". The default vehicle
file's look-ahead filter has no ECBF poles (alpha0, alpha1 are unused); its numbers are the
[backup] barrier's: the constraint gain alpha, the soft-min sharpness kappa, the rollout's
horizon (the stage count kept, so the stage length moves with it), the terminal level, the policy's
steering-rate smoothing eps_delta, and [filter] d_margin. Each of the six is moved by -25 %
and +25 % (12 neighbours); each point
runs, as a copy of vehicles/marty.toml (``write_vehicle_variant``; the name kept, so the
committed envelope) generated and compiled on demand:
(a) the fixed filter (``SafetyFilter.from_config``), (b) the friction-aware filter
(``FrictionAwareFilter.from_config``, the rollout at mu_used, reset before each run), on the
nominal scenarios (the paper's three, CCW, driver T = 0.1 s; ``gain_search.scenario_failure``)
and, beyond the target, the paper's transition with the fast (T = 0.05 s) driver. Prints a row
per point and filter and whether the target holds.
"""
from __future__ import annotations

import argparse
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from slipguard.bindings.filter import SafetyFilter
from slipguard.bindings.friction_aware import FrictionAwareFilter
from slipguard.sim.driver import TrackingDriver
from slipguard.sim.runs import run_scenario
from slipguard.sim.scenarios import SCENARIO_NAMES
from slipguard.vehicles.backup import load_backup_settings
from slipguard.vehicles.config import DEFAULT_VEHICLE, load_vehicle, write_vehicle_variant

from studies.gain_search import PLATEAU_STEP, scenario_failure

CACHE = Path(tempfile.gettempdir()) / "slipguard-backup-plateau"
KEYS = ("alpha", "kappa", "horizon", "terminal_level", "eps_delta", "d_margin")


def centre() -> dict[str, float]:
    """The default vehicle file's values of KEYS."""
    config = load_vehicle(DEFAULT_VEHICLE)
    s = load_backup_settings(config)
    return {"alpha": s.alpha, "kappa": s.kappa, "horizon": s.horizon,
            "terminal_level": s.terminal_level, "eps_delta": s.eps_delta,
            "d_margin": config.d_margin}


def grid(values: dict[str, float], step: float = PLATEAU_STEP) -> list[tuple[str, dict]]:
    """[(label, point)]: the centre, then each key times (1 - step) and (1 + step)."""
    rows = [("default", dict(values))]
    for key in KEYS:
        for sign in (-1, 1):
            value = float(f"{values[key] * (1 + sign * step):.12g}")
            rows.append((f"{key} {value:g} ({'-' if sign < 0 else '+'}{step:.0%})",
                         dict(values, **{key: value})))
    return rows


def _tag(point: dict) -> str:
    return "_".join(f"{k[:2]}{point[k]:g}" for k in KEYS).replace(".", "p")


def filters(point: dict, cache: Path = CACHE):
    """(fixed, friction-aware) filters of the default vehicle file with ``point``'s values."""
    tag = _tag(point)
    fixed = write_vehicle_variant(cache / f"marty-bk-{tag}.toml", "slipguard_bk_", **point)
    fa = write_vehicle_variant(cache / f"marty-bkfa-{tag}.toml", "slipguard_bkfa_",
                               scheduled=True, friction_aware=True, **point)
    return (SafetyFilter.from_config(fixed, cache=cache / "build"),
            FrictionAwareFilter.from_config(fa, cache=cache / "build"))


def failures(f, reset=None) -> dict[str, str]:
    """{run: why it failed ("" if it passed)}: the nominal scenarios, then the fast driver's
    transition (labelled so)."""
    out = {}
    for name, T in [(n, 0.1) for n in SCENARIO_NAMES] + [("transition", 0.05)]:
        if reset is not None:
            reset()
        _, s = run_scenario(f, name, driver=TrackingDriver(T_steer=T, T_torque=T))
        out[name if T == 0.1 else f"{name} T=0.05"] = scenario_failure(s)
    return out


def _row(row):
    label, point = row
    fixed, fa = filters(point)
    return label, point, failures(fixed), failures(fa, fa.reset)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(prog="python -m studies.backup_plateau",
                                     description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    points = grid(centre())
    print(f"backup plateau: steps of {PLATEAU_STEP:.0%} of each default value of "
          f"{', '.join(KEYS)}; nominal scenarios ({', '.join(SCENARIO_NAMES)}; CCW, driver "
          f"T = 0.1 s), and the transition at T = 0.05 s beyond the target")
    print(f"{'point':<30} {'filter':<15} {'nominal':<8} {'T=0.05 transition':<18} why")
    rows = []
    with ProcessPoolExecutor(args.workers) as pool:
        for label, point, *runs in pool.map(_row, points):
            for kind, failed in zip(("fixed", "friction-aware"), runs):
                nominal = {k: v for k, v in failed.items() if "T=" not in k}
                why = "; ".join(f"{k}: {v}" for k, v in failed.items() if v)
                rows.append((label, kind, not any(nominal.values())))
                fast = failed["transition T=0.05"]
                print(f"{label:<30} {kind:<15} {'pass' if not any(nominal.values()) else 'FAIL':<8}"
                      f" {'pass' if not fast else 'FAIL':<18} {why or '-'}", flush=True)
    for kind in ("fixed", "friction-aware"):
        bad = sum(not ok for label, k, ok in rows if k == kind and label != "default")
        n = sum(1 for label, k, _ in rows if k == kind and label != "default")
        print(f"{kind}: {bad} of {n} neighbours fail the nominal scenarios; plateau target "
              f"{'met' if not bad else 'NOT met'}")
    print(f"{time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
