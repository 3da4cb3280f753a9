"""Golden vectors: a few hundred inputs and outputs per committed build and the simulated car.

``.venv/bin/python tests/golden/vectors.py [NAME...]`` (re)writes ``tests/golden/<name>.csv``
for every build in NAMES (each ``generated/<name>.c``; tests/test_golden.py checks that the list
is the folder's): the default vehicle file's (vehicles/marty.toml, the look-ahead method: a barrier
on a 20-stage rollout of a recovery policy, ~20 µs a step, so its files hold the same few hundred
rows) and the one-step ECBF filter's (vehicles/marty-bounded.toml, prefix slipguard_bounded_),
each as the fixed double build (<prefix>filter), its float twin (f32_), the scheduled build
(sched_, at the row's mu), the friction estimator (est_, f32_est_) and the friction-aware filter
(fa_); the paper's filter and the simulated cars (slipguard_plant, slipguard_two_track). What a build is (estimator,
friction-aware, scheduled, float) is read from its record, generated/<name>.json. The outputs
come from the Python API (``SafetyFilter(committed(prefix))``, ``ScheduledFilter(...)``,
``Plant``, ``TwoTrackPlant.step_full``) or, for the builds without a Python class (float, estimator, friction-aware), from
their cffi functions. ``active`` is written as C's int: 0, 1, or 2 (ACTIVE_RECOVERY: the
look-ahead method commands its recovery policy; StepInfo.recovery). Inputs come from fixed seeds
(SEEDS) and a fixed list of special cases, so the same code gives the same files. They are the
baseline later refactors must reproduce: ``tests/c/golden.c`` (run by tests/c/run_ctest.sh)
checks the C step against them and ``tests/test_golden.py`` the Python API.

File format: line 1 ``# kind=<prefix, plant or two_track> rtol=<rtol> rows=<n> seed=<seed>``,
line 2 a comment, line 3 the column names, then one row per case. A column named ``in:NAME`` is an input,
``real:NAME@SCALE`` a floating-point output, ``int:NAME`` an integer output (flags, statuses).
Floats are written with ``repr`` (shortest string that reads back as the same double: exact);
``nan``, ``inf``, ``-inf`` as such. The stateful builds (estimator, friction-aware: STATEFUL)
are one sequence of steps each, read top to bottom; a row with in:reinit = 1 calls init(mu0)
first (the first row does). The float builds' inputs are float values (each rounded once here).

Tolerance (the same in C and Python, never ``==`` on a recomputed float): golden_rule.py, the
rule's one home (relative rtol plus rtol times the column's natural unit; 1e-12 for the double
builds and the cars, 1e-5 for the float builds). Integer outputs (active, clipped, status,
schedule_status, ...) must be equal.
How the files reproduce across compilers, flags and ARM, and where the tolerance does not
hold: docs/verification.md, "Golden vectors", across compilers and flags.
"""
from __future__ import annotations

import json
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from golden_rule import FILTER_REAL, RTOL, SPEED, TORQUE, UNIT, WHEEL_SPEED, within

HERE = Path(__file__).resolve().parent
GENERATED = HERE.parent.parent / "generated"
# the default vehicle file's builds (the look-ahead method), the one-step filter's, the paper's,
# the simulated cars
FAMILY = ("filter", "f32_filter", "sched_filter", "est_filter", "f32_est_filter", "fa_filter")
# the published cars' builds (vehicles/cars/: fixed, scheduled, estimator, friction-aware)
CAR_FAMILY = ("filter", "sched_filter", "est_filter", "fa_filter")
NAMES = (tuple(f"slipguard_{b}" for b in FAMILY)
         + tuple(f"slipguard_bounded_{b}" for b in FAMILY)
         + ("slipguard_paper_filter", "slipguard_plant", "slipguard_two_track")
         + tuple(f"{car}_{b}" for car in ("bmw320i", "escort") for b in CAR_FAMILY))
