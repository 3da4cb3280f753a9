"""Figures a driver would look at: request against command, the paper's, the one-step and the
default filters side by side, on one figure-8 lap and one campaign episode (``make demo``)."""
from __future__ import annotations

from pathlib import Path

from . import plots
from .bindings.filter import SafetyFilter
from .bindings.library import committed
from .campaign import HELD_OUT_SEED, PAPER_PREFIX, episode_log
from .sim.experiment import run_experiment


def intervention_report(out: Path, figure8_seed: int = 10_000, episode=(HELD_OUT_SEED, 0)) -> None:
    """What a driver feels, side by side for the paper's, the one-step and the default
    filters: one figure-8 lap (the first 20 s of the emulation, noise seed ``figure8_seed``) and
    one campaign episode ((seed, index) of the constant set), request against command with the
    blend factor shaded: ``out/intervention-figure8.png``, ``out/intervention-episode.png``."""
    out.mkdir(parents=True, exist_ok=True)
    named = {"paper": SafetyFilter(committed(PAPER_PREFIX)),
             "one-step": SafetyFilter.bounded(), "default (look-ahead)": SafetyFilter()}
    ratio = named["default (look-ahead)"].vehicle["steering_ratio"]
    laps = {name: run_experiment(f, seed=figure8_seed)[0] for name, f in named.items()}
    plots.intervention_side_by_side(laps, ratio, f"figure 8 (noise seed {figure8_seed}): "
                                    "request vs command", out / "intervention-figure8.png",
                                    window=(0.0, 20.0))
    campaign_names = {"paper": "paper", "one-step": "one-step", "default (look-ahead)": "fixed"}
    runs = {name: episode_log(key, *episode) for name, key in campaign_names.items()}
    plots.intervention_side_by_side(runs, ratio, f"campaign episode {episode[1]} of seed "
                                    f"{episode[0]}: request vs command",
                                    out / "intervention-episode.png")
