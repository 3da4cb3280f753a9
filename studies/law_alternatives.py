"""Two alternatives to the default's intervention law, measured beside it and not taken.

    .venv/bin/python -m studies.law_alternatives [--episodes N] [--seed S] [--sets constant,drop]
                                             [--plant single-track|two-track]
                                             [--laws NAME,...] [--sensors both|noisy|clean]
                                             [--held-out]

Both wrap the default fixed filter (its C h_b, L_f h_b, L_g h_b and box) and change only the
output:

- ``projected``: the default's blend, then, wherever some input of the actuator box meets the
  rate condition L_f h_b + L_g h_b u + alpha h_b >= 0 and the blend's output does not, the input
  of the box nearest to that output (in the QP's weights) that meets it. This is the promise
  the switch law kept and the blend gives up ("wherever some box input meets the constraint,
  the output meets it"), kept on top of the blend. Where no box input meets it, the blend's
  output as it is.
- ``shaped:NAME``: a stateless blend factor of another shape, lambda = G(h_b) piecewise linear
  through the knots of ``SHAPES`` (the default's is a straight ramp from 0 at h_b = 0.2 to 1 at
  -0.1), on the same segment from the request to the recovery policy. Each has the same end,
  the policy at h_b <= -0.1; the shapes move the level lambda = 1/2 at which the takeover
  indicator flips (design.md, "Intervention law") and add earlier, weaker intervention above it.

Each is run on the campaign's episodes of a tuning seed (the campaign's draws, car, driver,
sensor path), noise-free and with the campaign's noise, bias and latency; printed: spins,
takeover, switches, steering and torque roughness, angle jitter, mean correction, drift time
(|beta| >= 0.3 rad) against the default's on the episodes neither spins. Tuning seeds only
(< 10 000): these are the evidence for a choice, not a report. ``--held-out`` lets a seed of
20 000 or later check a candidate chosen on them out of sample (tune below 10 000, report at
20 000 and later); ``--laws`` picks the laws (``default`` is always run: the others' drift is
held against it).
"""
from __future__ import annotations

import argparse
import types

import numpy as np

from slipguard import Status
from slipguard.campaign import campaign_filter
from slipguard.reference import qp_data
from slipguard.sim.policy import RecoveryPolicy
from studies.intervention_law import runs

# (h_b, lambda) knots from the largest h_b down; "default" is the vehicle file's ramp
SHAPES = {
    "default": ((0.2, 0.0), (-0.1, 1.0)),
    "later-knee": ((0.2, 0.0), (-0.05, 0.45), (-0.1, 1.0)),
    "early-weak": ((0.4, 0.0), (0.1, 0.45), (-0.1, 1.0)),
    "early-weak-later-knee": ((0.4, 0.0), (-0.05, 0.45), (-0.1, 1.0)),
}


def project(u0, g, c0, w, lo, hi) -> np.ndarray | None:
    """The nearest input to u0 (in the norm sum w_i (u_i - u0_i)^2) of the box [lo, hi] with
    c0 + g . u >= 0, or None if no input of the box meets it. u0 is in the box. Exact: the
    answer is u(nu) = clip(u0 + nu g / w, lo, hi) at the nu >= 0 where c0 + g . u(nu) = 0, and
    g . u(nu) is non-decreasing and piecewise linear in nu with a kink where a component
    reaches its bound."""
    if c0 + g @ u0 >= 0.0:
        return u0
    if c0 + g @ np.where(g > 0.0, hi, lo) < 0.0:
        return None
    step = g / w
    kinks = [0.0]
    for i in range(len(u0)):
        if step[i] > 0.0:
            kinks.append((hi[i] - u0[i]) / step[i])
        elif step[i] < 0.0:
            kinks.append((lo[i] - u0[i]) / step[i])
    kinks = sorted(k for k in kinks if k >= 0.0)
    value = [c0 + g @ np.clip(u0 + k * step, lo, hi) for k in kinks]
    for (k0, v0), (k1, v1) in zip(zip(kinks, value), zip(kinks[1:], value[1:])):
        if v1 >= 0.0:  # the root is on this segment, where c0 + g . u is linear in nu
            nu = k1 if v1 == v0 else k0 + (k1 - k0) * (-v0) / (v1 - v0)
            return np.clip(u0 + nu * step, lo, hi)
    return np.where(g > 0.0, hi, lo)  # reached only at the last kink, the best corner