# Fixed per file (a new build gets a new one). The one-step builds keep the seeds their files had
# when they were the default's (slipguard_filter.csv ... then), the default's fixed build the
# one slipguard_backup_filter.csv had: the same inputs, so a file can be compared with its past.
SEEDS = {"slipguard_bounded_filter": 1000, "slipguard_bounded_f32_filter": 1001,
         "slipguard_paper_filter": 1002, "slipguard_bounded_sched_filter": 1003,
         "slipguard_plant": 1004, "slipguard_bounded_est_filter": 1005,
         "slipguard_bounded_fa_filter": 1006, "slipguard_filter": 1007,
         "slipguard_f32_filter": 1008, "slipguard_sched_filter": 1009,
         "slipguard_est_filter": 1010, "slipguard_fa_filter": 1011,
         "slipguard_f32_est_filter": 1012, "slipguard_bounded_f32_est_filter": 1013,
         "slipguard_two_track": 1014,
         "bmw320i_filter": 1015, "bmw320i_sched_filter": 1016, "bmw320i_est_filter": 1017,
         "bmw320i_fa_filter": 1018, "escort_filter": 1019, "escort_sched_filter": 1020,
         "escort_est_filter": 1021, "escort_fa_filter": 1022}
# the simulated cars have no record: their kind is their name's
CARS = {"slipguard_plant": "plant", "slipguard_two_track": "two_track"}


def record(name: str) -> dict:
    """The build's record (generated/<name>.json); the cars have none (CARS)."""
    if name in CARS:
        return {"kind": CARS[name], "real": "double"}
    return json.loads((GENERATED / f"{name}.json").read_text())


def kind_of(name: str) -> str:
    """'plant', 'two_track', 'estimator', 'friction_aware', 'scheduled' or 'fixed', from the
    record."""
    rec = record(name)
    if rec.get("kind") in ("plant", "two_track", "estimator", "friction_aware"):
        return rec["kind"]
    return "scheduled" if rec["scheduled"] else "fixed"


def precision(name: str) -> str:
    return record(name)["real"]


def variant(name: str) -> str | None:
    """'backup', 'bounded' or 'paper' for a filter (a friction-aware one: its filter's), None
    for the estimator and the car."""
    return record(name).get("variant")


# the stateful builds (the estimators, the friction-aware filters): each file is one sequence
STATEFUL = tuple(n for n in NAMES if kind_of(n) in ("estimator", "friction_aware"))

X_NAMES = ("r", "beta", "V", "delta", "tau")
FILTER_INT = ("active", "clipped", "status")
EST_REAL = (("mu_hat", UNIT), ("mu_sigma", UNIT), ("sensitivity", UNIT), ("z_r", UNIT),
            ("z_beta", UNIT), ("z_V", SPEED))
EST_INT = ("excited", "jumped", "status")
FA_REAL = FILTER_REAL + (("mu_hat", UNIT), ("mu_sigma", UNIT), ("mu_used", UNIT),
                         ("sensitivity", UNIT))
FA_INT = ("active", "clipped", "status", "schedule_status", "excited", "jumped", "est_status")
PLANT_REAL = (("r_next", UNIT), ("beta_next", UNIT), ("V_next", SPEED), ("delta_next", UNIT),
              ("tau_next", TORQUE))
# the two-track car's full state: the five above, the wheel speeds [rad/s], the lagged
# accelerations [m/s^2]
TWO_TRACK_REAL = PLANT_REAL + tuple((f"{n}_next", WHEEL_SPEED)
                                    for n in ("omega_fl", "omega_fr", "omega_rl", "omega_rr")) + (
    ("ax_f_next", UNIT), ("ay_f_next", UNIT))


# ---- the cases ----------------------------------------------------------------------------

