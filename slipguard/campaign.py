"""Robustness campaign: random episodes under plant mismatch, measured against what is possible.

Each episode (reproducible from (set, seed, index) alone) draws a start inside the safe set, an
aggressive random driver (3-5 held asks of handwheel and torque), and a car that differs from
the filter's model: friction x U(0.8, 1.2) of the filter's nominal mu, mass and yaw inertia
x U(0.9, 1.1), cornering stiffnesses x U(0.8, 1.2) each, CG height U(0, 0.5) m for load
transfer, actuator lags U(0, 60) ms steering and U(0, 40) ms torque, sensor noise
(``SensorNoise`` x U(0.5, 1.5)) at 200 Hz, and on the filter's sensor path a constant bias
(U(-0.005, 0.005) rad/s on r, U(-0.02, 0.02) rad on beta) and 1 or 2 ticks of latency
(``sim.sensors.SensorPath``). The drop set adds a road whose friction drops by U(10, 35) % at a
time U(2, 5) s, whatever the car is doing then (the plant is a function of time).

Every episode is run by the oracle (``sim.oracle``: full countersteer at the actuator's rate
limit and zero torque from the start, on the true car and road) and by each named filter on the
same car, driver, noise, bias and latency:

- ``driver``: the driver alone, no filter;
- ``paper``: the paper's filter (``vehicles/marty-paper.toml``: the ECBF-QP on the ellipse,
  no actuator box);
- ``fixed``: ``SafetyFilter()``, the default (look-ahead) filter at the file's friction
  (``fixed:M`` the default vehicle file with d_margin M);
- ``sched-true``: ``ScheduledFilter()`` (the rollout at the host's mu) told the true friction at
  every tick (the drop at once); ``sched:MU`` (e.g. ``sched-0.24``): told a fixed friction MU;
- ``friction-aware``: ``FrictionAwareFilter()`` (the rollout at mu_used), reset per run;
  ``friction-aware-hold:R`` (``:R:W``): the same with ``[backup] hold_release = R`` (and
  ``hold_band = W``; 200 = 1/dt with no band: no hold, the stateless blend law);
- ``blend:S:E``: the default vehicle file with ``[backup] blend_start = S``, ``blend_end = E``;
- ``smoothed:TAU:BASE`` (BASE ``fixed`` or ``friction-aware``): that filter behind a host that
  low-passes r, beta, V with time constant TAU s (``sim.sensors.Smoothed``), for weighing a
  pre-filter's noise cut against its lag;
- ``torque:S``, ``friction-aware-torque:S``: the default vehicle file whose torque box tops at
  S of the rear friction limit (``[filter] tau_share``), fixed and friction-aware;
- ``stages:N[:ED[:ER[:ET]]]``, ``friction-aware-stages:...``: the default vehicle file whose
  rollout takes N RK4 stages (and ``[backup] eps_delta = ED``, ``eps_r = ER``, ``eps_tau =
  ET``), fixed and friction-aware, for weighing a cheaper rollout;
- ``horizon:T:N[:METHOD]``, ``friction-aware-horizon:...``: the default vehicle file (with
  ``--vehicle``, that car's) whose rollout looks T s ahead in N stages (of the integrator
  METHOD, ``rk4`` or ``rk3``, where given), fixed and friction-aware, for weighing the
  look-ahead's length and integrator (and for running a previous default's beside today's);
- ``fixed-switch``, ``friction-aware-switch``: the same two with ``[backup] law = "switch"``
  (the projection onto the rate condition and the policy where it fails), side by side;
- ``one-step``, ``one-step-sched-true``, ``one-step-sched-MU``, ``one-step-friction-aware``: the
  same with the one-step ECBF filter (``vehicles/marty-bounded.toml``). ``one-step`` is the
  reference of the drift comparison when it runs and ``fixed-switch`` does not.

A name without a method is the look-ahead filter's build (fixed friction, scheduled,
friction-aware); ``one-step-`` and ``paper`` name the other methods. The retired names
``bounded`` and ``bounded-...`` are read as ``one-step`` and ``one-step-...`` (``canonical``).

The numbers above are the default car's (MARTY); on another vehicle file (``vehicle_file``,
``slipguard campaign --vehicle FILE``) the driver's asks and the start scale with the car
(``ask_scales``: speeds with its v_ref, steering with its road-wheel stop, torques with its rear
friction-limit torque mu Fz,r r_w), and its filters are built from that file (``car_filter``).

A spin is |beta| >= 1.2 rad; drift time is the time with |beta| >= 0.3 rad. Every filter's
intervention (takeover, switches, command roughness, angle jitter, mean correction:
``sim.metrics``) is measured against the same yardstick, the default's recovery policy and QP
weights. ``slipguard campaign --sensors clean`` runs the same episodes with the filters
measuring the true state (no noise, bias or latency: ``sensed``), so the intervention that
answers to the sensors shows apart from the one that answers to the car. Seeds below 10 000
are for tuning; 10 000-19 999 have been reported on; the reported campaign (``make
campaign``) uses seed 20 000.
Episodes run serially, on a ``concurrent.futures`` process pool, or on a Dask cluster
(``dask.distributed``) by address: the same (set, seed, index) gives the same numbers everywhere.
"""
from __future__ import annotations

