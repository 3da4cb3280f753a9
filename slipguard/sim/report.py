"""Write the closed-loop results: the scenarios' and the experiment's figures, table and logs."""
from __future__ import annotations

from pathlib import Path

from .. import plots, results
from ..bindings.filter import method_of
from ..replay import write_log
from .experiment import run_experiment
from .metrics import summarize
from .runs import reference_h, run_scenarios


def experiment_report(f, out: Path, progress: bool = False,
                      plant: str = "single-track") -> list[dict]:
    """Run the figure-8 emulation and its replay on the ``plant`` kind of car; figures, logs
    and table into out."""
    out.mkdir(parents=True, exist_ok=True)
    filtered, unfiltered = run_experiment(f, progress=progress, plant=plant)
    ratio = f.vehicle["steering_ratio"]
    rows = []
    for log, name in ((filtered, method_of(f.variant)), (unfiltered, "none")):
        summary = summarize(log, reference_h(f), ratio)
        summary.update(run="figure8", filter=name)
        rows.append(summary)
    plots.phase_intervention(filtered, f.ellipse, ratio, "figure 8 (emulated): filter - driver",
                             out / "figure8-phase.png")
    plots.time_traces(filtered, ratio, "figure 8 (emulated): filter vs driver",
                      out / "figure8-traces.png", unfiltered=unfiltered)
    plots.phase_compare(filtered, unfiltered, f.ellipse,
                        "figure 8: with slipguard vs driver's asks replayed",
                        out / "figure8-compare.png")
    write_log(out / "figure8-drive.csv", filtered)
    results.print_table(rows)
    results.write(rows, out, stem="figure8")
    return rows


def full_report(f, out: Path, progress: bool = True) -> list[dict]:
    """Every scenario (both directions, with and without f) and the experiment."""
    rows = run_scenarios(f, out / "scenarios", progress=progress)
    results.print_table(rows)
    rows += experiment_report(f, out / "experiment", progress=progress)
    results.write(rows, out, stem="results")
    return rows
