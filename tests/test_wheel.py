"""`pip install .` gives the whole product: every package and every file the package reads at
run time ships in the wheel and is found through the package, never through the checkout.

The slow test builds the sdist and, from it, the wheel (``python -m build --no-isolation``:
no network, setuptools, wheel and cffi from the project's venv), checks both with twine,
installs the wheel with ``--no-deps`` into a new venv that sees the project venv's
dependencies but not its editable slipguard, and uses it from a folder outside the checkout.
"""
from __future__ import annotations

import fnmatch
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tomllib
import zipfile
from pathlib import Path

import pytest

from slipguard.vehicles.config import REPO_ROOT

PYPROJECT = tomllib.loads((REPO_ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]


def _files(new: bool = False) -> list[str]:
    """The checkout's tracked files (a fresh clone's, as in CI); with ``new``, also the files
    not yet added that git does not ignore (what a build of this working tree reads)."""
    cmd = ["git", "ls-files", "-z", "--cached", *(["--others", "--exclude-standard"] if new
                                                  else [])]
    out = subprocess.run(cmd, cwd=REPO_ROOT, capture_output=True, check=True).stdout.decode()
    return [p for p in out.split("\0") if p and (REPO_ROOT / p).exists()]


def _installed_name(path: str) -> str | None:
    """Where a file lands in the wheel (slipguard/...), None outside the packages:
    the innermost listed package whose folder (package-dir) holds it."""
    best = None
    for package in PYPROJECT["packages"]:
        top, _, rest = package.partition(".")
        root = PYPROJECT["package-dir"].get(package)
        folder = root if root else str(Path(PYPROJECT["package-dir"][top], *rest.split(".")))
        if path.startswith(folder + "/") and (best is None or len(folder) > len(best[1])):
            best = (package, folder)
    if best is None:
        return None
    package, folder = best
    return str(Path(*package.split("."), path[len(folder) + 1:]))


def _ships(name: str) -> bool:
    """Whether the file installed as ``name`` is a module or matches its package's data."""
    if name.endswith(".py"):
        return True
    package = ".".join(Path(name).parts[:-1])
    while package and package not in PYPROJECT["packages"]:  # data in a plain folder
        package = package.rpartition(".")[0]
    below = str(Path(name).relative_to(Path(*package.split("."))))
    return any(fnmatch.fnmatch(below, pat) for pat in PYPROJECT["package-data"].get(package, []))


def test_every_package_is_listed():
    """pyproject's packages are exactly the folders with an __init__.py below the mapped
    folders (a new subpackage cannot be left out of the wheel); studies/ and tests/ are not."""
    found = set()
    for package, folder in PYPROJECT["package-dir"].items():
        for init in (REPO_ROOT / folder).rglob("__init__.py"):
            parts = init.parent.relative_to(REPO_ROOT / folder).parts
            found.add(".".join((package, *parts)))
    assert found == set(PYPROJECT["packages"])
    assert not any(p.split(".")[0] in ("studies", "tests") for p in PYPROJECT["packages"])


def test_every_tracked_file_of_the_packages_ships():
    """Every tracked file in a package's folder is a module or matches its package-data."""
    missing = [p for p in _files() if (name := _installed_name(p)) and not _ships(name)]
    assert not missing, f"tracked files the wheel would leave out: {missing}"


def _run(cmd, **kw) -> subprocess.CompletedProcess:
    done = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=300,
                          **kw)
    assert done.returncode == 0, f"{cmd}\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    return done