class Projected:
    """The default's output projected onto the rate condition wherever the box allows (the
    condition, its weights and the box as ``slipguard.reference.qp_data`` states them)."""

    def __init__(self, f):
        self.f = f
        self.projected = self.infeasible = 0

    def __getattr__(self, name):
        return getattr(self.f, name)

    def step(self, x, u_des, **kw):
        u, info = self.f.step(x, u_des, **kw)
        if info.status != Status.OK or info.recovery:
            return u, info
        A, b, w, _, lo, hi = qp_data(self.f, x, u_des)  # the condition b + A[:2] . u >= 0
        if b + A[:2] @ u >= 0.0:
            return u, info
        out = project(u, A[:2], b, w[:2], lo, hi)
        if out is None:
            self.infeasible += 1
            return u, info
        self.projected += 1
        return out, info


class Shaped:
    """The blend law with lambda = G(h_b) through ``knots`` ((h_b, lambda), h_b falling)."""

    def __init__(self, f, knots):
        self.f = f
        self.h, self.lam = (np.array([k[i] for k in reversed(knots)]) for i in (0, 1))
        self.policy = RecoveryPolicy.of(f)

    def __getattr__(self, name):
        return getattr(self.f, name)

    def step(self, x, u_des, **kw):
        u, info = self.f.step(x, u_des, **kw)
        if info.status != Status.OK:
            return u, info
        lam = float(np.interp(info.h, self.h, self.lam))
        lo, hi = qp_data(self.f, x, u_des)[4:]
        req, pol = np.clip(u_des, lo, hi), np.clip(self.policy(x), lo, hi)
        out = pol if lam >= 1.0 else req + lam * (pol - req)
        fields = {k: getattr(info, k) for k in ("h", "lfh", "lglfh", "slack", "status")}
        fields.update(blend=lam, active=lam > 0.0, recovery=lam >= 1.0,
                      clipped=bool(lam == 0.0 and np.any(req != np.asarray(u_des))))
        return out, types.SimpleNamespace(**fields)


def line(name: str, fig: dict, base: dict) -> str:
    both = [i for i, (a, b) in enumerate(zip(fig["spun"], base["spun"])) if not (a or b)]
    drift = np.mean([fig["drift"][i] for i in both]) if both else float("nan")
    ref = np.mean([base["drift"][i] for i in both]) if both else float("nan")
    return (f"{name:26s} spun {sum(fig['spun'])}/{len(fig['spun'])}, takeover "
            f"{100 * fig['takeover']:.1f} %, switches {fig['switches_per_s']:.2f}/s, roughness "
            f"{fig['steer_roughness']:.2f}x steering, {fig['torque_roughness']:.2f}x torque, "
            f"jitter {fig['angle_jitter_rad']:.1e} rad, mean correction "
            f"{fig['mean_correction']:.2f}, drift {drift:.2f} s ({100 * drift / ref:.0f} % of "
            f"the default's {ref:.2f} s)")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--seed", type=int, default=2)
    ap.add_argument("--sets", default="constant,drop")
    ap.add_argument("--plant", default="single-track", help="single-track or two-track")
    ap.add_argument("--laws", default=None,
                    help="comma-separated: projected, shaped:NAME (default: all of them)")
    ap.add_argument("--sensors", default="both", choices=("both", "noisy", "clean"))
    ap.add_argument("--held-out", action="store_true",
                    help="check a chosen candidate on a seed >= 20000")
    args = ap.parse_args(argv)
    if args.held_out != (args.seed >= 20_000) or 10_000 <= args.seed < 20_000:
        raise SystemExit("tuning seeds (< 10000), or --held-out with a seed >= 20000")
    f = campaign_filter(None)
    laws = {"projected": Projected(f)}
    laws.update({f"shaped:{k}": Shaped(f, v) for k, v in SHAPES.items() if k != "default"})
    if args.laws is not None:
        unknown = {*args.laws.split(",")} - laws.keys()
        if unknown:
            raise SystemExit(f"unknown laws {sorted(unknown)}: {sorted(laws)}")
        laws = {k: v for k, v in laws.items() if k in args.laws.split(",")}
    laws = {"default (blend)": f, **laws}
    noise = {"both": (False, True), "noisy": (True,), "clean": (False,)}[args.sensors]
    for set in args.sets.split(","):
        for noisy in noise:
            sensors = "the campaign's sensors" if noisy else "noise-free"
            print(f"{args.plant}, {set} set, {sensors} (seed {args.seed}, {args.episodes} "
                  "episodes):", flush=True)
            base = runs(f, args.episodes, args.seed, noisy, set, f, args.plant)
            for name, law in laws.items():
                fig = base if law is f else runs(law, args.episodes, args.seed, noisy, set, f,
                                                      args.plant)
                print("  " + line(name, fig, base), flush=True)
    if "projected" in laws:
        p = laws["projected"]
        print(f"projected: {p.projected} steps moved onto the rate condition, {p.infeasible} "
              "where no box input met it (the blend's output kept)")


if __name__ == "__main__":
    main()
