"""Derived data never goes stale silently: every envelope and schedule file records the inputs it
was computed from, and every reader refuses a vehicle file that no longer matches them."""
from __future__ import annotations

import re
import subprocess
import sys

import pytest

import slipguard
from slipguard.bindings.library import envelope_for, build_key
from slipguard.codegen.generate import generate
from slipguard.symbolic.envelope_fit import load_config
from slipguard.symbolic.schedule_file import load_schedule
from slipguard.vehicles.backup import load_backup_settings
from slipguard.vehicles.config import (BOUNDED_VEHICLE, DEFAULT_VEHICLE, GENERATED_DIR,
                                       load_vehicle, REPO_ROOT, vehicle_files, VehicleFileError,
                                       VEHICLES_DIR)
from slipguard.vehicles.errors import StaleDerivedDataError
from slipguard.vehicles.provenance import (ENVELOPE_FIT_VERSION, envelope_inputs, inputs_digest,
                                           schedule_inputs)

BASE = DEFAULT_VEHICLE.read_text()
ENVELOPE = GENERATED_DIR / "marty.envelope.toml"
# the schedule is the one-step filter's (the default file's look-ahead method schedules no ellipse)
BOUNDED_BASE = BOUNDED_VEHICLE.read_text()
SCHEDULE = GENERATED_DIR / "marty-bounded.schedule.toml"


def _with(text: str, key: str, value: str) -> str:
    out, n = re.subn(rf"(?m)^{key} = \S+", f"{key} = {value}", text, count=1)
    assert n == 1, key
    return out


def _changed_car(tmp_path, key="Cr", value="150000.0", name="marty.toml", base=BASE):
    path = tmp_path / name
    path.write_text(_with(base, key, value))
    return path


@pytest.mark.parametrize("key, value, field", [
    ("Cr", "150000.0", "vehicle.Cr: 160000.0 -> 150000.0"),
    ("mu", "0.35", "vehicle.mu: 0.3 -> 0.35"),
    ("beta_max", "0.85", "envelope.beta_max: 0.9 -> 0.85"),
])
def test_load_vehicle_refuses_a_changed_car(tmp_path, key, value, field):
    path = _changed_car(tmp_path, key, value)
    with pytest.raises(StaleDerivedDataError) as err:
        load_vehicle(path)  # same name: today's committed envelope file is found, and refused
    message = str(err.value)
    assert str(ENVELOPE) in message and str(path) in message  # the file, the vehicle file
    assert field in message  # each differing field, old -> new
    assert "make envelope" in message  # the command that refits


def test_inputs_that_do_not_enter_the_fit_change_nothing(tmp_path):
    """Gains, margins, limits, the C prefix and the steering ratio are not envelope inputs."""
    text = BASE
    for key, value in [("alpha0", "0.7"), ("d_margin", "0.3"), ("v_max", "30.0"),
                       ("steering_ratio", "16.0"), ("prefix", '"other_"')]:
        text = _with(text, key, value)
    path = tmp_path / "marty.toml"
    path.write_text(text)
    assert load_vehicle(path).ellipse == load_vehicle(DEFAULT_VEHICLE).ellipse  # exact: parsed


@pytest.mark.slow
def test_codegen_refuses_a_changed_car(tmp_path):
    path = _changed_car(tmp_path)
    out = tmp_path / "out"
    result = subprocess.run([sys.executable, "-m", "slipguard.cli", "codegen", str(path), "--out",
                             str(out)], capture_output=True, text=True, cwd=REPO_ROOT)
    assert result.returncode == 2
    assert "vehicle.Cr: 160000.0 -> 150000.0" in result.stderr and "make envelope" in \
        result.stderr
    assert not out.exists() or not any(out.iterdir())  # nothing written


def test_scheduled_codegen_refuses_a_changed_car(tmp_path):
    """The schedule carries its own inputs: a changed car is refused before any file is
    written, even if its envelope file were refitted. (The one-step filter's vehicle file: its
    scheduled build is the one with a schedule.)"""
    config = load_config(_changed_car(tmp_path, name="marty-bounded.toml", base=BOUNDED_BASE))
    assert config.variant == "bounded" and config.scheduled
    with pytest.raises(StaleDerivedDataError, match=r"vehicle\.Cr: 160000\.0 -> 150000\.0") \
            as err:
        load_schedule(SCHEDULE, config)
    assert "make schedule" in str(err.value)
    with pytest.raises(StaleDerivedDataError):
        generate(config, tmp_path / "out")
    assert not (tmp_path / "out").exists()
    # mu and v_ref are replaced by the schedule's own grid: not inputs of it
    same = load_config(_changed_car(tmp_path, "mu", "0.6", name="wet.toml", base=BOUNDED_BASE))
    assert load_schedule(SCHEDULE, same)["fit"]["d"] > 0


def test_an_old_fit_version_or_missing_inputs_are_refused(tmp_path):
    text = ENVELOPE.read_text()
    old = tmp_path / "old.envelope.toml"
    old.write_text(text.replace(f"fit_version = {ENVELOPE_FIT_VERSION}",
                                f"fit_version = {ENVELOPE_FIT_VERSION - 1}"))
    with pytest.raises(StaleDerivedDataError, match="fit_version"):
        load_vehicle(DEFAULT_VEHICLE, envelope_path=old)
    bare = tmp_path / "bare.envelope.toml"
    bare.write_text(text.split("[inputs]")[0])
    with pytest.raises(StaleDerivedDataError, match="not recorded"):
        load_vehicle(DEFAULT_VEHICLE, envelope_path=bare)


