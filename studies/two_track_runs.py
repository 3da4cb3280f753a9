"""``python -m studies.two_track_runs [VEHICLE ...]``: the paper's 18 runs (its three scenarios,
both directions, driver time constants 0.05, 0.1 and 0.2 s: ``sim.compare.scenario_rows``) on
the two-track car, with the fixed and the friction-aware look-ahead builds of each vehicle file
(default: MARTY's and the two other cars'). Prints per car and build the runs that spun and
those that fail the scenario verdict (``sim.compare.scenario_verdict``: the drift held >= 2 s
below 1.5 v_ref), each named, and the runs' pooled takeover, switches per second and steering
roughness (``metrics.intervention_figures``, as ``sim.compare``'s table).
"""
from __future__ import annotations

import argparse
import time

from slipguard.bindings.filter import SafetyFilter
from slipguard.bindings.friction_aware import FrictionAwareFilter
from slipguard.sim.compare import Family, scenario_rows
from slipguard.sim.metrics import intervention_figures
from slipguard.vehicles.config import DEFAULT_VEHICLE, REPO_ROOT

CARS = (DEFAULT_VEHICLE, REPO_ROOT / "vehicles/cars/bmw-320i.toml",
        REPO_ROOT / "vehicles/cars/ford-escort.toml")


def family(path) -> Family:
    """The fixed and friction-aware look-ahead builds of a vehicle file (the committed ones for
    the default file), as a ``sim.compare`` family without a told-mu build."""
    if str(path) == str(DEFAULT_VEHICLE):
        return Family("fixed", SafetyFilter(), friction_aware=FrictionAwareFilter())
    return Family("fixed", SafetyFilter.from_config(path),
                  friction_aware=FrictionAwareFilter.from_config(path))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m studies.two_track_runs",
                                     description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("vehicles", nargs="*", default=[str(c) for c in CARS])
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    for path in args.vehicles:
        rows = scenario_rows([family(path)], plant="two-track")
        for label, name in (("fixed", "fixed"), ("fixed-fa", "friction-aware")):
            mine = [r for r in rows if r["filter"] == label]
            spun = [f"{r['run']} T={r['driver_T']:g}" for r in mine if r["spun_out"]]
            failed = [f"{r['run']} T={r['driver_T']:g} ({r['verdict']})" for r in mine
                      if r["verdict"]]
            iv = intervention_figures([r["iv_sums"] for r in mine], [r["spun_out"] for r in mine])
            print(f"{path} {name}: spun {len(spun)} of {len(mine)} {spun}; failed the verdict "
                  f"{len(failed)} of {len(mine)} {failed}; takeover {100 * iv['takeover']:.1f} %, "
                  f"{iv['switches_per_s']:.2f} switches/s, steering roughness "
                  f"{iv['steer_roughness']:.2f}x", flush=True)
    print(f"({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