def _filter_cases(rng: np.random.Generator, limits: dict, scheduled: bool,
                  schedule_range: dict | None) -> list[list[float]]:
    """Rows of x[5], u_des[2] (and mu): in range, beyond range, and every bad-input class."""
    nan, inf = math.nan, math.inf
    good_x = [0.1, -0.05, 7.0, 0.02, 200.0]
    good_u = [0.5, 1000.0]
    rows: list[list[float]] = []
    # in range: moderate, deep in sliding, near the torque box's top and the steering stop
    for _ in range(150):
        x = [rng.uniform(-1.5, 1.5), rng.uniform(-1.2, 1.2), rng.uniform(2.0, 20.0),
             rng.uniform(-0.7, 0.7), rng.uniform(0.0, 1000.0)]
        u = [rng.uniform(-8.0, 8.0), rng.uniform(-4e4, 4e4)]
        rows.append(x + u)
    for _ in range(40):  # the drift region the paper's scenarios visit
        x = [rng.uniform(0.2, 1.0), rng.uniform(-0.9, -0.2), rng.uniform(5.0, 10.0),
             rng.uniform(-0.3, 0.1), rng.uniform(300.0, 856.0)]
        rows.append(x + [rng.uniform(-3.0, 3.0), rng.uniform(-2e4, 2e4)])
    for _ in range(20):  # at the box edges: clipped requests
        x = [rng.uniform(-0.5, 0.5), rng.uniform(-0.3, 0.3), rng.uniform(4.0, 12.0),
             rng.choice([-1.0, 1.0]) * rng.uniform(0.69, 0.71), rng.uniform(800.0, 860.0)]
        rows.append(x + [rng.uniform(-10.0, 10.0), rng.uniform(-5e4, 5e4)])
    # beyond the judged range (ERR_STATE_RANGE): each limit a little and far
    lim = limits
    for k, vals in ((2, [lim["v_max"] * 1.001, 100.0, 1e6]),
                    (0, [lim["r_max"] * 1.001, -lim["r_max"] * 2, 1e5]),
                    (3, [lim["delta_abs_max"] * 1.001, -1.5]),
                    (4, [lim["tau_max"] * 1.001, lim["tau_min"] * 1.001 - 1.0, 1e9])):
        for v in vals:
            x = list(good_x)
            x[k] = v
            rows.append(x + good_u)
    # non-finite and huge entries in each state slot
    for k in range(5):
        for v in (nan, inf, -inf, 1e300, -1e300):
            x = list(good_x)
            x[k] = v
            rows.append(x + good_u)
    # V at and below v_min; |beta| at and beyond pi/2
    v_min = lim["v_min"]
    for V in (v_min, math.nextafter(v_min, 0.0), 0.5, 0.0, -0.0, -3.0):
        rows.append([0.1, -0.05, V, 0.02, 200.0] + good_u)
    for beta in (math.pi / 2, -math.pi / 2, math.nextafter(math.pi / 2, 0.0), 2.0, -1.6):
        rows.append([0.1, beta, 7.0, 0.02, 200.0] + good_u)
    # bad requests on a good state, and on a bad one
    rate = [lim["delta_rate_max"], lim["tau_rate_max"]]
    for u in ([nan, 1000.0], [0.5, nan], [inf, -inf], [-inf, 0.0], [1e300, 0.0], [0.0, -1e300],
              [rate[0], rate[1]], [-rate[0], -rate[1]],
              [math.nextafter(rate[0], inf), 0.0], [0.0, math.nextafter(-rate[1], -inf)],
              [nan, 1e300], [5e-324, -5e-324], [-0.0, -0.0]):
        rows.append(list(good_x) + u)
        rows.append([nan, 0.0, 7.0, 0.0, 0.0] + u)
        rows.append([0.4, -0.6, 7.0, 0.7, 850.0] + u)  # a state where the box and barrier act
    for _ in range(30):  # random states with a random bad request
        x = [rng.uniform(-1.5, 1.5), rng.uniform(-1.2, 1.2), rng.uniform(2.0, 20.0),
             rng.uniform(-0.7, 0.7), rng.uniform(0.0, 1000.0)]
        u = [rng.choice([nan, inf, -inf, 1e6, -1e6, rng.uniform(-8, 8)]),
             rng.choice([nan, inf, -inf, 1e9, -1e9, rng.uniform(-4e4, 4e4)])]
        rows.append(x + [float(v) for v in u])
    # straight ahead: r, beta, delta exactly 0 (either sign), subnormal or tiny (where the
    # look-ahead method's L_g h_b was singular with [backup] eps_delta 0.1: 1e14 in double, NaN
    # in float)
    for x in ([0.0, 0.0, 10.0, 0.0, 200.0], [-0.0, -0.0, 22.5, -0.0, 1350.0],
              [0.0, -1.5e-39, 9.11, 1.5e-39, 253.0], [1e-20, 1e-20, 10.0, 1e-20, 200.0],
              [0.0, 0.0, 10.0, 1e-9, 200.0], [0.0, 0.0, 10.0, -1e-9, 200.0],
              [1e-12, 0.0, 10.0, 0.0, 200.0]):
        rows.append(x + good_u)
    if not scheduled:
        return [[float(v) for v in row] for row in rows]
    # the scheduled filter: a friction estimate per row, and the schedule's speed range
    sr = schedule_range
    special_mu = [nan, inf, -inf, -nan, sr["mu_lo"], sr["mu_hi"], math.nextafter(sr["mu_lo"], 0.0),
                  math.nextafter(sr["mu_hi"], 2.0), 0.0, -1.0, 0.1, 1.5, 1e300, 5e-324]
    out = []
    for i, row in enumerate(rows):
        mu = (special_mu[i % len(special_mu)] if i % 3 == 0
              else rng.uniform(sr["mu_lo"], sr["mu_hi"]))
        out.append(row + [mu])
    for V in (sr["v_lo"], sr["v_hi"], math.nextafter(sr["v_lo"], 0.0),
              math.nextafter(sr["v_hi"], inf), 3.0, 16.0):
        for mu in (0.3, nan, 2.0):
            for u in (good_u, [nan, 0.0], [0.0, 1e9]):
                out.append([0.1, -0.05, V, 0.02, 200.0] + list(u) + [mu])
    return [[float(v) for v in row] for row in out]


