"""The schedule's grid-point check, shared by the schedule tests and the float-policy test: the
MPRE curves of chosen grid points recomputed against the committed scheduled ellipse."""
from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict

import pytest

from slipguard.symbolic.schedule_fit import settings_from, wall_scale
from slipguard.symbolic.schedule_form import (CERTIFIED, DEGENERATE, STATUS_SPEED_HELD,
                                              scheduled_ellipse)
from slipguard.vehicles.config import BOUNDED_VEHICLE

SCHEDULED = BOUNDED_VEHICLE  # the vehicle file whose filter is scheduled (the fits read it)
FILE_RTOL = 1e-12  # a committed number against the same formula evaluated here (libm, CPU)


def check_grid_points(d: dict, points: list[dict], workers: int = 2) -> None:
    """Recompute the MPRE curves of ``points`` of the schedule ``d``: at each certified one no
    curve node or segment lies inside the scheduled ellipse (min q >= d, exact on segments);
    each degenerate one really has its forward curve captured, and recovered in the committed
    simulation. (Also run on a copy of the file moved by a few ulp: test_float_policy.py.)"""
    _, curves, fit = settings_from(d)
    tasks = [(str(SCHEDULED), p["V"], p["mu"], asdict(curves), asdict(fit),
              (p["fit_a"], p["fit_b"], p["fit_c"])) for p in points]
    with ProcessPoolExecutor(workers) as ex:
        scales = list(ex.map(wall_scale, tasks))
    for p, sc in zip(points, scales):
        a, b, c, dd = (float(v) for v in scheduled_ellipse(p["V"], p["mu"], d))
        # the file's own numbers, recomputed here: equal within FILE_RTOL, not to the bit (the
        # polynomial's last bit depends on the CPU's exp/tanh)
        assert (a, b, c) == pytest.approx((p["fit_a"], p["fit_b"], p["fit_c"]), rel=FILE_RTOL)
        if p["status"] == CERTIFIED:
            assert sc["forward_exits"]
            assert sc["scale"] >= dd * (1 - FILE_RTOL), \
                f"MPRE sample inside at V={p['V']}, mu={p['mu']}"
            assert sc["scale"] == pytest.approx(p["scale"], rel=1e-9)
            assert p["certificate"]["ok"] and p["certificate"]["grid_points_outside"] == 0
        else:
            assert p["status"] == DEGENERATE and not sc["forward_exits"]
            assert p["status_code"] == STATUS_SPEED_HELD
            assert p["recovery"]["recovered"] == pytest.approx(1.0, rel=FILE_RTOL)
            assert p["recovery"]["starts"] > 100
