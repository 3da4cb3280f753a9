"""Every closed-loop run with every filter family side by side (``make demo``, step 3d).

Families: the paper's filter (``vehicles/marty-paper.toml``), the one-step ECBF filter
(``bounded``: ``vehicles/marty-bounded.toml``) and the default look-ahead (backup-set) filter
(``backup``: ``vehicles/marty.toml``); each of the last two fixed at its file's friction, its
scheduled build told the true friction (``-told``), and friction-aware (``-fa``: the
estimator in the loop, reset before each run). Runs:

- the paper's three scenarios x counterclockwise/clockwise x driver time constants 0.05, 0.1
  and 0.2 s (18 runs per filter): spun, and the drift rule of initiation and equilibrium
  (|beta| >= 0.3 held >= 2 s, V < 1.5 v_ref);
- the figure-8 emulation (mismatched car, mu 0.27; sensor noise seeds given): spun, drift
  transitions made;
- the accelerating drifts (drift driver; scripted greedy ask) on mu 0.3;
- the mu drop 0.6 -> 0.3 at t = 3 s while drifting.

The scheduled builds are told mu = 0.3 in the paper's scenarios and the accelerating drifts
(their car's), 0.27 in the figure-8 (the mismatched car's), the road's in the mu drop.
"""
from __future__ import annotations

import argparse
import itertools
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from ..bindings.filter import SafetyFilter
from ..bindings.friction_aware import FrictionAwareFilter
from ..bindings.library import committed
from ..bindings.scheduled import ScheduledFilter
from .driver import TrackingDriver
from .experiment import FIGURE8_TRANSITIONS, MismatchedCar
from .friction_aware import Recorder, figure8_run, run_mu_drop_estimated, run_mu_drop_told
from .metrics import intervention_figures
from .runs import run_scenario
from .variants import margin_folder, switch_variant
from .scenarios import SCENARIO_NAMES
from ..vehicles.config import envelope_path_for
from .scheduled import WithFixedEstimate, run_accelerate, run_accelerate_scripted, run_mu_drop

DRIVER_T = (0.05, 0.1, 0.2)  # s: the driver's steering and torque time constants
DRIFT_HELD_S = 2.0  # initiation and equilibrium hold |beta| >= 0.3 this long [s] ...
V_FACTOR = 1.5  # ... below this many v_ref
PAPER_PREFIX = "slipguard_paper_"


@dataclass
class Family:
    """One filter design: fixed, scheduled (told mu) and friction-aware builds (None: none)."""

    name: str
    fixed: SafetyFilter
    scheduled: ScheduledFilter | None = None
    friction_aware: FrictionAwareFilter | None = None


def families(switch: bool = False) -> list[Family]:
    """The paper's, the one-step and the default look-ahead filters; ``switch``
    adds the default vehicle file with ``[backup] law = "switch"`` (built on demand)."""
    out = [Family("paper", SafetyFilter(committed(PAPER_PREFIX))),
           Family("one-step", SafetyFilter.bounded(), ScheduledFilter.bounded(),
                  FrictionAwareFilter.bounded()),
           Family("look-ahead", SafetyFilter(), ScheduledFilter(), FrictionAwareFilter())]
    if switch:
        path, env = switch_variant(margin_folder()), envelope_path_for("marty")
        out.append(Family("switch", SafetyFilter.from_config(path, envelope_path=env), None,
                          FrictionAwareFilter.from_config(path, envelope_path=env)))
    return out


def filter_variants(fam: Family, mu_told: float) -> list[tuple[str, object]]:
    """(label, filter usable as a fixed one) of a family, the scheduled build told mu_told;
    the friction-aware filter is reset as it is handed out."""
    out = [(fam.name, fam.fixed)]
    if fam.scheduled is not None:
        out.append((f"{fam.name}-told", WithFixedEstimate(fam.scheduled, mu_told)))
    if fam.friction_aware is not None:
        fam.friction_aware.reset()
        out.append((f"{fam.name}-fa", Recorder(fam.friction_aware)))
    return out


def scenario_verdict(row: dict, v_ref: float) -> str:
    """"" when a paper-scenario run meets the rules, else why not: it spun; or (initiation,
    equilibrium) the drift was not held >= 2 s or V reached 1.5 v_ref."""
    if row["spun_out"]:
        return "spun"
    if row["run"].startswith(("initiation", "equilibrium")):
        if row["drift_held_s"] < DRIFT_HELD_S:
            return f"drift held {row['drift_held_s']:.1f} s"
        if row["max_V"] >= V_FACTOR * v_ref:
            return f"V {row['max_V']:.1f} m/s"
    return ""


def scenario_rows(fams: list[Family], progress: bool = False,
                  plant: str = "single-track") -> list[dict]:
    """The paper's scenarios x directions x driver speeds, every filter (told mu 0.3), on the
    ``plant`` kind of car."""
    rows = []
    cases = list(itertools.product(fams, DRIVER_T, SCENARIO_NAMES, (False, True)))
    for fam, T, name, clockwise in tqdm(cases, desc="paper scenarios", disable=not progress,
                                        leave=False):
        driver = TrackingDriver(T_steer=T, T_torque=T)
        for label, filt in filter_variants(fam, 0.3):
            _, s = run_scenario(filt, name, clockwise, driver=driver, plant=plant)
            s.update(filter=label, driver_T=T,
                     verdict=scenario_verdict(s, fam.fixed.envelope["v_ref"]))
            rows.append(s)
    return rows