def _plant_cases(rng: np.random.Generator) -> list[list[float]]:
    """Rows of x[5], cmd[2], p[20]: several cars, in range, beyond the actuators, bad."""
    from slipguard.vehicles.config import load_vehicle
    from slipguard.symbolic.plant import PlantParams

    vehicle = load_vehicle().vehicle
    # the same cars as when the file was written (the defaults were then delta_max 0.71,
    # tau_max 858: spelled out now that the steering stop has no default)
    cars = [PlantParams(mu=0.3, delta_max=0.71, tau_max=858.0),
            PlantParams(mu=0.27, h_cg=0.45, T_delta=0.05, T_tau=0.03, delta_max=0.71,
                        tau_max=858.0),
            PlantParams(mu=0.6, delta_max=0.71, tau_max=1000.0),
            PlantParams(mu=0.24, mass_scale=1.1, Iz_scale=0.9, Cf_scale=1.2, Cr_scale=0.8,
                        h_cg=0.3, T_delta=0.06, T_tau=0.0, delta_max=0.71, tau_max=858.0)]
    ps = [p.vector(vehicle) for p in cars]
    rows = []
    for i in range(220):
        x = [rng.uniform(-1.5, 1.5), rng.uniform(-1.2, 1.2), rng.uniform(2.0, 20.0),
             rng.uniform(-0.71, 0.71), rng.uniform(0.0, 1000.0)]
        cmd = [rng.uniform(-0.9, 0.9), rng.uniform(-200.0, 1200.0)]  # beyond the ranges too
        rows.append(x + cmd + ps[i % len(ps)])
    nan, inf = math.nan, math.inf
    good = [0.1, -0.05, 7.0, 0.02, 200.0]
    for k in range(5):
        for v in (nan, inf, 1e300):
            x = list(good)
            x[k] = v
            rows.append(x + [0.0, 300.0] + ps[0])
    for V in (1.0, 0.5, 0.1):  # slow: slip angles ill-conditioned, still a number
        rows.append([0.1, -0.05, V, 0.02, 200.0, 0.0, 300.0] + ps[1])
    for cmd in ([nan, 0.0], [0.0, inf], [1e300, -1e300], [-0.0, -0.0]):
        rows.append(good + cmd + ps[2])
    return [[float(v) for v in row] for row in rows]


