"""Reading a vehicle file's sections: the TOML itself, a section, a number, a checked table of
numbers; every failure a :class:`VehicleFileError` naming the file, the section and the key.
"""
from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

from .errors import VehicleFileError


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise VehicleFileError(f"{path}: file not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise VehicleFileError(f"{path}: not valid TOML ({exc})") from None


def _number(section: dict[str, Any], key: str, where: str) -> float:
    if key not in section:
        raise VehicleFileError(f"{where}: missing key '{key}'")
    value = section[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise VehicleFileError(f"{where}: key '{key}' must be a number (got {value!r})")
    value = float(value)
    if not math.isfinite(value):
        raise VehicleFileError(f"{where}: key '{key}' must be finite (got {value!r})")
    return value


def _section(data: dict[str, Any], name: str, path: Path) -> dict[str, Any]:
    section = data.get(name)
    if not isinstance(section, dict):
        raise VehicleFileError(f"{path}: missing section [{name}]")
    return section


def _checked(data: dict[str, Any], name: str, checks: dict, path: Path) -> dict[str, float]:
    """The numbers of section [name], each checked; raises VehicleFileError on the first bad one."""
    section = _section(data, name, path)
    where = f"{path}: [{name}]"
    values = {}
    for key, (check, demand) in checks.items():
        value = _number(section, key, where)
        if not check(value):
            raise VehicleFileError(f"{where} key '{key}' {demand} (got {value!r})")
        values[key] = value
    return values
