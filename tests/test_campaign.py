"""The robustness campaign: the filter cuts spin-outs on fixed-seed episodes, the same seed
gives the same numbers serially, on processes and on Dask, and the campaign's pieces (the
oracle, the friction drop, the sensor path's bias and latency, the friction bins) do what they
say."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from slipguard.bindings.filter import SafetyFilter
from slipguard.campaign import (MU_RATIO_BINS, available_filters, canonical, named_filter,
                                bin_of, campaign_filter, draw_episode, episode_log,
                                episode_plant, intervention_targets,
                                intervention_targets_markdown, run_campaign, run_episode,
                                sensed, summary_table, targets, targets_markdown)
from slipguard.cli import build_parser
from slipguard.sim.metrics import INTERVENTION_SUMS
from slipguard.sim.loop import SPIN_BETA
from slipguard.sim.oracle import oracle_run, oracle_saves
from slipguard.sim.plant import PLANT_DT, Plant
from slipguard.sim.sensors import SensorPath, Smoothed
from slipguard.stats import wilson
from slipguard.symbolic.plant import PlantParams
from slipguard.vehicles.config import load_vehicle

N, SEED = 48, 5  # 48 episodes serially (oracle, driver alone, two filters): ~9 s on one core
N_EXECUTORS = 6  # the executor comparisons rerun the first few of them
FILTERS = ("driver", "one-step", "fixed")


@pytest.fixture(scope="module")
def serial():
    return run_campaign(N, SEED, filters=FILTERS)


@pytest.fixture(scope="module")
def car():
    f = campaign_filter(None)
    return f, load_vehicle(f.vehicle_file).vehicle


@pytest.mark.slow
def test_process_pool_matches_serial(serial):
    assert run_campaign(N_EXECUTORS, SEED, filters=FILTERS, executor="process",
                        workers=2) == serial[:N_EXECUTORS]


@pytest.mark.slow
def test_drop_set_process_pool_matches_serial():
    names = available_filters()  # the friction-aware filter too when the tree has it
    one = run_campaign(2, SEED, "drop", filters=names)
    assert run_campaign(2, SEED, "drop", filters=names, executor="process", workers=2) == one


@pytest.mark.slow
def test_dask_cluster_matches_serial(serial):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        assert (run_campaign(N_EXECUTORS, SEED, filters=FILTERS,
                             executor=cluster.scheduler_address) == serial[:N_EXECUTORS])


@pytest.mark.slow
def test_summary_counts(serial):
    table = summary_table(serial)
    assert table["episodes"] == N
    saved = table["oracle_saved"]
    assert 0 < saved <= N
    for name in FILTERS:
        row = table["filters"][name]
        assert row["all"]["of"] == N and row["saved"]["of"] == saved  # exact: integer
        assert row["saved"]["spun"] <= row["all"]["spun"]
        assert sum(b["of"] for b in row["saved_by_mu_ratio"].values()) == saved  # exact: integer
        assert sum(b["spun"] for b in row["saved_by_mu_ratio"].values()) == row["saved"]["spun"]
    assert table["filters"]["driver"]["all"]["spun"] >= 1  # the random drivers are aggressive


def _episode(k: int, spun: dict[str, bool], drift: dict[str, float], takeover: int) -> dict:
    """A made-up episode row with the keys summary_table reads, 100 live steps per filter."""
    row = {"index": k, "oracle_saved": True, "mu_ratio": 1.0}
    for name in spun:
        row.update({f"{name}_spun": spun[name], f"{name}_drift_s": drift[name]})
        sums = {key: 0.0 for key in INTERVENTION_SUMS}
        sums.update(live_steps=100, takeover_steps=takeover if name == "fixed" else 0,
                    live_s=0.5)
        row.update({f"{name}_iv_{key}": value for key, value in sums.items()})
    return row


def test_intervention_targets_pair_the_switch_law_on_the_episodes_both_keep():
    """The intervention issue's targets as the campaign prints them: the takeover share and
    the drift against the same build's switch law over the episodes neither spins."""
    # (fixed spun, its switch law spun, fixed's drift s, the switch law's) per episode
    draws = [(False, False, 2.0, 4.0), (False, True, 9.0, 0.0), (True, False, 0.0, 9.0),
             (False, False, 4.0, 4.0)]
    eps = [_episode(k, {"fixed": a, "fixed-switch": b}, {"fixed": da, "fixed-switch": db}, 1)
           for k, (a, b, da, db) in enumerate(draws)]
    table = summary_table(eps)
    sw = table["filters"]["fixed"]["switch_drift"]
    assert (sw["reference"], sw["episodes"]) == ("fixed-switch", 2)  # exact: episodes 0, 3
    assert (sw["drift_s"], sw["reference_drift_s"]) == pytest.approx((3.0, 4.0), rel=1e-12)
    rows = intervention_targets({"constant": table})["constant"]
    ratio, met = rows["fixed"]["drift_vs_switch"]
    assert ratio == pytest.approx(0.75, rel=1e-12) and not met
    share, met = rows["fixed"]["takeover"]
    assert share == pytest.approx(0.01, rel=1e-12) and met  # 4 of 400 steps
    assert "drift_vs_switch" not in rows["fixed-switch"]  # it is the yardstick
    text = intervention_targets_markdown({"constant": table})
    assert "| constant | fixed | 1.0 % met |" in text and "75 % missed" in text


