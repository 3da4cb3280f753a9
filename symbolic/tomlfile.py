"""Writing the derived data files (envelope, schedule) as TOML: deterministic text, floats as
repr (shortest round trip), so the same numbers always give the same bytes."""
from __future__ import annotations

import math
from pathlib import Path

from ..vehicles.config import REPO_ROOT


def repo_relative(path) -> str:
    """``path`` relative to the repository when inside it (what the data files and the
    generated records name: the same text on every machine), else its absolute path."""
    path = Path(path).resolve()
    return str(path.relative_to(REPO_ROOT)) if path.is_relative_to(REPO_ROOT) else str(path)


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
