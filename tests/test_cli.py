"""The command line and from_config on a new vehicle file, end to end in a temporary folder."""
from __future__ import annotations

import numpy as np

import slipguard
from slipguard.cli import main
from slipguard.vehicles.config import REPO_ROOT

ROADSTER = REPO_ROOT / "tests" / "data" / "roadster.toml"


def test_simulate_writes_figures_and_table(tmp_path, capsys):
    assert main(["simulate", "--scenario", "equilibrium", "--clockwise", "--out",
                 str(tmp_path)]) == 0
    assert "equilibrium-cw" in capsys.readouterr().out
    assert (tmp_path / "equilibrium-cw-bounded-phase.png").stat().st_size > 10_000
    assert (tmp_path / "equilibrium-cw-bounded.json").exists()


def test_replay_filters_a_logged_drive(tmp_path, capsys):
    log = REPO_ROOT / "examples" / "ecu" / "drive.csv"
    assert main(["replay", str(log), "--out", str(tmp_path)]) == 0
    out = np.loadtxt(tmp_path / "drive-filtered.csv", delimiter=",", skiprows=1)
    assert out.shape[1] == 8 and np.all(np.isfinite(out))
    assert (tmp_path / "drive-filtered.png").exists()


def test_replay_rejects_a_bad_log(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,r,beta\n0,0,0\n")
    assert main(["replay", str(bad)]) == 2
    assert "missing columns" in capsys.readouterr().err


def test_from_config_fits_and_builds_a_new_vehicle(tmp_path):
    """A vehicle file with no committed envelope: fitted, generated and compiled on demand."""
    f = slipguard.SafetyFilter.from_config(ROADSTER, cache=tmp_path)
    assert f.name == "roadster" and f.prefix != "slipguard_"
    assert not f.ellipse["placeholder"]
    u, info = f.step([0.1, -0.1, 8.0, 0.0, 100.0], [0.2, 100.0])
    assert info.ok and np.all(np.isfinite(u))
    again = slipguard.SafetyFilter.from_config(ROADSTER, cache=tmp_path)  # cached
    assert again.ellipse == f.ellipse  # exact: codegen-text


def test_replay_figure_says_what_it_shows(default_filter):
    """Each axis of the replay figure is labelled with what it plots (the time panel's left
    axis is the handwheel angle, not h; the colour bar is h and says so)."""
    import matplotlib.pyplot as plt

    from slipguard import plots
    from slipguard.replay import filter_log, read_log

    data = read_log(REPO_ROOT / "examples" / "ecu" / "drive.csv")[:400]
    fig = plots.replay_plot(data, filter_log(default_filter, data), default_filter)
    try:
        phase, steer, colorbar, torque = fig.axes  # subplots, colour bar, twin axis
        assert (phase.get_xlabel(), phase.get_ylabel()) == ("sideslip beta [rad]",
                                                            "yaw rate r [rad/s]")
        assert colorbar.get_xlabel() == plots.H_LABEL  # a horizontal bar below the phase plane
        assert "h" in colorbar.get_xlabel() and "d_margin" in colorbar.get_xlabel()
        assert steer.get_ylabel() == "steering [rad, handwheel]"
        assert steer.get_xlabel() == "time [s]"
        assert torque.get_ylabel() == "torque [N m]"
        assert torque.get_shared_x_axes().joined(torque, steer)
        assert "h" not in steer.get_ylabel().split()
    finally:
        plt.close(fig)
