"""The two-track simulated car: its generated C against its CasADi source, its tires' peaks,
its linear-range yaw gain against the single-track model's, its drift equilibrium, its step
against a ten times finer one, the state it carries between steps, and its vehicle-file
section."""
from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from slipguard.codegen.plant import PLANT_DT
from slipguard.sim.drift_driver import DriftDriver
from slipguard.sim.driver import PAPER_DRIVER
from slipguard.sim.loop import simulate
from slipguard.sim.plant import Plant
from slipguard.sim.two_track import TwoTrackPlant
from slipguard.symbolic.plant import PlantParams
from slipguard.symbolic.two_track import (NX_TWO_TRACK, TWO_TRACK_PARAMS, TWO_TRACK_SUBSTEPS,
                                          tire_forces, two_track_commands_function,
                                          two_track_start_function, two_track_substep_function)
from slipguard.vehicles.config import DEFAULT_VEHICLE, REPO_ROOT, load_vehicle
from slipguard.vehicles.errors import VehicleFileError
from slipguard.vehicles.two_track import CAR_PARAMS, load_two_track

CARS = (DEFAULT_VEHICLE, REPO_ROOT / "vehicles/cars/bmw-320i.toml",
        REPO_ROOT / "vehicles/cars/ford-escort.toml")


def _car(path):
    config = load_vehicle(path, ellipse=load_vehicle(DEFAULT_VEHICLE).ellipse)
    return config.vehicle, load_two_track(path), config.envelope.delta_max


@lru_cache(maxsize=None)
def _period_function(substeps: int) -> ca.Function:
    """One control period from the CasADi functions, ``substeps`` RK4 steps, as one Function
    (composed symbolically, so a fine step costs one call, not hundreds)."""
    X = ca.SX.sym("X", NX_TWO_TRACK)
    cmd = ca.SX.sym("cmd", 2)
    p = ca.SX.sym("p", len(TWO_TRACK_PARAMS))
    clipped, rate = two_track_commands_function(PLANT_DT)(X, cmd, p)
    sub = two_track_substep_function(PLANT_DT / substeps)
    Y = X
    for _ in range(substeps):
        Y = sub(Y, clipped, rate, p)
    return ca.Function("period", [X, cmd, p], [Y])


def _casadi_period(X, cmd, p, substeps=TWO_TRACK_SUBSTEPS):
    return np.asarray(_period_function(substeps)(X, cmd, p)).ravel()


def _random_full_states(rng, vehicle, n):
    """Full states across the range a campaign visits and past it: sideslip to 1.3 rad, yaw
    rates to 2 rad/s, wheels spinning up to 3x or locked to 0.2x their ground speed, lagged
    accelerations that lift an inner wheel (the saturated and floored branches)."""
    rows = []
    for _ in range(n):
        V = rng.uniform(2.0, 15.0)
        x5 = [rng.uniform(-2, 2), rng.uniform(-1.3, 1.3), V, rng.uniform(-0.71, 0.71),
              rng.uniform(0, 1000)]
        wheels = V / vehicle.rw * rng.uniform(0.2, 3.0, 4)
        rows.append(np.r_[x5, wheels, rng.uniform(-6, 6), rng.uniform(-15, 15)])
    return rows


@pytest.mark.parametrize("path", CARS, ids=lambda p: Path(p).stem)
def test_c_step_matches_casadi(path):
    """The generated C's period and start against the CasADi functions they come from, over
    random states, commands and cars (friction, scales, CG height, lags): 1e-9 relative."""
    vehicle, car, delta_max = _car(path)
    rng = np.random.default_rng(7)
    start = two_track_start_function()
    worst = 0.0
    for X in _random_full_states(rng, vehicle, 40):
        params = PlantParams(mu=vehicle.mu * rng.uniform(0.5, 1.5),
                             mass_scale=rng.uniform(0.9, 1.1), Cf_scale=rng.uniform(0.8, 1.2),
                             h_cg=rng.uniform(0, 0.6), T_delta=rng.choice([0.0, 0.03]),
                             T_tau=rng.choice([0.0, 0.02]), delta_max=delta_max)
        plant = TwoTrackPlant(vehicle, params, car)
        cmd = np.array([rng.uniform(-1, 1), rng.uniform(-100, 1200)])  # past both ranges
        p = np.asarray(plant._p)
        want = _casadi_period(X, cmd, p)
        got = plant.step_full(X, cmd)
        worst = max(worst, float(np.max(np.abs(got - want) / (1.0 + np.abs(want)))))
        fresh = np.asarray(start(X[:5], p)).ravel()
        assert np.allclose(plant.start(X[:5]), fresh, rtol=1e-12, atol=1e-12)
    assert worst < 1e-9, worst