def _two_track_cars():
    """(vehicle, [two-track] car, PlantParams) of the two-track rows: MARTY at the figure-8's
    differences and at its own numbers, the BMW 320i on a dry and a wet road."""
    from slipguard.symbolic.plant import PlantParams
    from slipguard.vehicles.config import REPO_ROOT, load_vehicle
    from slipguard.vehicles.two_track import load_two_track

    marty = load_vehicle()
    bmw_path = REPO_ROOT / "vehicles/cars/bmw-320i.toml"
    bmw = load_vehicle(bmw_path, ellipse=marty.ellipse).vehicle  # the ellipse is not used
    cars = [(marty.vehicle, load_two_track(marty.path),
             PlantParams(mu=0.27, h_cg=0.45, T_delta=0.05, T_tau=0.03, delta_max=0.71)),
            (marty.vehicle, load_two_track(marty.path), PlantParams(mu=0.3, delta_max=0.71)),
            (bmw, load_two_track(bmw_path), PlantParams(mu=1.05, h_cg=0.57, delta_max=0.71)),
            (bmw, load_two_track(bmw_path),
             PlantParams(mu=0.5, mass_scale=1.1, Iz_scale=1.1, Cf_scale=0.8, Cr_scale=1.2,
                         h_cg=0.57, T_delta=0.02, delta_max=0.71, tau_max=4000.0))]
    return cars


def _two_track_cases(rng: np.random.Generator) -> list[list[float]]:
    """Rows of X[11], cmd[2], p[31]: the cars above from random full states (sideslip to
    1.3 rad, wheels spinning to 3x or sliding at 0.2x their ground speed, accelerations that
    lift an inner wheel), commands beyond the actuator ranges, non-finite inputs."""
    rows = []
    cars = [params.vector(vehicle) + car.vector() for vehicle, car, params in _two_track_cars()]
    for i in range(200):
        V = rng.uniform(2.0, 15.0)
        X = [rng.uniform(-2.0, 2.0), rng.uniform(-1.3, 1.3), V, rng.uniform(-0.71, 0.71),
             rng.uniform(0.0, 1000.0)]
        X += list(V / 0.3 * rng.uniform(0.2, 3.0, 4)) + [rng.uniform(-6, 6), rng.uniform(-15, 15)]
        cmd = [rng.uniform(-0.9, 0.9), rng.uniform(-200.0, 1200.0)]
        rows.append(X + cmd + cars[i % len(cars)])
    good = rows[0][:11]
    for k in (0, 1, 2, 5, 9):
        for v in (math.nan, math.inf):
            X = list(good)
            X[k] = v
            rows.append(X + [0.0, 300.0] + cars[0])
    for cmd in ([math.nan, 0.0], [0.0, math.inf]):
        rows.append(good + cmd + cars[1])
    return [[float(v) for v in row] for row in rows]


def _two_track_runner():
    from slipguard.sim.two_track import TwoTrackPlant
    from slipguard.symbolic.two_track import NX_TWO_TRACK

    plants = {}
    for vehicle, car, params in _two_track_cars():
        plant = TwoTrackPlant(vehicle, params, car)
        plants[tuple(plant._p)] = plant

    def run(row):
        # the parameter vector handed to C is the row's, exactly (inputs, not results)
        plant = plants[tuple(row[NX_TWO_TRACK + 2:])]
        return [float(v) for v in plant.step_full(row[:NX_TWO_TRACK],
                                                  row[NX_TWO_TRACK:NX_TWO_TRACK + 2])], []
    return run