@pytest.mark.slow
def test_filter_cuts_spins_to_a_third(serial):
    """docs/results.md's claim in kind: on these 48 fixed-seed episodes (with sensor bias and
    latency) the one-step filter's spins are at most a third of the unfiltered ones, and the
    default (look-ahead, fixed) filter's at most a tenth of the one-step filter's, its drift cut
    by its torque ceiling but at least a third of the one-step filter's (measured: driver 46,
    one-step 9, fixed 0; drift 2.21 s against 5.57 s; the oracle saves all 48)."""
    table = summary_table(serial)["filters"]
    assert table["driver"]["all"]["spun"] >= N // 2  # the drivers do spin the car alone
    assert 3 * table["one-step"]["all"]["spun"] <= table["driver"]["all"]["spun"], table
    assert 10 * table["fixed"]["all"]["spun"] <= table["one-step"]["all"]["spun"], table
    assert table["fixed"]["drift_s"] >= table["fixed"]["reference_drift_s"] / 3, table


def test_bins_count_correctly():
    assert [bin_of(x) for x in (0.8, 0.85, 0.8999, 0.9, 0.99, 1.0, 1.1, 1.2)] == [
        "0.8-0.9", "0.8-0.9", "0.8-0.9", "0.9-1.0", "0.9-1.0", "1.0-1.2", "1.0-1.2", "1.0-1.2"]
    assert bin_of(0.79) is None and bin_of(1.21) is None
    # hand-made results: 2 episodes per bin, one oracle-hopeless; the fixed filter spins one
    rows = []
    for i, ratio in enumerate((0.81, 0.89, 0.91, 0.95, 1.05, 1.2)):
        rows.append({"index": i, "mu_ratio": ratio, "oracle_saved": i != 1,
                     "driver_spun": True, "driver_drift_s": 1.0,
                     "fixed_spun": i == 3, "fixed_drift_s": 4.0})
    t = summary_table(rows)
    bins = t["filters"]["fixed"]["saved_by_mu_ratio"]
    assert [(bins[label]["spun"], bins[label]["of"]) for label, _, _ in MU_RATIO_BINS] == [
        (0, 1), (1, 2), (0, 2)]
    assert t["filters"]["fixed"]["all"]["spun"] == 1 and t["oracle_saved"] == 5
    assert t["filters"]["driver"]["drift_episodes"] == 0  # the driver spins every episode
    assert t["filters"]["fixed"]["drift_episodes"] == 5  # no one-step run: fixed is the reference
    assert t["drift_reference"] == "fixed"
    assert t["filters"]["fixed"]["drift_s"] == pytest.approx(4.0)
    ok = targets({"constant": t})["fixed"]
    assert ok["constant_saved"][1] is False and ok["worst_bin"][0] == pytest.approx(0.5)
    assert ok["driver_spins_most"] == [1.0, True]  # exact: integer ratio
    # a run without the driver has no such target: the targets table shows "–", not "nan"
    alone = [{k: v for k, v in row.items() if not k.startswith("driver")} for row in rows]
    assert "driver_spins_most" not in targets({"constant": summary_table(alone)})["fixed"]
    assert "nan" not in targets_markdown({"constant": summary_table(alone)})
    # with the one-step filter in the run, it is the drift reference
    for row in rows:
        row.update({"one-step_spun": False, "one-step_drift_s": 2.0})
    t = summary_table(rows)
    assert t["drift_reference"] == "one-step"
    assert t["filters"]["fixed"]["reference_drift_s"] == pytest.approx(2.0)
    ratio, met = targets({"constant": t})["fixed"]["drift_vs_reference"]
    assert ratio == pytest.approx(2.0) and met is True