@pytest.mark.parametrize("path", CARS, ids=lambda p: Path(p).stem)
def test_each_tire_curve_peaks_at_the_roads_friction(path):
    """Pure lateral and pure longitudinal slip: the largest force over slip is mu Fz, for any
    road friction and load (the tire's D = mu Fz; its combined slip stays near that circle)."""
    vehicle, car, _ = _car(path)
    v_long, v_lat, rim, Fz, k_y = (ca.SX.sym(n) for n in ("v", "w", "rim", "Fz", "k"))
    P = {name: ca.SX.sym(name) for name in ("mu", "k_x", "C_x", "E_x", "C_y", "E_y")}
    forces = ca.Function("tire", [v_long, v_lat, rim, Fz, k_y] + list(P.values()),
                         list(tire_forces(v_long, v_lat, rim, Fz, k_y, P)))
    k_f = vehicle.Cf / vehicle.Fz_f
    slips = np.linspace(0.0, 1.5, 30001)
    for mu, load in ((vehicle.mu, 3000.0), (0.3, 5200.0), (1.1, 1500.0)):
        shape = (mu, car.k_x, car.C_x, car.E_x, car.C_y, car.E_y)
        V = 10.0
        lateral = np.array(forces(V, V * slips, V, load, k_f, *shape)[1]).ravel()
        longitudinal = np.array(forces(V, 0.0, V * (1 + slips), load, k_f, *shape)[0]).ravel()
        for curve in (-lateral, longitudinal):
            peak = float(np.max(curve))
            assert math.isclose(peak, mu * load, rel_tol=1e-6), (mu, load, peak)
        combined = math.hypot(*(float(f) for f in forces(V, V * 0.15, V * 1.1, load, k_f,
                                                           *shape)))
        assert combined <= 1.1 * mu * load


@pytest.mark.parametrize("path,speed", [(DEFAULT_VEHICLE, 7.0), (DEFAULT_VEHICLE, 12.0),
                                        (CARS[1], 15.0), (CARS[2], 15.0)],
                         ids=["marty-7", "marty-12", "bmw-15", "ford-15"])
def test_linear_yaw_gain_matches_the_single_track_model(path, speed):
    """A small step steer (0.01 rad) coasting (no torque, so the differential is open), held
    3 s: the two-track car's yaw rate within 5 % of the single-track model's (static loads)."""
    vehicle, car, delta_max = _car(path)
    params = PlantParams(mu=vehicle.mu, delta_max=delta_max, h_cg=car.h_cg)
    x = {kind: np.array([0.0, 0.0, speed, 0.01, 0.0]) for kind in ("st", "tt")}
    plants = {"st": Plant(vehicle, PlantParams(mu=vehicle.mu, delta_max=delta_max)),
              "tt": TwoTrackPlant(vehicle, params, car)}
    for _ in range(600):
        for kind in x:
            x[kind] = plants[kind].step(x[kind], [0.01, 0.0])
    gain = {kind: x[kind][0] / 0.01 for kind in x}
    assert abs(x["tt"][2] - x["st"][2]) < 0.02 * speed  # the same speed, near enough
    assert abs(gain["tt"] / gain["st"] - 1.0) < 0.05, gain


# (car, the drift driver's sideslip target [rad], speed [m/s]): MARTY at 8 m/s; the BMW, a
# dry-road car that understeers, at 12 m/s (at 6-10 m/s this driver does not settle it: its
# drift there wanders or flips; the Escort settles at 12 m/s and beta -0.3 too)
DRIFTS = [(DEFAULT_VEHICLE, -0.44, 8.0), (CARS[1], -0.35, 12.0)]


@pytest.mark.parametrize("path, beta, speed", DRIFTS, ids=["marty", "bmw"])
def test_drift_driver_reaches_a_drift_equilibrium(path, beta, speed):
    """The drift driver (LQR on the filter's model) holds a steady drift on the two-track car:
    from the model's steady drift at ``speed``, over the last 2 s of 10, sideslip past the drift
    threshold and still (std < 0.005 rad), the yaw rate still (std < 0.005 rad/s); the speed,
    which this driver does not hold, changes by less than 3 %."""
    vehicle, car, delta_max = _car(path)
    driver = DriftDriver(vehicle, vehicle.mu, beta, 0.0, speed)
    plant = TwoTrackPlant(vehicle, PlantParams(mu=vehicle.mu, delta_max=delta_max,
                                               h_cg=car.h_cg, T_delta=car.steer_lag), car)
    log = simulate(driver.steady(speed), driver.ask, PAPER_DRIVER, plant, None, 10.0,
                   actuator_state="command")
    assert not log.stopped
    last = log.x[-400:]
    assert np.all(np.abs(last[:, 1]) > 0.3)
    assert last[:, 1].std() < 0.005 and last[:, 0].std() < 0.005
    assert abs(last[-1, 2] / last[0, 2] - 1.0) < 0.03


