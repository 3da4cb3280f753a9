"""The one-step ECBF filter's gains (vehicles/marty-bounded.toml, ``SafetyFilter.bounded()``):
``python -m studies.gain_search`` searches a grid of (alpha0, alpha1, w_tau, d_margin),
``--held-out`` runs the committed gains on figure-8 noise seeds from HELD_OUT_SEED and on
campaign episodes the search never saw, ``--plateau`` runs the committed point's one-parameter
neighbours at PLATEAU_STEP of each value. Each candidate is the shipped C filter built from a copy
of the vehicle file (``SafetyFilter.from_config``, cached). The runs, the pass criteria
(``scenario_failure``, ``figure8_failure``) and the figures: docs/results.md, "What works",
"Held out" and "Plateau"; every point's line: docs/gain-search.txt.
"""
from __future__ import annotations

import argparse
import itertools
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from slipguard.bindings.filter import SafetyFilter
from slipguard.bindings.friction_aware import FrictionAwareFilter
from slipguard.campaign import run_campaign, summary_table
from slipguard.sim.driver import PAPER_DRIVER, TrackingDriver
from slipguard.sim.experiment import FIGURE8_TRANSITIONS, run_experiment
from slipguard.sim.metrics import H_TOLERANCE as H_TOL, summarize
from slipguard.sim.runs import reference_h, run_scenario
from slipguard.sim.scenarios import SCENARIO_NAMES
from slipguard.stats import wilson
from slipguard.vehicles.config import BOUNDED_VEHICLE, write_vehicle_variant

GRID = {"alpha0": (0.35, 0.5, 0.7), "alpha1": (6.0, 8.0, 12.0), "w_tau": (2e-7, 5e-7, 1e-6),
        "d_margin": (0.25, 0.3, 0.35)}
SEARCH_SEEDS = (1, 2, 3, 4)  # figure-8 noise seeds the search scores (the tests use 1-3)
HELD_OUT_SEED = 10_000  # held-out figure-8 seeds and the held-out campaign seed start here
CACHE = Path(tempfile.gettempdir()) / "slipguard-gain-search"  # the candidates' builds
GAIN_KEYS = ("alpha0", "alpha1", "w_tau", "d_margin")
PLATEAU_STEP = 0.25  # the plateau grid's step, a fraction of each value (the target asks >= 25 %)


def tuned_filter(alpha0: float, alpha1: float, w_tau: float, d_margin: float,
                 cache: Path = CACHE):
    """The shipped one-step filter (vehicles/marty-bounded.toml) with these gains: a
    copy of its
    vehicle file with the four keys set, generated and compiled by ``from_config`` (cached;
    the ellipse is the committed one, its fit inputs being unchanged)."""
    tag = _tag(alpha0, alpha1, w_tau, d_margin)
    path = write_vehicle_variant(cache / f"marty-tune-{tag}.toml", "slipguard_tune_",
                                 name=f"marty-tune-{tag}", source=BOUNDED_VEHICLE,
                                 alpha0=alpha0, alpha1=alpha1, w_tau=w_tau, d_margin=d_margin)
    return SafetyFilter.from_config(path, cache=cache / "build")


def _tag(alpha0: float, alpha1: float, w_tau: float, d_margin: float) -> str:
    return f"a{alpha0:g}_b{alpha1:g}_w{w_tau:g}_d{d_margin:g}".replace(".", "p").replace("-", "m")


def fa_filter(alpha0: float, alpha1: float, w_tau: float, d_margin: float,
              cache: Path = CACHE) -> FrictionAwareFilter:
    """The one-step friction-aware filter (vehicles/marty-bounded.toml) with these gains: a
    copy of its vehicle
    file with the four keys set and the scheduled and friction-aware builds on, generated and
    compiled by ``FrictionAwareFilter.from_config`` (cached). The copy keeps the vehicle's name,
    so its envelope and schedule are the committed ones (their fit inputs are unchanged: the
    gains are none of them); its C prefix is its own."""
    path = write_vehicle_variant(cache / f"marty-fa-{_tag(alpha0, alpha1, w_tau, d_margin)}.toml",
                                 "slipguard_plat_", source=BOUNDED_VEHICLE, alpha0=alpha0,
                                 alpha1=alpha1, w_tau=w_tau, d_margin=d_margin, scheduled=True,
                                 friction_aware=True)
    return FrictionAwareFilter.from_config(path, cache=cache / "build")


