"""Provenance of the derived data files (envelope, schedule): every input value a fit read,
as the file records it in ``[inputs]``, and the check that refuses a file whose recorded inputs
are not the vehicle file's (naming the file, each differing field and the refit command)."""
from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from typing import Any

from .errors import StaleDerivedDataError

# The vehicle and envelope arguments are config.Vehicle and config.Envelope (read by attribute
# only; config imports this module, so the types are not imported here).

# Hand-bumped versions of the fitting methods behind the derived data files. Bump one when a
# change to its method or to its default settings changes what it computes: every derived file
# recorded with another version is then refused until refit. (A version number, not a hash of
# source files: moving or reformatting code must not invalidate data.)
ENVELOPE_FIT_VERSION = 2  # MPRE curves + MPREl fit + certificate (symbolic/mpre, mprel); 2: the
# model without atan2 or tan (its fits moved in the last bits)
SCHEDULE_FIT_VERSION = 2  # the grid of MPREl fits over (V, mu) and its smooth fit (schedule); 2: as
# the envelope's

# The model parameters a fit reads (name and steering_ratio do not enter the model).
MODEL_KEYS = ("m", "Iz", "lf", "lr", "Cf", "Cr", "rw", "mu", "g", "gamma")

# Stored inputs are numbers written by repr and read back, equal to the vehicle file's in
# every bit; the comparison still allows this relative difference so that a derived file
# moved by a few ulp (another writer, another platform's printing) is not refused.
INPUT_REL_TOL = 1e-12


def envelope_inputs(vehicle: Any, envelope: Any) -> dict[str, Any]:
    """Every input value of an envelope fit, as its file stores them in ``[inputs]``: the
    fit's version, the model parameters and the envelope settings of the vehicle file."""
    return {"fit_version": ENVELOPE_FIT_VERSION,
            "vehicle": {k: getattr(vehicle, k) for k in MODEL_KEYS},
            "envelope": {"beta_max": envelope.beta_max, "v_ref": envelope.v_ref,
                         "delta_max": envelope.delta_max}}


def schedule_inputs(vehicle: Any, envelope: Any) -> dict[str, Any]:
    """Every input value of a schedule fit (``[inputs]`` of its file). The fit replaces the
    vehicle file's mu and v_ref by its grid, so those two are not inputs."""
    return {"fit_version": SCHEDULE_FIT_VERSION,
            "vehicle": {k: getattr(vehicle, k) for k in MODEL_KEYS if k != "mu"},
            "envelope": {"beta_max": envelope.beta_max, "delta_max": envelope.delta_max}}


def inputs_digest(inputs: dict[str, Any]) -> str:
    """16 hex digits of SHA-256 over ``inputs`` as canonical JSON (sorted keys, floats by repr):
    names a set of fit inputs in a cache folder or a build identity."""
    text = json.dumps(inputs, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _same(stored: Any, expected: Any) -> bool:
    if isinstance(expected, bool) or isinstance(stored, bool):
        return stored is expected
    if isinstance(expected, (int, float)) and isinstance(stored, (int, float)):
        if isinstance(expected, int) and isinstance(stored, int):
            return stored == expected
        return math.isclose(float(stored), float(expected), rel_tol=INPUT_REL_TOL, abs_tol=0.0)
    return stored == expected


def input_differences(stored: Any, expected: dict[str, Any], where: str = "") -> list[str]:
    """'field: old -> new' for every stored input that differs from the expected one (nested
    tables by dotted name; a missing or extra field counts as a difference)."""
    if not isinstance(stored, dict):
        return [f"{where or 'inputs'}: not recorded -> {expected!r}"]
    out = []
    for key in sorted(set(stored) | set(expected)):
        name = f"{where}.{key}" if where else key
        if key not in stored:
            out.append(f"{name}: not recorded -> {expected[key]!r}")
        elif key not in expected:
            out.append(f"{name}: {stored[key]!r} -> not an input")
        elif isinstance(expected[key], dict):
            out += input_differences(stored[key], expected[key], name)
        elif not _same(stored[key], expected[key]):
            out.append(f"{name}: {stored[key]!r} -> {expected[key]!r}")
    return out


def check_inputs(derived: Path, data: dict[str, Any], expected: dict[str, Any],
                 vehicle_path: Path, refit: str) -> None:
    """Refuse the derived file ``derived`` (its parsed ``data``) unless its ``[inputs]`` are the
    ``expected`` ones: StaleDerivedDataError naming the file, each differing field (old -> new)
    and the command ``refit`` that recomputes it."""
    diffs = input_differences(data.get("inputs"), expected)
    if diffs:
        raise StaleDerivedDataError(
            f"{derived} was computed from other inputs than {vehicle_path} holds "
            f"({'; '.join(diffs)}): refusing to use it. Refit it with: {refit}")