# Run by the installed package's python, from a folder outside the checkout.
USE_IT = r"""
import json, os, sys
from pathlib import Path
import numpy as np
import slipguard
from slipguard.vehicles.config import write_vehicle_variant

venv = Path(sys.prefix).resolve()
inside = lambda p: Path(p).resolve().is_relative_to(venv)
out = {"file": slipguard.__file__, "inside": inside(slipguard.__file__), "filters": {}}
x, u = np.array([0.44, -0.44, 7.0, -0.30, 364.0]), np.array([0.5, 3000.0])
classes = [getattr(slipguard, n) for n in slipguard.__all__]
classes = [c for c in classes if isinstance(c, type) and issubclass(c, slipguard.SafetyFilter)]
for cls in classes:
    f = cls()
    kw = {"mu": f.vehicle["mu"]} if "mu" in cls.step.__code__.co_varnames else {}
    v, info = f.step(x, u, **kw)
    out["filters"][cls.__name__] = {
        "u": v.tolist(), "status": int(info.status), "prefix": f.prefix,
        "found_inside": [inside(f.source), inside(f.vehicle_file), f.vehicle_file.exists()]}
copied = write_vehicle_variant(Path(sys.argv[1]), "copied_")
g = slipguard.SafetyFilter.from_config(copied)
v, info = g.step(x, u)
out["from_config"] = {"u": v.tolist(), "status": int(info.status), "prefix": g.prefix,
                      "vehicle_file": str(g.vehicle_file), "source": str(g.source)}
print(json.dumps(out))
"""


@pytest.mark.slow
def test_the_wheel_is_the_whole_product(tmp_path):
    # a fresh tree of the checkout's files (a clean build; nothing written into the checkout)
    src = tmp_path / "src"
    files = _files(new=True)
    for path in files:
        (src / path).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(REPO_ROOT / path, src / path)
    dist = tmp_path / "dist"
    _run([sys.executable, "-m", "build", "--no-isolation", "--outdir", dist, src], cwd=src)
    wheel, = dist.glob("*.whl")
    sdist, = dist.glob("*.tar.gz")
    checked = _run([sys.executable, "-m", "twine", "check", "--strict", wheel, sdist])
    assert checked.stdout.count("PASSED") == 2, checked.stdout

    # the wheel holds the packages' modules and data, the extension, and nothing else
    names = {n for n in zipfile.ZipFile(wheel).namelist() if not n.endswith("/")}
    expected = {n for n in map(_installed_name, files) if n and _ships(n)}
    assert expected <= names, sorted(expected - names)
    extra = names - expected
    assert {n for n in extra if ".dist-info/" not in n} == {"slipguard/_generated.abi3.so"}, extra

    # a venv with the wheel only; then the project venv's site-packages as a plain path (its
    # .pth files, among them the editable slipguard's finder, are not run from there)
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", venv])
    python = venv / "bin" / "python"
    _run([sys.executable, "-m", "pip", "--python", python, "install", "-q", "--no-deps",
          "--no-index", wheel])
    site = Path(_run([python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"])
                .stdout.strip())
    ours = dict.fromkeys(sysconfig.get_path(k) for k in ("purelib", "platlib"))
    (site / "_slipguard_test_deps.pth").write_text("".join(f"{p}\n" for p in ours))

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env.update(SLIPGUARD_CACHE=str(tmp_path / "cache"), MPLBACKEND="Agg")
    done = _run([python, "-c", USE_IT, tmp_path / "cars" / "copied.toml"], cwd=elsewhere,
                env=env)
    used = json.loads(done.stdout.strip().splitlines()[-1])
    assert used["inside"], f"imported {used['file']}, not the wheel in {venv}"
    assert {"SafetyFilter", "ScheduledFilter"} <= set(used["filters"])
    for name, f in used["filters"].items():
        assert f["status"] == 0 and all(f["found_inside"]), (name, f)
    built = used["from_config"]
    assert built["status"] == 0 and built["prefix"] == "copied_"
    assert Path(built["vehicle_file"]) == tmp_path / "cars" / "copied.toml"
    assert Path(built["source"]).is_relative_to(tmp_path / "cache")
    # the copy is the default car under another prefix: the same numbers, bit for bit
    assert built["u"] == used["filters"]["SafetyFilter"]["u"]  # exact: same-machine (the wheel's build of the same C, same flags)

    out = tmp_path / "sim"
    _run([venv / "bin" / "slipguard", "simulate", "--scenario", "initiation", "--out", out],
         cwd=elsewhere, env=env)
    for suffix in ("png", "csv", "json"):
        assert list(out.glob(f"initiation-*.{suffix}")), suffix