def _est_cases(rng: np.random.Generator, with_request: bool) -> list[list[float]]:
    """One sequence of steps (reinit, mu0, x[5], [u_des[2]], tick): a drift that wanders (the
    estimator excited), grip driving (not excited), every bad-measurement class, repeated,
    backward and gapped ticks, re-inits with mu0 in and out of range."""
    nan, inf = math.nan, math.inf
    rows: list[list[float]] = []
    tick = 0

    def add(x, reinit=0, mu0=0.0, dtick=1, u=None):
        nonlocal tick
        tick += dtick
        u = u if u is not None else [rng.uniform(-3.0, 3.0), rng.uniform(-2e4, 2e4)]
        rows.append([float(reinit), float(mu0), *x] + (list(u) if with_request else [])
                    + [float(tick)])

    drift = np.array([0.6, -0.44, 8.0, -0.1, 430.0])
    add(drift, reinit=1, mu0=0.6)
    for k in range(120):  # a wandering drift
        add(drift + np.array([0.2 * math.sin(k / 9), 0.1 * math.sin(k / 13), 0.3 * math.sin(k / 20),
                              0.05 * math.sin(k / 7), 80 * math.sin(k / 11)])
            + rng.normal(size=5) * [0.01, 0.005, 0.05, 0.002, 5.0])
    for k in range(20):  # the road gets slippery: the same commands, a faster yaw
        add(drift + np.array([0.4, -0.1, -0.2, 0.0, 0.0]) + rng.normal(size=5) * [0.01, 0.005,
                                                                                 0.05, 0.002, 5.0])
    good = drift + [0.4, -0.1, -0.2, 0.0, 0.0]
    for k, v in ((0, nan), (1, inf), (2, -inf), (3, nan), (4, 1e300), (2, 0.5), (2, 41.0),
                 (1, math.pi / 2), (0, 4.5), (3, 0.8), (4, -2500.0)):
        x = good.copy()
        x[k] = v
        add(x)  # skipped: the next good row is a gap
    add(good)
    add(good, dtick=0)  # repeated: reset
    add(good, dtick=-3)  # backwards: reset
    add(good, dtick=1)
    add(good, dtick=4)  # a gap, predicted through
    add(good, dtick=20)
    add(good, dtick=21)  # too long: reset
    for k in range(60):  # grip driving: not excited, sigma grows
        add(np.array([0.1, 0.01, 7.0, 0.02, 150.0]) + rng.normal(size=5) * [0.01, 0.005, 0.05,
                                                                           0.002, 5.0])
    for mu0 in (0.45, nan, 5.0):
        add(drift, reinit=1, mu0=mu0)
        for k in range(15):
            add(drift + rng.normal(size=5) * [0.05, 0.02, 0.1, 0.01, 20.0])
    if with_request:  # bad requests on a good state (the filter's status; the estimate goes on)
        for u in ([nan, 0.0], [0.0, inf], [1e300, 0.0], [20.0, 0.0], [0.0, -1e6]):
            add(drift, u=u)
    return [[float(v) for v in row] for row in rows]


# ---- the runners: the Python API (or the cffi functions) on one row -----------------------

def _active(info) -> int:
    """C's info.active from a StepInfo: 0, 1, or ACTIVE_RECOVERY (the backup's recovery)."""
    from slipguard.codegen.status import ACTIVE_RECOVERY

    return ACTIVE_RECOVERY if info.recovery else int(info.active)


def _filter_runner(f, scheduled: bool):
    def run(row):
        if scheduled:
            u, info = f.step(row[:5], row[5:7], row[7])
        else:
            u, info = f.step(row[:5], row[5:7])
        real = [u[0], u[1], info.h, info.lfh, info.lf2h, *info.lglfh, info.slack, info.blend]
        ints = [_active(info), int(info.clipped), int(info.status)]
        if scheduled:
            ints.append(int(info.schedule_status))
        return [float(v) for v in real], ints
    return run


def _f32_runner(prefix: str):
    from slipguard import _generated as G

    ffi, lib = G.ffi, G.lib
    x, u, out = ffi.new("float[5]"), ffi.new("float[2]"), ffi.new("float[2]")
    info = ffi.new(f"{prefix}info *")
    step = getattr(lib, f"{prefix}filter_step")

    def run(row):
        for k in range(5):
            x[k] = row[k]
        for k in range(2):
            u[k] = row[5 + k]
        ret = step(x, u, out, info)
        assert ret == info.status
        real = [out[0], out[1], info.h, info.lfh, info.lf2h, info.lglfh[0], info.lglfh[1],
                info.slack, info.blend]
        return [float(v) for v in real], [info.active, info.clipped, info.status]
    return run


def _est_runner(prefix: str, real: str):
    from slipguard import _generated as G

    ffi, lib = G.ffi, G.lib
    state, out = ffi.new(f"{prefix}state *"), ffi.new(f"{prefix}out *")
    x = ffi.new(f"{real}[5]")
    init, step = getattr(lib, f"{prefix}init"), getattr(lib, f"{prefix}step")

    def run(row):
        if row[0]:
            init(state, row[1])
        for k in range(5):
            x[k] = row[2 + k]
        ret = step(state, x, int(row[7]), out)
        assert ret == out.status
        real = [out.mu_hat, out.mu_sigma, out.sensitivity, state.z[0], state.z[1], state.z[2]]
        return [float(v) for v in real], [out.excited, out.jumped, out.status]
    return run


