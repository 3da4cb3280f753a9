"""Figures of the paper's kinds, as PNG: phase planes coloured by the intervention (Fig. 6/7),
time traces filter vs driver (Fig. 8), filtered vs unfiltered trajectories (Fig. 9)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .sim.loop import Log  # noqa: E402
from .vehicles.config import Ellipse  # noqa: E402


def _draw_ellipse(ax, ellipse, d=None, label="MPREl (h = 0)", **kw):
    e = Ellipse(*(ellipse[k] for k in "abcd"))
    beta, r = e.boundary(400, d_margin=0.0 if d is None else e.d - d)
    kw.setdefault("color", "tab:red")
    ax.plot(beta, r, lw=1.5, label=label, **kw)


def phase_intervention(log: Log, ellipse, steering_ratio: float, title: str, path: Path):
    """Two panels: (beta, r) coloured by the steering and by the torque difference."""
    d_steer = (log.cmd[:, 0] - log.driver_cmd[:, 0]) * steering_ratio
    d_torque = log.cmd[:, 1] - log.driver_cmd[:, 1]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), constrained_layout=True)
    for ax, values, label in ((axes[0], d_steer, "steering: filter - driver [rad, handwheel]"),
                              (axes[1], d_torque, "torque: filter - driver [N m]")):
        lim = max(1e-9, float(np.max(np.abs(values))))
        sc = ax.scatter(log.x[:, 1], log.x[:, 0], c=values, cmap="coolwarm", vmin=-lim,
                        vmax=lim, s=6)
        _draw_ellipse(ax, ellipse)
        ax.plot(log.x[0, 1], log.x[0, 0], "k^", label="start")
        ax.set_xlabel("sideslip beta [rad]")
        ax.set_ylabel("yaw rate r [rad/s]")
        ax.grid(alpha=0.3)
        fig.colorbar(sc, ax=ax, label=label)
        ax.legend(loc="lower left", fontsize=8)
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def time_traces(log: Log, steering_ratio: float, title: str, path: Path,
                unfiltered: Log | None = None):
    """beta, handwheel steering and torque over time: filter (blue) vs driver (green)."""
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True, constrained_layout=True)
    axes[0].plot(log.t, log.x[:, 1], color="tab:blue", label="filtered car")
    if unfiltered is not None:
        axes[0].plot(unfiltered.t, unfiltered.x[:, 1], color="tab:green",
                     label="driver's inputs, no filter")
    axes[0].set_ylabel("beta [rad]")
    axes[1].plot(log.t, log.cmd[:, 0] * steering_ratio, color="tab:blue", label="filter")
    axes[1].plot(log.t, log.driver_cmd[:, 0] * steering_ratio, color="tab:green",
                 label="driver")
    axes[1].plot(log.t, log.ask[:, 0], color="tab:green", lw=0.6, ls=":", label="driver's ask")
    axes[1].set_ylabel("steering [rad, handwheel]")
    axes[2].plot(log.t, log.cmd[:, 1], color="tab:blue", label="filter")
    axes[2].plot(log.t, log.driver_cmd[:, 1], color="tab:green", label="driver")
    axes[2].plot(log.t, log.ask[:, 1], color="tab:green", lw=0.6, ls=":", label="driver's ask")
    axes[2].set_ylabel("torque [N m]")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def phase_compare(filtered: Log, unfiltered: Log, ellipse, title: str, path: Path):
    """Filtered (blue) and unfiltered (green) trajectories in the phase plane (Fig. 9)."""
    phase_overlay({"with slipguard": filtered, "driver's inputs, no filter": unfiltered},
                  ellipse, title, path, colors=("tab:blue", "tab:green"))


H_LABEL = "filter's barrier h = (d - d_margin) - (a beta^2 + b beta r + c r^2) [-]"
# the look-ahead method's info.h: the soft-min of that h along the rollout of its recovery policy
H_B_LABEL = ("filter's barrier h_b [-]: the soft-min along the recovery rollout of\n"
             "h = (d - d_margin) - (a beta^2 + b beta r + c r^2)")


def h_label(f) -> str:
    """What filter f reports as h (info.h): h_b for the look-ahead filter, else h."""
    return H_B_LABEL if f.variant == "backup" else H_LABEL
STEER_LABEL = "steering [rad, handwheel]"
TORQUE_LABEL = "torque [N m]"


def replay_plot(data: np.ndarray, commands: np.ndarray, f):
    """The replay figure (see ``replay_figure``), returned open: a Figure whose axes are the
    phase plane, the steering axis (left) and the torque axis (twin, right) of the time panel,
    and the colour bar of h."""
    t, r, beta = data[:, 0], data[:, 1], data[:, 2]
    dt = f.dt
    ratio = f.vehicle["steering_ratio"]
    delta_des = data[:, 4] + data[:, 6] * dt
    tau_des = data[:, 5] + data[:, 7] * dt
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.2), constrained_layout=True)
    backup = f.variant == "backup"
    sc = axes[0].scatter(beta, r, c=commands[:, 6], cmap="viridis", s=5)
    _draw_ellipse(axes[0], f.ellipse, label=f"MPREl (d = {f.ellipse['d']:g})")
    if f.d_margin > 0:
        inner = f.ellipse["d"] - f.d_margin
        what = "the rollout's bound" if backup else "filter's set"
        _draw_ellipse(axes[0], f.ellipse, d=inner, ls="--",
                      label=f"{what} (h = 0, d - d_margin = {inner:g})")
    axes[0].legend(loc="lower left", fontsize=7)
    axes[0].set_xlabel("sideslip beta [rad]")
    axes[0].set_ylabel("yaw rate r [rad/s]")
    axes[0].set_title(f"logged states, coloured by the filter's {'h_b' if backup else 'h'}")
    # below the phase plane, so its label cannot be read as the time panel's axis
    fig.colorbar(sc, ax=axes[0], location="bottom", shrink=0.8, label=h_label(f))
    axes[1].plot(t, delta_des * ratio, color="tab:green", label="logged steering request")
    axes[1].plot(t, commands[:, 3] * ratio, color="tab:blue", label="slipguard steering")
    axes[1].set_ylabel(STEER_LABEL)
    ax2 = axes[1].twinx()
    ax2.plot(t, tau_des, color="tab:olive", lw=0.8, label="logged torque request")
    ax2.plot(t, commands[:, 4], color="tab:purple", lw=0.8, label="slipguard torque")
    ax2.set_ylabel(TORQUE_LABEL)
    axes[1].set_xlabel("time [s]")
    axes[1].set_title("commands: logged request vs slipguard")
    axes[1].legend(loc="upper left", fontsize=7)
    ax2.legend(loc="upper right", fontsize=7)
    for ax in axes:
        ax.grid(alpha=0.3)
    return fig


def replay_figure(data: np.ndarray, commands: np.ndarray, f, path: Path):
    """A replayed log: phase plane coloured by the filter's h (h_b for the look-ahead method;
    colour bar below it), and the
    logged vs filtered steering (left axis, handwheel rad) and torque (right axis, N m) over
    time."""
    fig = replay_plot(data, commands, f)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def phase_overlay(logs: dict, ellipse, title: str, path: Path,
                  colors=("tab:blue", "tab:orange", "tab:green", "tab:purple")):
    """Several runs (name -> Log) in one phase plane, with the reference ellipse; a cross
    marks where a run spun out."""
    fig, ax = plt.subplots(figsize=(6.5, 5), constrained_layout=True)
    for (name, log), color in zip(logs.items(), colors):
        ax.plot(log.x[:, 1], log.x[:, 0], color=color, lw=1, label=name)
        if log.stopped:
            ax.plot(log.x[-1, 1], log.x[-1, 0], "x", color=color, ms=10,
                    label=f"{name}: spun out")
    _draw_ellipse(ax, ellipse)
    ax.set_xlabel("sideslip beta [rad]")
    ax.set_ylabel("yaw rate r [rad/s]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def mu_estimate(t: np.ndarray, trace: np.ndarray, mu_true: np.ndarray, title: str, path: Path):
    """The friction estimator over a run: mu_hat with its +- sigma band, the mu the filter used
    and the true mu (top); whether the step was excited (bottom). ``trace`` has the rows of
    ``sim.friction_aware.Recorder``: mu_hat, sigma, mu_used, excited, est_status."""
    mu_hat, sigma, mu_used, excited = trace[:, 0], trace[:, 1], trace[:, 2], trace[:, 3]
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True, constrained_layout=True,
                             gridspec_kw={"height_ratios": (4, 1)})
    axes[0].fill_between(t, mu_hat - sigma, mu_hat + sigma, color="tab:blue", alpha=0.25,
                         label="mu_hat +- sigma_hat")
    axes[0].plot(t, mu_hat, color="tab:blue", lw=1.2, label="mu_hat")
    axes[0].plot(t, mu_used, color="tab:orange", lw=1, ls="--", label="mu_used (filtered at)")
    axes[0].plot(t, mu_true, color="k", lw=1.5, label="true mu")
    axes[0].set_ylim(0.0, max(1.0, float(np.max(mu_true)) + 0.2))
    axes[0].set_ylabel("friction mu [-]")
    axes[0].legend(loc="upper right", fontsize=8)
    axes[1].step(t, excited, where="post", color="tab:green")
    axes[1].set_ylabel("excited")
    axes[1].set_yticks([0, 1])
    axes[1].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def intervention_side_by_side(logs: dict, steering_ratio: float, title: str, path: Path,
                              window: tuple[float, float] | None = None):
    """What a driver feels, one column per filter (``logs``: name -> Log of the same run):
    the driver's request (``driver_cmd``: the driver model's own command, as if nothing stood
    between driver and car) against the commanded road-wheel angle at the handwheel, and the
    torque request against the command,
    with the blend factor toward the recovery policy shaded (grey, darker = closer to u_b;
    full grey where the output is the policy). ``window``: (t0, t1) [s] to show."""
    fig, axes = plt.subplots(2, len(logs), figsize=(4.2 * len(logs), 5.6), sharex=True,
                             sharey="row", constrained_layout=True, squeeze=False)
    for col, (name, log) in enumerate(logs.items()):
        t = log.t
        keep = slice(None) if window is None else (t >= window[0]) & (t <= window[1])
        for row, (k, scale, unit) in enumerate(((0, steering_ratio, "handwheel [rad]"),
                                                (1, 1.0, "torque [N m]"))):
            ax = axes[row, col]
            lo = min(np.min(log.driver_cmd[keep, k]), np.min(log.cmd[keep, k])) * scale
            hi = max(np.max(log.driver_cmd[keep, k]), np.max(log.cmd[keep, k])) * scale
            ax.fill_between(t[keep], lo, lo + (hi - lo) * log.blend[keep], color="0.6",
                            alpha=0.5, lw=0, step="post", label="blend toward u_b")
            ax.plot(t[keep], log.driver_cmd[keep, k] * scale, color="tab:green", lw=0.8,
                    label="driver's request")
            ax.plot(t[keep], log.cmd[keep, k] * scale, color="tab:blue", lw=0.8,
                    label="command")
            ax.grid(alpha=0.3)
            if col == 0:
                ax.set_ylabel(unit)
            if row == 0:
                ax.set_title(name, fontsize=10)
            if row == 1:
                ax.set_xlabel("time [s]")
        axes[0, col].legend(loc="upper right", fontsize=7)
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)