import csv
import json
import tomllib
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from tqdm import tqdm

from .bindings.filter import SafetyFilter
from .bindings.library import committed
from .bindings.friction_aware import FrictionAwareFilter
from .bindings.scheduled import ScheduledFilter
from .sim.driver import PAPER_DRIVER, phased_ask
from .sim.loop import NO_NOISE, SPIN_BETA, SensorNoise, simulate
from .sim.metrics import DRIFT_BETA, INTERVENTION_SUMS, intervention_figures, intervention_sums
from .sim.policy import RecoveryPolicy
from .sim.oracle import oracle_run
from .sim.plant import PLANT_DT
from .sim.plants import car_for, make_plant
from .sim.scaling import ask_scales, vehicle_of
from .sim.sensors import SensorPath, Smoothed
from .sim.variants import (LOOK_AHEAD_NAMES, blend_variant, hold_variant, horizon_variant,
                           look_ahead_variant,
                           margin_folder, margin_variant, switch_variant, torque_share_variant)
from .stats import wilson
from .symbolic.plant import PlantParams
from .vehicles.config import Ellipse, envelope_path_for, write_vehicle_variant

EPISODE_SECONDS = 8.0
DRIVER = PAPER_DRIVER
SETS = ("constant", "drop")
REPORT_SEED = 10_000  # seeds below this are for tuning
HELD_OUT_SEED = 20_000  # the seed make campaign reports (10 000-19 999 are spent)
BIAS_MAX = (0.005, 0.02)  # |bias| on r [rad/s], beta [rad]
LATENCY_TICKS = (1, 2)
# what the filters measure: "noisy", the episode's noise, bias and latency; "clean", the same
# episodes (the same draws of car, driver and start) with the true state at every tick, which
# separates what the intervention answers to the car from what it answers to the sensors
SENSORS = ("noisy", "clean")
DROP_FRACTION = (0.10, 0.35)  # the road's friction falls by this fraction...
DROP_TIME = (2.0, 5.0)  # ...at a time drawn in this range [s]
# the car's friction over the filter's nominal one: label, [lo, hi) (the top bin holds 1.2)
MU_RATIO_BINS = (("0.8-0.9", 0.8, 0.9), ("0.9-1.0", 0.9, 1.0), ("1.0-1.2", 1.0, 1.2 + 1e-9))
BASE_FILTERS = ("driver", "one-step", "fixed", "sched-true")
PAPER_PREFIX = "slipguard_paper_"  # the paper's filter (vehicles/marty-paper.toml), committed

_FILTERS: dict = {}  # per process: vehicle file -> SafetyFilter (cffi objects do not pickle)
_NAMED: dict = {}  # per process: filter name -> filter object


def campaign_filter(vehicle_file: str | None):
    """The fixed filter of a vehicle file (None: the default), built once per process."""
    if vehicle_file not in _FILTERS:
        _FILTERS[vehicle_file] = (SafetyFilter() if vehicle_file is None
                                  else SafetyFilter.from_config(
                                      vehicle_file, envelope_path=envelope_path_for("marty")))
    return _FILTERS[vehicle_file]


# The filters a campaign on another vehicle file can run (``car_filter``).
CAR_FILTERS = ("driver", "fixed", "sched-true", "friction-aware", "fixed-switch",
               "friction-aware-switch")


def car_filter(name: str, vehicle_file: str):
    """Filter ``name`` (one of CAR_FILTERS but driver) of another vehicle file, built from that
    file (``from_config``: its envelope fitted into the cache when not committed) once per
    process: the look-ahead default's fixed, scheduled and friction-aware builds, the switch
    law's beside them (a copy of the file with ``[backup] law = "switch"``), the
    friction-aware build with another blend hold (``friction-aware-hold:R[:W]``,
    ``sim.variants.hold_variant``), and the fixed or friction-aware build with another
    look-ahead (``horizon:T:N[:METHOD]``, ``friction-aware-horizon:...``,
    ``sim.variants.horizon_variant``)."""
    key = (vehicle_file, name)
    if key not in _NAMED:
        path = Path(vehicle_file)
        kind = name.removesuffix("-switch")
        if name.endswith("-switch"):
            prefix = load_vehicle_prefix(path) + "switch_"
            path = write_vehicle_variant(margin_folder() / f"{path.stem}-switch.toml", prefix,
                                         source=path, law="switch", scheduled=True,
                                         friction_aware=True)
        elif name.startswith("friction-aware-hold:"):  # the file with another blend hold
            path = hold_variant(name, margin_folder(), path, load_vehicle_prefix(path))
            kind = "friction-aware"
        elif name.removeprefix("friction-aware-").startswith("horizon:"):  # another look-ahead
            path = Path(horizon_variant(name, margin_folder(), path, load_vehicle_prefix(path)))
            kind = "friction-aware" if name.startswith("friction-aware-") else "fixed"
        classes = {"fixed": SafetyFilter, "sched-true": ScheduledFilter,
                   "friction-aware": FrictionAwareFilter}
        if kind not in classes:
            raise ValueError(f"unknown filter {name!r} for {vehicle_file}: one of "
                             f"{', '.join(CAR_FILTERS)}, friction-aware-hold:R[:W], "
                             "horizon:T:N[:METHOD], friction-aware-horizon:T:N[:METHOD]")
        _NAMED[key] = classes[kind].from_config(path)
    return _NAMED[key]


