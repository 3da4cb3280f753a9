"""The envelope fit of a vehicle file: MPRE, MPREl, certificate, written to its envelope file.

``python -m slipguard.envelope [VEHICLE ...]`` (``make envelope``) refits every vehicles/*.toml
into ``generated/<name>.envelope.toml``: the ellipse (a, b, c, d = 1) that ``make codegen``
reads, with the settings, the CasADi version, the nullcline check and the certificate that
produced it. ``slipguard envelope --out DIR`` (:func:`cli_envelope`) also draws the phase
portraits. Units: beta [rad], r [rad/s], area [rad^2/s].
"""
from __future__ import annotations

import argparse
import dataclasses
import tomllib
from dataclasses import asdict, dataclass
from pathlib import Path

import casadi as ca

from .config import (DEFAULT_VEHICLE, GENERATED_DIR, Ellipse,
                     VehicleConfig, envelope_inputs, envelope_path_for, load_vehicle,
                     vehicle_files)
from .symbolic.mpre import MPRE, CurveSettings, mpre_curves
from .symbolic.mprel import (Certificate, FitResult, FitSettings, FittedEllipse, certify,
                             fit_ellipse, touching)
from .tomlfile import repo_relative, toml_table

# The paper's scenario states (beta [rad], r [rad/s]), section IV-B: start points of its three
# simulations, and where its drift initiation settles.
PAPER_STATES = {
    "origin": (0.0, 0.0),
    "drift equilibrium": (-0.44, 0.44),
    "figure-8 transition": (-0.98, 0.15),
    "drift-initiation end": (-0.61, 0.96),
}

# load_vehicle needs some ellipse; the fit must not depend on the one it is about to replace
_ANY_ELLIPSE = Ellipse(1.0, 0.0, 1.0, 1.0, placeholder=True)


class EnvelopeError(RuntimeError):
    """The construction gave no certified ellipse (e.g. the curves enclose no region)."""

    def __init__(self, message: str, certificate: Certificate | None = None):
        super().__init__(message)
        self.certificate = certificate


@dataclass(frozen=True)
class EnvelopeResult:
    """Everything one envelope fit produced."""

    config: VehicleConfig
    mu: float  # friction used [-]
    beta_max: float  # [rad]
    curve_settings: CurveSettings
    fit_settings: FitSettings
    mpre: MPRE
    fit: FitResult
    certificate: Certificate

    @property
    def ellipse(self) -> FittedEllipse:
        """The MPREl, d = 1."""
        return self.fit.ellipse


def load_config(path: str | Path) -> VehicleConfig:
    """A vehicle file, read without its (possibly stale or missing) envelope file."""
    return load_vehicle(path, ellipse=_ANY_ELLIPSE)


def compute_envelope(config: VehicleConfig, curves: CurveSettings = CurveSettings(),
                     fit: FitSettings = FitSettings(), mu: float | None = None,
                     beta_max: float | None = None) -> EnvelopeResult:
    """MPRE curves, MPREl fit and certificate; ``mu``/``beta_max`` override the vehicle file."""
    envelope = config.envelope
    if beta_max is not None:
        envelope = dataclasses.replace(envelope, beta_max=beta_max)
    mu = config.vehicle.mu if mu is None else mu
    mpre = mpre_curves(config.vehicle, envelope, curves, mu)
    walls = mpre.walls(fit.line_spacing)
    result = fit_ellipse(walls, envelope.beta_max, fit)
    cert = certify(walls, result.ellipse, envelope.beta_max, fit.grid_spacing)
    if not cert.ok:
        why = "the curves enclose no region around the origin" if not cert.region_closed \
            else f"the MPREl failed its certificate: {cert}"
        raise EnvelopeError(f"{config.name} (mu={mu:g}, beta_max={envelope.beta_max:g}): {why}",
                            cert)
    return EnvelopeResult(config, mu, envelope.beta_max, curves, fit, mpre, result, cert)


def with_mu(config: VehicleConfig, mu: float) -> VehicleConfig:
    """The same vehicle file with another friction coefficient (the model, drift states too)."""
    return dataclasses.replace(config, vehicle=dataclasses.replace(config.vehicle, mu=mu))


def _table(name: str, values: dict) -> list[str]:
    return toml_table(f"[{name}]", values)


