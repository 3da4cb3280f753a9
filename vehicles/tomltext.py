"""Writing TOML: deterministic text for the derived data files (floats as repr, the shortest round
trip, so the same numbers always give the same bytes) and edited copies of a vehicle file.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

from .errors import VehicleFileError
from .paths import DEFAULT_VEHICLE


def toml_value(v) -> str:
    """One TOML value: bool, string (escaped), float (repr; nan and +-inf spelled out), list or
    tuple, inline table (dict), else str()."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("nan" if math.isnan(v) else
                                                 ("inf" if v > 0 else "-inf"))
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + " }"
    return str(v)


def toml_table(header: str, values: dict) -> list[str]:
    """The lines of one table: ``header`` as written ("[name]" or "[[name]]"), one line per
    key, then a blank line."""
    return [header, *(f"{k} = {toml_value(v)}" for k, v in values.items()), ""]


def write_vehicle_variant(path: Path, prefix: str, name: str | None = None,
                          source: Path = DEFAULT_VEHICLE, **keys) -> Path:
    """A copy of the vehicle file ``source`` for one extra filter: its own C prefix (and
    vehicle name, which picks the envelope file, if given), the double build only (no float or
    scheduled twin), and the given keys set (``mu=0.6, d_margin=0.3``...). Each key must
    appear once at the start of a line; its value is replaced and the line's comment kept.
    Written only when the text changes (an identical file keeps its cached build)."""
    text = source.read_text()
    keys = {"prefix": prefix, **({"name": name} if name else {}), "single_precision": False,
            "scheduled": False, "friction_aware": False, **keys}
    for key, value in keys.items():
        text, found = re.subn(rf"(?m)^{key} = \S+", f"{key} = {_scalar(value)}", text,
                              count=1)
        if not found:
            raise VehicleFileError(f"{source}: no key {key!r} to replace")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text() != text:
        path.write_text(text)
    return path


def _scalar(value) -> str:
    """A vehicle-file value: a bool or a string as itself, any number as a float."""
    return toml_value(value if isinstance(value, (bool, str)) else float(value))
