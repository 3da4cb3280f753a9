"""Robustness campaign: many random episodes under plant mismatch, filtered and unfiltered.

Each episode (reproducible from (seed, index) alone) draws a start inside the safe set, an
aggressive random driver (a few held asks of handwheel and torque), and a car that differs from
the filter's model: friction x U(0.8, 1.2), mass and yaw inertia x U(0.9, 1.1), cornering
stiffnesses x U(0.8, 1.2) each, CG height U(0, 0.5) m for load transfer, actuator lags
U(0, 60) ms steering and U(0, 40) ms torque, and sensor noise (``SensorNoise`` x U(0.5, 1.5)),
at 200 Hz. It runs once with the filter and once without, same car, same noise.

Episodes run serially, on a ``concurrent.futures`` process pool, or on a Dask cluster
(``dask.distributed``) by address: the same (seed, index) gives the same numbers everywhere.
"""
from __future__ import annotations

import csv
import json
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from .bindings.filter import SafetyFilter
from .sim.driver import TrackingDriver, phased_ask
from .sim.loop import SensorNoise, simulate
from .sim.metrics import summarize
from .sim.plant import Plant
from .sim.runs import reference_h
from .symbolic.plant import PlantParams
from .vehicles.config import Ellipse, envelope_path_for, load_vehicle, write_vehicle_variant

EPISODE_SECONDS = 8.0
DRIVER = TrackingDriver(T_steer=0.1, T_torque=0.1)

_FILTERS: dict = {}  # per process: vehicle file -> SafetyFilter (cffi objects do not pickle)


def campaign_filter(vehicle_file: str | None):
    if vehicle_file not in _FILTERS:
        _FILTERS[vehicle_file] = (SafetyFilter() if vehicle_file is None
                                  else SafetyFilter.from_config(
                                      vehicle_file, envelope_path=envelope_path_for("marty")))
    return _FILTERS[vehicle_file]


def margin_variant(d_margin: float, folder: Path) -> str:
    """A copy of the default vehicle file with another d_margin (same ellipse), for comparing
    margins; returns its path. Build it once (``campaign_filter``) before starting workers."""
    tag = f"m{int(round(d_margin * 100)):03d}"
    path = write_vehicle_variant(folder / f"marty-{tag}.toml", f"slipguard_{tag}_",
                                 d_margin=d_margin)
    return str(path)


@dataclass(frozen=True)
class Episode:
    """One random episode."""

    index: int
    x0: tuple[float, ...]
    phases: tuple[tuple[float, float, float], ...]  # (seconds, handwheel rad, torque N m)
    plant: PlantParams
    noise: SensorNoise


def draw_episode(f, seed: int, index: int) -> Episode:
    """Episode ``index`` of campaign ``seed`` for filter f (its ellipse, vehicle, ranges)."""
    rng = np.random.default_rng([seed, index])
    e, v = Ellipse(*(f.ellipse[k] for k in "abcd")), f.vehicle
    while True:  # a start inside the set, with a little room
        beta, r = rng.uniform(-0.9, 0.9), rng.uniform(-1.0, 1.0)
        if e.h(beta, r) >= 0.05 * e.d:
            break
    x0 = (r, beta, rng.uniform(6.0, 8.0), rng.uniform(-0.3, 0.3), rng.uniform(0.0, 500.0))
    n_phases = int(rng.integers(3, 6))
    phases = tuple((float(rng.uniform(1.5, 4.0)), float(rng.uniform(-3.0, 3.0)),
                    float(rng.uniform(500.0, 900.0))) for _ in range(n_phases))
    mass = rng.uniform(0.9, 1.1)
    plant = PlantParams(mu=v["mu"] * rng.uniform(0.8, 1.2), mass_scale=mass, Iz_scale=mass,
                        Cf_scale=rng.uniform(0.8, 1.2), Cr_scale=rng.uniform(0.8, 1.2),
                        h_cg=rng.uniform(0.0, 0.5), T_delta=rng.uniform(0.0, 0.06),
                        T_tau=rng.uniform(0.0, 0.04), delta_max=f.envelope["delta_max"])
    noise = SensorNoise(tuple(s * rng.uniform(0.5, 1.5) for s in SensorNoise().std))
    return Episode(index, x0, phases, plant, noise)


def run_episode(seed: int, index: int, vehicle_file: str | None = None) -> dict:
    """Run episode (seed, index) with and without the filter; a flat dict of results."""
    f = campaign_filter(vehicle_file)
    ep = draw_episode(f, seed, index)
    vehicle = load_vehicle(f.vehicle_file).vehicle
    plant = Plant(vehicle, ep.plant)
    out = {"index": index, "mu": ep.plant.mu, "T_delta": ep.plant.T_delta}
    for tag, filt in (("filtered", f), ("unfiltered", None)):
        log = simulate(np.array(ep.x0), phased_ask(ep.phases)[0], DRIVER, plant, filt,
                       EPISODE_SECONDS, ep.noise, seed=seed * 1_000_003 + index,
                       actuator_state="command")
        s = summarize(log, reference_h(f), vehicle.steering_ratio)
        out[f"{tag}_spun"] = s["spun_out"]
        out[f"{tag}_min_h"] = s["min_h"]
        out[f"{tag}_max_abs_beta"] = s["max_abs_beta"]
        if filt is not None:
            used = log.slack > 1e-12
            out["slack_used_fraction"] = float(np.mean(used))
            out["max_slack"] = float(np.max(log.slack))
    return out