def load_vehicle_prefix(path: Path) -> str:
    """The C prefix a vehicle file names ([codegen] prefix), without fitting anything."""
    with open(path, "rb") as fh:  # the prefix only: load_vehicle needs the envelope file
        return tomllib.load(fh)["codegen"]["prefix"]


def available_filters() -> tuple[str, ...]:
    """The default filter list: the base ones, the paper's, both friction-aware ones, and the
    switch law beside the default's blend law."""
    return BASE_FILTERS + ("paper", "friction-aware", "one-step-sched-true",
                           "one-step-friction-aware", "fixed-switch", "friction-aware-switch")


ONE_STEP = "one-step"
_RETIRED = "bounded"  # the one-step filter's campaign name before the one vocabulary


def canonical(name: str) -> str:
    """A campaign filter name in the one vocabulary: the retired ``bounded`` and
    ``bounded-...`` become ``one-step`` and ``one-step-...``; every other name is itself."""
    if name == _RETIRED or name.startswith(_RETIRED + "-"):
        return ONE_STEP + name[len(_RETIRED):]
    return name


def named_filter(name: str, vehicle_file: str | None = None):
    """(filter or None, mode) for a filter name; mode is None, 'true' or a fixed friction.
    ``vehicle_file``: the filters of another vehicle file (``car_filter``, CAR_FILTERS)."""
    name = canonical(name)
    if name == "driver":
        return None, None
    if vehicle_file is not None:
        return car_filter(name, vehicle_file), ("true" if name == "sched-true" else None)
    family, rest = ((ONE_STEP, name[len(ONE_STEP) + 1:]) if name.startswith(ONE_STEP + "-")
                    else ("default", name))
    if name not in _NAMED:
        if name == "fixed":
            _NAMED[name] = campaign_filter(None)
        elif name == "paper":
            _NAMED[name] = SafetyFilter(committed(PAPER_PREFIX))
        elif name == ONE_STEP:
            _NAMED[name] = SafetyFilter.bounded()
        elif name == "fixed-switch":
            _NAMED[name] = SafetyFilter.from_config(switch_variant(margin_folder()),
                                                    envelope_path=envelope_path_for("marty"))
        elif name == "friction-aware-switch":
            _NAMED[name] = FrictionAwareFilter.from_config(
                switch_variant(margin_folder()), envelope_path=envelope_path_for("marty"))
        elif name.startswith("blend:"):
            start, end = (float(v) for v in name[6:].split(":"))
            _NAMED[name] = campaign_filter(blend_variant(start, end, margin_folder()))
        elif name.startswith(LOOK_AHEAD_NAMES):
            _NAMED[name] = campaign_filter(look_ahead_variant(name, margin_folder()))
        elif name.removeprefix("friction-aware-").startswith(LOOK_AHEAD_NAMES):
            _NAMED[name] = FrictionAwareFilter.from_config(
                look_ahead_variant(name, margin_folder()), envelope_path=envelope_path_for("marty"))
        elif name.startswith(("torque:", "friction-aware-torque:")):
            path = torque_share_variant(float(name.split(":")[1]), margin_folder())
            _NAMED[name] = (FrictionAwareFilter.from_config(
                path, envelope_path=envelope_path_for("marty"))
                if name.startswith("friction-aware-") else campaign_filter(path))
        elif name.startswith("friction-aware-hold:"):
            _NAMED[name] = FrictionAwareFilter.from_config(
                hold_variant(name, margin_folder()), envelope_path=envelope_path_for("marty"))
        elif name.startswith("smoothed:"):  # smoothed:TAU:BASE, BASE fixed or friction-aware
            _, tau, base = name.split(":", 2)
            if base not in ("fixed", "friction-aware"):
                raise ValueError(f"{name!r}: smoothed:TAU:BASE takes fixed or friction-aware")
            _NAMED[name] = Smoothed(named_filter(base)[0] if base == "fixed"
                                    else FrictionAwareFilter(), float(tau))
        elif name.startswith("fixed:"):
            _NAMED[name] = campaign_filter(margin_variant(float(name[6:]), margin_folder()))
        elif rest == "sched-true" or rest.startswith(("sched-", "sched:")):
            _NAMED[name] = ScheduledFilter() if family == "default" else ScheduledFilter.bounded()
        elif rest == "friction-aware":
            _NAMED[name] = (FrictionAwareFilter() if family == "default"
                            else FrictionAwareFilter.bounded())
        else:
            raise ValueError(f"unknown filter {name!r}: driver, paper, fixed, fixed:M, "
                             "stages:N[:ED[:ER[:ET[:P]]]], "
                             "friction-aware-stages:..., horizon:T:N[:METHOD], "
                             "friction-aware-horizon:T:N[:METHOD], "
                             "torque:S, friction-aware-torque:S, "
                             "friction-aware-hold:R[:W], smoothed:TAU:BASE, "
                             "fixed-switch, friction-aware-switch, sched-true, "
                             "sched-MU, friction-aware, one-step, and one-step- before "
                             "sched-true, sched-MU or friction-aware")
    mode = None
    if rest == "sched-true":
        mode = "true"
    elif rest.startswith(("sched-", "sched:")):
        mode = float(rest[6:])
    return _NAMED[name], mode