def test_wilson_interval():
    """The 95 % Wilson score interval against published values, and at both ends."""
    lo, hi = wilson(182, 1000)
    assert lo == pytest.approx(0.1593, abs=1e-4) and hi == pytest.approx(0.2071, abs=1e-4)
    assert wilson(0, 50)[0] == pytest.approx(0.0, abs=1e-15)
    assert wilson(0, 50)[1] == pytest.approx(0.0714, abs=1e-4)
    assert wilson(50, 50)[1] == pytest.approx(1.0)


def test_oracle_saves_a_recoverable_start_and_not_a_hopeless_one(car):
    f, vehicle = car
    plant = Plant(vehicle, PlantParams(mu=f.vehicle["mu"], delta_max=f.envelope["delta_max"]))
    rate = f.limits["delta_rate_max"]
    # a mild slide inside the set, wrong-way steer and drive torque: countersteer recovers it
    easy = (0.4, -0.3, 7.0, 0.1, 300.0)
    assert oracle_saves(easy, plant, 4.0, rate)
    xs = oracle_run(easy, plant, 4.0, rate)
    assert abs(xs[-1, 1]) < 0.3  # it settled, not just survived
    # already at 1.1 rad of sideslip, yawing hard into the spin, steered the wrong way
    hopeless = (2.5, 1.1, 8.0, -0.5, 900.0)
    assert not oracle_saves(hopeless, plant, 4.0, rate)
    assert np.max(np.abs(oracle_run(hopeless, plant, 4.0, rate)[:, 1])) >= SPIN_BETA


def test_oracle_steers_at_the_rate_limit(car):
    f, vehicle = car
    plant = Plant(vehicle, PlantParams(mu=f.vehicle["mu"], delta_max=f.envelope["delta_max"]))
    rate = 2.0  # slow enough that the limit binds for many ticks
    xs = oracle_run((0.5, -0.2, 7.0, 0.0, 0.0), plant, 0.1, rate)  # r > 0: steer to -delta_max
    # ideal actuators: the angle follows the command, which moves rate * dt per tick
    assert xs[1:6, 3] == pytest.approx(-rate * PLANT_DT * np.arange(1, 6), abs=1e-9)


def test_drop_happens_at_the_drawn_time(car):
    f, vehicle = car
    ep = draw_episode(f, SEED, 3, "drop")
    assert 2.0 <= ep.t_drop <= 5.0
    assert 0.65 * ep.plant.mu - 1e-12 <= ep.mu_after <= 0.90 * ep.plant.mu + 1e-12
    plant = episode_plant(vehicle, ep)
    tick = np.ceil(ep.t_drop / PLANT_DT)  # the first tick at or after the drop
    before, after = (tick - 1) * PLANT_DT, tick * PLANT_DT
    assert plant(before).params.mu == pytest.approx(ep.plant.mu)
    assert plant(after).params.mu == pytest.approx(ep.mu_after)
    assert plant(0.0) is plant(before) and plant(after) is plant(7.9)
    assert ep.mu_at(before) == pytest.approx(ep.plant.mu)
    assert ep.mu_at(after) == pytest.approx(ep.mu_after)
    # the constant set never drops; the drop set's car is otherwise drawn like any other
    assert draw_episode(f, SEED, 3).t_drop is None
    assert isinstance(episode_plant(vehicle, draw_episode(f, SEED, 3)), Plant)


def test_draws_within_their_ranges(car):
    f, _ = car
    for i in range(40):
        ep = draw_episode(f, SEED, i, "drop" if i % 2 else "constant")
        assert abs(ep.bias[0]) <= 0.005 and abs(ep.bias[1]) <= 0.02
        assert ep.bias[2] == 0.0  # exact: pass-through
        assert ep.latency in (1, 2)
        assert 0.8 <= ep.mu_ratio <= 1.2
        assert ep.plant.mu == pytest.approx(f.vehicle["mu"] * ep.mu_ratio)


