"""The headline table (the README's): for the driver alone and the paper, one-step and look-ahead
(fixed-friction and friction-aware) filters, the spins of a campaign's constant and drop sets
among the oracle-saved episodes, the drift time, what a driver feels (takeover, switches,
steering roughness; constant set) and the callgrind median of instructions per step on
``make bench``'s valid states.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from . import costs
from .bench import bench_states
from .bindings.filter import SafetyFilter

# (campaign filter name, the table's label, the C prefix whose step is counted)
ROWS = (
    ("driver", "driver alone", None),
    ("paper", "paper", "slipguard_paper_"),
    ("one-step", "one-step", "slipguard_bounded_"),
    ("fixed", "look-ahead, fixed friction `SafetyFilter()`", "slipguard_"),
    ("friction-aware", "look-ahead, friction-aware `FrictionAwareFilter()`", "slipguard_fa_"),
)
FILTERS = tuple(name for name, _, _ in ROWS)
COUNT_STATES = 2000  # make bench's valid states (bench_states, seed 7): the same medians


def instruction_medians(n_states: int = COUNT_STATES) -> dict[str, int | None]:
    """Median instructions per step of each row's build on ``n_states`` bench states; None for
    the driver, and for every build without valgrind."""
    X, U = bench_states(SafetyFilter(), n_states)
    medians: dict[str, int | None] = {}
    for name, _, prefix in ROWS:
        counted = None if prefix is None else costs.step_counts(prefix, X, U)
        medians[name] = None if counted is None else round(float(np.median(counted[0])))  # as make bench prints it
    return medians


def _spins(table: dict, name: str) -> str:
    saved = table["filters"][name]["saved"]
    return f"{saved['spun']}/{saved['of']} ({100 * saved['rate']:.1f} %)"


def from_summary(folder: Path) -> str:
    """The headline table of the campaign whose report is in ``folder`` (its
    campaign-summary.json, as ``campaign.run_sets`` writes it), instructions counted now."""
    tables = json.loads((folder / "campaign-summary.json").read_text())["tables"]
    return markdown(tables, instruction_medians())


def markdown(tables: dict[str, dict], instructions: dict[str, int | None]) -> str:
    """The headline table from a campaign's ``summary_table``s (sets 'constant' and 'drop') and
    ``instruction_medians``."""
    constant, drop = tables["constant"], tables["drop"]
    lines = ["| filter | spins, constant | spins, drop | drift s | takeover | switches /s | "
             "steering roughness | instructions |", "|---|---|---|---|---|---|---|---|"]
    for name, label, _ in ROWS:
        row = constant["filters"][name]
        iv = row.get("intervention") if name != "driver" else None
        feel = (f"{100 * iv['takeover']:.1f} % | {iv['switches_per_s']:.1f} | "
                f"{iv['steer_roughness']:.1f}×" if iv else "– | – | –")
        count = instructions.get(name)
        lines.append(f"| {label} | {_spins(constant, name)} | {_spins(drop, name)} | "
                     f"{row['unspun_drift_s']:.2f} | {feel} | "
                     f"{'–' if count is None else f'{count:,}'.replace(',', ' ')} |")
    return "\n".join(lines)