@dataclass(frozen=True)
class Episode:
    """One random episode."""

    set: str
    index: int
    x0: tuple[float, ...]
    phases: tuple[tuple[float, float, float], ...]  # (seconds, handwheel rad, torque N m)
    plant: PlantParams
    noise: SensorNoise
    bias: tuple[float, float, float]  # on the filter's measured r, beta, V
    latency: int  # ticks: the filter sees the measurement of this many ticks ago
    mu_ratio: float  # the car's friction over the filter's nominal one
    t_drop: float | None = None  # s: the road's friction drops at this time (drop set)
    mu_after: float | None = None  # the friction from t_drop on

    def mu_at(self, t: float) -> float:
        return self.plant.mu if self.t_drop is None or t < self.t_drop else self.mu_after


def draw_episode(f, seed: int, index: int, set: str = "constant") -> Episode:
    """Episode ``index`` of set ``set`` of campaign ``seed`` for filter f (its ellipse,
    vehicle, ranges; the asks and the start scaled to its car, ``ask_scales``). The drop set
    draws from its own stream."""
    if set not in SETS:
        raise ValueError(f"set must be one of {SETS}, not {set!r}")
    rng = np.random.default_rng([seed, index] if set == "constant" else [seed, index, 1])
    e, v = Ellipse(*(f.ellipse[k] for k in "abcd")), f.vehicle
    speed, steer, torque = ask_scales(f)
    while True:  # a start inside the set, with a little room
        beta, r = rng.uniform(-0.9, 0.9), rng.uniform(-1.0, 1.0)
        if e.h(beta, r) >= 0.05 * e.d:
            break
    x0 = (r, beta, rng.uniform(6.0 * speed, 8.0 * speed), rng.uniform(-0.3 * steer, 0.3 * steer),
          rng.uniform(0.0, 500.0 * torque))
    n_phases = int(rng.integers(3, 6))
    phases = tuple((float(rng.uniform(1.5, 4.0)), float(rng.uniform(-3.0 * steer, 3.0 * steer)),
                    float(rng.uniform(500.0 * torque, 900.0 * torque))) for _ in range(n_phases))
    mass = rng.uniform(0.9, 1.1)
    ratio = float(rng.uniform(0.8, 1.2))
    plant = PlantParams(mu=v["mu"] * ratio, mass_scale=mass, Iz_scale=mass,
                        Cf_scale=rng.uniform(0.8, 1.2), Cr_scale=rng.uniform(0.8, 1.2),
                        h_cg=rng.uniform(0.0, 0.5), T_delta=rng.uniform(0.0, 0.06),
                        T_tau=rng.uniform(0.0, 0.04), delta_max=f.envelope["delta_max"])
    noise = SensorNoise(tuple(s * rng.uniform(0.5, 1.5) for s in SensorNoise().std))
    bias = (float(rng.uniform(-BIAS_MAX[0], BIAS_MAX[0])),
            float(rng.uniform(-BIAS_MAX[1], BIAS_MAX[1])), 0.0)
    latency = int(rng.integers(LATENCY_TICKS[0], LATENCY_TICKS[1] + 1))
    t_drop = mu_after = None
    if set == "drop":
        t_drop = float(rng.uniform(*DROP_TIME))
        mu_after = plant.mu * (1.0 - float(rng.uniform(*DROP_FRACTION)))
    return Episode(set, index, x0, phases, plant, noise, bias, latency, ratio, t_drop, mu_after)


def _checked_sensors(sensors: str) -> str:
    if sensors not in SENSORS:
        raise ValueError(f"sensors must be one of {SENSORS}, not {sensors!r}")
    return sensors


def sensed(ep: Episode, sensors: str = "noisy") -> Episode:
    """The episode as the filters measure it (``SENSORS``): as drawn, or with no noise, bias
    or latency ("clean"; everything else the same draw)."""
    if _checked_sensors(sensors) == "noisy":
        return ep
    return replace(ep, noise=NO_NOISE, bias=(0.0, 0.0, 0.0), latency=0)


def episode_plant(vehicle, ep: Episode, kind: str = "single-track", car=None):
    """The car of an episode (``kind`` of ``sim.plants.PLANT_KINDS``; ``car`` the two-track
    car's numbers): a plant, or a function of time when the road's friction drops (the car
    before the drop for t < t_drop, the same car on the lower friction from t_drop on)."""
    before = make_plant(kind, vehicle, ep.plant, car)
    if ep.t_drop is None:
        return before
    after = before.with_friction(ep.mu_after)
    return lambda t: before if t < ep.t_drop else after


def _run_figures(x: np.ndarray, stopped: bool, e: Ellipse) -> dict:
    beta = x[:, 1]
    return {"spun": bool(stopped or np.max(np.abs(beta)) >= SPIN_BETA),
            "drift_s": float(np.count_nonzero(np.abs(beta) >= DRIFT_BETA) * PLANT_DT),
            "max_abs_beta": float(np.max(np.abs(beta))),
            "min_h": float(np.min(e.h(beta, x[:, 0])))}


