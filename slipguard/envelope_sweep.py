"""Sweep tables of the envelope fit (the evidence for beta_max and the friction sweep in
docs/envelope.md): per fit, the seed check, the ellipse, which walls it touches and which of
the paper's states and the model's drift equilibria lie inside."""
from __future__ import annotations

import dataclasses

from .symbolic.envelope_fit import EnvelopeResult
from .symbolic.mprel import touching
from .symbolic.recoverability import RecoverySettings, check_recoverability, drift_equilibrium
from .vehicles.config import Ellipse

# The paper's scenario states (beta [rad], r [rad/s]), section IV-B: start points of its three
# simulations, and where its drift initiation settles.
PAPER_STATES = {
    "origin": (0.0, 0.0),
    "drift equilibrium": (-0.44, 0.44),
    "figure-8 transition": (-0.98, 0.15),
    "drift-initiation end": (-0.61, 0.96),
}


# Sideslips [rad] of the model's own drift equilibria checked against the ellipse (sweep tables)
DRIFT_BETAS = (-0.3, -0.44, -0.6, -0.75)


def _inside(e: Ellipse, point) -> str:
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
