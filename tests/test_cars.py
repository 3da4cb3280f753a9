"""Cars that are not MARTY (vehicles/cars/): their tire rule, their filters, the campaign's asks.

The rule (vehicles/tire.py) is checked against an independent computation on the magic formula
itself: the slope at zero slip by central differences, the peak by a dense search. The campaign's
draws scale with the car and are MARTY's to the last bit on MARTY.
"""
from __future__ import annotations

import numpy as np
import pytest

from conftest import random_states
from slipguard import campaign
from slipguard.vehicles.config import VEHICLES_DIR, Ellipse, load_vehicle
from slipguard.vehicles.errors import VehicleFileError
from slipguard.vehicles.tire import MagicFormula

CARS = sorted((VEHICLES_DIR / "cars").glob("*.toml"))
PLACEHOLDER = Ellipse(1.0, 0.0, 1.0, 1.0)  # the rule does not read the ellipse


def test_there_are_two_cars_unlike_marty():
    marty = load_vehicle().vehicle
    assert len(CARS) >= 2
    for path in CARS:
        v = load_vehicle(path, ellipse=PLACEHOLDER).vehicle
        # another mass, weight split and tire than MARTY's
        assert abs(v.m / marty.m - 1) > 0.1
        assert abs(v.lr / v.wheelbase - marty.lr / marty.wheelbase) > 0.1
        assert abs(v.Cf / v.Fz_f - marty.Cf / marty.Fz_f) > 1.0 and v.mu > 3 * marty.mu
        assert "CommonRoad" in path.read_text()  # the source is in the file


def formula(alpha, Fz, C, mu_y, E, k_y):
    """The pure lateral magic formula, written here from its definition (not tire.py's)."""
    B = k_y / (C * mu_y)
    x = B * alpha
    return mu_y * Fz * np.sin(C * np.arctan(x - E * (x - np.arctan(x))))


@pytest.mark.parametrize("path", CARS, ids=lambda p: p.stem)
def test_the_tire_rule_against_the_formula(path):
    """Cf, Cr: the axle's two tires' slope at zero slip at the static load (central differences
    of the formula, 1e-6 relative); mu: the formula's peak over the load (a search on a 1e-6 rad
    grid, 1e-9 relative). Also the tire module's own formula, against this one."""
    import tomllib  # the file's own [tire] numbers, read independently of vehicles/config.py

    config = load_vehicle(path, ellipse=PLACEHOLDER)
    v, tire = config.vehicle, config.tire
    t = tomllib.loads(path.read_text())["tire"]
    coeffs = (t["p_cy1"], t["p_dy1"], t["p_ey1"], abs(t["p_ky1"]))
    step, alphas = 1e-6, np.arange(0.0, 0.6, 1e-6)
    for C_axle, Fz_axle in ((v.Cf, v.Fz_f), (v.Cr, v.Fz_r)):
        per_tire = Fz_axle / 2
        slope = (formula(step, per_tire, *coeffs) - formula(-step, per_tire, *coeffs)) / (2 * step)
        assert C_axle == pytest.approx(2 * slope, rel=1e-6)
        peak = formula(alphas, per_tire, *coeffs).max()
        assert v.mu == pytest.approx(peak / per_tire, rel=1e-9)
        for alpha in (-0.3, -0.01, 0.02, 0.15, 0.5):
            assert -tire.lateral_force(alpha, per_tire) == pytest.approx(
                formula(alpha, per_tire, *coeffs), rel=1e-12)


def test_one_home_for_the_tire_numbers(tmp_path):
    text = CARS[0].read_text()
    both = tmp_path / "both.toml"
    both.write_text(text.replace("[vehicle]\n", "[vehicle]\nCf = 100000.0\n", 1))
    with pytest.raises(VehicleFileError, match="come from \\[tire\\]"):
        load_vehicle(both, ellipse=PLACEHOLDER)
    flat = tmp_path / "flat.toml"
    flat.write_text(text.replace("p_cy1 = 1.3507", "p_cy1 = 2.5"))
    with pytest.raises(VehicleFileError, match="p_cy1"):
        load_vehicle(flat, ellipse=PLACEHOLDER)
    other = tmp_path / "other.toml"
    other.write_text(text.replace('model = "magic-formula"', 'model = "brush"'))
    with pytest.raises(VehicleFileError, match="magic-formula"):
        load_vehicle(other, ellipse=PLACEHOLDER)