def figure8_rows(fams: list[Family], seeds, progress: bool = False) -> list[dict]:
    """The figure-8 emulation on each noise seed, every filter (told the car's 0.27)."""
    rows = []
    for fam, seed in tqdm(list(itertools.product(fams, seeds)), desc="figure-8 seeds",
                          disable=not progress, leave=False):
        for label, filt in filter_variants(fam, MismatchedCar().mu):
            _, s = figure8_run(filt, seed)
            s.update(run=f"figure8-seed{seed}", filter=label, seed=seed,
                     verdict="spun" if s["spun_out"] else (
                         "" if s["transitions"] == FIGURE8_TRANSITIONS
                         else f"{s['transitions']} of {FIGURE8_TRANSITIONS} transitions"))
            rows.append(s)
    return rows


def drift_rows(fams: list[Family]) -> list[dict]:
    """The accelerating drifts (mu 0.3) and the mu drop 0.6 -> 0.3, every filter of a family
    that has a scheduled build (the paper's has none: it has no actuator box)."""
    rows = []
    for fam in (f for f in fams if f.scheduled is not None):
        for run in (run_accelerate, run_accelerate_scripted):
            _, part = run(fam.fixed, fam.scheduled)
            fam.friction_aware.reset()
            _, fa_part = run(Recorder(fam.friction_aware), fam.scheduled)
            for row in part:
                if row["filter"] in (fam.fixed.method, "scheduled"):
                    row["filter"] = fam.name if row["filter"] != "scheduled" else f"{fam.name}-told"
                    rows.append(row)
            rows += [dict(r, filter=f"{fam.name}-fa") for r in fa_part
                     if r["filter"] == "friction-aware"]
        # run_mu_drop names its fixed filter "fixed-mu0.6"; here it is the file's (mu 0.3)
        rows += [dict(r, filter=fam.name) for r in run_mu_drop(fam.scheduled, fam.fixed)[1]
                 if r["filter"] == "fixed-mu0.6"]
        rows.append(dict(run_mu_drop_told(g=fam.scheduled), filter=f"{fam.name}-told"))
        _, _, _, row = run_mu_drop_estimated(fa=fam.friction_aware)
        rows.append(dict(row, filter=f"{fam.name}-fa"))
    return rows


def compare(seeds=range(10_000, 10_010), switch: bool = False,
            progress: bool = False) -> dict[str, list[dict]]:
    """Every run of the module's doc: {"scenarios", "figure8", "drift"} -> rows (``progress``:
    a bar per part)."""
    fams = families(switch)
    return {"scenarios": scenario_rows(fams, progress),
            "figure8": figure8_rows(fams, seeds, progress), "drift": drift_rows(fams)}


def figure8_intervention(rows: list[dict]) -> dict:
    """One filter's figure-8 runs (``figure8_rows``'s) pooled as the campaign pools episodes
    (``sim.metrics.intervention_figures``: takeover, switches per second, roughness over the
    unspun runs)."""
    return intervention_figures([r["iv_sums"] for r in rows], [r["spun_out"] for r in rows])


def summary_lines(runs: dict[str, list[dict]]) -> list[str]:
    """A markdown table: per filter, the paper's 18 runs (failed, each named), the figure-8 seeds
    (passed; the failed ones named with their verdict when at most 10), and the drift runs
    (spun or not)."""
    names = list(dict.fromkeys(r["filter"] for r in runs["scenarios"]))
    drift_runs = list(dict.fromkeys(r["run"] for r in runs["drift"]))
    head = ("| filter | paper scenarios × CCW/CW × T 0.05/0.1/0.2: failed | figure-8 seeds "
            "passed | figure-8 takeover, switches per 60 s, steering roughness | "
            + " | ".join(drift_runs) + " |")
    lines = [head, "|---|---|---|---|" + "---|" * len(drift_runs)]
    for name in names:
        sc = [r for r in runs["scenarios"] if r["filter"] == name]
        bad = [f"{r['run']} T={r['driver_T']:g} ({r['verdict']})" for r in sc if r["verdict"]]
        f8 = [r for r in runs["figure8"] if r["filter"] == name]
        passed = sum(not r["verdict"] for r in f8)
        failed = [f"seed {r['seed']} ({r['verdict']})" for r in f8 if r["verdict"]]
        cells = []
        for run in drift_runs:
            hit = [r for r in runs["drift"] if r["filter"] == name and r["run"] == run]
            cells.append("–" if not hit else (
                "spun" if hit[0]["spun_out"] else f"no spin, min h {hit[0]['min_h']:.2f}"))
        iv = figure8_intervention(f8)
        rough = iv["steer_roughness"]  # nan when every seed spun: no unspun run to pool
        felt = (f"{100 * iv['takeover']:.1f} %, {60 * iv['switches_per_s']:.0f}, "
                + (f"{rough:.1f}×" if np.isfinite(rough) else "– (every run spun)"))
        lines.append(f"| {name} | {len(bad)} of {len(sc)}"
                     + (f": {', '.join(bad)}" if bad else "")
                     + f" | {passed} of {len(f8)}"
                     + (f": {', '.join(failed)}" if 0 < len(failed) <= 10 else "")
                     + f" | {felt} | " + " | ".join(cells) + " |")
    return lines


def seed_range(text: str) -> list[int]:
    """The seeds of "A-B" (both ends included), or of "A" alone."""
    first, _, last = text.partition("-")
    return list(range(int(first), int(last or first) + 1))


def main(argv=None) -> None:
    """``python -m slipguard.sim.compare [--switch] [--seeds A-B]``: the table, printed
    (``--switch``: the switch law beside the default's blend law)."""
    ap = argparse.ArgumentParser(prog="python -m slipguard.sim.compare")
    ap.add_argument("--switch", action="store_true")
    ap.add_argument("--seeds", default="10000-10009", help="figure-8 noise seeds, A-B")
    args = ap.parse_args(argv)
    print("\n".join(summary_lines(compare(seed_range(args.seeds), args.switch,
                                           progress=True))))


if __name__ == "__main__":
    main()
