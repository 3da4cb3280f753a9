"""``python -m studies.two_track_runs [VEHICLE ...]``: the paper's 18 runs (its three scenarios,
both directions, driver time constants 0.05, 0.1 and 0.2 s) on the two-track car, with the
fixed and the friction-aware look-ahead builds of each vehicle file (default: MARTY's and the
two other cars'). Prints per car and build the runs that spun and those that fail the scenario
verdict (``sim.compare.scenario_verdict``: the drift held >= 2 s below 1.5 v_ref), each named.
"""
from __future__ import annotations

import argparse
import itertools
import time

from slipguard.bindings.filter import SafetyFilter
from slipguard.bindings.friction_aware import FrictionAwareFilter
from slipguard.sim.compare import scenario_verdict
from slipguard.sim.driver import TrackingDriver
from slipguard.sim.runs import run_scenario
from slipguard.sim.scenarios import SCENARIO_NAMES
from slipguard.vehicles.config import DEFAULT_VEHICLE, REPO_ROOT

DRIVER_T = (0.05, 0.1, 0.2)  # the paper's driver and a faster and a slower one [s]
CARS = (DEFAULT_VEHICLE, REPO_ROOT / "vehicles/cars/bmw-320i.toml",
        REPO_ROOT / "vehicles/cars/ford-escort.toml")


def builds(path) -> dict:
    """The fixed and friction-aware look-ahead builds of a vehicle file (the committed ones for
    the default file)."""
    if str(path) == str(DEFAULT_VEHICLE):
        return {"fixed": SafetyFilter(), "friction-aware": FrictionAwareFilter()}
    return {"fixed": SafetyFilter.from_config(path),
            "friction-aware": FrictionAwareFilter.from_config(path)}


def runs(f) -> tuple[list[str], list[str]]:
    """(runs that spun, runs that fail the verdict) of the 18 on the two-track car."""
    spun, failed = [], []
    for T, name, clockwise in itertools.product(DRIVER_T, SCENARIO_NAMES, (False, True)):
        if isinstance(f, FrictionAwareFilter):
            f.reset()  # each run starts from the vehicle file's friction, as the scenarios do
        _, s = run_scenario(f, name, clockwise, driver=TrackingDriver(T_steer=T, T_torque=T),
                            plant="two-track")
        label = f"{s['run']} T={T:g}"
        if s["spun_out"]:
            spun.append(label)
        verdict = scenario_verdict(s, f.envelope["v_ref"])
        if verdict:
            failed.append(f"{label} ({verdict})")
    return spun, failed


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m studies.two_track_runs",
                                     description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("vehicles", nargs="*", default=[str(c) for c in CARS])
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    for path in args.vehicles:
        for label, f in builds(path).items():
            spun, failed = runs(f)
            print(f"{path} {label}: spun {len(spun)} of 18 {spun}; failed the verdict "
                  f"{len(failed)} of 18 {failed}", flush=True)
    print(f"({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
