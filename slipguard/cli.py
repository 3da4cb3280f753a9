"""``slipguard``: the command line. Subcommands: simulate, experiment, replay, envelope,
campaign.

    slipguard simulate --scenario NAME [--clockwise] [--no-filter] [--out DIR] [--vehicle FILE]
    slipguard experiment [--out DIR] [--vehicle FILE]
    slipguard replay LOG.csv [--out DIR] [--vehicle FILE]
    slipguard envelope --out DIR [--vehicle FILE]
    slipguard campaign [--episodes N] [--seed S] [--workers W] [--dask ADDRESS] [--out DIR]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .sim.scenarios import SCENARIO_NAMES


def _filter(vehicle: Path | None):
    from .bindings.filter import SafetyFilter
    from .config import DEFAULT_VEHICLE

    if vehicle is None or vehicle.resolve() == DEFAULT_VEHICLE.resolve():
        return SafetyFilter()
    return SafetyFilter.from_config(vehicle)


def cmd_simulate(args) -> int:
    from . import plots, results
    from .sim.runs import run_scenario

    f = _filter(args.vehicle)
    log, summary = run_scenario(f, args.scenario, args.clockwise, not args.no_filter)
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
    from .sim.report import experiment_report

    experiment_report(_filter(args.vehicle), args.out, progress=True)
    return 0


def cmd_replay(args) -> int:
    from . import plots
    from .replay import filter_log, read_log, write_commands

    f = _filter(args.vehicle)
    data = read_log(args.log)
    commands = filter_log(f, data)
    out = args.out or args.log.parent
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{args.log.stem}-filtered.csv"
    write_commands(path, commands)
    plots.replay_figure(data, commands, f, out / f"{args.log.stem}-filtered.png")
    bad = int((commands[:, 5] != 0).sum())
    print(f"replay: {len(data)} ticks, barrier active on {int(commands[:, 7].sum())}, "
          f"{bad} with a non-zero status; wrote {path} and {path.with_suffix('.png')}")
    return 0


def cmd_campaign(args) -> int:
    import json

    from .campaign import _filter, margin_variant, run_campaign, write_report

    executor = args.dask or ("process" if args.workers > 1 else "serial")
    tables = {}
    for margin in args.margins:
        vehicle = None if margin is None else margin_variant(margin, args.out / "vehicles")
        f = _filter(vehicle)  # build (and cache) before the workers start
        label = f"campaign-d_margin-{f.d_margin:g}"
        print(f"{label}: {args.episodes} episodes, seed {args.seed}, on {executor}")
        results = run_campaign(args.episodes, args.seed, vehicle, executor, args.workers,
                               progress=True)
        tables[label] = write_report(results, args.out, label)
        print(json.dumps(tables[label], indent=1))
    (args.out / "campaign-summary.json").write_text(json.dumps(tables, indent=1) + "\n")
    return 0


def cmd_envelope(args) -> int:
    from .envelope import cli_envelope

    return cli_envelope(args)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="slipguard", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    sim = sub.add_parser("simulate", help="run one of the paper's scenarios")
    sim.add_argument("--scenario", required=True, choices=SCENARIO_NAMES)
    sim.add_argument("--clockwise", action="store_true", help="the mirrored run")
    sim.add_argument("--no-filter", action="store_true", help="the driver alone")
    sim.add_argument("--out", type=Path, help="folder for figures and the table")
    sim.set_defaults(run=cmd_simulate)
    exp = sub.add_parser("experiment", help="the figure-8 emulation and its post-hoc replay")
    exp.add_argument("--out", type=Path, default=Path("out/experiment"))
    exp.set_defaults(run=cmd_experiment)
    rep = sub.add_parser("replay", help="filter a logged drive (columns: see slipguard.replay)")
    rep.add_argument("log", type=Path)
    rep.add_argument("--out", type=Path)
    rep.set_defaults(run=cmd_replay)
    camp = sub.add_parser("campaign", help="robustness campaign under plant mismatch")
    camp.add_argument("--episodes", type=int, default=1000)
    camp.add_argument("--seed", type=int, default=0)
    camp.add_argument("--workers", type=int, default=2, help="processes (1: serial)")
    camp.add_argument("--dask", metavar="ADDRESS", help="run on this Dask scheduler instead")
    camp.add_argument("--margins", type=lambda s: [None if v == "default" else float(v)
                                                   for v in s.split(",")],
                      default=[0.0, None, 0.5, 0.65],
                      help="d_margin values to compare ('default' = the vehicle file's)")
    camp.add_argument("--out", type=Path, default=Path("out/campaign"))
    camp.set_defaults(run=cmd_campaign, vehicle=None)
    env = sub.add_parser("envelope", help="MPRE and MPREl figure and ellipse of a vehicle")
    env.add_argument("--out", type=Path, default=Path("out/envelope"))
    env.set_defaults(run=cmd_envelope)
    for p in (sim, exp, rep, env):
        p.add_argument("--vehicle", type=Path, help="vehicle file (default: vehicles/marty.toml)")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except (ValueError, FileNotFoundError) as exc:
        print(f"slipguard: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