def _campaign_car(vehicle_file: str | None):
    """The fixed filter whose car, ellipse and ranges an episode is drawn for."""
    return campaign_filter(None) if vehicle_file is None else car_filter("fixed", vehicle_file)


def run_episode(seed: int, index: int, set: str = "constant",
                filters: tuple[str, ...] = BASE_FILTERS, vehicle_file: str | None = None,
                plant: str = "single-track", sensors: str = "noisy") -> dict:
    """Run episode (set, seed, index) by the oracle and each filter; a flat dict of results.
    ``vehicle_file``: another car (its filters and scaled asks; module doc); ``plant``: the
    simulated car's kind (the same draws on either); ``sensors``: what the filters measure
    (``sensed``)."""
    filters = tuple(canonical(name) for name in filters)
    f = _campaign_car(vehicle_file)
    ep = sensed(draw_episode(f, seed, index, set), sensors)
    vehicle = vehicle_of(f)  # the numbers its C was generated with
    e = Ellipse(*(f.ellipse[k] for k in "abcd"))
    kind = plant
    plant = episode_plant(vehicle, ep, kind, car_for(kind, f))
    out = {"set": set, "index": index, "mu": ep.plant.mu, "mu_ratio": ep.mu_ratio,
           "T_delta": ep.plant.T_delta, "bias_r": ep.bias[0], "bias_beta": ep.bias[1],
           "latency": ep.latency, "t_drop": ep.t_drop, "mu_after": ep.mu_after}
    xs = oracle_run(ep.x0, plant, EPISODE_SECONDS, f.limits["delta_rate_max"])
    oracle = _run_figures(xs, bool(np.max(np.abs(xs[:, 1])) >= SPIN_BETA), e)
    out["oracle_saved"] = not oracle["spun"]
    out["oracle_drift_s"] = oracle["drift_s"]
    noise_seed = seed * 1_000_003 + index if set == "constant" else [seed, index, 1]
    # the intervention yardstick, the same for every filter: the default's recovery policy
    # and QP weights
    policy = RecoveryPolicy.of(f)
    weights = (f.gains["w_delta"], f.gains["w_tau"])
    for name in filters:
        filt, mode = named_filter(name, vehicle_file)
        if filt is not None and hasattr(filt, "reset"):
            filt.reset()  # a per-car state (the friction estimate) starts afresh each run
        wrapped = None if filt is None else SensorPath(filt, ep.bias, ep.latency)
        mu_estimate = (None if mode is None else ep.mu_at if mode == "true"
                       else (lambda t, m=mode: m))
        log = simulate(np.array(ep.x0), phased_ask(ep.phases)[0], DRIVER, plant, wrapped,
                       EPISODE_SECONDS, ep.noise, seed=noise_seed, actuator_state="command",
                       mu_estimate=mu_estimate)
        for key, value in _run_figures(log.x, log.stopped, e).items():
            out[f"{name}_{key}"] = value
        if filt is not None:
            out[f"{name}_max_slack"] = float(np.max(log.slack))
        for key, value in intervention_sums(log, policy, weights).items():
            out[f"{name}_iv_{key}"] = value
    return out


def episode_log(name: str, seed: int, index: int, set: str = "constant",
                vehicle_file: str | None = None, plant: str = "single-track",
                sensors: str = "noisy"):
    """The closed-loop Log of filter ``name`` (``named_filter``'s) on episode (set, seed,
    index), as ``run_episode`` runs it (the same car, driver, noise, bias and latency)."""
    f = _campaign_car(vehicle_file)
    ep = sensed(draw_episode(f, seed, index, set), sensors)
    plant = episode_plant(vehicle_of(f), ep, plant, car_for(plant, f))
    filt, mode = named_filter(name, vehicle_file)
    if filt is not None and hasattr(filt, "reset"):
        filt.reset()
    wrapped = None if filt is None else SensorPath(filt, ep.bias, ep.latency)
    mu_estimate = (None if mode is None else ep.mu_at if mode == "true"
                   else (lambda t, m=mode: m))
    noise_seed = seed * 1_000_003 + index if set == "constant" else [seed, index, 1]
    return simulate(np.array(ep.x0), phased_ask(ep.phases)[0], DRIVER, plant, wrapped,
                    EPISODE_SECONDS, ep.noise, seed=noise_seed, actuator_state="command",
                    mu_estimate=mu_estimate)