class _Recorder:
    """A stand-in filter that records what it is given."""

    dt = PLANT_DT

    def __init__(self):
        self.seen = []

    def step(self, x, u_des, **kw):
        self.seen.append((np.array(x), kw))
        return np.asarray(u_des), None


def test_smoothed_measurements_are_a_first_order_lag():
    """``smoothed:TAU:BASE``: r, beta, V after x_hat += dt / (tau + dt) (x - x_hat), started at
    the first measurement; delta, tau and the keywords as given; reset restarts; tau = 0
    hands the measurement through."""
    inner = _Recorder()
    smooth = Smoothed(inner, 0.02)
    gain = PLANT_DT / (0.02 + PLANT_DT)
    meas = [np.array([0.1 * k, -0.02 * k, 7.0 + k, 0.01 * k, 50.0 * k]) for k in range(5)]
    for m in meas:
        smooth.step(m, np.zeros(2), mu=0.3)
    want = meas[0][:3].copy()
    for k, (seen, kw) in enumerate(inner.seen):
        if k:
            want = want + gain * (meas[k][:3] - want)
        assert seen[:3] == pytest.approx(want, rel=1e-15, abs=1e-15)
        assert np.array_equal(seen[3:], meas[k][3:]) and kw == {"mu": 0.3}  # exact: pass-through
    smooth.reset()
    smooth.step(meas[4], np.zeros(2))
    assert np.array_equal(inner.seen[-1][0], meas[4])  # exact: pass-through (restarted)
    through = _Recorder()
    unsmoothed = Smoothed(through, 0.0)
    for m in meas:
        unsmoothed.step(m, np.zeros(2))
    assert all(np.array_equal(a, m) for (a, _), m in zip(through.seen, meas))  # exact: pass-through
    with pytest.raises(ValueError, match="tau"):
        Smoothed(inner, -0.01)
    with pytest.raises(ValueError, match="smoothed"):
        named_filter("smoothed:0.02:one-step")


@pytest.mark.parametrize("latency", [1, 2])
def test_bias_and_latency_applied_as_drawn(latency):
    inner = _Recorder()
    path = SensorPath(inner, bias=(0.005, -0.02, 0.0), latency=latency)
    meas = [np.array([0.1 * k, 0.01 * k, 7.0 + k, -0.1 * k, 100.0 * k]) for k in range(6)]
    for m in meas:
        path.step(m, np.zeros(2), mu=0.3)
    for k, (seen, kw) in enumerate(inner.seen):
        old = meas[max(0, k - latency)]
        assert seen[:3] == pytest.approx(old[:3] + np.array([0.005, -0.02, 0.0]))
        assert seen[3:] == pytest.approx(meas[k][3:])  # the host's own commands, not delayed
        assert kw == {"mu": 0.3}  # exact: pass-through


def test_sensor_path_in_the_campaign_loop(car):
    """A run with the campaign's sensor path matches the bare filter fed the delayed, biased
    measurement by hand (the same noise seed)."""
    f, vehicle = car
    bare = SafetyFilter()
    x = np.array([0.3, -0.2, 7.0, 0.0, 300.0])
    wrapped = SensorPath(bare, bias=(0.0, 0.02, 0.0), latency=2)
    for k in range(3):
        u, _ = wrapped.step(x + k * 0.01, np.array([0.0, 100.0]))
    ref, _ = bare.step(np.concatenate([x[:3] + 0.01 + np.array([0.0, 0.02, 0.0]),
                                       (x + 0.02)[3:]]), np.array([0.0, 100.0]))
    assert u == pytest.approx(ref)