def run_campaign(n: int, seed: int = 0, vehicle_file: str | None = None,
                 executor: str = "serial", workers: int = 2, progress: bool = False) -> list[dict]:
    """n episodes; executor 'serial', 'process', or a Dask scheduler address."""
    indices = list(range(n))
    if executor == "serial":
        results = [run_episode(seed, i, vehicle_file)
                   for i in tqdm(indices, desc="campaign", disable=not progress)]
    elif executor == "process":
        with ProcessPoolExecutor(max_workers=workers) as pool:
            jobs = pool.map(run_episode, [seed] * n, indices, [vehicle_file] * n, chunksize=8)
            results = list(tqdm(jobs, total=n, desc="campaign", disable=not progress))
    else:
        # Dask is an optional extra (pip install .[campaign]): only a --dask run needs it
        from distributed import Client, as_completed

        with Client(executor) as client:
            futures = client.map(run_episode, [seed] * n, indices, [vehicle_file] * n,
                                 pure=False)
            for _ in tqdm(as_completed(futures), total=n, desc="campaign", disable=not progress):
                pass
            results = client.gather(futures)
    return sorted(results, key=lambda r: r["index"])


# the car's mu against the filter's 0.3 (cars are drawn in 0.24..0.36): label, [lo, hi)
CAR_MU_BINS = (("below 0.27", 0.0, 0.27), ("0.27-0.30", 0.27, 0.30), ("0.30 and up", 0.30, 10.0))


def summary_table(results: list[dict]) -> dict:
    """Spin-out rates, the distribution of min h, and how the slack was used."""
    n = len(results)
    spun_f = sum(r["filtered_spun"] for r in results)
    spun_u = sum(r["unfiltered_spun"] for r in results)
    min_h = np.array([r["filtered_min_h"] for r in results])
    slack_frac = np.array([r["slack_used_fraction"] for r in results])
    return {
        "episodes": n,
        "spun_filtered": spun_f, "spun_unfiltered": spun_u,
        "spin_rate_filtered": spun_f / n, "spin_rate_unfiltered": spun_u / n,
        "min_h_quantiles": {q: float(np.quantile(min_h, q)) for q in (0.01, 0.05, 0.5)},
        "min_h_below_tolerance": int(np.sum(min_h < -0.02)),
        "episodes_using_slack": int(np.sum(slack_frac > 0)),
        "mean_slack_step_fraction": float(slack_frac.mean()),
        "max_slack": float(max(r["max_slack"] for r in results)),
        "median_max_slack": float(np.median([r["max_slack"] for r in results])),
        # spin-outs by how much grip the car has against the filter's model (mu = 0.3)
        "spun_filtered_by_car_mu": {
            label: [int(sum(r["filtered_spun"] for r in sel)), len(sel)]
            for label, lo, hi in CAR_MU_BINS
            for sel in [[r for r in results if lo <= r["mu"] < hi]]},
    }


def write_report(results: list[dict], out: Path, label: str) -> dict:
    """Table (JSON, CSV) and a min-h histogram for one campaign."""
    # matplotlib only to draw the report: campaign workers never import it
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # after the backend is chosen

    out.mkdir(parents=True, exist_ok=True)
    table = summary_table(results)
    (out / f"{label}.json").write_text(json.dumps({"summary": table, "episodes": results},
                                                  indent=1) + "\n")
    with open(out / f"{label}.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(results[0]))
        writer.writeheader()
        writer.writerows(results)
    fig, ax = plt.subplots(figsize=(7, 4), constrained_layout=True)
    bins = np.linspace(-3.5, 1.0, 60)
    ax.hist([r["unfiltered_min_h"] for r in results], bins=bins, alpha=0.6,
            label=f"no filter ({table['spun_unfiltered']} spun)", color="tab:green")
    ax.hist([r["filtered_min_h"] for r in results], bins=bins, alpha=0.6,
            label=f"slipguard ({table['spun_filtered']} spun)", color="tab:blue")
    ax.axvline(-0.02, color="k", lw=0.8, ls="--")
    ax.set_xlabel("min h over the episode")
    ax.set_ylabel("episodes")
    ax.set_title(f"{label}: {table['episodes']} episodes under model mismatch")
    ax.legend()
    fig.savefig(out / f"{label}-min-h.png", dpi=110)
    plt.close(fig)
    return table