def default_gains() -> dict[str, float]:
    """The committed gains of the one-step filter (as compiled into SafetyFilter.bounded())."""
    f = SafetyFilter.bounded()
    return {"alpha0": f.gains["alpha0"], "alpha1": f.gains["alpha1"], "w_tau": f.gains["w_tau"],
            "d_margin": f.d_margin}


def plateau_grid(centre: dict[str, float], step: float = PLATEAU_STEP) -> list[tuple]:
    """[(label, point)]: the centre, then its 8 one-parameter +-1-step neighbours on the grid
    with steps of ``step`` times each value (point: (alpha0, alpha1, w_tau, d_margin); values
    rounded to 12 significant digits, so 0.35 * 0.75 is 0.2625)."""
    rows = [("default", tuple(centre[k] for k in GAIN_KEYS))]
    for key in GAIN_KEYS:
        for sign in (-1, 1):
            value = float(f"{centre[key] * (1 + sign * step):.12g}")
            point = tuple(value if k == key else centre[k] for k in GAIN_KEYS)
            rows.append((f"{key} {value:g} ({'-' if sign < 0 else '+'}{step:.0%})", point))
    return rows


def nominal_failures(f, reset=None) -> dict[str, str]:
    """{scenario: why it failed ("" if it passed)} over the paper's three scenarios, CCW, at
    the stated driver (T = 0.1 s); ``reset()`` is called before each run."""
    failed = {}
    for name in SCENARIO_NAMES:
        if reset is not None:
            reset()
        _, s = run_scenario(f, name, driver=PAPER_DRIVER)
        failed[name] = scenario_failure(s)
    return failed


def _plateau_row(row: tuple) -> tuple:
    label, point = row
    fixed = nominal_failures(tuned_filter(*point))
    fa = fa_filter(*point)
    return label, point, fixed, nominal_failures(fa, fa.reset)


def plateau(workers: int = 2) -> list[dict]:
    """The plateau check (see the module docstring): one row per point and filter."""
    t0 = time.perf_counter()
    grid = plateau_grid(default_gains())
    print(f"plateau: steps of {PLATEAU_STEP:.0%} of each default value; nominal scenarios "
          f"({', '.join(SCENARIO_NAMES)}; CCW, driver T = 0.1 s)")
    print(f"{'neighbour':<24} {'filter':<15} {'verdict':<7} why")
    rows = []
    with ProcessPoolExecutor(workers) as pool:
        for label, point, *failed in pool.map(_plateau_row, grid):
            for kind, runs in zip(("fixed", "friction-aware"), failed):
                why = "; ".join(f"{n}: {w}" for n, w in runs.items() if w)
                rows.append({"neighbour": label, "point": point, "filter": kind,
                             "passed": not why, "why": runs})
                print(f"{label:<24} {kind:<15} {'pass' if not why else 'FAIL':<7} "
                      f"{why or '-'}", flush=True)
    for kind in ("fixed", "friction-aware"):
        ns = [r for r in rows if r["filter"] == kind and r["neighbour"] != "default"]
        bad = sum(not r["passed"] for r in ns)
        print(f"{kind}: {bad} of {len(ns)} neighbours fail; plateau target "
              f"{'met' if not bad else 'NOT met'}")
    print(f"{time.perf_counter() - t0:.0f} s")
    return rows


def scenario_failure(s: dict) -> str:
    """Why a scenario run fails the search's criterion ("" when it passes)."""
    if s["spun_out"]:
        return "spun"
    if s["h0"] < 0:  # starts outside the set (the transition): not spinning is what counts
        return ""
    if s["min_h"] < -H_TOL:
        return f"left the set (min h {s['min_h']:.2f})"
    if s["drift_held_s"] < 2.0:
        return f"no drift ({s['drift_held_s']:.1f} s held)"
    if s["max_V"] >= 10.5:
        return f"too fast ({s['max_V']:.1f} m/s)"
    return ""