def test_clean_sensors_are_the_same_episode_measured_exactly(car):
    """``--sensors clean``: the same draw of car, driver and start, no noise, bias or latency;
    the filter is handed the true state at every tick, and the noisy run differs."""
    f, _ = car
    ep = draw_episode(f, SEED, 3, "drop")
    clean = sensed(ep, "clean")
    assert (clean.x0, clean.phases, clean.plant, clean.t_drop, clean.mu_after) == (
        ep.x0, ep.phases, ep.plant, ep.t_drop, ep.mu_after)  # exact: pass-through (the draw)
    assert (clean.bias, clean.latency, clean.noise.std) == (
        (0.0, 0.0, 0.0), 0, (0.0,) * 5)  # exact: structural-zero (the clean constants)
    assert sensed(ep, "noisy") is ep
    with pytest.raises(ValueError, match="sensors"):
        sensed(ep, "quiet")
    # r, beta, V as the car has them (delta and tau are the host's commands, as in every run:
    # actuator_state="command")
    log = episode_log("fixed", SEED, 3, "drop", sensors="clean")
    assert np.array_equal(log.x_meas[:, :3], log.x[:, :3])  # exact: pass-through (no noise)
    noisy = episode_log("fixed", SEED, 3, "drop")
    assert not np.allclose(noisy.x_meas[:, :3], noisy.x[:, :3])
    row = run_episode(SEED, 3, "drop", ("fixed",), sensors="clean")
    assert (row["bias_r"], row["bias_beta"],
            row["latency"]) == (0.0, 0.0, 0)  # exact: structural-zero
    args = build_parser().parse_args(["campaign", "--sensors", "clean"])
    assert args.sensors == "clean"


def test_cli_options_reach_the_campaign():
    args = build_parser().parse_args(["campaign", "--set", "drop", "--filters",
                                      "driver,fixed:0.5,sched-0.24", "--drop-episodes", "7"])
    assert (args.set, args.filters, args.drop_episodes) == ("drop", "driver,fixed:0.5,sched-0.24",
                                                            7)  # exact: parsed


def test_friction_aware_by_name():
    assert "friction-aware" in available_filters()
    one = run_episode(SEED, 0, "drop", ("friction-aware",))
    again = run_episode(SEED, 0, "drop", ("friction-aware",))
    assert one == again  # exact: same-machine (reset() between runs: the same numbers)


def test_retired_names_are_read_as_the_one_step_filter():
    """``bounded`` and ``bounded-...`` (the retired campaign names) name the one-step filter's
    builds; every other name is itself."""
    assert canonical("bounded") == "one-step"
    assert canonical("bounded-sched-0.24") == "one-step-sched-0.24"
    assert canonical("fixed-switch") == "fixed-switch" and canonical("paper") == "paper"
    assert named_filter("bounded")[0] is named_filter("one-step")[0]
    assert named_filter("bounded-sched-true") == named_filter("one-step-sched-true")


def test_horizon_names_write_a_file_with_that_look_ahead(tmp_path):
    """``horizon:T:N[:METHOD]`` is the default vehicle file with a T s rollout in N stages
    (of the integrator METHOD where given) and nothing else changed (the previous default,
    ``horizon:1.5:30``, runs beside today's by it); its friction-aware name adds the scheduled
    and friction-aware builds; a malformed name is refused."""
    from slipguard.sim.variants import horizon_variant
    base = load_vehicle()
    old = load_vehicle(horizon_variant("horizon:1.5:30", tmp_path), base.envelope_path)
    assert (old.backup.horizon, old.backup.stages) == (1.5, 30)  # exact: parsed
    assert old.backup.horizon != base.backup.horizon  # exact: parsed
    assert {k: v for k, v in dataclasses.asdict(old.backup).items() if k not in ("horizon", "stages")} == {
        k: v for k, v in dataclasses.asdict(base.backup).items() if k not in ("horizon", "stages")}  # exact: parsed
    assert (old.vehicle, old.d_margin, old.d_margin_fixed) == (base.vehicle, base.d_margin,
                                                               base.d_margin_fixed)  # exact: parsed
    fa = load_vehicle(horizon_variant("friction-aware-horizon:0.75:15", tmp_path),
                      base.envelope_path)
    assert fa.friction_aware and fa.scheduled and fa.backup.stages == 15
    assert old.prefix != fa.prefix != base.prefix
    other = "rk3" if base.backup.integrator == "rk4" else "rk4"  # exact: parsed
    method = load_vehicle(horizon_variant(f"horizon:1.0:20:{other}", tmp_path),
                          base.envelope_path)
    assert (method.backup.horizon, method.backup.stages, method.backup.integrator) == (
        1.0, 20, other)  # exact: parsed
    assert old.backup.integrator == base.backup.integrator  # exact: parsed (not given: the file's)
    for bad in ("horizon:1.5", "horizon:1.5:30:2", "horizon:1.0:20:rk5", "horizon:1:2:rk3:x"):
        with pytest.raises(ValueError, match="horizon:T:N"):
            horizon_variant(bad, tmp_path)
