"""The schedule file, ``generated/<name>.schedule.toml``: its deterministic text, writing it,
reading it (refused when its recorded inputs are not the vehicle file's) and a summary."""
from __future__ import annotations

import tomllib
from pathlib import Path

from ..vehicles.config import BOUNDED_VEHICLE, GENERATED_DIR, VehicleConfig, VehicleFileError
from ..vehicles.provenance import check_inputs, schedule_inputs
from .schedule_form import CERTIFIED, Schedule
from ..vehicles.tomltext import toml_table


def render_schedule(data: Schedule) -> str:
    """The schedule file's text: deterministic, floats as repr."""
    src = data["source"]
    lines = [f"# MPREl scheduled on speed and friction for {src['vehicle_file']}, written by "
             f"`make schedule` (python -m slipguard.schedule) with CasADi {src['casadi']}.",
             "# Do not edit. [range] + [fit] define (a, b, c, d)(V, mu) (slipguard/schedule.py,"
             " docs/schedule.md);",
             "# [[point]] is the grid of MPREl fits, [[check]] the off-grid points the shrink d"
             " covers;",
             "# [inputs] every input value it was computed from (a changed one is refused).",
             ""]
    lines += toml_table("[range]", data["range"]) + toml_table("[fit]", data["fit"])
    lines += toml_table("[accuracy]", data["accuracy"]) + toml_table("[source]", data["source"])
    inputs = data["inputs"]  # what load_schedule(path, config) compares with the vehicle file
    lines += toml_table("[inputs]", {"fit_version": inputs["fit_version"]})
    for k in ("vehicle", "envelope"):
        lines += toml_table(f"[inputs.{k}]", inputs[k])
    for k in ("grid", "curves", "fit"):
        lines += toml_table(f"[settings.{k}]", data["settings"][k])
    for q in data["point"]:
        lines += toml_table("[[point]]", q)
    for q in data["check"]:
        lines += toml_table("[[check]]", q)
    return "\n".join(lines).rstrip() + "\n"


def schedule_path_for(name: str, out_dir: Path = GENERATED_DIR) -> Path:
    """generated/<name>.schedule.toml."""
    return Path(out_dir) / f"{name}.schedule.toml"


def write_schedule(data: Schedule, out_dir: Path = GENERATED_DIR, name: str | None = None) -> Path:
    """Write the schedule file; returns its path."""
    name = name or Path(data["source"]["vehicle_file"]).stem
    path = schedule_path_for(name, out_dir)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(render_schedule(data))
    return path


def load_schedule(path: str | Path | None = None, config: VehicleConfig | None = None) -> Schedule:
    """Read a schedule file (default: the committed one of the one-step filter's vehicle file,
    vehicles/marty-bounded.toml: the look-ahead default schedules no ellipse). With ``config``,
    refuse (StaleDerivedDataError) a file whose recorded inputs are not that vehicle file's."""
    path = Path(path) if path else schedule_path_for(BOUNDED_VEHICLE.stem)
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise VehicleFileError(f"{path}: schedule file not found (make schedule writes it)") \
            from None
    if config is not None:
        check_inputs(path, data, schedule_inputs(config.vehicle, config.envelope), config.path,
                     f"make schedule (or slipguard fit-schedule {config.path})")
    return data


def summary(data: Schedule) -> str:
    """A few lines for the terminal."""
    acc, rng = data["accuracy"], data["range"]
    pts = data["point"]
    lines = [f"{data['source']['vehicle_file']}: V {rng['v_lo']}..{rng['v_hi']} m/s, "
             f"mu {rng['mu_lo']}..{rng['mu_hi']}, V held above sqrt(mu {rng['rho_star']} L g/"
             f"delta_max); degree {data['fit']['degree']}, d = {data['fit']['d']:.6g}",
             f"  {acc['certified_points']} certified grid points "
             f"(certificates {'ok' if acc['certificates_ok'] else 'FAILED'}), "
             f"{acc['degenerate_points']} degenerate (recovered >= "
             f"{acc['degenerate_min_recovered']:.1%})",
             f"  fit vs grid: max rel err a {acc['max_rel_err_a']:.3g}, "
             f"b {acc['max_rel_err_b']:.3g}, c {acc['max_rel_err_c']:.3g}; "
             f"area loss max {acc['max_area_loss']:.3g}, mean "
             f"{acc['mean_area_loss']:.3g}; wall scale grid {acc['min_scale_grid']:.4f}.."
             f"{acc['max_scale_grid']:.4f}, checks >= {acc['min_scale_checks']:.4f}"]
    speeds = sorted({q["V"] for q in pts})
    mus = sorted({q["mu"] for q in pts})
    lines.append("  status (C certified, D degenerate):  mu " + " ".join(f"{m:4g}" for m in mus))
    for V in speeds:
        row = {q["mu"]: q for q in pts if q["V"] == V}
        lines.append(f"    V = {V:4g}: " + " ".join(
            f"{'C' if row[m]['status'] == CERTIFIED else 'D':>4}" for m in mus))
    return "\n".join(lines)