def test_step_matches_a_ten_times_finer_one():
    """An aggressive run (torque kick into a drift, a countersteer, a lift) at the generated
    0.25 ms step against 0.025 ms, both from the CasADi source, over 2 s with the rear wheels
    spinning (900 N m above the 772 N m limit) and the sideslip past 0.8 rad: r, beta, V within
    1e-8 (measured: 2e-11), the wheel speeds within 1e-6 rad/s (2e-8)."""
    vehicle, car, delta_max = _car(DEFAULT_VEHICLE)
    plant = TwoTrackPlant(vehicle, PlantParams(mu=0.27, delta_max=delta_max, h_cg=0.45,
                                               T_delta=0.05, T_tau=0.03), car)
    p = np.asarray(plant._p)
    X = plant.start([0.2, 0.1, 7.0, 0.1, 300.0])
    fine = X.copy()
    worst, deepest = np.zeros(NX_TWO_TRACK), 0.0
    for k in range(400):
        cmd = [0.3, 900.0] if k < 150 else [-0.5, 400.0] if k < 300 else [0.0, 0.0]
        X = _casadi_period(X, cmd, p)
        fine = _casadi_period(fine, cmd, p, substeps=10 * TWO_TRACK_SUBSTEPS)
        worst = np.maximum(worst, np.abs(X - fine))
        deepest = max(deepest, abs(fine[1]))
    assert np.all(worst[:3] < 1e-8), worst[:3]
    assert np.all(worst[5:9] < 1e-6), worst[5:9]
    assert deepest > 0.8  # the run did drift


def test_the_car_carries_its_wheels_and_restarts_fresh():
    """step continues from its own state when handed what it returned (the wheels keep their
    spin, across a friction drop too) and starts a fresh car at any other state."""
    vehicle, car, delta_max = _car(DEFAULT_VEHICLE)
    plant = TwoTrackPlant(vehicle, PlantParams(mu=0.3, delta_max=delta_max), car)
    x = np.array([0.0, 0.0, 7.0, 0.0, 1000.0])
    for _ in range(40):  # 1000 N m, above the rear axle's 858 N m friction limit
        x = plant.step(x, [0.0, 1000.0])
    spinning = plant.full
    assert spinning[7] * vehicle.rw > 1.05 * x[2]  # the rear wheels spin up
    icy = plant.with_friction(0.2)
    x_next = icy.step(x, [0.0, 1000.0])
    assert icy.full[7] > spinning[7]  # carried on: less grip, faster spin
    other = x_next + [0, 0, 0.001, 0, 0]  # not what it returned: a fresh car there
    plant.step(other, [0.0, 1000.0])
    new = TwoTrackPlant(vehicle, plant.params, car)
    new.step(other, [0.0, 1000.0])
    assert np.array_equal(plant.full, new.full)  # exact: same-machine


def test_parameter_vector_names_every_number():
    vehicle, car, delta_max = _car(DEFAULT_VEHICLE)
    plant = TwoTrackPlant(vehicle, PlantParams(mu=0.3, delta_max=delta_max), car)
    assert len(plant._p) == len(TWO_TRACK_PARAMS)
    assert TWO_TRACK_PARAMS[-len(CAR_PARAMS):] == CAR_PARAMS


def test_two_track_section_is_checked(tmp_path):
    text = DEFAULT_VEHICLE.read_text()
    head, _ = text.split("[two-track]")
    (tmp_path / "none.toml").write_text(head)
    with pytest.raises(VehicleFileError, match="no \\[two-track\\] section"):
        load_two_track(tmp_path / "none.toml")
    (tmp_path / "bad.toml").write_text(text.replace("track_f = 1.38684", "track_f = -1.0"))
    with pytest.raises(VehicleFileError, match="track_f' must be > 0"):
        load_two_track(tmp_path / "bad.toml")
    bmw = CARS[1].read_text()
    (tmp_path / "twice.toml").write_text(bmw + "p_cy1 = 1.3\n")
    with pytest.raises(VehicleFileError, match="are \\[tire\\]'s"):
        load_two_track(tmp_path / "twice.toml")


def test_campaign_runs_the_same_episode_on_either_plant():
    """An episode's draws (start, driver, car, noise) are the plant's kind's to simulate: the
    same on both (so the two campaigns pair), and the two-track run differs from the
    single-track one; the friction drop carries the car's wheels on."""
    from slipguard.campaign import campaign_filter, draw_episode, episode_plant, run_episode
    from slipguard.sim.plants import car_for
    from slipguard.sim.scaling import vehicle_of

    single = run_episode(3, 4, "drop", ("driver", "fixed"))
    double = run_episode(3, 4, "drop", ("driver", "fixed"), plant="two-track")
    for key in ("mu", "mu_ratio", "T_delta", "bias_r", "latency", "t_drop", "mu_after"):
        assert single[key] == double[key]  # exact: pass-through (the same draw)
    assert single["fixed_max_abs_beta"] != double["fixed_max_abs_beta"]  # exact: same-machine
    f = campaign_filter(None)
    ep = draw_episode(f, 3, 4, "drop")
    road = episode_plant(vehicle_of(f), ep, "two-track", car_for("two-track", f))
    before, after = road(0.0), road(ep.t_drop)
    assert before._carried is after._carried and after.params.mu == ep.mu_after  # exact: parsed
    with pytest.raises(ValueError, match="plant must be one of"):
        run_episode(3, 4, "drop", ("driver",), plant="four-track")
