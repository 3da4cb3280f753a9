"""Where slipguard's files live: the subpackages' folders (found through the import system, so
an installed package reads its own vehicle files and derived data), the default vehicle files,
and the names that committed files record relative to the repository.
"""
from __future__ import annotations

import importlib.resources
from pathlib import Path


def package_folder(package: str) -> Path:
    """The folder of one of slipguard's subpackages, found through the import system: the
    checkout's folder under an editable install, the installed one under a plain ``pip
    install``. What the package reads at run time (vehicle files, templates, derived data, the
    committed C) ships in these folders as package data and is read there in place (gcc and
    cffi need real files, so a zipped install is refused)."""
    folder = importlib.resources.files(package)
    if not isinstance(folder, Path):
        raise RuntimeError(f"{package} is not installed as plain files ({folder!r})")
    return folder.resolve()


# The vehicle files (slipguard.vehicles, this file's package) and the derived data and
# committed C (slipguard.generated): found through the package, never through the checkout.
VEHICLES_DIR = Path(__file__).resolve().parent
GENERATED_DIR = package_folder("slipguard.generated")
DEFAULT_VEHICLE = VEHICLES_DIR / "marty.toml"
# The same car with the one-step ECBF filter (variant "bounded"): the comparisons' reference and
# the scheduled ellipse's owner.
BOUNDED_VEHICLE = VEHICLES_DIR / "marty-bounded.toml"
# The folder that the subpackages' folders share: the checkout's root (where tests/, the C
# harness and examples/ live) under an editable install, the installed slipguard/ folder
# otherwise. The committed files record names relative to it ("vehicles/marty.toml"), which an
# installed package reads back through the package with ``recorded_path``.
REPO_ROOT = VEHICLES_DIR.parent
# The folders that recorded names start with, as the subpackages that hold them.
_RECORDED_FOLDERS = {"vehicles": VEHICLES_DIR, "generated": GENERATED_DIR}


def recorded_path(name: str | Path) -> Path:
    """The file that a generated record names (a build's ``vehicle_file``): an absolute path as
    it is; ``vehicles/...`` and ``generated/...`` in the package's own vehicle files and derived
    data, wherever the package is installed; another relative name (a checkout's
    ``tests/data/...``) under REPO_ROOT."""
    path = Path(name)
    if path.is_absolute():
        return path
    head, *rest = path.parts
    if head in _RECORDED_FOLDERS and rest:
        return _RECORDED_FOLDERS[head].joinpath(*rest)
    return REPO_ROOT / path


def envelope_path_for(name: str) -> Path:
    """Where the derived ellipse of a vehicle file lives: generated/<name>.envelope.toml."""
    return GENERATED_DIR / f"{name}.envelope.toml"


def repo_relative(path) -> str:
    """``path`` relative to the repository when inside it (what the data files and the
    generated records name: the same text on every machine), else its absolute path."""
    path = Path(path).resolve()
    return str(path.relative_to(REPO_ROOT)) if path.is_relative_to(REPO_ROOT) else str(path)
