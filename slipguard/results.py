"""The results table: printed, and written as CSV and JSON, beside the paper's numbers."""
from __future__ import annotations

import csv
import json
from pathlib import Path

# The paper's simulation results (section V-B): max torque reduction [N m] at beta [rad],
# steering augmentation [rad at the handwheel], mean solve time [us].
PAPER = {
    "initiation": {"torque_reduction": 678.0, "at_beta": -0.41, "steer": -11.4, "solve_us": 38.7},
    "equilibrium": {"torque_reduction": 272.6, "at_beta": -0.73, "steer": -10.3, "solve_us": 40.0},
    "transition": {"torque_reduction": 613.0, "at_beta": -0.38, "steer": -11.0, "solve_us": 39.8},
}

COLUMNS = ("run", "filter", "spun_out", "left_set", "min_h", "min_filter_h", "max_abs_beta",
           "max_V", "drift_held_s", "transitions", "max_torque_reduction_Nm",
           "torque_reduction_at_beta", "max_steer_augmentation_hw_rad",
           "steer_augmentation_at_beta", "mean_abs_steer_diff_hw_rad", "mean_abs_torque_diff_Nm",
           "mean_step_us", "max_step_us", "takeover", "takeover_switches", "switches_per_s",
           "steer_roughness", "torque_roughness", "angle_jitter_rad", "mean_correction",
           "final_state", "paper")


def _paper_text(run: str) -> str:
    for name, p in PAPER.items():
        if run.startswith(name):
            return (f"{p['torque_reduction']:.0f} N m @ beta {p['at_beta']}, {p['steer']} rad, "
                    f"{p['solve_us']} us")
    return ""


def rows_for(results: list[dict]) -> list[dict]:
    """Flat rows with the paper's numbers beside each scenario."""
    rows = []
    for r in results:
        row = {k: r.get(k) for k in COLUMNS if k not in ("paper",)}
        row["paper"] = _paper_text(r["run"]) if r.get("filter") != "none" else ""
        rows.append(row)
    return rows


def print_table(results: list[dict]) -> None:
    """A compact table on stdout."""
    head = (f"{'run':<22}{'filter':<10}{'spun':>5}{'min h':>8}{'max|b|':>8}{'maxV':>6}"
            f"{'drift s':>8}{'trans':>6}{'dTau max':>9}{'@beta':>7}{'dSteer hw':>10}"
            f"{'@beta':>7}"
            f"{'us/step':>8}{'takeover':>9}{'sw/s':>6}{'rough':>7}"
            f"  paper (dTau @beta, dSteer, us)")
    print(head)
    for r in rows_for(results):
        mean_us = r["mean_step_us"]
        us = f"{mean_us:.1f}" if mean_us == mean_us else "-"
        print(f"{r['run']:<22}{r['filter']:<10}{('yes' if r['spun_out'] else 'no'):>5}"
              f"{r['min_h']:>8.3f}{r['max_abs_beta']:>8.2f}{r['max_V']:>6.1f}"
              f"{r['drift_held_s']:>8.1f}{r['transitions']:>6}"
              f"{r['max_torque_reduction_Nm']:>9.0f}"
              f"{r['torque_reduction_at_beta']:>7.2f}{r['max_steer_augmentation_hw_rad']:>10.2f}"
              f"{r['steer_augmentation_at_beta']:>7.2f}{us:>8}"
              f"{_pct(r.get('takeover')):>9}{_num(r.get('switches_per_s')):>6}"
              f"{_num(r.get('steer_roughness')):>7}  {r['paper']}")


def _pct(v) -> str:
    return "-" if v is None or v != v else f"{100 * v:.1f}%"


def _num(v) -> str:
    return "-" if v is None or v != v else f"{v:.1f}"


def write(results: list[dict], out: Path, stem: str = "results") -> tuple[Path, Path]:
    """results.csv and results.json in out."""
    out.mkdir(parents=True, exist_ok=True)
    rows = rows_for(results)
    csv_path, json_path = out / f"{stem}.csv", out / f"{stem}.json"
    with open(csv_path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (json.dumps(v) if isinstance(v, list) else v)
                             for k, v in row.items()})
    json_path.write_text(json.dumps(results, indent=2) + "\n")
    return csv_path, json_path