def run_campaign(n: int, seed: int = 0, set: str = "constant",
                 filters: tuple[str, ...] = BASE_FILTERS, executor: str = "serial",
                 workers: int = 2, progress: bool = False,
                 vehicle_file: str | None = None, plant: str = "single-track",
                 sensors: str = "noisy") -> list[dict]:
    """n episodes of one set; executor 'serial', 'process', or a Dask scheduler address;
    ``plant`` the simulated car's kind; ``sensors`` what the filters measure (``sensed``)."""
    _checked_sensors(sensors)  # before any worker starts
    filters = tuple(canonical(name) for name in filters)
    car_for(plant, _campaign_car(vehicle_file))  # a bad kind or a missing section fails here
    _campaign_car(vehicle_file)
    for name in filters:
        # build (and cache, compile) in this process before workers start
        named_filter(name, vehicle_file)
    indices = list(range(n))
    args = ([seed] * n, indices, [set] * n, [filters] * n, [vehicle_file] * n, [plant] * n,
            [sensors] * n)
    desc = f"campaign {set}"
    if executor == "serial":
        results = [run_episode(*a) for a in tqdm(list(zip(*args)), desc=desc,
                                                  disable=not progress)]
    elif executor == "process":
        with ProcessPoolExecutor(max_workers=workers) as pool:
            jobs = pool.map(run_episode, *args, chunksize=8)
            results = list(tqdm(jobs, total=n, desc=desc, disable=not progress))
    else:
        # Dask is an optional extra (pip install .[campaign]): only a --dask run needs it
        from distributed import Client, as_completed

        with Client(executor) as client:
            futures = client.map(run_episode, *args, pure=False)
            for _ in tqdm(as_completed(futures), total=n, desc=desc, disable=not progress):
                pass
            results = client.gather(futures)
    return sorted(results, key=lambda r: r["index"])


def filters_in(results: list[dict]) -> list[str]:
    """The filter names a campaign's results hold, in run order."""
    return [k[: -len("_spun")] for k in results[0] if k.endswith("_spun")]


def bin_of(ratio: float) -> str | None:
    for label, lo, hi in MU_RATIO_BINS:
        if lo <= ratio < hi:
            return label
    return None


def _rate(k: int, n: int) -> dict:
    lo, hi = wilson(k, n)
    return {"spun": int(k), "of": int(n), "rate": k / n if n else float("nan"),
            "wilson95": [lo, hi]}


# a blend-law build and the same build with [backup] law = "switch" (the campaign's names)
SWITCH_OF = {"fixed": "fixed-switch", "friction-aware": "friction-aware-switch"}


def drift_reference(names) -> str:
    """The filter whose drift time the others are held against: the switch law
    (``fixed-switch``) when it ran, else the one-step filter (``one-step``) when it ran, else
    ``fixed``."""
    for name in ("fixed-switch", ONE_STEP):
        if name in names:
            return name
    return "fixed"


def _paired_drift(results: list[dict], name: str, other: str) -> tuple[int, float, float]:
    """(episodes, name's mean drift s, other's) over the episodes neither filter spins (NaN
    drifts where there are none)."""
    both = [r for r in results if not r[f"{name}_spun"] and not r[f"{other}_spun"]]
    if not both:
        return 0, float("nan"), float("nan")
    return (len(both), float(np.mean([r[f"{name}_drift_s"] for r in both])),
            float(np.mean([r[f"{other}_drift_s"] for r in both])))


def summary_table(results: list[dict], reference: str | None = None) -> dict:
    """Per filter: spins among the oracle-saved and among all episodes (Wilson intervals), by
    friction bin (oracle-saved), and the mean drift time over the episodes neither it nor the
    reference filter (``drift_reference``) spins, beside the reference's on the same episodes."""
    names = filters_in(results)
    reference = drift_reference(names) if reference is None else reference
    saved = [r for r in results if r["oracle_saved"]]
    table = {"episodes": len(results), "oracle_saved": len(saved), "filters": {},
             "drift_reference": reference}
    for name in names:
        row = {"all": _rate(sum(r[f"{name}_spun"] for r in results), len(results)),
               "saved": _rate(sum(r[f"{name}_spun"] for r in saved), len(saved)),
               "saved_by_mu_ratio": {}}
        for label, _, _ in MU_RATIO_BINS:
            sel = [r for r in saved if bin_of(r["mu_ratio"]) == label]
            row["saved_by_mu_ratio"][label] = _rate(sum(r[f"{name}_spun"] for r in sel),
                                                    len(sel))
        if f"{reference}_spun" in results[0]:
            row["drift_episodes"], row["drift_s"], row["reference_drift_s"] = _paired_drift(
                results, name, reference)
        unspun = [r[f"{name}_drift_s"] for r in results if not r[f"{name}_spun"]]
        row["unspun_drift_s"] = float(np.mean(unspun)) if unspun else float("nan")
        switch = SWITCH_OF.get(name)
        if switch in names:  # the intervention issue's yardstick: its switch law, paired
            episodes, drift, switch_drift = _paired_drift(results, name, switch)
            row["switch_drift"] = {"reference": switch, "episodes": episodes,
                                   "drift_s": drift, "reference_drift_s": switch_drift}
        if f"{name}_iv_live_steps" in results[0]:
            row["intervention"] = intervention_figures(
                [{k: r[f"{name}_iv_{k}"] for k in INTERVENTION_SUMS} for r in results],
                [r[f"{name}_spun"] for r in results])
        table["filters"][name] = row
    return table


# the friction-aware filter's targets on the held-out episodes (docs/results.md, "Robustness campaign")
TARGET_CONSTANT, TARGET_BIN, TARGET_DROP, TARGET_DRIFT = 0.02, 0.05, 0.05, 0.8
# the intervention issue's campaign targets (docs/results.md, "Robustness campaign"): takeover
# share, switches per second, steering roughness, and drift against the same build with the
# switch law (the default when the issue was filed) on the episodes both keep
TARGET_TAKEOVER, TARGET_SWITCHES, TARGET_ROUGHNESS, TARGET_DRIFT_VS_SWITCH = 0.02, 1.0, 3.0, 0.95


