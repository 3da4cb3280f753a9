"""The command line and from_config on a new vehicle file, end to end in a temporary folder."""
from __future__ import annotations

import json
import re

import numpy as np
import pytest

import slipguard
from slipguard.cli import main
from slipguard.codegen.status import ACTIVE_RECOVERY
from slipguard.vehicles.config import REPO_ROOT

ROADSTER = REPO_ROOT / "tests" / "data" / "roadster.toml"


@pytest.mark.slow
def test_simulate_writes_figures_and_table(tmp_path, capsys):
    """The fixed-friction build (the look-ahead method) names the files and the table's filter
    column; the run's figures: its own barrier h_b as min_filter_h, the ellipse's h as min_h."""
    assert main(["simulate", "--scenario", "equilibrium", "--clockwise", "--filter", "fixed",
                 "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert re.search(r"^equilibrium-cw\s+look-ahead\s", out, re.M), out
    assert (tmp_path / "equilibrium-cw-look-ahead-phase.png").stat().st_size > 10_000
    assert (tmp_path / "equilibrium-cw-look-ahead-traces.png").stat().st_size > 10_000
    assert (tmp_path / "equilibrium-cw-look-ahead.csv").exists()
    [row] = json.loads((tmp_path / "equilibrium-cw-look-ahead.json").read_text())
    assert row["filter"] == "look-ahead" and row["run"] == "equilibrium-cw"  # exact: codegen-text
    assert not row["spun_out"] and np.isfinite([row["min_h"], row["min_filter_h"]]).all()
    # h_b <= min of h along the rollout, whose first point is the measured state: here the
    # true one (no sensor noise), and h there is the ellipse's h less d_margin
    assert row["min_filter_h"] <= row["min_h"] - slipguard.SafetyFilter().d_margin + 1e-9


@pytest.mark.slow
def test_simulate_runs_the_friction_aware_build_by_default(tmp_path, capsys):
    """Without --filter, simulate runs the friction-aware build (README, "Which filter when"),
    estimator reset for the run: the table's filter column and the files say so."""
    assert main(["simulate", "--scenario", "initiation", "--out", str(tmp_path)]) == 0
    assert re.search(r"^initiation-ccw\s+friction-aware\s", capsys.readouterr().out, re.M)
    [row] = json.loads((tmp_path / "initiation-ccw-friction-aware.json").read_text())
    assert not row["spun_out"] and row["min_h"] >= -0.02


@pytest.mark.slow
def test_replay_filters_a_logged_drive(tmp_path, capsys):
    """The commands CSV keeps C's active (0, 1, 2 = the backup's recovery); the summary line
    counts the ticks with the barrier active, recovery among them, each tick once."""
    log = REPO_ROOT / "examples" / "ecu" / "drive.csv"
    assert main(["replay", str(log), "--out", str(tmp_path)]) == 0
    out = np.loadtxt(tmp_path / "drive-filtered.csv", delimiter=",", skiprows=1)
    assert out.shape[1] == 8 and np.all(np.isfinite(out))
    assert (tmp_path / "drive-filtered.png").exists()
    active = out[:, 7]
    n_active, n_recovery = int((active != 0).sum()), int((active == ACTIVE_RECOVERY).sum())
    assert 0 < n_recovery < n_active < len(out)
    said = capsys.readouterr().out
    assert (f"{len(out)} ticks, barrier active on {n_active} (the recovery policy on "
            f"{n_recovery})") in said, said


def test_replay_rejects_a_bad_log(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("t,r,beta\n0,0,0\n")
    assert main(["replay", str(bad)]) == 2
    assert "missing columns" in capsys.readouterr().err


@pytest.mark.slow
def test_from_config_fits_and_builds_a_new_vehicle(tmp_path):
    """A vehicle file with no committed envelope: fitted, generated and compiled on demand."""
    f = slipguard.SafetyFilter.from_config(ROADSTER, cache=tmp_path)
    assert f.name == "roadster" and f.prefix != "slipguard_"
    assert not f.ellipse["placeholder"]
    u, info = f.step([0.1, -0.1, 8.0, 0.0, 100.0], [0.2, 100.0])
    assert info.ok and np.all(np.isfinite(u))
    again = slipguard.SafetyFilter.from_config(ROADSTER, cache=tmp_path)  # cached
    assert again.ellipse == f.ellipse  # exact: codegen-text


@pytest.mark.parametrize("which", ["default", "bounded"])
def test_replay_figure_says_what_it_shows(default_filter, which):
    """Each axis of the replay figure is labelled with what it plots (the time panel's left
    axis is the handwheel angle, not h; the colour bar is the filter's info.h and says which:
    h_b along the rollout for the look-ahead default, h for the one-step filter)."""
    import matplotlib.pyplot as plt

    from slipguard import plots
    from slipguard.replay import filter_log, read_log

    f = default_filter if which == "default" else slipguard.SafetyFilter.bounded()
    label = {"backup": plots.H_B_LABEL, "bounded": plots.H_LABEL}[f.variant]
    data = read_log(REPO_ROOT / "examples" / "ecu" / "drive.csv")[:400]
    fig = plots.replay_plot(data, filter_log(f, data), f)
    try:
        phase, steer, colorbar, torque = fig.axes  # subplots, colour bar, twin axis
        assert (phase.get_xlabel(), phase.get_ylabel()) == ("sideslip beta [rad]",
                                                            "yaw rate r [rad/s]")
        assert colorbar.get_xlabel() == label  # a horizontal bar below the phase plane
        assert "h" in colorbar.get_xlabel() and "d_margin" in colorbar.get_xlabel()
        assert ("h_b" in colorbar.get_xlabel()) == (f.variant == "backup")
        assert phase.get_title().endswith("h_b" if f.variant == "backup" else "h")
        assert steer.get_ylabel() == "steering [rad, handwheel]"
        assert steer.get_xlabel() == "time [s]"
        assert torque.get_ylabel() == "torque [N m]"
        assert torque.get_shared_x_axes().joined(torque, steer)
        assert "h" not in steer.get_ylabel().split()
    finally:
        plt.close(fig)