@pytest.mark.slow
def test_the_campaign_asks_scale_with_the_car_and_are_martys_on_marty():
    marty = campaign.campaign_filter(None)
    assert campaign.ask_scales(marty) == (1.0, 1.0, 1.0)  # exact: same-machine (x / x)
    car = campaign.car_filter("fixed", str(CARS[0]))
    speed, steer, torque = campaign.ask_scales(car)
    v = car.vehicle
    assert speed == pytest.approx(car.envelope["v_ref"] / marty.envelope["v_ref"], rel=1e-15)
    assert steer == pytest.approx(car.envelope["delta_max"] / marty.envelope["delta_max"],
                                  rel=1e-15)
    mine = load_vehicle(CARS[0], ellipse=PLACEHOLDER).vehicle.tau_friction_limit
    assert torque == pytest.approx(mine / load_vehicle().vehicle.tau_friction_limit, rel=1e-14)
    for k in range(20):
        ep, ref = campaign.draw_episode(car, 1, k), campaign.draw_episode(marty, 1, k)
        assert 6.0 * speed <= ep.x0[2] <= 8.0 * speed
        assert 0.0 <= ep.x0[4] <= 500.0 * torque
        for _, hw, tq in ep.phases:
            assert 500.0 * torque <= tq <= 900.0 * torque and abs(hw) <= 3.0 * steer
        assert 6.0 <= ref.x0[2] <= 8.0 and all(500.0 <= p[2] <= 900.0 for p in ref.phases)


@pytest.mark.slow
def test_a_car_campaign_runs_its_own_filters():
    """A few episodes on another car: its filters are built from its file (its envelope, its
    numbers), every result is there, and the oracle's countersteer is the yardstick."""
    path = str(CARS[0])
    # the fixed build only: each further build of a car is another compile (the campaigns in
    # docs/cars.md ran all of CAR_FILTERS)
    results = campaign.run_campaign(4, seed=3, filters=("driver", "fixed"), vehicle_file=path)
    assert [r["index"] for r in results] == [0, 1, 2, 3]
    fixed = campaign.car_filter("fixed", path)
    assert fixed.name == load_vehicle(path, ellipse=PLACEHOLDER).name
    assert fixed.vehicle["mu"] == pytest.approx(1.0489, rel=1e-15)
    for r in results:
        assert {"driver_spun", "fixed_spun", "oracle_saved"} <= set(r)
        assert r["mu"] == pytest.approx(1.0489 * r["mu_ratio"], rel=1e-12)


def test_the_papers_scenarios_scale_with_the_car():
    """The scenarios' asks are MARTY's times the car's scales (exactly MARTY's on MARTY), and on
    another car the default filter keeps the initiation the driver alone spins."""
    from slipguard.sim.runs import run_scenario
    from slipguard.sim.scaling import ask_scales, vehicle_of
    from slipguard.sim.scenarios import scenario

    marty = campaign.campaign_filter(None)
    car = campaign.car_filter("fixed", str(CARS[0]))
    mine = scenario("initiation", vehicle_of(marty), scales=ask_scales(marty))
    assert (mine.x0[2], mine.handwheel, mine.torque) == (7.0, 1.5, 856.0)  # exact: same-machine
    speed, steer, torque = ask_scales(car)
    s = scenario("transition", vehicle_of(car), scales=(speed, steer, torque))
    assert s.x0[2] == pytest.approx(7.0 * speed, rel=1e-15)
    assert (s.handwheel, s.torque) == pytest.approx((1.5 * steer, 800.0 * torque), rel=1e-15)
    _, alone = run_scenario(car, "initiation", filtered=False)
    _, kept = run_scenario(car, "initiation")
    assert alone["spun_out"] and not kept["spun_out"] and kept["min_h"] >= -0.02


@pytest.mark.slow
def test_a_cars_run_time_build_is_its_committed_build():
    """``from_config`` on a car's file builds the C that generated/ holds for it (the build the
    golden vectors, the fuzzers, MISRA and the ARM checks cover): the same answers bit for bit
    on random states and requests, and the same build identity."""
    from slipguard import SafetyFilter
    from slipguard.bindings.library import committed

    path = CARS[0]
    prefix = load_vehicle(path, ellipse=PLACEHOLDER).prefix
    run_time, stored = SafetyFilter.from_config(path), SafetyFilter(committed(prefix))
    assert run_time.build_id == stored.build_id  # exact: codegen-text
    rng = np.random.default_rng(31)
    n = 500
    X = random_states(rng, n, stored)  # the car's own ranges (its stop, its friction limit)
    U = np.column_stack([rng.uniform(-8.0, 8.0, n), rng.uniform(-4e4, 4e4, n)])
    u_a, info_a = run_time.step_batch(X, U)
    u_b, info_b = stored.step_batch(X, U)
    np.testing.assert_array_equal(u_a, u_b)  # exact: same-machine
    np.testing.assert_array_equal(info_a, info_b)  # exact: same-machine (every info field)
    assert (info_a["status"] == 0).sum() > n // 2  # exact: integer
