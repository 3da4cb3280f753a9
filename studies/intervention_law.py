"""The intervention law's evidence: the blend law (the default) beside the switch law.

    .venv/bin/python -m studies.intervention_law [--episodes N] [--seed S] [--cost]

Prints, for both laws (the default filter and the same vehicle file with ``[backup] law =
"switch"``):
1. continuity: along 12 straight paths from h_b > 0.3 to h_b < -0.2, the largest change of
   the command (W^1/2 norm) between neighbouring points at 400 and at 4000 points per path,
   and the largest fine/coarse ratio over the paths (continuous: ~0.1; a jump: ~1);
2. noise gain: along noise-free campaign runs (tuning seed), the median and 90th percentile
   change of the command when r, beta or V moves by one standard deviation of the sensor noise
   (``SensorNoise()``), over the ticks where the filter changes the request;
3. the intervention figures of the same episodes run noise-free and with the campaign's noise,
   bias and latency;
4. with ``--cost`` (only that): the instructions per step of both laws' C (callgrind, on 400
   states drawn as ``make bench`` draws its own), the blend's less the switch law's, state by
   state.
Tuning seeds only (< 10 000).
"""
from __future__ import annotations

import argparse

import numpy as np

from slipguard.bench import bench_states
from slipguard.campaign import (DRIVER, EPISODE_SECONDS, campaign_filter, draw_episode,
                                episode_plant)
from slipguard.costs import step_counts
from slipguard.sim.driver import phased_ask
from slipguard.sim.loop import SPIN_BETA, SensorNoise, simulate
from slipguard.sim.metrics import (DRIFT_BETA, crossing_endpoints, intervention_figures,
                                   intervention_sums, path_jump)
from slipguard.sim.plants import car_for
from slipguard.sim.policy import RecoveryPolicy
from slipguard.sim.sensors import SensorPath
from slipguard.sim.variants import margin_folder, switch_variant
from slipguard.vehicles.config import load_vehicle


def continuity(f, judge) -> tuple[float, float, float]:
    """Along 12 straight paths from a state with h_b > 0.3 to one with h_b < -0.2 (judged by
    ``judge``, the default filter, so both laws walk the same paths): the largest command
    change between neighbouring points at 400 and at 4000 points, and the largest ratio of
    the two over the paths (a path whose jump did not fall gives ~1)."""
    rng = np.random.default_rng(41)
    w = (f.gains["w_delta"], f.gains["w_tau"])
    worst, ratios = [0.0, 0.0], []
    for _ in range(12):
        a, b = crossing_endpoints(judge, rng, 0.3, -0.2)
        jumps = [path_jump(f, a, b, n, [2.0, 5000.0], w)[0] for n in (400, 4000)]
        worst = [max(worst[0], jumps[0]), max(worst[1], jumps[1])]
        ratios.append(jumps[1] / jumps[0] if jumps[0] > 0 else float("nan"))
    return worst[0], worst[1], float(np.nanmax(ratios))


def noise_gain(f, episodes: int, seed: int) -> dict:
    """Per state r, beta, V: (median, p90) |du| per one noise standard deviation, steering
    rate [rad/s] and torque rate [N m/s], over the changed ticks of noise-free runs."""
    sigma = np.array(SensorNoise().std)
    vehicle = load_vehicle(f.vehicle_file).vehicle
    rows = {k: [] for k in range(3)}
    for i in range(episodes):
        ep = draw_episode(f, seed, i)
        log = simulate(np.array(ep.x0), phased_ask(ep.phases)[0], DRIVER,
                       episode_plant(vehicle, ep), f, EPISODE_SECONDS, None, seed=i,
                       actuator_state="command")
        for k in range(0, len(log.x), 5):
            x, ud = log.x_filter[k], log.u_des[k]
            u0, info = f.step(x, ud)
            if not info.active:
                continue
            for j in range(3):
                xp = x.copy()
                xp[j] += sigma[j]
                rows[j].append(np.abs(f.step(xp, ud)[0] - u0))
    return {name: (np.median(rows[j], axis=0), np.percentile(rows[j], 90, axis=0))
            for j, name in enumerate(("r", "beta", "V"))}