def render_envelope(res: EnvelopeResult) -> str:
    """The envelope file's text: deterministic, floats as repr."""
    e, cert, env = res.ellipse, res.certificate, res.config.envelope
    head = [f"# MPREl of {repo_relative(res.config.path)}, written by `make envelope` "
            f"(python -m slipguard.envelope) with CasADi {ca.__version__}.",
            "# Do not edit: `make codegen` reads [ellipse] after checking [inputs] (every input",
            "# value of the fit) against the vehicle file; the rest records how it was made.", ""]
    inputs = envelope_inputs(res.config.vehicle, dataclasses.replace(
        res.config.envelope, beta_max=res.beta_max))
    inputs["vehicle"]["mu"] = res.mu  # the fit's own friction (a sweep may override the file's)
    return "\n".join(head + _table("ellipse", {"a": e.a, "b": e.b, "c": e.c, "d": e.d})
                     + _table("source", {"vehicle_file": repo_relative(res.config.path),
                                         "casadi": ca.__version__, "mu": res.mu,
                                         "beta_max": res.beta_max, "v_ref": env.v_ref,
                                         "delta_max": env.delta_max})
                     + _table("inputs", {"fit_version": inputs["fit_version"]})
                     + _table("inputs.vehicle", inputs["vehicle"])
                     + _table("inputs.envelope", inputs["envelope"])
                     + _table("settings.curves", asdict(res.curve_settings))
                     + _table("settings.fit", asdict(res.fit_settings))
                     + _table("nullcline", asdict(res.mpre.check))
                     + _table("result", {"area": e.area, "beta_extent": e.beta_extent,
                                         "r_extent": e.r_extent,
                                         "region_area": cert.region_area,
                                         "start_areas": list(res.fit.start_areas),
                                         "fit_points": res.fit.n_points,
                                         "scale_loss": res.fit.scale_loss})
                     + _table("certificate", asdict(cert))).rstrip() + "\n"


def write_envelope(res: EnvelopeResult, out_dir: Path = GENERATED_DIR) -> Path:
    """Write ``<out_dir>/<name>.envelope.toml``; returns its path."""
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / envelope_path_for(res.config.name).name
    path.write_text(render_envelope(res))
    return path


def read_settings(path: Path) -> tuple[CurveSettings, FitSettings]:
    """The settings recorded in an envelope file (to recompute exactly that fit)."""
    with open(path, "rb") as fh:
        data = tomllib.load(fh)
    s = data["settings"]
    return CurveSettings(**s["curves"]), FitSettings(**s["fit"])


def summary(res: EnvelopeResult) -> str:
    """A few lines for the terminal."""
    e, c, n = res.ellipse, res.certificate, res.mpre.check
    return (f"{res.config.name}: a={e.a:.6g} b={e.b:.6g} c={e.c:.6g} d={e.d:.6g}  "
            f"area={e.area:.4g} rad^2/s  |beta|<={e.beta_extent:.3f} rad  "
            f"|r|<={e.r_extent:.3f} rad/s  (beta_max={res.beta_max}, mu={res.mu})\n"
            f"  seed r={n.r_seed:.4f} rad/s ({res.curve_settings.seed}; formula r={n.r_formula:.4f}"
            f" has beta_dot={n.beta_dot_formula:+.3g} rad/s)\n"
            f"  certificate: max h on {c.n_nodes} nodes (spacing <= {c.node_spacing:.2g}) "
            f"{c.max_h_nodes:.2g}, on segments {c.max_h_segments:.2g} (tol {c.tol:g}); "
            f"{c.grid_points_outside} of {c.grid_points_in_ellipse} ellipse grid points outside "
            f"the region (cell {c.grid_spacing:g})")


# Sideslips [rad] of the model's own drift equilibria checked against the ellipse (sweep tables)
DRIFT_BETAS = (-0.3, -0.44, -0.6, -0.75)


def _inside(e: FittedEllipse, point) -> str:
    h = float(e.h(*point))
    return f"{'in' if h > 0 else 'out'} ({h:+.2f})"