def figure8_failure(s: dict) -> str:
    """Why a figure-8 run fails ("" when it passes): spin, left the MPREl, too few transitions."""
    if s["spun_out"]:
        return "spun"
    why = []
    if s["min_h"] < -H_TOL:
        why.append("left the set")
    if s["transitions"] != FIGURE8_TRANSITIONS:
        why.append(f"{s['transitions']} of {FIGURE8_TRANSITIONS} transitions")
    return ", ".join(why)


def evaluate(point: tuple[float, float, float, float]) -> tuple:
    """(point, {(scenario, T): why it failed, "" if it passed}, [figure-8 (why it failed,
    max |beta|, min h, transitions) per search seed] or None when the nominal runs failed)."""
    base = SafetyFilter.bounded()
    f = tuned_filter(*point)
    failed = {}
    for T in (0.1, 0.05, 0.2):
        for name in SCENARIO_NAMES:
            _, s = run_scenario(f, name, driver=TrackingDriver(T_steer=T, T_torque=T))
            failed[(name, T)] = scenario_failure(s)
        if T == 0.1 and any(failed[(n, 0.1)] for n in SCENARIO_NAMES):
            return point, failed, None
    figure8 = []
    for seed in SEARCH_SEEDS:
        filtered, _ = run_experiment(f, seed=seed)
        s = summarize(filtered, reference_h(base))
        figure8.append((figure8_failure(s), round(s["max_abs_beta"], 2), round(s["min_h"], 2),
                        s["transitions"]))
    return point, failed, figure8


def _figure8_text(run) -> str:
    why, beta, h, n = run
    tag = ("ok" if not why else "SPUN" if why == "spun" else "LEFT" if "left" in why
           else "FEW")
    return f"{tag}({beta},{h},{n})"


def search(workers: int = 2) -> None:
    """The grid search: one line per point (see the module docstring)."""
    points = list(itertools.product(*GRID.values()))
    print("alpha0 alpha1 w_tau d_margin | nominal (T=0.1) | scenarios passed over "
          "T=0.05/0.1/0.2 | figure-8 seeds 1-4 (max|beta|, min h, transitions): ok, "
          "SPUN (spun), LEFT (min h < -0.02), FEW (< 5 transitions) | why runs failed")
    with ProcessPoolExecutor(workers) as pool:
        for point, failed, figure8 in pool.map(evaluate, points):
            nominal = "FAIL" if figure8 is None else "pass"
            f8 = "-" if figure8 is None else " ".join(_figure8_text(r) for r in figure8)
            why = [f"{n}@T={T:g}: {w}" for (n, T), w in failed.items() if w]
            if figure8 is not None:
                why += [f"fig8 seed {seed}: {r[0]}" for seed, r in zip(SEARCH_SEEDS, figure8)
                        if r[0]]
            n_ok = sum(not w for w in failed.values())
            print(f"{point[0]:<6} {point[1]:<6} {point[2]:<7.0e} {point[3]:<8} | {nominal:<15} "
                  f"| {n_ok}/{len(failed)} | {f8} | {'; '.join(why) or '-'}", flush=True)


def _held_out_figure8(seed: int) -> dict:
    f = SafetyFilter.bounded()
    filtered, unfiltered = run_experiment(f, seed=seed)
    s = summarize(filtered, reference_h(f))
    return {"seed": seed, "why": figure8_failure(s), "spun": s["spun_out"],
            "max_abs_beta": s["max_abs_beta"], "min_h": s["min_h"],
            "min_h_own": s["min_h"] - f.d_margin, "min_filter_h": s["min_filter_h"],
            "transitions": s["transitions"],
            "replay_spun": summarize(unfiltered, reference_h(f))["spun_out"]}