def targets(tables: dict[str, dict]) -> dict:
    """For each filter: the issue's targets, met or not, with the numbers. ``tables`` maps a
    set name to its summary_table."""
    out = {}
    const, drop = tables.get("constant"), tables.get("drop")
    first = const or drop
    # without the driver in the run that target is not measured: no cell (the table's "–")
    driver = first["filters"].get("driver")
    for name in first["filters"]:
        if name == "driver":
            continue
        row = {} if driver is None else {
            "driver_spins_most": [driver["all"]["rate"], bool(driver["all"]["rate"] > 0.5)]}
        if const:
            f = const["filters"][name]
            row["constant_saved"] = [f["saved"]["rate"], f["saved"]["rate"] <= TARGET_CONSTANT]
            worst = max(b["rate"] for b in f["saved_by_mu_ratio"].values() if b["of"])
            row["worst_bin"] = [worst, worst <= TARGET_BIN]
            if "drift_s" in f and f["reference_drift_s"] > 0:
                ratio = f["drift_s"] / f["reference_drift_s"]
                row["drift_vs_reference"] = [ratio, bool(ratio >= TARGET_DRIFT)]
        if drop:
            f = drop["filters"][name]
            row["drop_saved"] = [f["saved"]["rate"], f["saved"]["rate"] <= TARGET_DROP]
        out[name] = row
    return out


def intervention_targets(tables: dict[str, dict]) -> dict:
    """Per set and filter (those with intervention figures, the driver's aside): the
    intervention issue's campaign targets, met or not, with the numbers; the drift against
    the switch law where that build ran beside it."""
    out = {}
    for set_name, t in tables.items():
        for name, f in t["filters"].items():
            iv = f.get("intervention")
            if iv is None or name == "driver":
                continue
            row = {"takeover": [iv["takeover"], bool(iv["takeover"] <= TARGET_TAKEOVER)],
                   "switches": [iv["switches_per_s"],
                                bool(iv["switches_per_s"] <= TARGET_SWITCHES)],
                   "steer_roughness": [iv["steer_roughness"],
                                       bool(iv["steer_roughness"] <= TARGET_ROUGHNESS)]}
            sw = f.get("switch_drift")
            if sw and sw["reference_drift_s"] > 0:
                ratio = sw["drift_s"] / sw["reference_drift_s"]
                row["drift_vs_switch"] = [ratio, bool(ratio >= TARGET_DRIFT_VS_SWITCH)]
            out.setdefault(set_name, {})[name] = row
    return out


def intervention_targets_markdown(tables: dict[str, dict]) -> str:
    keys = ("takeover", "switches", "steer_roughness", "drift_vs_switch")
    heads = (f"takeover ≤ {100 * TARGET_TAKEOVER:.0f} %", f"switches ≤ {TARGET_SWITCHES:g} /s",
             f"steering roughness ≤ {TARGET_ROUGHNESS:g}×",
             f"drift ≥ {100 * TARGET_DRIFT_VS_SWITCH:.0f} % of its switch law's")
    lines = ["| set | filter | " + " | ".join(heads) + " |", "|---|---|" + "---|" * len(keys)]
    shown = {"takeover": lambda v: f"{100 * v:.1f} %", "switches": lambda v: f"{v:.2f} /s",
             "steer_roughness": lambda v: f"{v:.2f}×",
             "drift_vs_switch": lambda v: f"{100 * v:.0f} %"}
    for set_name, rows in intervention_targets(tables).items():
        for name, row in rows.items():
            lines.append(f"| {set_name} | {name} | " + " | ".join(_target_cells(row, keys, shown))
                         + " |")
    return "\n".join(lines)


def _target_cells(row: dict, keys, shown: dict) -> list[str]:
    """A targets row's cells: each key's value as ``shown[key]`` writes it, and met or missed
    ("–" where the row has no such target)."""
    cells = []
    for k in keys:
        if k not in row:
            cells.append("–")
            continue
        value, ok = row[k]
        cells.append(f"{shown[k](value)} {'met' if ok else 'missed'}")
    return cells


def _pct(c: dict) -> str:
    if not c["of"]:
        return "–"
    lo, hi = c["wilson95"]
    return f"{c['spun']}/{c['of']} ({100 * c['rate']:.1f} %, {100 * lo:.1f}–{100 * hi:.1f})"


def markdown(tables: dict[str, dict]) -> str:
    """The campaign's tables in markdown: one row per filter and set."""
    lines = ["| set | filter | spun, oracle-saved (95 % Wilson) | spun, all | "
             + " | ".join(f"saved, μ ratio {label}" for label, _, _ in MU_RATIO_BINS)
             + " | drift s (the reference's), both unspun |",
             "|---|---|---|---|" + "---|" * len(MU_RATIO_BINS) + "---|"]
    for set_name, t in tables.items():
        for name, f in t["filters"].items():
            bins = " | ".join(_pct(b) for b in f["saved_by_mu_ratio"].values())
            drift = (f"{f['drift_s']:.2f} ({f['reference_drift_s']:.2f}), n={f['drift_episodes']}"
                     if "drift_s" in f and f["drift_episodes"] else "–")
            lines.append(f"| {set_name} ({t['oracle_saved']}/{t['episodes']} oracle-saved) | "
                         f"{name} | {_pct(f['saved'])} | {_pct(f['all'])} | {bins} | {drift} |")
    return "\n".join(lines)


