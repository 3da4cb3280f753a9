"""The envelope file, ``generated/<name>.envelope.toml``: the ellipse (a, b, c, d = 1) that
codegen reads, with every input of its fit (``[inputs]``, checked by the readers), the
settings, the CasADi version, the nullcline check and the certificate that produced it.
Deterministic text, floats as repr."""
from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import asdict
from pathlib import Path

import casadi as ca

from ..vehicles.config import envelope_path_for, GENERATED_DIR
from ..vehicles.provenance import envelope_inputs
from .envelope_fit import EnvelopeResult
from .mpre import CurveSettings
from .mprel import FitSettings
from ..vehicles.paths import repo_relative
from ..vehicles.tomltext import toml_table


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