def _fa_runner(prefix: str):
    from slipguard import _generated as G

    ffi, lib = G.ffi, G.lib
    state, info = ffi.new(f"{prefix}state *"), ffi.new(f"{prefix}info *")
    x, u, o = ffi.new("double[5]"), ffi.new("double[2]"), ffi.new("double[2]")
    init, step = getattr(lib, f"{prefix}init"), getattr(lib, f"{prefix}step")

    def run(row):
        if row[0]:
            init(state, row[1])
        for k in range(5):
            x[k] = row[2 + k]
        for k in range(2):
            u[k] = row[7 + k]
        ret = step(state, x, u, int(row[9]), o, info)
        assert ret == info.status
        real = [o[0], o[1], info.h, info.lfh, info.lf2h, info.lglfh[0], info.lglfh[1],
                info.slack, info.blend, info.mu_hat, info.mu_sigma, info.mu_used,
                info.sensitivity]
        return [float(v) for v in real], [info.active, info.clipped, info.status,
                                          info.schedule_status, info.excited, info.jumped,
                                          info.est_status]
    return run


def _plant_runner():
    from slipguard.vehicles.config import load_vehicle
    from slipguard.sim.plant import Plant
    from slipguard.symbolic.plant import VEHICLE_PARAMS, PlantParams

    vehicle = load_vehicle().vehicle
    cache = {}

    def run(row):
        p = tuple(row[7:])
        if p not in cache:
            car = replace(vehicle, **dict(zip(VEHICLE_PARAMS, p[:len(VEHICLE_PARAMS)])))
            plant = Plant(car, PlantParams(*p[len(VEHICLE_PARAMS):]))
            # the parameter vector handed to C is the row's, exactly (inputs, not results)
            assert list(plant._p) == list(p), "Plant did not rebuild the row's parameters"
            cache[p] = plant
        return [float(v) for v in cache[p].step(row[:5], row[5:7])], []
    return run


def _to_float(rows: list[list[float]], columns: slice) -> list[list[float]]:
    """The rows as a float build sees them: the given columns each rounded to float once."""
    with np.errstate(over="ignore"):  # 1e300 becomes inf in float: that is the case
        out = []
        for row in rows:
            row = list(row)
            row[columns] = [float(np.float32(v)) for v in row[columns]]
            out.append(row)
        return out


def spec(name: str):
    """(kind, precision, input names, real outputs with scales, int outputs, cases, runner)."""
    import slipguard
    from slipguard.bindings.library import committed

    ins = [f"x_{n}" for n in X_NAMES] + ["u_delta_dot", "u_tau_dot"]
    kind, real = kind_of(name), precision(name)
    if kind == "plant":
        from slipguard.symbolic.plant import PARAM_NAMES

        ins = [f"x_{n}" for n in X_NAMES] + ["cmd_delta", "cmd_tau"] + [f"p_{n}"
                                                                       for n in PARAM_NAMES]
        return ("plant", "double", ins, PLANT_REAL, (), _plant_cases, _plant_runner)
    if kind == "two_track":
        from slipguard.symbolic.two_track import STATE_NAMES, TWO_TRACK_PARAMS

        ins = ([f"x_{n}" for n in STATE_NAMES] + ["cmd_delta", "cmd_tau"]
               + [f"p_{n}" for n in TWO_TRACK_PARAMS])
        return ("two_track", "double", ins, TWO_TRACK_REAL, (), _two_track_cases,
                _two_track_runner)
    prefix = record(name)["prefix"]
    est_ins = ["reinit", "mu0"] + [f"x_{n}" for n in X_NAMES]
    if kind == "estimator":
        def est_cases(rng):
            rows = _est_cases(rng, False)
            return _to_float(rows, slice(1, 7)) if real == "float" else rows  # mu0, x
        return (prefix, real, est_ins + ["tick"], EST_REAL, EST_INT, est_cases,
                lambda: _est_runner(prefix, real))
    if kind == "friction_aware":
        assert real == "double", name
        return (prefix, real, est_ins + ["u_delta_dot", "u_tau_dot", "tick"], FA_REAL, FA_INT,
                lambda rng: _est_cases(rng, True), lambda: _fa_runner(prefix))
    limits = record(name)["limits"]
    if real == "float":  # no Python class: its cffi functions, on float inputs
        return (prefix, "float", ins, FILTER_REAL, FILTER_INT,
                lambda rng: _to_float(_filter_cases(rng, limits, False, None), slice(0, 7)),
                lambda: _f32_runner(prefix))
    if kind == "scheduled":
        f = slipguard.ScheduledFilter(committed(prefix))
        return (prefix, "double", ins + ["mu"], FILTER_REAL, FILTER_INT + ("schedule_status",),
                lambda rng: _filter_cases(rng, f.limits, True, f.schedule_range),
                lambda: _filter_runner(f, True))
    f = slipguard.SafetyFilter(committed(prefix))
    return (prefix, "double", ins, FILTER_REAL, FILTER_INT,
            lambda rng: _filter_cases(rng, f.limits, False, None),
            lambda: _filter_runner(f, False))