def intervention_markdown(tables: dict[str, dict]) -> str:
    """What a driver feels of each filter (``sim.metrics``): one row per set and filter."""
    lines = ["| set | filter | takeover | switches /s | steering roughness | torque roughness | "
             "angle jitter rad | mean correction | drift s (all unspun) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for set_name, t in tables.items():
        for name, f in t["filters"].items():
            iv = f.get("intervention")
            if iv is None or name == "driver":
                continue
            lines.append(f"| {set_name} | {name} | {100 * iv['takeover']:.1f} % | "
                         f"{iv['switches_per_s']:.2f} | {iv['steer_roughness']:.2f}× | "
                         f"{iv['torque_roughness']:.2f}× | {iv['angle_jitter_rad']:.2e} | "
                         f"{iv['mean_correction']:.2f} | {f.get('unspun_drift_s', float('nan')):.2f} |")
    return "\n".join(lines)


def targets_markdown(tables: dict[str, dict]) -> str:
    rows = targets(tables)
    keys = ("constant_saved", "worst_bin", "drop_saved", "driver_spins_most",
            "drift_vs_reference")
    heads = ("constant ≤ 2 %", "worst bin ≤ 5 %", "drop ≤ 5 %", "driver alone spins most",
             f"drift ≥ 80 % of {next(iter(tables.values()))['drift_reference']}'s")
    lines = ["| filter | " + " | ".join(heads) + " |", "|---|" + "---|" * len(keys)]
    shown = {k: (lambda v: f"{v:.2f}×") if k == "drift_vs_reference"
             else (lambda v: f"{100 * v:.1f} %") for k in keys}
    for name, row in rows.items():
        lines.append(f"| {name} | " + " | ".join(_target_cells(row, keys, shown)) + " |")
    return "\n".join(lines)


def write_report(results: list[dict], out: Path, label: str) -> dict:
    """The episodes (JSON, CSV) and the summary of one campaign set."""
    out.mkdir(parents=True, exist_ok=True)
    table = summary_table(results)
    (out / f"{label}.json").write_text(json.dumps({"summary": table, "episodes": results},
                                                  indent=1) + "\n")
    with open(out / f"{label}.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(results[0]))
        writer.writeheader()
        writer.writerows(results)
    return table


def run_sets(sets, episodes: dict[str, int], seed: int, filters, executor: str = "serial",
             workers: int = 2, out: Path | None = None, progress: bool = False,
             vehicle_file: str | None = None, plant: str = "single-track",
             sensors: str = "noisy") -> str:
    """Run each set (``episodes[set]`` episodes of ``seed``) by the oracle and the filters, on
    the default car or ``vehicle_file``'s, simulated by the ``plant`` kind of car, the filters
    measuring by ``sensors`` (``sensed``); write each set's episodes and the summary (JSON,
    markdown) into ``out``; return the markdown: the table, the targets and the wall time."""
    import time  # the wall time of the whole run is part of the report

    t0 = time.perf_counter()
    retired = [name for name in filters if canonical(name) != name]
    if retired:
        print(f"campaign: {', '.join(retired)} read as "
              f"{', '.join(canonical(n) for n in retired)} (the retired names of the one-step "
              "filter; accepted for one release)", flush=True)
    filters = [canonical(name) for name in filters]
    tables = {}
    for name in sets:
        n = episodes[name]
        car = f" on {vehicle_file}" if vehicle_file else ""
        print(f"campaign {name}: {n} episodes, seed {seed}, filters {', '.join(filters)}{car}, "
              f"{plant} plant, {sensors} sensors, on {executor}", flush=True)
        results = run_campaign(n, seed, name, tuple(filters), executor, workers, progress,
                               vehicle_file, plant, sensors)
        tables[name] = (write_report(results, out, f"campaign-{name}") if out is not None
                        else summary_table(results))
    wall = time.perf_counter() - t0
    text = (markdown(tables) + "\n\n" + intervention_markdown(tables) + "\n\n"
            + targets_markdown(tables) + "\n\n" + intervention_targets_markdown(tables)
            + f"\n\n{' + '.join(f'{episodes[s]} {s}' for s in sets)} episodes, seed {seed}"
              + (f", vehicle {vehicle_file}" if vehicle_file else "") + f", {plant} plant, "
              f"{sensors} sensors, {executor} ({workers} workers): {wall:.0f} s wall time\n")
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "campaign-summary.json").write_text(json.dumps(
            {"tables": tables, "targets": targets(tables),
             "intervention_targets": intervention_targets(tables), "seed": seed, "wall_s": wall,
             "vehicle_file": vehicle_file, "plant": plant, "sensors": sensors},
            indent=1) + "\n")
        (out / "campaign-summary.md").write_text(text)
    return text
