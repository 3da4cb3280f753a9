"""``slipguard``: the command line, every command of the product.

    slipguard simulate --scenario NAME [--clockwise] [--no-filter] [--out DIR] [--vehicle FILE]
                       [--plant single-track|two-track]
    slipguard experiment [--out DIR] [--vehicle FILE] [--plant single-track|two-track]
    slipguard replay LOG.csv [--out DIR] [--vehicle FILE] [--filter fixed|friction-aware]
    slipguard envelope --out DIR [--vehicle FILE]
    slipguard fmu [--filter fixed|scheduled|friction-aware] [--vehicle FILE] [--out DIR]
    slipguard campaign [--set constant|drop|both] [--filters F,...] [--episodes N]
                       [--drop-episodes N] [--seed S] [--workers W] [--dask ADDRESS] [--out DIR]
                       [--vehicle FILE] [--plant single-track|two-track]
    slipguard codegen [VEHICLE ...] [--out DIR]                      (make codegen)
    slipguard fit-envelope [VEHICLE ...] [--out DIR] [--sweep-...]   (make envelope)
    slipguard fit-schedule [VEHICLE] [--out DIR] [--workers N]       (make schedule)
    slipguard recoverability [VEHICLE] [--envelope FILE] [--spacing S]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import campaign, fmu, headline, plots, results
from .bindings.filter import SafetyFilter
from .bindings.friction_aware import FrictionAwareFilter
from .codegen.status import ACTIVE_RECOVERY
from .codegen.generate import generate_all
from .envelope_plot import plot_phase_portraits
from .envelope_sweep import markdown_table, sweep_row
from .replay import filter_log, read_log, write_commands
from .sim.report import experiment_report
from .sim.runs import run_scenario
from .sim.plants import PLANT_KINDS
from .sim.scenarios import SCENARIO_NAMES
from .symbolic import envelope_file, schedule_file
from .symbolic.envelope_fit import EnvelopeError, compute_envelope, load_config, with_mu
from .symbolic.recoverability import RecoverySettings, check_recoverability, describe_report
from .symbolic.schedule_fit import compute_schedule
from .vehicles.paths import repo_relative
from .vehicles.config import (BOUNDED_VEHICLE, DEFAULT_VEHICLE, GENERATED_DIR, load_vehicle,
                              vehicle_files)


# --filter of simulate and experiment: the build of the vehicle file's method; the first is
# the default, the one the campaigns say to use (README, "Which filter when")
BUILDS = ("friction-aware", "fixed")


def _filter(vehicle: Path | None, build: str = "fixed"):
    """The ``build`` ('fixed' or 'friction-aware') of the vehicle file's filter: the committed
    one for the default vehicle file, else built through ``from_config``."""
    cls = FrictionAwareFilter if build == "friction-aware" else SafetyFilter
    if vehicle is None or vehicle.resolve() == DEFAULT_VEHICLE.resolve():
        return cls()
    return cls.from_config(vehicle)


def cmd_simulate(args) -> int:
    f = _filter(args.vehicle, args.filter)
    log, summary = run_scenario(f, args.scenario, args.clockwise, not args.no_filter,
                                plant=args.plant)
    results.print_table([summary])
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        label = f"{summary['run']}-{summary['filter']}"
        ratio = f.vehicle["steering_ratio"]
        plots.phase_intervention(log, f.ellipse, ratio, label, args.out / f"{label}-phase.png")
        plots.time_traces(log, ratio, label, args.out / f"{label}-traces.png")
        results.write([summary], args.out, stem=label)
        print(f"wrote {args.out}/{label}-*.png, .csv, .json")
    return 0


def cmd_experiment(args) -> int:
    experiment_report(_filter(args.vehicle, args.filter), args.out, progress=True,
                      plant=args.plant)
    return 0


def cmd_replay(args) -> int:
    f = _filter(args.vehicle, args.filter)
    data = read_log(args.log)
    commands = filter_log(f, data)
    out = args.out or args.log.parent
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{args.log.stem}-filtered.csv"
    write_commands(path, commands)
    plots.replay_figure(data, commands, f, out / f"{args.log.stem}-filtered.png")
    bad = int((commands[:, 5] != 0).sum())
    active = commands[:, 7]  # C's info.active: 0, 1, or ACTIVE_RECOVERY (look-ahead method)
    n_active = int((active != 0).sum())
    recovery = (f" (the recovery policy on {int((active == ACTIVE_RECOVERY).sum())})"
                if f.variant == "backup" else "")
    print(f"replay: {len(data)} ticks, barrier active on {n_active}{recovery}, "
          f"{bad} with a non-zero status; wrote {path} and {path.with_suffix('.png')}")
    return 0


def cmd_campaign(args) -> int:
    executor = args.dask or ("process" if args.workers > 1 else "serial")
    vehicle = str(args.vehicle) if args.vehicle else None
    filters = (args.filters.split(",") if args.filters else
               campaign.CAR_FILTERS if vehicle else campaign.available_filters())
    sets = campaign.SETS if args.set == "both" else (args.set,)
    text = campaign.run_sets(sets, {"constant": args.episodes, "drop": args.drop_episodes},
                             args.seed, filters, executor, args.workers, args.out, progress=True,
                             vehicle_file=vehicle, plant=args.plant, sensors=args.sensors)
    print(text)
    if (vehicle is None and args.plant == "single-track" and len(sets) == 2
            and args.sensors == "noisy"
            and set(headline.FILTERS) <= set(filters)):
        print("The headline table (README), instructions per step from callgrind on make "
              "bench's states:\n" + headline.from_summary(args.out))
    return 0


def _plant_option(parser) -> None:
    parser.add_argument("--plant", choices=PLANT_KINDS, default="single-track",
                        help="the simulated car: the filter's model perturbed (single-track) or "
                        "a four-wheel car with magic-formula tires, wheel spin, load transfer "
                        "and a rate-limited steering actuator (two-track; docs/plant.md)")


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",")]


def cmd_envelope(args) -> int:
    """Fit, draw and write into --out (never generated/): ``<name>-phase-portrait.png`` and
    ``<name>.envelope.toml``, for ``SafetyFilter.from_config(FILE, envelope_path=...)``."""
    for path in [args.vehicle or DEFAULT_VEHICLE]:
        res = compute_envelope(load_config(path))
        png = plot_phase_portraits(res, args.out / f"{res.config.name}-phase-portrait.png")
        toml = envelope_file.write_envelope(res, args.out)
        print(envelope_file.summary(res))
        print(f"  wrote {png} and {toml}")
    return 0


def cmd_fit_envelope(args) -> int:
    """Refit the envelope files of the vehicle files (default: every vehicles/*.toml) into --out
    (default generated/), or print the sweep tables instead."""
    if args.sweep_beta_max or args.sweep_mu:
        for path in args.vehicles or [DEFAULT_VEHICLE]:
            config = load_config(path)
            jobs = ([(config, b) for b in args.sweep_beta_max or []]
                    + [(with_mu(config, m), None) for m in args.sweep_mu or []])
            rows = []
            for cfg, beta_max in jobs:
                try:
                    rows.append(sweep_row(compute_envelope(cfg, beta_max=beta_max),
                                          args.recover_spacing))
                except EnvelopeError as exc:
                    print(f"  no ellipse: {exc}")
            print(f"{config.name}:")
            print(markdown_table(rows))
        return 0
    for path in args.vehicles or vehicle_files():
        res = compute_envelope(load_config(path))
        written = envelope_file.write_envelope(res, args.out)
        print(envelope_file.summary(res))
        print(f"  wrote {repo_relative(written)}")
    return 0


def cmd_fit_schedule(args) -> int:
    """Refit the safe set scheduled on speed and friction into --out (default generated/)."""
    data = compute_schedule(args.vehicle, workers=args.workers)
    path = schedule_file.write_schedule(data, args.out)
    print(schedule_file.summary(data))
    print(f"  wrote {repo_relative(path)}")
    return 0


def cmd_codegen(args) -> int:
    """Regenerate the C filters of the vehicle files (default: every vehicles/*.toml, and then
    the simulated car too) into --out (default generated/)."""

    for what, paths in generate_all(args.vehicles or vehicle_files(), args.out,
                                     plant=not args.vehicles):
        print(f"codegen: {what} -> {', '.join(p.name for p in paths)}")
    return 0


def cmd_fmu(args) -> int:
    """The filter as an FMI 2.0 co-simulation FMU (slipguard.fmu)."""
    try:
        path = fmu.build_fmu(args.filter, args.vehicle, args.out)
    except fmu.FmuError as exc:
        print(f"slipguard fmu: {exc}", file=sys.stderr)
        return 2
    print(f"fmu: {args.filter} filter -> {path}")
    return 0


def cmd_recoverability(args) -> int:
    """Full countersteer from a grid of states inside the ellipse: bounded and recovered."""
    config = load_vehicle(args.vehicle, args.envelope)
    for constant in (True, False):
        settings = RecoverySettings(spacing=args.spacing, constant_speed=constant)
        print(describe_report(check_recoverability(config, settings), config.name))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="slipguard", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    sim = sub.add_parser("simulate", help="run one of the paper's scenarios")
    sim.add_argument("--scenario", required=True, choices=SCENARIO_NAMES)
    sim.add_argument("--clockwise", action="store_true", help="the mirrored run")
    sim.add_argument("--no-filter", action="store_true", help="the driver alone")
    sim.add_argument("--out", type=Path, help="folder for figures and the table")
    sim.add_argument("--filter", choices=BUILDS, default=BUILDS[0],
                     help="which build of the vehicle file's filter (default: %(default)s)")
    _plant_option(sim)
    sim.set_defaults(run=cmd_simulate)
    exp = sub.add_parser("experiment", help="the figure-8 emulation and its post-hoc replay")
    exp.add_argument("--out", type=Path, default=Path("out/experiment"))
    exp.add_argument("--filter", choices=BUILDS, default=BUILDS[0],
                     help="which build of the vehicle file's filter (default: %(default)s)")
    _plant_option(exp)
    exp.set_defaults(run=cmd_experiment)
    rep = sub.add_parser("replay", help="filter a logged drive (columns: see slipguard.replay)")
    rep.add_argument("log", type=Path)
    rep.add_argument("--out", type=Path)
    rep.add_argument("--filter", choices=BUILDS, default="fixed",
                     help="which build of the vehicle file's filter (default: %(default)s, "
                     "stateless; friction-aware: stepped row by row from a reset, one tick per "
                     "row, as examples/ecu's ecu_loop_fa)")
    rep.set_defaults(run=cmd_replay)
    camp = sub.add_parser("campaign", help="robustness campaign under plant mismatch")
    camp.add_argument("--episodes", type=int, default=1000)
    camp.add_argument("--seed", type=int, default=0, help="below 10000: tuning; make "
                      f"campaign reports seed {campaign.HELD_OUT_SEED}")
    camp.add_argument("--workers", type=int, default=2, help="processes (1: serial)")
    camp.add_argument("--dask", metavar="ADDRESS", help="run on this Dask scheduler instead")
    camp.add_argument("--set", choices=("constant", "drop", "both"), default="both",
                      help="constant friction, the friction-drop set, or both")
    camp.add_argument("--drop-episodes", type=int, default=500,
                      help="episodes of the drop set (--episodes: of the constant set)")
    camp.add_argument("--filters", help="comma list of driver, paper, one-step, fixed, "
                      "fixed-switch, friction-aware, friction-aware-switch, fixed:D_MARGIN, "
                      "blend:START:END, stages:N[:EPS_DELTA[:EPS_R[:EPS_TAU[:SIGN_POWER]]]], "
                      "horizon:T:N[:METHOD] (a T s look-ahead in N stages of rk4 or rk3), "
                      "friction-aware-stages:..., friction-aware-horizon:T:N[:METHOD], torque:SHARE, friction-aware-torque:SHARE, "
                      "friction-aware-hold:R[:W], smoothed:TAU:BASE, sched-true, sched-MU, and "
                      "one-step- before sched-true, sched-MU or friction-aware "
                      "(default: campaign.available_filters())")
    camp.add_argument("--out", type=Path, default=Path("out/campaign"))
    camp.add_argument("--vehicle", type=Path, help="another car's vehicle file (e.g. "
                      "vehicles/cars/bmw-320i.toml): its filters, the asks scaled to it; "
                      "filters: " + ", ".join(campaign.CAR_FILTERS) + " (the default list), "
                      "friction-aware-hold:R[:W], horizon:T:N[:METHOD], "
                      "friction-aware-horizon:T:N[:METHOD]")
    _plant_option(camp)
    camp.add_argument("--sensors", choices=campaign.SENSORS, default="noisy",
                      help="what the filters measure: the episode's noise, bias and latency "
                      "(noisy), or the same episodes' true state (clean)")
    camp.set_defaults(run=cmd_campaign)
    env = sub.add_parser("envelope", help="MPRE and MPREl figure and ellipse of a vehicle")
    env.add_argument("--out", type=Path, default=Path("out/envelope"))
    env.set_defaults(run=cmd_envelope)
    fmu_ = sub.add_parser("fmu", help="the filter as an FMI 2.0 co-simulation FMU (make fmu)")
    fmu_.add_argument("--filter", choices=list(fmu.KINDS), default="friction-aware",
                      help="the vehicle file's fixed, scheduled or friction-aware build "
                      "(default: %(default)s) "
                      "(--vehicle vehicles/marty-bounded.toml: the one-step ECBF filter's)")
    fmu_.add_argument("--out", type=Path, default=Path("out/fmu"))
    fmu_.set_defaults(run=cmd_fmu)
    for p in (sim, exp, rep, env, fmu_):
        p.add_argument("--vehicle", type=Path, help="vehicle file (default: vehicles/marty.toml)")
    _derived_data_commands(sub)
    return parser


def _derived_data_commands(sub) -> None:
    """The commands behind make codegen, make envelope and make schedule."""
    gen = sub.add_parser("codegen", help="regenerate the C filters (make codegen)")
    gen.add_argument("vehicles", nargs="*", type=Path,
                     help="vehicle files (default: every vehicles/*.toml and the simulated car)")
    gen.add_argument("--out", type=Path, default=GENERATED_DIR, help="output folder")
    gen.set_defaults(run=cmd_codegen)
    fit = sub.add_parser("fit-envelope", help="refit the envelope files (make envelope)")
    fit.add_argument("vehicles", nargs="*", type=Path,
                     help="vehicle files (default: every vehicles/*.toml)")
    fit.add_argument("--out", type=Path, default=GENERATED_DIR, help="output folder")
    fit.add_argument("--sweep-beta-max", type=_floats, metavar="B1,B2,...",
                     help="print the beta_max evidence table instead of writing files")
    fit.add_argument("--sweep-mu", type=_floats, metavar="MU1,MU2,...",
                     help="print the friction sweep table instead of writing files")
    fit.add_argument("--recover-spacing", type=float, default=None,
                     help="add the recoverability check (this grid spacing) to sweep rows")
    fit.set_defaults(run=cmd_fit_envelope)
    sched = sub.add_parser("fit-schedule", help="refit the scheduled safe set (make schedule)")
    # the scheduled ellipse is the one-step filter's (the look-ahead default schedules none)
    sched.add_argument("vehicle", nargs="?", type=Path, default=BOUNDED_VEHICLE)
    sched.add_argument("--out", type=Path, default=GENERATED_DIR, help="output folder")
    sched.add_argument("--workers", type=int, default=None, help="processes (default 2)")
    sched.set_defaults(run=cmd_fit_schedule)
    rec = sub.add_parser("recoverability", help="full countersteer from inside the ellipse")
    rec.add_argument("vehicle", nargs="?", type=Path, default=DEFAULT_VEHICLE)
    rec.add_argument("--envelope", type=Path, default=None,
                     help="envelope file (default: generated/<name>.envelope.toml)")
    rec.add_argument("--spacing", type=float, default=RecoverySettings.spacing)
    rec.set_defaults(run=cmd_recoverability)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except (ValueError, FileNotFoundError) as exc:  # VehicleFileError (stale data too) is one
        print(f"slipguard: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
