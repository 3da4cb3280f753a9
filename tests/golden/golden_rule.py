"""The golden vectors' tolerance rule, in one place (Python 3 standard library only).

A real output ``got`` matches the reference ``want`` when
    |got - want| <= rtol |want| + rtol SCALE,
relative ``rtol`` plus an absolute floor of ``rtol`` times the column's natural unit SCALE, so a
value that happens to be near 0 compares on its unit's terms; NaN matches NaN, an infinity the
same infinity. Integer outputs must be equal. ``tests/golden/vectors.py`` writes and reads the
files with it, ``tests/c/golden.c`` applies the same rule in C to the rtol and scales a file's
header states, and ``examples/ecu/armcheck.py`` (which runs without the package's
dependencies) compares x86-64 with ARM by it.
"""
from __future__ import annotations

import math

RTOL = {"double": 1e-12, "float": 1e-5}  # the double builds and the cars; the float builds

# The natural unit of each kind of output (the SCALE above).
STEER_RATE = 1.0   # rad/s
TORQUE_RATE = 1e4  # N m/s
TORQUE = 1e3       # N m
SPEED = 10.0       # m/s
WHEEL_SPEED = 10.0  # rad/s
LGLFH_TORQUE = 1e-4  # L_g L_f h's torque entry, per N m/s
UNIT = 1.0         # everything else (angles, rates, barrier values, friction)

# A filter step's real outputs in the order tests/c/golden.c and examples/ecu/vectors.c print
# them, with their scales.
FILTER_REAL = (("u_out0", STEER_RATE), ("u_out1", TORQUE_RATE), ("h", UNIT), ("lfh", UNIT),
               ("lf2h", UNIT), ("lglfh0", UNIT), ("lglfh1", LGLFH_TORQUE), ("slack", UNIT),
               ("blend", UNIT))


def within(got: float, want: float, scale: float, rtol: float) -> bool:
    """Whether ``got`` matches ``want`` by the rule above."""
    if math.isnan(want):
        return math.isnan(got)
    if math.isinf(want):
        return got == want  # the same infinity, bit for bit
    return abs(got - want) <= rtol * abs(want) + rtol * scale