def runs(f, episodes: int, seed: int, noisy: bool, set: str = "constant", judge=None,
         plant: str = "single-track") -> dict:
    """Filter f on episodes 0..episodes-1 of campaign ``seed``'s ``set``, as the campaign runs
    them (drawn for ``judge``, the default f itself, so that several laws drive the same
    episodes; the same car, driver, sensor path and noise seed), noise-free or with the
    campaign's noise, bias and latency, on the simulated car of kind ``plant``: the intervention
    figures (``sim.metrics.intervention_figures``; the yardstick the judge's recovery policy and
    QP weights), and per episode ``spun`` and ``drift`` (time with |beta| >= DRIFT_BETA [s])."""
    judge = f if judge is None else judge
    vehicle = load_vehicle(judge.vehicle_file).vehicle
    policy = RecoveryPolicy.of(judge)
    weights = (judge.gains["w_delta"], judge.gains["w_tau"])
    sums, spun, drift = [], [], []
    for i in range(episodes):
        ep = draw_episode(judge, seed, i, set)
        path = SensorPath(f, ep.bias if noisy else (0.0, 0.0, 0.0), ep.latency if noisy else 0)
        noise_seed = seed * 1_000_003 + i if set == "constant" else [seed, i, 1]
        car = episode_plant(vehicle, ep, plant, car_for(plant, judge))
        log = simulate(np.array(ep.x0), phased_ask(ep.phases)[0], DRIVER, car, path,
                       EPISODE_SECONDS, ep.noise if noisy else None, seed=noise_seed,
                       actuator_state="command")
        sums.append(intervention_sums(log, policy, weights))
        spun.append(bool(log.stopped or np.max(np.abs(log.x[:, 1])) >= SPIN_BETA))
        drift.append(float(np.count_nonzero(np.abs(log.x[:, 1]) >= DRIFT_BETA) * f.dt))
    out = intervention_figures(sums, spun)
    out.update(spun=spun, drift=drift)
    return out


def figures(f, episodes: int, seed: int, noisy: bool) -> dict:
    """``runs`` on the constant set, its spins counted."""
    out = runs(f, episodes, seed, noisy)
    out["spun"] = sum(out["spun"])
    return out


def cost(blend, switch, n: int = 400) -> None:
    """Instructions per step of the two laws' C on the same n states and requests (the
    benchmark's draw): medians and the per-state difference. Needs valgrind."""
    X, U = bench_states(blend, n)
    counted = [step_counts(f.prefix, X, U, folder=f.source.parent) for f in (blend, switch)]
    if counted[0] is None:
        print("cost: valgrind not found")
        return
    (c_b, s_b), (c_s, s_s) = counted
    ok = (s_b == 0) & (s_s == 0)
    diff = c_b[ok] - c_s[ok]
    print(f"cost over {ok.sum()} of {n} states: blend {np.median(c_b[ok]):.0f}, switch "
          f"{np.median(c_s[ok]):.0f} instructions a step (medians); blend - switch: median "
          f"{np.median(diff):+.0f}, range {diff.min():+d} to {diff.max():+d}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--cost", action="store_true", help="only the two laws' instruction counts")
    args = ap.parse_args(argv)
    if args.seed >= 10_000:
        raise SystemExit("tuning seeds only (< 10000)")
    laws = {"blend (default)": campaign_filter(None),
            "switch": campaign_filter(switch_variant(margin_folder()))}
    if args.cost:
        cost(laws["blend (default)"], laws["switch"])
        return
    for name, f in laws.items():
        coarse, fine, ratio = continuity(f, laws["blend (default)"])
        print(f"{name}: continuity, largest jump along 12 paths: {coarse:.4g} at 400 points, "
              f"{fine:.4g} at 4000 (largest fine/coarse ratio of a path {ratio:.3f})")
        for state, (med, p90) in noise_gain(f, args.episodes, args.seed).items():
            print(f"  noise gain, 1 sigma of {state:>4}: median |du| {med[0]:.3f} rad/s, "
                  f"{med[1]:.0f} N m/s; p90 {p90[0]:.3f} rad/s, {p90[1]:.0f} N m/s")
        for noisy in (False, True):
            fig = figures(f, args.episodes, args.seed, noisy)
            print(f"  {'noisy     ' if noisy else 'noise-free'}: spun {fig['spun']}/"
                  f"{args.episodes}, takeover {100 * fig['takeover']:.1f} %, switches "
                  f"{fig['switches_per_s']:.2f}/s, roughness {fig['steer_roughness']:.2f}x "
                  f"steering, {fig['torque_roughness']:.2f}x torque, jitter "
                  f"{fig['angle_jitter_rad']:.2e} rad, mean correction "
                  f"{fig['mean_correction']:.2f}")


if __name__ == "__main__":
    main()