def held_out(n_seeds: int = 50, episodes: int = 1000, workers: int = 2,
             first_seed: int = HELD_OUT_SEED, campaign_seed: int = HELD_OUT_SEED) -> dict:
    """Today's gains (the compiled default filter) on held-out data: the figure-8 on noise
    seeds first_seed.. (the search uses 1-4, the tests 1) and ``episodes`` campaign episodes of
    ``campaign_seed`` (``make campaign`` reports seed 20 000, the tests use seed 5). Prints the tables;
    returns their numbers."""
    f = SafetyFilter.bounded()
    g = f.gains
    print(f"held-out evaluation of {f.vehicle_file.name} as committed: alpha0 {g['alpha0']}, "
          f"alpha1 {g['alpha1']}, w_tau {g['w_tau']:g}, d_margin {f.d_margin}")
    t0 = time.perf_counter()
    seeds = list(range(first_seed, first_seed + n_seeds))
    with ProcessPoolExecutor(workers) as pool:
        rows = list(pool.map(_held_out_figure8, seeds))
    t_fig8 = time.perf_counter() - t0
    print(f"\nfigure-8 (mismatched car), noise seeds {seeds[0]}-{seeds[-1]}; min h on the true "
          f"state: MPREl (d = 1), own barrier (d - {f.d_margin}), and info.h (own, measured)")
    print(f"{'seed':>6} {'result':<22} {'spun':>5} {'max|b|':>7} {'min h':>7} {'own':>7} "
          f"{'info.h':>7} {'trans':>5} {'replay spun':>11}")
    for r in rows:
        print(f"{r['seed']:>6} {r['why'] or 'pass':<22} {('yes' if r['spun'] else 'no'):>5} "
              f"{r['max_abs_beta']:>7.2f} {r['min_h']:>7.3f} {r['min_h_own']:>7.3f} "
              f"{r['min_filter_h']:>7.3f} {r['transitions']:>5} "
              f"{('yes' if r['replay_spun'] else 'no'):>11}")
    n_pass = sum(not r["why"] for r in rows)
    n_spun = sum(r["spun"] for r in rows)
    lo, hi = wilson(n_pass, len(rows))
    slo, shi = wilson(n_spun, len(rows))
    print(f"passed {n_pass}/{len(rows)} (95 % Wilson {lo:.3f}-{hi:.3f}); spun {n_spun}/"
          f"{len(rows)} ({slo:.3f}-{shi:.3f}); min h over seeds "
          f"{min(r['min_h'] for r in rows):.3f} (own {min(r['min_h_own'] for r in rows):.3f}); "
          f"transitions {sorted({r['transitions'] for r in rows})}; "
          f"replay spun {sum(r['replay_spun'] for r in rows)}/{len(rows)}; "
          f"{t_fig8:.0f} s")
    t1 = time.perf_counter()
    results = run_campaign(episodes, campaign_seed, filters=("driver", "fixed"),
                           executor="process" if workers > 1 else "serial", workers=workers)
    t_campaign = time.perf_counter() - t1
    table = summary_table(results)
    n = table["episodes"]
    print(f"\ncampaign seed {campaign_seed}, {n} constant-friction episodes (each by the oracle, "
          f"with and without the filter; {table['oracle_saved']} oracle-saved):")
    for label, name in (("filtered", "fixed"), ("unfiltered", "driver")):
        c = table["filters"][name]["all"]
        lo, hi = c["wilson95"]
        print(f"  spun, {label:<10} {c['spun']:>5}/{n} = {c['rate']:.3f}  (95 % Wilson "
              f"{lo:.3f}-{hi:.3f})")
    print("  spun filtered by car mu / filter mu (oracle-saved): " + ", ".join(
        f"{label} {c['spun']}/{c['of']}"
        for label, c in table["filters"]["fixed"]["saved_by_mu_ratio"].items()))
    print(f"  {t_campaign:.0f} s; total wall time {time.perf_counter() - t0:.0f} s")
    return {"figure8": rows, "campaign": table}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m studies.gain_search", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--held-out", action="store_true",
                        help="evaluate the committed gains on held-out seeds instead of searching")
    parser.add_argument("--seeds", type=int, default=50,
                        help="held-out figure-8 noise seeds, from 10000 (default 50)")
    parser.add_argument("--episodes", type=int, default=1000,
                        help="held-out campaign episodes of campaign seed 10000 (default 1000)")
    parser.add_argument("--plateau", action="store_true",
                        help="run the default gains' 8 neighbours (steps of 25 %%) on the "
                             "nominal scenarios, fixed and friction-aware filters")
    args = parser.parse_args(argv)
    if args.plateau:
        plateau(args.workers)
    elif args.held_out:
        held_out(args.seeds, args.episodes, args.workers)
    else:
        search(args.workers)


if __name__ == "__main__":
    main()