@pytest.mark.slow
def test_from_config_refits_a_changed_car_into_its_cache(tmp_path):
    path = _changed_car(tmp_path, "mu", "0.35")
    cache = tmp_path / "cache"
    refit = envelope_for(path, cache)
    assert refit.is_relative_to(cache)  # not the committed file of the same name
    f = slipguard.SafetyFilter.from_config(path, cache=cache)
    default = load_vehicle(DEFAULT_VEHICLE).ellipse
    assert f.vehicle["mu"] == 0.35  # exact: parsed
    assert abs(f.ellipse["a"] - default.a) > 1e-2  # its own safe set, not the old car's
    assert load_vehicle(path, envelope_path=refit).ellipse.a == f.ellipse["a"]  # exact: codegen-text
    # an unchanged copy (same inputs, another folder) reuses the committed envelope file
    copy = tmp_path / "copy" / "marty.toml"
    copy.parent.mkdir()
    copy.write_text(BASE)
    assert envelope_for(copy, cache) == ENVELOPE


def test_comments_and_key_order_change_nothing(tmp_path):
    path = tmp_path / "car.toml"
    path.write_text(BASE)
    key = build_key(path, ENVELOPE)
    bare = [line.split("#")[0].rstrip() for line in BASE.splitlines()]
    # reverse the keys inside every section, drop every comment
    sections, current = [], None
    for line in bare:
        if line.startswith("["):
            current = [line, []]
            sections.append(current)
        elif line and current is not None:
            current[1].append(line)
    path.write_text("\n".join(f"{head}\n" + "\n".join(reversed(keys)) + "\n"
                              for head, keys in reversed(sections)))
    assert path.read_text() != BASE
    assert build_key(path, ENVELOPE) == key
    assert envelope_for(path, tmp_path / "cache") == ENVELOPE
    path.write_text(_with(BASE, "alpha1", "9.0"))  # a real change does change the key
    assert build_key(path, ENVELOPE) != key


def test_vehicle_names_are_unique(tmp_path):
    names = [load_config(p).name for p in vehicle_files(VEHICLES_DIR)]
    assert len(names) == len(set(names)) == len(list(VEHICLES_DIR.glob("*.toml"))) + len(
        list((VEHICLES_DIR / "cars").glob("*.toml")))
    (tmp_path / "a.toml").write_text(BASE)
    (tmp_path / "b.toml").write_text(BASE)
    with pytest.raises(VehicleFileError, match="names must be unique"):
        vehicle_files(tmp_path)


@pytest.mark.parametrize("name", ["default", "bounded"])
def test_build_identity_names_the_car_its_inputs_gains_and_variant(name, default_filter,
                                                                  bounded_filter):
    f, sched = ((default_filter, slipguard.ScheduledFilter()) if name == "default" else
                (bounded_filter, slipguard.ScheduledFilter.bounded()))
    config = load_vehicle(DEFAULT_VEHICLE if name == "default" else BOUNDED_VEHICLE)
    header = (GENERATED_DIR / f"{f.prefix}filter.h").read_text()
    macro = f"{f.prefix.upper()}BUILD_ID"
    assert f'#define {macro} "{f.build_id}"' in header  # the C returns the macro
    inputs = {"envelope": envelope_inputs(config.vehicle, config.envelope)}
    if config.variant == "backup":  # the rollout's settings are inputs of its barrier
        inputs["backup"] = load_backup_settings(config).barrier_dict()
    inputs_key = inputs_digest(inputs)  # a hex digest: text
    words = dict(w.split("=", 1) for w in f.build_id.split()[1:])
    assert f.build_id.split()[0] == config.name == {"default": "marty",
                                                    "bounded": "marty-bounded"}[name]
    assert words["inputs"] == inputs_key
    assert words["variant"] == config.variant == {"default": "backup", "bounded": "bounded"}[name]
    assert words["real"] == "double"
    assert float(words["alpha1"]) == config.gains.alpha1  # exact: codegen-text
    assert float(words["w_eps"]) == config.gains.w_eps  # exact: codegen-text
    assert float(words["d_margin"]) == config.fixed_build().d_margin  # exact: codegen-text
    sched_words = dict(w.split("=", 1) for w in sched.build_id.split()[1:])
    assert sched_words["variant"] == config.variant + "+scheduled"
    if config.variant == "backup":  # no ellipse schedule: the same inputs (the rollout takes mu)
        assert sched_words["inputs"] == inputs_key
    else:  # the schedule's inputs too
        sched_key = inputs_digest(
            {**inputs, "schedule": schedule_inputs(config.vehicle, config.envelope)})
        assert sched_words["inputs"] == sched_key and sched_key != inputs_key


@pytest.mark.slow
def test_a_changed_car_gets_another_build_identity(tmp_path, default_filter):
    path = _changed_car(tmp_path, "mu", "0.35")
    other = slipguard.SafetyFilter.from_config(path, cache=tmp_path / "cache")
    assert other.build_id.split()[1] != default_filter.build_id.split()[1]  # the inputs


def test_the_build_key_reads_every_file_below_the_bindings():
    """The cache key hashes the whole of vehicles/, symbolic/ and codegen/ (and the build
    script): a file moved or added there cannot fall out of it."""
    from slipguard.bindings.library import _code_files  # the private list under test

    files = _code_files()
    assert all(p.exists() for p in files)
    for folder in ("vehicles", "symbolic", "codegen"):
        assert set((REPO_ROOT / folder).rglob("*.py")) <= set(files), folder
    assert set((REPO_ROOT / "codegen" / "templates").glob("*.in")) <= set(files)
