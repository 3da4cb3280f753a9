"""Phase portraits like the paper's Fig. 3: the flow at delta = -+delta_max with MPRE and MPREl.

Two panels, (a) delta = -delta_max and (b) delta = +delta_max, at tau = 0 and V = v_ref: the
(beta, r) flow of the CasADi model as streamlines, the MPRE curves (forward purple, backward
black, as in the paper), the lines beta = +-beta_max that close them, the MPREl (red) and the
paper's scenario states. Drawn with matplotlib's Agg backend into a PNG.
"""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .envelope_sweep import PAPER_STATES  # noqa: E402
from .symbolic.envelope_fit import EnvelopeResult  # noqa: E402
from .symbolic.mpre import phase_function  # noqa: E402

_COLOURS = {"forward": "tab:purple", "backward": "black"}


def _flow(res: EnvelopeResult, delta: float, B: np.ndarray, R: np.ndarray):
    """(beta_dot, r_dot) on a grid [rad/s, rad/s^2]."""
    phase = phase_function(res.config.vehicle, res.config.envelope.v_ref, res.mu)
    z = np.vstack([R.ravel(), B.ravel()])
    out = np.array(phase.map(z.shape[1])(z, delta))
    return out[1].reshape(B.shape), out[0].reshape(B.shape)


def plot_phase_portraits(res: EnvelopeResult, path: Path) -> Path:
    """Draw both panels into ``path`` (PNG); returns the path."""
    env, e = res.config.envelope, res.ellipse
    bm = res.beta_max
    b_lim = max(1.3 * bm, 1.1, 1.1 * e.beta_extent)
    r_lim = max(1.5, 1.3 * e.r_extent)
    B, R = np.meshgrid(np.linspace(-b_lim, b_lim, 61), np.linspace(-r_lim, r_lim, 61))
    edge_beta, edge_r = e.boundary()
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.4), sharey=True)
    for ax, side, label in zip(axes, (-1, 1), ("(a) negative steering", "(b) positive steering")):
        dB, dR = _flow(res, side * env.delta_max, B, R)
        ax.streamplot(B, R, dB, dR, color="0.75", density=1.4, linewidth=0.7, arrowsize=0.8)
        for (s, direction), pts in res.mpre.curves.items():
            style = "-" if s == side else ":"  # this panel's curves solid, the mirror's dotted
            ax.plot(pts[:, 0], pts[:, 1], style, color=_COLOURS[direction], lw=1.8 if s == side
                    else 1.0, label=f"MPRE {direction}" if s == side else None)
        seed = res.mpre.seed(side)
        ax.plot(*seed, "o", color="tab:purple", ms=6, label="nullcline seed")
        for s in (-1, 1):
            ax.axvline(s * bm, color="tab:blue", ls="--", lw=0.8)
        ax.plot(edge_beta, edge_r, color="tab:red", lw=2.2, label="MPREl")
        for name, (beta, r) in PAPER_STATES.items():
            ax.plot(beta, r, "*", ms=9, color="tab:orange")
            ax.annotate(name, (beta, r), textcoords="offset points", xytext=(4, 4), fontsize=7)
        ax.set(xlim=(-b_lim, b_lim), ylim=(-r_lim, r_lim), xlabel="sideslip beta [rad]",
               title=f"{label}: delta = {side * env.delta_max:+.2f} rad, tau = 0, "
                     f"V = {env.v_ref:g} m/s")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("yaw rate r [rad/s]")
    axes[0].legend(loc="lower left", fontsize=8)
    fig.suptitle(f"{res.config.name}: MPREl a={e.a:.4g}, b={e.b:.4g}, c={e.c:.4g}, d={e.d:g}; "
                 f"beta_max={bm:g} rad, mu={res.mu:g}; area {e.area:.3g} rad^2/s", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