def touched(res: EnvelopeResult) -> str:
    """Which walls the ellipse touches (one side named: the region is point-symmetric)."""
    walls = res.mpre.walls(res.fit_settings.line_spacing)
    names = res.mpre.wall_names()
    hit = [names[i] for i in touching(walls, (res.ellipse.a, res.ellipse.b, res.ellipse.c))]
    return ", ".join(n for n in hit if "<" in n or "-beta_max" in n) or ", ".join(hit)


def sweep_row(res: EnvelopeResult, recover_spacing: float | None = None) -> dict[str, str]:
    """One row of a sweep table: seed check, ellipse, and which states lie inside."""
    from .recoverability import RecoverySettings, check_recoverability, drift_equilibrium

    e, n = res.ellipse, res.mpre.check
    row = {"beta_max": f"{res.beta_max:g}", "mu": f"{res.mu:g}",
           "r formula": f"{n.r_formula:.3f}", "beta_dot there": f"{n.beta_dot_formula:+.3f}",
           "r nullcline": f"{n.r_nullcline:.3f}",
           "a, b, c": f"{e.a:.3f}, {e.b:.3f}, {e.c:.3f}", "area": f"{e.area:.3f}",
           "|beta| ext": f"{e.beta_extent:.3f}", "|r| ext": f"{e.r_extent:.3f}",
           "touches": touched(res)}
    row.update({f"{k} {p}": _inside(e, p) for k, p in PAPER_STATES.items()})
    cfg = dataclasses.replace(res.config, ellipse=Ellipse(e.a, e.b, e.c, e.d))
    for beta in DRIFT_BETAS:
        eq = drift_equilibrium(cfg, beta)
        row[f"drift eq beta={beta:g}"] = f"r={eq.r:.3f}: {_inside(e, (beta, eq.r))}"
    if recover_spacing:
        rep = check_recoverability(cfg, RecoverySettings(spacing=recover_spacing))
        row["recovered"] = f"{rep.fraction_recovered:.0%} of {len(rep.starts)}"
    return row


def markdown_table(rows: list[dict[str, str]]) -> str:
    """Rows with the same keys as a markdown table."""
    keys = list(rows[0])
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(r[k] for k in keys) + " |" for r in rows]
    return "\n".join(lines)


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",")]


def _vehicles(args: argparse.Namespace) -> list[Path]:
    """``--vehicle FILE`` (one, as slipguard.cli has it) or a list, else the default vehicle."""
    many = getattr(args, "vehicles", None)
    one = getattr(args, "vehicle", None)
    return list(many) if many else [one] if one else [DEFAULT_VEHICLE]


def cli_envelope(args: argparse.Namespace) -> int:
    """``slipguard envelope [--vehicle FILE] --out DIR``: fit, draw and write into DIR, print.

    Writes ``<name>-phase-portrait.png`` and ``<name>.envelope.toml`` (for
    ``SafetyFilter.from_config(FILE, envelope_path=...)``); never touches generated/.
    """
    from .envelope_plot import plot_phase_portraits

    for path in _vehicles(args):
        res = compute_envelope(load_config(path))
        png = plot_phase_portraits(res, args.out / f"{res.config.name}-phase-portrait.png")
        toml = write_envelope(res, args.out)
        print(summary(res))
        print(f"  wrote {png} and {toml}")
    return 0


def main(argv: list[str] | None = None) -> None:
    """``python -m slipguard.envelope``: refit the committed envelope files (make envelope)."""
    parser = argparse.ArgumentParser(prog="python -m slipguard.envelope", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("vehicles", nargs="*", type=Path,
                        help="vehicle files (default: every vehicles/*.toml)")
    parser.add_argument("--out", type=Path, default=GENERATED_DIR, help="output folder")
    parser.add_argument("--sweep-beta-max", type=_floats, metavar="B1,B2,...",
                        help="print the beta_max evidence table instead of writing files")
    parser.add_argument("--sweep-mu", type=_floats, metavar="MU1,MU2,...",
                        help="print the friction sweep table instead of writing files")
    parser.add_argument("--recover-spacing", type=float, default=None,
                        help="add the recoverability check (this grid spacing) to sweep rows")
    args = parser.parse_args(argv)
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
        return
    for path in args.vehicles or vehicle_files():
        res = compute_envelope(load_config(path))
        written = write_envelope(res, args.out)
        print(summary(res))
        print(f"  wrote {repo_relative(written)}")


if __name__ == "__main__":
    main()
