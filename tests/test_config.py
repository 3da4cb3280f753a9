"""Vehicle-file validation: every bad field fails with the key and the file named."""
from __future__ import annotations

import re
import tomllib

import pytest

from slipguard.vehicles.config import DEFAULT_VEHICLE, VehicleFileError, load_ellipse, load_vehicle

BASE = DEFAULT_VEHICLE.read_text()
# the default file without its torque margin: the box top as the rule derives it
RULE = re.sub(r"(?m)^tau_(share|hi) = .*\n(^ +#.*\n)*", "", BASE)


def _write(tmp_path, text, name="v.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _replace(key, value):
    return re.sub(rf"(?m)^{key} = .*$", f"{key} = {value}", BASE, count=1)


def test_the_torque_box_top_is_derived_from_the_friction_limit(tmp_path):
    """0.999 mu Fz,r r_w floored to 0.1 N m (856.8 for the default car) unless the file sets
    a share or a lower tau_hi; the scheduled box follows mu by the same rule."""
    cfg = load_vehicle(_write(tmp_path, RULE, "rule.toml"),
                       envelope_path=load_vehicle().envelope_path)
    assert "tau_hi" not in tomllib.loads(RULE)["filter"]  # not typed: derived
    assert cfg.tau_hi == pytest.approx(856.8, abs=1e-9)
    assert cfg.tau_hi == cfg.vehicle.tau_box_top  # exact: same-machine
    assert cfg.vehicle.tau_filter_max - 0.1 < cfg.tau_hi <= cfg.vehicle.tau_filter_max
    lower = _write(tmp_path, RULE.replace("tau_lo = 0.0", "tau_lo = 0.0\ntau_hi = 700.0", 1))
    assert load_vehicle(lower, envelope_path=cfg.envelope_path).tau_hi == 700.0  # exact: parsed


def test_a_torque_share_lowers_every_builds_box_top(tmp_path):
    """[filter] tau_share: the fixed box tops at that share of the friction limit (floored to
    0.1 N m), the scheduled build's TAU_PER_MU is the share times Fz,r r_w; out of (0, 0.999]
    it is refused."""
    from slipguard.codegen.generate import generate

    cfg = load_vehicle()
    path = _write(tmp_path, RULE.replace("tau_lo = 0.0", "tau_lo = 0.0\ntau_share = 0.65", 1))
    shared = load_vehicle(path, envelope_path=cfg.envelope_path)
    assert shared.tau_share == 0.65  # exact: parsed
    assert shared.tau_hi == pytest.approx(557.5, abs=1e-9)  # floor(0.65 * 857.66 * 10) / 10
    out = tmp_path / "gen"
    out.mkdir()
    files = [f for f in generate(shared, out) if "sched" in f.header.name]
    source = files[0].source.read_text()
    per_mu = float(re.search(r"TAU_PER_MU ([0-9.e+-]+)", source).group(1))
    assert per_mu == pytest.approx(0.65 * cfg.vehicle.Fz_r * cfg.vehicle.rw, rel=1e-12)
    for bad in ("0.0", "1.0"):
        text = RULE.replace("tau_lo = 0.0", f"tau_lo = 0.0\ntau_share = {bad}", 1)
        with pytest.raises(VehicleFileError, match="tau_share"):
            load_vehicle(_write(tmp_path, text), envelope_path=cfg.envelope_path)


@pytest.mark.slow
def test_a_fixed_build_margin_applies_to_the_fixed_builds_only(tmp_path):
    """[filter] d_margin_fixed: the fixed builds (double and float) are generated with it as
    their d_margin, the scheduled one keeps d_margin (the default file sets 0.44 and 0.35); unset,
    every build has d_margin. It must
    lie in [d_margin, d), and the terminal set must lie inside the widest margin's ellipse."""
    import json

    from slipguard.codegen.generate import generate

    cfg = load_vehicle()
    assert cfg.d_margin == 0.35 and cfg.d_margin_fixed == 0.44  # exact: parsed
    assert cfg.fixed_build().d_margin == 0.44 and cfg.fixed_build().d_margin_fixed is None  # exact: parsed
    unset_text = re.sub(r"(?m)^d_margin_fixed = .*\n", "", BASE, count=1)
    assert "d_margin_fixed =" not in unset_text
    unset = load_vehicle(_write(tmp_path, unset_text), envelope_path=cfg.envelope_path)
    assert unset.d_margin_fixed is None and unset.fixed_build() is unset
    text = unset_text.replace("d_margin = 0.35", "d_margin = 0.35\nd_margin_fixed = 0.42", 1)
    wide = load_vehicle(_write(tmp_path, text), envelope_path=cfg.envelope_path)
    assert wide.d_margin == 0.35 and wide.d_margin_fixed == 0.42  # exact: parsed
    assert wide.fixed_build().d_margin == 0.42  # exact: parsed
    out = tmp_path / "gen"
    records = {f.record.name: json.loads(f.record.read_text()) for f in generate(wide, out)
               if f.record.name.endswith("filter.json") and "est" not in f.record.name
               and "fa_" not in f.record.name}
    margins = {name: rec["d_margin"] for name, rec in records.items()}
    assert margins == {"slipguard_filter.json": 0.42, "slipguard_f32_filter.json": 0.42,
                       "slipguard_sched_filter.json": 0.35}, margins  # exact: parsed
    for bad in ("0.3", "1.0"):  # below d_margin; not inside the ellipse (d = 1)
        text = unset_text.replace("d_margin = 0.35", f"d_margin = 0.35\nd_margin_fixed = {bad}", 1)
        with pytest.raises(VehicleFileError, match="d_margin_fixed"):
            load_vehicle(_write(tmp_path, text), envelope_path=cfg.envelope_path)
    # [backup] terminal_level 0.5 must be < d - d_margin_fixed
    text = unset_text.replace("d_margin = 0.35", "d_margin = 0.35\nd_margin_fixed = 0.55", 1)
    with pytest.raises(VehicleFileError, match="terminal_level"):
        load_vehicle(_write(tmp_path, text), envelope_path=cfg.envelope_path)


def test_default_vehicle_loads():
    cfg = load_vehicle()
    assert cfg.vehicle.lf == 1.608 and cfg.vehicle.lr == 0.792 and cfg.vehicle.mu == 0.3  # exact: parsed
    assert cfg.envelope.delta_max == 0.71 and cfg.envelope.v_ref == 7.0  # exact: parsed
    assert abs(cfg.vehicle.tau_friction_limit - 858.0) < 1.0  # the paper's 856 N m
    assert cfg.tau_hi <= cfg.vehicle.tau_filter_max < cfg.vehicle.tau_friction_limit


@pytest.mark.parametrize("key,value,message", [
    ("m", "-1450.0", "'m' must be > 0"),
    ("lf", "0.0", "'lf' must be > 0"),
    ("lr", "-0.5", "'lr' must be > 0"),
    ("mu", "0.0", "'mu' must be > 0"),
    ("mu", '"dry"', "'mu' must be a number"),
    ("Iz", "nan", "'Iz' must be finite"),
    ("Cf", "inf", "'Cf' must be finite"),
    ("gamma", "1.5", "'gamma' must be in"),
    ("beta_max", "2.0", "'beta_max' must be in"),
    ("alpha0", "-1.0", "'alpha0' must be > 0"),
    ("v_ref", "true", "'v_ref' must be a number"),
    ("dt", "0.0", "'dt' must be > 0"),
    ("variant", '"magic"', "'variant' must be one of"),
    ("prefix", '"Bad-Prefix"', "'prefix' must be"),
    # a torque box reaching the friction limit: the model's torque derivative vanishes there
    ("tau_hi", "858.0", "'tau_hi' must be <= 856.88"),
])
def test_bad_field_names_key_and_file(tmp_path, key, value, message):
    text = BASE  # its tau_hi line is the file's fixed-build top: replaced by value below
    path = _write(tmp_path, re.sub(rf"(?m)^{key} = .*$", f"{key} = {value}", text, count=1))
    with pytest.raises(VehicleFileError, match=re.escape(message)) as err:
        load_vehicle(path, envelope_path=DEFAULT_VEHICLE.parent.parent / "generated"
                     / "marty.envelope.toml")
    assert str(path) in str(err.value)


def test_missing_key_and_section(tmp_path):
    path = _write(tmp_path, re.sub(r"(?m)^Cr = .*\n", "", BASE))
    with pytest.raises(VehicleFileError, match="missing key 'Cr'"):
        load_vehicle(path)
    path = _write(tmp_path, BASE.replace("[limits]", "[limitz]"))
    with pytest.raises(VehicleFileError, match=r"missing section \[limits\]"):
        load_vehicle(path)
    with pytest.raises(VehicleFileError, match="file not found"):
        load_vehicle(tmp_path / "nope.toml")
    path = _write(tmp_path, "this is = = not toml")
    with pytest.raises(VehicleFileError, match="not valid TOML"):
        load_vehicle(path)


@pytest.mark.parametrize("abcd,message", [
    ((1.0, 3.0, 1.0, 1.0), "positive definite"),
    ((-1.0, 0.0, 1.0, 1.0), "positive definite"),
    ((1.0, 0.0, 1.0, 0.0), "'d' must be > 0"),
])
def test_ellipse_must_be_positive_definite(tmp_path, abcd, message):
    a, b, c, d = abcd
    path = _write(tmp_path, f"[ellipse]\na = {a}\nb = {b}\nc = {c}\nd = {d}\n", "e.toml")
    with pytest.raises(VehicleFileError, match=message) as err:
        load_ellipse(path)
    assert str(path) in str(err.value)


def test_backup_settings_are_read_with_the_file_and_checked_on_load(tmp_path):
    """load_vehicle parses [backup] (the look-ahead variant's) with the rest of the file: a
    bad key is refused on load, naming the file and the key, and the settings do not change
    when the file changes afterwards (they are not read again from disk)."""
    from slipguard.vehicles.backup import load_backup_settings

    cfg = load_vehicle()
    assert cfg.backup is not None and cfg.backup.stages == 20 and cfg.backup.law == "blend"
    assert load_backup_settings(cfg) is cfg.backup
    env = cfg.envelope_path
    path = _write(tmp_path, BASE)
    copy = load_vehicle(path, envelope_path=env)
    path.write_text(_replace("stages", "15"))
    assert load_backup_settings(copy).stages == 20
    assert load_vehicle(path, envelope_path=env).backup.stages == 15
    with pytest.raises(VehicleFileError, match=r"v\.toml.*\[backup\] key 'stages'"):
        load_vehicle(_write(tmp_path, _replace("stages", "2.5")), envelope_path=env)
    with pytest.raises(VehicleFileError, match=r"\[backup\] key 'law'"):
        load_vehicle(_write(tmp_path, _replace("law", '"jump"')), envelope_path=env)
    for bad in ("3", "8.5", "true", "32"):  # the countersteer sign's power: 2, 4, 8 or 16
        with pytest.raises(VehicleFileError, match=r"\[backup\] key 'sign_power'"):
            load_vehicle(_write(tmp_path, _replace("sign_power", bad)), envelope_path=env)
    assert load_vehicle(_write(tmp_path, _replace("sign_power", "16.0")),
                        envelope_path=env).backup.sign_power == 16
    for bad in ('"rk5"', '"RK3"', "3", "true"):  # the rollout's integrator: rk4 or rk3
        with pytest.raises(VehicleFileError, match=r"\[backup\] key 'integrator'"):
            load_vehicle(_write(tmp_path, _replace("integrator", bad)), envelope_path=env)
    for method in ("rk4", "rk3"):
        assert load_vehicle(_write(tmp_path, _replace("integrator", f'"{method}"')),
                            envelope_path=env).backup.integrator == method  # exact: parsed