# ---- file I/O and the comparison ---------------------------------------------------------

def _fmt(v: float) -> str:
    return repr(float(v)) if math.isfinite(v) else ("nan" if math.isnan(v) else
                                                    ("inf" if v > 0 else "-inf"))


def write(name: str) -> Path:
    kind, precision, ins, reals, ints, cases, runner = spec(name)
    rows = cases(np.random.default_rng(SEEDS[name]))
    run = runner()
    path = HERE / f"{name}.csv"
    header = ([f"in:{n}" for n in ins] + [f"real:{n}@{s:g}" for n, s in reals]
              + [f"int:{n}" for n in ints])
    lines = [f"# kind={kind} rtol={RTOL[precision]:g} rows={len(rows)} seed={SEEDS[name]}",
             "# golden vectors written by tests/golden/vectors.py: do not edit; checked by "
             "tests/c/golden.c and tests/test_golden.py (tolerance: see vectors.py)",
             ",".join(header)]
    for row in rows:
        real, integer = run(row)
        lines.append(",".join([_fmt(v) for v in row] + [_fmt(v) for v in real]
                              + [str(int(v)) for v in integer]))
    path.write_text("\n".join(lines) + "\n")
    return path


def read(name: str) -> dict:
    """The file of ``name``: kind, rtol, inputs (n, k), real outputs, their scales, ints."""
    lines = (HERE / f"{name}.csv").read_text().splitlines()
    meta = dict(item.split("=") for item in lines[0][1:].split())
    cols = lines[2].split(",")
    n_in = sum(c.startswith("in:") for c in cols)
    real_cols = [c for c in cols if c.startswith("real:")]
    n_real = len(real_cols)
    data = [line.split(",") for line in lines[3:]]
    assert len(data) == int(meta["rows"])
    return {
        "kind": meta["kind"], "rtol": float(meta["rtol"]), "columns": cols,
        "inputs": [[float(v) for v in row[:n_in]] for row in data],
        "real": np.array([[float(v) for v in row[n_in:n_in + n_real]] for row in data]),
        "scale": np.array([float(c.split("@")[1]) for c in real_cols]),
        "real_names": [c[5:].split("@")[0] for c in real_cols],
        "int_names": [c[4:] for c in cols if c.startswith("int:")],
        "int": np.array([[int(v) for v in row[n_in + n_real:]] for row in data], dtype=int),
    }


def mismatches(got: np.ndarray, want: np.ndarray, scale: np.ndarray, rtol: float) -> np.ndarray:
    """Boolean mask of real outputs outside golden_rule's tolerance (``scale`` per column)."""
    got, want = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
    scale = np.broadcast_to(scale, want.shape)
    ok = [within(g, w, s, rtol) for g, w, s in zip(got.ravel(), want.ravel(), scale.ravel())]
    return ~np.array(ok, dtype=bool).reshape(want.shape)


def main(argv: list[str]) -> None:
    for name in argv or NAMES:
        if name not in NAMES:
            raise SystemExit(f"golden: {name} is not a build of NAMES")
        path = write(name)
        print(f"golden: {path.relative_to(HERE.parent.parent)}")


if __name__ == "__main__":
    main(sys.argv[1:])
